"""Benchmark: a time series written as CSV, formatted in C++ against Python, in one run.

The table is ``stewart-pin paper``'s ``timeseries.csv`` (its ten cases, 1 s each at 1 kHz:
about 8,100 rows x 50 columns). Both writers go through
:func:`stewart_pin.outputs.export.write_csv` (the same bytes, checked here too), in turns,
best of ``--rounds`` each; printed: the two times and their ratio, and the machine's load.

Run: ``python benchmarks/bench_csv.py [--rounds N]`` (default 5).
"""

import argparse
import os
import tempfile
from pathlib import Path

from timing import best

from stewart_pin.outputs import export
from stewart_pin.studies.reader import load_study, study_path
from stewart_pin.studies.run import run_study


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    print("load:", " ".join(f"{v:.2f}" for v in os.getloadavg()), f"(1, 5, 15 min), {os.cpu_count()} cores")
    study = load_study(study_path("paper"))
    table = run_study(study, study.plant.load(), linear=False, sensitivity=False).timeseries
    compiled = export._compiled
    with tempfile.TemporaryDirectory() as d:
        paths = {k: Path(d) / f"{k}.csv" for k in ("compiled", "python")}

        def write(kind: str) -> None:
            export._compiled = compiled if kind == "compiled" else (lambda: None)
            try:
                export.write_csv(paths[kind], table)
            finally:
                export._compiled = compiled

        times = {k: [] for k in paths}
        for _ in range(args.rounds):
            for kind in paths:
                times[kind].append(best(lambda: write(kind), repeat=1))
        same = paths["compiled"].read_bytes() == paths["python"].read_bytes()
        size = paths["compiled"].stat().st_size
    c, p = min(times["compiled"]), min(times["python"])
    print(f"timeseries.csv of the paper's study, {len(table)} rows x {table.shape[1]} columns"
          f", {size / 1e6:.1f} MB; the same bytes: {same}")
    print(f"C++: {c * 1e3:.1f} ms, Python: {p * 1e3:.1f} ms (best of {args.rounds}); Python / C++ = {p / c:.1f}x")
    print("load at the end:", " ".join(f"{v:.2f}" for v in os.getloadavg()))


if __name__ == "__main__":
    main()
