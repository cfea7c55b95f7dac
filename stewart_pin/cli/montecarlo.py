"""``stewart-pin montecarlo STUDY.toml --out DIR``: a Monte Carlo parameter-error study.

Runs ``[montecarlo] trials`` trials of drawn estimates, every law of the study with each,
on local worker processes (``--workers N``, default all cores) or on an existing Dask
distributed cluster (``--scheduler ADDRESS``), storing the finished trials in chunks as
they come, and writes ``trials.parquet``, ``trials.csv``, ``summary.csv``,
``envelope.csv``, ``boxplots.png`` and ``force_envelope.png`` into ``DIR``. ``--resume``
continues a study that was stopped (``--resume --trials N`` with fewer trials than are
already stored is refused); ``--trials N`` overrides the file's trial count. After the
first trials it prints its cost estimate (time per trial, estimated total) on stderr. The
format of the study file and of the outputs: :mod:`stewart_pin.montecarlo`; the size
limits: ``docs/limits.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .progress import Progress, add_point_option, add_set_option, integer_at_least
from .reference import STUDY_ARGUMENT, HelpFormatter, study_files_epilog

_positive_int = integer_at_least(1)


class _Progress(Progress):
    """:class:`Progress` that also prints the runner's notes (the cost estimate)."""

    def note(self, text: str) -> None:
        if not self.quiet:
            if self.bar is not None:
                self.bar.write(text, file=self.stream)
            else:
                print(text, file=self.stream, flush=True)


def register(sub) -> None:
    p = sub.add_parser(
        "montecarlo", help="run a Monte Carlo parameter-error study",
        formatter_class=HelpFormatter,
        description="Run a Monte Carlo study file (TOML with a [montecarlo] section): every "
                    "trial draws the controller's estimates from the file's error "
                    "distributions and runs every law with them. Finished trials are stored "
                    "as they come; --resume continues a stopped study.",
        epilog=study_files_epilog())
    p.add_argument("study", help=STUDY_ARGUMENT.format(example="mass_errors"))
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--trials", type=_positive_int, default=None,
                   help="number of trials (overrides [montecarlo] trials)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_positive_int, default=None,
                       help="local worker processes (default: all cores)")
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="run on an existing Dask distributed cluster, e.g. tcp://host:8786")
    p.add_argument("--resume", action="store_true",
                   help="continue the study (or the sweep) already in --out (same study file)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    add_set_option(p)
    add_point_option(p)
    p.set_defaults(func=cmd_montecarlo)


def cmd_montecarlo(args: argparse.Namespace) -> int:
    from stewart_pin.montecarlo import Store, check_scheduler_address, load_montecarlo
    from stewart_pin.studies.catalogue import find_study

    from .main import EXIT_ERROR
    from .sweep import is_sweep, print_table, run_sweep

    path = find_study(args.study)
    if args.point is not None or not is_sweep(path):
        study = load_montecarlo(path, trials=args.trials, overrides=args.overrides, point=args.point)
        if args.scheduler is not None:
            check_scheduler_address(args.scheduler)  # at once, before the model loads
        return _run(study, args.out, study.plant.load(), args, args.resume)
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)

    def load(index: int):
        return load_montecarlo(path, trials=args.trials, overrides=args.overrides, point=index)

    plants: dict = {}  # each point's plant, loaded once

    def run(study, folder: Path) -> str:
        if study.plant not in plants:
            plants[study.plant] = study.plant.load()
        code = _run(study, folder, plants[study.plant], args, Store(folder).holds_study(), summary=False)
        return "ok" if code == 0 else "law_error"

    statuses = run_sweep("montecarlo", path, args.overrides, args.out, load, run, resume=args.resume,
                         quiet=args.quiet, trials=args.trials)
    print_table(args.out)
    return EXIT_ERROR if "law_error" in statuses else 0


def _run(study, out: Path, sm, args: argparse.Namespace, resume: bool, summary: bool = True) -> int:
    """Run one Monte Carlo study into ``out`` and print what it did; return the exit code:
    :data:`~stewart_pin.cli.main.EXIT_ERROR` when a law could not run in any trial (every
    one of its trials ended in ``error``; the outputs, its rows included, are written), else 0."""
    from stewart_pin.montecarlo import run_montecarlo, summary_text
    from stewart_pin.montecarlo.summaries import laws_that_could_not_run

    from .main import EXIT_ERROR

    try:
        run = run_montecarlo(study, out, model=sm, workers=args.workers,
                             scheduler=args.scheduler, resume=resume,
                             progress=_Progress(args.quiet))
    except KeyboardInterrupt:
        if any((out / "chunks").glob("chunk-*.parquet")):
            print(f"stewart-pin: the finished trials are saved in {out}/chunks; "
                  f"continue with --resume", file=sys.stderr)
        raise
    if summary:
        print(summary_text(run, study.laws) + "\n")
    what = f"{run.ran} trials run"
    if run.resumed:
        what += f", {run.resumed} already done"
    print(f"{study.name}: {run.trials} trials x {len(study.laws)} laws ({what}) in "
          f"{run.wall_time_s:.1f} s; outputs in {run.out}/")
    broken = laws_that_could_not_run(run.table, study.laws)
    for law, n, reason in broken:
        print(f"stewart-pin: error: law {law} could not run: all {n} of its trials ended in "
              f"error (first: {reason})", file=sys.stderr)
    return EXIT_ERROR if broken else 0
