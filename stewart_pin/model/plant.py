r"""The plant: constrained forward dynamics of the closed chain by Pinocchio, integrated in time.

State and integrator. The closed chain has six degrees of freedom, so the state is the
tip pose and twist ``y = [x; x_dot]`` (12 numbers, :mod:`stewart_pin.model.kinematics` for the
coordinates). Each evaluation of the right-hand side

1. rebuilds every tree joint's position and velocity from ``(x, x_dot)`` by the
   closed-form inverse kinematics (so the configuration is on the closures to rounding:
   the projection onto the constraint manifold *is* the stabilization, no Baumgarte term);
2. calls ``pin.constraintDynamics`` on the full tree with the six loop closures
   (``M qdd + nle - tau = Jc^T lambda``, ``Jc qdd = -gamma``) with the leg forces on the
   prismatic joints and the tip wrench as the free flyer's generalized force;
3. reads the tip acceleration from the free flyer's and turns ``w`` into
   ``d theta/dt`` (:func:`~stewart_pin.model.kinematics.rotation_vector_rate`).

The ODE ``y_dot = f(y, tau, Fe)`` is integrated by the classic fourth-order Runge-Kutta
method with a fixed step (default 1 ms) and inputs held over the step (zero-order hold).
After every step the run stops with a reason if the state is no longer finite, if a leg
leaves its stroke or a universal joint its limits; every ``closure_check_every`` steps
(default 10) and at the last step, the closure residual is measured on Pinocchio's forward
kinematics of the tree (independently of the inverse kinematics that built the
configuration) and the run stops if it exceeds ``drift_bound``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, cast

import numpy as np
import pinocchio as pin

from stewart_pin.defaults import DEFAULTS
from stewart_pin.errors import KinematicsError, SimulationError
from stewart_pin.model.kinematics import Kinematics, rotation_vector_rate, skew
from stewart_pin.model.loading import StewartModel, closure_residuals

DEFAULT_DT: float = DEFAULTS["study"]["dt"]
"""Default integration step (s): a study's default ``dt`` (:data:`stewart_pin.defaults.DEFAULTS`),
one step per sample of the 1 kHz controller."""
DRIFT_BOUND = 1e-9
"""Default largest closure residual (m) before a run stops."""
CLOSURE_CHECK_EVERY = 10
"""Default number of integrator steps between two measurements of the closure residual."""
PROXIMAL_SETTINGS = (1e-12, 0.0, 1)
"""``pin.ProximalSettings(accuracy, mu, max_iter)`` of ``constraintDynamics``: ``mu = 0``,
an exact KKT solve (the compiled plant's ``kProximal*``, checked when it is loaded)."""

STATE_NOT_FINITE = "state is no longer finite"
"""The reason of a run whose state is no longer finite (status ``diverged``)."""


def stop_reason(t: float, text: str) -> str:
    """A stopped run's reason: when it stopped, then why."""
    return f"t = {t:.4f} s: {text}"


def closure_drift_text(residual: float, bound: float) -> str:
    """The reason of a run whose closure residual exceeds its bound (``closure_drift``)."""
    return f"closure residual {residual:.3e} m exceeds the bound {bound:.1e} m"


@dataclass
class PlantOutput:
    """What the plant exposes at one instant (world axes, SI units)."""

    x: np.ndarray  # tip pose [p; theta]
    xd: np.ndarray  # tip twist [v; w]
    l: np.ndarray  # leg lengths
    ld: np.ndarray  # leg rates
    closure_forces: np.ndarray  # 18 multipliers: force on each leg's upper end, 3 per leg
    closure_residual: float  # worst closure gap (m) on Pinocchio's forward kinematics


@dataclass
class PlantRun:
    """A simulated run of the plant alone: time series, final status and its reason."""

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    status: str = "ok"
    reason: str = ""
    max_closure_residual: float = 0.0


class PlantStop(SimulationError):
    """The state left the valid region; ``status`` is a short keyword, the message a reason."""

    def __init__(self, status: str, reason: str):
        super().__init__(reason)
        self.status = status


class Plant:
    """Closed-chain forward dynamics of a loaded model (the *actual* parameters).

    Parameters
    ----------
    sm : StewartModel
        The model the plant simulates.
    dt : float
        Integration step (s).
    drift_bound : float
        Largest accepted closure residual (m).
    closure_check_every : int
        Steps between two measurements of the closure residual.
    """

    def __init__(self, sm: StewartModel, dt: float = DEFAULT_DT, drift_bound: float = DRIFT_BOUND,
                 closure_check_every: int = CLOSURE_CHECK_EVERY):
        if not dt > 0.0:
            raise SimulationError(f"integration step must be positive, got {dt}")
        self.sm = sm
        self.model = sm.model
        self.data = sm.model.createData()
        # C++ vectors built once: passing Python lists converts them on every call (40 us
        # instead of 12 us per constraintDynamics call)
        self.constraints = pin.StdVec_RigidConstraintModel(sm.constraints)
        self.cdatas = pin.StdVec_RigidConstraintData()
        for c in self.constraints:
            self.cdatas.append(c.createData())
        pin.initConstraintDynamics(self.model, self.data, self.constraints, self.cdatas)
        self.prox = pin.ProximalSettings(*PROXIMAL_SETTINGS)  # mu = 0: an exact KKT solve
        self.kin = Kinematics(sm)
        self.dt = dt
        self.drift_bound = drift_bound
        self.closure_check_every = closure_check_every
        self.iv_legs = sm.actuated_v
        self.iv_ff = self.kin.iv_ff
        self._fk_data = sm.model.createData()
        self._S_tip = skew(self.kin.r_tip)
        self._tip_offset = bool(np.any(self.kin.r_tip != 0.0))

    # --- one evaluation -------------------------------------------------------------------
    def generalized_forces(self, R_j: np.ndarray, tau: np.ndarray, wrench) -> np.ndarray:
        """Tree generalized forces: leg forces on the prismatic joints, the tip wrench
        ``[f; m]`` (world axes, at the tip) on the free flyer (body axes, at its origin).
        ``R_j`` is the platform joint frame's world rotation."""
        gen = np.zeros(self.model.nv)
        gen[self.iv_legs] = tau
        if wrench is not None:
            f_l = R_j.T @ wrench[:3]
            gen[self.iv_ff:self.iv_ff + 3] = f_l
            gen[self.iv_ff + 3:self.iv_ff + 6] = self._S_tip @ f_l + R_j.T @ wrench[3:6]
        return gen

    def joint_accelerations(self, q, v, gen) -> np.ndarray:
        """``pin.constraintDynamics`` on the tree with the loop closures."""
        return pin.constraintDynamics(self.model, self.data, q, v, gen, self.constraints,
                                      self.cdatas, self.prox)

    def tip_acceleration(self, x, xd, tau, wrench=None) -> np.ndarray:
        """``x_dd = [dv/dt; dw/dt]`` of the tip under leg forces ``tau`` and tip wrench."""
        motion = self.kin.motion(x, xd)
        R_j, v = cast(np.ndarray, motion.platform_rotation), cast(np.ndarray, motion.v)
        a = self.joint_accelerations(motion.q, v, self.generalized_forces(R_j, tau, wrench))
        a_lin, alpha_l = a[self.iv_ff:self.iv_ff + 3], a[self.iv_ff + 3:self.iv_ff + 6]
        v_l = v[self.iv_ff:self.iv_ff + 3]  # platform origin velocity, body axes
        w_l = v[self.iv_ff + 3:self.iv_ff + 6]
        # classical acceleration of the platform origin, then of the tip point (body axes)
        acc_l = a_lin + skew(w_l) @ v_l
        if self._tip_offset:
            r = self.kin.r_tip
            acc_l = acc_l + skew(alpha_l) @ r + skew(w_l) @ (skew(w_l) @ r)
        return np.concatenate([R_j @ acc_l, R_j @ alpha_l])

    def derivative(self, y: np.ndarray, tau: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
        """``y_dot = f(y, tau, Fe)`` for the state ``y = [x; x_dot]``."""
        x, xd = y[:6], y[6:]
        xdd = self.tip_acceleration(x, xd, tau, wrench)
        return np.concatenate([xd[:3], rotation_vector_rate(x[3:6], xd[3:6]), xdd])

    def step(self, y: np.ndarray, tau: np.ndarray, wrench=None, dt: float | None = None,
             k1: np.ndarray | None = None) -> np.ndarray:
        """One classic Runge-Kutta 4 step with ``tau`` and ``wrench`` held constant.

        ``wrench`` is a constant 6-vector, ``None``, or a callable ``wrench(y)`` of the
        state (an environment), evaluated at every stage. ``k1``, if given, is the
        derivative at ``y`` already computed by the caller (it is not computed again).
        """
        h = self.dt if dt is None else dt
        f = (lambda s: self.derivative(s, tau, wrench(s))) if callable(wrench) else \
            (lambda s: self.derivative(s, tau, wrench))
        k1 = f(y) if k1 is None else k1
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    # --- checks and outputs ---------------------------------------------------------------
    def check(self, y: np.ndarray, closures: bool = True) -> float:
        """Raise :class:`PlantStop` if ``y`` is invalid; return the worst closure residual
        (measured only if ``closures``, else 0)."""
        if not np.all(np.isfinite(y)):
            raise PlantStop("diverged", STATE_NOT_FINITE)
        q = self.kin.inverse(y[:6]).q
        iq = self.kin.iq
        try:
            self.kin.check_reach(q[iq[:, 2]] + self.kin.s, q[iq[:, 0]], q[iq[:, 1]])
        except KinematicsError as err:
            raise PlantStop("out_of_reach", str(err)) from None
        if not closures:
            return 0.0
        residual = float(closure_residuals(self.sm, q, self._fk_data).max())
        if not residual <= self.drift_bound:
            raise PlantStop("closure_drift", closure_drift_text(residual, self.drift_bound))
        return residual

    def outputs(self, y: np.ndarray, tau: np.ndarray, wrench=None) -> PlantOutput:
        """Outputs at state ``y``: x, x_dot, l, l_dot and the closure forces under ``tau``."""
        x, xd = y[:6], y[6:]
        motion = self.kin.motion(x, xd)
        self.joint_accelerations(motion.q, motion.v,
                                 self.generalized_forces(cast(np.ndarray, motion.platform_rotation),
                                                         tau, wrench))
        J = self.kin.jacobian(x)
        return PlantOutput(x.copy(), xd.copy(), self.kin.leg_lengths(x), J @ xd,
                           np.array(self.data.lambda_c).copy(),
                           float(closure_residuals(self.sm, motion.q, self._fk_data).max()))

    def simulate(self, y0: np.ndarray, duration: float,
                 tau: np.ndarray | Callable[[float, np.ndarray], np.ndarray],
                 wrench=None) -> PlantRun:
        """Integrate from ``y0`` for ``duration`` s under leg forces ``tau`` (a vector, or a
        callable ``tau(t, y)`` sampled once per step) and a tip ``wrench``.

        Stops early, with ``status`` and ``reason`` set, if the state leaves the valid
        region; the samples computed until then are kept.
        """
        n = int(round(duration / self.dt))
        t = np.arange(n + 1) * self.dt
        ys = np.full((n + 1, 12), np.nan)
        ys[0] = y = np.asarray(y0, float)
        run = PlantRun(t, ys[:, :6], ys[:, 6:])
        i = 0
        try:
            run.max_closure_residual = self.check(y)
            for i in range(1, n + 1):
                u = tau(t[i - 1], y) if callable(tau) else tau
                y = self.step(y, u, wrench)
                ys[i] = y
                closures = i % self.closure_check_every == 0 or i == n
                run.max_closure_residual = max(run.max_closure_residual, self.check(y, closures))
        except PlantStop as stop:
            run.status, run.reason = stop.status, stop_reason(t[i], str(stop))
        return run


def rest_state(x: np.ndarray) -> np.ndarray:
    """The state at rest at pose ``x``: ``[x; 0]``."""
    return np.r_[np.asarray(x, float), np.zeros(6)]
