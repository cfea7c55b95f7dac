r"""The law interface and the paper's impedance laws Eq. 9 and Eq. 10.

(Eq. 13: :mod:`stewart_pin.control.varying_stiffness`.)

Every law is built once from the parameter set the controller believes in (its own
:class:`~stewart_pin.model.dynamics.TaskSpaceDynamics` or
:class:`~stewart_pin.model.dynamics.Linearization`, never the plant's) and then used only
through the interface :class:`Law`:

* its state is a value (``initial_state()``; a frozen dataclass, never changed in place);
* ``step(state, m) -> (state, tau)`` is the law as the simulator samples it: a pure
  function of the state and one measurement, returning the six leg forces ``tau`` (N,
  positive extends the leg) and the next state;
* ``linear_form(op, T)`` is its own linear form about an :class:`OperatingPoint`, the
  matrices of a state-space system (:class:`LinearForm`) from the 30 measured signals
  :data:`MEASUREMENT_SIGNALS` to ``tau`` (continuous for ``T = None``, else sampled at
  ``T`` exactly as ``step`` runs); ``linearize(op, T)`` the same as a python-control
  ``StateSpace`` with its signals named (:meth:`LinearForm.statespace`);
* ``compiled_constants()`` and ``compiled_state(state)`` are the law as its compiled twin
  (``cpp/laws.cpp``) takes it (:class:`CompiledConstants`);
* ``continuous(s, m)`` is its continuous-time form (the state ``s`` a vector named
  ``continuous_state_names``), which the stability analysis uses to find the closed
  loop's equilibrium, with ``rest_state`` (a first guess of ``s`` at rest) and
  ``sampled_state`` (the sampled state equal to ``s``).

A new law is one new class with these members and one entry of
:mod:`stewart_pin.control.registry` (whose docstring has the recipe); the simulation
(:mod:`stewart_pin.simulation.case`) and the stability analysis (:mod:`stewart_pin.analysis.stability`)
use nothing else.

The desired impedance (Eq. 4) is ``Mx dx_dd + Bx dx_d + Kx dx = dFe`` with ``dx = x - x0``
and ``dFe = Fe - Fd``; ``Fe`` is the environment's wrench on the tip, ``Fd`` the desired
one (:class:`ImpedanceModel` holds Eq. 4 in its four uses: the residual, the steady
pose, the steady force, the response along z). In steady state ``Kx dx = Fe - Fd``; with the paper's spring
environment ``Fe = -Ke dx``, so ``dx = -(Kx + Ke)^-1 Fd`` and the contact force settles at
``Ke (Kx + Ke)^-1 Fd``, not at ``Fd``.

Eq. 9 needs the tip pose and twist; the two linear laws receive only
:class:`~stewart_pin.control.sensing.LegMeasurement` (leg lengths, leg rates, wrench).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Protocol

import numpy as np
import pandas as pd

from stewart_pin import columns
from stewart_pin.columns import AXES
from stewart_pin.control.sensing import LegMeasurement, PoseMeasurement
from stewart_pin.defaults import DEFAULTS
from stewart_pin.errors import StewartPinError
from stewart_pin.model.dynamics import Linearization, TaskSpaceDynamics, perturb_pose

if TYPE_CHECKING:
    import control as ct  # imported where used: simulating a case needs none of it

    from stewart_pin.model.loading import StewartModel

LEGS = tuple(range(1, 7))
MEASUREMENT_SIGNALS = ([f"x_{a}" for a in AXES] + [f"v_{a}" for a in AXES]
                       + [f"l{k}" for k in LEGS] + [f"ld{k}" for k in LEGS] + [f"Fe_{a}" for a in AXES])
"""Inputs of every law's linear form: pose, twist, leg lengths, leg rates, contact wrench."""
TAU_SIGNALS = [f"tau{k}" for k in LEGS]
"""Outputs of every law's linear form: the six leg forces."""
FD_STEP = 1e-6
"""Central-difference step of the linear form of Eq. 9 (m, rad, m/s; 1e3 times it in N)."""
_IMPEDANCE = DEFAULTS["impedance"]


def diag6(value, name: str = "value") -> np.ndarray:
    """A 6-vector from a scalar (same on every axis) or six values."""
    arr = np.asarray(value, float)
    if arr.shape not in ((), (6,)):
        raise ValueError(f"{name} must be a number or 6 numbers")
    return np.broadcast_to(arr, (6,)).copy()


def _z(value) -> float:
    """The z entry of a 6-vector, or the value itself for a scalar."""
    arr = np.atleast_1d(np.asarray(value, float)).ravel()
    if arr.size not in (1, 6):
        raise ValueError("expected a number or 6 numbers")
    return float(arr[2] if arr.size == 6 else arr[0])


