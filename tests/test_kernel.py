"""The compiled kernels (stewart_pin.kernel) against the Python kernel, their oracle.

Measure of agreement. The log of a case has groups of six columns in one unit (pose,
twist, leg lengths, leg rates, leg forces, contact wrench, stiffness, impedance error);
:func:`disagreement` is the largest difference over the run in each group divided by the
group's largest magnitude in the Python run, the worst over the groups.

Tolerance. Rounding alone moves a run: the Python kernel against itself with the start
moved by 1e-15 m along z gave disagreements of 2.3e-13 to 7.8e-13 on the scenarios that
settle, and 4.9e-11 on the one that diverges and stops (values in :data:`PERTURBED`,
measured when this test was written). Two kernels that compute the same thing in another
order are no closer than that: each scenario's tolerance is ten times its value. The
compiled kernels measured 3e-15 to 1.9e-13 on the same scenarios.
"""

import dataclasses

import numpy as np
import pytest
from helpers import random_poses

from stewart_pin.environment import UnilateralSurface
from stewart_pin.kernel import KERNELS, run_case_compiled, run_cases_compiled, tip_acceleration
from stewart_pin.plant import Plant
from stewart_pin.sensing import SensorNoise
from stewart_pin.simulation import VaryingStiffnessGains, run_case
from stewart_pin.studies import load_study, study_path

PERTURBED = {
    "reference": 2.25e-13, "eq9": 7.79e-13, "eq10": 6.76e-13, "eq13": 7.58e-13,
    "press_down_eq13": 4.91e-13, "eq10_500hz": 7.37e-13, "eq13_250hz_stops": 4.87e-11,
    "eq13_continuous": 7.58e-13, "eq13_true_acc": 4.04e-13, "eq13_noise": 6.58e-13,
    "eq9_noise": 7.29e-13, "eq10_unilateral": 4.03e-13,
}
"""Disagreement of the Python kernel with itself, start moved by 1e-15 m along z (measured)."""
FACTOR = 10.0
"""Each scenario's tolerance is FACTOR times its PERTURBED value."""
GROUPS = [slice(1, 7), slice(7, 13)] + [slice(13 + 6 * k, 19 + 6 * k) for k in range(6)]
COMPILED = KERNELS[1:]


def disagreement(a, b) -> float:
    """Worst, over the column groups, of max |a - b| / max |a| (module docstring); the
    impedance error, a wrench residual that is pure rounding for the exact Eq. 9, is scaled
    by the larger of its own and the contact wrench's magnitude."""
    A, B = a.data.to_numpy(), b.data.to_numpy()
    worst = 0.0
    for g in GROUPS:
        scale = np.abs(A[:, g]).max()
        if g == GROUPS[-1]:
            scale = max(scale, np.abs(A[:, GROUPS[-3]]).max())
        if scale > 0.0:
            worst = max(worst, np.abs(A[:, g] - B[:, g]).max() / scale)
    return worst


def _paper(name, duration):
    return dataclasses.replace(load_study(study_path("paper")).case(name), duration=duration)


def _press_down(name, duration):
    return dataclasses.replace(load_study(study_path("paper_press_down")).case(name), duration=duration)


def scenarios():
    """(label, case) pairs: the paper's cases, both push directions, the unilateral surface,
    another control rate, the continuous mode, noise on, each law and acceleration mode."""
    eq13 = _paper("eq13", 0.3)
    # true leg accelerations: at the paper's gains this loop's oscillation grows (rounding
    # reaches O(1) by 0.2 s), so a quarter of them
    true_acc = VaryingStiffnessGains(eq13.gains.Gp / 4, eq13.gains.GI / 4, acceleration="true")
    noise = SensorNoise(l=1e-6, ld=1e-5, Fe=0.5, x=1e-6, xd=1e-5)
    surface = UnilateralSurface.make(xe=(0.0, 0.0, 0.5005, 0.0, 0.0, 0.0), side="above")
    return [
        ("reference", _paper("reference", 0.3)),
        ("eq9", _paper("eq9", 0.3)),
        ("eq10", _paper("eq10", 0.3)),
        ("eq13", eq13),
        ("press_down_eq13", _press_down("eq13", 0.3)),
        ("eq10_500hz", dataclasses.replace(_paper("eq10", 0.3), control_rate=500.0)),
        # 250 Hz control at the 250 N gains: the loop diverges and stops out of reach
        ("eq13_250hz_stops", dataclasses.replace(_paper("eq13_250_scaled", 0.3), control_rate=250.0)),
        ("eq13_continuous", dataclasses.replace(eq13, duration=0.1, control_rate=None)),
        ("eq13_true_acc", dataclasses.replace(eq13, duration=0.2, gains=true_acc)),
        ("eq13_noise", dataclasses.replace(eq13, duration=0.2, noise=noise, seed=7)),
        ("eq9_noise", dataclasses.replace(_paper("eq9", 0.2), noise=noise, seed=3)),
        ("eq10_unilateral", dataclasses.replace(_paper("eq10", 0.3), environment=surface)),
    ]


SCENARIOS = dict(scenarios())
_python_results = {}


def python_result(label, sm):
    if label not in _python_results:
        _python_results[label] = run_case(SCENARIOS[label], sm, kernel="python")
    return _python_results[label]


