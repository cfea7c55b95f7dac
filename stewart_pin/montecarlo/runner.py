"""Running a Monte Carlo study into its output folder, and (re)building the outputs.

:func:`run_montecarlo` takes the folder's lock, checks what it holds (a new study, or the
same study to resume), loads nothing it is not given (the model is the caller's, or the
shipped one loaded here, once, and recorded in the manifest with its sha256), runs the
trials not yet stored on an executor (:mod:`.executors`) -- generated lazily, stored chunk
by chunk as they complete -- and builds the tables and figures from the chunks.
"""

from __future__ import annotations

import dataclasses
import math
import shutil
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
import pandas as pd

from stewart_pin import __version__
from stewart_pin.columns import FORCE_Z
from stewart_pin.errors import StewartPinError, StudyError
from stewart_pin.outputs.export import atomic_write, write_csv
from stewart_pin.studies.plugins import check_plugins, plugin_records

from .executors import (
    DaskExecutor,
    ProcessExecutor,
    SerialExecutor,
    check_scheduler_address,
    dask_client,
    default_workers,
)
from .parsing import MonteCarloStudy
from .store import FORMAT, FORMATS_READ, Store
from .summaries import envelope_table, summary_table, verdict_check_warning
from .trial import ModelFiles, TrialRunner, compute_reference, trial_columns

FLUSH_SECONDS = 5.0
"""A chunk is written at the latest this long after the previous one (when a trial ends)."""
ESTIMATE_AFTER = 2
"""The cost estimate is printed after this many trials per worker (at least 2 trials)."""


@dataclass
class MonteCarloRun:
    """What :func:`run_montecarlo` did: counts, timing, the tables, the files written."""

    out: Path
    trials: int
    resumed: int
    ran: int
    wall_time_s: float
    table: pd.DataFrame
    summary: pd.DataFrame
    files: dict
    set_aside: list = dataclasses.field(default_factory=list)


class _Collector:
    """Buffers finished trials and writes them as chunks."""

    def __init__(self, store: Store, chunk_size: int, progress):
        self.store, self.chunk_size, self.progress = store, chunk_size, progress
        self.buffer: list[dict] = []
        self.trials_in_buffer = 0
        self.last_flush = time.monotonic()
        self.done = 0

    def add(self, outcome: dict) -> None:
        self.buffer.extend(outcome["rows"])
        self.trials_in_buffer += 1
        self.done += 1
        if (self.trials_in_buffer >= self.chunk_size
                or time.monotonic() - self.last_flush >= FLUSH_SECONDS):
            self.flush()
        if self.progress is not None:
            self.progress.update(1)

    def flush(self) -> None:
        if self.buffer:
            self.store.write_chunk(self.buffer)
        self.buffer, self.trials_in_buffer = [], 0
        self.last_flush = time.monotonic()


class _CostEstimate:
    """After the first trials, one line: time per trial and the estimated total.

    The time per trial is measured between the completions of the first and the
    ``after``-th trial (so the start-up -- workers, model, reference -- is left out of it
    but counted in the total): ``interval`` seconds between completions, ``interval x
    slots`` per trial and worker, ``elapsed + interval x (remaining - after)`` in all.
    """

    def __init__(self, remaining: int, slots: int, say: Callable[[str], None] | None):
        self.remaining, self.slots, self.say = remaining, slots, say
        self.after = min(remaining, max(2, ESTIMATE_AFTER * slots))
        self.count = 0
        self.first = math.nan
        self.started = time.perf_counter()

    def add(self, outcome: dict) -> None:
        if self.say is None or self.count >= self.after or self.after < 2:
            return
        self.count += 1
        now = time.perf_counter()
        if self.count == 1:
            self.first = now
        if self.count < self.after:
            return
        interval = (now - self.first) / (self.after - 1)
        total = (now - self.started) + interval * (self.remaining - self.after)
        workers = f"{self.slots} worker{'s' if self.slots > 1 else ''}"
        self.say(f"montecarlo: cost estimate after {self.after} trials: "
                 f"{interval * self.slots:.3g} s per trial on each of {workers}, about "
                 f"{_duration(total)} in all for the {self.remaining} trials to run "
                 f"({now - self.started:.1f} s so far)")


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "an unknown time"
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def manifest(study: MonteCarloStudy, files: ModelFiles | None, created: str | None) -> dict:
    """``manifest.json``: what made the folder (see :mod:`stewart_pin.montecarlo`)."""
    now = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    return {
        "format": FORMAT, "study_file": str(Path(study.source).resolve()), "study_sha256": study.sha256,
        "study_name": study.name, "trials": study.trials, "trials_in_file": study.trials_in_file,
        "trials_override": study.trials_override, "seed": study.seed, "laws": list(study.laws),
        "chunk_size": study.chunk_size, "series_step_s": study.series_step,
        "resolved": study.resolved,
        "model": files.record() if files is not None else None,
        **({"plugins": plugin_records(study.laws)} if plugin_records(study.laws) else {}),
        **({"environment_plugin": environment_plugin(study)} if environment_plugin(study) else {}),
        "stewart_pin_version": __version__, "numpy_version": np.__version__,
        "created": created or now, "updated": now,
    }


