"""``stewart-pin impedance STUDY --bandwidth-hz F --damping-ratio Z``: choose Eq. 4's
``Mx``, ``Bx``, ``Kx``.

Gives the impedance whose contact mode against the study's environment (its
linearization at its rest pose) has the bandwidth and damping ratio asked for on every
axis, ``Kx`` kept (``--kx``, default the case's own) and ``Mx`` no lighter than the plant's
own inertia at its home (the rule: :mod:`stewart_pin.control.impedance_choice`). Prints a
table per axis and the ``[impedance]`` lines to put in the study file; writes nothing.
"""

from __future__ import annotations

import argparse

from .progress import add_set_option
from .reference import STUDY_ARGUMENT, HelpFormatter, study_files_epilog


def register(sub) -> None:
    p = sub.add_parser(
        "impedance", help="choose Mx, Bx, Kx of Eq. 4 from a bandwidth and damping ratio",
        formatter_class=HelpFormatter,
        description="Choose the desired impedance of Eq. 4 for a study: on every axis, the "
                    "contact mode Mx s^2 + (Bx + Be) s + (Kx + Ke) against the study's "
                    "environment gets the bandwidth and damping ratio asked for, with Kx as "
                    "given (it sets the steady force Ke/(Kx + Ke) Fd) and Mx at least the "
                    "plant's own inertia at its home (where that floor holds, Kx is raised to "
                    "keep the bandwidth). Prints the [impedance] lines for the study file.",
        epilog="The rule: the docstring of stewart_pin.control.impedance_choice. "
               + study_files_epilog())
    p.add_argument("study", help=STUDY_ARGUMENT.format(example="paper"))
    p.add_argument("--bandwidth-hz", type=float, required=True,
                   help="natural frequency of the contact mode (Hz, > 0)")
    p.add_argument("--damping-ratio", type=float, required=True,
                   help="damping ratio of the contact mode (> 0; 1: critically damped)")
    p.add_argument("--kx", type=float, default=None,
                   help="Kx to keep, N/m and N m on every axis (default: the case's [impedance] Kx)")
    p.add_argument("--case", default=None,
                   help="the case whose environment and Kx are used (default: the first)")
    add_set_option(p)
    p.set_defaults(func=cmd_impedance)


def cmd_impedance(args: argparse.Namespace) -> int:
    import numpy as np
    import pandas as pd

    from stewart_pin.columns import AXES
    from stewart_pin.control.impedance_choice import choose_impedance
    from stewart_pin.errors import StudyError
    from stewart_pin.model.dynamics import TaskSpaceDynamics
    from stewart_pin.studies.catalogue import find_study
    from stewart_pin.studies.reader import load_study

    study = load_study(find_study(args.study), args.overrides)
    try:
        case = study.cases[0] if args.case is None else study.case(args.case)
    except KeyError:
        raise StudyError(f"{study.path}: no case named {args.case!r}; the cases: "
                         f"{', '.join(c.name for c in study.cases)}") from None
    env = case.environment
    K, B = env.linearize(np.asarray(env.xe, float), np.zeros(6))
    inertia = np.diag(TaskSpaceDynamics(study.plant.load()).nominal_linearization().Mbar)
    try:
        choice = choose_impedance(args.bandwidth_hz, args.damping_ratio, np.diag(K), np.diag(B),
                                  inertia, case.impedance.Kx if args.kx is None else args.kx)
    except ValueError as err:
        raise StudyError(f"impedance: {err}") from None
    imp, poles = choice.impedance, choice.contact_poles()
    table = pd.DataFrame({"axis": AXES, "plant_inertia": inertia, "Ke": choice.Ke, "Be": choice.Be,
                          "Mx": imp.Mx, "Bx": imp.Bx, "Kx": imp.Kx,
                          "Mx_is_plant": np.where(choice.floored, "yes", "no"),
                          "poles_per_s": [f"{p[0]:.4g}, {p[1]:.4g}" for p in poles]})
    print(f"case {case.name}: contact mode {choice.bandwidth_hz:g} Hz, damping ratio "
          f"{choice.damping_ratio:g}, against the environment at its rest pose")
    print(table.to_string(index=False, float_format=lambda v: f"{v:.6g}"))
    share = choice.Ke / (imp.Kx + choice.Ke)
    print(f"steady contact force along z: {share[2]:.4g} Fd_z (Ke / (Kx + Ke))\n")
    print(choice.snippet(), end="")
    return 0
