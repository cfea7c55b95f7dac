"""Benchmark of the Monte Carlo runner (issue 10: 1000 trials x 3 laws in a minute).

Prints, for ``studies/mass_errors.toml`` (three laws, 1 s simulated per law and trial),
each figure with the machine's load average beside it (the machine is shared):

0. the linear verdict of a trial, python-control (``stability.linear_verdict``, the
   reports' path) against numpy (``linear_fast.fast_linear_verdict``, what a trial runs),
   on the same cases in the same run, per law, their ratio, and the simulation time per
   law beside them (where a trial's time goes);
1. trials per second with 1 worker (in this process) and with 2 local worker processes,
   each over the whole run (start-up, reference, final tables and figures included) and
   in steady state (between the ``w``-th and the last completion, ``w`` workers), and the
   scaling efficiency ``rate(2) / (2 rate(1))`` (goal: >= 85 % over the whole run), and
   whether the rows of the trials both runs share are identical (goal: yes);
2. the wall time of the study at 1000 trials with 2 workers (goal: <= 60 s): measured
   with ``--full`` (``--full-trials 10000``: the 10,000-trial goal, <= 10 min),
   otherwise **extrapolated** from the 2-worker run above, as ``start-up + 1000 / steady
   rate`` -- the output says which;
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

Run: ``python benchmarks/bench_montecarlo.py [--trials N] [--full] [--full-trials N]
[--blas-only] [--verdict-only]`` (``--trials``: the trials of the 1-worker run, the
2-worker run does twice as many; default 6; ``--blas-only``: part 5 only;
``--verdict-only``: part 0 only).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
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
from stewart_pin.studies.reader import study_path

GOAL_EFFICIENCY = 0.85
GOAL_WALL_S = 60.0
GOAL_10K_S = 600.0
FULL_TRIALS = 1000
VERDICT_TRIALS = 5


def load() -> str:
    """The machine's load averages (1, 5, 15 min), as ``uptime`` shows them."""
    return "load " + " ".join(f"{v:.2f}" for v in os.getloadavg())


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
    from stewart_pin.model.loading import load_model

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


def verdict_paths(path, trials: int = VERDICT_TRIALS) -> None:
    """Part 0: each trial's linear verdict by python-control and by numpy, same cases
    (python-control imported first: its import is not a verdict's cost)."""
    import control  # noqa: F401

    from stewart_pin.analysis.linear_fast import fast_linear_verdict
    from stewart_pin.analysis.stability import linear_verdict
    from stewart_pin.model.loading import load_model
    from stewart_pin.montecarlo.streams import sample_trial
    from stewart_pin.simulation.dispatch import run_case

    sm = load_model()
    study = load_montecarlo(path, trials=trials)
    times: dict = {}
    agree = 0
    for trial in range(trials):
        draw = sample_trial(study, trial)
        for law in study.laws:
            case = dataclasses.replace(study.cases[law], name=f"trial{trial}-{law}",
                                       params=draw.params, noise=draw.noise, seed=draw.seed)
            t = times.setdefault(law, {"simulation": [], "python-control": [], "numpy": []})
            t0 = time.perf_counter()
            run_case(case, sm)
            t1 = time.perf_counter()
            old = linear_verdict(case, sm)
            t2 = time.perf_counter()
            new = fast_linear_verdict(case, sm)
            t3 = time.perf_counter()
            agree += int(old.stable == new.stable)
            for key, dt in (("simulation", t1 - t0), ("python-control", t2 - t1), ("numpy", t3 - t2)):
                t[key].append(dt)
    total = {k: sum(sum(t[k]) for t in times.values()) / trials for k in ("simulation", "python-control", "numpy")}
    for law, t in times.items():
        m = {k: 1e3 * float(np.mean(v)) for k, v in t.items()}
        print(f"{law}: simulation {m['simulation']:.1f} ms, linear verdict python-control "
              f"{m['python-control']:.1f} ms, numpy {m['numpy']:.1f} ms "
              f"(ratio {m['python-control'] / m['numpy']:.2f})")
    print(f"per trial ({trials} trials x {len(times)} laws, 1 process, {load()}): simulations "
          f"{1e3 * total['simulation']:.0f} ms, verdicts python-control {1e3 * total['python-control']:.0f} ms "
          f"-> numpy {1e3 * total['numpy']:.0f} ms (ratio {total['python-control'] / total['numpy']:.2f}); "
          f"same verdicts {agree}/{trials * len(times)}")


