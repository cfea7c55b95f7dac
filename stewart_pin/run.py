"""Running a closed-loop study: every case on one model, to DataFrames.

:func:`run_study` runs the cases of a :class:`~stewart_pin.studies.Study` (or any list of
:class:`~stewart_pin.simulation.Case`) on the model it is given and returns a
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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

import pandas as pd

from .export import timeseries_table
from .metrics import metrics_table
from .model import StewartModel
from .simulation import Case, CaseResult, run_case, samples_per_period


@dataclass
class StudyRun:
    """The outcome of a study run: results per case, and their tables.

    ``interrupted`` is true when the run stopped before its last case (the tables then
    hold the cases finished).
    """

    study: object
    model: StewartModel
    results: list[CaseResult]
    wall_time_s: float = 0.0
    interrupted: bool = False
    versions: dict = field(default_factory=dict)

    @property
    def metrics(self) -> pd.DataFrame:
        """One row per case (:data:`~stewart_pin.metrics.METRIC_COLUMNS`), with its group."""
        groups = getattr(self.study, "groups", {})
        reference = getattr(self.study, "reference", None)
        names = {r.case.name for r in self.results}
        table = metrics_table(self.results, reference if reference in names else None)
        table.insert(3, "group", [groups.get(n, "main") for n in table["case"]])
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


def total_samples(cases: Iterable[Case]) -> int:
    """The number of control samples the cases will take (for a progress bar)."""
    return sum(int(round(c.duration / (c.dt * samples_per_period(c)))) for c in cases)


def versions() -> dict:
    """Versions of what a result depends on: this project, Pinocchio, numpy,
    python-control, pandas and Python."""
    import control
    import numpy
    import pinocchio

    from . import __version__

    return {"stewart_pin": __version__, "pinocchio": pinocchio.__version__,
            "numpy": numpy.__version__, "control": control.__version__,
            "pandas": pd.__version__, "python": platform.python_version()}


def run_study(study, sm: StewartModel, progress: Callable[[int], None] | None = None,
              on_case: Callable[[CaseResult], None] | None = None) -> StudyRun:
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

    Returns
    -------
    StudyRun
        Raises :class:`StudyInterrupted` (a ``KeyboardInterrupt``) on Ctrl-C, carrying the
        run of the finished cases.
    """
    started = time.perf_counter()
    run = StudyRun(study, sm, [], versions=versions())
    try:
        for case in study.cases:
            result = run_case(case, sm, progress=progress)
            run.results.append(result)
            if on_case is not None:
                on_case(result)
    except KeyboardInterrupt:
        run.interrupted = True
        run.wall_time_s = time.perf_counter() - started
        raise StudyInterrupted(run) from None
    run.wall_time_s = time.perf_counter() - started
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
