"""What a run writes: tables, reports, figures.

:mod:`~stewart_pin.outputs.export` (files written atomically, the output folder),
:mod:`~stewart_pin.outputs.claims` (the paper's claims rated from the metrics),
:mod:`~stewart_pin.outputs.plots` (figures), :mod:`~stewart_pin.outputs.report` (a study's
folder), :mod:`~stewart_pin.outputs.stability_report` and
:mod:`~stewart_pin.outputs.stability_figure` (the stability command's outputs),
:mod:`~stewart_pin.outputs.model_files` (the URDF, sidecar and drawing the ``model`` command writes).
"""
