"""Benchmark of building a law for a case: from scratch against from the kept values.

A case's law is built from its believed model (``apply_parameters``), Eq. 3's linearization
at that model's nominal pose (central differences, 24 inverse-dynamics passes) and Eq. 11's
Tustin filter; ``stewart_pin.control.believed`` makes the first two once per parameter set
and ``derivative_filter`` the filter once per ``(wc, T)``. Prints, in one run:

1. where the time of a law built from scratch goes (Eq. 13 of ``studies/paper.toml``,
   Table 1 estimates), best of ``--rounds``;
2. per registered law (the paper's Eq. 13 case as the template): the law built from scratch
   (a new believed model, its own linearization, ``scipy.signal.bilinear``: the build as it
   was before the kept values, and what the first case of a parameter set still costs)
   and built by ``build_controller`` once its parameter set has been seen (another case of
   the same estimates: the paper's seven Table 1 cases, a Monte Carlo trial's laws after
   its first, a benchmark's repeated case), in alternating rounds, best of ``--rounds``,
   and their ratio; both give the same law, bit for bit (``tests/test_law_build.py``).

The machine is shared: the load averages (as ``uptime``) are printed first and last.

Run: ``python benchmarks/bench_law_build.py [--rounds N]``.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # numpy's idle threads would take the other core

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import time  # noqa: E402
from unittest import mock  # noqa: E402

import numpy as np  # noqa: E402
import scipy.signal  # noqa: E402

from stewart_pin.control import registry, varying_stiffness  # noqa: E402
from stewart_pin.control.laws import LinearGains  # noqa: E402
from stewart_pin.model.dynamics import TaskSpaceDynamics  # noqa: E402
from stewart_pin.model.loading import apply_parameters, load_model  # noqa: E402
from stewart_pin.simulation.case import build_controller  # noqa: E402
from stewart_pin.studies.reader import load_study, study_path  # noqa: E402


def load() -> str:
    return "load " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def scipy_filter(wc, T):
    b, a = scipy.signal.bilinear([wc, 0.0], [1.0, wc], fs=1.0 / T)
    return b / a[0], a / a[0]


def from_scratch(case, sm):
    """The law built by its registry entry with nothing kept (as ``tests/test_law_build.py``'s oracle)."""
    with mock.patch.object(registry, "nominal_linearization", lambda dyn: dyn.linearize()), \
            mock.patch.object(varying_stiffness, "derivative_filter", scipy_filter):
        return build_controller(case, sm, TaskSpaceDynamics(apply_parameters(sm, case.params)))


def best_ms(fn, rounds: int) -> float:
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * min(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=30, help="alternating rounds, best of (default 30)")
    args = parser.parse_args()
    print(f"{load()} (first)")
    sm = load_model()
    template = load_study(study_path("paper")).case("eq13")

    # 1. the parts of a law built from scratch
    believed = apply_parameters(sm, template.params)
    dyn = TaskSpaceDynamics(believed)
    lin = dyn.linearize()
    wc, T = 2.0 * np.pi * template.gains.cutoff_hz, template.period
    parts = {
        "believed model (apply_parameters)": lambda: apply_parameters(sm, template.params),
        "TaskSpaceDynamics of it (Data, kinematics)": lambda: TaskSpaceDynamics(believed),
        "Eq. 3 linearization (24 inverse-dynamics passes)": lambda: dyn.linearize(),
        "gains of Eq. 8-10 and 14 (LinearGains)": lambda: LinearGains.from_linearization(lin, template.impedance),
        "Tustin filter (scipy.signal.bilinear)": lambda: scipy_filter(wc, T),
        "the whole Eq. 13 law from scratch": lambda: from_scratch(template, sm),
    }
    print(f"\n1. a law built from scratch, where the time goes (Eq. 13, Table 1 estimates; best of {args.rounds}):")
    for name, fn in parts.items():
        print(f"   {name:52s} {best_ms(fn, args.rounds):7.3f} ms")

    # 2. both ways, per law, alternating
    cases = {name: dataclasses.replace(template, name=name, law=name) for name in registry.LAW_REGISTRY}
    for case in cases.values():  # the parameter set seen; imports and first calls done
        build_controller(case, sm)
        from_scratch(case, sm)
    times: dict = {(name, way): [] for name in cases for way in ("scratch", "kept")}
    for _ in range(args.rounds):
        for name, case in cases.items():
            for way, build in (("scratch", from_scratch), ("kept", build_controller)):
                t0 = time.perf_counter()
                build(case, sm)
                times[name, way].append(time.perf_counter() - t0)
    print(f"\n2. building a law for a case, ms, best of {args.rounds} alternating rounds:")
    print(f"   {'law':16s} {'from scratch':>13s} {'kept values':>12s} {'ratio':>7s}")
    for name in cases:
        scratch, kept = (1e3 * min(times[name, way]) for way in ("scratch", "kept"))
        print(f"   {name:16s} {scratch:13.3f} {kept:12.3f} {scratch / kept:6.1f}x")
    print(f"\n{load()} (last)")


if __name__ == "__main__":
    main()
