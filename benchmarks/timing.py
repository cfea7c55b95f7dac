"""Timing helper shared by the benchmark scripts (run as ``python benchmarks/NAME.py``)."""

import time

import numpy as np


def best(fn, repeat=3):
    """The shortest wall time of ``repeat`` calls of ``fn`` (s): the least disturbed run."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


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
