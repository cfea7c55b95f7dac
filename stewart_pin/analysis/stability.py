r"""Stability of the linearized closed loop, with python-control.

The closed loop of a :class:`~stewart_pin.simulation.case.Case` is the plant (actual
parameters, reduced to the six tip coordinates), the environment, and the controller
(its own parameter set), with every state the controller adds: for Eq. 13 the integral
``z`` of the impedance error (Eq. 12) and the state of the derivative filter that
estimates the leg accelerations (Eq. 11). Its linearization is taken about the loop's own
equilibrium in contact (not about ``x0`` with zero error).

Equilibrium. :meth:`ClosedLoop.io_system` is the nonlinear closed loop as a
``control.NonlinearIOSystem`` (state ``[x, x_dot, z, r]``, the continuous-time law:
``ldd = wc (ld - r)``, ``r_dot = wc (ld - r)``, ``z_dot = e``); ``control.find_operating_point``
finds its equilibrium. At it, Eq. 13's impedance error is zero on every axis with an
integral gain, so ``Kx dx = dFe``: the equilibrium pose does not depend on ``Gp``, ``GI``.

Linear loop. At the equilibrium ``(x*, tau*, Fe*)``:

* plant: ``M dv_dot + Cbar dv + Gbar dx = D dtau + dFe`` with the terms of Eq. 3 of the
  actual model at ``(x*, tau*)`` (:meth:`TaskSpaceDynamics.linearize`), and the
  environment ``dFe = -Ke dx - Be dv`` inside it; outputs ``dx, dv, dl = J dx,
  dld = J dv, dFe``;
* controller: Eq. 9 is a static map of ``(x, x_dot, Fe)``, linearized by central
  differences of the law itself; Eq. 10 is ``Kp dl + Kv dld + (Kf - Dbar^-1) dFe``;
  Eq. 13 adds ``-Kf diag(J^-1 dl*) dKx_hat`` with ``dKx_hat = Kx0 (Gp de + GI dz)`` and
  ``de = Ml dldd + Bl dld + Kl dl - J^-T dFe``: the term that linearizing about ``x0``
  with zero error would miss.

Both blocks are ``control.StateSpace`` objects joined by ``control.interconnect``. When
the control is sampled, the plant is discretized with a zero-order hold
(``control.sample_system``), the controller is the law as the simulator runs it (Tustin
filter, rectangle-rule integral including the current sample), and the discrete loop's
poles are mapped to continuous time, ``s = log(z) / T``, so that rows compare.
Acceleration ``"true"`` (the simulator's value) has no linear model here: such cases are
refused with a clear error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from stewart_pin.control.laws import AXES as AX
from stewart_pin.control.laws import (
    MEASUREMENT_SIGNALS,
    TAU_SIGNALS,
    Law,
    OperatingPoint,
    refuse_true_acceleration,
)
from stewart_pin.control.sensing import PoseMeasurement
from stewart_pin.control.varying_stiffness import Eq13VaryingStiffnessLaw
from stewart_pin.errors import StewartPinError
from stewart_pin.model.dynamics import Linearization, TaskSpaceDynamics
from stewart_pin.model.kinematics import rotation_vector_rate
from stewart_pin.model.loading import StewartModel
from stewart_pin.model.plant import Plant
from stewart_pin.simulation.case import Case, build_controller, reading_offsets

if TYPE_CHECKING:
    import control as ct  # imported where used: a Monte Carlo trial's numpy verdict needs none of it

STABLE_MARGIN = 1e-9
"""A loop is stable when every pole has a real part below ``-STABLE_MARGIN`` (1/s)."""
EQUILIBRIUM_TOLERANCE = 1e-6
"""Largest state derivative accepted at an equilibrium (m/s^2, rad/s^2, N)."""
NO_EQUILIBRIUM_IN_REACH = "no equilibrium within reach"
"""The start of the reason of a case whose equilibrium lies out of the stroke or joint limits:
such a loop has no verdict (never stable), wherever it is linearized (:meth:`ClosedLoop.linearize`,
:class:`GainSweep`, :func:`stewart_pin.analysis.linear_fast.loop_matrices`)."""
NO_CONTACT_AT_EQUILIBRIUM = "no contact at the equilibrium"
"""The reason a loop against an environment with contact (a plane, ``in_contact``) has no
verdict: at its equilibrium the tip does not touch, and the linearization in contact says
nothing of it."""


@dataclass(frozen=True)
class StabilityVerdict:
    """Poles of a linear loop (continuous-time equivalents, 1/s) and what they say."""

    model: str  # "continuous" or "discrete"
    poles: np.ndarray
    wn: np.ndarray  # natural frequencies (rad/s)
    zeta: np.ndarray  # damping ratios
    max_real_pole: float
    min_damping_ratio: float
    stable: bool


@dataclass(frozen=True)
class LinearLoop:
    """The linearized closed loop of a case: continuous and, if sampled, discrete (the
    continuous one of a sampled case is None when not asked for,
    :meth:`ClosedLoop.linearize`)."""

    case: Case
    equilibrium: np.ndarray  # nonlinear state [x, x_dot, z, r] at equilibrium
    tau: np.ndarray  # leg forces at equilibrium
    continuous: ct.StateSpace | None
    discrete: ct.StateSpace | None
    period: float | None

    def verdicts(self) -> tuple[StabilityVerdict, StabilityVerdict | None]:
        """The continuous verdict and, for a sampled loop, the discrete one."""
        if self.continuous is None:
            raise ValueError("the loop was linearized without its continuous form (continuous=False)")
        return verdict(self.continuous), (verdict(self.discrete) if self.discrete is not None else None)

    def verdict(self) -> StabilityVerdict:
        """The verdict of the loop as simulated: discrete if sampled, else continuous."""
        if self.discrete is not None:
            return verdict(self.discrete)
        assert self.continuous is not None
        return verdict(self.continuous)


def s_plane(z, T: float) -> np.ndarray:
    """Discrete poles ``z`` at period ``T`` as ``s = log(z) / T``; a pole at ``z = 0`` (a pure
    delay) is exactly ``-inf + 0j`` (``log(0) / T`` alone gives ``-inf + nan j``, which
    would read as an undefined pole)."""
    z = np.asarray(z, complex)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.log(z) / T
    s[z == 0] = complex(-np.inf, 0.0)
    return s


def poles_verdict(poles, T: float | None) -> StabilityVerdict:
    r"""The stability rule: the verdict of a linear loop from its poles.

    ``T = None``: continuous poles ``s``; else discrete poles ``z`` at period ``T``, mapped
    to ``s = log(z) / T`` (:func:`s_plane`; a pole at ``z = 0``, a pure delay, is ``-inf``:
    stable). Then, as ``control.damp`` defines them,

    .. math:: \omega_n = |s|, \qquad \zeta = -\mathrm{Re}(s) / |s|,

    ``max_real_pole = max Re s`` (``-inf`` without poles), ``min_damping_ratio`` the least
    finite ``zeta`` (``inf`` if none), and the loop is stable when no pole is undefined
    (NaN) and ``max Re s < -STABLE_MARGIN``; a loop without poles is stable. Both verdict
    paths use it: :func:`verdict` (python-control) and
    :func:`stewart_pin.analysis.linear_fast.loop_verdicts` (numpy).
    """
    model = "continuous" if T is None else "discrete"
    poles = np.asarray(poles, complex)
    if T is not None:
        poles = s_plane(poles, T)
    if len(poles) == 0:
        empty = np.zeros(0)
        return StabilityVerdict(model, poles, empty, empty, -np.inf, np.inf, True)
    with np.errstate(divide="ignore", invalid="ignore"):  # z = 0: s = -inf, zeta NaN
        wn = np.abs(poles)
        zeta = -poles.real / wn
    max_real = float(np.max(poles.real))
    return StabilityVerdict(model, poles, wn, zeta, max_real,
                            float(np.nanmin(zeta)) if np.any(np.isfinite(zeta)) else np.inf,
                            bool(not np.any(np.isnan(poles)) and max_real < -STABLE_MARGIN))


def verdict(sys: ct.StateSpace) -> StabilityVerdict:
    """The verdict of ``sys`` (:func:`poles_verdict` of ``control.poles``, discrete at
    ``sys.dt`` if ``sys`` is a discrete-time system)."""
    import control as ct

    return poles_verdict(ct.poles(sys), sys.dt if sys.isdtime(strict=True) else None)


class ClosedLoop:
    """The nonlinear closed loop of a case, its equilibrium and its linearization.

    The loop is law-agnostic: it uses only the :class:`~stewart_pin.control.laws.Law` interface
    (the continuous form for the equilibrium, ``linearize`` for the controller block) and
    the environment's ``wrench`` and ``linearize``.

    Parameters
    ----------
    case : Case
        The case (law, controller parameters, environment, desired wrench, rates).
    sm : StewartModel
        The actual model (the plant).
    controller : Law, optional
        A law already built for ``case`` (:func:`build_controller`).
    plant : optional
        What gives the plant's tip acceleration ``tip_acceleration(x, xd, tau, Fe)`` in the
        loop's right-hand side: by default a :class:`~stewart_pin.model.plant.Plant` of ``sm``
        (``pin.constraintDynamics``); the Monte Carlo fast path passes the compiled task-space
        dynamics of ``sm`` (the same acceleration to rounding, ~20x cheaper).
    """

    def __init__(self, case: Case, sm: StewartModel, controller: Law | None = None, plant=None):
        self.case = case
        self.law = controller if controller is not None else build_controller(case, sm)
        refuse_true_acceleration(self.law, case.name)
        self.plant = Plant(sm, dt=case.dt) if plant is None else plant
        self.dyn = TaskSpaceDynamics(sm)
        self.kin = self.dyn.kin
        self.env = case.environment
        self.offsets = reading_offsets(case)
        self.state_names = ([f"x_{a}" for a in AX] + [f"v_{a}" for a in AX]
                            + list(self.law.continuous_state_names))
        self.nx = len(self.state_names)

    # --- the nonlinear loop ------------------------------------------------------------
    def measure(self, x, v, Fe) -> PoseMeasurement:
        """The signals the law receives at ``(x, v)`` without noise: the true ones, the leg
        lengths read with the controller's constant offsets ``l + b``
        (:func:`~stewart_pin.simulation.case.reading_offsets`; a pose measurement, the linear
        laws read only its leg part). With offsets the equilibrium moves and the law is
        linearized about its biased readings; ``dl = J dx`` is unchanged (``b`` is constant)."""
        l = self.kin.leg_lengths(x)
        if self.offsets is not None:
            l = l + self.offsets
        if any(self.case.sensing.force_bias):  # the law reads Fe + bias (at rest, through the filter)
            Fe = Fe + np.array(self.case.sensing.force_bias, float)
        return PoseMeasurement(0.0, l, self.kin.jacobian(x) @ v, Fe, x, v)

    def control(self, X) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(tau, Fe, s_dot)`` of the continuous-time law at state ``X``."""
        x, v = X[:6], X[6:12]
        Fe = self.env.wrench(x, v)
        tau, s_dot = self.law.continuous(X[12:], self.measure(x, v, Fe))
        return tau, Fe, s_dot

    def rhs(self, t, X, u=None, params=None) -> np.ndarray:
        """The closed loop's state derivative (continuous-time law)."""
        x, v = X[:6], X[6:12]
        tau, Fe, s_dot = self.control(X)
        return np.concatenate([v[:3], rotation_vector_rate(x[3:6], v[3:6]),
                               self.plant.tip_acceleration(x, v, tau, Fe), s_dot])

    def io_system(self) -> ct.NonlinearIOSystem:
        """The nonlinear closed loop as a python-control system (no inputs)."""
        import control as ct

        return ct.nlsys(self.rhs, None, inputs=0, outputs=self.state_names, states=self.state_names,
                        name=f"closed loop {self.case.name}".replace(".", "_"))  # python-control: no '.'

    def holding_forces(self, x) -> np.ndarray:
        """The leg forces that hold the plant at rest at ``x`` against the environment."""
        Fe = self.env.wrench(x, np.zeros(6))
        return self.dyn.holding_forces(x) - np.linalg.solve(self.dyn.D(x), Fe)

    def equilibrium(self, reduced: bool = False) -> np.ndarray:
        """The loop's equilibrium in contact.

        The guess is the ideal steady state of Eq. 4 against the environment's spring
        (:meth:`ImpedanceModel.steady_pose`). A law whose equilibrium fixes the pose by
        itself (:meth:`Law.equilibrium_error`, Eq. 13 with an integral gain on every
        axis: ``e(x) = 0``) gets that pose by Newton's method and its state by
        :meth:`Law.rest_state` (the plant's statics, affine in the integral). Otherwise
        ``control.find_operating_point`` on :meth:`io_system` from the guess
        (Levenberg-Marquardt for a law with states, whose Jacobian may be singular).
        ``reduced=True`` solves a law without states for the pose alone, at rest
        (``x_dd(x, 0) = 0``: 6 unknowns instead of 12, the same root to the solver's
        tolerance, ``xtol = 1e-14``).
        """
        v0 = np.zeros(6)
        K, _ = self.env.linearize(self.env.xe, v0)
        X = np.zeros(self.nx)
        X[:6] = self.case.impedance.steady_pose(self.env.xe, self.case.Fd, np.diag(K), self.env.xe)
        has_states = self.nx > 12
        if self.law.equilibrium_error(self.measure(X[:6], v0, self.env.wrench(X[:6], v0))) is not None:
            X[:6] = self._zero_error_pose(X[:6])
            X[12:] = self._rest_state(X[:6])
        elif reduced and not has_states:
            X[:6] = self._rest_pose(X[:6])
        else:
            import control as ct

            if has_states:
                X[12:] = self._rest_state(X[:6])
            options = ({"root_method": "lm", "root_kwargs": {"options": {"xtol": 1e-15, "ftol": 1e-15}}}
                       if has_states else {"root_kwargs": {"options": {"xtol": 1e-14}}})
            op = ct.find_operating_point(self.io_system(), X, [], return_result=True, **options)
            X = np.asarray(op.states, float)
        residual = float(np.abs(self.rhs(0.0, X)).max())
        if not residual <= EQUILIBRIUM_TOLERANCE:
            raise StewartPinError(f"case {self.case.name}: no equilibrium found "
                                  f"(residual {residual:.3g} of the state derivative)")
        return X

    def equilibrium_within_reach(self, reduced: bool = False) -> np.ndarray:
        """:meth:`equilibrium` (``reduced`` as there), checked by :meth:`check_within_reach`.

        Raises
        ------
        StewartPinError
            ``no equilibrium within reach: REASON`` (the leg and its length or angle), or
            the solver's ``no equilibrium found``.
        """
        return self.check_within_reach(self.equilibrium(reduced))

    def check_within_reach(self, X: np.ndarray) -> np.ndarray:
        """``X`` if its pose lies within every leg's stroke and every universal joint's
        limits (:meth:`~stewart_pin.model.kinematics.Kinematics.check_reach`), else a
        :class:`StewartPinError` ``no equilibrium within reach: REASON``: a loop linearized
        about a pose the manipulator cannot take says nothing of a run."""
        try:
            self.kin.inverse(X[:6], check=True)
        except StewartPinError as err:
            raise StewartPinError(f"{NO_EQUILIBRIUM_IN_REACH}: {err}") from None
        touches = getattr(self.env, "in_contact", None)
        if touches is not None and not touches(X[:6], np.zeros(6)):
            raise StewartPinError(NO_CONTACT_AT_EQUILIBRIUM)
        return X

    def _zero_error_pose(self, x_guess) -> np.ndarray:
        """The pose at rest where the law's equilibrium error vanishes (Newton)."""
        v0 = np.zeros(6)

        def error(x):
            return self.law.equilibrium_error(self.measure(x, v0, self.env.wrench(x, v0)))

        from scipy.optimize import root  # imported where used (some 0.25 s)

        sol = root(error, x_guess, method="hybr", options={"xtol": 1e-14})
        return np.asarray(sol.x, float)

    def _rest_pose(self, x_guess) -> np.ndarray:
        """The pose where the tip stays at rest under the (static) law, ``x_dd(x, 0) = 0``:
        Newton's chord method (the Jacobian by forward differences at the guess) until a
        step below ``1e-14 |x|``; ``hybr`` from there if it has not converged in 20."""
        zero, eye = np.zeros(6), np.eye(6)

        def acc(x):
            return self.rhs(0.0, np.concatenate([x, zero]))[6:12]

        x = np.array(x_guess, float)
        g = acc(x)
        jac = np.column_stack([(acc(x + 1e-7 * e) - g) / 1e-7 for e in eye])
        for _ in range(20):
            step = np.linalg.solve(jac, g)
            x = x - step
            if np.abs(step).max() <= 1e-14 * max(np.abs(x).max(), 1.0):
                return x
            g = acc(x)
        from scipy.optimize import root

        sol = root(acc, x, method="hybr", options={"xtol": 1e-14})
        return np.asarray(sol.x, float)

    def _rest_state(self, x) -> np.ndarray:
        v0 = np.zeros(6)
        return self.law.rest_state(self.measure(x, v0, self.env.wrench(x, v0)), self.holding_forces(x))

    # --- the linear loop ---------------------------------------------------------------
    def plant_matrices(self, X, tau, velocity: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C)`` of the plant with the environment linearized at rest at ``X`` under
        ``tau`` (state ``[dx, dv]``, inputs the leg forces, outputs
        :data:`~stewart_pin.control.laws.MEASUREMENT_SIGNALS`; ``D = 0``). ``velocity=False``:
        ``Cbar = 0``, its exact value (:meth:`TaskSpaceDynamics.linearize`)."""
        return self.plant_from(self.dyn.linearize(X[:6], tau=tau, velocity=velocity))

    def plant_from(self, lin: Linearization) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C)`` of :meth:`plant_matrices` from the terms of Eq. 3 at ``lin.x0``
        (computed there, or by the compiled twin: :mod:`stewart_pin.analysis.linear_fast`)."""
        x = lin.x0
        Minv = np.linalg.inv(lin.Mbar)
        Ke, Be = self.env.linearize(x, np.zeros(6))
        Z, I = np.zeros((6, 6)), np.eye(6)
        A = np.block([[Z, I], [-Minv @ (lin.Gbar + Ke), -Minv @ (lin.Cbar + Be)]])
        B = np.vstack([Z, Minv @ lin.Dbar])
        J = self.kin.jacobian(x)
        C = np.vstack([np.hstack([I, Z]), np.hstack([Z, I]), np.hstack([J, Z]), np.hstack([Z, J]),
                       np.hstack([-Ke, -Be])])
        return A, B, C

    def plant_ss(self, X, tau) -> ct.StateSpace:
        """The plant with the environment, linearized at rest at ``X`` under ``tau``:
        outputs :data:`~stewart_pin.control.laws.MEASUREMENT_SIGNALS`, inputs the leg forces."""
        import control as ct

        A, B, C = self.plant_matrices(X, tau)
        return ct.ss(A, B, C, np.zeros((30, 6)), inputs=TAU_SIGNALS, outputs=MEASUREMENT_SIGNALS,
                     states=[f"x_{a}" for a in AX] + [f"v_{a}" for a in AX], name="plant")

    def operating_point(self, X) -> OperatingPoint:
        """The law's operating point at the equilibrium ``X``."""
        x, v = X[:6], X[6:12]
        m = self.measure(x, v, self.env.wrench(x, v))
        return OperatingPoint(m, self.law.sampled_state(X[12:], m))

    def linearize(self, X: np.ndarray | None = None, continuous: bool = True) -> LinearLoop:
        """The linear closed loop about the equilibrium (found and checked to be within
        reach, :meth:`equilibrium_within_reach`, if ``X`` is not given). ``continuous=False``:
        a sampled case's loop as simulated alone (the discrete one; ``.continuous`` None)."""
        import control as ct

        X = self.equilibrium_within_reach() if X is None else X
        tau, _, _ = self.control(X)
        plant = self.plant_ss(X, tau)
        op = self.operating_point(X)
        period = sampled_period(self.case)

        def closed(T: float | None) -> ct.StateSpace:
            p = plant if T is None else ct.sample_system(plant, T, method="zoh", name="plant")
            p = with_signal_states(self.case, p, T)
            return ct.interconnect([p, self.law.linearize(op, T)], inplist=[],
                                   outlist=list(p.output_labels),
                                   name=f"{self.case.name} closed loop".replace(".", "_"))

        cont = closed(None) if continuous or period is None else None
        disc = closed(period) if period is not None else None
        return LinearLoop(self.case, X, tau, cont, disc, period)


