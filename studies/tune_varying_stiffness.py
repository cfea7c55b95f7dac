"""Tuning study for the gains Gp and GI of Eq. 12 (the varying-stiffness law, Eq. 13).

The paper gives no values; it says only that Gp works well inversely proportional to the
desired force and that GI removes the steady-state impedance error. This study searches,
for every reading of Eq. 12 (``error_space``: leg, task, normalized, projected), both push
directions (and, with ``--directions ... asymmetric``, an asymmetric wrench) and both signs, the
products ``Gp |Fd|`` and ``GI |Fd|`` on a grid, running Eq. 13 with the Table 1 estimates against the
exact-model reference (Eq. 9)
of the same push, 1 s, 1 kHz, and ranks the settled runs (ended ok, steady impedance
error below 5 N) by the RMS difference of the contact force to the reference; "with
margin" keeps only gains that still settle with Gp doubled.

Run: ``python studies/tune_varying_stiffness.py --out DIR`` (about two minutes on two
cores); it writes ``DIR/tuning.csv`` and prints the best gains for each direction.

What it found (run on this machine, 2026-12-12; ``studies/paper*.toml`` use the "with
margin" gains): pushing up (Fd_z = -500 N) only positive gains compensate; the RMS
difference keeps falling as the gains grow (80.3 N at ``Gp |Fd| = 400``,
``GI |Fd| = 2000``, the grid's edge) until the sampled loop stops settling; with margin,
``Gp |Fd| = 200``, ``GI |Fd| = 2000`` (93.7 N; Gp = 0.4 /N, GI = 4 /(N s) at 500 N).
Pressing down (Fd_z = +500 N) only negative gains compensate: with margin
``Gp |Fd| = -200``, ``GI |Fd| = -2000`` (33.0 N).

On an asymmetric wrench (run 2026-12-16, ``--readings normalized --directions asymmetric``, the
asymmetric wrench ``[40, -25, -500, 10, -6, 4]``): only positive gains settle (Gp |Fd| =
50 or 100 with GI |Fd| in 0..2000, and 10 with 0 or 500); best 77.4 N at ``Gp |Fd| = 100``,
``GI |Fd| = 500``, best with margin 91.6 N at ``50, 500``. But ``stewart-pin stability``
(studies/asymmetric_wrench.toml) puts the edge of the linear loop between 70 and 100 (a
pole at +20 1/s at 100/1000: the 1 s runs at 100 are "settled" only because 1 s is
short), so the study files use ``Gp |Fd| = 30``, ``GI |Fd| = 300``, whose doubled gain is
still linearly stable. The literal reading (``leg``) and ``task`` settle on that wrench
for no gain sign: their loop needs ``Gp_i dx_i > 0`` on every axis, and ``Fd_x > 0``,
``Fd_z < 0`` ask for opposite signs: of 96 gain pairs (``Gp |Fd|`` in +/-10 .. 400,
``GI |Fd|`` in +/-100 .. 2000, the same on every axis; ``stability.GainSweep`` about the
equilibrium) none gives a stable linear loop for ``leg`` or ``task``, 12 for
``normalized`` (``Gp |Fd|`` 10 to 50). On the paper's pushes (Fd along z only), ``normalized`` and
``projected`` are ``task`` on z alone with the sign of the push taken out (positive gains
in both directions).

Each reading on its own (run 2026-12-16, ``--readings R --directions push_up
press_down asymmetric``; a pair now also needs a stable linearized loop, and the grid of the
world-axis readings is divided by ``(J^T 1)_z = 4.6377``, :func:`grid_scale`): ``leg`` as
above (200 / 2000 and -200 / -2000 with margin; nothing settles on the asymmetric wrench);
``task`` 43.125 / 431.25 pushing up, -43.125 / -431.25 pressing down (the literal reading's runs,
93.7 N and 33.0 N), nothing on the asymmetric wrench; ``normalized`` 43.125 / 431.25 in all three
(asymmetric: 93.7 N, largest pole -6.67 1/s); ``projected`` 43.125 / 431.25 pushing up and
pressing down, nothing on the asymmetric wrench by the 5 N rule (linearly stable, but a steady
impedance error of 106-109 N in the lateral components it does not integrate). The study files
use 43.125 / 431.25 for every world-axis reading (the ``normalized`` files not rerun then,
``anchor_*_normalized``, ``anchor_mass_normalized``, ``stability_map_normalized``, keep the 30 / 300
they were run with).
"""

