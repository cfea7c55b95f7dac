r"""Sensitivity of a run to its start: is its result reproducible beyond rounding?

One run is one number only when a loop forgets its start. Eq. 13 with
``acceleration = "true"`` at 1 kHz is chaotic here (a 1e-15 m change of the start
moves its final force by about 14 N). :func:`sensitivity_table` reruns each case with its
start moved by :data:`PERTURBATION` along ``+z`` and ``-z`` (at rest, everything else the
same) and reports the spread of the final contact force,

.. math:: \mathrm{spread} = \max_\pm \lVert F_e^{\pm}(t_{end}) - F_e(t_{end}) \rVert

(the six components, N and N m). The perturbation, 1e-12 m, is ten thousand times the
rounding of the start (``0.5 m x eps ~ 1.1e-16 m``) and far below any physical meaning:
it changes the initial contact force by ``Ke x 1e-12 = 1e-7 N``. A loop that forgets its
start (stable, not chaotic) keeps the spread at or below that; ``reproducible`` is
``spread <= REPRODUCIBLE_N`` (1 mN, ten thousand times the initial change) and the same
status in all three runs. A case that is not reproducible says so in ``note``: its final
force is then not one number but anything within about the spread.
"""

from __future__ import annotations

import dataclasses
from typing import Iterable

import numpy as np
import pandas as pd

from stewart_pin import columns as col
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.loading import StewartModel
from stewart_pin.simulation.case import Case, CaseResult
from stewart_pin.simulation.dispatch import run_case, run_cases

PERTURBATION = 1e-12
"""Change of the start's z (m), both signs."""
REPRODUCIBLE_N = 1e-3
"""Largest spread of the final force (N) still called reproducible."""
RERUN_THREADS = 2
"""Threads of the batch that reruns the compiled cases (the GIL released while they run)."""

FORCE_COLUMNS = col.WRENCH


def _final(result: CaseResult) -> np.ndarray:
    return (result.data[FORCE_COLUMNS].values[-1] if len(result.data) else np.full(6, np.nan))


def perturbed_cases(result: CaseResult, sm: StewartModel, delta: float = PERTURBATION) -> list[Case]:
    """The case of ``result`` with its start moved by ``+delta`` and ``-delta`` in z."""
    case = result.case
    start = np.array(case.x_start if case.x_start is not None else Kinematics(sm).x0, float)
    cases = []
    for sign in (1.0, -1.0):
        x = start.copy()
        x[2] += sign * delta
        cases.append(dataclasses.replace(case, x_start=x))
    return cases


def perturbed_runs(result: CaseResult, sm: StewartModel, delta: float = PERTURBATION):
    """The case of ``result`` rerun from its start moved by ``+delta`` and ``-delta`` in z."""
    return [run_case(c, sm) for c in perturbed_cases(result, sm, delta)]


def run_all(cases: list[Case], sm: StewartModel, threads: int = RERUN_THREADS,
            controllers: list | None = None) -> list[CaseResult]:
    """``run_case`` of every case, in order; the cases of a compiled kernel in one batch on
    ``threads`` threads (:func:`~stewart_pin.simulation.dispatch.run_cases`). ``controllers``:
    each case's law already built (:func:`~stewart_pin.simulation.case.build_controller`),
    else built here."""
    return run_cases(cases, sm, threads, controllers)


def sensitivity_row(result: CaseResult, sm: StewartModel, delta: float = PERTURBATION,
                    runs: list[CaseResult] | None = None) -> dict:
    """One case's row: its final force, the spread over the perturbed runs (``runs``, or
    :func:`perturbed_runs`), the verdict."""
    runs = perturbed_runs(result, sm, delta) if runs is None else runs
    final = _final(result)
    spread = max(float(np.linalg.norm(_final(r) - final)) for r in runs)
    same_status = all(r.status == result.status for r in runs)
    ends = [float(r.data[col.TIME].values[-1]) if len(r.data) else np.nan for r in runs]
    reproducible = bool(same_status and np.isfinite(spread) and spread <= REPRODUCIBLE_N)
    note = "" if reproducible else (
        f"not reproducible beyond rounding: a {delta:g} m change of the start moves the "
        f"final force by {spread:.3g} N" if same_status else
        "not reproducible beyond rounding: the perturbed runs end differently "
        f"({', '.join(r.status for r in runs)} at t = {', '.join(f'{t:.3f}' for t in ends)} s)")
    return {"case": result.case.name, "law": result.case.law, "status": result.status,
            "final_Fe_z_N": float(final[2]), "perturbation_m": delta,
            "final_force_spread_N": spread, "perturbed_statuses": ",".join(r.status for r in runs),
            "reproducible": reproducible, "note": note}


def sensitivity_table(results: Iterable[CaseResult], sm: StewartModel,
                      delta: float = PERTURBATION, controllers: list | None = None,
                      threads: int = RERUN_THREADS) -> pd.DataFrame:
    """The spread of every case's final force under a tiny change of its start.

    Parameters
    ----------
    results : iterable of CaseResult
        Simulated cases (each is rerun twice).
    sm : StewartModel
        The actual model (the plant).
    delta : float
        The change of the start's z, m (default :data:`PERTURBATION`).
    controllers : list of Law, optional
        Each case's law as its run used it (a law does not depend on the start, so the
        reruns use it too); built again per rerun if not given.
    threads : int
        The threads of the batch that reruns the compiled cases (:func:`run_all`).

    Returns
    -------
    pandas.DataFrame
        ``case``, ``law``, ``status``, ``final_Fe_z_N``, ``perturbation_m``,
        ``final_force_spread_N``, ``perturbed_statuses``, ``reproducible``, ``note``.
    """
    results = list(results)
    laws = [None] * len(results) if controllers is None else list(controllers)
    runs = run_all([c for r in results for c in perturbed_cases(r, sm, delta)], sm, threads,
                   controllers=[law for law in laws for _ in range(2)])  # + and - per case
    return pd.DataFrame([sensitivity_row(r, sm, delta, runs[2 * k:2 * k + 2])
                         for k, r in enumerate(results)])
