"""``stewart-pin stability STUDY.toml``: stability of the linearized closed loops.

Linearizes the closed loop of every case of a study file (python-control) and writes
``stability.csv``, ``poles.csv`` and ``report.md`` into the output folder; with a
``[stability]`` section in the file it also sweeps one Eq. 13 case over mass estimates and
gains and writes ``stability_map.csv``, ``map_agreement.csv`` and ``stability_map.png``
(:mod:`stewart_pin.stability_report`). ``--out`` defaults to
``./stewart-pin-out/STUDY_NAME-stability``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

DEFAULT_OUT = Path("stewart-pin-out")

STAGES = {"cases": ("linearize", "case"), "map": ("stability map", "point"),
          "simulate": ("simulate", "run")}


def register(sub) -> None:
    p = sub.add_parser(
        "stability", help="stability of the linearized closed loops (python-control)",
        description="Linearize the closed loop of every case of a study file about its "
                    "equilibrium in contact and write its poles and verdict (stable when every "
                    "pole's real part is < 0). With a [stability] section in the file, also "
                    "sweep one Eq. 13 case over mass estimates and gains (a stability map) and "
                    "check some points by simulation.")
    p.add_argument("study", type=Path, help="study file (TOML), e.g. studies/stability_map.toml")
    p.add_argument("--out", type=Path, default=None,
                   help=f"output folder (default: ./{DEFAULT_OUT}/STUDY_NAME-stability)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=cmd_stability)


class _Progress:
    """A tqdm bar per stage on a terminal; otherwise a line every ~10 % of a stage."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.tty = sys.stderr.isatty()
        self.bar = None
        self.name, self.unit = "", ""
        self.total = self.done = self.next_line = 0
        self.started = 0.0

    def stage(self, name: str, total: int) -> None:
        self.close()
        self.name, self.unit = STAGES.get(name, (name, "item"))
        self.total, self.done = int(total), 0
        self.started = time.perf_counter()
        self.next_line = max(1, self.total // 10)
        if self.quiet or self.total == 0:
            return
        if self.tty:
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, unit=self.unit, desc=self.name, file=sys.stderr,
                            dynamic_ncols=True)

    def update(self, n: int) -> None:
        self.done += n
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.update(n)
            return
        if self.name == "linearize" or self.done < self.next_line:
            return
        step = max(1, self.total // 10)
        while self.next_line <= self.done:
            self.next_line += step
        elapsed = time.perf_counter() - self.started
        print(f"{self.name}: {self.done}/{self.total} {self.unit}s "
              f"({100.0 * self.done / max(self.total, 1):.0f} %, {elapsed:.1f} s)",
              file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def cmd_stability(args: argparse.Namespace) -> int:
    from stewart_pin.studies import load_study
    from stewart_pin.stability_report import parse_stability_settings, write_stability_report

    started = time.perf_counter()
    study = load_study(args.study)
    # every setting checked before anything runs or is written
    settings = parse_stability_settings(study.extensions.get("stability"), study, str(args.study))
    out = args.out if args.out is not None else DEFAULT_OUT / f"{study.name}-stability"

    from stewart_pin.model import load_model

    sm = load_model()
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
