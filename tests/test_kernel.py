"""The compiled kernels (stewart_pin.simulation.kernel) against the Python kernel, their oracle.

Measure of agreement. The log of a case has groups of six columns in one unit (pose,
twist, leg lengths, leg rates, leg forces, contact wrench, stiffness, impedance error);
:func:`disagreement` is the largest difference over the run in each group divided by the
group's largest magnitude in the Python run, the worst over the groups.

Tolerance. Rounding alone moves a run: the Python kernel against itself with the start
moved by 1e-15 m along z gave disagreements of 2.3e-13 to 7.8e-13 on the scenarios that
settle, and 4.9e-11 on the one that diverges and stops (values in :data:`PERTURBED`,
measured when this test was written). Two kernels that compute the same thing in another
order are no closer than that: each scenario's tolerance is ten times its value. The
compiled kernels measured 3e-15 to 1.9e-13 on the same scenarios. The twins added later
(:data:`TWINS`: Eq. 9 on forward kinematics, Eq. 13's readings ``task``, ``normalized``,
``projected``) were measured the same way: 1.5e-13 to 2.2e-12, and 4.0e-11 for
``projected`` at 500 Hz. The rows with the controller's leg-length offsets on
(:data:`LEG_OFFSETS`, ``*_offsets``) too: perturbed 5.6e-13 to 8.9e-13, compiled 4.3e-15
to 2.6e-13. The integral baseline's rows (``eq10_integral*``,
:func:`integral_scenarios`): perturbed 1.5e-13 to 5.6e-13. The rows of Eq. 13's reading
``smooth`` and of its bounds (:func:`bound_scenarios`): perturbed 3.4e-13 to 1.2e-12,
compiled 3.6e-15 to 2.1e-12. The rows of Eq. 9 with integral action (``eq9_integral*``,
:func:`eq9_integral_scenarios`): perturbed 1.3e-13 to 5.5e-13, compiled 4.2e-15 to 4.3e-14.
"""

import dataclasses

import numpy as np
import pytest
from helpers import random_poses

from stewart_pin.control.integral import IntegralGains
from stewart_pin.control.sensing import SensorNoise
from stewart_pin.errors import StewartPinError
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.plant import Plant
from stewart_pin.simulation.case import VaryingStiffnessGains
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.simulation.environment import UnilateralSurface
from stewart_pin.simulation.kernel import (
    COMPILED_KERNELS,
    run_case_compiled,
    run_cases_compiled,
    tip_acceleration,
)
from stewart_pin.studies.reader import load_study, study_path

PERTURBED = {
    "reference": 2.25e-13, "eq9": 7.79e-13, "eq10": 6.76e-13, "eq13": 7.58e-13,
    "press_down_eq13": 4.91e-13, "eq10_500hz": 7.37e-13, "eq13_250hz_stops": 4.87e-11,
    "eq13_continuous": 7.58e-13, "eq13_true_acc": 4.04e-13, "eq13_noise": 6.58e-13,
    "eq9_noise": 7.29e-13, "eq10_unilateral": 4.03e-13, "eq9_fk": 7.31e-13,
    "press_down_eq9_fk": 1.45e-13, "eq9_fk_noise": 7.12e-13, "eq9_fk_500hz": 6.84e-13,
    "eq13_task": 6.95e-13, "press_down_eq13_task": 5.08e-13, "eq13_task_noise": 5.16e-13,
    "eq13_task_500hz": 6.15e-13, "eq13_normalized": 1.32e-12,
    "press_down_eq13_normalized": 3.43e-13, "eq13_normalized_noise": 2.87e-12,
    "eq13_normalized_500hz": 1.05e-10, "eq13_projected": 6.97e-13,
    "press_down_eq13_projected": 5.56e-13, "eq13_projected_noise": 4.66e-13,
    "eq13_projected_500hz": 5.13e-13, "eq10_offsets": 6.23e-13, "eq13_offsets": 8.62e-13,
    "eq13_offsets_noise": 8.9e-13, "eq13_normalized_offsets": 5.57e-13, "eq9_fk_offsets": 7.85e-13,
    "eq13_task_offsets": 7.81e-13, "eq13_projected_offsets": 5.91e-13,
    "eq10_integral": 4.88e-13, "press_down_eq10_integral": 1.5e-13, "eq10_integral_true_acc": 4.62e-13,
    "eq10_integral_noise": 3.35e-13, "eq10_integral_500hz": 4.75e-13, "eq10_integral_offsets": 5.64e-13,
    "eq13_smooth": 8.3e-13, "press_down_eq13_smooth": 3.41e-13, "eq13_smooth_offsets": 1.24e-12,
    "eq13_leg_bounded": 5.26e-13, "eq13_projected_bounded": 7.54e-13, "eq13_normalized_bounded": 1.01e-12,
    "eq9_integral": 5.54e-13, "press_down_eq9_integral": 1.34e-13, "eq9_integral_noise": 4.73e-13,
    "eq9_integral_500hz": 4.81e-13,
}
"""Disagreement of the Python kernel with itself, start moved by 1e-15 m along z (printed by
tests/perturbed_tolerances.py; a compiled kernel is allowed FACTOR times it)."""
FACTOR = 10.0
"""Each scenario's tolerance is FACTOR times its PERTURBED value."""
GROUPS = [slice(1, 7), slice(7, 13)] + [slice(13 + 6 * k, 19 + 6 * k) for k in range(6)]
COMPILED = COMPILED_KERNELS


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