@pytest.mark.parametrize("kernel", COMPILED)
@pytest.mark.parametrize("label", list(SCENARIOS))
def test_compiled_kernel_agrees_with_python(sm, label, kernel):
    ref = python_result(label, sm)
    got = run_case_compiled(SCENARIOS[label], sm, kernel)
    assert (got.status, got.reason) == (ref.status, ref.reason)
    assert list(got.data.columns) == list(ref.data.columns)
    assert got.data.shape == ref.data.shape
    assert np.array_equal(got.data["t_s"], ref.data["t_s"])
    assert disagreement(ref, got) <= FACTOR * PERTURBED[label], disagreement(ref, got)
    if label.endswith("_stops"):
        assert ref.status == "out_of_reach" and len(ref.data) < len(np.arange(0, 0.3, 0.004))
    if label == "eq10_unilateral":  # the tip starts off the surface and then touches it
        assert ref.data["Fe_z_N"].iloc[0] == 0.0 and ref.data["Fe_z_N"].min() < -100.0


def test_noise_changes_the_run(sm):
    """The noisy scenario is really noisy (its agreement is not the noiseless run's)."""
    quiet = run_case_compiled(dataclasses.replace(SCENARIOS["eq13_noise"], noise=SensorNoise()), sm)
    assert disagreement(python_result("eq13_noise", sm), quiet) > 1e3 * PERTURBED["eq13_noise"]


def test_python_kernel_name_is_run_case(sm):
    case = _paper("eq10", 0.02)
    a, b = run_case(case, sm, kernel="python"), run_case_compiled(case, sm, "python")
    assert a.data.equals(b.data)


def test_batch_on_threads_equals_one_by_one(sm):
    cases = [SCENARIOS["eq13_noise"], SCENARIOS["eq9"], SCENARIOS["eq10_unilateral"]]
    batch = run_cases_compiled(cases, sm, "pinocchio", threads=2)
    for case, r in zip(cases, batch):
        one = run_case_compiled(case, sm, "pinocchio")
        assert r.case is case and (r.status, r.reason) == (one.status, one.reason)
        assert r.data.equals(one.data)


def test_taskspace_acceleration_matches_constraint_dynamics(sm):
    """The task-space reduction's tip acceleration against pin.constraintDynamics (Python
    plant) at random states, leg forces and tip wrenches."""
    plant = Plant(sm)
    rng = np.random.default_rng(4)
    for x in random_poses(8, seed=5):
        xd = rng.normal(0.0, 0.3, 6)
        tau = rng.normal(0.0, 300.0, 6)
        Fe = rng.normal(0.0, 100.0, 6)
        ref = plant.tip_acceleration(x, xd, tau, Fe)
        for kernel in COMPILED:
            got = tip_acceleration(sm, kernel, x, xd, tau, Fe)
            assert np.allclose(got, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max()), (kernel, got - ref)


def test_unknown_kernel_is_one_line_error(sm):
    from stewart_pin.errors import StewartPinError

    with pytest.raises(StewartPinError, match="unknown kernel 'fast'"):
        run_case_compiled(_paper("eq10", 0.01), sm, "fast")


def test_run_case_dispatches_on_kernel(sm):
    case = _paper("eq13", 0.02)
    a, b = run_case(case, sm, kernel="taskspace"), run_case_compiled(case, sm, "taskspace")
    assert a.data.equals(b.data)


@pytest.mark.parametrize("kernel", COMPILED)
def test_start_from_a_law_state(sm, kernel):
    """Started away from rest with a state of the Python law (Eq. 13: integral and filter
    memory), as the stability checks start near an equilibrium."""
    from stewart_pin.simulation import build_controller
    from stewart_pin.varying_stiffness import VaryingStiffnessState

    case = _paper("eq13", 0.1)
    law = build_controller(case, sm)
    state = VaryingStiffnessState(np.full(6, 1e-3), np.zeros(6), law.imp.Kx.copy(),
                                  np.full(6, 1e-3), np.full(6, 0.05))
    y0 = np.r_[0.0, 0.0, 0.5005, 0.0, 0.0, 0.0, np.zeros(6)]
    ref = run_case(case, sm, y0=y0, state0=state, kernel="python")
    got = run_case_compiled(case, sm, kernel, y0=y0, state0=state)
    fresh = run_case(case, sm, y0=y0, kernel="python")
    assert disagreement(ref, fresh) > 1e-6  # the state matters
    assert (got.status, len(got.data)) == (ref.status, len(ref.data))
    assert disagreement(ref, got) <= FACTOR * PERTURBED["eq13"]


@pytest.mark.parametrize("law, gains", [("eq9_fk", None), ("eq13", "normalized"), ("eq13", "task")])
def test_a_law_without_compiled_twin_runs_on_the_python_kernel(sm, law, gains):
    """Whatever the kernel setting, such a case gives the Python kernel's result exactly."""
    import stewart_pin as sp
    from stewart_pin.kernel import has_compiled_twin

    g = None if gains is None else sp.VaryingStiffnessGains(0.06, 0.6, error_space=gains)
    case = sp.Case.make(law, Fd=[40, -25, -500, 10, -6, 4], duration=0.03,
                        params=sp.table1_estimates(), gains=g, kernel="pinocchio")
    assert not has_compiled_twin(case)
    a, b = sp.run_case(case, sm), sp.run_case(case, sm, kernel="python")
    assert a.status == b.status and a.data.equals(b.data)
