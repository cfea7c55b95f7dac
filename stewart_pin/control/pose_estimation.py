r"""Eq. 9 without a pose sensor: the pose and twist estimated from the leg measurements.

A real parallel manipulator measures its six leg lengths and rates, not its tip pose.
:class:`Eq9ForwardKinematicsLaw` runs Eq. 9 (:class:`~stewart_pin.control.laws.Eq9NonlinearLaw`)
on the pose and twist the controller estimates from them with its own kinematic model:

.. math:: \hat x_k = \mathrm{FK}(l_k;\ \hat x_{k-1}), \qquad
          \hat{\dot x}_k = J(\hat x_k)^{-1} \dot l_k

``FK`` is Newton's method on ``l(x) = l_k``
(:meth:`~stewart_pin.model.kinematics.Kinematics.forward`, residual below
:data:`FK_LAW_TOLERANCE`) warm-started from the last sample's estimate, which is the law's
state. With exact parameters and noiseless sensors ``hat x = x`` to that tolerance and
the law equals Eq. 9 with the pose measured; with the controller's own (wrong) anchors or
noisy leg lengths, it shows what the pose estimation costs.

Linear form: the warm start changes the output by less than the tolerance, so the law is
a static map of ``(l, l_dot, Fe)``: its gain is a central difference of the law itself in
those signals about the operating point (:data:`~stewart_pin.control.laws.FD_STEP`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from stewart_pin.control.laws import FD_STEP, CompiledConstants, Eq9NonlinearLaw, OperatingPoint
from stewart_pin.control.sensing import LegMeasurement, PoseMeasurement
from stewart_pin.model.kinematics import FK_MAX_ITER

FK_LAW_TOLERANCE = 1e-13
"""Leg-length residual (m) at which the law's forward kinematics stops (Newton converges
quadratically: the pose error is then at the level of rounding)."""


@dataclass(frozen=True)
class PoseEstimate:
    """The state of :class:`Eq9ForwardKinematicsLaw`: the last pose estimate (warm start)
    and the stiffness diagonal the law uses (``Kx``)."""

    x: np.ndarray
    stiffness: np.ndarray


class Eq9ForwardKinematicsLaw(Eq9NonlinearLaw):
    """Eq. 9 on the pose and twist estimated from the leg lengths and rates (module docstring)."""

    needs_pose = False
    equation = "Eq. 9 (forward kinematics)"

    def initial_state(self) -> PoseEstimate:
        return PoseEstimate(np.array(self.dyn.kin.x0, float), self.imp.Kx.copy())

    def stiffness(self, state: PoseEstimate) -> np.ndarray:  # type: ignore[override]
        return state.stiffness

    def compiled_constants(self) -> CompiledConstants:
        """Eq. 9's constants and Newton's tolerance and iteration count (the kinematics is
        the believed model's)."""
        eq9 = super().compiled_constants()
        return dataclasses.replace(eq9, kind="eq9_fk", values={
            **eq9.values, "fk_tol": FK_LAW_TOLERANCE, "fk_max_iter": FK_MAX_ITER})

    def compiled_state(self, state: PoseEstimate) -> dict[str, Any]:
        """The last pose estimate (the warm start)."""
        return {"pose": np.asarray(state.x, float)}

    def estimate(self, l, ld, x_guess) -> tuple[np.ndarray, np.ndarray]:
        """``(x_hat, xd_hat)`` from leg lengths ``l`` and rates ``ld``, Newton from ``x_guess``."""
        kin = self.dyn.kin
        x = kin.forward(l, x_guess, tol=FK_LAW_TOLERANCE)
        return x, np.linalg.solve(kin.jacobian(x), ld)

    def estimated_output(self, m, x_guess) -> tuple[np.ndarray, np.ndarray]:
        """``(tau, x_hat)``: Eq. 9 at the estimated pose and twist."""
        x, xd = self.estimate(m.l, m.ld, x_guess)
        zero = np.zeros(6)
        return self.output(PoseMeasurement(m.t, zero, zero, m.Fe, x, xd)), x

    def step(self, state: PoseEstimate, m: LegMeasurement, ldd_true=None):  # type: ignore[override]
        tau, x = self.estimated_output(m, state.x)
        return PoseEstimate(x, state.stiffness), tau

    def continuous(self, s, m):
        x_guess = m.x if isinstance(m, PoseMeasurement) else None
        return self.estimated_output(m, x_guess)[0], np.zeros(0)

    def sampled_state(self, s, m) -> PoseEstimate:  # type: ignore[override]
        x_guess = m.x if isinstance(m, PoseMeasurement) else None
        return PoseEstimate(self.estimate(m.l, m.ld, x_guess)[0], self.imp.Kx.copy())

    def gain(self, op: OperatingPoint) -> np.ndarray:
        """``d tau / d(l, l_dot, Fe)`` by central differences of the law (6 x 30; the pose
        and twist columns are zero: the law does not read them)."""
        l, ld, Fe = op.m.l, op.m.ld, op.m.Fe
        guess = op.state.x
        G = np.zeros((6, 30))
        h = FD_STEP
        for k, e in enumerate(np.eye(6) * h):
            for col, scale, plus, minus in ((12 + k, 1.0, (l + e, ld, Fe), (l - e, ld, Fe)),
                                            (18 + k, 1.0, (l, ld + e, Fe), (l, ld - e, Fe)),
                                            (24 + k, 1e3, (l, ld, Fe + e * 1e3), (l, ld, Fe - e * 1e3))):
                tp = self.estimated_output(LegMeasurement(0.0, *plus), guess)[0]
                tm = self.estimated_output(LegMeasurement(0.0, *minus), guess)[0]
                G[:, col] = (tp - tm) / (2 * h * scale)
        return G
