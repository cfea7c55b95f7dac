"""Running a closed-loop study: every case on one model, to DataFrames.

:func:`run_study` runs the cases of a :class:`~stewart_pin.studies.reader.Study` (or any list of
:class:`~stewart_pin.simulation.case.Case`) on the model it is given and returns a
:class:`StudyRun`: the per-case results, the metrics table (one row per case) and the time
series of every case in one table, both pandas DataFrames. Interrupted (Ctrl-C), it raises
:class:`StudyInterrupted`, which carries the run of the cases finished so far, so that no
finished case is lost.

Example (a notebook)::

    import stewart_pin as sp
    sm = sp.load_model()
    run = sp.run_study(sp.load_study(sp.study_path("paper")), sm)
    run.metrics[["case", "final_force_z_N", "settling_time_s"]]
"""

from __future__ import annotations

import platform
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterable

import numpy as np
import pandas as pd

from stewart_pin.analysis.metrics import metrics_table
from stewart_pin.analysis.sensitivity import RERUN_THREADS, sensitivity_table
from stewart_pin.errors import PluginError
from stewart_pin.model.loading import StewartModel
from stewart_pin.simulation.case import Case, CaseResult, build_controller, samples_per_period
from stewart_pin.simulation.dispatch import run_case

if TYPE_CHECKING:
    from stewart_pin.studies.reader import Study


def timeseries_table(results) -> pd.DataFrame:
    """The time series of several cases in one table, a ``case`` column first."""
    frames = [r.data.assign(case=r.case.name) for r in results]
    table = pd.concat(frames, ignore_index=True)
    return table[["case"] + [c for c in table.columns if c != "case"]]


