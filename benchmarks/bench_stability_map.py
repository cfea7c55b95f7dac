"""Benchmark: a stability map of 10,000 grid points (goal: <= 60 s on this 2-core machine).

The grid of ``studies/stability_map.toml``'s kind: platform and leg mass ratios from 0.1 to
3 (10 x 10 estimates) and 10 x 10 gain pairs for Eq. 13 at the paper's setting. Prints the
wall time, the time per point, and, in the same run, the time of one full
``ClosedLoop.linearize`` (equilibrium + interconnect) for the ratio of the two paths.

Run: ``python benchmarks/bench_stability_map.py``.
"""

import time

import numpy as np

from stewart_pin.analysis.stability import ClosedLoop
from stewart_pin.analysis.stability_map import stability_map
from stewart_pin.model.loading import load_model
from stewart_pin.studies.reader import load_study, study_path


def main():
    sm = load_model()
    case = load_study(study_path("paper")).case("eq13")
    ratios = np.linspace(0.1, 3.0, 10)
    gp, gi = np.linspace(-200, 400, 10), np.linspace(100, 2000, 10)
    t0 = time.perf_counter()
    grid = stability_map(case, sm, ratios, ratios, gp, gi)
    wall = time.perf_counter() - t0
    t1 = time.perf_counter()
    for _ in range(5):
        ClosedLoop(case, sm).linearize().verdicts()
    full = (time.perf_counter() - t1) / 5
    per_point = wall / len(grid)
    print(f"stability map: {len(grid)} points in {wall:.1f} s (goal <= 60 s), "
          f"{per_point * 1e3:.2f} ms per point; stable share {grid.stable.mean():.3f}; "
          f"points without equilibrium {(grid.reason != '').sum()}")
    print(f"one full ClosedLoop.linearize: {full * 1e3:.1f} ms = {full / per_point:.0f} x a map point")


if __name__ == "__main__":
    main()