import argparse
import itertools
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from stewart_pin.analysis.metrics import metrics_table
from stewart_pin.analysis.stability import ClosedLoop, GainSweep, linear_verdict
from stewart_pin.control.laws import ImpedanceModel, diag6
from stewart_pin.control.varying_stiffness import ERROR_SPACES, VaryingStiffnessGains
from stewart_pin.errors import StewartPinError
from stewart_pin.model.loading import load_model
from stewart_pin.model.parameters import table1_estimates
from stewart_pin.simulation.case import Case, build_controller
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.simulation.environment import SpringDamper

GP_TIMES_FD = (-400.0, -200.0, -100.0, -50.0, -10.0, 10.0, 50.0, 100.0, 200.0, 400.0)
GI_TIMES_FD = (-2000.0, -1000.0, -500.0, 0.0, 500.0, 1000.0, 2000.0)
SETTLED_ERROR = 5.0
"""A run has settled when it ends ok with a steady impedance error below this (N) and its
linearized loop (about its equilibrium, as sampled) is stable."""


def grid_scale(sm, est, space: str) -> float:
    """The factor the grid of ``space`` is multiplied by: 1 for ``leg``; for the readings in
    world axes, ``1 / c`` with ``c = (J^T 1)_z`` (the sum of the z column of the leg Jacobian
    ``J`` at ``x0``, 4.6377 here): on a push along z the six leg errors are equal and
    ``e_x = J^T e`` is ``c`` times one of them, so the grid value ``g / c`` of those readings
    is the literal reading's ``g`` exactly (same loop on the paper's pushes)."""
    if space == "leg":
        return 1.0
    case = Case("scale", "eq13", ImpedanceModel.make(), SpringDamper.make(), [0, 0, -500.0, 0, 0, 0],
                1.0, "table1", est, gains=VaryingStiffnessGains(0.0, 0.0))
    J = np.linalg.inv(build_controller(case, sm).gains.J_inv)
    return 1.0 / float((J.T @ np.ones(6))[2])


def linear_stability(case, sm, sweep):
    """``(stable, largest real pole)`` of the case's loop as simulated; ``sweep`` (a
    :class:`GainSweep` of the reading and wrench, or None) makes it fast."""
    try:
        v = (sweep.verdicts(case.gains.Gp, case.gains.GI)[1] if sweep is not None
             else linear_verdict(case, sm))
        return bool(v.stable), float(v.max_real_pole)
    except StewartPinError:
        return False, float("nan")


DIRECTIONS = {"push_up": [0, 0, -500.0, 0, 0, 0], "press_down": [0, 0, 500.0, 0, 0, 0],
              "asymmetric": [40.0, -25.0, -500.0, 10.0, -6.0, 4.0]}
"""The desired wrenches tuned for (N, N m): the paper's two pushes and an asymmetric one."""


