"""Benchmark of the compiled kernels (issue 10).

Prints, measured in the same run:
1. one simulated second of the Eq. 13 closed loop (Table 1 estimates, 1 kHz control,
   1 ms RK4 step) on each kernel, the whole case (the law built in Python included), wall
   and CPU time (the kernels run in turns, best of 5), and the ratio to the Python kernel
   (goals: pinocchio >= 15x, taskspace >= 30x);
2. every other law's twin the same way (one simulated second of each case of
   ``studies/asymmetric_wrench.toml`` with a twin added after the paper's three laws: Eq. 9
   on forward kinematics, Eq. 13 in the readings ``task``, ``normalized``, ``projected``),
   best of 3, ratios to the Python kernel;
3. the batch call: the paper's ten cases on 1 and 2 threads (GIL released);
4. where the time of ``stewart-pin paper`` goes: importing the CLI module, ``--help``, and
   the modules the run imports (fresh interpreters), loading the model and study,
   simulating the ten cases on each kernel, then the stages one after the other (laws,
   runs, verdicts, reruns, time series and figures, the rest of the report) and as the
   command overlaps them; and the command end to end (a subprocess, default kernel, best
   of 3, with the load average) (goal <= 4 s).

It prints the machine's load averages (as ``uptime``) first and last: the ratios are taken
in one run, but a loaded machine moves them.

Run: ``python benchmarks/bench_kernel.py`` (``--paper``: part 4 alone).
"""

import dataclasses
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from timing import best

from stewart_pin.analysis.sensitivity import sensitivity_table
from stewart_pin.model.loading import load_model
from stewart_pin.outputs.report import write_result_outputs, write_study_report
from stewart_pin.simulation.case import KERNELS, build_controller
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.simulation.kernel import run_cases_compiled
from stewart_pin.studies.reader import load_study, study_path
from stewart_pin.studies.run import RERUN_THREADS_BESIDE, StudyRun, linear_verdicts, run_study


