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

from .progress import Progress, add_set_option
from .reference import STUDY_ARGUMENT, HelpFormatter, study_files_epilog


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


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
                   help="continue the study already in --out (same study file)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    add_set_option(p)
    p.set_defaults(func=cmd_montecarlo)


def cmd_montecarlo(args: argparse.Namespace) -> int:
    from stewart_pin.montecarlo import check_scheduler_address, load_montecarlo, run_montecarlo, summary_text
    from stewart_pin.studies.shipped import find_study

    study = load_montecarlo(find_study(args.study), trials=args.trials, overrides=args.overrides)
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)  # at once, before the model loads
    sm = study.plant.load()
    try:
        run = run_montecarlo(study, args.out, model=sm, workers=args.workers,
                             scheduler=args.scheduler, resume=args.resume,
                             progress=_Progress(args.quiet))
    except KeyboardInterrupt:
        if any((args.out / "chunks").glob("chunk-*.parquet")):
            print(f"stewart-pin: the finished trials are saved in {args.out}/chunks; "
                  f"continue with --resume", file=sys.stderr)
        raise
    print(summary_text(run, study.laws))
    what = f"{run.ran} trials run"
    if run.resumed:
        what += f", {run.resumed} already done"
    print(f"\n{study.name}: {run.trials} trials x {len(study.laws)} laws ({what}) in "
          f"{run.wall_time_s:.1f} s; outputs in {run.out}/")
    return 0
