"""``stewart-pin simulate STUDY.toml`` and ``stewart-pin paper``: closed-loop studies.

Both run every case of a study file (:mod:`stewart_pin.studies`) and write into the output
folder: ``timeseries.csv`` (all cases, a ``case`` column), ``metrics.csv`` (one row per
case), ``fig3_motion.png``, ``fig4_force.png``, ``fig5_leg_force.png``,
``fig6_stiffness.png``, ``claims.md`` and ``study.json`` (every setting the run used,
defaults included). ``--out`` defaults to ``./stewart-pin-out/STUDY_NAME``. Interrupted
(Ctrl-C), a run writes the outputs of the cases it finished before it stops.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .progress import DEFAULT_OUT, Progress


def register(sub) -> None:
    sim = sub.add_parser("simulate", help="run a closed-loop study file",
                         description="Run every case of a study file (TOML) in closed loop on the "
                                     "Pinocchio plant and write tables, figures and the claims report.",
                         epilog="Study-file format (every key, unit, default, range): docs/study-files.md")
    sim.add_argument("study", type=Path, help="study file (TOML), e.g. studies/paper.toml")
    _common(sim)
    sim.set_defaults(func=cmd_simulate)
    paper = sub.add_parser("paper", help="reproduce the paper's Section 4 (studies/paper.toml)",
                           description="Run the shipped study studies/paper.toml: the four cases of "
                                       "the paper's Section 4 and the claims (a)-(f).",
                           epilog="The paper restated: docs/paper.md; study files: docs/study-files.md")
    paper.add_argument("--press-down", action="store_true",
                       help="run studies/paper_press_down.toml instead (the tip presses down)")
    _common(paper)
    paper.set_defaults(func=cmd_paper)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=None,
                   help=f"output folder (default: ./{DEFAULT_OUT}/STUDY_NAME)")
    p.add_argument("--quiet", action="store_true", help="no progress output")


def cmd_simulate(args: argparse.Namespace) -> int:
    from stewart_pin.studies import load_study

    return run_study(load_study(args.study), args.out, args.quiet)


def cmd_paper(args: argparse.Namespace) -> int:
    from stewart_pin.studies import load_study, study_path

    return run_study(load_study(study_path("paper_press_down" if args.press_down else "paper")),
                     args.out, args.quiet)


def run_study(study, out: Path | None, quiet: bool) -> int:
    """Run all cases of ``study``, write the outputs, print a summary; return 0."""
    from stewart_pin.model import load_model
    from stewart_pin.report import write_study_report
    from stewart_pin.simulation import run_case, samples_per_period

    out = out if out is not None else DEFAULT_OUT / study.name
    started = time.perf_counter()
    sm = load_model()
    total = sum(int(round(c.duration / (c.dt * samples_per_period(c)))) for c in study.cases)
    progress = Progress(quiet)
    progress.stage("simulate", total, "sample")
    results = []
    try:
        for case in study.cases:
            progress.describe(case.name)
            result = run_case(case, sm, progress=progress.update)
            results.append(result)
            if not quiet and not progress.tty:
                print(f"case {result.case.name}: {result.status} ({result.wall_time_s:.1f} s)",
                      file=sys.stderr)
    except KeyboardInterrupt:  # keep what finished: the report of the cases done
        progress.close()
        if results:
            write_study_report(study, results, out)
            print(f"stewart-pin: interrupted; the {len(results)} finished cases are written to "
                  f"{out}/", file=sys.stderr)
        raise
    finally:
        progress.close()
    summary = write_study_report(study, results, out)
    print(summary)
    print(f"\n{len(results)} cases in {time.perf_counter() - started:.1f} s; outputs in {out}/")
    return 0