def _asymmetric(name, duration):
    return dataclasses.replace(load_study(study_path("asymmetric_wrench")).case(name), duration=duration)


TWINS = {"eq9_fk": "eq9_fk", "eq13_task": "eq13_task", "eq13_normalized": "eq13_normalized",
         "eq13_projected": "eq13_projected"}
"""The laws whose twins came after the paper's three (label: case of asymmetric_wrench.toml,
a desired wrench with all six components non-zero, where the readings of Eq. 12 differ)."""
PRESS_DOWN_GAINS = {"eq13_task": -50.0, "eq13_normalized": 30.0, "eq13_projected": 50.0}
"""``gp_times_fd`` of each reading pressing down (``gi_times_fd`` ten times it): the magnitudes
of asymmetric_wrench.toml; ``task`` takes the literal reading's sign change (the sign of
its z loop is that of ``Gp dz``), the other two compensate with positive gains both ways."""


def _press_down_twin(label, duration):
    """A twin's law on the paper's case pressing down (Fd = +500 N along z)."""
    if label == "eq9_fk":
        return dataclasses.replace(_press_down("eq9", duration), law="eq9_fk")
    case = _press_down("eq13", duration)
    gp = PRESS_DOWN_GAINS[label] / 500.0
    gains = dataclasses.replace(case.gains, Gp=gp, GI=10.0 * gp, error_space=label.split("_")[1])
    return dataclasses.replace(case, gains=gains)


def twin_scenarios(noise):
    """Each twin's rows: pushing up (the asymmetric wrench) and down (the paper's case),
    noise on, a 500 Hz control rate."""
    out = []
    for label, name in TWINS.items():
        case = _asymmetric(name, 0.3)
        out += [(label, case), (f"press_down_{label}", _press_down_twin(label, 0.3)),
                (f"{label}_noise", dataclasses.replace(case, duration=0.2, noise=noise, seed=5)),
                (f"{label}_500hz", dataclasses.replace(case, control_rate=500.0))]
    return out


LEG_OFFSETS = (1e-4, -5e-5, 3e-5, -8e-5, 6e-5, -2e-5)
"""The controller's leg-length offsets (m) of the ``*_offsets`` rows: the compiled path gets
them in its noise array (:func:`stewart_pin.simulation.kernel.noise_array`)."""


def offset_scenarios(noise):
    """Each law that reads leg lengths with the readings off by :data:`LEG_OFFSETS`: the
    paper's case (``normalized`` at its tuned 43.125 / 431.25: on the asymmetric wrench, with
    its small torques as divisors, these offsets throw it out of its stroke within 16 ms, a
    run too short and violent to compare), the other twins on the asymmetric wrench, and one
    row with noise on top."""
    def biased(case):
        return dataclasses.replace(case, params=case.params.replace(leg_length_offsets=LEG_OFFSETS),
                                   params_name="offsets")

    eq13 = biased(_paper("eq13", 0.3))
    gp = 43.125037891350104 / 500.0
    normalized = dataclasses.replace(eq13, gains=dataclasses.replace(
        eq13.gains, Gp=gp, GI=10.0 * gp, error_space="normalized"))
    return [("eq10_offsets", biased(_paper("eq10", 0.3))), ("eq13_offsets", eq13),
            ("eq13_offsets_noise", dataclasses.replace(eq13, duration=0.2, noise=noise, seed=7)),
            ("eq13_normalized_offsets", normalized)] + [
        (f"{label}_offsets", biased(_asymmetric(label, 0.3)))
        for label in ("eq9_fk", "eq13_task", "eq13_projected")]