@dataclass
class StudyRun:
    """The outcome of a study run: results per case, and their tables.

    ``interrupted`` is true when the run stopped before its last case (the tables then
    hold the cases finished).
    """

    study: Study
    model: StewartModel
    results: list[CaseResult]
    wall_time_s: float = 0.0
    interrupted: bool = False
    versions: dict = field(default_factory=dict)
    linear: pd.DataFrame | None = None
    sensitivity: pd.DataFrame | None = None

    @property
    def metrics(self) -> pd.DataFrame:
        """One row per case (:data:`~stewart_pin.analysis.metrics.METRIC_COLUMNS`), then the spread
        under a tiny change of the start (:data:`SENSITIVITY_COLUMNS`) and the equilibrium
        and linear verdict of its loop (:data:`STEADY_COLUMNS`) when :func:`run_study`
        computed them.

        ``linear_stable`` is empty where the loop has no linear model (Eq. 13 with the
        simulator's true accelerations) or no equilibrium; a case whose linear loop is
        unstable is never ``settled`` (a short run of a slowly growing loop can look
        settled), whatever its time series shows.
        """
        table = metrics_table(self.results, getattr(self.study, "reference", None))
        if self.sensitivity is not None:
            table = table.merge(self.sensitivity, on="case", how="left")
        if self.linear is None:
            return table
        table = table.merge(self.linear, on="case", how="left")
        unstable = table["linear_stable"].astype("boolean").eq(False).fillna(False).to_numpy(bool)
        table.loc[unstable, "settled"] = False
        table.loc[unstable, "settling_time_s"] = float("nan")
        return table

    @property
    def timeseries(self) -> pd.DataFrame:
        """The time series of every case in one table, a ``case`` column first."""
        return timeseries_table(self.results)

    def result(self, name: str) -> CaseResult:
        """The result of the case called ``name``."""
        for r in self.results:
            if r.case.name == name:
                return r
        raise KeyError(name)


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_study`; ``run`` holds the cases finished before it."""

    def __init__(self, run: StudyRun):
        super().__init__(f"interrupted after {len(run.results)} cases")
        self.run = run


class PluginStopped(PluginError):
    """A law of one's own failed during :func:`run_study` (its one-line message); ``run``
    holds the cases finished before it, which the command writes before it stops."""

    def __init__(self, err: PluginError, run: StudyRun):
        super().__init__(str(err))
        self.run = run


def total_samples(cases: Iterable[Case]) -> int:
    """The number of control samples the cases will take (for a progress bar)."""
    return sum(int(round(c.duration / (c.dt * samples_per_period(c)))) for c in cases)


def versions() -> dict:
    """Versions of what a result depends on: this project, Pinocchio, numpy,
    python-control, pandas and Python."""
    import control
    import numpy
    import pinocchio

    from stewart_pin import __version__

    return {"stewart_pin": __version__, "pinocchio": pinocchio.__version__,
            "numpy": numpy.__version__, "control": control.__version__,
            "pandas": pd.__version__, "python": platform.python_version()}


STEADY_COLUMNS = {"equilibrium_Fe_z_N": "equilibrium_force_z_N", "final_to_equilibrium_N":
                  "final_to_equilibrium_N", "linear_stable": "linear_stable",
                  "max_real_pole_per_s": "max_real_pole_per_s", "reason": "steady_state_reason"}
"""What the metrics table adds from :func:`~stewart_pin.analysis.steady_state.steady_state_table`
(the loop's equilibrium and linear verdict), under these names."""
SENSITIVITY_COLUMNS = {"final_force_spread_N": "final_force_spread_N",
                       "reproducible": "reproducible", "note": "sensitivity_note"}
"""What it adds from :func:`~stewart_pin.analysis.sensitivity.sensitivity_table`."""
RERUN_THREADS_BESIDE = 1
"""Threads of the reruns' batch in :func:`run_study`, beside the thread that calls
``meanwhile`` (on this 2-core machine: a core each)."""


def linear_verdicts(results, sm: StewartModel) -> pd.DataFrame:
    """Per case: its equilibrium force, whether its linearized loop (as simulated) is
    stable (empty where there is no linear model or no equilibrium), its largest real part
    of a pole (1/s), the final force's distance to the equilibrium's, and the reason."""
    from stewart_pin.analysis.steady_state import steady_state_table

    return _verdict_columns(steady_state_table(results, sm))


def _import_verdicts() -> None:
    """Import :mod:`~stewart_pin.analysis.steady_state`: the first task of
    :func:`run_study`'s second thread, while the first case runs. Python-control is imported
    by the first verdict that uses it, on that thread, while the next cases run (importing it
    here first made ``stewart-pin paper`` some 0.8 s slower: three alternating runs each on
    this 2-core machine)."""
    import stewart_pin.analysis.steady_state  # noqa: F401


def _equilibrium_row(result: CaseResult, sm: StewartModel, law) -> dict:
    """:func:`~stewart_pin.analysis.steady_state.equilibrium_row`, imported where used
    (:func:`_import_verdicts`)."""
    from stewart_pin.analysis.steady_state import equilibrium_row

    return equilibrium_row(result, sm, law)


def _verdict_columns(table: pd.DataFrame) -> pd.DataFrame:
    """The columns the metrics table adds from a steady-state table (:data:`STEADY_COLUMNS`)."""
    out = table[["case", *STEADY_COLUMNS]].rename(columns=STEADY_COLUMNS)
    out["linear_stable"] = pd.array([None if pd.isna(v) else bool(v) for v in out["linear_stable"]],
                                    dtype="boolean")
    return out


def _sensitivity_columns(results, sm: StewartModel, laws, threads: int) -> pd.DataFrame:
    """The columns the metrics table adds from the reruns (:data:`SENSITIVITY_COLUMNS`)."""
    table = sensitivity_table(results, sm, controllers=laws, threads=threads)
    return table[["case", *SENSITIVITY_COLUMNS]].rename(columns=SENSITIVITY_COLUMNS)


def run_study(study: Study, sm: StewartModel, progress: Callable[[int], None] | None = None,
              on_case: Callable[[CaseResult], None] | None = None,
              linear: bool = True, sensitivity: bool = True,
              meanwhile: Callable[[StudyRun], None] | None = None) -> StudyRun:
    """Run every case of ``study`` (a Study, or anything with ``cases``) on ``sm``.

    Parameters
    ----------
    study : Study
        The study; its ``cases`` are run in order.
    sm : StewartModel
        The actual model (the plant); each controller derives its own from it.
    progress : callable, optional
        Called with the number of control samples done since its last call.
    on_case : callable, optional
        Called with each case's result as soon as it is finished.
    linear : bool
        Also find each case's equilibrium and the linear verdict of its loop
        (:func:`linear_verdicts`, a fraction of a second per case), shown beside the metrics.
    sensitivity : bool
        Also rerun each case with its start moved by 1e-12 m up and down and report the
        spread of its final force (:mod:`~stewart_pin.analysis.sensitivity`: twice the simulation).
    meanwhile : callable, optional
        Called with the run once every case has run and the linear verdicts are in, while
        the reruns may still be running (the command line writes the time series and the
        figures there, which need neither the verdicts nor the reruns).

    Notes
    -----
    Each case's law is built once (:func:`~stewart_pin.simulation.case.build_controller`), for
    its run, its linear verdict and its reruns (a law does not depend on the start). A
    second thread works beside the runs, in this order: the verdicts' imports (while the first
    case runs; python-control with the first verdict), each case's linear verdict as soon as the case has run (while
    this thread runs the next one), then the reruns, while this thread calls ``meanwhile``.
    So a law is used by one thread at a time: its run's, then the second (a law's kinematics
    remembers its last pose, which two threads must not share at once). Compiled, the runs
    and the reruns hold the GIL only while their cases are prepared; the reruns' batch has
    :data:`RERUN_THREADS_BESIDE` thread(s) beside ``meanwhile``, so that each has a core, else
    :data:`~stewart_pin.analysis.sensitivity.RERUN_THREADS`.

    Returns
    -------
    StudyRun
        Raises :class:`StudyInterrupted` (a ``KeyboardInterrupt``) on Ctrl-C, carrying the
        run of the finished cases (once the second thread's task under way has ended; the
        tasks not started are dropped).
    """
    started = time.perf_counter()
    run = StudyRun(study, sm, [])
    laws, verdicts = [], []
    beside = ThreadPoolExecutor(max_workers=1)
    try:
        if linear:
            beside.submit(_import_verdicts)
        for case in study.cases:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # as in run_case
                laws.append(build_controller(case, sm))
            result = run_case(case, sm, progress=progress, controller=laws[-1])
            run.results.append(result)
            if linear:
                verdicts.append(beside.submit(_equilibrium_row, result, sm, laws[-1]))
            if on_case is not None:
                on_case(result)
        threads = RERUN_THREADS if meanwhile is None else RERUN_THREADS_BESIDE
        reruns = beside.submit(_sensitivity_columns, run.results, sm, laws, threads) if sensitivity else None
        if linear:
            run.linear = _verdict_columns(pd.DataFrame([v.result() for v in verdicts]))
        if meanwhile is not None:
            meanwhile(run)
        if reruns is not None:
            run.sensitivity = reruns.result()
    except PluginError as err:  # a law of one's own failed: the cases finished are kept
        run.interrupted = True
        run.wall_time_s = time.perf_counter() - started
        run.versions = versions()
        raise PluginStopped(err, run) from None
    except KeyboardInterrupt:  # the cases finished are kept; a table not finished is left out
        run.interrupted = True
        run.wall_time_s = time.perf_counter() - started
        run.versions = versions()
        raise StudyInterrupted(run) from None
    finally:
        beside.shutdown(cancel_futures=True)
    run.wall_time_s = time.perf_counter() - started
    run.versions = versions()  # at the end: it imports python-control
    return run


def relative_path(path: Path | str | None) -> str | None:
    """``path`` relative to the working folder when it is inside it, else absolute."""
    if path is None:
        return None
    p = Path(path).resolve()
    try:
        return str(p.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)
