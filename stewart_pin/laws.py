r"""The paper's three impedance control laws (Eq. 9, Eq. 10, Eq. 13 with Eq. 11, 12, 14).

Every law is a small class: built once from the parameter set the controller believes in
(its own :class:`~stewart_pin.dynamics.TaskSpaceDynamics` or
:class:`~stewart_pin.dynamics.Linearization`, never the plant's), then called once per
control sample with a measurement, it returns the six leg forces ``tau`` (N, positive
extends the leg).

The desired impedance (Eq. 4) is ``Mx dx_dd + Bx dx_d + Kx dx = dFe`` with ``dx = x - x0``
and ``dFe = Fe - Fd``; ``Fe`` is the environment's wrench on the tip, ``Fd`` the desired
one. In steady state ``Kx dx = Fe - Fd``; with the paper's spring environment
``Fe = -Ke dx``, so ``dx = -(Kx + Ke)^-1 Fd`` and the contact force settles at
``Ke (Kx + Ke)^-1 Fd``, not at ``Fd``.

Eq. 9 needs the tip pose and twist; the two linear laws receive only
:class:`~stewart_pin.sensing.LegMeasurement` (leg lengths, leg rates, wrench).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from .dynamics import Linearization, TaskSpaceDynamics
from .sensing import LegMeasurement, PoseMeasurement


def diag6(value, name: str = "value") -> np.ndarray:
    """A 6-vector from a scalar (same on every axis) or six values."""
    arr = np.asarray(value, float)
    if arr.shape not in ((), (6,)):
        raise ValueError(f"{name} must be a number or 6 numbers")
    return np.broadcast_to(arr, (6,)).copy()


@dataclass(frozen=True)
class ImpedanceModel:
    """The desired impedance of Eq. 4 with diagonal ``Mx``, ``Bx``, ``Kx`` (world axes)."""

    Mx: np.ndarray
    Bx: np.ndarray
    Kx: np.ndarray

    @classmethod
    def make(cls, Mx=50.0, Bx=1000.0, Kx=5000.0) -> "ImpedanceModel":
        """The paper's values by default: ``Mx = 50``, ``Bx = 1000``, ``Kx = 5000`` per axis."""
        return cls(diag6(Mx, "Mx"), diag6(Bx, "Bx"), diag6(Kx, "Kx"))

    def residual(self, dx, dxd, dxdd, dFe) -> np.ndarray:
        """``Mx dx_dd + Bx dx_d + Kx dx - dFe``: zero when Eq. 4 is followed exactly."""
        return self.Mx * dxdd + self.Bx * dxd + self.Kx * dx - dFe


class Eq9NonlinearLaw:
    r"""Impedance control on the nonlinear dynamics, tip pose measured (Eq. 9).

    .. math:: \tau = D(x)^{-1}\big(M(x) M_x^{-1}(dF_e - B_x \dot x - K_x dx)
              + C(x, \dot x) - F_e\big)

    ``M``, ``C``, ``D`` are those of the controller's parameter set; with exact parameters
    the closed loop (Eq. 1) is exactly the impedance model (Eq. 4) -- the paper's
    reference. Computed as one closed-chain inverse dynamics pass
    (:meth:`TaskSpaceDynamics.leg_forces` with the desired tip acceleration).
    """

    needs_pose = True
    equation = "Eq. 9"

    def __init__(self, dyn: TaskSpaceDynamics, impedance: ImpedanceModel, Fd, x0=None):
        self.dyn, self.imp = dyn, impedance
        self.Fd = diag6(Fd, "Fd")
        self.x0 = dyn.kin.x0 if x0 is None else np.asarray(x0, float)
        self.stiffness = impedance.Kx.copy()

    def reset(self) -> None:
        pass

    def __call__(self, m: PoseMeasurement, ldd_true=None) -> np.ndarray:
        dx = m.x - self.x0
        xdd = (m.Fe - self.Fd - self.imp.Bx * m.xd - self.imp.Kx * dx) / self.imp.Mx
        return self.dyn.leg_forces(m.x, m.xd, xdd, m.Fe)


