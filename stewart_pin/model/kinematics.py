r"""Kinematics of the closed chain: closed-form inverse kinematics, Newton forward kinematics,
the leg Jacobian J, and the map from tip motion to every tree joint's motion.

Coordinates. The tip pose is ``x = [p; theta]``: ``p`` the tip (platform frame origin)
position in world (base) axes, ``theta`` the rotation vector of the tip orientation
relative to the nominal one, ``R = exp(theta) R0``. The nominal pose is ``x0 = [0 0 0.5 0 0
0]``. The tip velocity is the twist ``x_dot = [v; w]``, both in world axes at the tip, and
its acceleration ``x_dd = [dv/dt; dw/dt]``; ``w`` equals ``d theta / dt`` to first order at
``theta = 0`` (the exact relation is :func:`rotation_vector_rate`).

Each leg ``k`` runs from its base anchor ``a_k`` (the universal-joint centre, frame
rotation ``Ru_k``) to its platform anchor ``c_k = p_j + R_j b_k``. In the universal frame
the leg vector is ``d = Ru^T (c - a) = Rx(q1) Ry(q2) [0, 0, q3 + s]``, so the closed-form
inverse kinematics is

.. math::
    l = |d|, \quad q_3 = l - s, \quad q_1 = \mathrm{atan2}(-d_y, d_z), \quad
    q_2 = \arcsin(d_x / l)

with ``s`` the prismatic joint's offset (the nominal leg length). The columns of
``dd/dq`` are ``e_x x d``, ``y' x d`` (``y' = Rx(q1) e_y``) and ``d / l``; they are
mutually orthogonal, which gives joint rates and accelerations in closed form. The leg
Jacobian ``J`` (``l_dot = J x_dot``) has rows ``[u_k^T, (r_k x u_k)^T]`` with ``u_k`` the
unit leg vector and ``r_k = c_k - p``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
import pinocchio as pin

from stewart_pin.errors import KinematicsError
from stewart_pin.model.legs import leg_labels
from stewart_pin.model.loading import StewartModel

FK_TOLERANCE = 1e-12
"""Default tolerance (m) on the leg-length residual of :meth:`Kinematics.forward`."""
FK_MAX_ITER = 50
FK_SINGULAR = "forward kinematics: singular Jacobian"
"""The message of :meth:`Kinematics.forward` when a Newton step meets a singular Jacobian."""


def forward_not_converged(max_iter: int, residual: float) -> KinematicsError:
    """The error of :meth:`Kinematics.forward` when Newton's method has not converged after
    ``max_iter`` iterations with the leg-length residual ``residual`` (m); the compiled
    kernel (:mod:`stewart_pin.simulation.kernel`) reports its own failures with the same text."""
    return KinematicsError(f"forward kinematics did not converge in {max_iter} iterations "
                           f"(leg-length residual {residual:.3e} m)")


def skew(w: np.ndarray) -> np.ndarray:
    """The matrix ``[w]x`` with ``[w]x y = w x y``."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def exp3(theta: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (Pinocchio's ``exp3``, Rodrigues' formula)."""
    return np.asarray(pin.exp3(np.asarray(theta, float)))


def log3(rot: np.ndarray) -> np.ndarray:
    """Rotation vector of a rotation matrix (Pinocchio's ``log3``)."""
    return np.asarray(pin.log3(rot))


