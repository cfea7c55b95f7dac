r"""The floor of leg sensing: where an ideal law that reads only leg lengths settles.

A law that senses leg lengths (Eq. 10, Eq. 13, the integral baseline) knows the tip pose
only through its own kinematic model: from the readings ``l(x) + b`` (the plant's leg
lengths at the true pose ``x``, plus the readings' offsets ``b``) it believes the pose

.. math:: \hat x(x) = \mathrm{FK}_b(l(x) + b),

the forward kinematics of the model it believes in (its anchors, off by the estimates'
errors). The desired pose ``x0`` of Eq. 4 is a world pose, so even an *ideal* leg-sensing
law, one that realizes Eq. 4 exactly in its believed coordinates whatever its dynamic
estimates, comes to rest where

.. math:: K_x (\hat x(x) - x_0) = F_e(x) - F_d, \qquad F_e(x) = -K_e (x - x_e)

(the spring-damper at rest), while the reference (Eq. 9 with the exact model, which
measures the pose) rests where ``Kx (x - x0) = Fe(x) - Fd``, solved per axis in closed form
(:meth:`~stewart_pin.control.laws.ImpedanceModel.steady_pose`). With the believed pose's
error ``delta = x_hat(x) - x`` the two differ, to first order, by

.. math:: F_e^{floor} - F_e^{ref} = K_e K_x (K_x + K_e)^{-1} \delta, \qquad
          \delta \approx J_b^{-1} \left(l(x) + b - l_b(x)\right)

(``J_b``, ``l_b``: the believed model's leg Jacobian and leg lengths): about ``Kx`` times
the pose error when ``Ke >> Kx``. :func:`floor_pct` is that difference relative to the
reference's wrench, ``100 |Fe_floor - Fe_ref| / |Fe_ref|`` (six components, the findings'
rule): a law that senses leg lengths only, however good, cannot come closer to the
reference than its floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stewart_pin.errors import StewartPinError
from stewart_pin.model.groups import apply_estimates
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.loading import StewartModel
from stewart_pin.simulation.case import Case, reading_offsets
from stewart_pin.simulation.environment import SpringDamper

TOLERANCE = 1e-13
"""Convergence of :func:`leg_sensing_steady_state`: the largest change of the pose (m, rad)."""
MAX_ITER = 50
FK_TOLERANCE = 1e-14
"""The forward kinematics' tolerance on the leg lengths (m) in that solve."""


@dataclass(frozen=True)
class SteadyState:
    """A pose at rest in contact and the environment's wrench there."""

    x: np.ndarray
    Fe: np.ndarray


def _spring(case: Case) -> SpringDamper:
    env = case.environment
    if not isinstance(env, SpringDamper):
        raise StewartPinError(f"case {case.name}: the floor of leg sensing needs the "
                              f"spring-damper environment, not {type(env).__name__}")
    return env


def reference_steady_state(case: Case, sm: StewartModel) -> SteadyState:
    r"""Eq. 4 at rest against the case's spring, with the true pose: per axis

    .. math:: x = (K_x + K_e)^{-1} (K_x x_0 + K_e x_e - F_d), \quad F_e = -K_e (x - x_e)

    with ``x0`` the plant's nominal pose (where Eq. 9 with the exact model settles)."""
    env = _spring(case)
    x = case.impedance.steady_pose(Kinematics(sm).x0, case.Fd, env.Ke, env.xe)
    return SteadyState(x, env.wrench(x, np.zeros(6)))


def leg_sensing_steady_state(case: Case, sm: StewartModel,
                             believed: StewartModel | None = None) -> SteadyState:
    r"""Where an ideal leg-sensing law with the case's estimates comes to rest (module docstring).

    Solves ``r(x) = Kx (x_hat(x) - x0) + Ke (x - xe) + Fd = 0`` with
    ``x_hat(x) = FK_b(l(x) + b)``: the plant's inverse kinematics ``l`` (model ``sm``), the
    readings' offsets ``b`` of the case's estimates, the forward kinematics ``FK_b`` of the
    model the law believes in (``believed``, default made from ``sm`` and ``case.params``).
    With kinematic errors of relative size ``eps`` (offsets over the legs' lengths),
    ``d x_hat / d x = I + O(eps)``, so ``d r / d x = Kx + Ke + O(Kx eps)``: the iteration
    ``x <- x - (Kx + Ke)^-1 r(x)``, from the reference's pose, contracts by
    ``O(eps Kx / (Kx + Ke))`` per step (a few steps to rounding at 0.1 mm).
    """
    env = _spring(case)
    ref = reference_steady_state(case, sm)
    true_kin = Kinematics(sm)
    kin = true_kin if case.params is None and believed is None else Kinematics(
        believed if believed is not None else apply_estimates(sm, case.params))
    b = reading_offsets(case)
    offsets = np.zeros(6) if b is None else b
    Kx, x0 = case.impedance.Kx, true_kin.x0
    x = ref.x.copy()
    for _ in range(MAX_ITER):
        x_hat = kin.forward(true_kin.leg_lengths(x) + offsets, x_guess=x, tol=FK_TOLERANCE)
        r = Kx * (x_hat - x0) + env.Ke * (x - env.xe) + case.Fd
        step = r / (Kx + env.Ke)
        x = x - step
        if np.max(np.abs(step)) <= TOLERANCE:
            return SteadyState(x, env.wrench(x, np.zeros(6)))
    raise StewartPinError(f"case {case.name}: the steady state of leg sensing did not converge "
                          f"in {MAX_ITER} steps (last change {np.max(np.abs(step)):.3g})")


def floor_pct(case: Case, sm: StewartModel, believed: StewartModel | None = None) -> float:
    r"""``100 |Fe_floor - Fe_ref| / |Fe_ref|`` (six components): how far from the reference's
    wrench an ideal leg-sensing law with the case's estimates settles (module docstring)."""
    ref = reference_steady_state(case, sm).Fe
    floor = leg_sensing_steady_state(case, sm, believed).Fe
    return 100.0 * float(np.linalg.norm(floor - ref) / np.linalg.norm(ref))