def best_interleaved(fns, repeat=5):
    """Best wall and CPU (process) time of each function, run in turns so that a change in
    the machine's load falls on all of them alike."""
    wall, cpu = {k: [] for k in fns}, {k: [] for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            w0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall[k].append(time.perf_counter() - w0)
            cpu[k].append(time.process_time() - c0)
    return {k: min(v) for k, v in wall.items()}, {k: min(v) for k, v in cpu.items()}


def run_wall(cmd):
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    return time.perf_counter() - t0, proc.returncode


def main():
    if "--paper" in sys.argv[1:]:  # part 4 alone
        paper_breakdown(load_model(), load_study(study_path("paper")))
        return
    print(f"load (uptime): {' '.join(f'{v:.2f}' for v in os.getloadavg())} (1, 5, 15 min), "
          f"{os.cpu_count()} cores")
    sm = load_model()
    study = load_study(study_path("paper"))
    case = study.case("eq13")
    wall, cpu = best_interleaved({k: (lambda k=k: run_case(case, sm, kernel=k)) for k in KERNELS})
    law = best(lambda: build_controller(case, sm), 5)
    print(f"building the Eq. 13 law in Python (the same for every kernel): {law * 1e3:.1f} ms")
    for k in KERNELS:
        goal = {"pinocchio": " (goal >= 15)", "taskspace": " (goal >= 30)"}.get(k, "")
        print(f"Eq. 13, 1 simulated s, kernel {k:9s}: wall {wall[k] * 1e3:7.1f} ms, CPU {cpu[k] * 1e3:7.1f} ms"
              f"  ratio to python: wall {wall['python'] / wall[k]:5.1f}x, CPU {cpu['python'] / cpu[k]:5.1f}x{goal}")

    twins = load_study(study_path("asymmetric_wrench"))
    for name in ("eq9_fk", "eq13_task", "eq13_normalized", "eq13_projected"):
        c = dataclasses.replace(twins.case(name), duration=1.0)
        wall, cpu = best_interleaved({k: (lambda k=k: run_case(c, sm, kernel=k)) for k in KERNELS}, repeat=3)
        for k in KERNELS:
            print(f"{name:15s} (asymmetric wrench), 1 simulated s, kernel {k:9s}: wall {wall[k] * 1e3:7.1f} ms, "
                  f"CPU {cpu[k] * 1e3:7.1f} ms  ratio to python: wall {wall['python'] / wall[k]:5.1f}x, "
                  f"CPU {cpu['python'] / cpu[k]:5.1f}x")

    for threads in (1, 2):
        t = best(lambda: run_cases_compiled(list(study.cases), sm, "pinocchio", threads), 2)
        print(f"batch: the paper's {len(study.cases)} cases on {threads} thread(s), pinocchio: {t:.2f} s")

    paper_breakdown(sm, study)


def paper_breakdown(sm, study):
    """Part 4: where the time of ``stewart-pin paper`` goes, and the command end to end.

    The stages in this process (warm: the imports done) one after the other, then
    :func:`run_study` as the command calls it (the verdicts beside the runs, the reruns
    beside the writing of the time series and figures); in fresh interpreters the imports
    and the command itself (best of 3 each)."""
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    py = sys.executable
    cli = min(run_wall([py, "-c", "import stewart_pin.cli.main"])[0] for _ in range(3))
    helps = {args: min(run_wall([py, "-m", "stewart_pin.cli.main", *args])[0] for _ in range(3))
             for args in (("--help",), ("paper", "--help"))}
    start = ("import stewart_pin.cli.main, stewart_pin.cli.simulate, stewart_pin.studies.reader, "
             "stewart_pin.model.loading, stewart_pin.outputs.report, stewart_pin.studies.run, "
             "stewart_pin.simulation.kernel")
    imports = min(run_wall([py, "-c", start])[0] for _ in range(3))
    later = min(run_wall([py, "-c", start + ", stewart_pin.analysis.steady_state, stewart_pin.outputs.plots"])[0]
                for _ in range(3))
    print(f"stewart-pin paper, where the time goes (load {load}):")
    print(f"  fresh interpreter: import stewart_pin.cli.main {cli:.2f} s; stewart-pin --help "
          f"{helps[('--help',)]:.2f} s, paper --help {helps[('paper', '--help')]:.2f} s; "
          f"the modules the paper run imports at its start {imports:.2f} s, with those it imports "
          f"later (python-control in the verdicts' thread, Matplotlib for the figures) {later:.2f} s")
    import stewart_pin.analysis.steady_state  # noqa: F401
    import stewart_pin.outputs.plots  # noqa: F401  (warm from here: the imports are timed above, fresh)

    t0 = time.perf_counter()
    load_model(), load_study(study_path("paper"))
    print(f"  model and study loading {time.perf_counter() - t0:.2f} s")
    for k in KERNELS:
        t0 = time.perf_counter()
        [run_case(c, sm, kernel=k) for c in study.cases]
        print(f"  simulation of the {len(study.cases)} cases, kernel {k:9s} {time.perf_counter() - t0:.2f} s")
    t0 = time.perf_counter()
    laws = [build_controller(c, sm) for c in study.cases]
    t1 = time.perf_counter()
    results = [run_case(c, sm, kernel="pinocchio", controller=law) for c, law in zip(study.cases, laws)]
    t2 = time.perf_counter()
    linear = linear_verdicts(results, sm)
    t3 = time.perf_counter()
    sensitivity_table(results, sm, controllers=laws, threads=RERUN_THREADS_BESIDE)
    t4 = time.perf_counter()
    print(f"  one after the other: the laws {t1 - t0:.2f} s, the runs (pinocchio) {t2 - t1:.2f} s, "
          f"equilibria + linear verdicts {t3 - t2:.2f} s, the 1e-12 m reruns on {RERUN_THREADS_BESIDE} "
          f"thread(s) {t4 - t3:.2f} s")
    with tempfile.TemporaryDirectory() as out:
        run = StudyRun(study, sm, results, linear=linear)
        t0 = time.perf_counter()
        write_result_outputs(run, Path(out))
        t1 = time.perf_counter()
        write_study_report(run, Path(out), results_written=True)
        t2 = time.perf_counter()
        print(f"  report: timeseries.csv and the figures {t1 - t0:.2f} s, the rest (metrics, claims) "
              f"{t2 - t1:.2f} s")
        t0 = time.perf_counter()
        run = run_study(study, sm, meanwhile=lambda r: write_result_outputs(r, Path(out)))
        write_study_report(run, Path(out), results_written=True)
        print(f"  as the command runs them (verdicts beside the runs, reruns beside the time series "
              f"and figures): {time.perf_counter() - t0:.2f} s")
        ends = [run_wall([py, "-m", "stewart_pin.cli.main", "paper", "--out", f"{out}/e{i}", "--quiet"])
                for i in range(3)]
    codes = {rc for _, rc in ends}
    print(f"stewart-pin paper end to end (default kernel), best of 3: {min(t for t, _ in ends):.2f} s "
          f"(all: {', '.join(f'{t:.2f}' for t, _ in ends)}; exit {', '.join(map(str, sorted(codes)))}; "
          f"load before {load}); goal <= 4 s")
    print(f"load at the end (uptime): {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
