"""Benchmark of building a law for a case: from scratch, from the kept values, and in Python.

A case's law is built from its believed model (``apply_parameters``), Eq. 3's linearization
at that model's nominal pose (in C++, ``compiled_nominal_linearization``: 12 inverse-dynamics
passes of central differences) and Eq. 11's Tustin filter; ``stewart_pin.control.believed``
makes the first two once per parameter set and ``derivative_filter`` the filter once per
``(wc, T)``. Prints, in one run:

1. where the time of a law built from scratch goes (Eq. 13 of ``studies/paper.toml``,
   Table 1 estimates), best of ``--rounds``, Eq. 3 both in C++ and in Python (its oracle,
   ``TaskSpaceDynamics.nominal_linearization``);
2. per registered law (the paper's Eq. 13 case as the template), in alternating rounds,
   best of ``--rounds``: the law of a new parameter set (a new believed model and its
   compiled Eq. 3, the gains; Eq. 11's filter as kept per cut-off and period, which a new
   parameter set does not change: what the first case of a parameter set costs, e.g. every
   Monte Carlo trial), the same with Eq. 3 in Python (the build where the extension cannot
   be loaded), their ratio, and the law built by ``build_controller`` once its parameter set
   has been seen (another case of the same estimates); kept and new give the same law bit
   for bit (``tests/test_law_build.py``).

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

from stewart_pin.control import believed as believed_values  # noqa: E402
from stewart_pin.control import registry, varying_stiffness  # noqa: E402
from stewart_pin.control.laws import LinearGains  # noqa: E402
from stewart_pin.model.compiled import (  # noqa: E402
    CompiledUnavailable,
    compiled_nominal_linearization,
)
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
    with mock.patch.object(registry, "nominal_linearization", compiled_nominal_linearization), \
            mock.patch.object(varying_stiffness, "derivative_filter", scipy_filter):
        return build_controller(case, sm, TaskSpaceDynamics(apply_parameters(sm, case.params)))


def new_parameter_set(case, sm):
    """The law of a parameter set not seen before: its believed model and Eq. 3 made anew
    (compiled), the filter as kept."""
    with mock.patch.object(registry, "nominal_linearization", compiled_nominal_linearization):
        return build_controller(case, sm, TaskSpaceDynamics(apply_parameters(sm, case.params)))


def _unavailable(dyn, h=None):
    raise CompiledUnavailable("the Python build, for the benchmark")


def in_python(case, sm):
    """A new parameter set with Eq. 3 in Python (the fallback where the extension cannot be loaded)."""
    with mock.patch.object(believed_values, "compiled_nominal_linearization", _unavailable):
        believed_values._LINEARIZATIONS.clear()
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
    lin = compiled_nominal_linearization(dyn)
    wc, T = 2.0 * np.pi * template.gains.cutoff_hz, template.period
    parts = {
        "believed model (apply_parameters)": lambda: apply_parameters(sm, template.params),
        "TaskSpaceDynamics of it (Data, kinematics)": lambda: TaskSpaceDynamics(believed),
        "Eq. 3, compiled (its spec, the model read, 12 passes)":
            lambda: compiled_nominal_linearization(TaskSpaceDynamics(apply_parameters(sm, template.params)))
            and None,
        "  of which the believed model and its dynamics":
            lambda: TaskSpaceDynamics(apply_parameters(sm, template.params)),
        "Eq. 3 in Python (12 passes, the oracle)": lambda: TaskSpaceDynamics(believed).nominal_linearization(),
        "gains of Eq. 8-10 and 14 (LinearGains)": lambda: LinearGains.from_linearization(lin, template.impedance),
        "Tustin filter (scipy.signal.bilinear)": lambda: scipy_filter(wc, T),
        "Tustin filter (derivative_filter, not kept)": lambda: varying_stiffness._tustin.__wrapped__(
            float(wc).hex(), (1.0 / T).hex()),
        "the whole Eq. 13 law from scratch": lambda: from_scratch(template, sm),
    }
    print(f"\n1. a law built from scratch, where the time goes (Eq. 13, Table 1 estimates; best of {args.rounds}):")
    for name, fn in parts.items():
        print(f"   {name:52s} {best_ms(fn, args.rounds):7.3f} ms")

    # 2. the three ways, per law, alternating
    cases = {name: dataclasses.replace(template, name=name, law=name) for name in registry.LAW_REGISTRY}
    ways = (("new", new_parameter_set), ("python", in_python), ("kept", build_controller))
    for case in cases.values():  # imports and first calls done
        for _, build in ways:
            build(case, sm)
    believed_values._LINEARIZATIONS.clear()
    for case in cases.values():  # the parameter set seen (its compiled Eq. 3 kept)
        build_controller(case, sm)
    times: dict = {(name, way): [] for name in cases for way, _ in ways}
    for _ in range(args.rounds):
        for name, case in cases.items():
            for way, build in ways:
                t0 = time.perf_counter()
                build(case, sm)
                times[name, way].append(time.perf_counter() - t0)
            build_controller(case, sm)  # the kept values back to the compiled terms
    print(f"\n2. building a law for a case, ms, best of {args.rounds} alternating rounds:")
    print(f"   {'law':16s} {'new parameter set':>18s} {'Eq. 3 in Python':>16s} {'ratio':>7s} {'kept values':>12s}")
    for name in cases:
        new, python, kept = (1e3 * min(times[name, way]) for way, _ in ways)
        print(f"   {name:16s} {new:18.3f} {python:16.3f} {python / new:6.1f}x {kept:12.3f}")
    print(f"\n{load()} (last)")


if __name__ == "__main__":
    main()