def environment_plugin(study: MonteCarloStudy) -> dict | None:
    """The provenance of the study's environment of one's own (``file``, ``class``,
    ``sha256``; the manifest's ``environment_plugin``), ``None`` for a built-in one."""
    from stewart_pin.simulation.environment_plugin import environment_record

    return next((r for c in study.cases.values() if (r := environment_record(c.environment))), None)


def _check_resume(store: Store, study: MonteCarloStudy):
    """The study as resumed (its trial count) and the folder's manifest."""
    m = store.read_manifest()
    if m.get("format") not in FORMATS_READ:
        raise StudyError(f"{store.manifest_path}: not a Monte Carlo study manifest "
                         f"(format {m.get('format')!r})")
    if m.get("study_sha256") != study.sha256:
        raise StudyError(
            f"{store.out}: made by a different study file (sha256 "
            f"{str(m.get('study_sha256'))[:12]}... of {m.get('study_file')}, "
            f"{study.source} has {study.sha256[:12]}...); refusing to resume")
    check_plugins(store.out, m.get("plugins"), study.laws)
    was, now = m.get("environment_plugin"), environment_plugin(study)
    if isinstance(was, dict) and now is not None and was.get("sha256") != now["sha256"]:
        raise StudyError(f"{store.out}: made with another environment file ({was.get('file')}, now "
                         f"{now['file']}); refusing to resume")
    if study.trials_override is None and isinstance(m.get("trials"), int):
        # resuming without --trials: the count the study was started with
        study = dataclasses.replace(study, trials=m["trials"],
                                    trials_override=m.get("trials_override"))
    return study, m


def _check_model(store: Store, m: dict, files: ModelFiles | None) -> None:
    """A resumed study runs on the model it was started with (sha256 of its files)."""
    was = m.get("model")
    if isinstance(was, dict) and files is not None and (
            was.get("urdf_sha256"), was.get("sidecar_sha256")) != (files.urdf_sha256,
                                                                    files.sidecar_sha256):
        raise StudyError(f"{store.out}: made with another model ({was.get('urdf')}, sha256 "
                         f"{str(was.get('urdf_sha256'))[:12]}...; now {files.urdf}, "
                         f"{files.urdf_sha256[:12]}...); refusing to resume")


def _check_stored(store: Store, study: MonteCarloStudy) -> set[int]:
    """The stored trials; more than asked for is refused (the tables would drop them)."""
    stored = store.stored_trials()
    beyond = sum(1 for t in stored if t >= study.trials)
    if beyond:
        raise StudyError(f"{store.out}: already holds {len(stored)} trials, {beyond} of them "
                         f"numbered {study.trials} or more; --trials {study.trials} would "
                         f"leave them out of the tables: give --trials {max(stored) + 1} or "
                         "more (or no --trials)")
    return stored


def _executor(workers: int | None, scheduler: str | None, files, todo: int):
    if scheduler is not None:
        if files is None:
            raise StewartPinError("--scheduler needs a model loaded from files")
        return DaskExecutor(dask_client(scheduler))
    n = min(workers or default_workers(), max(todo, 1))
    if n == 1:
        return SerialExecutor()
    if files is None:
        raise StewartPinError("a model built without files (no urdf_path) runs the trials "
                              "only in this process: pass workers=1")
    return ProcessExecutor(n)


def run_montecarlo(study: MonteCarloStudy, out, *, model=None, workers: int | None = None,
                   scheduler: str | None = None, resume: bool = False, progress=None,
                   notify: Callable[[str], None] | None = None) -> MonteCarloRun:
    """Run ``study`` into the folder ``out``; return what was done.

    ``model``: the plant's model (:func:`stewart_pin.model.loading.load_model`; default the
    shipped one, loaded here); worker processes load the same files, checked by sha256.
    ``workers``: local worker processes (default
    :func:`~stewart_pin.montecarlo.executors.default_workers`; 1 runs in this process);
    ``scheduler``: the address of a Dask distributed scheduler to run on instead.
    ``resume``: continue the study already in ``out``. ``progress``: an object with
    ``stage(name, total, unit, initial)``, ``update(n)``, ``close()`` and optionally
    ``note(text)`` (the cost estimate), or None. ``notify(text)``: one line for each
    stored chunk set aside (default: on stderr).
    """
    started = time.perf_counter()
    if workers is not None and workers < 1:
        raise StewartPinError(f"--workers must be at least 1, got {workers}")
    if scheduler is not None:
        check_scheduler_address(scheduler)
    store = Store(out, notify)
    existed = store.out.exists()
    try:
        store.out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise StewartPinError(f"{store.out}: cannot create the output folder "
                              f"({err.strerror or err})") from None
    try:
        with store.lock():
            return _run_locked(store, study, model, workers, scheduler, resume, progress,
                               started)
    except BaseException:
        if not existed and not store.holds_study():  # a failed start leaves nothing behind
            shutil.rmtree(store.out, ignore_errors=True)
        raise


