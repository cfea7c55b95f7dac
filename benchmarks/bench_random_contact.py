"""Benchmark: the random contact tasks, 10,000 trials x 3 laws on 2 workers (goal <= 30 min).

Runs a shipped study of random contact tasks (default ``contact/random_tasks``: every trial
its own plane, task, sensing and mass errors, its laws and its own exact-model reference) as
``stewart-pin montecarlo`` does, into a temporary folder (or ``--out``), and prints in the same
run:

1. the wall time of the whole study (the workers' start, every trial, the tables and figures);
2. the time per trial, and the time 10,000 trials take at that rate;
3. the ratio of that to the goal's 30 min (met: <= 1);
4. per law, the share of the trials with a reference that hold (linearly stable, ended ok,
   final normal force within 1 % of the trial's reference's:
   :func:`stewart_pin.robustness.findings.task_trials`), and the number without a reference.

The machine's load averages (as ``uptime``) are printed first and last: a figure made on a
loaded machine says so. ``--trials`` fewer than 10,000 projects the time (the per-trial cost
does not grow with the count: the trials are independent).

Run: ``python benchmarks/bench_random_contact.py [--study NAME] [--trials N] [--workers 2] [--out DIR]``.
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

GOAL_S = 30 * 60.0
GOAL_TRIALS = 10_000


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", default="contact/random_tasks")
    parser.add_argument("--trials", type=int, default=GOAL_TRIALS)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default=None, help="output folder (default: a temporary one)")
    args = parser.parse_args()

    from stewart_pin.montecarlo import load_montecarlo, run_montecarlo
    from stewart_pin.robustness.findings import task_summary, task_trials
    from stewart_pin.studies.reader import study_path

    print(f"load averages before: {load()}")
    study = load_montecarlo(study_path(args.study), trials=args.trials)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out) if args.out else Path(tmp) / "mc"
        start = time.perf_counter()
        run_montecarlo(study, out, workers=args.workers)
        wall = time.perf_counter() - start
        per = wall / args.trials
        projected = per * GOAL_TRIALS
        print(f"{study.name}: {args.trials} trials x {len(study.laws)} laws on {args.workers} workers")
        print(f"wall time {wall:.1f} s, {1e3 * per:.1f} ms per trial; {GOAL_TRIALS} trials: "
              f"{projected / 60:.1f} min, {projected / GOAL_S:.2f}x the goal of {GOAL_S / 60:.0f} min "
              f"({'met' if projected <= GOAL_S else 'not met'})", flush=True)
        summary = task_summary(task_trials(out))
    for r in summary.itertuples():
        held = round(r.share_holds * r.trials)
        print(f"  {r.law:<20} holds {held}/{r.trials} = {100 * r.share_holds:.2f} % "
              f"({r.trials_no_reference} trials without a reference)")
    print(f"load averages after: {load()}")


if __name__ == "__main__":
    main()