def signal_states(case: Case, A, B, C, T: float | None):
    r"""``(A, B, C, names)``: the plant ``(A, B, C, 0)`` (continuous, or sampled at ``T``)
    with the case's linear sensing and actuation states, or ``None`` when it has none.

    The commands ``u`` reach the plant through the delay and the lag
    (:func:`~stewart_pin.simulation.actuation.delay_lag_form`: ``6 N`` shift-register states
    when sampled, 6 lag states), the plant's wrench outputs reach the law through the force
    low-pass (:func:`~stewart_pin.control.sensing.force_filter_form`, 6 states). With the
    chain ``(Aa, Ba, Ca, Da)`` and the filter ``(Af, Bf, Cf, Df)`` on the wrench rows
    ``C_w`` of ``C``, the states ``[x, x_a, s]``:

    .. math::
        A' = \begin{bmatrix} A & B C_a & 0 \\ 0 & A_a & 0 \\ B_f C_w & 0 & A_f \end{bmatrix},\;
        B' = \begin{bmatrix} B D_a \\ B_a \\ 0 \end{bmatrix},\;
        C' = C \text{ with its wrench rows } [D_f C_w,\ 0,\ C_f]

    (``D' = 0``: neither block feeds the command through to a measurement). Left out: the
    encoder's quantization and the saturation (not linear: the verdict is local, about an
    equilibrium inside the effort limits, between quantization steps); the force bias moves
    the equilibrium (:meth:`ClosedLoop.measure`), not the linear loop.
    """
    from stewart_pin.control.sensing import force_filter_form
    from stewart_pin.simulation.actuation import delay_lag_form, lag_pole

    sens, act = case.sensing, case.actuation
    chain = delay_lag_form(int(sens.delay_samples), lag_pole(act.lag_s, T or 0.0), act.lag_s > 0.0,
                           T, act.lag_s)
    filt = force_filter_form(sens.force_cutoff_hz, T)
    if chain is None and filt is None:
        return None
    n = A.shape[0]
    Aa, Ba, Ca, Da = chain if chain is not None else (np.zeros((0, 0)), np.zeros((0, 6)),
                                                      np.zeros((6, 0)), np.eye(6))
    Af, Bf, Cf, Df = filt if filt is not None else (np.zeros((0, 0)), np.zeros((0, 6)),
                                                    np.zeros((6, 0)), np.eye(6))
    na, nf = Aa.shape[0], Af.shape[0]
    w = slice(C.shape[0] - 6, C.shape[0])  # the wrench rows, the last six outputs
    Cw = C[w]
    A2 = np.block([[A, B @ Ca, np.zeros((n, nf))],
                   [np.zeros((na, n)), Aa, np.zeros((na, nf))],
                   [Bf @ Cw, np.zeros((nf, na)), Af]])
    B2 = np.vstack([B @ Da, Ba, np.zeros((nf, 6))])
    C2 = np.hstack([C, np.zeros((C.shape[0], na + nf))])
    C2[w] = np.hstack([Df @ Cw, np.zeros((6, na)), Cf])
    N = na // 6 - (1 if act.lag_s > 0.0 else 0)
    names = ([f"delay{j}_tau{i}" for j in range(1, N + 1) for i in range(1, 7)]
             + ([f"lag_tau{i}" for i in range(1, 7)] if act.lag_s > 0.0 else [])
             + [f"filter_Fe_{a}" for a in AX][:nf])
    return A2, B2, C2, names


