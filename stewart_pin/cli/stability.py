"""``stewart-pin stability STUDY.toml``: stability of the linearized closed loops.

Linearizes the closed loop of every case of a study file (python-control) and writes
``stability.csv``, ``poles.csv`` and ``report.md`` into the output folder; with a
``[stability]`` section in the file it also sweeps one Eq. 13 case over anchor errors, mass
estimates and gains and writes ``stability_map.csv``, ``map_agreement.csv`` and ``stability_map.png``
(and ``stability_map_anchor.png`` when anchor errors are swept)
(:mod:`stewart_pin.outputs.stability_report`; the ``[stability]`` keys:
:mod:`stewart_pin.studies.stability_settings`; the size limits: ``docs/limits.md``). ``--out`` defaults to
``./stewart-pin-out/STUDY_NAME-stability``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .progress import DEFAULT_OUT, Progress, add_point_option, add_set_option
from .reference import STUDY_ARGUMENT, HelpFormatter, study_files_epilog

STAGES = {"cases": ("linearize", "case"), "map": ("stability map", "point"),
          "simulate": ("simulate", "run")}


def register(sub) -> None:
    p = sub.add_parser(
        "stability", help="stability of the linearized closed loops (python-control)",
        formatter_class=HelpFormatter,
        description="Linearize the closed loop of every case of a study file about its "
                    "equilibrium in contact and write its poles and verdict (stable when every "
                    "pole's real part is < 0). With a [stability] section in the file, also "
                    "sweep one Eq. 13 case over anchor errors, mass estimates and gains (a stability map) and "
                    "check some points by simulation.",
        epilog=study_files_epilog())
    p.add_argument("study", help=STUDY_ARGUMENT.format(example="stability_map"))
    p.add_argument("--out", type=Path, default=None,
                   help=f"output folder (default: ./{DEFAULT_OUT}/STUDY_NAME-stability)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    add_set_option(p)
    add_point_option(p)
    p.set_defaults(func=cmd_stability)


class _Progress(Progress):
    """:class:`Progress` with the report's stage keys shown by name and unit."""

    def stage(self, name: str, total: int, unit: str = "item", initial: int = 0) -> None:
        label, unit = STAGES.get(name, (name, unit))
        super().stage(label, total, unit, initial)


def cmd_stability(args: argparse.Namespace) -> int:
    from stewart_pin.outputs.stability_report import write_stability_report
    from stewart_pin.studies.catalogue import find_study
    from stewart_pin.studies.overrides import parse_overridden
    from stewart_pin.studies.reader import load_study, read_toml
    from stewart_pin.studies.stability_settings import parse_stability_settings
    from stewart_pin.studies.sweep import select_point

    started = time.perf_counter()
    path = find_study(args.study)
    study = load_study(path, args.overrides, args.point)
    # every setting checked before anything runs or is written; a bad --set is blamed
    source = str(path)
    data, overrides, labels, _ = select_point(read_toml(path)[0], source, args.overrides, args.point)
    settings = parse_overridden(data, overrides, source,
                                lambda d: parse_stability_settings(d.get("stability"), study, source), labels)
    out = args.out if args.out is not None else DEFAULT_OUT / f"{study.name}-stability"

    sm = study.plant.load()
    progress = _Progress(args.quiet)
    try:
        summary = write_stability_report(study, out, sm, progress=progress)
    finally:
        progress.close()
    print(summary)
    what = f"{len(study.cases)} cases linearized"
    if settings is not None:
        what += (f", {settings.grid_size} map points, {settings.simulated} simulated")
    print(f"\n{what} in {time.perf_counter() - started:.1f} s; outputs in {out}/")
    return 0
