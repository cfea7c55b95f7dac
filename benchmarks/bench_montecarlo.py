"""Benchmark of the Monte Carlo runner (issue: Monte Carlo parameter-error studies).

Prints, for ``studies/mass_errors.toml`` (three laws, 1 s simulated per law and trial):

1. trials per second with 1 worker (in this process) and with 2 local worker processes,
   each over the whole run (start-up, reference, final tables and figures included) and
   in steady state (between the ``w``-th and the last completion, ``w`` workers), and the
   scaling efficiency ``rate(2) / (2 rate(1))`` (goal: >= 85 %);
2. the wall time of the study at 1000 trials with 2 workers (goal: <= 5 minutes):
   measured with ``--full`` (it takes as long as it takes), otherwise **extrapolated**
   from the 2-worker run above, as ``start-up + 1000 / steady rate`` -- the output says
   which;
3. where a trial's time goes: the mean simulation time per law and the rest (sampling,
   linear verdicts, metrics, storage);
4. a calibration of the machine, measured just before: a pure-Python loop in 1 process
   and in 2 processes at once, i.e. the scaling efficiency the machine itself gives to two
   CPU-bound processes at that moment (a shared or throttled machine gives less than
   100 %; the runner cannot do better than that).

5. one BLAS thread per worker process: the median time of a trial in 2 local worker
   processes with the BLAS / OpenMP threads the machine gives by default and with one
   thread each (what the runner sets, ``executors.SINGLE_THREAD_ENV``), measured inside
   the workers (the model loaded before the clock starts), and their ratio.

Run: ``python benchmarks/bench_montecarlo.py [--trials N] [--full] [--blas-only]``
(``--trials``: the trials of the 1-worker run, the 2-worker run does twice as many;
default 6; ``--blas-only``: part 5 only).
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from stewart_pin.montecarlo import (
    ModelFiles,
    ProcessExecutor,
    TrialRunner,
    compute_reference,
    default_workers,
    load_montecarlo,
    run_montecarlo,
)
from stewart_pin.studies import study_path

GOAL_EFFICIENCY = 0.85
GOAL_WALL_S = 300.0
FULL_TRIALS = 1000


class Clock:
    """A progress hook that records when each trial finished."""

    def __init__(self):
        self.t0 = time.perf_counter()
        self.done: list[float] = []

    def stage(self, name, total, unit="item", initial=0):
        pass

    def update(self, n=1):
        self.done.extend([time.perf_counter() - self.t0] * n)

    def close(self):
        pass


def _burn(n: int) -> float:
    t0 = time.perf_counter()
    s = 0
    for i in range(n):
        s += i * i
    return time.perf_counter() - t0


def machine_efficiency(n: int = 6_000_000) -> float:
    """Throughput of 2 CPU-bound processes at once relative to twice that of one."""
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(2) as pool:
        pool.map(_burn, [1000, 1000])  # start both
        t0 = time.perf_counter()
        pool.map(_burn, [n])
        one = time.perf_counter() - t0
        t0 = time.perf_counter()
        pool.map(_burn, [n, n], chunksize=1)
        two = time.perf_counter() - t0
    return one / two


class Timed:
    """A trial function that returns its own duration (s), measured in the worker, after
    the worker has loaded its model."""

    def __init__(self, runner: TrialRunner):
        self.runner = runner

    def __call__(self, trial: int) -> float:
        self.runner.model()
        t0 = time.perf_counter()
        self.runner(trial)
        return time.perf_counter() - t0


def blas_threads(path, trials: int) -> None:
    """Part 5: a trial's time with the default BLAS threads and with one per worker."""
    from stewart_pin.model import load_model

    sm = load_model()
    study = load_montecarlo(path, trials=trials)
    runner = TrialRunner(study.with_reference(compute_reference(study, sm)), sm,
                         ModelFiles.of(sm))
    medians = {}
    for label, env in (("default BLAS threads", {}), ("one BLAS thread", None)):
        times = list(ProcessExecutor(2, env=env).map(Timed(runner), range(trials)))
        medians[label] = float(np.median(times))
        print(f"2 workers, {label:20s}: median trial {medians[label]:.3f} s "
              f"(min {min(times):.3f}, max {max(times):.3f}, {trials} trials)")
    ratio = medians["default BLAS threads"] / medians["one BLAS thread"]
    print(f"trial time default / one BLAS thread: {ratio:.2f}")