def signal_states_text(case: Case) -> str:
    """What the linear loop of ``case`` includes of its sensing and actuation and what it
    leaves out (:func:`signal_states`), one sentence; ``""`` when none is on."""
    if not case.signals_on:
        return ""
    sens, act = case.sensing, case.actuation
    parts = []
    if sens.force_cutoff_hz > 0:
        parts.append(f"the force low-pass ({sens.force_cutoff_hz:g} Hz): 6 states")
    if sens.delay_samples:
        parts.append(f"the delay of {sens.delay_samples} sample(s): {6 * sens.delay_samples} states "
                     "(in the sampled loop only: a delay has no finite continuous form)")
    if act.lag_s > 0:
        parts.append(f"the actuator lag ({act.lag_s:g} s): 6 states")
    if any(sens.force_bias):
        parts.append("the force bias moves the equilibrium (the law reads Fe + bias there)")
    out = [p for p, on in (("the encoders' quantization", sens.encoder_resolution > 0),
                           ("the saturation at the effort limits", act.saturate)) if on]
    text = "Sensing and actuation in the linear loop: " + ("; ".join(parts) if parts else "no linear state")
    if out:
        text += "; left out, not linear (the verdict is local): " + " and ".join(out)
    return text + "."


def with_signal_states(case: Case, p: ct.StateSpace, T: float | None) -> ct.StateSpace:
    """The plant system ``p`` with the case's sensing and actuation states
    (:func:`signal_states`; ``p`` itself without any), the same signal names."""
    import control as ct

    aug = signal_states(case, p.A, p.B, p.C, T)
    if aug is None:
        return p
    A, B, C, names = aug
    return ct.ss(A, B, C, np.zeros(p.D.shape), p.dt,
                 inputs=list(p.input_labels), outputs=list(p.output_labels),
                 states=list(p.state_labels) + names, name=p.name)