def tune(sm, imp, env, est, space, direction, Fd, duration) -> list[dict]:
    """Every gain pair of the grid for one reading and one desired wrench."""
    norm = float(np.linalg.norm(Fd[:3]))
    scale = grid_scale(sm, est, space)
    reference = run_case(Case("reference", "eq9", imp, env, Fd, duration), sm)
    rows, sweep = [], None
    for cp, ci in itertools.product(np.multiply(GP_TIMES_FD, scale), np.multiply(GI_TIMES_FD, scale)):
        gains = VaryingStiffnessGains(diag6(cp / norm), diag6(ci / norm), "filtered", 100.0, space)
        name = f"{space} {direction} Gp|Fd|={cp:.6g} GI|Fd|={ci:.6g}"
        case = Case(name.replace(".", "_"), "eq13", imp, env, Fd, duration, "table1", est, gains=gains)
        if sweep is None and ci != 0.0:
            try:
                sweep = GainSweep(ClosedLoop(case, sm))
            except StewartPinError:
                sweep = False  # no integral on every axis, or no equilibrium: point by point
        stable, pole = linear_stability(case, sm, sweep if ci != 0.0 and sweep else None)
        result = run_case(case, sm)
        m = metrics_table([reference, result], "reference").iloc[1].to_dict()
        rows.append({"error_space": space, "direction": direction, "Fd_z_N": Fd[2],
                     "gp_times_fd": cp, "gi_times_fd": ci, "linear_stable": stable,
                     "linear_max_real_pole_per_s": pole, **m})
        print(f"{name:50s} {m['status']:14s} rms to reference {m['rms_force_diff_to_reference_N']:9.2f} N"
              f"  steady impedance error {m['ss_impedance_error_N']:10.3g}  max Re s {pole:+.3g}",
              file=sys.stderr)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("tuning-out"), help="output folder")
    parser.add_argument("--duration", type=float, default=1.0, help="seconds per run")
    parser.add_argument("--readings", nargs="+", default=list(ERROR_SPACES), choices=ERROR_SPACES,
                        help="readings of Eq. 12 to tune (default: all)")
    parser.add_argument("--directions", nargs="+", default=["push_up", "press_down"],
                        choices=list(DIRECTIONS),
                        help="desired wrenches (default the paper's two pushes; 'asymmetric' is "
                             "[40, -25, -500, 10, -6, 4])")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    sm = load_model()
    imp, env, est = ImpedanceModel.make(), SpringDamper.make(), table1_estimates()
    rows = []
    for space in args.readings:
        for direction in args.directions:
            Fd = DIRECTIONS[direction]
            rows += tune(sm, imp, env, est, space, direction, np.array(Fd), args.duration)
    table = pd.DataFrame(rows)
    table["settled"] = ((table.status == "ok") & (table.ss_impedance_error_N < SETTLED_ERROR)
                        & table.linear_stable.astype(bool))
    # a margin: the gains must still settle with Gp doubled (the 1 kHz loop's edge is sharp)
    key = {(r.error_space, r.direction, round(r.gp_times_fd, 9), round(r.gi_times_fd, 9)): r.settled
           for r in table.itertuples()}
    table["settles_with_twice_gp"] = [key.get((r.error_space, r.direction, round(2 * r.gp_times_fd, 9),
                                               round(r.gi_times_fd, 9)), False) for r in table.itertuples()]
    table.to_csv(args.out / "tuning.csv", index=False)
    for (space, direction), group in table[table.settled].groupby(["error_space", "direction"]):
        direction = f"{space} {direction}"
        for label, rows in (("best", group), ("best with margin", group[group.settles_with_twice_gp])):
            if rows.empty:
                print(f"{direction}: no {label} gains")
                continue
            best = rows.sort_values("rms_force_diff_to_reference_N").iloc[0]
            print(f"{direction}: {label}: gp_times_fd = {best.gp_times_fd:.8g}, gi_times_fd = "
                  f"{best.gi_times_fd:.8g} (rms force difference to the reference "
                  f"{best.rms_force_diff_to_reference_N:.1f} N, steady impedance error "
                  f"{best.ss_impedance_error_N:.2f} N, overshoot {best.force_overshoot_pct:.1f} %, "
                  f"settling {best.settling_time_s:.3f} s, max Re s {best.linear_max_real_pole_per_s:+.2f} 1/s)")
    print(f"wrote {args.out / 'tuning.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