@dataclass(frozen=True)
class ImpedanceModel:
    """The desired impedance of Eq. 4 with diagonal ``Mx``, ``Bx``, ``Kx`` (world axes)."""

    Mx: np.ndarray
    Bx: np.ndarray
    Kx: np.ndarray

    @classmethod
    def make(cls, Mx=_IMPEDANCE["Mx"], Bx=_IMPEDANCE["Bx"], Kx=_IMPEDANCE["Kx"]) -> "ImpedanceModel":
        """The study format's defaults (:data:`stewart_pin.defaults.DEFAULTS`), the paper's
        values: ``Mx = 50``, ``Bx = 1000``, ``Kx = 5000`` per axis."""
        return cls(diag6(Mx, "Mx"), diag6(Bx, "Bx"), diag6(Kx, "Kx"))

    def residual(self, dx, dxd, dxdd, dFe) -> np.ndarray:
        """Eq. 4's residual ``Mx dx_dd + Bx dx_d + Kx dx - dFe``: zero when it is followed."""
        return self.Mx * dxdd + self.Bx * dxd + self.Kx * dx - dFe

    def steady_pose(self, x0, Fd, Ke, xe) -> np.ndarray:
        """The pose at rest where Eq. 4 holds against a spring ``Fe = -Ke (x - xe)``:
        ``Kx (x - x0) = -Ke (x - xe) - Fd``, solved per axis (``Ke`` diagonal, 6 values)."""
        Ke = diag6(Ke, "Ke")
        return (self.Kx * np.asarray(x0, float) + Ke * np.asarray(xe, float) - diag6(Fd, "Fd")) / (self.Kx + Ke)

    def steady_force(self, Ke, Fd) -> np.ndarray:
        r"""The contact wrench at rest where Eq. 4 holds against a spring of stiffness ``Ke``
        whose rest pose is the impedance's ``x0``, per axis (``Kx``, ``Ke`` diagonal).

        At rest Eq. 4 is ``Kx dx = Fe - Fd`` and the spring gives ``Fe = -Ke dx``, so
        ``dx = -(Kx + Ke)^-1 Fd`` and

        .. math:: F_e = K_e (K_x + K_e)^{-1} F_d,

        not ``Fd``: the spring and the impedance share the desired wrench (Fig. 4's steady
        force). ``Ke``, ``Fd``: a number (every axis) or 6 values; returns 6 values.
        """
        Ke = diag6(Ke, "Ke")
        return Ke / (self.Kx + Ke) * diag6(Fd, "Fd")

    def response_z(self, Ke, Be, Fd, t) -> pd.DataFrame:
        r"""Eq. 4 along z against a spring-damper ``(Ke, Be)`` from rest (Fig. 4's prediction).

        With ``dz = z - z0`` and ``Fe_z = -Ke dz - Be dz'``:

        .. math:: M_x \ddot{dz} + (B_x + B_e)\dot{dz} + (K_x + K_e) dz = -F_{d,z}

        from rest at ``dz = 0`` at ``t = 0`` (the force step is applied at ``t = 0``),
        solved with python-control (``forced_response``, constant input ``-Fd_z``). It
        settles at ``dz = -Fd_z / (Kx + Ke)``, ``Fe_z = Ke / (Kx + Ke) Fd_z``
        (:meth:`steady_force`). ``Ke``,
        ``Be``, ``Fd``: z values or 6-vectors; ``t``: increasing sample times ``>= 0``
        (equal steps are fastest; unequal ones are taken one interval at a time).
        Returns a DataFrame with columns ``t_s``, ``dz_m``, ``Fe_z_N``.
        """
        t = np.asarray(t, float).ravel()
        if t.size == 0:
            return pd.DataFrame({columns.TIME: t, columns.DZ: t, columns.FORCE_Z: t})
        if t[0] < 0.0 or np.any(np.diff(t) <= 0.0):
            raise ValueError("t must be increasing and non-negative")
        import control as ct

        Mx, Bx, Kx, ke, be = _z(self.Mx), _z(self.Bx), _z(self.Kx), _z(Ke), _z(Be)
        C = np.array([[1.0, 0.0], [-ke, -be]])
        sys = ct.ss([[0.0, 1.0], [-(Kx + ke) / Mx, -(Bx + be) / Mx]], [[0.0], [1.0 / Mx]], C,
                    [[0.0], [0.0]])
        u = -_z(Fd)

        def segment(T, s0):
            r = ct.forced_response(sys, T=T, U=np.full(len(T), u), X0=s0, return_x=True)
            return np.asarray(r.outputs).reshape(2, -1), np.asarray(r.states).reshape(2, -1)

        s0 = np.zeros(2)
        if t[0] > 0.0:  # the state at t[0], from rest at t = 0
            s0 = segment([0.0, t[0]], s0)[1][:, -1]
        if t.size == 1:
            y = (C @ s0)[:, None]
        elif np.allclose(np.diff(t), (t[-1] - t[0]) / (t.size - 1)):
            y = segment(t, s0)[0]
        else:  # forced_response needs equal steps: one interval at a time
            y = np.empty((2, t.size))
            y[:, 0] = C @ s0
            for i in range(1, t.size):
                yi, si = segment([t[i - 1], t[i]], s0)
                y[:, i], s0 = yi[:, -1], si[:, -1]
        return pd.DataFrame({columns.TIME: t, columns.DZ: y[0], columns.FORCE_Z: y[1]})


