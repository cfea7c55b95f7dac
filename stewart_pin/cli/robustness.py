"""``stewart-pin robustness [STUDY ...] [--montecarlo DIR ...]``: the findings report.

Runs every case of each study file (a *condition*: e.g. studies/asymmetric_wrench.toml,
studies/rotated_start.toml; a sweep file gives one condition per point), its steady state
and its sensitivity to the start, reads the output folders of ``stewart-pin montecarlo``
given with ``--montecarlo`` (a study's folder, or a sweep's: its points' folders), and writes
``findings.md`` (the verdict table laws x conditions, the paper's claims per condition and
Eq. 13 reading, the Monte Carlo shares and each law's boundary; for folders of random tasks,
per law, the share of trials that hold, the share whose floor of leg sensing exceeds 1 % and
the share that holds among the others), the tables as CSV and the figures
(``boundaries.png``, ``tasks.png``, ``floor.png``) into the output folder
(:mod:`stewart_pin.robustness.findings`, its rules); it prints the verdicts and the shares of
the random tasks.
``--out`` defaults to ``./stewart-pin-out/robustness``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .progress import DEFAULT_OUT, Progress
from .reference import STUDY_ARGUMENT, HelpFormatter, study_files_epilog


def register(sub) -> None:
    p = sub.add_parser(
        "robustness", help="findings report: where each law holds",
        formatter_class=HelpFormatter,
        description="Run each study file as a condition (every case, its equilibrium and linear "
                    "verdict, its sensitivity to the start), read Monte Carlo output folders, "
                    "and write findings.md with the verdict of every law in every condition "
                    "and each law's boundary; for folders of random tasks, the share of trials "
                    "each law holds, and the shares above and below the floor of leg sensing "
                    "(where an ideal law that reads only leg lengths settles).",
        epilog=study_files_epilog())
    p.add_argument("studies", nargs="*", metavar="STUDY",
                   help="the conditions: each a " + STUDY_ARGUMENT.format(example="asymmetric_wrench")
                        + "; a sweep file gives one condition per point")
    p.add_argument("--montecarlo", type=Path, nargs="*", default=[], metavar="DIR",
                   help="output folders of 'stewart-pin montecarlo' (for the boundaries): a "
                        "study's folder, or a sweep's (its points)")
    p.add_argument("--out", type=Path, default=None,
                   help=f"output folder (default: ./{DEFAULT_OUT}/robustness)")
    p.add_argument("--no-sensitivity", action="store_true",
                   help="skip the reruns from a perturbed start (halves the time)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=cmd_robustness)


def montecarlo_folders(folder: Path) -> list[Path]:
    """The Monte Carlo output folders ``folder`` names: itself, or the points of a sweep of
    ``stewart-pin montecarlo`` (every point must have run)."""
    import json

    from stewart_pin.errors import StudyError

    from .sweep import MANIFEST

    if (folder / "manifest.json").is_file():
        return [folder]
    if not (folder / MANIFEST).is_file():
        raise StudyError(f"{folder}: not a Monte Carlo output folder nor a sweep of them (no "
                         f"manifest.json, no {MANIFEST})")
    sweep = json.loads((folder / MANIFEST).read_text())
    if sweep.get("command") != "montecarlo":
        raise StudyError(f"{folder}: a sweep of 'stewart-pin {sweep.get('command')}', not of "
                         "Monte Carlo studies")
    points = [folder / p["folder"] for p in sweep.get("points", [])]
    missing = [p.name for p in points if not (p / "manifest.json").is_file()]
    if missing:
        raise StudyError(f"{folder}: {len(missing)} point(s) have not run ({missing[0]}, ...); "
                         "continue the sweep with --resume")
    return points


TASK_SHARES = ("share_holds", "share_floor_above_1pct", "share_holds_floor_below_1pct",
               "fails_floor_below_1pct", "holds_floor_above_1pct")
"""The columns of ``tasks.csv`` the command prints per study and law."""


def condition_studies(path: Path) -> list:
    """The conditions a study file gives: its study, or one per point of a sweep file, each
    named ``NAME/FOLDER`` after the point (``environment_stiffness/00-Ke=10000``) so that the verdict
    table tells them apart."""
    import dataclasses

    from stewart_pin.studies.reader import load_study, read_toml
    from stewart_pin.studies.sweep import sweep_of

    sweep = sweep_of(read_toml(path)[0], str(path))
    if sweep is None:
        return [load_study(path)]
    studies = []
    for point in sweep.points():
        study = load_study(path, point=point.index)
        studies.append(dataclasses.replace(study, name=f"{study.name}/{point.folder}"))
    return studies


def _print_tasks(path: Path) -> None:
    """Per study and law, the shares of ``tasks.csv`` (:data:`TASK_SHARES`), if there is one."""
    if not path.is_file():
        return
    import pandas as pd

    tasks = pd.read_csv(path)
    shown = ["study", "law", "trials"] + [c for c in TASK_SHARES if c in tasks]
    print(tasks[shown].to_string(index=False, float_format=lambda v: f"{v:.3f}"))


def cmd_robustness(args: argparse.Namespace) -> int:
    from stewart_pin.errors import StudyError
    from stewart_pin.model.source import PAPER
    from stewart_pin.outputs.export import OutputFolder
    from stewart_pin.robustness.findings import write_findings
    from stewart_pin.studies.catalogue import find_study
    from stewart_pin.studies.run import total_samples

    started = time.perf_counter()
    if not args.studies and not args.montecarlo:
        raise StudyError("robustness needs study files or --montecarlo folders (or both)")
    studies = [s for p in args.studies for s in condition_studies(find_study(p))]
    folders = [f for d in args.montecarlo for f in montecarlo_folders(d)]
    plants = {s.plant for s in studies} or {PAPER}
    if len(plants) > 1:
        raise StudyError("robustness: the study files name different [plant]s; give studies of one manipulator")
    out = args.out if args.out is not None else DEFAULT_OUT / "robustness"
    folder = OutputFolder(out)
    progress = Progress(args.quiet)
    progress.stage("simulate", sum(total_samples(s.cases) for s in studies), "sample")
    try:
        verdicts = write_findings(studies, folders, folder.path, plants.pop().load(),
                                  not args.no_sensitivity, progress.update)
    except BaseException:
        folder.discard()
        raise
    finally:
        progress.close()
    folder.commit()
    if len(verdicts):
        print(verdicts.pivot_table(index="law", columns="condition", values="verdict",
                                   aggfunc="first", sort=False).to_string())
    _print_tasks(Path(out) / "tasks.csv")
    print(f"\n{len(studies)} conditions in {time.perf_counter() - started:.1f} s; "
          f"findings in {out}/findings.md")
    return 0