def integral_scenarios(noise):
    """The integral baseline (``eq10_integral``) on the paper's Eq. 10 case (Table 1's
    estimates): pushing up and down, the simulator's accelerations, noise on, another
    control rate, the leg-length offsets."""
    def integral(case, **changes):
        return dataclasses.replace(case, law="eq10_integral", name="eq10_integral", integral=IntegralGains(),
                                   **changes)

    case = integral(_paper("eq10", 0.3))
    return [("eq10_integral", case), ("press_down_eq10_integral", integral(_press_down("eq10", 0.3))),
            ("eq10_integral_true_acc", dataclasses.replace(case, duration=0.2,
                                                           integral=IntegralGains(acceleration="true"))),
            ("eq10_integral_noise", dataclasses.replace(case, duration=0.2, noise=noise, seed=11)),
            ("eq10_integral_500hz", dataclasses.replace(case, control_rate=500.0)),
            ("eq10_integral_offsets", dataclasses.replace(
                case, params=case.params.replace(leg_length_offsets=LEG_OFFSETS), params_name="offsets"))
            ] + eq9_integral_scenarios(noise)


def eq9_integral_scenarios(noise):
    """Eq. 9 with integral action (``eq9_integral``) on the paper's Eq. 9 case (Table 1's
    estimates): pushing up and down, noise on (the pose and twist too), another control rate."""
    def integral(case, **changes):
        return dataclasses.replace(case, law="eq9_integral", name="eq9_integral", integral=IntegralGains(),
                                   **changes)

    case = integral(_paper("eq9", 0.3))
    return [("eq9_integral", case), ("press_down_eq9_integral", integral(_press_down("eq9", 0.3))),
            ("eq9_integral_noise", dataclasses.replace(case, duration=0.2, noise=noise, seed=13)),
            ("eq9_integral_500hz", dataclasses.replace(case, control_rate=500.0))]


def _small_axis_bias(name, duration):
    return dataclasses.replace(load_study(study_path("robustness/small_axis_bias")).case(name), duration=duration)


def bound_scenarios():
    """Eq. 13's reading ``smooth`` (pushing up on the asymmetric wrench, pressing down, and on the
    small-axis case with leg-length offsets) and the bounds of ``Kx_hat`` with anti-windup, active:
    the literal reading on the paper's case within [-20, -10] Kx0 (its unbounded stiffness runs
    from -42.6 to -8.7 Kx0, both bounds are met), ``projected`` (one integral) within [0.99, 1.01]
    Kx0 on the asymmetric wrench, ``normalized`` with its ratio capped and its stiffness bounded on
    the small-axis case."""
    def bounded(case, low, high, **more):
        return dataclasses.replace(case, gains=dataclasses.replace(case.gains, kx_min=low, kx_max=high, **more))

    smooth = _asymmetric("eq13_normalized", 0.3)
    smooth = dataclasses.replace(smooth, gains=dataclasses.replace(smooth.gains, error_space="smooth"))
    down = _press_down("eq13", 0.3)
    gp = 30.0 / 500.0
    down = dataclasses.replace(down, gains=dataclasses.replace(down.gains, Gp=gp, GI=10.0 * gp,
                                                               error_space="smooth"))
    return [("eq13_smooth", smooth), ("press_down_eq13_smooth", down),
            ("eq13_smooth_offsets", _small_axis_bias("eq13_smooth", 0.3)),
            ("eq13_leg_bounded", bounded(_paper("eq13", 0.3), -20.0, -10.0)),
            ("eq13_projected_bounded", bounded(_asymmetric("eq13_projected", 0.3), 0.99, 1.01)),
            ("eq13_normalized_bounded", _small_axis_bias("eq13_normalized_bounded", 0.3))]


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
    ] + twin_scenarios(noise) + offset_scenarios(noise) + integral_scenarios(noise) + bound_scenarios()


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


