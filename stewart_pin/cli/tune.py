"""``stewart-pin tune STUDY.toml --case NAME``: the gains of Eq. 12 (or the integral baseline's
``rho``) for one case of a study.

Screens a grid of gains on the linearized loop (python-control, the loop as sampled, with
each gain doubled as a margin), simulates the admissible ones against the exact-model
reference and picks, of those that hold about as close to it as the closest, the one whose
slowest mode decays fastest (the rule:
:mod:`stewart_pin.studies.tuning`). Prints the chosen gains as a study-file snippet and writes
``tuning.csv`` (every candidate) and ``snippet.toml`` into the output folder (default
``./stewart-pin-out/STUDY_NAME-tune-CASE``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .progress import DEFAULT_OUT, Progress, add_set_option
from .reference import STUDY_ARGUMENT, HelpFormatter, study_files_epilog


def register(sub) -> None:
    p = sub.add_parser(
        "tune", help="gains of Eq. 12 for one case of a study (linear screen + simulation)",
        formatter_class=HelpFormatter,
        description="Find the gains Gp and GI of Eq. 12 for one Eq. 13 case of a study file, in "
                    "any reading of Eq. 12: a grid of Gp |Fd| and GI |Fd| of both signs is screened "
                    "on the linearized loop as sampled (stable with the gains, with Gp doubled and "
                    "with GI doubled), the admissible candidates are simulated beside the exact-model "
                    "reference (Eq. 9) on the same task, and of those whose final wrench is within 1 % "
                    "of the reference's and which settle, those within 1 % of the smallest RMS force "
                    "difference to the reference are ties, and of them the one whose linear loop's "
                    "slowest mode decays fastest is chosen. For an eq10_integral or eq9_integral case "
                    "(the integral laws) the same rule tunes its one gain, [integral] rho, with rho "
                    "doubled as the margin. The design rules read the environment the controller "
                    "believes ([environment.believed]); the screens and the simulations are of the "
                    "plant, which feels the true one; --believed-ke judges every candidate over a "
                    "range of the plant's stiffness (the worst case).",
        epilog="The rule: the docstring of stewart_pin.studies.tuning. " + study_files_epilog())
    p.add_argument("study", help=STUDY_ARGUMENT.format(example="paper"))
    p.add_argument("--case", required=True,
                   help="the name of the Eq. 13 (or eq10_integral, eq9_integral) case to tune, or of a "
                        "case whose law of one's own declares tunable options")
    p.add_argument("--believed-ke", nargs=2, type=float, metavar=("LOW", "HIGH"), default=None,
                   help="design for a believed range of the environment's stiffness (N/m): each candidate "
                        "is judged on the plant at --points stiffnesses log-spaced from LOW to HIGH (every "
                        "stiffness of the environment scaled alike), the controller's design staying at its "
                        "believed value; its verdict is the worst case over them (stable at every point, "
                        "holding at every point, its distance and RMS difference to the reference the "
                        "largest)")
    p.add_argument("--points", type=int, default=5, metavar="N",
                   help="the stiffnesses of --believed-ke's range, ends included (default: 5)")
    p.add_argument("--out", type=Path, default=None,
                   help=f"output folder (default: ./{DEFAULT_OUT}/STUDY_NAME-tune-CASE)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    add_set_option(p)
    p.set_defaults(func=cmd_tune)


def cmd_tune(args: argparse.Namespace) -> int:
    from stewart_pin.analysis.stability import NO_EQUILIBRIUM_IN_REACH
    from stewart_pin.outputs.export import OutputFolder, safe_name, write_csv, write_text
    from stewart_pin.studies.catalogue import find_study
    from stewart_pin.studies.reader import load_study
    from stewart_pin.studies.tuning import TIE_PCT, tune

    from .main import EXIT_CASES_FAILED

    started = time.perf_counter()
    study = load_study(find_study(args.study), args.overrides)
    out = args.out if args.out is not None else (
        DEFAULT_OUT / f"{safe_name(study.name, 'study name')}-tune-{safe_name(args.case, 'case name')}")
    folder = OutputFolder(out)  # checked before anything runs
    progress = Progress(args.quiet)
    progress.stage("tune", 1, "step")
    last = [0]

    def advance(done: int, total: int) -> None:
        if progress.total != total:  # the grid's size is known as the screen runs
            progress.retotal(total)
        progress.update(done - last[0])
        last[0] = done

    try:
        result = tune(study, args.case, study.plant.load(), progress=advance,
                      believed_ke=None if args.believed_ke is None else tuple(args.believed_ke),
                      points=args.points)
        write_csv(folder.path / "tuning.csv", result.table)
        write_text(folder.path / "snippet.toml", result.snippet())
    except BaseException:
        folder.discard()
        raise
    finally:
        progress.close()
    folder.commit()
    table = result.table
    held = table[table["rank"].notna()].sort_values("rank")
    print(f"{len(table)} candidates, {int(table.admissible.sum())} admissible on the linear loop, "
          f"{len(held)} hold (grid scale {result.scale:.6g})")
    if result.plant_ke:
        print("each candidate judged on the plant's stiffness Ke = "
              + ", ".join(f"{k:.4g}" for k in result.plant_ke) + " N/m (the worst case; the controller's "
              "design at its believed value)")
    unreachable = table[table.reason.fillna("").astype(str).str.startswith(NO_EQUILIBRIUM_IN_REACH)]
    if len(unreachable):
        print(f"{len(unreachable)} candidates without a verdict: {unreachable.reason.iloc[0]}")
    if not held.empty:
        gains = list(result.options) or (["rho"] if "rho" in table.columns else ["gp_times_fd", "gi_times_fd"])
        print("the candidates that hold, in the order of choice (those within "
              f"{TIE_PCT:g} % of the smallest RMS difference first, by their slowest mode):")
        print(held.head(10)[["rank", *gains, "linear_max_real_pole_per_s",
                             "final_to_reference_pct", "rms_force_diff_to_reference_N"]]
              .to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print()
    print(result.snippet(), end="")
    print(f"\ntuned in {time.perf_counter() - started:.1f} s; outputs in {out}/")
    if result.best is None:
        print(f"stewart-pin: no candidate gains hold for case {args.case!r}; the candidates are in "
              f"{out / 'tuning.csv'}", file=sys.stderr)
        return EXIT_CASES_FAILED
    return 0
