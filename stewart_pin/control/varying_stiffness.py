r"""Eq. 13: Eq. 10 with a stiffness that varies with the impedance error (Eq. 11, 12, 14).

The law of :class:`Eq13VaryingStiffnessLaw` implements :class:`~stewart_pin.control.laws.Law` like
the paper's other two laws (:mod:`stewart_pin.control.laws`, which holds the interface, Eq. 4's
impedance model, Eq. 9 and Eq. 10); this module holds what only the varying stiffness
needs: its gains and the readings of Eq. 12 (:data:`ERROR_SPACES`), its state (the
integral of Eq. 12 and the derivative filter of Eq. 11), and its linear form. It holds an
:class:`~stewart_pin.control.laws.Eq10LinearLaw` (``eq10``) whose leg forces it evaluates with
Eq. 14's gain: Eq. 13 is Eq. 10 composed with a varying stiffness, not a kind of it.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from stewart_pin.control.laws import (
    AXES,
    LEGS,
    CompiledConstants,
    Eq10LinearLaw,
    ImpedanceModel,
    LinearForm,
    OperatingPoint,
    diag6,
    stiffness_gain,
)
from stewart_pin.control.sensing import LegMeasurement
from stewart_pin.defaults import DEFAULTS
from stewart_pin.errors import StewartPinError
from stewart_pin.model.dynamics import Linearization

if TYPE_CHECKING:
    import control as ct  # imported where used: simulating a case needs none of it

FEEDBACK_THRESHOLD = 1e-6
"""An integral of Eq. 13 whose feedback is below this fraction of the largest one does not
feed back (a deflection under a millionth of the largest)."""


ERROR_SPACES = ("leg", "task", "normalized", "projected", "smooth")
"""The readings of Eq. 12's ``E`` (:class:`Eq13VaryingStiffnessLaw`): ``"leg"``, the
paper's literal ``diag(e_1 .. e_6)``; ``"task"``, ``diag(J^T e)`` in world axes;
``"normalized"``, ``J^T e`` per axis divided by ``-Fd_i / |Fd[0:3]|``;
``"projected"``, one scalar: ``J^T e`` projected on the desired wrench, times ``I``;
``"smooth"``, ``"normalized"`` with the division regularized (continuous in ``Fd``)."""

RATIO_SPACES = ("normalized", "smooth")
"""The readings with a per-axis gain ratio, the ones ``max_gain_ratio`` bounds."""


def derivative_filter(wc: float, T: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Eq. 11's filtered derivative ``H(s) = wc s / (s + wc)`` by Tustin's rule at the
    period ``T``: ``(b, a)`` of ``ldd_k = b_0 ld_k + b_1 ld_{k-1} - a_1 ldd_{k-1}``,
    ``a_0 = 1``, kept per ``(wc, T)`` (the same few pairs in every case). Read-only arrays.

    With ``s = 2 f_s (z - 1) / (z + 1)``, ``f_s = 1 / T``:

    .. math:: H(z) = \frac{2 f_s w_c (1 - z^{-1})}{(2 f_s + w_c) + (w_c - 2 f_s) z^{-1}}

    computed as ``scipy.signal.bilinear([wc, 0], [1, wc], fs)`` computes it (the same numpy
    polynomial operations, in the same order, then its normalization), so the coefficients
    are scipy's to the bit (``tests/test_law_build.py`` compares them) without importing
    ``scipy.signal``, which costs a process 0.6-1 s (a Monte Carlo worker, a command's start).
    """
    return _tustin(float(wc).hex(), (1.0 / T).hex())


@functools.lru_cache(maxsize=64)
def _tustin(wc_hex: str, fs_hex: str) -> tuple[np.ndarray, np.ndarray]:
    wc, fs = float.fromhex(wc_hex), float.fromhex(fs_hex)
    # scipy.signal.bilinear's steps for b = [wc, 0], a = [1, wc] (N = 1)
    Polynomial = np.polynomial.Polynomial
    fac = np.sqrt(fs * 2)
    zp1 = Polynomial((+1, 1)) / fac  # (z + 1) / fac
    zm1 = Polynomial((-1, 1)) * fac  # (z - 1) * fac
    numerator = sum(b_ * zp1 ** (1 - q) * zm1 ** q for q, b_ in enumerate((0.0, wc)))
    denominator = sum(a_ * zp1 ** (1 - p) * zm1 ** p for p, a_ in enumerate((wc, 1.0)))
    num, den = numerator.coef[::-1].copy(), denominator.coef[::-1].copy()
    b, a = num / den[0], den / den[0]  # scipy.signal.normalize
    b, a = b / a[0], a / a[0]
    b.setflags(write=False)
    a.setflags(write=False)
    return b, a


