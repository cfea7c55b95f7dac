"""Eq. 13's bounds (``max_gain_ratio``, ``kx_min``, ``kx_max``, anti-windup) and its reading
``"smooth"`` (``Eq13VaryingStiffnessLaw``).

Independent references: the per-axis factors in closed form from ``Fd``; the unbounded law,
bit for bit, where no bound is reached; a hand-written conditional integration of a constant
error; the simulator's stiffness column against the bounds.
"""

import dataclasses

import numpy as np
import pytest

from stewart_pin.control.sensing import LegMeasurement
from stewart_pin.errors import StewartPinError
from stewart_pin.simulation.case import build_controller
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, study_path

FD = np.array([-30.0, 20.0, -420.0, -6.0, 9.0, -3.0])


def _case(name, **gains):
    case = load_study(study_path("robustness/small_axis_bias")).case(name)
    return dataclasses.replace(case, gains=dataclasses.replace(case.gains, **gains))


def _factors(law):
    """``n`` of ``e = diag(n) J^T e``, read off the law's error matrices (``Ef = diag(n)``)."""
    return np.diag(law.Ef)


def test_smooth_factor_is_the_regularized_inverse(sm):
    law = build_controller(_case("eq13_smooth"), sm)
    force = np.linalg.norm(FD[:3])
    eps = law.vs.smooth_eps
    expected = [-force * f / (f * f + eps * eps * force * force) for f in FD]
    np.testing.assert_allclose(_factors(law), expected, rtol=1e-15)
    assert np.abs(_factors(law)).max() <= 1.0 / (2.0 * eps)
    # far from zero it is normalized's -|Fd| / Fd_i: z within (eps |Fd| / Fd_z)^2 relative
    normalized = _factors(build_controller(_case("eq13_normalized"), sm))
    assert abs(_factors(law)[2] / normalized[2] - 1.0) <= 1.01 * (eps * force / FD[2]) ** 2


def test_smooth_factor_is_continuous_where_normalized_is_not(sm):
    """A component of Fd through zero: normalized's factor jumps from -inf to +inf (capped only by
    the exception at 0), smooth's goes through 0."""
    n = {}
    for space in ("normalized", "smooth"):
        n[space] = [_factors(build_controller(dataclasses.replace(
            _case(f"eq13_{space}"), Fd=np.r_[FD[:5], fz]), sm))[5] for fz in (-1e-6, 0.0, 1e-6)]
    assert abs(n["normalized"][0]) > 1e8 and n["normalized"][1] == 0.0
    assert max(abs(v) for v in n["smooth"]) < 1e-5 and n["smooth"][1] == 0.0


def test_max_gain_ratio_caps_the_factor_keeping_its_sign(sm):
    force = np.linalg.norm(FD[:3])
    law = build_controller(_case("eq13_normalized", max_gain_ratio=5.0), sm)
    expected = np.where(force / np.abs(FD) > 5.0, -np.sign(FD) * 5.0, -force / FD)
    np.testing.assert_array_equal(_factors(law), expected)
    assert np.sum(np.abs(_factors(law)) == 5.0) == 5  # all but z reach the cap here


def test_bounds_never_reached_are_the_unbounded_law_bit_for_bit(sm):
    """Bounds far from anything the run reaches (normalized on the asymmetric wrench, its
    factors at most 126, its stiffness bounded by 1e6 Kx0 and never near it): the same rows,
    Python and compiled."""
    base = dataclasses.replace(load_study(study_path("asymmetric_wrench")).case("eq13_normalized"), duration=0.2)
    far = dataclasses.replace(base, gains=dataclasses.replace(base.gains, max_gain_ratio=1e6,
                                                              kx_min=-1e6, kx_max=1e6))
    for kernel in ("python", "pinocchio"):
        a, b = run_case(base, sm, kernel=kernel), run_case(far, sm, kernel=kernel)
        assert (a.status, a.reason) == (b.status, b.reason)
        assert a.data.equals(b.data), kernel


def test_anti_windup_holds_the_integral_while_the_bound_is_passed(sm):
    """A constant leg-length error on the paper's literal reading: the integral grows by T e per
    sample until Kx_hat passes kx_max, then stays; the stiffness is the clip of Eq. 12's value."""
    case = load_study(study_path("paper")).case("eq13")
    case = dataclasses.replace(case, gains=dataclasses.replace(case.gains, Gp=np.zeros(6), kx_max=1.5))
    law = build_controller(case, sm)
    m = LegMeasurement(0.0, law.l0 + 1e-3, np.zeros(6), law.Fd.copy())
    state = law.initial_state()
    e = law.impedance_error(m, np.zeros(6))
    push = law.imp.Kx * law.vs.GI * e
    assert np.all(push > 0)  # this error drives every axis up
    z = np.zeros(6)
    for _ in range(400):
        state, _ = law.step(state, m)
        tentative = z + law.T * e
        over = law.imp.Kx * (1.0 + law.vs.GI * tentative) > 1.5 * law.imp.Kx
        z = np.where(over, z, tentative)  # conditional integration, by hand
        np.testing.assert_allclose(state.integral, z, rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(state.stiffness,
                                   np.minimum(law.imp.Kx * (1.0 + law.vs.GI * z), 1.5 * law.imp.Kx),
                                   rtol=1e-12)
    # reached: held within one integration step of the bound, and held for good
    assert np.all(1.5 * law.imp.Kx - state.stiffness <= law.T * push)
    held = state.integral.copy()
    for _ in range(50):
        state, _ = law.step(state, m)
    np.testing.assert_array_equal(state.integral, held)
    # no windup: the held integral is the last one within the bound
    assert np.all(law.imp.Kx * (1.0 + law.vs.GI * state.integral) <= 1.5 * law.imp.Kx)


def test_the_stiffness_stays_within_its_bounds_in_closed_loop(sm):
    case = dataclasses.replace(_case("eq13_normalized_bounded"), duration=0.3)
    r = run_case(case, sm)
    K = r.data[[c for c in r.data.columns if c.startswith("Kx_")]].to_numpy() / case.impedance.Kx
    assert K.min() >= 0.1 and K.max() <= 10.0
    assert np.isclose(K.min(), 0.1) or np.isclose(K.max(), 10.0)  # a bound is met


@pytest.mark.parametrize("gains, text", [({"max_gain_ratio": 0.0}, "max_gain_ratio"),
                                         ({"smooth_eps": -1.0}, "smooth_eps"),
                                         ({"kx_min": 2.0, "kx_max": 1.0}, "kx_min must be below kx_max")])
def test_bad_bounds_are_one_line_errors(gains, text):
    with pytest.raises(StewartPinError, match=text):
        _case("eq13_normalized", **gains)
