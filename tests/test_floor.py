"""The floor of leg sensing (stewart_pin.analysis.sensing_floor, stewart_pin.montecarlo.trial_floors): zero
without kinematic errors whatever the mass estimates; against the first-order formula
``Ke Kx (Kx + Ke)^-1 J_b^-1 (l(x) + b - l_b(x))`` for one anchor error and for one reading
offset, its remainder shrinking as the square of the error; the reference's steady state
against a long run of the reference; the integral baseline settling at the floor; and the
floor of a shipped study's trials against the same computation made by hand."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from stewart_pin.analysis.sensing_floor import floor_pct, leg_sensing_steady_state, reference_steady_state
from stewart_pin.columns import WRENCH
from stewart_pin.model.groups import apply_estimates
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.parameters import ACTUAL
from stewart_pin.simulation.case import Case
from stewart_pin.simulation.environment import SpringDamper

FD = [20.0, -10.0, -150.0, 1.0, -2.0, 0.5]
KX = 5000.0


def case_with(sm, params, Ke=1e5, law="eq10_integral", duration=1.0, Fd=FD) -> Case:
    return Case.make(law, Fd, duration, params=params, environment=SpringDamper.make(Ke=Ke, model=sm),
                     kernel="taskspace")


def one_anchor(size: float):
    base = np.zeros((6, 3))
    base[2] = size * np.array([1.0, -0.5, 0.8])
    return ACTUAL.replace(base_anchor_offsets=tuple(map(tuple, base)))


def first_order(case: Case, sm) -> np.ndarray:
    """``Fe_floor - Fe_ref`` to first order: ``Ke Kx (Kx + Ke)^-1 J_b^-1 (l(x) + b - l_b(x))``
    at the reference's pose, from the two models' inverse kinematics and the believed Jacobian."""
    x = reference_steady_state(case, sm).x
    believed = Kinematics(apply_estimates(sm, case.params))
    b = np.asarray(case.params.leg_length_offsets, float)
    delta = np.linalg.solve(believed.jacobian(x), Kinematics(sm).leg_lengths(x) + b - believed.leg_lengths(x))
    Ke = case.environment.Ke
    return Ke * KX / (KX + Ke) * delta


def floor_difference(case: Case, sm) -> np.ndarray:
    return leg_sensing_steady_state(case, sm).Fe - reference_steady_state(case, sm).Fe


def test_without_kinematic_errors_the_floor_is_zero_whatever_the_masses(sm):
    heavy = ACTUAL.replace(platform_mass=30.0, upper_leg_mass=1.0, lower_leg_mass=9.0)
    for params in (None, heavy):
        case = case_with(sm, params, Ke=3e5)
        assert floor_pct(case, sm) < 1e-9
        np.testing.assert_allclose(leg_sensing_steady_state(case, sm).x, reference_steady_state(case, sm).x,
                                   atol=1e-13)


@pytest.mark.parametrize("kind", ["anchor", "reading offset"])
def test_one_kinematic_error_gives_the_first_order_floor_up_to_its_square(sm, kind):
    def params(size):
        if kind == "anchor":
            return one_anchor(size)
        return ACTUAL.replace(leg_length_offsets=(0.0, size, 0.0, 0.0, 0.0, 0.0))

    remainders = []
    for size in (1e-3, 5e-4):
        case = case_with(sm, params(size), Ke=2e5)
        exact, linear = floor_difference(case, sm), first_order(case, sm)
        assert np.linalg.norm(linear) > 1.0 * size / 1e-3  # of the order of Kx times the pose error
        remainders.append(np.linalg.norm(exact - linear))
        assert remainders[-1] <= 0.01 * np.linalg.norm(linear)
    assert 3.0 < remainders[0] / remainders[1] < 5.0  # second order: a quarter at half the error


def test_the_reference_steady_state_is_where_the_reference_run_settles(sm):
    """Eq. 9 with the exact model from the nominal pose, on a task with every wrench component
    non-zero, after 3 s (20 time constants of its slowest mode): the closed form to rounding."""
    from stewart_pin.simulation.dispatch import run_case

    for Ke in (2e4, 5e5):
        case = case_with(sm, None, Ke=Ke, law="eq9", duration=3.0)
        result = run_case(case, sm)
        assert result.status == "ok"
        final = result.data[list(WRENCH)].to_numpy(float)[-1]
        expected = reference_steady_state(case, sm).Fe
        assert np.linalg.norm(final - expected) <= 1e-9 * np.linalg.norm(expected)


def test_the_integral_baseline_settles_at_the_floor(sm):
    """Its integral drives Eq. 11's error to zero in its believed coordinates: it ends within 2 %
    of the floor's distance from the floor (its own linearization of Eq. 4 about x0 the rest)."""
    from stewart_pin.simulation.dispatch import run_case

    params = one_anchor(1e-4).replace(platform_mass=25.0)
    case = case_with(sm, params, duration=2.0)
    result = run_case(case, sm)
    assert result.status == "ok"
    final = result.data[list(WRENCH)].to_numpy(float)[-1]
    ref, floor = reference_steady_state(case, sm).Fe, leg_sensing_steady_state(case, sm).Fe
    assert np.linalg.norm(floor - ref) > 0.3  # N: a floor worth measuring
    assert np.linalg.norm(final - floor) <= 0.02 * np.linalg.norm(floor - ref)


def test_a_trials_floor_is_its_drawn_estimates_on_its_drawn_task(sm):
    from stewart_pin.montecarlo import load_montecarlo, sample_trial
    from stewart_pin.montecarlo.tasks import sample_tasks
    from stewart_pin.montecarlo.trial_floors import FLOOR, trial_floors
    from stewart_pin.studies.reader import study_path

    study = load_montecarlo(study_path("tasks_press_down"))
    floors = trial_floors(study, [3, 0], sm).set_index("trial")[FLOOR]
    for trial in (0, 3):
        draw, task = sample_trial(study, trial), sample_tasks(study.varies, study.seed, trial)
        case = case_with(sm, draw.params, Ke=task["environment.Ke"], Fd=task["task.Fd"])
        assert floors[trial] == pytest.approx(floor_pct(case, sm), rel=1e-9)
        assert 0.0 < floors[trial] < 100.0
    # the drawn anchors alone make the floor: the same trial with exact anchors has none
    exact = dataclasses.replace(study, errors={k: v for k, v in study.errors.items() if "anchor" not in k})
    assert trial_floors(exact, [0], sm)[FLOOR].iloc[0] < 1e-9


def test_the_summary_splits_each_laws_trials_at_the_floor():
    import pandas as pd

    from stewart_pin.robustness.findings import task_summary

    trials = pd.DataFrame({"study": "s", "law": "eq10_integral", "trial": range(5), "status": "ok",
                           "linear_stable": True, "final_to_reference_pct": [0.6, 2.1, 0.9, 1.5, 0.3],
                           "floor_pct": [0.5, 2.0, 3.0, 0.2, np.nan]})
    trials["holds"] = trials["final_to_reference_pct"] <= 1.0
    row = task_summary(trials).iloc[0]
    # above 1 %: trials 1 and 2 (2 of 5); trial 2 holds all the same, trial 3 fails below it
    assert row["share_floor_above_1pct"] == pytest.approx(0.4)
    assert row["share_holds_floor_below_1pct"] == pytest.approx(2 / 3)
    assert (row["fails_floor_below_1pct"], row["holds_floor_above_1pct"]) == (1, 1)
