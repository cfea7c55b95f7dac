"""The study format's sections, keys and defaults: the tables every reader of a study file checks against.

:mod:`stewart_pin.studies.reader` reads a study file with them (its section readers:
:mod:`stewart_pin.studies.section_readers`); ``docs/study-files.md`` is their reference
(``tests/test_docs.py`` holds the page to them).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from stewart_pin.defaults import DEFAULTS as CASE_DEFAULTS
from stewart_pin.model.parameters import ACTUAL, LAYOUT_KEYS, StewartParameters
from stewart_pin.simulation.environment import NOMINAL_POSE

X0 = NOMINAL_POSE
"""The nominal tip pose of the actual parameters (m, rad): the default location (and the
recorded default start: a case without ``start`` starts at the loaded model's own
nominal pose, this one for the shipped model)."""

DEFAULT_GROUP: str = CASE_DEFAULTS["case"]["group"]
EXACT = "exact"
CONTINUOUS = "continuous"
AUTO_DT = "auto"
"""``[study] dt = "auto"``: the step from a plane's stiffness
(:meth:`~stewart_pin.studies.section_readers.SectionReader.auto_step`)."""

STUDY_KEYS = ("name", "description", "duration", "dt", "control_rate", "reference", "kernel", "claims")
CLAIMS = ("paper", "none")
"""``[study] claims``: ``"paper"``, the study reproduces the paper's Section 4 and its
``claims.md`` rates claims (a)-(f); ``"none"`` (the default), no claims are rated."""
IMPEDANCE_DEFAULTS = CASE_DEFAULTS["impedance"]
ENVIRONMENT_KEYS = ("kind", "Ke", "Be", "location", "side", "believed")
PLANE_KEYS = ("kind", "Ke", "Be", "normal", "point", "friction", "Kt", "Bt", "believed")
BELIEVED_KEYS = ("Ke", "Be")
ENVIRONMENT_KINDS = ("spring_damper", "unilateral", "plane")
SIDES = ("above", "below")
TASK_KEYS = ("Fd", "start", "press")
BOUND_KEYS = ("max_gain_ratio", "kx_min", "kx_max", "smooth_eps")
GAIN_KEYS = ("gp_times_fd", "gi_times_fd", "Gp", "GI", "acceleration", "cutoff_hz", "error_space") + BOUND_KEYS
ACCELERATIONS = ("filtered", "true")
NOISE_KEYS = {"noise_l": "l", "noise_ld": "ld", "noise_Fe": "Fe", "noise_x": "x", "noise_xd": "xd"}
SIGNAL_KEYS = ("force_bias", "force_cutoff_hz", "encoder_resolution", "delay_samples")
SENSING_KEYS = tuple(NOISE_KEYS) + ("seed",) + SIGNAL_KEYS
ACTUATION_KEYS = ("saturate", "lag_s")
CASE_KEYS = ("name", "law", "params", "group", "reference", "may_fail", "Fd", "duration", "control_rate",
             "options") + GAIN_KEYS
INTEGRAL_KEYS = ("rho",)
SECTIONS = ("study", "plant", "impedance", "environment", "task", "varying_stiffness", "integral",
            "sensing", "actuation", "estimates", "case", "stability", "montecarlo")
EXTENSION_SECTIONS = ("stability", "montecarlo")
"""Sections kept raw in :attr:`Study.extensions` for the command that reads them
(``stewart-pin stability``, ``stewart-pin montecarlo``), which validates them; the
other commands ignore them."""

DEFAULTS: dict[str, dict[str, Any]] = {
    **CASE_DEFAULTS,
    "environment": {**CASE_DEFAULTS["environment"], "location": list(X0)},
    "task": {"start": list(X0)},
}
"""Every default of the study format: :data:`stewart_pin.defaults.DEFAULTS` and the default
poses (``docs/study-files.md`` is the reference)."""

PARAM_DEFAULTS = {f.name: getattr(ACTUAL, f.name) for f in dataclasses.fields(StewartParameters)}
PLANT_FILE_KEYS = ("urdf", "sidecar", "home")
PLANT_PARAMETER_KEYS = tuple(k for k in PARAM_DEFAULTS if k != "leg_length_offsets")
"""The ``[plant]`` keys: a URDF (and sidecar) or the parameters of the manipulator (every
:class:`~stewart_pin.model.parameters.StewartParameters` field but ``leg_length_offsets``, an
error of the controller's sensors, not of the manipulator), and its ``home``."""
PLANT_KEYS = PLANT_FILE_KEYS + PLANT_PARAMETER_KEYS + LAYOUT_KEYS


def as_list(arr) -> list[float]:
    return [float(v) for v in np.asarray(arr, float).ravel()]


def start_record(x_start, home=X0) -> list[float]:
    """A start as recorded: the plant's home when the file gives none."""
    return as_list(home if x_start is None else x_start)
