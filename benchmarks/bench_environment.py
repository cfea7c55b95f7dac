"""Benchmark: an environment written in Python on the compiled plant.

Prints, measured in the same run, per simulated second of the ``eq9_integral`` case of
``studies/contact/own_environment.toml`` (a plane with Coulomb friction, pressed with 300 N
and pulled beyond its friction cone; 1 kHz control, 1 ms RK4 step), the whole case each time:

1. the built-in plane (``kind = "plane"``, the same keys) on kernel ``"taskspace"`` (its C++
   twin, ``cpp/environment.hpp``);
2. the same plane written as an environment of one's own,
   ``studies/contact/own_environment.py:OwnPlane``, on kernel ``"taskspace"``: the C++
   integrates the plant and calls the Python ``wrench`` at every Runge-Kutta stage (and once
   per sample) and ``advance`` once per step; its ratio to 1.;
3. the same file on kernel ``"python"``; its ratio to 2.;

the Python time of 2.'s calls (each callable timed alone at a state of the run, times the
calls a simulated second makes: ``wrench`` four per RK4 step and one per sample, ``advance``
one per step), and the largest difference of 2. from 1. and from 3., relative to each column
group's magnitude (the same plane computed twice: rounding only). The runs are made in turns (best of
``--repeat``); the machine's load averages (as ``uptime``) are printed first and last.

Run: ``python benchmarks/bench_environment.py [--repeat N] [--duration S]``.
"""

import argparse
import dataclasses
import os
import timeit

import numpy as np
from timing import spread, timed

from stewart_pin.model.loading import load_model
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.simulation.environment import Plane
from stewart_pin.studies.reader import load_study, study_path


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of each, the best kept (default 3)")
    parser.add_argument("--duration", type=float, default=1.0, help="simulated seconds (default 1)")
    args = parser.parse_args()
    load = lambda: " ".join(f"{v:.2f}" for v in os.getloadavg())  # noqa: E731
    print(f"load (uptime): {load()} (1, 5, 15 min), {os.cpu_count()} cores")
    sm = load_model()
    study = load_study(study_path("contact/own_environment"), overrides=[f"study.duration={args.duration}"])
    own = study.case("eq9_integral")
    o = own.environment.options
    builtin = dataclasses.replace(own, environment=Plane.make(o["normal"], o["point"], o["Ke"], o["Be"],
                                                              o["friction"]))
    print(f"environment: {own.environment.where}, beside the built-in plane of the same keys; "
          f"case {own.name}, {own.duration:g} simulated s")
    runs = {}
    fns = {"built-in plane, taskspace": (builtin, "taskspace"), "plug-in plane, taskspace": (own, "taskspace"),
           "plug-in plane, python": (own, "python")}
    wall = timed({name: lambda name=name, c=c, k=k: runs.__setitem__(name, run_case(c, sm, kernel=k))
                  for name, (c, k) in fns.items()}, args.repeat)
    per_s = {name: w * 1e3 / own.duration for name, w in wall.items()}
    names = list(fns)
    for i, name in enumerate(names):
        ratio = "" if i == 0 else f"  {per_s[name] / per_s[names[i - 1]]:6.2f}x of the line above"
        print(f"{name:26s}: {per_s[name]:8.1f} ms per simulated s ({runs[name].status}){ratio}")
    calls = round(own.duration / own.dt)  # RK4 steps (one per sample here)
    wrench, advance = own.environment.compiled_callables()
    row = runs[names[1]].data.to_numpy()[calls // 2]
    x, xd, state = row[1:7], row[7:13], np.r_[1.0, row[1:4]]
    per_call = {"wrench": min(timeit.repeat(lambda: wrench(0.0, x, xd, state), number=200, repeat=5)) / 200,
                "advance": min(timeit.repeat(lambda: advance(0.0, state, x, xd), number=200, repeat=5)) / 200}
    python_ms = (5 * calls * per_call["wrench"] + calls * per_call["advance"]) * 1e3 / own.duration
    print(f"of 2., the Python calls: {python_ms:.1f} ms per simulated s ({per_call['wrench'] * 1e6:.1f} us a "
          f"wrench, {per_call['advance'] * 1e6:.1f} us an advance, the checks included)")
    print(f"plug-in taskspace vs built-in taskspace: {spread(runs[names[0]], runs[names[1]]):.1e} relative; "
          f"vs the python kernel: {spread(runs[names[2]], runs[names[1]]):.1e}")
    print(f"load (uptime): {load()} (1, 5, 15 min)")


if __name__ == "__main__":
    main()