def linearize(case: Case, sm: StewartModel) -> LinearLoop:
    """The linear closed loop of ``case`` on the actual model ``sm`` about its equilibrium
    (within reach, else a :class:`StewartPinError`): ``.continuous`` and, when sampled,
    ``.discrete`` are ``control.StateSpace`` systems."""
    return ClosedLoop(case, sm).linearize()


def linear_verdict(case: Case, sm: StewartModel) -> StabilityVerdict:
    """The stability verdict of a case's loop as simulated (discrete if sampled)."""
    return ClosedLoop(case, sm).linearize().verdict()


def sampled_period(case: Case) -> float | None:
    """The control period of a sampled case, ``None`` in continuous mode."""
    return None if case.control_rate is None else case.period


class GainSweep:
    """Linear verdicts of one Eq. 13 case for many gains ``(Gp, GI)``, fast.

    With an integral gain on every axis the equilibrium does not depend on the gains (the
    impedance error is zero there and ``Kx_hat*`` solves the statics), so the plant's
    linearization (continuous and sampled) and the operating point are computed once; each
    gain pair then costs the law's linear form with those gains
    (:meth:`Eq13VaryingStiffnessLaw.with_gains`), two ``control.feedback`` closures and
    their poles. ``ClosedLoop.linearize`` (``control.interconnect``) gives the same poles.
    An equilibrium out of reach is a :class:`StewartPinError` (``no equilibrium within
    reach: ...``): no gain has a verdict there.
    """

    def __init__(self, loop: ClosedLoop):
        import control as ct

        law = loop.law
        if not isinstance(law, Eq13VaryingStiffnessLaw) or len(law.integrated_axes) < 6:
            raise StewartPinError(f"case {loop.case.name}: a gain sweep needs Eq. 13 with an "
                                  "integral gain on every axis")
        self.loop, self.law = loop, law
        X = loop.equilibrium_within_reach()
        self.tau, _, _ = loop.control(X)
        self.op = loop.operating_point(X)
        self.plant = loop.plant_ss(X, self.tau)
        self.period = sampled_period(loop.case)
        self.plant_d = (with_signal_states(loop.case, ct.sample_system(self.plant, self.period, method="zoh"),
                                           self.period) if self.period is not None else None)
        self.plant = with_signal_states(loop.case, self.plant, None)

    def verdicts(self, Gp, GI) -> tuple[StabilityVerdict, StabilityVerdict | None]:
        """Continuous verdict and, if sampled, the discrete one, for gains ``Gp``, ``GI``."""
        import control as ct

        law = self.law.with_gains(Gp, GI)
        cont = verdict(ct.feedback(self.plant, law.linearize(self.op, None), sign=1))
        if self.plant_d is None:
            return cont, None
        disc = verdict(ct.feedback(self.plant_d, law.linearize(self.op, self.period), sign=1))
        return cont, disc


