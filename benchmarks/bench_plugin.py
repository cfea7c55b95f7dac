"""Benchmark: a control law written in Python on the compiled plant.

Prints, measured in the same run, per simulated second of the paper's Eq. 10 case (Table 1
estimates, 1 kHz control, 1 ms RK4 step), the whole case each time (the law built included):

1. the built-in Eq. 10 on each compiled kernel (its C++ twin);
2. Eq. 10 written as a law of one's own, ``studies/own_law/eq10_law.py:Eq10`` (a class stepped
   once per control sample from the measured leg lengths, leg rates and wrench), named as a
   study names it and built through the same registry entry as any plug-in, on each compiled
   kernel: the C++ integrates the plant and calls the Python law once per sample; ratio to 1.
   (goal <= 3x);
3. the same law on the Python kernel; ratio of 3. to 2. (goal >= 10x);

and the largest difference of 2. from 1. relative to each column group's magnitude (the two
compute the same Eq. 10: rounding only). The kernels run in turns (best of ``--repeat``); the
machine's load averages (as ``uptime``) are printed first and last.

``--law FILE.py:CLASS`` times another law file of the same protocol
(:mod:`stewart_pin.control.plugin`) in its place.

Run: ``python benchmarks/bench_plugin.py [--law FILE.py:CLASS] [--repeat N]``.
"""

import argparse
import dataclasses
import os
from pathlib import Path

from timing import spread, timed

from stewart_pin.control.plugin import law_entry
from stewart_pin.model.loading import load_model
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, study_path


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", help="FILE.py:CLASS, a law file of one's own (default: the shipped "
                                      "studies/own_law/eq10_law.py:Eq10)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each, the best kept (default 3)")
    args = parser.parse_args()
    load = lambda: " ".join(f"{v:.2f}" for v in os.getloadavg())  # noqa: E731
    print(f"load (uptime): {load()} (1, 5, 15 min), {os.cpu_count()} cores")
    sm = load_model()
    study = load_study(study_path("own_law/eq10_plugin"), overrides=["study.duration=1.0"])
    builtin, own = study.case("eq10"), study.case("eq10_plugin")
    if args.law is not None:
        spec = str(Path(args.law.rpartition(":")[0]).resolve()) + ":" + args.law.rpartition(":")[2]
        own = dataclasses.replace(own, law=law_entry(spec).name, law_options={})
    print(f"law: {own.law} ({law_entry(own.law).source.path}), beside the built-in eq10 of "
          f"own_law/eq10_plugin.toml, {builtin.duration:g} simulated s")
    runs = {}
    fns = {}
    for k in ("pinocchio", "taskspace"):
        fns[f"built-in {k}"] = lambda k=k: runs.__setitem__(f"built-in {k}", run_case(builtin, sm, kernel=k))
        fns[f"plug-in {k}"] = lambda k=k: runs.__setitem__(f"plug-in {k}", run_case(own, sm, kernel=k))
    wall = timed(fns, args.repeat)
    wall.update(timed({"plug-in python": lambda: runs.__setitem__(
        "plug-in python", run_case(own, sm, kernel="python"))}, max(1, args.repeat - 1)))
    for name, w in wall.items():
        status = runs[name].status
        print(f"{name:19s}: {w * 1e3 / builtin.duration:8.1f} ms per simulated s ({status})")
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
