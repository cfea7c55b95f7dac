"""The defaults of a closed-loop case, in one table: the study format's and the dataclasses'.

:data:`DEFAULTS` is keyed by the study-file section and key (``docs/study-files.md``, whose
quoted defaults ``tests/test_docs.py`` holds to the parser). The study-file reader
(:mod:`stewart_pin.studies.reader`) fills every key a file leaves out from it, and the
objects a case is made of take their defaults from it too:

* ``study``: :class:`~stewart_pin.simulation.case.Case` (``dt``, ``control_rate``,
  ``kernel``; ``duration`` of :meth:`Case.make <stewart_pin.simulation.case.Case.make>`) and
  the plant's integration step (:data:`stewart_pin.model.plant.DEFAULT_DT`);
* ``impedance``: :meth:`ImpedanceModel.make <stewart_pin.control.laws.ImpedanceModel.make>`;
* ``environment``: :mod:`stewart_pin.simulation.environment` (``SpringDamper.make``,
  ``UnilateralSurface.make``); the default location, the nominal pose of the actual
  parameters, is :data:`stewart_pin.simulation.environment.NOMINAL_POSE`;
* ``varying_stiffness``: :class:`~stewart_pin.control.varying_stiffness.VaryingStiffnessGains`;
* ``integral``: :class:`~stewart_pin.control.integral.IntegralGains` (the integral
  laws ``eq10_integral`` and ``eq9_integral``);
* ``sensing``: :class:`~stewart_pin.control.sensing.SensorNoise` and ``Case.seed``;
* ``case``: ``Case.group`` and ``Case.may_fail``.

So a case made in Python (``Case.make``) with the same few keys as a minimal study file is
the same case, field by field (``tests/test_defaults.py``). The ``[task]`` start has no
entry: without one a case starts at rest at the loaded model's own nominal pose.
This module imports nothing of the package, so that every layer can read it.
"""

from __future__ import annotations

from typing import Any

DEFAULTS: dict[str, dict[str, Any]] = {
    "study": {"description": "", "duration": 1.0, "dt": 1e-3, "control_rate": 1000.0,
              "kernel": "pinocchio"},
    "impedance": {"Mx": 50.0, "Bx": 1000.0, "Kx": 5000.0},
    "environment": {"kind": "spring_damper", "Ke": 1e5, "Be": 50.0, "side": "above"},
    "varying_stiffness": {"acceleration": "filtered", "cutoff_hz": 100.0, "error_space": "leg",
                          "max_gain_ratio": None, "kx_min": None, "kx_max": None,
                          "smooth_eps": 0.1},
    "integral": {"rho": 1.0},
    "sensing": {"noise_l": 0.0, "noise_ld": 0.0, "noise_Fe": 0.0, "noise_x": 0.0,
                "noise_xd": 0.0, "seed": 0},
    "case": {"group": "main", "may_fail": False},
}
"""Every default of a closed-loop case, by study-file section and key (SI units: s, Hz,
kg, N/m, N s/m, N; the diagonals one value for the six axes; ``None``: the key has no
default value, the bound it sets is off)."""
