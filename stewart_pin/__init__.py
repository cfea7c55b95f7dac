"""stewart-pin: impedance control of a Gough-Stewart platform, on a Pinocchio closed-chain model.

The public API, for scripts and notebooks (``import stewart_pin as sp``)::

    import stewart_pin as sp

    sm = sp.load_model()                                   # the committed URDF + closures
    case = sp.Case.make("eq13", Fd=[0, 0, -500, 0, 0, 0], params=sp.table1_estimates(),
                        gains=(0.4, 4.0))                  # plain numbers: Gp, GI per axis
    result = sp.run_case(case, sm)                         # result.data: a DataFrame
    loop = sp.linearize(case, sm)                          # control.StateSpace systems
    run = sp.run_study(sp.load_study(sp.study_path("paper")), sm)   # run.metrics, run.timeseries

Data flows one way: :mod:`~stewart_pin.parameters` -> :mod:`~stewart_pin.geometry` (URDF
writer) -> :mod:`~stewart_pin.model` (loading) -> :mod:`~stewart_pin.kinematics`,
:mod:`~stewart_pin.dynamics`, :mod:`~stewart_pin.plant` -> :mod:`~stewart_pin.environment`,
:mod:`~stewart_pin.sensing`, :mod:`~stewart_pin.laws`, :mod:`~stewart_pin.varying_stiffness`
-> :mod:`~stewart_pin.simulation` ->
:mod:`~stewart_pin.stability`, :mod:`~stewart_pin.montecarlo` -> :mod:`~stewart_pin.metrics`,
:mod:`~stewart_pin.claims`, :mod:`~stewart_pin.plots`, :mod:`~stewart_pin.report`,
:mod:`~stewart_pin.export`.

The names below are imported on first use (PEP 562), so that ``import stewart_pin`` and the
command line's ``--help`` stay fast.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    # model
    "load_model": "model", "StewartModel": "model", "apply_parameters": "model",
    "StewartParameters": "parameters", "ACTUAL": "parameters", "table1_estimates": "parameters",
    "Kinematics": "kinematics", "TaskSpaceDynamics": "dynamics", "Plant": "plant",
    # controllers and their world
    "ImpedanceModel": "laws", "Law": "laws", "Eq9NonlinearLaw": "laws", "Eq10LinearLaw": "laws",
    "VaryingStiffnessGains": "varying_stiffness", "Eq13VaryingStiffnessLaw": "varying_stiffness",
    "SpringDamper": "environment", "UnilateralSurface": "environment", "SensorNoise": "sensing",
    # simulation, studies
    "Case": "simulation", "CaseResult": "simulation", "run_case": "simulation",
    "build_controller": "simulation",
    "load_study": "studies", "parse_study": "studies", "study_path": "studies", "Study": "studies",
    "run_study": "run", "StudyRun": "run",
    # analysis and outputs
    "ClosedLoop": "stability", "linearize": "stability", "linear_verdict": "stability",
    "stability_tables": "stability", "fast_linear_verdict": "linear_fast",
    "load_montecarlo": "montecarlo", "run_montecarlo": "montecarlo",
    "metrics_table": "metrics", "write_study_report": "report", "OutputFolder": "export",
    "save_figure": "plots",
    "StewartPinError": "errors",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'stewart_pin' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