@pytest.mark.parametrize("kernel", COMPILED)
def test_a_failing_forward_kinematics_stops_every_kernel_alike(sm, kernel):
    """Leg lengths with 0.3 m of noise: Newton's forward kinematics (Eq. 9 on FK) diverges
    at the fifth sample, and the run ends there as ``controller_failed`` on every kernel,
    with the Python kernel's rows before it. Which of Newton's two failures comes first (a
    pivot exactly zero, or 50 iterations) is decided by rounding in a diverging iteration:
    the Python kernel itself, from the same leg lengths and warm start, ends with one text
    with the loaded model and the other with the controller's copy of it (its universal
    frames 2e-16 apart), as measured when this test was written; so the reason is compared
    up to the failure's kind."""
    case = dataclasses.replace(SCENARIOS["eq9_fk"], duration=0.05, noise=SensorNoise(l=0.3), seed=1)
    ref, got = run_case(case, sm, kernel="python"), run_case_compiled(case, sm, kernel)
    assert ref.status == got.status == "controller_failed"
    prefix = "t = 0.0040 s: controller: forward kinematics"
    assert ref.reason.startswith(prefix) and got.reason.startswith(prefix), (ref.reason, got.reason)
    assert got.data.shape == ref.data.shape == (4, len(ref.data.columns))
    assert disagreement(ref, got) <= FACTOR * PERTURBED["eq9_fk"]


def test_noise_changes_the_run(sm):
    """The noisy scenario is really noisy (its agreement is not the noiseless run's)."""
    quiet = run_case_compiled(dataclasses.replace(SCENARIOS["eq13_noise"], noise=SensorNoise()), sm)
    assert disagreement(python_result("eq13_noise", sm), quiet) > 1e3 * PERTURBED["eq13_noise"]


def test_python_kernel_name_is_the_python_loop(sm):
    from stewart_pin.simulation.case import simulate

    case = _paper("eq10", 0.02)
    a, b = run_case(case, sm, kernel="python"), simulate(case, sm)
    assert a.data.equals(b.data)
    with pytest.raises(StewartPinError, match="unknown kernel 'python'"):
        run_case_compiled(case, sm, "python")  # not a compiled kernel: no silent fallback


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


def test_taskspace_acceleration_with_inertia_on_every_joint(sm):
    """The task-space kernel writes each leg's two universal revolutes as one Pinocchio
    universal joint where the first carries no inertia (the project's URDFs). With an inertia
    on the first revolute of three legs, those legs keep their two joints: the same tip
    acceleration as pin.constraintDynamics (Python plant) either way."""
    import pinocchio as pin

    model = sm.model.copy()
    for leg in sm.legs[:3]:
        model.inertias[leg.u1] = pin.Inertia(0.7, np.array([0.0, 0.01, 0.02]),
                                             np.diag([3e-3, 2e-3, 1e-3]))
    heavy = dataclasses.replace(sm, model=model)
    assert heavy.total_mass() == pytest.approx(sm.total_mass() + 2.1)
    rng = np.random.default_rng(8)
    for x in random_poses(4, seed=9):
        xd, tau, Fe = rng.normal(0.0, 0.3, 6), rng.normal(0.0, 300.0, 6), rng.normal(0.0, 100.0, 6)
        for robot in (sm, heavy):
            ref = Plant(robot).tip_acceleration(x, xd, tau, Fe)
            got = tip_acceleration(robot, "taskspace", x, xd, tau, Fe)
            assert np.allclose(got, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max()), got - ref
        a, b = (tip_acceleration(robot, "taskspace", x, xd, tau, Fe) for robot in (heavy, sm))
        assert np.abs(a - b).max() > 1e-5 * np.abs(b).max()  # the inertias matter


def test_unknown_kernel_is_one_line_error(sm):
    with pytest.raises(StewartPinError, match="unknown kernel 'fast'"):
        run_case_compiled(_paper("eq10", 0.01), sm, "fast")


def test_run_case_dispatches_on_kernel(sm):
    case = _paper("eq13", 0.02)
    a, b = run_case(case, sm, kernel="taskspace"), run_case_compiled(case, sm, "taskspace")
    assert a.data.equals(b.data)


