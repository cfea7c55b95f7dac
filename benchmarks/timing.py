"""Timing helper shared by the benchmark scripts (run as ``python benchmarks/NAME.py``)."""

import time


def best(fn, repeat=3):
    """The shortest wall time of ``repeat`` calls of ``fn`` (s): the least disturbed run."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)
