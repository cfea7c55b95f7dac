"""Benchmark: the project's whole runs against a Pinocchio calibration measured in the same run.

The calibration is 100,000 x (``pin.crba`` + ``pin.rnea``) on the project's URDF (the paper's
manipulator, 24 velocities) at random configurations and velocities: what one core does
in plain rigid-body dynamics while it is loaded as it is. Against it, in the same process and
in turns (calibration, paper, calibration, Monte Carlo, calibration, ...; best of
``--rounds`` each):

* ``stewart-pin paper`` (its ten cases, figures and tables, into a temporary folder);
* ``stewart-pin montecarlo mass_errors --trials 100`` (3 laws, ``--workers`` workers, into a
  temporary folder, no resume);

each run as a user runs it, a command in a fresh process (Python's start and imports
included), and again in this process once its imports are done (``warm``: the command's own
work alone).

Printed: each wall time, the calibration's, and the ratios (goals: the paper within 8x,
the 100 trials within 20x). The machine's load averages are printed first and last.

Run: ``python benchmarks/bench_calibration.py [--rounds N] [--workers W]`` (default 3, 2).
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import pinocchio as pin

from stewart_pin.model.loading import default_urdf_path

CALLS = 100_000


def uptime() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg()) + f" (1, 5, 15 min), {os.cpu_count()} cores"


def calibration() -> float:
    """Wall time (s) of CALLS x (crba + rnea) on the project's URDF."""
    model = pin.buildModelFromUrdf(str(default_urdf_path()))
    data = model.createData()
    rng = np.random.default_rng(0)
    qs = [pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq)) for _ in range(100)]
    vs = [rng.standard_normal(model.nv) for _ in range(100)]
    t0 = time.perf_counter()
    for i in range(CALLS):
        q, v = qs[i % 100], vs[i % 100]
        pin.crba(model, data, q)
        pin.rnea(model, data, q, v, v)
    return time.perf_counter() - t0


def timed_warm(args: list[str]) -> float:
    """Wall time (s) of ``stewart-pin ARGS`` run in this process (imports already done)."""
    import contextlib
    import io

    from stewart_pin.cli.main import main as cli

    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        assert cli(args) == 0, args
    return time.perf_counter() - t0


def timed(args: list[str]) -> float:
    """Wall time (s) of ``stewart-pin ARGS`` in a fresh process."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "stewart_pin", *args], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    options = parser.parse_args()
    print(f"load (uptime): {uptime()}")
    cal, paper, mc, paper_warm, mc_warm = [], [], [], [], []
    mc_args = ["montecarlo", "mass_errors", "--trials", "100", "--workers", str(options.workers), "--quiet"]
    with tempfile.TemporaryDirectory() as tmp:
        timed_warm(["paper", "--out", f"{tmp}/warmup", "--quiet"])  # this process's imports
        for r in range(options.rounds):
            cal.append(calibration())
            paper.append(timed(["paper", "--out", f"{tmp}/paper{r}", "--quiet"]))
            paper_warm.append(timed_warm(["paper", "--out", f"{tmp}/paper-warm{r}", "--quiet"]))
            cal.append(calibration())
            mc.append(timed(mc_args + ["--out", f"{tmp}/mc{r}"]))
            mc_warm.append(timed_warm(mc_args + ["--out", f"{tmp}/mc-warm{r}"]))
    c = min(cal)
    print(f"calibration, {CALLS} x (crba + rnea), best of {len(cal)}: {c:.3f} s")
    runs = (("stewart-pin paper", paper, paper_warm, 8),
            (f"100 trials x 3 laws (mass_errors, {options.workers} workers)", mc, mc_warm, 20))
    for what, fresh, warm, goal in runs:
        print(f"{what}, best of {options.rounds}: fresh process {min(fresh):.2f} s = {min(fresh) / c:.1f}x, "
              f"warm {min(warm):.2f} s = {min(warm) / c:.1f}x (goal <= {goal}x)")
    print(f"load at the end (uptime): {uptime()}")


if __name__ == "__main__":
    main()