def stability_row(case: Case, cont: StabilityVerdict, disc: StabilityVerdict | None) -> dict:
    """One row of ``stability.csv``: the loop as simulated, and its continuous version."""
    main = disc if disc is not None else cont
    return {"case": case.name, "law": case.law, "params": case.params_name, "model": main.model,
            "max_real_pole_per_s": main.max_real_pole, "min_damping_ratio": main.min_damping_ratio,
            "stable": main.stable, "max_real_pole_continuous_per_s": cont.max_real_pole,
            "min_damping_ratio_continuous": cont.min_damping_ratio,
            "stable_continuous": cont.stable}


def pole_rows(case: Case, v: StabilityVerdict) -> list[dict]:
    """Every pole of a verdict, one row each (``poles.csv``)."""
    return [{"case": case.name, "model": v.model, "real_per_s": float(p.real),
             "imag_rad_per_s": float(p.imag), "wn_rad_per_s": float(w), "zeta": float(z)} for p, w, z in
            zip(sorted(v.poles, key=lambda p: (p.real, p.imag)), *_wz(v))]


def _wz(v: StabilityVerdict):
    order = np.lexsort((v.poles.imag, v.poles.real))
    wn = np.abs(v.poles)[order]
    zeta = np.where(wn > 0, -v.poles.real[order] / np.where(wn > 0, wn, 1.0), -np.sign(v.poles.real[order]))
    return wn, zeta