def same_rows(a, b) -> bool:
    """Whether the rows of the trials both tables hold are identical (but the wall times)."""
    common = sorted(set(a.trial) & set(b.trial))
    cols = [c for c in a.columns if c != "wall_time_s"]

    def pick(t):
        return t[t.trial.isin(common)][cols].reset_index(drop=True)

    return bool(len(common)) and pick(a).equals(pick(b))


def measure(study, workers: int, folder: Path):
    clock = Clock()
    run = run_montecarlo(study, folder, workers=workers, progress=clock)
    wall = time.perf_counter() - clock.t0
    n = len(clock.done)
    w = min(workers, n - 1)
    steady = (n - w) / (clock.done[-1] - clock.done[w - 1]) if n > w and w >= 1 else float("nan")
    first = clock.done[0]
    return {"run": run, "wall": wall, "n": n, "rate": n / wall, "steady": steady,
            "first": first, "last": clock.done[-1], "load": load()}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=6,
                        help="trials of the 1-worker run (the 2-worker run does twice as many)")
    parser.add_argument("--full", action="store_true",
                        help=f"also run the {FULL_TRIALS}-trial study for real (about 20 min)")
    parser.add_argument("--full-trials", type=int, default=FULL_TRIALS,
                        help="the trials of the --full run (10000: the 10,000-trial goal)")
    parser.add_argument("--blas-only", action="store_true",
                        help="only part 5: the trial time with default and one BLAS thread")
    parser.add_argument("--verdict-only", action="store_true",
                        help="only part 0: the linear verdict by python-control and by numpy")
    args = parser.parse_args()

    path = study_path("mass_errors")
    if args.blas_only:
        blas_threads(path, 2 * args.trials)
        return
    verdict_paths(path)
    if args.verdict_only:
        return
    cores = default_workers()
    tmp = Path(tempfile.mkdtemp(prefix="bench-mc-"))
    try:
        print(f"study {path.name}: 3 laws, 1.0 s simulated each, dt 1 ms, control 1 kHz; "
              f"{cores} cores available")
        ceiling = machine_efficiency()
        print(f"machine calibration: 2 CPU-bound processes at once run at {100 * ceiling:.0f} % "
              f"of twice the speed of one (the ceiling of any 2-worker scaling right now; {load()})")
        one = measure(load_montecarlo(path, trials=args.trials), 1, tmp / "w1")
        two = measure(load_montecarlo(path, trials=2 * args.trials), 2, tmp / "w2")
        for label, m, w in (("1 worker ", one, 1), ("2 workers", two, 2)):
            print(f"{label}: {m['n']:3d} trials in {m['wall']:6.1f} s -> {m['rate']:.3f} trials/s "
                  f"over the run, {m['steady']:.3f} trials/s steady "
                  f"(first trial done at {m['first']:.1f} s; {m['load']})")
        eff_run = two["rate"] / (2 * one["rate"])
        eff_steady = two["steady"] / (2 * one["steady"])
        verdict = "meets" if eff_run >= GOAL_EFFICIENCY else "MISSES"
        print(f"scaling efficiency 2 vs 1 worker: {100 * eff_run:.1f} % over the whole runs "
              f"(goal >= {100 * GOAL_EFFICIENCY:.0f} %: {verdict}), {100 * eff_steady:.1f} % steady; "
              f"relative to the machine's own ceiling: {100 * eff_run / ceiling:.0f} %")
        identical = same_rows(one["run"].table, two["run"].table)
        print(f"rows of the {min(one['n'], two['n'])} trials both runs share, 1 vs 2 workers: "
              f"{'identical' if identical else 'DIFFERENT'} (wall times aside)")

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
            print(f"  at this rate {FULL_TRIALS} trials fit in {GOAL_WALL_S:.0f} s only with a "
                  f"simulated duration of about {fit * 1.0:.2f} s (the study's is 1.0 s), or on "
                  f"about {2 / fit:.0f} cores")
        blas_threads(path, 2 * args.trials)
        if args.full:
            n = args.full_trials
            goal = GOAL_WALL_S * n / FULL_TRIALS if n < 10_000 else GOAL_10K_S
            before = load()
            t0 = time.perf_counter()
            run = run_montecarlo(load_montecarlo(path, trials=n), tmp / "full", workers=2)
            wall = time.perf_counter() - t0
            print(f"{n} trials x 3 laws with 2 workers: MEASURED {wall:.0f} s = "
                  f"{wall / 60:.1f} min (goal <= {goal:.0f} s: "
                  f"{'meets' if wall <= goal else 'MISSES'}); {run.ran} trials run "
                  f"({before} before, {load()} after)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
