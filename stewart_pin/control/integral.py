r"""Integral action on Eq. 11's impedance error: on Eq. 10 (the baseline the paper omits) and on Eq. 9.

The paper compares its varying stiffness (Eq. 13) with Eq. 9 and Eq. 10, neither of which
integrates anything; the question a control engineer asks is whether Eq. 13 buys anything
over plain integral action on the same error. :class:`Eq10IntegralLaw` is that baseline.
It computes Eq. 11's error exactly as Eq. 13 does, by running Eq. 13's own sample
(:class:`~stewart_pin.control.varying_stiffness.Eq13VaryingStiffnessLaw`, reading
``"leg"``) with ``Gp = GI = 0``: ``Kx_hat = Kx``, so its leg forces are Eq. 10's, and its
state holds the rectangle-rule integral of ``e`` at the control period, with the same
acceleration estimate (filtered derivative or the simulator's value). Its gain rule is
:func:`integral_gain`.

:class:`Eq9IntegralLaw` adds the same integral to Eq. 9, the law that measures the tip pose:
its error is Eq. 4's residual in the measured pose and twist, mapped to leg space by ``J^-T``
as Eq. 11 maps it, with the gain of the same rule. Its equilibrium is Eq. 4 in the true pose
whatever the controller's model: it has no floor of leg sensing
(:mod:`stewart_pin.analysis.sensing_floor`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from stewart_pin.columns import AXES
from stewart_pin.control.laws import (
    FD_STEP,
    LEGS,
    CompiledConstants,
    Eq9NonlinearLaw,
    ImpedanceModel,
    LinearForm,
    OperatingPoint,
    diag6,
    impedance_constants,
)
from stewart_pin.control.sensing import LegMeasurement, PoseMeasurement
from stewart_pin.control.varying_stiffness import (
    Eq13VaryingStiffnessLaw,
    VaryingStiffnessGains,
    VaryingStiffnessState,
    derivative_filter,
    error_integral_continuous_form,
    error_integral_sampled_form,
)
from stewart_pin.defaults import DEFAULTS
from stewart_pin.errors import StewartPinError
from stewart_pin.model.dynamics import Linearization, TaskSpaceDynamics, perturb_pose

if TYPE_CHECKING:
    import control as ct  # imported where used: simulating a case needs none of it

_VS = DEFAULTS["varying_stiffness"]


@dataclass(frozen=True)
class IntegralGains:
    """The integral baseline's settings: ``rho``, the integral modes' decay rate as a
    multiple of the impedance's slowest one (:func:`integral_gain`), and how Eq. 11 gets
    the leg accelerations (``acceleration``, ``cutoff_hz``: as
    :class:`~stewart_pin.control.varying_stiffness.VaryingStiffnessGains`, the study file's
    ``[varying_stiffness]`` keys). Defaults: :data:`stewart_pin.defaults.DEFAULTS`."""

    rho: float = DEFAULTS["integral"]["rho"]
    acceleration: str = _VS["acceleration"]
    cutoff_hz: float = _VS["cutoff_hz"]

    def __post_init__(self):
        object.__setattr__(self, "rho", float(self.rho))
        if not (np.isfinite(self.rho) and self.rho > 0.0):
            raise ValueError("rho must be a positive number")
        VaryingStiffnessGains(np.zeros(6), np.zeros(6), self.acceleration, self.cutoff_hz)  # the same checks


def slowest_decay_rate(imp: ImpedanceModel, Ke, Be) -> float:
    r"""The slowest decay rate ``sigma`` (1/s) of the impedance model against a spring-damper.

    Eq. 4 against ``Fe = -Ke dx - Be dx_dot`` (diagonal) is, per axis,
    ``Mx s^2 + (Bx + Be) s + (Kx + Ke) = 0``; with ``b = Bx + Be``, ``k = Kx + Ke``, its
    roots are ``s = (-b +- sqrt(b^2 - 4 Mx k)) / (2 Mx)``, whose slower decay rate is

    .. math:: \sigma_i = \frac{b - \mathrm{Re}\sqrt{b^2 - 4 M_x k}}{2 M_x}

    (``b / (2 Mx)`` when the roots are complex). Returns ``min_i sigma_i``. ``Ke``, ``Be``:
    a number or six values (the environment linearized at rest in contact).
    """
    Mx, b = imp.Mx, imp.Bx + diag6(Be, "Be")
    k = imp.Kx + diag6(Ke, "Ke")
    root = np.sqrt(np.maximum(b * b - 4.0 * Mx * k, 0.0))
    return float(np.min((b - root) / (2.0 * Mx)))


def integral_gain(lin: Linearization, imp: ImpedanceModel, sigma: float, rho: float) -> np.ndarray:
    r"""The tuning rule of :class:`Eq10IntegralLaw` and :class:`Eq9IntegralLaw`: ``K_I = rho sigma A_hat^-1``.

    ``A = J^-T Mx Mbar^-1 J^T`` maps the integral's leg forces to Eq. 11's error
    (:class:`Eq10IntegralLaw`); ``A_hat`` is it with the believed ``Mbar`` at ``x0``, so

    .. math:: K_I = \rho\,\sigma\,\hat A^{-1} = \rho\,\sigma\, J^{-T} \hat{\bar M} M_x^{-1} J^T
              = \rho\,\sigma\, K_f J^T

    (``Kf = Dbar^-1 Mbar Mx^-1`` of Eq. 10, ``Dbar = J^T``). With the exact model
    ``K_I A = rho sigma I``: the six integral modes decay at ``rho sigma``, ``sigma`` the
    slowest rate of the impedance against the environment (:func:`slowest_decay_rate`).
    With a wrong mass estimate ``K_I A = rho sigma J^-T Mbar_hat Mbar^-1 J^T``: the modes
    move by the mass ratios (Table 1's errors), the equilibrium does not. Eq. 9's integral
    meets the same ``A`` (:class:`Eq9IntegralLaw`), so the same rule gives it the same modes.
    """
    JinvT = np.linalg.inv(lin.J).T
    A_hat_inv = JinvT @ lin.Mbar @ np.diag(1.0 / imp.Mx) @ lin.J.T
    return rho * sigma * A_hat_inv


class Eq10IntegralLaw:
    r"""Eq. 10 with integral action on Eq. 11's impedance error (a baseline for Eq. 13).

    .. math:: \tau = \tau_{10} - K_I \int e\, dt, \qquad
              e = M_l\, d\ddot l + B_l\, d\dot l + K_l\, dl - d\tau_e

    ``tau_10`` is Eq. 10, ``e`` Eq. 11's error (``Ml = J^-T Mx J^-1`` etc., Eq. 8;
    ``dtau_e = J^-T dFe``, Eq. 6), computed exactly as Eq. 13 computes it (the same
    acceleration estimate, the same rectangle rule at the control period ``T``, the current
    sample included): the law runs Eq. 13's sample with ``Gp = GI = 0``. ``K_I``
    (6 x 6, leg space) is :func:`integral_gain`.

    **Equilibria.** At rest ``dl_dd = dl_d = 0``, and the integral's derivative is ``e``:
    an equilibrium of the loop has ``e = 0``, i.e. ``Kl dl = dtau_e``, which is Eq. 7 at
    rest and, with ``dl = J dx``, ``dFe = J^T dtau_e`` (Eq. 5, 6), ``Kx dx = dFe``: Eq. 4
    at rest to first order in the kinematics. This holds whatever the mass and gravity
    estimates (they only change the integral's value there, ``K_I z = tau_10 - tau``),
    so against the spring ``Fe = -Ke dx`` the contact force settles at
    ``Ke (Kx + Ke)^-1 Fd`` (:meth:`ImpedanceModel.steady_force`), unlike Eq. 10's.

    **The integral's dynamics with the exact model.** Write ``tau_I = -K_I z``,
    ``z_dot = e``. Eq. 10 in Eq. 3 (``Dbar = J^T``, ``dl = J dx``) cancels
    ``Cbar``, ``Gbar`` and ``Fe`` and leaves

    .. math:: \bar M d\ddot x = -\bar M M_x^{-1}(B_x d\dot x + K_x dx - dF_e) + J^T \tau_I

    so Eq. 4's residual is ``Mx dx_dd + Bx dx_d + Kx dx - dFe = Mx Mbar^-1 J^T tau_I``, and
    Eq. 11's error, ``J^-T`` times it (``e = J^-T (Mx J^-1 dl_dd + ...)``), is
    ``e = A tau_I`` with

    .. math:: A = J^{-T} M_x \bar M^{-1} J^T, \qquad
              \dot\tau_I = -K_I \dot z = -K_I A\, \tau_I

    ``A`` is similar to ``Mx Mbar^-1`` (positive eigenvalues), so ``K_I = rho sigma A^-1``
    gives six modes at ``-rho sigma``; the minus sign in ``tau = tau_10 - K_I z`` is the
    one that makes them decay. The impedance dynamics are driven by ``tau_I`` and do not
    feed back into it: the loop's poles are Eq. 4's and ``-eig(K_I A)`` (with the true
    acceleration; the filtered derivative moves them by ``~ rate / wc``).

    Continuous form: ``z_dot = e`` with ``ldd = wc (ld - r)``, ``r_dot = wc (ld - r)`` (as
    Eq. 13's); linear form: Eq. 10's gain plus ``-K_I`` times the integral, built by
    Eq. 13's state-space assembly with ``Gp = 0``.
    """

    needs_pose = False
    equation = "Eq. 10 + integral"

    def __init__(self, lin: Linearization, impedance: ImpedanceModel, Fd, l0, KI: np.ndarray,
                 T: float, acceleration: str = _VS["acceleration"], cutoff_hz: float = _VS["cutoff_hz"]):
        vs = VaryingStiffnessGains(np.zeros(6), np.zeros(6), acceleration, cutoff_hz, "leg")
        self.eq13 = Eq13VaryingStiffnessLaw(lin, impedance, Fd, l0, vs, T)  # Eq. 10 and Eq. 11's e
        self.eq10 = self.eq13.eq10
        self.imp, self.Fd, self.l0, self.T = impedance, self.eq13.Fd, self.eq13.l0, T
        self.KI = np.asarray(KI, float)
        if self.KI.shape != (6, 6) or not np.all(np.isfinite(self.KI)):
            raise StewartPinError("the integral gain K_I must be a finite 6 x 6 matrix")

    @property
    def needs_true_acceleration(self) -> bool:
        return self.eq13.needs_true_acceleration

    @property
    def continuous_state_names(self) -> tuple[str, ...]:
        return tuple([f"z{k}" for k in LEGS] + [f"r{k}" for k in LEGS])

    def initial_state(self) -> VaryingStiffnessState:
        return self.eq13.initial_state()

    def stiffness(self, state: VaryingStiffnessState) -> np.ndarray:
        """``Kx``: the stiffness is not varied."""
        return state.stiffness

    def step(self, state: VaryingStiffnessState, m: LegMeasurement, ldd_true=None):
        """One sample: Eq. 13's with zero gains (Eq. 10, Eq. 11's ``e`` and its integral),
        then ``tau - K_I int e dt``."""
        state, tau = self.eq13.step(state, m, ldd_true)
        return state, tau - self.KI @ state.integral

    def compiled_constants(self) -> CompiledConstants:
        """Eq. 13's constants with ``Gp = GI = 0`` and ``K_I``, kind ``eq10_integral``."""
        return CompiledConstants("eq10_integral", {**self.eq13.compiled_constants().values, "KI": self.KI})

    def compiled_state(self, state: VaryingStiffnessState) -> dict[str, Any]:
        """The integral of ``e`` and the derivative filter's memory (as Eq. 13's)."""
        return self.eq13.compiled_state(state)

    # --- continuous form: the nonlinear loop's equilibrium ------------------------------
    def continuous(self, s, m):
        """``(tau, s_dot)`` with ``ldd = wc (ld - r)``, ``z_dot = e``, ``r_dot = ldd``."""
        z, r = s[:6], s[6:]
        ldd = self.eq13.wc * (m.ld - r)
        e = self.eq13.impedance_error(m, ldd)
        return self.eq10.output(m) - self.KI @ z, np.concatenate([e, ldd])

    def equilibrium_error(self, m) -> np.ndarray | None:
        """An equilibrium has ``e = 0`` (Eq. 11 at rest): that fixes the pose."""
        return self.eq13.impedance_error(m, np.zeros(6))

    def rest_state(self, m, tau) -> np.ndarray:
        """The state at rest whose leg forces are ``tau``: ``K_I z = tau_10 - tau``, ``r = ld``."""
        return np.concatenate([np.linalg.solve(self.KI, self.eq10.output(m) - tau), m.ld])

    def sampled_state(self, s, m) -> VaryingStiffnessState:
        z, r = s[:6], s[6:]
        ldd = self.eq13.wc * (m.ld - r)
        e = self.eq13.impedance_error(m, ldd)
        return VaryingStiffnessState(np.array(z, float), e, self.imp.Kx.copy(), np.array(m.ld, float), ldd)

    # --- linear form --------------------------------------------------------------------
    def linearize(self, op: OperatingPoint, T: float | None) -> ct.StateSpace:
        """:meth:`linear_form` as a python-control system."""
        return self.linear_form(op, T).statespace()

    def linear_form(self, op: OperatingPoint, T: float | None) -> LinearForm:
        """Exact (the law is affine): ``tau = G y - K_I z`` with Eq. 10's gain ``G`` and
        ``z`` integrating ``e``; continuous (states ``z``, ``r``) or, for ``T``, as
        :meth:`step` runs it (states ``z_{k-1}``, ``ld_{k-1}``, ``ldd_{k-1}``)."""
        eq13 = self.eq13
        Sl, Sld, SF = (np.eye(30)[12:18], np.eye(30)[18:24], np.eye(30)[24:30])
        E_y = eq13.Eb @ Sld + eq13.Ek @ Sl - eq13.Ef @ SF  # de/dy without the ldd term
        T_y = self.eq10.static_gain(self.eq10.gains.Kp)
        KG, Pz, zs = np.zeros((6, 6)), np.eye(6), [f"z{k}" for k in LEGS]
        if T is None:
            return eq13._continuous_form(E_y, T_y, KG, -self.KI, Pz, Sld, zs)
        return eq13._sampled_form(T, E_y, T_y, KG, -self.KI, Pz, Sld, zs)


class Eq9IntegralLaw:
    r"""Eq. 9 with integral action on the impedance error in the measured pose.

    .. math:: \tau = \tau_9 - K_I \int e\, dt, \qquad
              e = J^{-T}\big(M_x\, d\ddot x + B_x\, d\dot x + K_x\, dx - dF_e\big)

    ``tau_9`` is Eq. 9 (:class:`~stewart_pin.control.laws.Eq9NonlinearLaw`: the believed
    model, the measured pose ``x``, twist ``x_dot`` and wrench ``Fe``), ``dx = x - x0``,
    ``dFe = Fe - Fd``; ``e`` is Eq. 4's residual in the measured pose mapped to leg space as
    Eq. 11 maps it (``J = J(x0)`` of the believed model; Eq. 11 is this with ``dx ~ J^-1 dl``,
    ``Ml = J^-T Mx J^-1`` etc.), ``dx_dd`` the filtered derivative of the measured twist
    (``H(s) = wc s / (s + wc)``, Tustin's rule at the control period ``T``, as Eq. 13 filters
    the leg rates), its integral the rectangle rule at ``T``, the current sample included.
    ``K_I`` is :func:`integral_gain`, the rule of :class:`Eq10IntegralLaw`.

    **Equilibria.** At rest ``dx_dd = dx_d = 0`` and the integral's derivative is ``e``: an
    equilibrium has ``e = 0``, and ``J^-T`` is invertible, so

    .. math:: K_x (x - x_0) = F_e - F_d,

    Eq. 4 at rest exactly, in the measured (true) pose: no kinematic model is needed to find
    the pose (the believed ``J`` only weighs the error's components) and no term is first
    order. It holds whatever the mass, gravity and anchor estimates (they change the
    integral's value there, ``K_I z = tau_9 - tau``, not the pose): against the spring
    ``Fe = -Ke (x - x0)`` the contact force settles at ``Ke (Kx + Ke)^-1 Fd``, where the
    exact-model reference settles. A leg-sensing law rests where its believed kinematics put
    the pose (:mod:`stewart_pin.analysis.sensing_floor`); this one has no such floor.

    **The integral's dynamics with the exact model.** With ``tau_I = -K_I z`` Eq. 9 in Eq. 1
    (``M x_dd + C = D tau + Fe``) leaves ``M dx_dd = M Mx^-1 (dFe - Bx dx_d - Kx dx) + D tau_I``:
    Eq. 4's residual is ``Mx M^-1 D tau_I`` and, near ``x0`` (``D = J^T``),

    .. math:: e = A\, \tau_I, \qquad A = J^{-T} M_x \bar M^{-1} J^T, \qquad
              \dot\tau_I = -K_I A\, \tau_I

    the ``A`` of :class:`Eq10IntegralLaw`: :func:`integral_gain` puts the six integral modes
    at ``-rho sigma`` here too, and Eq. 4's poles are Eq. 9's.

    Continuous form: ``z_dot = e`` with ``x_dd = wc (x_dot - r)``, ``r_dot = wc (x_dot - r)``.
    Linear form: Eq. 9's (:meth:`Eq9NonlinearLaw.gain`) plus ``-K_I`` times the integral, its
    error's pose columns a central difference of ``x - x0`` in the pose (left perturbations),
    assembled as Eq. 13's with ``Gp = 0`` (the state-space of
    :func:`~stewart_pin.control.varying_stiffness.error_integral_sampled_form`). The state is a
    :class:`~stewart_pin.control.varying_stiffness.VaryingStiffnessState` whose filter memory
    (``ld_prev``, ``ldd_prev``) holds the twist and its derivative. Only the filtered
    derivative: the simulators give no tip acceleration to a law.
    """

    needs_pose = True
    equation = "Eq. 9 + integral"

    def __init__(self, dyn: TaskSpaceDynamics, lin: Linearization, impedance: ImpedanceModel, Fd, KI: np.ndarray,
                 T: float, acceleration: str = _VS["acceleration"], cutoff_hz: float = _VS["cutoff_hz"]):
        if acceleration != "filtered":
            raise StewartPinError("Eq. 9 + integral takes the tip acceleration from the filtered derivative of "
                                  "the measured twist: acceleration must be 'filtered'")
        self.eq9 = Eq9NonlinearLaw(dyn, impedance, Fd, lin.x0)
        self.imp, self.Fd, self.x0, self.T = impedance, self.eq9.Fd, self.eq9.x0, T
        self.KI = np.asarray(KI, float)
        if self.KI.shape != (6, 6) or not np.all(np.isfinite(self.KI)):
            raise StewartPinError("the integral gain K_I must be a finite 6 x 6 matrix")
        JinvT = np.linalg.inv(lin.J).T
        # e = Em x_dd + Eb x_d + Ek dx - Ef dFe
        self.Em, self.Eb, self.Ek = (JinvT @ np.diag(v) for v in (impedance.Mx, impedance.Bx, impedance.Kx))
        self.Ef = JinvT
        self.wc = 2.0 * np.pi * float(cutoff_hz)
        self.filter_b, self.filter_a = derivative_filter(self.wc, T)

    @property
    def needs_true_acceleration(self) -> bool:
        return False

    @property
    def continuous_state_names(self) -> tuple[str, ...]:
        return tuple([f"z{k}" for k in LEGS] + [f"r_{a}" for a in AXES])

    def initial_state(self) -> VaryingStiffnessState:
        return VaryingStiffnessState(np.zeros(6), np.zeros(6), self.imp.Kx.copy())

    def stiffness(self, state: VaryingStiffnessState) -> np.ndarray:
        """``Kx``: the stiffness is not varied."""
        return state.stiffness

    def impedance_error(self, m: PoseMeasurement, xdd: np.ndarray) -> np.ndarray:
        """``e = J^-T (Mx x_dd + Bx x_dot + Kx (x - x0) - (Fe - Fd))`` (leg space, N)."""
        return self.Em @ xdd + self.Eb @ m.xd + self.Ek @ (m.x - self.x0) - self.Ef @ (m.Fe - self.Fd)

    def filtered_acceleration(self, state: VaryingStiffnessState, xd: np.ndarray) -> np.ndarray:
        """The filtered derivative of the measured twist (one Tustin step)."""
        prev = xd if state.ld_prev is None else state.ld_prev
        b, a = self.filter_b, self.filter_a
        return b[0] * xd + b[1] * prev - a[1] * state.ldd_prev

    def step(self, state: VaryingStiffnessState, m: PoseMeasurement, ldd_true=None):
        """One sample: the twist's derivative, ``e``, its integral (current sample included),
        then Eq. 9's ``tau - K_I int e dt``."""
        xdd = self.filtered_acceleration(state, m.xd)
        e = self.impedance_error(m, xdd)
        integral = state.integral + e * self.T
        tau = self.eq9.output(m) - self.KI @ integral
        return VaryingStiffnessState(integral, e, self.imp.Kx.copy(), m.xd.copy(), xdd), tau

    def compiled_constants(self) -> CompiledConstants:
        """Eq. 9's (Eq. 4, ``Fd``, ``x0``, the believed model), the error's ``Em`` .. ``Ef``,
        ``K_I``, the period and the Tustin coefficients; kind ``eq9_integral``."""
        eq9 = self.eq9.compiled_constants()
        return CompiledConstants("eq9_integral", {
            **impedance_constants(self.imp, self.Fd), "x0": self.x0, "Em": self.Em, "Eb": self.Eb,
            "Ek": self.Ek, "Ef": self.Ef, "KI": self.KI, "T": float(self.T), "b0": float(self.filter_b[0]),
            "b1": float(self.filter_b[1]), "a1": float(self.filter_a[1])}, eq9.believed)

    def compiled_state(self, state: VaryingStiffnessState) -> dict[str, Any]:
        """The integral of ``e`` and the twist filter's memory."""
        out: dict[str, Any] = {"integral": np.asarray(state.integral, float), "has_prev": state.ld_prev is not None,
                               "ldd_prev": np.asarray(state.ldd_prev, float)}
        if state.ld_prev is not None:
            out["ld_prev"] = np.asarray(state.ld_prev, float)
        return out

    # --- continuous form: the nonlinear loop's equilibrium ------------------------------
    def continuous(self, s, m):
        """``(tau, s_dot)`` with ``x_dd = wc (x_dot - r)``, ``z_dot = e``, ``r_dot = x_dd``."""
        z, r = s[:6], s[6:]
        xdd = self.wc * (m.xd - r)
        return self.eq9.output(m) - self.KI @ z, np.concatenate([self.impedance_error(m, xdd), xdd])

    def equilibrium_error(self, m) -> np.ndarray | None:
        """An equilibrium has ``e = 0`` (Eq. 4 at rest in the measured pose): that fixes the pose."""
        return self.impedance_error(m, np.zeros(6))

    def rest_state(self, m, tau) -> np.ndarray:
        """The state at rest whose leg forces are ``tau``: ``K_I z = tau_9 - tau``, ``r = x_dot``."""
        return np.concatenate([np.linalg.solve(self.KI, self.eq9.output(m) - tau), m.xd])

    def sampled_state(self, s, m) -> VaryingStiffnessState:
        z, r = s[:6], s[6:]
        xdd = self.wc * (m.xd - r)
        e = self.impedance_error(m, xdd)
        return VaryingStiffnessState(np.array(z, float), e, self.imp.Kx.copy(), np.array(m.xd, float), xdd)

    # --- linear form --------------------------------------------------------------------
    def pose_difference_gain(self, x: np.ndarray) -> np.ndarray:
        """``d (x - x0) / d dtheta`` at ``x`` for left perturbations (the linear forms' pose
        signals): central differences of :func:`~stewart_pin.model.dynamics.perturb_pose`."""
        return np.column_stack([(perturb_pose(x, e) - perturb_pose(x, -e)) / (2.0 * FD_STEP)
                                for e in np.eye(6) * FD_STEP])

    def linearize(self, op: OperatingPoint, T: float | None) -> ct.StateSpace:
        """:meth:`linear_form` as a python-control system."""
        return self.linear_form(op, T).statespace()

    def linear_form(self, op: OperatingPoint, T: float | None) -> LinearForm:
        """``tau = G y - K_I z`` with Eq. 9's gain ``G`` at ``op`` and ``z`` integrating ``e``
        (affine in the twist, its derivative and the wrench; in the pose through ``x - x0``):
        continuous (states ``z``, ``r``) or, for ``T``, as :meth:`step` runs it (states
        ``z_{k-1}``, the twist and its derivative of the last sample)."""
        Sx, Sv, SF = (np.eye(30)[0:6], np.eye(30)[6:12], np.eye(30)[24:30])
        E_y = self.Eb @ Sv + self.Ek @ self.pose_difference_gain(op.m.x) @ Sx - self.Ef @ SF  # without x_dd
        T_y = self.eq9.gain(op)
        KG, Pz, zs = np.zeros((6, 6)), np.eye(6), [f"z{k}" for k in LEGS]
        if T is None:
            return error_integral_continuous_form(self.Em, self.wc, E_y, T_y, KG, -self.KI, Pz, Sv, zs,
                                                [f"r_{a}" for a in AXES])
        return error_integral_sampled_form(self.Em, (self.filter_b, self.filter_a), T, E_y, T_y, KG, -self.KI, Pz,
                                         Sv, zs, [f"vp_{a}" for a in AXES] + [f"ap_{a}" for a in AXES])