def stability_tables(cases, sm: StewartModel, equilibria: list | None = None):
    """``(stability, poles)`` DataFrames for every case; a case without equilibrium within
    reach (:meth:`ClosedLoop.equilibrium_within_reach`) or without linear model gets a row
    with ``stable = False``, empty pole columns and the reason.

    ``equilibria``: if given, a list that receives one record per case: ``case``, the
    equilibrium pose ``x`` (m, rad) and the environment's wrench ``Fe`` there (N, N m), None
    where there is none, and ``reason``.
    """
    import pandas as pd

    rows, poles = [], []
    for case in cases:
        X = None
        try:
            loop = ClosedLoop(case, sm)
            X = loop.equilibrium_within_reach()
            cont, disc = loop.linearize(X).verdicts()
        except (StewartPinError, np.linalg.LinAlgError, ValueError, FloatingPointError) as err:
            rows.append({"case": case.name, "law": case.law, "params": case.params_name,
                         "model": "none", "max_real_pole_per_s": np.nan, "min_damping_ratio": np.nan,
                         "stable": False, "reason": str(err)})
            if equilibria is not None:
                equilibria.append({"case": case.name, "x": None, "Fe": None, "reason": str(err)})
            continue
        if equilibria is not None:
            equilibria.append({"case": case.name, "x": X[:6].copy(),
                               "Fe": loop.env.wrench(X[:6], X[6:12]), "reason": ""})
        rows.append({**stability_row(case, cont, disc), "reason": ""})
        poles += pole_rows(case, cont) + (pole_rows(case, disc) if disc is not None else [])
    return pd.DataFrame(rows), pd.DataFrame(poles)