def measure(study, workers: int, folder: Path):
    clock = Clock()
    run = run_montecarlo(study, folder, workers=workers, progress=clock)
    wall = time.perf_counter() - clock.t0
    n = len(clock.done)
    w = min(workers, n - 1)
    steady = (n - w) / (clock.done[-1] - clock.done[w - 1]) if n > w and w >= 1 else float("nan")
    first = clock.done[0]
    return {"run": run, "wall": wall, "n": n, "rate": n / wall, "steady": steady,
            "first": first, "last": clock.done[-1]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=6,
                        help="trials of the 1-worker run (the 2-worker run does twice as many)")
    parser.add_argument("--full", action="store_true",
                        help=f"also run the {FULL_TRIALS}-trial study for real (about 20 min)")
    parser.add_argument("--blas-only", action="store_true",
                        help="only part 5: the trial time with default and one BLAS thread")
    args = parser.parse_args()

    path = study_path("mass_errors")
    if args.blas_only:
        blas_threads(path, 2 * args.trials)
        return
    cores = default_workers()
    tmp = Path(tempfile.mkdtemp(prefix="bench-mc-"))
    try:
        print(f"study {path.name}: 3 laws, 1.0 s simulated each, dt 1 ms, control 1 kHz; "
              f"{cores} cores available")
        ceiling = machine_efficiency()
        print(f"machine calibration: 2 CPU-bound processes at once run at {100 * ceiling:.0f} % "
              "of twice the speed of one (the ceiling of any 2-worker scaling right now)")
        one = measure(load_montecarlo(path, trials=args.trials), 1, tmp / "w1")
        two = measure(load_montecarlo(path, trials=2 * args.trials), 2, tmp / "w2")
        for label, m, w in (("1 worker ", one, 1), ("2 workers", two, 2)):
            print(f"{label}: {m['n']:3d} trials in {m['wall']:6.1f} s -> {m['rate']:.3f} trials/s "
                  f"over the run, {m['steady']:.3f} trials/s steady "
                  f"(first trial done at {m['first']:.1f} s)")
        eff_run = two["rate"] / (2 * one["rate"])
        eff_steady = two["steady"] / (2 * one["steady"])
        verdict = "meets" if eff_steady >= GOAL_EFFICIENCY else "MISSES"
        print(f"scaling efficiency 2 vs 1 worker: {100 * eff_steady:.1f} % steady, "
              f"{100 * eff_run:.1f} % over the whole runs (goal >= {100 * GOAL_EFFICIENCY:.0f} %: "
              f"{verdict}); relative to the machine's own ceiling: "
              f"{100 * eff_steady / ceiling:.0f} %")

        from stewart_pin.montecarlo import summary_text

        print("results of the 2-worker run (a sanity check, not a study):")
        print("  " + summary_text(two["run"], ("eq9", "eq10", "eq13")).replace("\n", "\n  "))
        table = one["run"].table
        sims = table.groupby("law", sort=False)["wall_time_s"].mean()
        per_trial = 1.0 / one["steady"]
        print("per trial (1 worker, steady): "
              + ", ".join(f"{law} simulation {t:.2f} s" for law, t in sims.items())
              + f"; everything else {per_trial - sims.sum():.2f} s (linear verdicts, metrics, "
                f"storage); {per_trial:.2f} s in all")

        startup = two["first"] - 2.0 / two["steady"]  # before the first trials' own time
        extrapolated = max(startup, 0.0) + FULL_TRIALS / two["steady"]
        print(f"{FULL_TRIALS} trials x 3 laws with 2 workers: EXTRAPOLATED from the "
              f"{two['n']}-trial run above (start-up {max(startup, 0.0):.1f} s + "
              f"{FULL_TRIALS} / {two['steady']:.3f} trials/s): {extrapolated:.0f} s = "
              f"{extrapolated / 60:.1f} min (goal <= {GOAL_WALL_S / 60:.0f} min: "
              f"{'meets' if extrapolated <= GOAL_WALL_S else 'MISSES'})")
        if extrapolated > GOAL_WALL_S:
            fit = GOAL_WALL_S * two["steady"] / FULL_TRIALS
            print(f"  at this rate {FULL_TRIALS} trials fit in 5 min only with a simulated "
                  f"duration of about {fit * 1.0:.2f} s (the study's is 1.0 s), or on "
                  f"about {2 / fit:.0f} cores")
        blas_threads(path, 2 * args.trials)
        if args.full:
            t0 = time.perf_counter()
            run = run_montecarlo(load_montecarlo(path, trials=FULL_TRIALS), tmp / "full",
                                 workers=cores)
            wall = time.perf_counter() - t0
            print(f"{FULL_TRIALS} trials x 3 laws with {cores} workers: MEASURED {wall:.0f} s = "
                  f"{wall / 60:.1f} min (goal <= {GOAL_WALL_S / 60:.0f} min: "
                  f"{'meets' if wall <= GOAL_WALL_S else 'MISSES'}); {run.ran} trials run")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