Measurement = LegMeasurement | PoseMeasurement


@dataclass(frozen=True)
class CompiledConstants:
    """A law as its compiled twin takes it (``cpp/laws.hpp``): ``kind``, the name of its
    ``_kernel.LawKind``; ``values``, its constants by the names of ``_kernel.LawConstants``'
    fields (arrays, numbers, flags); ``believed``, the controller's own model for a law that
    evaluates its dynamics (Eq. 9), else ``None`` (the linear laws' model is in their gains);
    ``step``, unused by the built-in laws (a law of kind ``"python"`` gives its step by its
    ``compiled_step(state)``, :mod:`stewart_pin.simulation.kernel`)."""

    kind: str
    values: dict[str, Any]
    believed: StewartModel | None = None
    step: Callable | None = None


def impedance_constants(imp: ImpedanceModel, Fd: np.ndarray) -> dict[str, Any]:
    """Eq. 4's diagonals and the desired wrench, as every compiled law takes them."""
    return {"Mx": imp.Mx, "Bx": imp.Bx, "Kx": imp.Kx, "Fd": Fd}


@dataclass(frozen=True)
class LinearForm:
    """A law's linear form: ``xc' = A xc + B y`` (or ``xc_k = A xc_{k-1} + B y_k`` sampled
    at ``dt``), ``tau = C xc + D y``, ``y`` the 30 :data:`MEASUREMENT_SIGNALS`, ``tau`` the
    six :data:`TAU_SIGNALS`; ``states`` names ``xc``; ``dt`` is ``None`` for a continuous
    form. Plain arrays: the Monte Carlo fast verdict reads them without python-control."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...] = ()
    dt: float | None = None

    @classmethod
    def static(cls, D: np.ndarray, dt: float | None) -> "LinearForm":
        """A static gain ``tau = D y`` (no state)."""
        return cls(np.zeros((0, 0)), np.zeros((0, D.shape[1])), np.zeros((D.shape[0], 0)), D, (), dt)

    def statespace(self) -> ct.StateSpace:
        """As a python-control system named ``controller``, its signals named."""
        import control as ct

        if not self.states:
            return ct.ss([], [], [], self.D, inputs=MEASUREMENT_SIGNALS, outputs=TAU_SIGNALS,
                         dt=0 if self.dt is None else self.dt, name="controller")
        return ct.ss(self.A, self.B, self.C, self.D, inputs=MEASUREMENT_SIGNALS, outputs=TAU_SIGNALS,
                     states=list(self.states), dt=0 if self.dt is None else self.dt, name="controller")


@dataclass(frozen=True)
class OperatingPoint:
    """Where a law is linearized: the closed loop at rest at one of its equilibria.

    ``m`` holds the true signals there (pose ``x``, zero twist, leg lengths ``l``, zero leg
    rates, contact wrench ``Fe``), ``state`` the law's sampled state there.
    """

    m: PoseMeasurement
    state: Any


class Law(Protocol):
    """The interface every control law implements (see the module docstring).

    ``m`` is a :class:`~stewart_pin.control.sensing.LegMeasurement` for a law with
    ``needs_pose = False``, a :class:`~stewart_pin.control.sensing.PoseMeasurement` otherwise.
    """

    equation: str
    needs_pose: bool

    @property
    def needs_true_acceleration(self) -> bool: ...

    @property
    def continuous_state_names(self) -> tuple[str, ...]: ...

    def initial_state(self) -> Any: ...

    def step(self, state: Any, m: Any, ldd_true: np.ndarray | None = None) -> tuple[Any, np.ndarray]: ...

    def stiffness(self, state: Any) -> np.ndarray: ...

    def continuous(self, s: np.ndarray, m: Any) -> tuple[np.ndarray, np.ndarray]: ...

    def rest_state(self, m: Any, tau: np.ndarray) -> np.ndarray: ...

    def equilibrium_error(self, m: Any) -> np.ndarray | None: ...

    def sampled_state(self, s: np.ndarray, m: Any) -> Any: ...

    def linear_form(self, op: OperatingPoint, T: float | None) -> LinearForm: ...

    def linearize(self, op: OperatingPoint, T: float | None) -> ct.StateSpace: ...

    def compiled_constants(self) -> CompiledConstants: ...

    def compiled_state(self, state: Any) -> dict[str, Any]: ...


@dataclass(frozen=True)
class ConstantStiffness:
    """The state of a law without memory: only the stiffness diagonal it uses (``Kx``)."""

    stiffness: np.ndarray


class _StaticLaw:
    """What the memoryless laws (Eq. 9, Eq. 10) share: no state beyond ``Kx``."""

    imp: ImpedanceModel

    @property
    def needs_true_acceleration(self) -> bool:
        return False

    @property
    def continuous_state_names(self) -> tuple[str, ...]:
        return ()

    def initial_state(self) -> Any:
        return ConstantStiffness(self.imp.Kx.copy())

    def stiffness(self, state: Any) -> np.ndarray:
        return state.stiffness

    def output(self, m) -> np.ndarray:
        raise NotImplementedError

    def step(self, state, m, ldd_true=None):
        return state, self.output(m)

    def continuous(self, s, m):
        return self.output(m), np.zeros(0)

    def rest_state(self, m, tau) -> np.ndarray:
        return np.zeros(0)

    def equilibrium_error(self, m) -> np.ndarray | None:
        return None

    def sampled_state(self, s, m) -> Any:
        return self.initial_state()

    def compiled_state(self, state: Any) -> dict[str, Any]:
        """No state beyond ``Kx``: the compiled law starts from its constants."""
        return {}

    def gain(self, op: OperatingPoint) -> np.ndarray:
        """``d tau / d(measured signals)`` at ``op``: 6 x 30."""
        raise NotImplementedError

    def linear_form(self, op: OperatingPoint, T: float | None) -> LinearForm:
        """A static gain: ``tau = gain(op) y`` (continuous, or sampled at ``T``)."""
        return LinearForm.static(self.gain(op), T)

    def linearize(self, op: OperatingPoint, T: float | None) -> ct.StateSpace:
        """:meth:`linear_form` as a python-control system."""
        return self.linear_form(op, T).statespace()


class Eq9NonlinearLaw(_StaticLaw):
    r"""Impedance control on the nonlinear dynamics, tip pose measured (Eq. 9).

    .. math:: \tau = D(x)^{-1}\big(M(x) M_x^{-1}(dF_e - B_x \dot x - K_x dx)
              + C(x, \dot x) - F_e\big)

    ``M``, ``C``, ``D`` are those of the controller's parameter set; with exact parameters
    the closed loop (Eq. 1) is exactly the impedance model (Eq. 4) -- the paper's
    reference. Computed as one closed-chain inverse dynamics pass
    (:meth:`TaskSpaceDynamics.leg_forces` with the desired tip acceleration). Its linear
    form is a central difference of the law in the pose (left perturbations), twist and
    wrench.
    """

    needs_pose = True
    equation = "Eq. 9"

    def __init__(self, dyn: TaskSpaceDynamics, impedance: ImpedanceModel, Fd, x0=None):
        self.dyn, self.imp = dyn, impedance
        self.Fd = diag6(Fd, "Fd")
        self.x0 = dyn.kin.x0 if x0 is None else np.asarray(x0, float)

    def compiled_constants(self) -> CompiledConstants:
        """Eq. 4, ``Fd`` and the believed ``x0``; the believed model, whose dynamics the
        twin inverts."""
        return CompiledConstants("eq9", {**impedance_constants(self.imp, self.Fd), "x0": self.x0},
                                 self.dyn.sm)

    def output(self, m: PoseMeasurement) -> np.ndarray:
        dx = m.x - self.x0
        xdd = (m.Fe - self.Fd - self.imp.Bx * m.xd - self.imp.Kx * dx) / self.imp.Mx
        return self.dyn.leg_forces(m.x, m.xd, xdd, m.Fe)

    def gain(self, op: OperatingPoint) -> np.ndarray:
        """``d tau / d(x, x_dot, Fe)`` (6 x 30) by central differences of the law, but at an
        exact rest (``x_dot = 0``, as the fast verdict's equilibrium has it) the twist and
        wrench columns in closed form, a third of the evaluations: the law is affine in
        ``Fe`` and its only term not linear in the twist, ``C(x, x_dot)``, is gravity plus
        a quadratic form, so ``d tau / dFe = D^-1 (M Mx^-1 - I)`` and ``d tau / dx_dot =
        -D^-1 M Mx^-1 Bx`` (their central differences are these to rounding, ~1e-10)."""
        x, v, Fe = op.m.x, op.m.xd, op.m.Fe
        zero = np.zeros(6)
        G = np.zeros((6, 30))
        h = FD_STEP
        at_rest = not np.any(v)
        if at_rest:
            MD = np.linalg.solve(self.dyn.D(x), self.dyn.mass_matrix(x) / self.imp.Mx)  # D^-1 M Mx^-1
            G[:, 6:12] = -MD * self.imp.Bx
            G[:, 24:30] = MD - np.linalg.inv(self.dyn.D(x))
        for k, e in enumerate(np.eye(6) * h):
            for col, scale, plus, minus in (
                    (k, 1.0, (perturb_pose(x, e), v, Fe), (perturb_pose(x, -e), v, Fe)),
                    (6 + k, 1.0, (x, v + e, Fe), (x, v - e, Fe)),
                    (24 + k, 1e3, (x, v, Fe + e * 1e3), (x, v, Fe - e * 1e3)))[:1 if at_rest else 3]:
                tp = self.output(PoseMeasurement(0.0, zero, zero, plus[2], plus[0], plus[1]))
                tm = self.output(PoseMeasurement(0.0, zero, zero, minus[2], minus[0], minus[1]))
                G[:, col] = (tp - tm) / (2 * h * scale)
        return G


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


class Eq10LinearLaw(_StaticLaw):
    r"""Impedance control on the linearized dynamics, leg-space measurements only (Eq. 10).

    .. math:: \tau = K_v\, d\dot l + K_p\, dl + K_f\, dF_e - \bar D^{-1} F_e + \tau_0

    with ``dl = l - l0``, ``dl_dot = l_dot`` and the gains of :class:`LinearGains`, all
    precomputed at ``x0`` from the controller's parameter set. Substituted into Eq. 3 it
    gives Eq. 4 to first order. Its linear form is exact: ``Kp dl + Kv dld + (Kf - Dbar^-1) dFe``.
    """

    needs_pose = False
    equation = "Eq. 10"

    def __init__(self, lin: Linearization, impedance: ImpedanceModel, Fd, l0):
        self.lin, self.imp = lin, impedance
        self.gains = LinearGains.from_linearization(lin, impedance)
        self.Fd = diag6(Fd, "Fd")
        self.l0 = np.asarray(l0, float)

    def leg_forces(self, m: LegMeasurement, Kp: np.ndarray) -> np.ndarray:
        """Eq. 10 with the position gain ``Kp`` (Eq. 13 passes Eq. 14's ``Kp_hat``)."""
        g = self.gains
        return g.Kv @ m.ld + Kp @ (m.l - self.l0) + g.Kf @ (m.Fe - self.Fd) - g.Dbar_inv @ m.Fe + g.tau0

    def output(self, m: LegMeasurement) -> np.ndarray:
        return self.leg_forces(m, self.gains.Kp)

    def compiled_constants(self) -> CompiledConstants:
        """Eq. 4, ``Fd``, the gains of :class:`LinearGains` and ``l0``."""
        g = self.gains
        return CompiledConstants("eq10", {
            **impedance_constants(self.imp, self.Fd), "Kv": g.Kv, "Kp": g.Kp, "Kf": g.Kf, "P": g.P,
            "Dbar_inv": g.Dbar_inv, "J_inv": g.J_inv, "tau0": g.tau0, "l0": self.l0})

    def gain(self, op: OperatingPoint) -> np.ndarray:
        return self.static_gain(self.gains.Kp)

    def static_gain(self, Kp: np.ndarray) -> np.ndarray:
        """``d tau / dy`` of Eq. 10 with position gain ``Kp``: 6 x 30."""
        g = self.gains
        G = np.zeros((6, 30))
        G[:, 12:18], G[:, 18:24], G[:, 24:30] = Kp, g.Kv, g.Kf - g.Dbar_inv
        return G


def refuse_true_acceleration(law: Law, case_name: str) -> None:
    """Raise if ``law`` reads the simulator's accelerations: such a law has no linear form."""
    if law.needs_true_acceleration:
        raise StewartPinError(f"case {case_name}: the stability analysis needs acceleration = "
                              "'filtered' (the simulator's 'true' value has no linear model)")