@dataclass(frozen=True)
class LinearGains:
    r"""The constant gains of Eq. 10 and the terms of Eq. 14, precomputed at ``x0``.

    .. math::
        K_v = \bar D^{-1}(\bar C - \bar M M_x^{-1} B_x) J^{-1}, \quad
        K_p = \bar D^{-1}(\bar G - \bar M M_x^{-1} K_x) J^{-1}, \quad
        K_f = \bar D^{-1} \bar M M_x^{-1}

    ``Kp`` is linear in the stiffness: ``Kp(Kx) = P - Kf diag(Kx) J^{-1}`` with
    ``P = Dbar^-1 Gbar J^-1``, which is how Eq. 14 is evaluated at every sample.
    """

    Kv: np.ndarray
    Kp: np.ndarray
    Kf: np.ndarray
    P: np.ndarray
    Dbar_inv: np.ndarray
    J_inv: np.ndarray
    tau0: np.ndarray

    @classmethod
    def from_linearization(cls, lin: Linearization, imp: ImpedanceModel) -> "LinearGains":
        Dinv = np.linalg.inv(lin.Dbar)
        Jinv = np.linalg.inv(lin.J)
        Kf = Dinv @ lin.Mbar @ np.diag(1.0 / imp.Mx)
        Kv = Dinv @ (lin.Cbar - lin.Mbar @ np.diag(imp.Bx / imp.Mx)) @ Jinv
        P = Dinv @ lin.Gbar @ Jinv
        return cls(Kv, stiffness_gain(P, Kf, Jinv, imp.Kx), Kf, P, Dinv, Jinv, lin.tau0.copy())


def stiffness_gain(P: np.ndarray, Kf: np.ndarray, J_inv: np.ndarray, Kx: np.ndarray) -> np.ndarray:
    r"""Eq. 14: ``Kp_hat = Dbar^-1 (Gbar - Mbar Mx^-1 diag(Kx_hat)) J^-1 = P - Kf diag(Kx_hat) J^-1``."""
    return P - Kf @ (Kx[:, None] * J_inv)


class Eq10LinearLaw:
    r"""Impedance control on the linearized dynamics, leg-space measurements only (Eq. 10).

    .. math:: \tau = K_v\, d\dot l + K_p\, dl + K_f\, dF_e - \bar D^{-1} F_e + \tau_0

    with ``dl = l - l0``, ``dl_dot = l_dot`` and the gains of :class:`LinearGains`, all
    precomputed at ``x0`` from the controller's parameter set. Substituted into Eq. 3 it
    gives Eq. 4 to first order.
    """

    needs_pose = False
    equation = "Eq. 10"

    def __init__(self, lin: Linearization, impedance: ImpedanceModel, Fd, l0):
        self.lin, self.imp = lin, impedance
        self.gains = LinearGains.from_linearization(lin, impedance)
        self.Fd = diag6(Fd, "Fd")
        self.l0 = np.asarray(l0, float)
        self.stiffness = impedance.Kx.copy()

    def reset(self) -> None:
        pass

    def _tau(self, m: LegMeasurement, Kp: np.ndarray) -> np.ndarray:
        g = self.gains
        return g.Kv @ m.ld + Kp @ (m.l - self.l0) + g.Kf @ (m.Fe - self.Fd) - g.Dbar_inv @ m.Fe + g.tau0

    def __call__(self, m: LegMeasurement, ldd_true=None) -> np.ndarray:
        return self._tau(m, self.gains.Kp)


@dataclass(frozen=True)
class VaryingStiffnessGains:
    """``Gp``, ``GI`` of Eq. 12 (per axis) and how Eq. 11 gets the leg accelerations.

    ``acceleration = "filtered"``: a filtered derivative of the measured leg rates,
    ``H(s) = wc s / (s + wc)`` with ``wc = 2 pi cutoff_hz``, discretized by Tustin's rule at
    the control rate (``scipy.signal.bilinear``). ``"true"``: the simulator's value of the
    leg accelerations just before the sample (the paper's likely case; not a measurement).
    """

    Gp: np.ndarray
    GI: np.ndarray
    acceleration: str = "filtered"
    cutoff_hz: float = 100.0


