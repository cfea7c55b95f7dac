"""Benchmark: a control law written in Python on the compiled plant.

Prints, measured in the same run, per simulated second of the paper's Eq. 10 case (Table 1
estimates, 1 kHz control, 1 ms RK4 step), the whole case each time (the law built included):

1. the built-in Eq. 10 on each compiled kernel (its C++ twin);
2. Eq. 10 written as a plug-in law (a class stepped once per control sample from the measured
   leg lengths, leg rates and wrench) on each compiled kernel: the C++ integrates the plant and
   calls the Python law once per sample; ratio to 1. (goal <= 3x);
3. the same law on the Python kernel; ratio of 3. to 2. (goal >= 10x);

and the largest difference of 2. from 1. relative to each column group's magnitude (the two
compute the same Eq. 10: rounding only). The kernels run in turns (best of ``--repeat``); the
machine's load averages (as ``uptime``) are printed first and last.

The law: by default :class:`Eq10`, written here from Eq. 10's equation on the public pieces a
law is given (``context``: the believed dynamics, Eq. 3's linearization at ``x0``, Eq. 4's
impedance, the desired wrench, ``x0``, the control period). ``--law FILE.py:CLASS`` times
another class of the same shape (``CLASS(context)``, ``step(m)`` returning six leg forces).
It is run through :class:`CallbackLaw`, this script's adapter to the simulator's law
interface (``compiled_step`` gives the compiled kernels their callable).

Run: ``python benchmarks/bench_plugin.py [--law FILE.py:CLASS] [--repeat N]``.
"""

import argparse
import copy
import dataclasses
import importlib.util
import os
import time
import types
from pathlib import Path

import numpy as np

from stewart_pin.control.believed import nominal_linearization
from stewart_pin.control.laws import CompiledConstants, ConstantStiffness, diag6
from stewart_pin.control.sensing import LegMeasurement
from stewart_pin.model.loading import load_model
from stewart_pin.simulation.case import believed_dynamics
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, study_path


class Eq10:
    r"""Eq. 10 from its equation: ``tau = Kv l_dot + Kp (l - l0) + Kf (Fe - Fd) - Dbar^-1 Fe +
    tau0`` with ``Kv = Dbar^-1 (Cbar - Mbar Mx^-1 Bx) J^-1``, ``Kp = Dbar^-1 (Gbar - Mbar
    Mx^-1 Kx) J^-1``, ``Kf = Dbar^-1 Mbar Mx^-1`` (Eq. 3's terms at ``x0``)."""

    def __init__(self, context):
        lin, imp = context.linearization, context.impedance
        Dinv, Jinv = np.linalg.inv(lin.Dbar), np.linalg.inv(lin.J)
        self.Kf = Dinv @ lin.Mbar @ np.diag(1.0 / imp.Mx)
        self.Kv = Dinv @ (lin.Cbar - lin.Mbar @ np.diag(imp.Bx / imp.Mx)) @ Jinv
        self.Kp = Dinv @ (lin.Gbar - lin.Mbar @ np.diag(imp.Kx / imp.Mx)) @ Jinv
        self.Dinv, self.tau0, self.Fd = Dinv, lin.tau0, context.Fd
        self.l0 = context.dynamics.kin.leg_lengths(context.x0)

    def step(self, m):
        return self.Kv @ m.ld + self.Kp @ (m.l - self.l0) + self.Kf @ (m.Fe - self.Fd) - self.Dinv @ m.Fe + self.tau0


def context_of(case, sm):
    """What a law is given: the believed dynamics and Eq. 3 at its ``x0``, Eq. 4, ``Fd``,
    ``x0``, the control period."""
    dyn = believed_dynamics(case, sm)
    return types.SimpleNamespace(dynamics=dyn, linearization=nominal_linearization(dyn), impedance=case.impedance,
                                 Fd=diag6(case.Fd), x0=dyn.kin.x0, period=case.period)


