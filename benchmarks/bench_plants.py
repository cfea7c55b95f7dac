"""Benchmark: the compiled kernels and the loading of a plant, on another plant than the paper's.

Prints, measured in the same run:

1. CPU time per simulated second of the whole case (the law built in Python included) on
   each compiled kernel (``pinocchio``: constraintDynamics; ``taskspace``), for Eq. 9 with
   the exact model and Eq. 13 with the study's estimates, on the paper's manipulator
   (``studies/paper.toml``) and on the motion platform
   (``studies/hexapods/motion_platform.toml``: a [plant] of parameters) and on the precision
   hexapod (``studies/hexapods/precision_hexapod.toml``: a CAD-style URDF); every run in turns
   (alternating rounds in this process, so that a change of the machine's load falls on all
   of them alike), best of ``--rounds``; the ratio other plant / paper per kernel and law
   (goal: within 10 %, 0.90-1.10);
2. the wall time of :func:`stewart_pin.load_plant` on the motion platform's study (its URDF
   and sidecar written from the parameters to the temporary folder once, then loaded: the
   first call in a fresh folder and the best of ``--rounds`` after it), and on the shipped
   paper URDF given as a ``[plant] urdf``, and on the precision hexapod's URDF (goal: < 0.5 s).

The machine's load averages (as ``uptime``) are printed first and last.

Run: ``python benchmarks/bench_plants.py [--rounds N]`` (default 7).
"""

import argparse
import dataclasses
import os
import tempfile
import time

from timing import best

from stewart_pin.model.loading import default_urdf_path
from stewart_pin.model.source import PlantSource, load_plant
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, study_path

KERNELS = ("pinocchio", "taskspace")
PLANTS = {"paper": ("paper", {"eq9": "reference", "eq13": "eq13"}),
          "motion platform": ("hexapods/motion_platform", {"eq9": "reference", "eq13": "eq13"}),
          "precision hexapod": ("hexapods/precision_hexapod", {"eq9": "reference", "eq13": "eq13_light"})}
"""Each plant's study and, per law, the case timed (every one at the paper's 1 ms step and
1 kHz control rate, so that a simulated second is the same work)."""


def uptime() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg()) + f" (1, 5, 15 min), {os.cpu_count()} cores"


def kernel_rounds(rounds: int) -> dict:
    """Best CPU time (s) per simulated second of each (plant, law, kernel), in turns."""
    runs = {}
    for plant, (name, cases) in PLANTS.items():
        study = load_study(study_path(name))
        sm = study.plant.load()
        for law, case_name in cases.items():
            case = dataclasses.replace(study.case(case_name), duration=1.0, dt=0.001, control_rate=1000.0)
            for kernel in KERNELS:
                runs[plant, law, kernel] = (case, sm, kernel)
    for case, sm, kernel in runs.values():  # warm: the extension, the robots' specs
        run_case(dataclasses.replace(case, duration=0.01), sm, kernel=kernel)
    cpu: dict = {key: [] for key in runs}
    for _ in range(rounds):
        for key, (case, sm, kernel) in runs.items():
            c0 = time.process_time()
            result = run_case(case, sm, kernel=kernel)
            cpu[key].append((time.process_time() - c0) / case.duration)
            assert result.status == "ok", (key, result.reason)
    return {key: min(v) for key, v in cpu.items()}


def load_times(rounds: int) -> dict:
    """Wall times (s) of :func:`load_plant`: the motion platform cold and warm, the paper's URDF."""
    study = load_study(study_path("hexapods/motion_platform"))
    saved = tempfile.tempdir
    with tempfile.TemporaryDirectory() as fresh:  # the parameter plant's files not yet written
        tempfile.tempdir = fresh
        try:
            t0 = time.perf_counter()
            load_plant(study)
            cold = time.perf_counter() - t0
        finally:
            tempfile.tempdir = saved
    paper_urdf = PlantSource(urdf=default_urdf_path())
    cad = load_study(study_path("hexapods/precision_hexapod"))
    return {"precision hexapod (CAD-style URDF, legs re-expressed)": best(lambda: load_plant(cad), rounds),
            "motion platform, first call (URDF written)": cold,
            "motion platform": best(lambda: load_plant(study), rounds),
            "paper URDF as [plant] urdf": best(lambda: load_plant(paper_urdf), rounds)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    rounds = parser.parse_args().rounds
    print(f"load (uptime): {uptime()}")
    cpu = kernel_rounds(rounds)
    print(f"CPU time per simulated second, whole case, best of {rounds} alternating rounds:")
    for law in ("eq9", "eq13"):
        for kernel in KERNELS:
            paper = cpu["paper", law, kernel]
            others = ", ".join(f"{plant} {cpu[plant, law, kernel] * 1e3:6.1f} ms (ratio "
                               f"{cpu[plant, law, kernel] / paper:.3f})" for plant in PLANTS if plant != "paper")
            print(f"  {law:4s} kernel {kernel:9s}: paper {paper * 1e3:6.1f} ms, {others} (goal 0.90-1.10)")
    print(f"load_plant, wall time (best of {rounds} after the first call; goal < 0.5 s):")
    for what, t in load_times(rounds).items():
        print(f"  {what:45s} {t * 1e3:7.1f} ms")
    print(f"load at the end (uptime): {uptime()}")


if __name__ == "__main__":
    main()
