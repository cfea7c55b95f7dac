"""Size limits of a study: what a study file may ask for before anything starts.

A study whose size is absurd -- a duration of 1e9 s, a step of 1e-300 s, a stability map of
10^10 points, a million Monte Carlo trials -- would hang or eat the memory; it is refused
when the file is read, with one line naming the key and the limit (the constant's name
below). The limits are far above any study of the paper (1 s at dt = 1 ms: 1000 steps;
10^4 map points; 1000 trials). They are listed, with what each costs, in ``docs/limits.md``.
"""

MAX_DURATION_S = 1000.0
"""Longest simulated time of one run (``[study] duration``, a case's ``duration``,
``[stability] sim_duration``), s."""

MIN_DT_S = 1e-6
"""Smallest integrator step (``[study] dt``), s."""

MAX_STEPS_PER_RUN = 1_000_000
"""Most integrator steps of one run, ``duration / dt`` (the run's time series is held in
memory: about 0.4 kB a sample)."""

MAX_TRIALS = 100_000
"""Most Monte Carlo trials (``[montecarlo] trials``, ``--trials``)."""

MAX_CHUNK_SIZE = 10_000
"""Most trials per stored chunk (``[montecarlo] chunk_size``): the trials of a chunk are
held in memory until it is written."""

MAX_MAP_POINTS = 1_000_000
"""Most points of a stability map (the product of the four ``[stability]`` grids); a grid
table's ``num`` is checked against it before the grid is made."""

MAX_SIMULATED_POINTS = 10_000
"""Most stability-map points simulated to check the linear verdict (``[stability] simulate``)."""

MAX_SWEEP_POINTS = 1000
"""Most points of a ``[sweep]`` table (the product of its axes), checked before a point is
made: every point is read and checked before the first runs."""