@dataclass(frozen=True)
class VaryingStiffnessGains:
    """``Gp``, ``GI`` of Eq. 12 (a number, the same on every axis, or six), how Eq. 11
    gets the leg accelerations, and which reading of Eq. 12's ``E`` (:data:`ERROR_SPACES`).

    ``acceleration = "filtered"``: a filtered derivative of the measured leg rates,
    ``H(s) = wc s / (s + wc)`` with ``wc = 2 pi cutoff_hz``, discretized by Tustin's rule at
    the control rate (:func:`derivative_filter`). ``"true"``: the simulator's value of the
    leg accelerations just before the sample (the paper's likely case; not a measurement).
    The defaults are the study format's ``[varying_stiffness]``
    (:data:`stewart_pin.defaults.DEFAULTS`).
    """

    Gp: np.ndarray
    GI: np.ndarray
    acceleration: str = DEFAULTS["varying_stiffness"]["acceleration"]
    cutoff_hz: float = DEFAULTS["varying_stiffness"]["cutoff_hz"]
    error_space: str = DEFAULTS["varying_stiffness"]["error_space"]
    max_gain_ratio: float | None = DEFAULTS["varying_stiffness"]["max_gain_ratio"]
    kx_min: float | None = DEFAULTS["varying_stiffness"]["kx_min"]
    kx_max: float | None = DEFAULTS["varying_stiffness"]["kx_max"]
    smooth_eps: float = DEFAULTS["varying_stiffness"]["smooth_eps"]

    def __post_init__(self):
        object.__setattr__(self, "Gp", diag6(self.Gp, "Gp"))
        object.__setattr__(self, "GI", diag6(self.GI, "GI"))
        if self.acceleration not in ("filtered", "true"):
            raise ValueError("acceleration must be 'filtered' or 'true'")
        if self.error_space not in ERROR_SPACES:
            raise ValueError(f"error_space must be one of {', '.join(map(repr, ERROR_SPACES))}")
        if self.max_gain_ratio is not None and not self.max_gain_ratio > 0.0:
            raise StewartPinError(f"max_gain_ratio must be positive, got {self.max_gain_ratio!r}")
        if not self.smooth_eps > 0.0:
            raise StewartPinError(f"smooth_eps must be positive, got {self.smooth_eps!r}")
        low = -np.inf if self.kx_min is None else self.kx_min
        high = np.inf if self.kx_max is None else self.kx_max
        if not low < high:
            raise StewartPinError(f"kx_min must be below kx_max, got {self.kx_min!r} and {self.kx_max!r}")

    @property
    def bounded(self) -> bool:
        """Whether ``Kx_hat`` has a bound (``kx_min`` or ``kx_max``)."""
        return self.kx_min is not None or self.kx_max is not None


@dataclass(frozen=True)
class VaryingStiffnessState:
    """The state of Eq. 13 after a sample: the integral of Eq. 12, the sample's error and
    stiffness, and the derivative filter's memory (``ld_prev`` is ``None`` before the
    first sample: the filter then starts from the current rate)."""

    integral: np.ndarray
    error: np.ndarray
    stiffness: np.ndarray
    ld_prev: np.ndarray | None = None
    ldd_prev: np.ndarray = field(default_factory=lambda: np.zeros(6))


