r"""Task-space dynamics of the closed chain (Eq. 1-3), reduced from the Pinocchio model.

Eq. 1 (Ji's form): ``M(x) x_dd + C(x, x_d) = D(x) tau + Fe``.

Reduction. Every tree joint's velocity follows from the tip twist, ``v = G(x) x_d``, and
its acceleration ``a = G x_dd + gamma(x, x_d)`` (``gamma``: the joint accelerations when
``x_dd = 0``), both from the closed-form kinematics. Projecting the tree's equation of
motion ``M_t a + nle = S tau + G_tip^T Fe + Jc^T lambda`` on ``G`` removes the closure
forces (``Jc G = 0``) and gives, since ``G^T S = J^T`` and ``G^T G_tip^T = I``:

.. math::
    M(x) = G^T M_t G, \qquad C(x, \dot x) = G^T\big(M_t \gamma + nle\big)
         = G^T \mathrm{rnea}(q, v, \gamma), \qquad D(x) = J(x)^T .

``C`` holds Coriolis, centrifugal and gravity terms. Pinocchio computes ``M_t`` (CRBA)
and the inverse dynamics (RNEA); this module never solves for the closure forces, so the
tests can hold it against ``pin.constraintDynamics`` as an independent second method.

Linearization (Eq. 3) about ``(x0, x_d = 0, x_dd = 0, tau0)``:
``Mbar dx_dd + Cbar dx_d + Gbar dx = Dbar dtau + Fe`` with ``Mbar = M(x0)``,
``Cbar = df/dx_d``, ``Gbar = df/dx``, ``Dbar = D(x0)``, ``tau0 = D(x0)^-1 C(x0, 0)``,
``f = M x_dd + C - D tau - Fe`` (Eq. 2). ``Cbar`` and ``Gbar`` are central finite
differences of ``f`` (step 1e-6); ``Cbar`` vanishes at rest for this frictionless chain
(``C`` is quadratic in ``x_d`` plus gravity: its finite difference is rounding only), so the
laws are built with ``Cbar = 0`` (:meth:`TaskSpaceDynamics.nominal_linearization`, and its
compiled twin :func:`stewart_pin.model.compiled.compiled_nominal_linearization`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from stewart_pin.model.kinematics import Kinematics, exp3, log3
from stewart_pin.model.loading import StewartModel

FD_STEP = 1e-6


def perturb_pose(x: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """The pose ``x`` moved by ``dx = [dp; dtheta]``: ``p + dp``, ``R = exp(dtheta) R``."""
    y = np.array(x, float)
    y[:3] += dx[:3]
    y[3:6] = log3(exp3(dx[3:6]) @ exp3(x[3:6]))
    return y


@dataclass(frozen=True)
class Linearization:
    """The terms of Eq. 3 at an operating point, and the leg Jacobian ``J = J(x0)``."""

    x0: np.ndarray
    Mbar: np.ndarray
    Cbar: np.ndarray
    Gbar: np.ndarray
    Dbar: np.ndarray
    tau0: np.ndarray
    J: np.ndarray


class TaskSpaceDynamics:
    """``M(x)``, ``C(x, x_d)``, ``D(x)`` of Eq. 1 for one parameter set (one loaded model)."""

    def __init__(self, sm: StewartModel):
        self.sm = sm
        self.model = sm.model
        self.kin = Kinematics(sm)
        self._data: pin.Data | None = None
        self._nominal: Linearization | None = None

    @property
    def data(self) -> pin.Data:
        """This object's own Pinocchio ``Data``, made at its first use (a law run by the
        compiled kernel never evaluates its Python dynamics)."""
        if self._data is None:
            self._data = self.model.createData()
        return self._data

    def nominal_linearization(self) -> Linearization:
        """:meth:`linearize` at the nominal pose under the holding forces, at rest
        (``velocity=False``: ``Cbar = 0``, its exact value), computed once per object: the
        oracle of :func:`~stewart_pin.model.compiled.compiled_nominal_linearization`, what
        the laws are built from."""
        if self._nominal is None:
            self._nominal = self.linearize(velocity=False)
        return self._nominal

    def mass_matrix(self, x: np.ndarray) -> np.ndarray:
        """``M(x) = G^T M_t G`` (6 x 6, symmetric positive definite)."""
        q = self.kin.inverse(x).q
        Mt = pin.crba(self.model, self.data, q)
        Mt = np.triu(Mt) + np.triu(Mt, 1).T
        G = self.kin.velocity_map(x)
        return G.T @ Mt @ G

    def bias(self, x: np.ndarray, xd: np.ndarray) -> np.ndarray:
        """``C(x, x_d) = G^T rnea(q, v, gamma)``: Coriolis, centrifugal and gravity terms."""
        m = self.kin.motion(x, xd, np.zeros(6))
        return self.kin.velocity_map_transpose(x, pin.rnea(self.model, self.data, m.q, m.v, m.a))

    def D(self, x: np.ndarray) -> np.ndarray:
        """``D(x) = J(x)^T`` (statics: leg forces to tip wrench)."""
        return self.kin.jacobian(x).T

    def terms(self, x: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(M, C, D)`` at ``(x, x_d)``."""
        return self.mass_matrix(x), self.bias(x, xd), self.D(x)

    def wrench_for_acceleration(self, x, xd, xdd) -> np.ndarray:
        """``M(x) x_dd + C(x, x_d)`` in one inverse-dynamics pass (no 6 x 6 matrices)."""
        m = self.kin.motion(x, xd, xdd)
        return self.kin.velocity_map_transpose(x, pin.rnea(self.model, self.data, m.q, m.v, m.a))

    def leg_forces(self, x, xd, xdd, wrench=None) -> np.ndarray:
        """Inverse dynamics of the closed chain: ``tau = D^-1 (M x_dd + C - Fe)``."""
        rhs = self.wrench_for_acceleration(x, xd, xdd)
        if wrench is not None:
            rhs = rhs - wrench
        return np.linalg.solve(self.D(x), rhs)

    def residual(self, x, xd, xdd, tau, wrench) -> np.ndarray:
        """``f(x, x_d, x_dd, tau, Fe) = M x_dd + C - D tau - Fe`` (Eq. 2)."""
        return self.wrench_for_acceleration(x, xd, xdd) - self.D(x) @ tau - wrench

    def holding_forces(self, x: np.ndarray) -> np.ndarray:
        """``tau0 = D(x)^-1 C(x, 0)``: the leg forces that hold the platform still at ``x``."""
        return np.linalg.solve(self.D(x), self.bias(x, np.zeros(6)))

    def linearize(self, x0: np.ndarray | None = None, h: float = FD_STEP,
                  tau: np.ndarray | None = None, velocity: bool = True) -> Linearization:
        """The terms of Eq. 3 at ``x0`` (default: the nominal pose), by central differences.

        The operating point is at rest; its leg forces are ``tau`` if given (e.g. a
        closed-loop equilibrium in contact, where ``D tau + Fe = C``), else the holding
        forces ``tau0``. ``Gbar`` depends on them through ``d(D tau)/dx``. Pose
        perturbations are left ones, ``R = exp(dtheta) R0`` (:func:`perturb_pose`).
        ``velocity=False`` skips the twist differences and sets ``Cbar = 0``, its exact
        value at rest (``C`` is gravity plus a quadratic form of ``x_d``: its central
        difference is rounding only, ~1e-8 N s/m here), for half the evaluations.
        """
        x0 = self.kin.x0 if x0 is None else np.asarray(x0, float)
        tau0 = self.holding_forces(x0) if tau is None else np.asarray(tau, float)
        zero = np.zeros(6)
        Gbar = np.empty((6, 6))
        Cbar = np.zeros((6, 6))
        for k, e in enumerate(np.eye(6) * h):
            Gbar[:, k] = (self.residual(perturb_pose(x0, e), zero, zero, tau0, zero)
                          - self.residual(perturb_pose(x0, -e), zero, zero, tau0, zero)) / (2 * h)
            if velocity:
                Cbar[:, k] = (self.residual(x0, e, zero, tau0, zero)
                              - self.residual(x0, -e, zero, tau0, zero)) / (2 * h)
        return Linearization(x0, self.mass_matrix(x0), Cbar, Gbar, self.D(x0), tau0,
                             self.kin.jacobian(x0))
