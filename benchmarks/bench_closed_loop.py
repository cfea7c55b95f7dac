"""Benchmark of the closed loop (issue: the paper's control laws and Section 4).

Prints, measured in the same run:
1. one simulated second of each law (Eq. 9 reference, Eq. 9, Eq. 10, Eq. 13 with the
   Table 1 estimates; 1 kHz control, 1 ms RK4 step) against one simulated second of the
   plant alone (the same integrator, environment and checks, constant leg forces), and the
   ratio (goal: control, sensing and logging add <= 30 %, i.e. ratio <= 1.3);
2. simulated seconds per wall second for the Eq. 13 case on one core (goal >= 10);
3. the wall time of ``stewart-pin paper`` end to end (a subprocess).

Run: ``python benchmarks/bench_closed_loop.py``.
"""

import subprocess
import sys
import tempfile
import time

import numpy as np
from timing import best

from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.loading import load_model
from stewart_pin.model.plant import Plant, rest_state
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, study_path


def main():
    sm = load_model()
    study = load_study(study_path("paper"))
    plant = Plant(sm)
    env = study.case("reference").environment
    tau0 = TaskSpaceDynamics(sm).holding_forces(plant.kin.x0)
    y0 = rest_state(plant.kin.x0)
    wrench = lambda s: env.wrench(s[:6], s[6:])  # noqa: E731
    t_plant = best(lambda: plant.simulate(y0, 1.0, tau0, wrench))
    print(f"plant alone, 1 simulated s: {t_plant * 1e3:7.1f} ms")
    for name in ("reference", "eq9", "eq10", "eq13"):
        case = study.case(name)
        t_case = best(lambda: run_case(case, sm, plant=plant, kernel="python"))
        print(f"{name:10s} ({case.law}, {case.params_name:6s}) 1 simulated s: {t_case * 1e3:7.1f} ms"
              f"  ratio to the plant alone {t_case / t_plant:5.2f} (goal <= 1.30)"
              + (f"  -> {1.0 / t_case:5.2f} simulated s per wall s (goal >= 10)" if name == "eq13" else ""))
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "stewart_pin.cli.main", "paper", "--out", out,
                               "--quiet"], capture_output=True, text=True)
        wall = time.perf_counter() - t0
    print(f"stewart-pin paper end to end: {wall:.1f} s (exit {proc.returncode}, "
          f"{len(study.cases)} cases of {study.cases[0].duration:g} s)")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