class Eq13VaryingStiffnessLaw:
    r"""Eq. 10 with a stiffness that varies with the impedance error (Eq. 11-14).

    Impedance error in leg space (Eq. 11), with ``Ml = J^-T Mx J^-1`` etc. (Eq. 8) and
    ``dtau_e = J^-T dFe`` (Eq. 6):

    .. math:: e = M_l\, d\ddot l + B_l\, d\dot l + K_l\, dl - d\tau_e

    Varying stiffness (Eq. 12), ``E = diag(e_1 .. e_6)`` indexing legs while ``Kx_hat``
    indexes world axes, literally as the paper writes it:

    .. math:: \hat K_x = K_{x0}\big(I + G_p E + G_I \textstyle\int E\, dt\big)

    The reading ``error_space = "task"`` (:data:`ERROR_SPACES`) takes the error in world
    axes, the axes ``Kx_hat`` scales: ``e_x = J^T e`` (``J`` the leg Jacobian at ``x0``), so

    .. math:: e_x = M_x J^{-1} d\ddot l + B_x J^{-1} d\dot l + K_x J^{-1} dl - dF_e,
              \qquad \hat K_x = K_{x0}\big(I + G_p\, \mathrm{diag}(e_x)
              + G_I \textstyle\int \mathrm{diag}(e_x)\, dt\big)

    the residual of Eq. 4 estimated from the leg measurements (``dx ~ J^-1 dl``). Since
    ``J`` is invertible, ``e_x = 0`` exactly where ``e = 0``: both readings have the same
    equilibria; they differ in the dynamics (which error drives which axis).

    Both make ``Kx_hat`` a per-axis product with the deflection, ``Kx_hat_i dx_i``: the
    correction Eq. 12 can apply on axis ``i`` is proportional to ``dx_i``, and the sign
    of that loop is the sign of ``Gp_i dx_i`` (hence the paper's sign change with the push
    direction). An axis with a small deflection (``Fd_i ~ 0``, or a pose error from the
    controller's wrong anchors) needs a huge or negative ``Kx_hat_i`` to cancel its error,
    and a ``Fd`` whose components differ in sign cannot be served by one sign of ``Gp``.
    The reading ``error_space = "normalized"`` makes every axis's loop the same: the
    task error divided per axis by the desired wrench there, signed,

    .. math:: e_{n,i} = -\frac{\lVert F_{d,0:3}\rVert}{F_{d,i}}\, e_{x,i}
              \quad (F_{d,i} \ne 0), \qquad e_{n,i} = 0 \quad (F_{d,i} = 0)

    so that with ``Gp = gp_times_fd / |Fd|`` the gain on axis ``i`` is ``-gp_times_fd /
    Fd_i`` and its loop gain ``Gp_i Kx0_i dx_i ~ gp_times_fd Kx0 / (Kx0 + Ke)`` is the
    same on every axis and in every push direction (the paper's "Gp inversely
    proportional to Fd", axis by axis; positive gains compensate). An axis with
    ``Fd_i = 0`` has no deflection to scale: it keeps ``Kx0`` (no error, no integral).
    For ``Fd = [0, 0, -F_z, 0, 0, 0]`` it is ``"task"`` on z alone.

    The reading ``error_space = "projected"`` removes both too: one scalar error, the task
    error projected on the desired wrench, scales all of ``Kx0``,

    .. math:: s = -\frac{F_d^T e_x}{\lVert F_{d,0:3} \rVert}, \qquad
              \hat K_x = K_{x0}\big(1 + G_p s + G_I \textstyle\int s\, dt\big)

    The reading ``error_space = "smooth"`` is ``"normalized"`` with the division by
    ``Fd_i`` regularized (a Tikhonov inverse), continuous in ``Fd``:

    .. math:: e_{s,i} = -\frac{\lVert F_{d,0:3}\rVert\, F_{d,i}}
              {F_{d,i}^2 + \varepsilon^2 \lVert F_{d,0:3}\rVert^2}\, e_{x,i},
              \qquad \Big|\frac{e_{s,i}}{e_{x,i}}\Big| \le \frac{1}{2 \varepsilon}

    (``eps = smooth_eps``): ``"normalized"``'s ``-|Fd| / Fd_i`` where ``|Fd_i| >> eps |Fd|``,
    at most ``1 / (2 eps)`` (at ``|Fd_i| = eps |Fd|``), and going to 0 with ``Fd_i``: an
    axis with a small desired component is weighted down instead of up, and ``Fd_i = 0``
    is ``"normalized"``'s ``0`` as its limit, not as an exception.

    Bounds (all off by default, :data:`stewart_pin.defaults.DEFAULTS`). ``max_gain_ratio``
    (``"normalized"``, ``"smooth"``) caps the per-axis factor: ``|e_i / e_{x,i}| <= rho``,
    the sign kept. ``kx_min``, ``kx_max`` (every reading) keep the stiffness within
    ``[kx_min, kx_max] Kx0`` per axis (a clip of Eq. 12's value), with anti-windup by
    conditional integration: at sample ``k``, with ``z' = z_{k-1} + T e_k`` and ``K'`` Eq.
    12's value with ``z'``, the integral coordinate ``j`` is held, ``z_k,j = z_{k-1},j``,
    where an axis it feeds is beyond its bound and the step pushes further out
    (``K'_i > kx_max Kx0_i`` and ``Kx0_i GI_i (U e_k)_i > 0``, or the same below
    ``kx_min``); else ``z_k = z'``. The continuous form holds ``z_dot_j = 0`` on the same
    condition. Where no bound is reached the law is the unbounded one, bit for bit. Its
    linear form is the unbounded law's where the bounds are inactive at the operating point;
    an axis at its bound has a constant stiffness there (its rows of ``dKx_hat`` zero), so
    an integral feeding only such axes does not feed back.

    (``Gp``, ``GI`` per axis still allowed). The correction ``(Kx_hat - Kx0) dx`` then acts
    along ``Kx0 dx ~ -Kx0 (Kx0 + Ke)^-1 Fd``, the direction of the push, whose size is set
    by ``|Fd|`` and not by the smallest axis; the minus sign makes positive gains the
    compensating ones in every push direction (for ``Fd = [0, 0, -F_z, 0, 0, 0]``, ``s =
    e_{x,z}``). Its equilibrium has ``s = 0`` only (one integral): the other components of
    the error are left to Eq. 10's own feedback. The error coordinates are ``r = 6``
    (``leg``, ``task``) or ``r = 1`` (``projected``); ``e`` below is the chosen reading's
    error (``state.error`` and the integral are ``r``-vectors), ``E = diag(U e)`` with
    ``U = I`` or ``U = 1`` (six ones).

    The law (Eq. 13) is Eq. 10 with ``Kp`` replaced by Eq. 14's
    ``Kp_hat = Dbar^-1 (Gbar - Mbar Mx^-1 Kx_hat) J^-1``. The integral is a rectangle
    rule at the control period ``T``; the error of the current sample enters both terms.

    Continuous form (for equilibria): ``ldd = wc (ld - r)``, ``r_dot = wc (ld - r)``,
    ``z_dot = e`` on the axes with an integral gain. Linear form about an equilibrium
    ``(dl*, Kx_hat*)``: Eq. 10 with ``Kp_hat*`` plus ``-Kf diag(J^-1 dl*) dKx_hat`` with
    ``dKx_hat = Kx0 (Gp de + GI dz)``: the term that linearizing about ``x0`` with zero error
    would miss. An integral whose feedback vanishes at the equilibrium (an axis without
    deflection, :data:`FEEDBACK_THRESHOLD`) is a pole at 0 (z = 1) that no other state sees;
    it is held at its value and left out of the linear form.
    """

    needs_pose = False
    equation = "Eq. 13"

    def __init__(self, lin: Linearization, impedance: ImpedanceModel, Fd, l0,
                 gains: VaryingStiffnessGains, T: float):
        self.eq10 = Eq10LinearLaw(lin, impedance, Fd, l0)  # evaluated with Eq. 14's Kp_hat
        self.lin, self.imp, self.gains = lin, impedance, self.eq10.gains
        self.Fd, self.l0 = self.eq10.Fd, self.eq10.l0
        self.vs = gains
        self.T = T
        JinvT = self.gains.J_inv.T
        Jinv = self.gains.J_inv
        self.Ml = JinvT @ np.diag(impedance.Mx) @ Jinv  # Eq. 8a
        self.Bl = JinvT @ np.diag(impedance.Bx) @ Jinv  # Eq. 8b
        self.Kl = JinvT @ np.diag(impedance.Kx) @ Jinv  # Eq. 8c
        self.JinvT = JinvT
        self.U = None  # E = diag(U e); None: U = I
        if gains.error_space == "leg":  # e of Eq. 11: e = Em ldd + Eb ld + Ek dl - Ef dFe
            self.Em, self.Eb, self.Ek, self.Ef = self.Ml, self.Bl, self.Kl, JinvT
        else:  # e_x = J^T e: Mx J^-1, Bx J^-1, Kx J^-1, I
            self.Em, self.Eb, self.Ek = (np.diag(v) @ Jinv for v in
                                         (impedance.Mx, impedance.Bx, impedance.Kx))
            self.Ef = np.eye(6)
        if gains.error_space == "projected":  # s = w^T e_x, w = -Fd / |Fd[0:3]|
            force = float(np.linalg.norm(self.Fd[:3]))
            if force == 0.0:
                raise StewartPinError("error_space 'projected' needs a non-zero desired force |Fd[0:3]|")
            w = -self.Fd[None, :] / force
            self.Em, self.Eb, self.Ek, self.Ef = (w @ E for E in (self.Em, self.Eb, self.Ek, self.Ef))
            self.U = np.ones((6, 1))
        self.active = np.ones(6, bool)  # error coordinates that can be non-zero
        if gains.error_space in RATIO_SPACES:  # e_n = diag(n) e_x
            self.active = self.Fd != 0.0
            n = self.axis_factors()
            self.Em, self.Eb, self.Ek, self.Ef = (n[:, None] * E for E in (self.Em, self.Eb, self.Ek, self.Ef))
        Kx0 = impedance.Kx
        self.Kx_low = np.full(6, -np.inf) if gains.kx_min is None else Kx0 * gains.kx_min
        self.Kx_high = np.full(6, np.inf) if gains.kx_max is None else Kx0 * gains.kx_max
        self.r = self.Em.shape[0]
        self.wc = 2.0 * np.pi * gains.cutoff_hz
        self.filter_b, self.filter_a = derivative_filter(self.wc, T)

    def axis_factors(self) -> np.ndarray:
        r"""The per-axis factor ``n`` of ``e = diag(n) J^T e`` (``"normalized"``, ``"smooth"``).

        ``"normalized"``: :math:`n_i = -\lVert F_{d,0:3}\rVert / F_{d,i}` (0 where
        ``Fd_i = 0``); ``"smooth"``: :math:`n_i = -\lVert F_{d,0:3}\rVert F_{d,i} /
        (F_{d,i}^2 + \varepsilon^2 \lVert F_{d,0:3}\rVert^2)`; then, with ``max_gain_ratio``
        :math:`\rho`, :math:`|n_i|` capped at :math:`\rho`, its sign kept (the class's
        docstring)."""
        force = float(np.linalg.norm(self.Fd[:3]))
        active = self.Fd != 0.0
        if self.vs.error_space == "smooth":
            if force == 0.0:
                raise StewartPinError("error_space 'smooth' needs a non-zero desired force |Fd[0:3]|")
            n = -force * self.Fd / (self.Fd ** 2 + (self.vs.smooth_eps * force) ** 2)
        else:
            n = np.where(active, -force / np.where(active, self.Fd, 1.0), 0.0)
        rho = self.vs.max_gain_ratio
        if rho is not None:
            n = np.where(np.abs(n) > rho, np.sign(n) * rho, n)
        return n

    @property
    def needs_true_acceleration(self) -> bool:
        return self.vs.acceleration == "true"

    @property
    def integrated_axes(self) -> np.ndarray:
        """The error coordinates with an integral gain (``GI != 0``; ``projected``: the one
        scalar if any ``GI_i != 0``): the integrals of the continuous form."""
        if self.U is not None:
            return np.arange(1) if np.any(self.vs.GI != 0.0) else np.arange(0)
        return np.flatnonzero((self.vs.GI != 0.0) & self.active)

    def integral_names(self, iz) -> list[str]:
        """Names of the integral states ``iz``: ``z_x`` .. ``z_rz``, or ``z_s``."""
        return [f"z_{AXES[i]}" if self.U is None else "z_s" for i in iz]

    @property
    def continuous_state_names(self) -> tuple[str, ...]:
        return tuple(self.integral_names(self.integrated_axes) + [f"r{k}" for k in LEGS])

    def with_gains(self, Gp, GI) -> "Eq13VaryingStiffnessLaw":
        """The same law with other gains ``Gp``, ``GI`` (the constant matrices are shared)."""
        other = copy.copy(self)
        other.vs = dataclasses.replace(self.vs, Gp=Gp, GI=GI)
        return other

    def initial_state(self) -> VaryingStiffnessState:
        return VaryingStiffnessState(np.zeros(self.r), np.zeros(self.r), self.imp.Kx.copy())

    def stiffness(self, state: VaryingStiffnessState) -> np.ndarray:
        """Eq. 12's ``Kx_hat`` of the last sample."""
        return state.stiffness

    def compiled_constants(self) -> CompiledConstants:
        """Eq. 10's constants (``P`` and ``J^-1`` among them, for Eq. 14), the matrices of the
        reading's error ``e = Em ldd + Eb ld + Ek dl - Ef dFe`` (``"projected"``: its one row
        first, the others zero, and ``scalar_error``), Eq. 12's ``Gp``, ``GI``, the period
        ``T``, the Tustin coefficients of the filtered derivative, the acceleration mode, and the
        bounds of ``Kx_hat`` (``Kx_low``, ``Kx_high``, absolute, infinite where off; ``bounded``)."""
        eq10 = self.eq10.compiled_constants()
        return CompiledConstants("eq13", {
            **eq10.values, "Em": _six_rows(self.Em), "Eb": _six_rows(self.Eb), "Ek": _six_rows(self.Ek),
            "Ef": _six_rows(self.Ef), "scalar_error": self.U is not None,
            "Gp": diag6(self.vs.Gp, "Gp"), "GI": diag6(self.vs.GI, "GI"), "T": float(self.T),
            "b0": float(self.filter_b[0]), "b1": float(self.filter_b[1]), "a1": float(self.filter_a[1]),
            "true_acceleration": bool(self.needs_true_acceleration),
            "bounded": bool(self.vs.bounded), "Kx_low": self.Kx_low, "Kx_high": self.Kx_high})

    def compiled_state(self, state: VaryingStiffnessState) -> dict[str, Any]:
        """The integral (padded to six) and the derivative filter's memory."""
        out: dict[str, Any] = {
            "integral": np.pad(np.asarray(state.integral, float), (0, 6 - len(state.integral))),
            "has_prev": state.ld_prev is not None, "ldd_prev": np.asarray(state.ldd_prev, float)}
        if state.ld_prev is not None:
            out["ld_prev"] = np.asarray(state.ld_prev, float)
        return out

    def filtered_acceleration(self, state: VaryingStiffnessState, ld: np.ndarray) -> np.ndarray:
        """Filtered derivative of the measured leg rates (one Tustin step)."""
        prev = ld if state.ld_prev is None else state.ld_prev
        b, a = self.filter_b, self.filter_a
        return b[0] * ld + b[1] * prev - a[1] * state.ldd_prev

    def impedance_error(self, m: LegMeasurement, ldd: np.ndarray) -> np.ndarray:
        """Eq. 11: ``e = Ml dl_dd + Bl dl_d + Kl dl - J^-T dFe`` (leg space, N), or, for
        ``error_space = "task"``, ``e_x = J^T e`` (world axes, N and N m)."""
        return (self.Em @ ldd + self.Eb @ m.ld + self.Ek @ (m.l - self.l0)
                - self.Ef @ (m.Fe - self.Fd))

    def varying_stiffness(self, e: np.ndarray, integral: np.ndarray) -> np.ndarray:
        """Eq. 12: ``Kx_hat = Kx0 (1 + Gp U e + GI U int e)`` (``leg``: leg errors scaling
        world axes), clipped to ``[kx_min, kx_max] Kx0`` where those bounds are set."""
        Kx_hat = self.unbounded_stiffness(e, integral)
        if self.vs.bounded:
            Kx_hat = np.clip(Kx_hat, self.Kx_low, self.Kx_high)
        return Kx_hat

    def unbounded_stiffness(self, e: np.ndarray, integral: np.ndarray) -> np.ndarray:
        """Eq. 12 before the bounds ``kx_min``, ``kx_max``."""
        if self.U is not None:
            e, integral = self.U @ e, self.U @ integral
        return self.imp.Kx * (1.0 + self.vs.Gp * e + self.vs.GI * integral)

    def held_integrals(self, e: np.ndarray, integral: np.ndarray) -> np.ndarray:
        """Anti-windup (conditional integration): the integral coordinates to hold, those
        feeding an axis whose Eq. 12 value with ``integral`` is beyond its bound while the
        error ``e`` drives it further out (the class's docstring); none without bounds."""
        if not self.vs.bounded:
            return np.zeros(self.r, bool)
        K = self.unbounded_stiffness(e, integral)
        push = self.imp.Kx * self.vs.GI * (e if self.U is None else self.U @ e)
        out = ((K > self.Kx_high) & (push > 0.0)) | ((K < self.Kx_low) & (push < 0.0))
        return out if self.U is None else np.array([bool(out.any())])

    def output(self, m: LegMeasurement, ldd: np.ndarray | None = None,
               integral: np.ndarray | None = None, e=None):
        """The law as a function: ``(tau, e, Kx_hat)`` for leg accelerations ``ldd`` and the
        integral of the impedance error ``integral`` (Eq. 11, 12, 13, 14). ``e``, if given,
        is Eq. 11's error for ``(m, ldd)`` already computed."""
        ldd = np.zeros(6) if ldd is None else ldd
        integral = np.zeros(self.r) if integral is None else integral
        e = self.impedance_error(m, ldd) if e is None else e
        Kx_hat = self.varying_stiffness(e, integral)
        g = self.gains
        return self.eq10.leg_forces(m, stiffness_gain(g.P, g.Kf, g.J_inv, Kx_hat)), e, Kx_hat

    def step(self, state: VaryingStiffnessState, m: LegMeasurement, ldd_true=None):
        """One sample of Eq. 13: filter (or the simulator's ``ldd_true``), Eq. 11, the
        integral (rectangle rule, current sample included), Eq. 12, Eq. 14, Eq. 10."""
        ldd_filtered = self.filtered_acceleration(state, m.ld)
        if self.vs.acceleration == "true":
            if ldd_true is None:
                raise ValueError("Eq. 13 with acceleration = 'true' needs the simulator's value")
            ldd = np.asarray(ldd_true, float)
        else:
            ldd = ldd_filtered
        e = self.impedance_error(m, ldd)
        integral = state.integral + e * self.T
        if self.vs.bounded:
            integral = np.where(self.held_integrals(e, integral), state.integral, integral)
        tau, e, Kx_hat = self.output(m, ldd, integral, e)
        return VaryingStiffnessState(integral, e, Kx_hat, m.ld.copy(), ldd_filtered), tau

    # --- continuous form: the nonlinear loop's equilibrium ------------------------------
    def _split(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        iz = self.integrated_axes
        z = np.zeros(self.r)
        z[iz] = s[:len(iz)]
        return z, s[len(iz):]

    def continuous(self, s, m):
        """``(tau, s_dot)`` with ``ldd = wc (ld - r)``, ``z_dot = e``, ``r_dot = ldd``."""
        z, r = self._split(s)
        ldd = self.wc * (m.ld - r)
        tau, e, _ = self.output(m, ldd, z)
        z_dot = np.where(self.held_integrals(e, z), 0.0, e)
        return tau, np.concatenate([z_dot[self.integrated_axes], ldd])

    def equilibrium_error(self, m) -> np.ndarray | None:
        """With an integral on every axis, an equilibrium has ``e = 0`` (Eq. 11 at rest):
        that fixes the pose whatever the gains."""
        if self.r < 6 or len(self.integrated_axes) < 6:
            return None
        return self.impedance_error(m, np.zeros(6))

    def rest_state(self, m, tau) -> np.ndarray:
        """The continuous state at rest whose leg forces are ``tau``: ``tau`` is affine in
        the integral; least squares with the same value on every axis first, then the least
        change per axis, cutting axes without deflection (``rcond``); ``r = ld``."""
        zero = np.zeros(6)
        base = self.output(m, zero, np.zeros(self.r))[0]
        A = np.column_stack([self.output(m, zero, unit)[0] - base for unit in np.eye(self.r)])
        common = np.linalg.lstsq(A @ np.ones((self.r, 1)), tau - base, rcond=None)[0][0]
        z = np.full(self.r, common)
        z = z + np.linalg.lstsq(A, tau - base - A @ z, rcond=1e-8)[0]
        return np.concatenate([z[self.integrated_axes], m.ld])

    def sampled_state(self, s, m) -> VaryingStiffnessState:
        z, r = self._split(s)
        ldd = self.wc * (m.ld - r)
        _, e, Kx_hat = self.output(m, ldd, z)
        return VaryingStiffnessState(z, e, Kx_hat, np.array(m.ld, float), ldd)

    # --- linear form --------------------------------------------------------------------
    def feedback_integrals(self, KI: np.ndarray) -> np.ndarray:
        """Axes whose integral feeds back at the operating point (``KI = d tau / d z``)."""
        iz = self.integrated_axes
        norms = np.linalg.norm(KI[:, iz], axis=0)
        scale = norms.max() if len(norms) else 0.0
        return iz[norms > FEEDBACK_THRESHOLD * scale] if scale > 0 else iz[:0]

    def linearize(self, op: OperatingPoint, T: float | None) -> ct.StateSpace:
        """:meth:`linear_form` as a python-control system."""
        return self.linear_form(op, T).statespace()

    def linear_form(self, op: OperatingPoint, T: float | None) -> LinearForm:
        """Eq. 13 about ``op`` (its stiffness ``Kx_hat*`` and deflection ``dl*``):
        continuous (states ``z``, ``r``) or, for ``T``, as :meth:`step` runs it (states
        ``z_{k-1}``, ``ld_{k-1}``, ``ldd_{k-1}``)."""
        g = self.gains
        Kp_hat = stiffness_gain(g.P, g.Kf, g.J_inv, op.state.stiffness)
        TK = -g.Kf @ np.diag(g.J_inv @ (op.m.l - self.l0))  # d tau / d Kx_hat
        # an axis at its bound has a constant stiffness: no dKx_hat there
        free = ~((op.state.stiffness <= self.Kx_low) | (op.state.stiffness >= self.Kx_high))
        Kx0 = self.imp.Kx * free
        KG, KI = TK @ np.diag(Kx0 * self.vs.Gp), TK @ np.diag(Kx0 * self.vs.GI)
        if self.U is not None:
            KG, KI = KG @ self.U, KI @ self.U
        iz = self.feedback_integrals(KI)
        KI = KI[:, iz]
        Sl, Sld, SF = (np.eye(30)[12:18], np.eye(30)[18:24], np.eye(30)[24:30])
        E_y = self.Eb @ Sld + self.Ek @ Sl - self.Ef @ SF  # de/dy without the ldd term
        T_y = self.eq10.static_gain(Kp_hat)  # dtau/dy at fixed Kx_hat
        Pz = np.eye(self.r)[iz]
        zs = self.integral_names(iz)
        if T is None:
            return self._continuous_form(E_y, T_y, KG, KI, Pz, Sld, zs)
        return self._sampled_form(T, E_y, T_y, KG, KI, Pz, Sld, zs)

    def _continuous_form(self, E_y, T_y, KG, KI, Pz, Sld, zs) -> LinearForm:
        return error_integral_continuous_form(self.Em, self.wc, E_y, T_y, KG, KI, Pz, Sld, zs,
                                            [f"r{k}" for k in LEGS])

    def _sampled_form(self, T, E_y, T_y, KG, KI, Pz, Sld, zs) -> LinearForm:
        return error_integral_sampled_form(self.Em, (self.filter_b, self.filter_a), T, E_y, T_y, KG, KI, Pz,
                                         Sld, zs, [f"ldp{k}" for k in LEGS] + [f"lddp{k}" for k in LEGS])


def error_integral_continuous_form(Em, wc, E_y, T_y, KG, KI, Pz, Sld, zs, filter_names) -> LinearForm:
    r"""The continuous linear form of a law ``tau = T_y y + KG e + KI z`` with ``z_dot = Pz e``
    and the error ``e = E_y y + Em a``, ``a = wc (S y - r)`` the filtered derivative of the
    measured rates ``S y`` (``Sld``: leg rates, or the twist), ``r_dot = a``; states ``zs``
    then ``filter_names`` (the six ``r``)."""
    nz = len(zs)
    E_r = -wc * Em
    E_y = E_y + wc * Em @ Sld
    A = np.block([[np.zeros((nz, nz)), Pz @ E_r], [np.zeros((6, nz)), -wc * np.eye(6)]])
    B = np.vstack([Pz @ E_y, wc * Sld])
    return LinearForm(A, B, np.hstack([KI, KG @ E_r]), T_y + KG @ E_y, tuple(zs) + tuple(filter_names))


def error_integral_sampled_form(Em, filter_ba, T, E_y, T_y, KG, KI, Pz, Sld, zs, filter_names) -> LinearForm:
    r""":func:`error_integral_continuous_form` as sampled at ``T``: the rates' Tustin derivative
    ``a_k = b0 (S y)_k + b1 (S y)_{k-1} - a1 a_{k-1}`` (``filter_ba = (b, a)``), the rectangle
    rule ``z_k = z_{k-1} + T Pz e_k`` (the current sample included); states ``zs``, then
    ``filter_names`` (the previous rates and derivative, six each)."""
    nz = len(zs)
    b, a = filter_ba
    b0, b1, a1 = b[0], b[1], a[1]
    # ldd_k = b0 ld_k + b1 ld_{k-1} - a1 ldd_{k-1}
    L_y, L_p, L_q = b0 * Sld, b1 * np.eye(6), -a1 * np.eye(6)
    e_y, e_p, e_q = E_y + Em @ L_y, Em @ L_p, Em @ L_q
    # z_k = z_{k-1} + T e_k (integrated axes); tau_k = T_y y + KG e_k + KI z_k
    A = np.block([[np.eye(nz), T * Pz @ e_p, T * Pz @ e_q],
                  [np.zeros((6, nz)), np.zeros((6, 6)), np.zeros((6, 6))],
                  [np.zeros((6, nz)), L_p, L_q]])
    B = np.vstack([T * Pz @ e_y, Sld, L_y])
    C = np.hstack([KI, KG @ e_p + T * KI @ Pz @ e_p, KG @ e_q + T * KI @ Pz @ e_q])
    D = T_y + KG @ e_y + T * KI @ Pz @ e_y
    return LinearForm(A, B, C, D, tuple(zs) + tuple(filter_names), T)


def _six_rows(E: np.ndarray) -> np.ndarray:
    """An ``r x 6`` matrix (``r <= 6``) as 6 x 6, the rows below ``r`` zero."""
    out = np.zeros((6, 6))
    out[:E.shape[0]] = E
    return out