@pytest.mark.parametrize("kernel", COMPILED)
@pytest.mark.parametrize("label", ["eq13", "eq13_projected"])
def test_start_from_a_law_state(sm, kernel, label):
    """Started away from rest with a state of the Python law (Eq. 13: integral and filter
    memory; ``projected``: one integral), as the stability checks start near an equilibrium."""
    from stewart_pin.control.varying_stiffness import VaryingStiffnessState
    from stewart_pin.simulation.case import build_controller

    case = dataclasses.replace(SCENARIOS[label], duration=0.1)
    law = build_controller(case, sm)
    state = VaryingStiffnessState(np.full(law.r, 1e-3), np.zeros(law.r), law.imp.Kx.copy(),
                                  np.full(6, 1e-3), np.full(6, 0.05))
    y0 = np.r_[0.0, 0.0, 0.5005, 0.0, 0.0, 0.0, np.zeros(6)]
    ref = run_case(case, sm, y0=y0, state0=state, kernel="python")
    got = run_case_compiled(case, sm, kernel, y0=y0, state0=state)
    fresh = run_case(case, sm, y0=y0, kernel="python")
    assert disagreement(ref, fresh) > 1e-6  # the state matters
    assert (got.status, len(got.data)) == (ref.status, len(ref.data))
    assert disagreement(ref, got) <= FACTOR * PERTURBED[label]


def test_every_law_and_reading_has_a_compiled_twin(sm):
    """Every registered law, and Eq. 13 in every reading of Eq. 12, has its twin (its kind a
    ``_kernel.LawKind``) and its rows in the agreement test above; the one other kind is that
    of a law written in Python (called back, no twin: tests/test_python_law_kernel.py)."""
    from stewart_pin.control.registry import LAW_REGISTRY
    from stewart_pin.control.varying_stiffness import ERROR_SPACES
    from stewart_pin.simulation.case import build_controller
    from stewart_pin.simulation.kernel import PYTHON_KIND, _extension

    covered = {c.law if c.law != "eq13" else f"eq13_{c.gains.error_space}" for c in SCENARIOS.values()}
    assert covered == {law for law in LAW_REGISTRY if law != "eq13"} | {f"eq13_{e}" for e in ERROR_SPACES}
    kinds = {}
    for case in SCENARIOS.values():
        law = build_controller(case, sm)
        assert isinstance(law, LAW_REGISTRY[case.law].law_class)
        kinds[case.law] = law.compiled_constants().kind
    assert set(kinds.values()) | {PYTHON_KIND} == set(_extension().LawKind.__members__)
    assert PYTHON_KIND not in kinds.values()
    assert len(set(kinds.values())) == len(LAW_REGISTRY)  # one twin per law


@pytest.mark.parametrize("kernel", COMPILED)
def test_a_twin_runs_compiled(sm, kernel):
    """A twin's case with a compiled kernel is not the Python run (it is computed in C++,
    in another order: equal to rounding, not bit for bit)."""
    case = dataclasses.replace(SCENARIOS["eq13_projected"], duration=0.05)
    a, b = run_case(case, sm, kernel=kernel), run_case(case, sm, kernel="python")
    assert not a.data.equals(b.data)
    assert disagreement(b, a) <= FACTOR * PERTURBED["eq13_projected"]


@pytest.mark.parametrize("plant", ["motion_platform", "precision_hexapod"])
@pytest.mark.parametrize("name", ["reference", "eq13"])
def test_compiled_kernels_agree_on_the_shipped_hexapods(plant, name):
    """The shipped 2633 kg platform and the 2.58 kg precision hexapod of a CAD-style URDF
    (other models than ``sm``): each compiled kernel against the Python kernel, within FACTOR
    times the Python kernel's disagreement with itself from the start moved by 1e-15 m along
    z (measured here, as tests/perturbed_tolerances.py does)."""
    study = load_study(study_path(f"hexapods/{plant}"))
    big = study.plant.load()
    case = dataclasses.replace(study.case(name), duration=0.3)
    ref = run_case(case, big, kernel="python")
    x_start = Kinematics(big).x0 + np.r_[0.0, 0.0, 1e-15, 0.0, 0.0, 0.0]
    perturbed = disagreement(ref, run_case(dataclasses.replace(case, x_start=x_start), big, kernel="python"))
    assert 0.0 < perturbed < 1e-10
    for kernel in COMPILED:
        got = run_case_compiled(case, big, kernel)
        assert (got.status, got.reason) == (ref.status, ref.reason) == ("ok", "")
        assert got.data.shape == ref.data.shape
        assert disagreement(ref, got) <= FACTOR * perturbed, (kernel, disagreement(ref, got), perturbed)