class CallbackLaw:
    """A memoryless user law (``CLASS(context)``, ``step(m)``) behind the simulator's law
    interface; on a compiled kernel its step is called back once per control sample."""

    needs_pose = False
    needs_true_acceleration = False

    def __init__(self, cls, case, sm):
        self.context = context_of(case, sm)
        self.law = cls(self.context)
        self.Kx = case.impedance.Kx

    def initial_state(self):
        return ConstantStiffness(self.Kx.copy())

    def step(self, state, m, ldd_true=None):
        return state, np.asarray(self.law.step(m), float)

    def stiffness(self, state):
        return state.stiffness

    def compiled_constants(self):
        return CompiledConstants("python", {"Kx": self.Kx, "period": self.context.period})

    def compiled_step(self, state):
        law, Kx = copy.deepcopy(self.law), np.array(self.Kx, float)

        def step(t, l, ld, Fe, x, xd):
            return np.concatenate([law.step(LegMeasurement(t, l, ld, Fe)), Kx])

        return step


def law_class(spec: str | None):
    """The class ``FILE.py:CLASS`` names (default: :class:`Eq10`)."""
    if spec is None:
        return Eq10
    path, _, name = spec.rpartition(":")
    module_spec = importlib.util.spec_from_file_location(Path(path).stem, path)
    module = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(module)
    return getattr(module, name)


def timed(fns, repeat):
    """Best wall time of each function (s), run in turns."""
    wall = {k: [] for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            wall[k].append(time.perf_counter() - t0)
    return {k: min(v) for k, v in wall.items()}


def spread(a, b) -> float:
    """Worst over the column groups (six columns each, time left out) of max |a - b| over
    the group's largest magnitude in ``a``."""
    A, B = a.data.to_numpy(), b.data.to_numpy()
    worst = 0.0
    for g in range(1, A.shape[1], 6):
        scale = np.abs(A[:, g:g + 6]).max()
        if scale > 0:
            worst = max(worst, np.abs(A[:, g:g + 6] - B[:, g:g + 6]).max() / scale)
    return worst


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", help="FILE.py:CLASS, a law class (default: Eq. 10 written here)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each, the best kept (default 3)")
    args = parser.parse_args()
    load = lambda: " ".join(f"{v:.2f}" for v in os.getloadavg())  # noqa: E731
    print(f"load (uptime): {load()} (1, 5, 15 min), {os.cpu_count()} cores")
    sm = load_model()
    case = dataclasses.replace(load_study(study_path("paper")).case("eq10"), duration=1.0)
    cls = law_class(args.law)
    print(f"law: {args.law or 'Eq10 (this script)'}, case eq10 of paper.toml, {case.duration:g} simulated s")
    runs = {}
    fns = {}
    for k in ("pinocchio", "taskspace"):
        fns[f"built-in {k}"] = lambda k=k: runs.__setitem__(f"built-in {k}", run_case(case, sm, kernel=k))
        fns[f"plug-in {k}"] = lambda k=k: runs.__setitem__(
            f"plug-in {k}", run_case(case, sm, kernel=k, controller=CallbackLaw(cls, case, sm)))
    wall = timed(fns, args.repeat)
    wall.update(timed({"plug-in python": lambda: runs.__setitem__(
        "plug-in python", run_case(case, sm, kernel="python", controller=CallbackLaw(cls, case, sm)))},
        max(1, args.repeat - 1)))
    for name, w in wall.items():
        status = runs[name].status
        print(f"{name:19s}: {w * 1e3 / case.duration:8.1f} ms per simulated s ({status})")
    for k in ("pinocchio", "taskspace"):
        r3 = wall[f"plug-in {k}"] / wall[f"built-in {k}"]
        r10 = wall["plug-in python"] / wall[f"plug-in {k}"]
        print(f"kernel {k}: plug-in / built-in {r3:5.2f}x (goal <= 3x: {'met' if r3 <= 3 else 'NOT met'}); "
              f"python kernel / plug-in {r10:5.1f}x (goal >= 10x: {'met' if r10 >= 10 else 'NOT met'}); "
              f"plug-in vs built-in: {spread(runs[f'built-in {k}'], runs[f'plug-in {k}']):.1e} relative")
    print(f"plug-in, python kernel vs pinocchio: {spread(runs['plug-in python'], runs['plug-in pinocchio']):.1e} "
          "relative")
    print(f"load (uptime): {load()} (1, 5, 15 min)")


if __name__ == "__main__":
    main()