def _run_locked(store, study, model, workers, scheduler, resume, progress, started):
    created, m = None, {}
    if resume:
        study, m = _check_resume(store, study)
        created = m.get("created")
    elif store.holds_study():
        raise StudyError(f"{store.out}: already holds a Monte Carlo study (manifest.json, "
                         "chunks/); pass --resume to continue it, or choose another --out")
    sm = model if model is not None else study.plant.load()
    files = ModelFiles.of(sm)
    _check_model(store, m, files)
    if resume:
        store.clean_temporaries()
        store.verify()
    stored = _check_stored(store, study)
    executor = _executor(workers, scheduler, files, study.trials - len(stored))
    try:
        # with vary tables each trial runs its own reference (stewart_pin.montecarlo.tasks)
        study = study.with_reference(None if study.varies else compute_reference(study, sm))
        runner = TrialRunner(study, sm, files)
        store.write_manifest(manifest(study, files, created))
        store.chunks.mkdir(exist_ok=True)
        if progress is not None:
            progress.stage("montecarlo", study.trials, "trial", initial=len(stored))
        try:
            _import_figures_meanwhile(executor)
            ran, set_aside = execute_trials(store, study, runner, executor, stored, progress), []
            for _ in range(2):  # chunks changed while running: set aside, run again
                moved = store.verify()
                if not moved:
                    break
                set_aside += moved
                ran += execute_trials(store, study, runner, executor, store.stored_trials(), None)
        finally:
            if progress is not None:
                progress.close()
    finally:
        executor.close()
    files_written, table, summary = build_outputs(store, study)
    warning = verdict_check_warning(table)
    if warning is not None:  # once per run, over every stored row
        store.notify(warning)
    return MonteCarloRun(store.out, study.trials, len(stored), ran,
                         time.perf_counter() - started, table, summary, files_written, set_aside)


def _import_figures_meanwhile(executor) -> None:
    """Import the figures' module (Matplotlib: some 0.4-0.7 s) on a thread of this process
    while the trials run in other processes, so that the outputs, built once the last trial
    is in, start without it (this process mostly waits for the workers meanwhile). Not for
    trials run in this process: the thread would only take their turns."""
    if isinstance(executor, SerialExecutor):
        return

    def load() -> None:
        import stewart_pin.montecarlo.plots  # noqa: F401

    threading.Thread(target=load, name="import figures", daemon=True).start()


def _pending(trials: int, done: set[int]) -> Iterator[int]:
    """The trials still to run, generated one at a time (never a list of all trials)."""
    return (i for i in range(trials) if i not in done)


def execute_trials(store: Store, study: MonteCarloStudy, runner, executor, done: set[int],
             progress) -> int:
    """Run the trials not in ``done`` on ``executor``, storing them as they complete."""
    remaining = study.trials - len(done)
    if remaining <= 0:
        return 0
    collector = _Collector(store, study.chunk_size, progress)
    note = getattr(progress, "note", None)
    estimate = _CostEstimate(remaining, executor.slots, note)
    try:
        for outcome in executor.map(runner, _pending(study.trials, done)):
            collector.add(outcome)
            estimate.add(outcome)
    finally:
        collector.flush()
    return collector.done


def build_outputs(store: Store | str | Path, study: MonteCarloStudy):
    """(Re)build the tables and figures from the chunks; return (files, table, summary).

    The chunks are checked against their checksums first; one that does not match is set
    aside (one line on stderr) and left out (run the study again with ``--resume``).
    """
    from stewart_pin.montecarlo.plots import boxplots, force_envelope

    store = store if isinstance(store, Store) else Store(store)
    store.verify()
    out = store.out
    rows = store.read_chunks(below=study.trials)
    missing = study.trials - rows["trial"].nunique()
    if missing > 0:
        store.notify(f"{out}: {missing} of {study.trials} trials are not stored; the tables "
                     "leave them out (continue with --resume)")
    table = rows[trial_columns(study)]
    files = {"trials.parquet": atomic_write(out / "trials.parquet",
                                            lambda p: table.to_parquet(p, index=False)),
             "trials.csv": write_csv(out / "trials.csv", table)}
    summary = summary_table(table, study.laws)
    files["summary.csv"] = write_csv(out / "summary.csv", summary)
    envelope = envelope_table(rows, study.laws, study.series_step, study.duration)
    files["envelope.csv"] = write_csv(out / "envelope.csv", envelope)
    fd_z = float(next(iter(study.cases.values())).Fd[2])
    files["boxplots.png"] = boxplots(table, study.laws, out / "boxplots.png", study.name)
    files["force_envelope.png"] = force_envelope(envelope, study.laws, out / "force_envelope.png",
                                                 reference=study.reference, Fd_z=fd_z,
                                                 title=study.name)
    if study.method == "sobol" and study.reference is not None and len(study.reference):
        from .plots import sobol_figure
        from .sobol import indices_table

        indices = indices_table(table, study.errors, study.base_samples, study.laws, study.seed,
                                float(study.reference[FORCE_Z].to_numpy()[-1]))
        files["sobol.csv"] = write_csv(out / "sobol.csv", indices)
        files["sobol.png"] = sobol_figure(indices, study.laws, out / "sobol.png", study.name)
    return files, table, summary