class Eq13VaryingStiffnessLaw(Eq10LinearLaw):
    r"""Eq. 10 with a stiffness that varies with the impedance error (Eq. 11-14).

    Impedance error in leg space (Eq. 11), with ``Ml = J^-T Mx J^-1`` etc. (Eq. 8) and
    ``dtau_e = J^-T dFe`` (Eq. 6):

    .. math:: e = M_l\, d\ddot l + B_l\, d\dot l + K_l\, dl - d\tau_e

    Varying stiffness (Eq. 12), ``E = diag(e_1 .. e_6)`` indexing legs while ``Kx_hat``
    indexes world axes, literally as the paper writes it:

    .. math:: \hat K_x = K_{x0}\big(I + G_p E + G_I \textstyle\int E\, dt\big)

    and the law (Eq. 13) is Eq. 10 with ``Kp`` replaced by Eq. 14's
    ``Kp_hat = Dbar^-1 (Gbar - Mbar Mx^-1 Kx_hat) J^-1``. The integral is a rectangle
    rule at the control period ``T``; the error of the current sample enters both terms.
    """

    equation = "Eq. 13"

    def __init__(self, lin: Linearization, impedance: ImpedanceModel, Fd, l0,
                 gains: VaryingStiffnessGains, T: float):
        super().__init__(lin, impedance, Fd, l0)
        if gains.acceleration not in ("filtered", "true"):
            raise ValueError("acceleration must be 'filtered' or 'true'")
        self.vs = gains
        self.T = T
        JinvT = self.gains.J_inv.T
        Jinv = self.gains.J_inv
        self.Ml = JinvT @ np.diag(impedance.Mx) @ Jinv  # Eq. 8a
        self.Bl = JinvT @ np.diag(impedance.Bx) @ Jinv  # Eq. 8b
        self.Kl = JinvT @ np.diag(impedance.Kx) @ Jinv  # Eq. 8c
        self.JinvT = JinvT
        wc = 2.0 * np.pi * gains.cutoff_hz
        b, a = scipy.signal.bilinear([wc, 0.0], [1.0, wc], fs=1.0 / T)
        self._b, self._a = b / a[0], a / a[0]
        self.reset()

    def reset(self) -> None:
        self.integral = np.zeros(6)
        self.error = np.zeros(6)
        self.stiffness = self.imp.Kx.copy()
        self._ld_prev = None
        self._ldd_prev = np.zeros(6)

    def leg_acceleration(self, ld: np.ndarray) -> np.ndarray:
        """Filtered derivative of the measured leg rates (one Tustin step)."""
        prev = ld if self._ld_prev is None else self._ld_prev
        ldd = self._b[0] * ld + self._b[1] * prev - self._a[1] * self._ldd_prev
        self._ld_prev, self._ldd_prev = ld.copy(), ldd
        return ldd

    def impedance_error(self, m: LegMeasurement, ldd: np.ndarray) -> np.ndarray:
        """Eq. 11: ``e = Ml dl_dd + Bl dl_d + Kl dl - J^-T dFe`` (leg space, N)."""
        return (self.Ml @ ldd + self.Bl @ m.ld + self.Kl @ (m.l - self.l0)
                - self.JinvT @ (m.Fe - self.Fd))

    def output(self, m: LegMeasurement, ldd: np.ndarray, integral: np.ndarray, e=None):
        """The law as a function: ``(tau, e, Kx_hat)`` for leg accelerations ``ldd`` and the
        integral of the impedance error ``integral`` (Eq. 11, 12, 13, 14). No state changes.
        ``e``, if given, is Eq. 11's error for ``(m, ldd)`` already computed."""
        e = self.impedance_error(m, ldd) if e is None else e
        Kx_hat = self.imp.Kx * (1.0 + self.vs.Gp * e + self.vs.GI * integral)  # Eq. 12
        g = self.gains
        return self._tau(m, stiffness_gain(g.P, g.Kf, g.J_inv, Kx_hat)), e, Kx_hat  # Eq. 13, 14

    def __call__(self, m: LegMeasurement, ldd_true=None) -> np.ndarray:
        if self.vs.acceleration == "true":
            if ldd_true is None:
                raise ValueError("Eq. 13 with acceleration = 'true' needs the simulator's value")
            ldd = np.asarray(ldd_true, float)
        else:
            ldd = self.leg_acceleration(m.ld)
        e = self.impedance_error(m, ldd)
        integral = self.integral + e * self.T
        tau, self.error, self.stiffness = self.output(m, ldd, integral, e)
        self.integral = integral
        return tau
