"""``stewart-pin simulate STUDY.toml`` and ``stewart-pin paper``: closed-loop studies.

Both run every case of a study file (:mod:`stewart_pin.studies.reader`) and write into the output
folder: ``timeseries.csv`` (all cases, a ``case`` column), ``metrics.csv`` (one row per
case), ``fig3_motion.png``, ``fig4_force.png``, ``fig5_leg_force.png``,
``fig6_stiffness.png``, ``fig_claim_f.png``, ``claims.md`` and ``study.json`` (every
setting the run used, defaults included, the model, the versions). ``--out`` defaults to
``./stewart-pin-out/STUDY_NAME``. The folder is checked before the first case and written
whole at the end (:class:`~stewart_pin.outputs.export.OutputFolder`). Interrupted (Ctrl-C), a run
writes the outputs of the cases it finished, marked as interrupted, before it stops.
Exit codes: 0 every case ended ok; 1 bad input; 2 usage; 3 the run finished but a case
(not marked ``may_fail`` in the study) did not end ok or ended ok with a linearly unstable
loop; 130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .progress import DEFAULT_OUT, Progress, add_point_option, add_set_option
from .reference import STUDY_ARGUMENT, HelpFormatter, reference_page, study_files_epilog


def register(sub) -> None:
    sim = sub.add_parser("simulate", help="run a closed-loop study file",
                         formatter_class=HelpFormatter,
                         description="Run every case of a study file (TOML) in closed loop on the "
                                     "Pinocchio plant and write tables, figures and the claims report.",
                         epilog=study_files_epilog())
    sim.add_argument("study", help=STUDY_ARGUMENT.format(example="paper"))
    _common(sim)
    add_point_option(sim)
    sim.add_argument("--resume", action="store_true",
                     help="continue the sweep already in --out (a sweep file: points that "
                          "finished are not run again)")
    sim.set_defaults(func=cmd_simulate)
    paper = sub.add_parser("paper", help="reproduce the paper's Section 4 (the shipped study 'paper')",
                           formatter_class=HelpFormatter,
                           description="Run the shipped study 'paper' (studies/paper.toml): the "
                                       "cases of the paper's Section 4 (Figs. 3-6) and of its claim "
                                       "(f), and judge the claims (a)-(f). Like 'stewart-pin simulate "
                                       "paper'.",
                           epilog=f"The paper restated: {reference_page('paper.md')} ; "
                                  + study_files_epilog())
    paper.add_argument("--press-down", action="store_true",
                       help="run the shipped study 'paper_press_down' instead (the tip presses down)")
    _common(paper)
    paper.set_defaults(func=cmd_paper)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=None,
                   help=f"output folder (default: ./{DEFAULT_OUT}/STUDY_NAME)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    add_set_option(p)


def cmd_simulate(args: argparse.Namespace) -> int:
    from stewart_pin.errors import StudyError
    from stewart_pin.outputs.export import safe_name
    from stewart_pin.studies.catalogue import find_study
    from stewart_pin.studies.reader import load_study

    from .main import EXIT_CASES_FAILED
    from .sweep import is_sweep, print_table, run_sweep

    path = find_study(args.study)
    if args.point is not None or not is_sweep(path):
        if args.resume:
            raise StudyError(f"{path}: --resume continues a sweep (a study file with [sweep]); "
                             "a study runs whole each time")
        study = load_study(path, args.overrides, args.point)
        if "montecarlo" in study.extensions:  # one file per study: its Monte Carlo runs apart
            print(f"stewart-pin: [montecarlo] is not run by simulate (stewart-pin montecarlo "
                  f"{args.study} --out DIR runs it)", file=sys.stderr)
        return run_and_report(study, args.out, args.quiet)

    def load(index: int):
        return load_study(path, args.overrides, index)

    def run(study, folder: Path) -> str:
        code = run_and_report(study, folder, args.quiet, summary=False)
        return "ok" if code == 0 else "cases_failed"

    out = args.out if args.out is not None else DEFAULT_OUT / safe_name(load(0).name, "study name")
    statuses = run_sweep("simulate", path, args.overrides, out, load, run, resume=args.resume,
                         quiet=args.quiet)
    print_table(out)
    return EXIT_CASES_FAILED if "cases_failed" in statuses else 0


def cmd_paper(args: argparse.Namespace) -> int:
    from stewart_pin.studies.reader import load_study, study_path

    return run_and_report(load_study(study_path("paper_press_down" if args.press_down else "paper"),
                                     args.overrides), args.out, args.quiet, paper=True)


def run_and_report(study, out: Path | None, quiet: bool, summary: bool = True,
                   paper: bool = False) -> int:
    """Check the output folder, run every case, write the outputs whole, print a summary
    (``summary``: the metrics and claims; else the last line only). ``paper``: the figures
    carry the paper's figure numbers (``stewart-pin paper``), else the study's name.

    Returns 0 when every case ended ok, :data:`~stewart_pin.cli.main.EXIT_CASES_FAILED`
    when the run finished but a case not marked ``may_fail`` did not end ok or ended ok
    with a linearly unstable loop.
    """
    from stewart_pin.errors import PluginError
    from stewart_pin.outputs.export import OutputFolder, safe_name
    from stewart_pin.outputs.report import linearly_unstable, write_result_outputs, write_study_report
    from stewart_pin.studies.run import PluginStopped, StudyInterrupted, run_study, total_samples

    from .main import EXIT_CASES_FAILED

    out = out if out is not None else DEFAULT_OUT / safe_name(study.name, "study name")
    folder = OutputFolder(out)  # checked before the first case: a bad path costs nothing
    progress = Progress(quiet)
    progress.stage("simulate", total_samples(study.cases), "sample")

    def finished(result) -> None:
        if not quiet and not progress.tty:
            print(f"case {result.case.name}: {result.status} ({result.wall_time_s:.1f} s)",
                  file=sys.stderr)

    try:  # the time series and figures are written while the reruns run
        run = run_study(study, study.plant.load(), progress=progress.update, on_case=finished,
                        meanwhile=lambda run: write_result_outputs(run, folder.path, paper))
    except StudyInterrupted as stop:  # keep what finished, marked as interrupted
        progress.close()
        write_study_report(stop.run, folder.path, paper=paper)
        folder.commit()
        print(f"stewart-pin: interrupted; the {len(stop.run.results)} finished cases are "
              f"written to {out}/ (marked interrupted in study.json and claims.md)", file=sys.stderr)
        raise
    except PluginStopped as stop:  # a law of one's own failed: keep what finished, then the error
        progress.close()
        write_study_report(stop.run, folder.path)
        folder.commit()
        raise PluginError(f"{stop}; the {len(stop.run.results)} finished cases are written to {out}/") from None
    except BaseException:
        folder.discard()
        raise
    finally:
        progress.close()
    text = write_study_report(run, folder.path, results_written=True, paper=paper)
    folder.commit()
    if summary:
        print(text + "\n")
    failed = [r.case.name for r in run.results if r.status != "ok" and not r.case.may_fail]
    unstable = set(linearly_unstable(run.metrics))
    unstable_ok = [r.case.name for r in run.results
                   if r.status == "ok" and r.case.name in unstable and not r.case.may_fail]
    print(f"{len(run.results)} cases in {run.wall_time_s:.1f} s; outputs in {out}/")
    if failed:
        print(f"stewart-pin: {len(failed)} case(s) did not end ok: {', '.join(failed)}",
              file=sys.stderr)
    if unstable_ok:
        print(f"stewart-pin: {len(unstable_ok)} case(s) ended ok but their linear loop is "
              f"unstable: {', '.join(unstable_ok)}", file=sys.stderr)
    if failed or unstable_ok:
        return EXIT_CASES_FAILED
    return 0