def _cross_rows(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Cross products of the columns of two 3 x n arrays (``np.cross`` is slow on small arrays)."""
    return np.array([u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]])


def rotation_vector_rate(theta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    r"""``d theta / dt`` for the world angular velocity ``omega`` when ``R = exp(theta) R0``.

    ``theta_dot = J_l^{-1}(theta) omega`` with the inverse left Jacobian of SO(3)

    .. math:: J_l^{-1} = I - \tfrac12 [\theta]_\times
        + \Big(\frac{1}{\phi^2} - \frac{1 + \cos\phi}{2 \phi \sin\phi}\Big) [\theta]_\times^2,
        \quad \phi = |\theta|.
    """
    angle = np.sqrt(theta @ theta)
    k = skew(theta)
    if angle < 1e-6:
        coef = 1.0 / 12.0
    else:
        coef = 1.0 / angle**2 - (1.0 + np.cos(angle)) / (2.0 * angle * np.sin(angle))
    return omega - 0.5 * (k @ omega) + coef * (k @ (k @ omega))


@dataclass(frozen=True)
class JointMotion:
    """Configuration, velocity and acceleration of every tree joint (Pinocchio's q, v, a)."""

    q: np.ndarray
    v: np.ndarray | None = None
    a: np.ndarray | None = None
    platform_rotation: np.ndarray | None = None  # world rotation of the platform joint frame


class Kinematics:
    """Closed-form kinematics of a loaded 6-UPS model (see the module docstring).

    Leg quantities are held as 3 x 6 arrays (one column per leg) so that each formula is
    a handful of vector operations.

    Parameters
    ----------
    sm : StewartModel
        The loaded model; its geometry (anchors, universal frames, offsets, tip frame) is
        read from the Pinocchio model, so estimates with other anchors work too.
    """

    def __init__(self, sm: StewartModel):
        m = sm.model
        self.sm = sm
        self.nq, self.nv = m.nq, m.nv
        legs = sm.legs
        self.aT = np.array([m.jointPlacements[g.u1].translation for g in legs]).T.copy()
        Ru = np.array([m.jointPlacements[g.u1].rotation for g in legs])  # (6, 3, 3)
        self.Ru3 = np.transpose(Ru, (1, 2, 0)).copy()  # [i, j, k] = Ru_k[i, j]
        self.RuT3 = np.transpose(Ru, (2, 1, 0)).copy()  # [i, j, k] = Ru_k[j, i]
        self.s = np.array([m.jointPlacements[g.prismatic].translation[2]
                           + m.frames[g.frame_leg].placement.translation[2] for g in legs])
        self.bT = np.array([m.frames[g.frame_platform].placement.translation for g in legs]).T.copy()
        self.iq = np.array([[m.idx_qs[g.u1], m.idx_qs[g.u2], m.idx_qs[g.prismatic]] for g in legs])
        self.iv = np.array([[m.idx_vs[g.u1], m.idx_vs[g.u2], m.idx_vs[g.prismatic]] for g in legs])
        self.iq_ff = m.idx_qs[sm.platform_joint]
        self.iv_ff = m.idx_vs[sm.platform_joint]
        ff0 = m.jointPlacements[sm.platform_joint]
        self.R_ff0, self.t_ff0 = ff0.rotation.copy(), ff0.translation.copy()
        tip = m.frames[sm.tip_frame].placement
        self.r_tip, self.R_tip = tip.translation.copy(), tip.rotation.copy()  # in platform joint
        self.R0 = self.R_ff0 @ self.R_tip
        zero = np.r_[self.t_ff0 + self.R_ff0 @ self.r_tip, 0.0, 0.0, 0.0]
        self.x0 = zero if sm.home is None else np.array(sm.home, float)  # the model's home
        lo = m.lowerPositionLimit[self.iq]
        hi = m.upperPositionLimit[self.iq]
        self.stroke = np.c_[self.s + lo[:, 2], self.s + hi[:, 2]]
        self.universal_limits = np.stack([lo[:, :2], hi[:, :2]], axis=-1)  # leg, axis, lo/hi
        self._legs_key, self._legs_value = None, None

    # --- positions ---------------------------------------------------------------------
    def platform_pose(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation of the platform joint frame for tip pose ``x``."""
        R_j = exp3(x[3:6]) @ self.R_ff0  # exp(theta) R0 R_tip^T, and R0 = R_ff0 R_tip
        return np.asarray(x[:3], float) - R_j @ self.r_tip, R_j

    def _legs(self, x):
        """Platform pose, anchors ``c`` (world), leg vectors ``d`` (universal axes) and
        lengths at ``x``; the last result is kept, as a sample evaluates several quantities
        at the same pose (the arrays returned are read-only by contract)."""
        key = np.asarray(x, float).tobytes()
        if key == self._legs_key:
            return self._legs_value
        p_j, R_j = self.platform_pose(x)
        c = R_j @ self.bT + p_j[:, None]  # platform anchors, world (3 x 6)
        d = np.einsum("ijk,jk->ik", self.RuT3, c - self.aT)  # leg vectors, universal axes
        self._legs_key, self._legs_value = key, (p_j, R_j, c, d, np.sqrt((d * d).sum(axis=0)))
        return self._legs_value

    def leg_lengths(self, x: np.ndarray) -> np.ndarray:
        """Leg lengths ``l`` (universal centre to spherical centre) at tip pose ``x``."""
        return self._legs(x)[4]

    def _configuration(self, x, p_j, d, length) -> np.ndarray:
        q = np.zeros(self.nq)
        q[self.iq[:, 0]] = np.arctan2(-d[1], d[2])
        q[self.iq[:, 1]] = np.arctan2(d[0], np.sqrt(d[1] ** 2 + d[2] ** 2))
        q[self.iq[:, 2]] = length - self.s
        q[self.iq_ff:self.iq_ff + 3] = self.R_ff0.T @ (p_j - self.t_ff0)
        # free-flyer rotation R_ff0^T R_j = exp(R_ff0^T theta): its quaternion in closed form
        phi = self.R_ff0.T @ np.asarray(x[3:6], float)
        angle = np.sqrt(phi @ phi)
        half = np.sin(0.5 * angle) / angle if angle > 1e-8 else 0.5 - angle**2 / 48.0
        q[self.iq_ff + 3:self.iq_ff + 6] = half * phi
        q[self.iq_ff + 6] = np.cos(0.5 * angle)
        return q

    def inverse(self, x: np.ndarray, check: bool = False) -> JointMotion:
        """Closed-form inverse kinematics: every tree joint's position for tip pose ``x``.

        With ``check=True``, raise :class:`KinematicsError` if a leg leaves its stroke or a
        universal joint its limits (the pose is out of reach).
        """
        p_j, R_j, c, d, length = self._legs(x)
        q = self._configuration(x, p_j, d, length)
        if check:
            self.check_reach(length, q[self.iq[:, 0]], q[self.iq[:, 1]])
        return JointMotion(q)

    def check_reach(self, lengths, q1=None, q2=None) -> None:
        """Raise :class:`KinematicsError` naming the first leg out of stroke or limits."""
        names = leg_labels([g.name for g in self.sm.legs])
        bad = (lengths < self.stroke[:, 0]) | (lengths > self.stroke[:, 1])
        if bad.any():
            k = int(np.argmax(bad))
            raise KinematicsError(f"{names[k]}: length {lengths[k]:.4f} m is outside its stroke "
                                  f"[{self.stroke[k, 0]:.3f}, {self.stroke[k, 1]:.3f}] m")
        for angles, label, col in ((q1, "first", 0), (q2, "second", 1)):
            if angles is None:
                continue
            lo, hi = self.universal_limits[:, col, 0], self.universal_limits[:, col, 1]
            bad = (angles < lo) | (angles > hi)
            if bad.any():
                k = int(np.argmax(bad))
                raise KinematicsError(f"{names[k]}: {label} universal angle {angles[k]:.3f} rad "
                                      f"is outside its limits [{lo[k]:.3f}, {hi[k]:.3f}] rad")

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Leg Jacobian ``J`` with ``l_dot = J x_dot``: rows ``[u_k, r_k x u_k]``."""
        p_j, R_j, c, d, length = self._legs(x)
        u = (c - self.aT) / length
        return np.vstack([u, _cross_rows(c - np.asarray(x[:3], float)[:, None], u)]).T

    # --- velocities and accelerations ---------------------------------------------------
    def motion(self, x: np.ndarray, xd: np.ndarray, xdd: np.ndarray | None = None) -> JointMotion:
        """Positions, velocities (and accelerations if ``xdd`` is given) of every tree joint.

        ``xd = [v; w]`` and ``xdd = [dv/dt; dw/dt]`` are the tip twist and its derivative in
        world axes. Velocities and accelerations are Pinocchio's: for the free flyer, the
        body-frame twist and its spatial acceleration. Joint rates use the orthogonal
        columns of ``dd/dq`` (module docstring); joint accelerations subtract the
        velocity-product term ``(q1d q2d e_x x y') x d + w_l x (w_l x d) + 2 q3d w_l x u``
        with ``w_l = q1d e_x + q2d y'`` the leg's angular velocity.
        """
        p_j, R_j, c, d, length = self._legs(x)
        q = self._configuration(x, p_j, d, length)
        p = np.asarray(x[:3], float)
        v, w = np.asarray(xd[:3], float), np.asarray(xd[3:6], float)
        r = c - p[:, None]
        Sw = skew(w)
        ddot = np.einsum("ijk,jk->ik", self.RuT3, v[:, None] + Sw @ r)
        h2 = d[1] ** 2 + d[2] ** 2  # (l cos q2)^2
        h = np.sqrt(h2)
        l2 = length**2
        qd = np.array([(d[1] * ddot[2] - d[2] * ddot[1]) / h2,
                       (h * ddot[0] - d[0] * (d[1] * ddot[1] + d[2] * ddot[2]) / h) / l2,
                       (d * ddot).sum(axis=0) / length])
        vel = np.zeros(self.nv)
        vel[self.iv.T] = qd
        r_tw = R_j @ self.r_tip
        w_l = R_j.T @ w
        v_l = R_j.T @ (v - Sw @ r_tw)
        vel[self.iv_ff:self.iv_ff + 3] = v_l
        vel[self.iv_ff + 3:self.iv_ff + 6] = w_l
        if xdd is None:
            return JointMotion(q, vel, None, R_j)

        acc_lin, alpha = np.asarray(xdd[:3], float), np.asarray(xdd[3:6], float)
        Sa = skew(alpha)
        dddot = np.einsum("ijk,jk->ik", self.RuT3, acc_lin[:, None] + (Sa + Sw @ Sw) @ r)
        cq1, sq1 = d[2] / h, -d[1] / h
        zeros = np.zeros_like(h)
        w_leg = np.array([qd[0], qd[1] * cq1, qd[1] * sq1])
        bias = (_cross_rows(qd[0] * qd[1] * np.array([zeros, -sq1, cq1]), d)
                + _cross_rows(w_leg, _cross_rows(w_leg, d))
                + (2.0 * qd[2] / length) * _cross_rows(w_leg, d))
        rhs = dddot - bias
        qdd = np.array([(d[1] * rhs[2] - d[2] * rhs[1]) / h2,
                        (h * rhs[0] - d[0] * (d[1] * rhs[1] + d[2] * rhs[2]) / h) / l2,
                        (d * rhs).sum(axis=0) / length])
        acc = np.zeros(self.nv)
        acc[self.iv.T] = qdd
        a_j = acc_lin - (Sa + Sw @ Sw) @ r_tw
        acc[self.iv_ff:self.iv_ff + 3] = R_j.T @ a_j - skew(w_l) @ v_l
        acc[self.iv_ff + 3:self.iv_ff + 6] = R_j.T @ alpha
        return JointMotion(q, vel, acc, R_j)

    def velocity_map(self, x: np.ndarray) -> np.ndarray:
        """The matrix ``G`` (nv x 6) with ``v = G x_dot`` for every tree joint velocity."""
        return np.column_stack([cast(np.ndarray, self.motion(x, e).v) for e in np.eye(6)])

    def velocity_map_transpose(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``G(x)^T y``: the tip wrench (world axes, at the tip) equivalent to the
        generalized force ``y`` of the tree, by virtual work (``x_dot^T G^T y = v^T y``).
        """
        p_j, R_j, c, d, length = self._legs(x)
        h2 = d[1] ** 2 + d[2] ** 2
        h = np.sqrt(h2)
        l2 = length**2
        y1, y2, y3 = y[self.iv[:, 0]], y[self.iv[:, 1]], y[self.iv[:, 2]]
        # g = W^T y with the rows of W from the joint-rate formulas of motion()
        g = np.array([y2 * h / l2 + y3 * d[0] / length,
                      -y1 * d[2] / h2 - y2 * d[0] * d[1] / (h * l2) + y3 * d[1] / length,
                      y1 * d[1] / h2 - y2 * d[0] * d[2] / (h * l2) + y3 * d[2] / length])
        f = np.einsum("ijk,jk->ik", self.Ru3, g)  # world force at each platform anchor
        r = c - np.asarray(x[:3], float)[:, None]
        f_ff = R_j @ y[self.iv_ff:self.iv_ff + 3]
        r_tw = R_j @ self.r_tip
        force = f.sum(axis=1) + f_ff
        moment = (_cross_rows(r, f).sum(axis=1) + R_j @ y[self.iv_ff + 3:self.iv_ff + 6]
                  - skew(r_tw) @ f_ff)
        return np.r_[force, moment]

    # --- forward kinematics -------------------------------------------------------------
    def forward(self, lengths: np.ndarray, x_guess: np.ndarray | None = None,
                tol: float = FK_TOLERANCE, max_iter: int = FK_MAX_ITER) -> np.ndarray:
        """Tip pose from leg lengths by Newton's method on ``l(x) = lengths``.

        Each iteration solves ``J dx = lengths - l(x)`` and updates ``p += dv``,
        ``R = exp(dw) R``. Raises :class:`KinematicsError` if the residual is not below
        ``tol`` after ``max_iter`` iterations or the Jacobian is singular.
        """
        lengths = np.asarray(lengths, float)
        x = np.array(self.x0 if x_guess is None else x_guess, float)
        for _ in range(max_iter):
            residual = lengths - self.leg_lengths(x)
            if np.max(np.abs(residual)) <= tol:
                return x
            try:
                step = np.linalg.solve(self.jacobian(x), residual)
            except np.linalg.LinAlgError:
                raise KinematicsError(FK_SINGULAR) from None
            x[:3] += step[:3]
            x[3:] = log3(exp3(step[3:]) @ exp3(x[3:]))
            if not np.all(np.isfinite(x)):
                break
        raise forward_not_converged(max_iter, float(np.max(np.abs(lengths - self.leg_lengths(x)))))


def condition_number(J: np.ndarray) -> float:
    """2-norm condition number of the leg Jacobian; it grows without bound near singularities."""
    return float(np.linalg.cond(J))
