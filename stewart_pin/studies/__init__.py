"""Study files: reading, checking and running them.

:mod:`~stewart_pin.studies.reader` (a TOML study file to cases), with
:mod:`~stewart_pin.studies.validation` (one-line errors), :mod:`~stewart_pin.studies.overrides`
(``--set``), :mod:`~stewart_pin.studies.sweep` (``[sweep]``: one file, a study per point),
:mod:`~stewart_pin.studies.limits` (what a study may ask),
:mod:`~stewart_pin.studies.stability_settings` (the ``[stability]`` section);
:mod:`~stewart_pin.studies.run` runs a study into tables.
"""
