"""stewart-pin: impedance control of a Gough-Stewart platform, on a Pinocchio closed-chain model.

The public API, for scripts and notebooks (``import stewart_pin as sp``)::

    import stewart_pin as sp

    sm = sp.load_model()                                   # the committed URDF + closures
    own = sp.load_plant(sp.load_study("my_hexapod.toml"))  # a study's [plant] (or parameters)
    case = sp.Case.make("eq13", Fd=[0, 0, -500, 0, 0, 0], params=sp.table1_estimates(),
                        gains=(0.4, 4.0))                  # plain numbers: Gp, GI per axis
    result = sp.run_case(case, sm)                         # result.data: a DataFrame
    loop = sp.linearize(case, sm)                          # control.StateSpace systems
    run = sp.run_study(sp.load_study(sp.study_path("paper")), sm)   # run.metrics, run.timeseries

Data flows one way, package by package: :mod:`~stewart_pin.model` (parameters, URDF,
loading, kinematics, dynamics, plant) -> :mod:`~stewart_pin.control` (sensing and the laws)
-> :mod:`~stewart_pin.simulation` (environment, a case, its run on a kernel) ->
:mod:`~stewart_pin.analysis` (metrics, stability, steady state, sensitivity) ->
:mod:`~stewart_pin.studies` (study files and their runs) -> :mod:`~stewart_pin.outputs`
(tables, reports, figures) -> :mod:`~stewart_pin.montecarlo` (Monte Carlo studies) ->
:mod:`~stewart_pin.robustness` (where each law holds: the findings) -> :mod:`~stewart_pin.cli`
(the command line). Below them all, three modules that
import nothing of the package: :mod:`~stewart_pin.errors`, :mod:`~stewart_pin.columns` and
:mod:`~stewart_pin.defaults` (the one table of a case's defaults).

The names below are imported on first use (PEP 562), so that ``import stewart_pin`` and the
command line's ``--help`` stay fast.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    # model
    "load_model": "model.source", "StewartModel": "model.loading", "apply_parameters": "model.loading",
    "StewartParameters": "model.parameters", "ACTUAL": "model.parameters",
    "table1_estimates": "model.parameters",
    "load_plant": "model.source", "PlantSource": "model.source",
    "Kinematics": "model.kinematics", "TaskSpaceDynamics": "model.dynamics", "Plant": "model.plant",
    # controllers and their world
    "LAW_REGISTRY": "control.registry",
    "ImpedanceModel": "control.laws", "Law": "control.laws", "Eq9NonlinearLaw": "control.laws",
    "Eq10LinearLaw": "control.laws", "SensorNoise": "control.sensing",
    "VaryingStiffnessGains": "control.varying_stiffness", "Eq13VaryingStiffnessLaw": "control.varying_stiffness",
    "SpringDamper": "simulation.environment", "UnilateralSurface": "simulation.environment",
    # simulation, studies
    "Case": "simulation.case", "CaseResult": "simulation.case", "run_case": "simulation.dispatch",
    "build_controller": "simulation.case",
    "load_study": "studies.reader", "parse_study": "studies.reader", "study_path": "studies.reader",
    "Study": "studies.reader", "run_study": "studies.run", "StudyRun": "studies.run",
    # analysis and outputs
    "ClosedLoop": "analysis.stability", "linearize": "analysis.stability", "linear_verdict": "analysis.stability",
    "stability_tables": "analysis.stability", "fast_linear_verdict": "analysis.linear_fast",
    "load_montecarlo": "montecarlo", "run_montecarlo": "montecarlo",
    "metrics_table": "analysis.metrics", "write_study_report": "outputs.report", "OutputFolder": "outputs.export",
    "save_figure": "outputs.plots",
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
