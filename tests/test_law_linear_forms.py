"""Each law's own linear form (``Law.linearize``) against the simulator's one-sample map.

Independent second method: a central finite difference of one control period of the
closed loop as the simulator runs it (exact measurements, ``Law.step``, the plant's RK4
steps with the input held), taken at the loop's equilibrium. Its eigenvalues must be those
of the sampled linear loop (law's linear form + zero-order-hold plant) within 1e-6 in the
z-plane (RK4 against the exact hold differs by ~3e-7 here), plus one eigenvalue 1 for every
integral that the linear form leaves out because it does not feed back.
"""

import dataclasses

import numpy as np
import pytest

from stewart_pin.analysis.stability import ClosedLoop
from stewart_pin.control.integral import IntegralGains
from stewart_pin.control.sensing import PoseMeasurement
from stewart_pin.control.varying_stiffness import VaryingStiffnessState
from stewart_pin.studies.reader import load_study, study_path


def _pack(state) -> np.ndarray:
    if isinstance(state, VaryingStiffnessState):
        return np.concatenate([state.integral, state.ld_prev, state.ldd_prev])
    return np.zeros(0)


def _unpack(s: np.ndarray, template):
    if isinstance(template, VaryingStiffnessState):
        r = len(template.integral)  # 6, or 1 for error_space = "projected"
        return dataclasses.replace(template, integral=s[:r], ld_prev=s[r:r + 6], ldd_prev=s[r + 6:r + 12])
    return template


def one_sample_map(loop: ClosedLoop, template):
    """``w -> w'`` over one control period, ``w = [x, x_dot, law state]``."""
    case, law, plant, env, kin = loop.case, loop.law, loop.plant, loop.env, loop.kin
    per = round(case.period / case.dt)
    wrench = lambda q: env.wrench(q[:6], q[6:])  # noqa: E731

    def F(w):
        y = w[:12]
        x, v = y[:6], y[6:]
        m = PoseMeasurement(0.0, kin.leg_lengths(x), kin.jacobian(x) @ v, env.wrench(x, v), x, v)
        state, tau = law.step(_unpack(w[12:], template), m)
        for _ in range(per):
            y = plant.step(y, tau, wrench)
        return np.concatenate([y, _pack(state)])

    return F


def _fd_jacobian(F, w0, h=1e-5):
    """Central differences; at h = 1e-5 rounding (~eps/h) and truncation (~h^2) leave the
    eigenvalues within ~3e-7 here (h = 1e-7 gives ~4e-6: rounding dominates)."""
    cols = []
    for k in range(len(w0)):
        e = np.zeros(len(w0))
        e[k] = h
        cols.append((F(w0 + e) - F(w0 - e)) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("study, name", [("paper", "reference"), ("paper", "eq9"), ("paper", "eq10"),
                                         ("paper", "eq13"), ("paper_press_down", "eq13"),
                                         ("asymmetric_wrench", "eq9_fk"),
                                         ("asymmetric_wrench", "eq13_leg"),
                                         ("asymmetric_wrench", "eq13_task"),
                                         ("asymmetric_wrench", "eq13_normalized@2.5e-4"),
                                         ("asymmetric_wrench", "eq13_projected"),
                                         ("paper", "eq10>eq10_integral"),
                                         ("paper_press_down", "eq10>eq10_integral"),
                                         ("paper", "eq9>eq9_integral"),
                                         ("paper_press_down", "eq9>eq9_integral")])
def test_linear_form_matches_the_simulators_one_sample_map(sm, study, name):
    """``name@dt``: the case with a finer integrator step. Eq. 13 "normalized" has gains
    up to 50 times the others on the torque axes (``-gp / Fd_i`` with ``Fd_rz = 4 N m``),
    which amplify RK4's difference to the exact hold to 4.3e-6 at dt = 1e-3; at dt =
    2.5e-4 it is 2.5e-8 (RK4's fourth order: a modelling difference would not shrink).
    ``name>law``: the case with another law (the integral laws, ``eq10_integral`` on Eq. 10's
    case and ``eq9_integral`` on Eq. 9's: Table 1's estimates, the default ``rho``)."""
    name, _, dt = name.partition("@")
    name, _, law = name.partition(">")
    case = load_study(study_path(study)).case(name)
    if law:
        case = dataclasses.replace(case, law=law, integral=IntegralGains())
    _check_linear_form(ClosedLoop(dataclasses.replace(case, dt=float(dt)) if dt else case, sm))


@pytest.mark.parametrize("name, gains", [
    ("eq13_normalized", {"error_space": "smooth"}),
    ("eq13_normalized", {"error_space": "smooth", "max_gain_ratio": 0.5}),
    ("eq13_projected", {"kx_min": -20.0, "kx_max": 10.0}),
    ("eq13_projected", {"kx_min": 0.5, "kx_max": 2.0})])
def test_linear_form_of_the_bounded_and_smooth_readings(sm, name, gains):
    """Eq. 13's reading ``smooth`` and the bounds, on the asymmetric wrench (dt = 2.5e-4 as for
    ``normalized`` above); ``max_gain_ratio = 0.5`` caps every axis's factor. ``projected``'s
    unbounded equilibrium has ``Kx_hat* = -13.1 Kx0``: within [-20, 10] Kx0 the bounds are
    inactive there (the unbounded law's linear form); within [0.5, 2] Kx0 the stiffness sits
    at 0.5 Kx0, constant, and its one integral is left out (an eigenvalue 1 of the map)."""
    case = load_study(study_path("asymmetric_wrench")).case(name)
    case = dataclasses.replace(case, dt=2.5e-4, gains=dataclasses.replace(case.gains, **gains))
    _check_linear_form(ClosedLoop(case, sm))


def _check_linear_form(loop: ClosedLoop) -> None:
    lin = loop.linearize()
    op = loop.operating_point(lin.equilibrium)
    F = one_sample_map(loop, op.state)
    w0 = np.concatenate([lin.equilibrium[:12], _pack(op.state)])
    assert np.abs(F(w0) - w0).max() < 1e-12  # the equilibrium is a fixed point of the map
    fd = list(np.linalg.eigvals(_fd_jacobian(F, w0)))
    linear = np.linalg.eigvals(lin.discrete.A)
    for z in linear:  # every eigenvalue of the linear loop is one of the map's
        j = int(np.argmin(np.abs(np.array(fd) - z)))
        assert abs(fd[j] - z) <= 1e-6, (z, fd[j])
        fd.pop(j)
    # what is left: the integrals left out (they do not feed back), each an eigenvalue 1
    assert len(fd) == len(w0) - len(linear)
    assert np.all(np.abs(np.array(fd) - 1.0) <= 1e-6)
