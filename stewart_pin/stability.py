r"""Stability of the linearized closed loop, with python-control.

The closed loop of a :class:`~stewart_pin.simulation.Case` is the plant (actual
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

import control as ct
import numpy as np

from .laws import Eq10LinearLaw, Eq13VaryingStiffnessLaw, stiffness_gain
from .dynamics import TaskSpaceDynamics, perturb_pose
from .errors import StewartPinError
from .kinematics import rotation_vector_rate
from .model import StewartModel
from .plant import Plant
from .sensing import LegMeasurement, PoseMeasurement
from .simulation import Case, build_controller, samples_per_period

STABLE_MARGIN = 1e-9
"""A loop is stable when every pole has a real part below ``-STABLE_MARGIN`` (1/s)."""
FD_STEP = 1e-6
EQUILIBRIUM_TOLERANCE = 1e-6
"""Largest state derivative accepted at an equilibrium (m/s^2, rad/s^2, N)."""
FEEDBACK_THRESHOLD = 1e-6
"""An integral whose feedback is below this fraction of the largest one does not feed back
(a deflection under a millionth of the largest: the equilibrium is found to ~1e-11 m)."""

AX = ("x", "y", "z", "rx", "ry", "rz")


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
    """The linearized closed loop of a case: continuous and, if sampled, discrete."""

    case: Case
    equilibrium: np.ndarray  # nonlinear state [x, x_dot, z, r] at equilibrium
    tau: np.ndarray  # leg forces at equilibrium
    continuous: ct.StateSpace
    discrete: ct.StateSpace | None
    period: float | None

    def verdicts(self) -> tuple[StabilityVerdict, StabilityVerdict | None]:
        """The continuous verdict and, for a sampled loop, the discrete one."""
        cont = verdict(self.continuous)
        return cont, (verdict(self.discrete) if self.discrete is not None else None)

    def verdict(self) -> StabilityVerdict:
        """The verdict of the loop as simulated: discrete if sampled, else continuous."""
        cont, disc = self.verdicts()
        return disc if disc is not None else cont


def verdict(sys: ct.StateSpace) -> StabilityVerdict:
    """Poles, natural frequencies and damping ratios of ``sys`` (``control.damp``);
    discrete-time poles are reported as ``log(z) / T`` (a pole at ``z = 0``, a pure delay,
    is ``-inf``: stable)."""
    poles = np.asarray(ct.poles(sys), complex)
    if sys.isdtime(strict=True):
        with np.errstate(divide="ignore", invalid="ignore"):
            poles = np.log(poles.astype(complex)) / sys.dt
    if len(poles) == 0:
        empty = np.zeros(0)
        return StabilityVerdict("discrete" if sys.isdtime(strict=True) else "continuous",
                                poles, empty, empty, -np.inf, np.inf, True)
    with np.errstate(divide="ignore", invalid="ignore"):  # z = 0: a pure delay, s = -inf
        wn, zeta, _ = ct.damp(sys, doprint=False)
    max_real = float(np.max(poles.real))
    zeta = np.asarray(zeta, float)
    return StabilityVerdict("discrete" if sys.isdtime(strict=True) else "continuous", poles,
                            np.asarray(wn), zeta, max_real,
                            float(np.nanmin(zeta)) if np.any(np.isfinite(zeta)) else np.inf,
                            bool(not np.any(np.isnan(poles)) and max_real < -STABLE_MARGIN))


class ClosedLoop:
    """The nonlinear closed loop of a case, its equilibrium and its linearization.

    Parameters
    ----------
    case : Case
        The case (law, controller parameters, environment, desired wrench, rates).
    sm : StewartModel
        The actual model (the plant).
    controller : optional
        A controller already built for ``case`` (:func:`build_controller`).
    """

    def __init__(self, case: Case, sm: StewartModel, controller=None):
        self.case = case
        self.law = controller if controller is not None else build_controller(case, sm)
        if isinstance(self.law, Eq13VaryingStiffnessLaw) and self.law.vs.acceleration != "filtered":
            raise StewartPinError(f"case {case.name}: the stability analysis needs "
                                  "acceleration = 'filtered' (the simulator's 'true' value has no linear model)")
        self.plant = Plant(sm, dt=case.dt)
        self.dyn = TaskSpaceDynamics(sm)
        self.kin = self.plant.kin
        self.env = case.environment
        self.eq13 = isinstance(self.law, Eq13VaryingStiffnessLaw)
        # integral states only where the integral gain acts (elsewhere z never enters tau)
        self.iz = np.flatnonzero(self.law.vs.GI != 0.0) if self.eq13 else np.zeros(0, int)
        self.nx = 12 + (len(self.iz) + 6 if self.eq13 else 0)
        self.wc = 2 * np.pi * self.law.vs.cutoff_hz if self.eq13 else None

    # --- the nonlinear loop ------------------------------------------------------------
    def _measure(self, x, v, Fe):
        l, ld = self.kin.leg_lengths(x), self.kin.jacobian(x) @ v
        if self.law.needs_pose:
            return PoseMeasurement(0.0, l, ld, Fe, x, v)
        return LegMeasurement(0.0, l, ld, Fe)

    def _split(self, X):
        x, v = X[:6], X[6:12]
        z = np.zeros(6)
        if self.eq13:
            z[self.iz] = X[12:12 + len(self.iz)]
            return x, v, z, X[12 + len(self.iz):]
        return x, v, z, None

    def control(self, X) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """``(tau, Fe, e)`` of the continuous-time law at state ``X``."""
        x, v, z, r = self._split(X)
        Fe = self.env.wrench(x, v)
        m = self._measure(x, v, Fe)
        if not self.eq13:
            return self.law(m), Fe, None
        tau, e, _ = self.law.output(m, self.wc * (m.ld - r), z)
        return tau, Fe, e

    def rhs(self, t, X, u=None, params=None) -> np.ndarray:
        """The closed loop's state derivative (continuous-time law)."""
        x, v, z, r = self._split(X)
        tau, Fe, e = self.control(X)
        parts = [v[:3], rotation_vector_rate(x[3:6], v[3:6]),
                 self.plant.tip_acceleration(x, v, tau, Fe)]
        if self.eq13:
            ld = self.kin.jacobian(x) @ v
            parts += [e[self.iz], self.wc * (ld - r)]
        return np.concatenate(parts)

    def io_system(self) -> ct.NonlinearIOSystem:
        """The nonlinear closed loop as a python-control system (no inputs)."""
        names = ([f"x_{a}" for a in AX] + [f"v_{a}" for a in AX] + [f"z_{AX[i]}" for i in self.iz]
                 + ([f"r{k}" for k in range(1, 7)] if self.eq13 else []))
        return ct.nlsys(self.rhs, None, inputs=0, outputs=names, states=names,
                        name=f"closed loop {self.case.name}")

    def equilibrium(self) -> np.ndarray:
        """The loop's equilibrium in contact.

        Eq. 9, Eq. 10, and Eq. 13 with an axis without integral gain:
        ``control.find_operating_point`` on :meth:`io_system` from the ideal steady state
        of Eq. 4 (Levenberg-Marquardt for Eq. 13, whose Jacobian may be singular). Eq. 13 with an integral gain on every axis: the
        impedance error does not depend on the integral, so the pose solves ``e(x) = 0``
        alone; the plant's statics are then affine in ``Kx_hat`` and give it by least
        squares; an axis without deflection (where ``Kx_hat_i`` moves nothing) gets the
        value the other axes share, as in a run from rest where the legs share the error.
        """
        imp, Fd = self.case.impedance, self.case.Fd
        Ke = getattr(self.env, "Ke", 0.0)
        X = np.zeros(self.nx)
        X[:6] = self.env.xe - Fd / (imp.Kx + Ke)  # the ideal steady state of Eq. 4
        if self.eq13 and len(self.iz) == 6:
            X[:6] = self._zero_error_pose(X[:6])
            X[12:18] = self._integral_at(X[:6])
        else:
            if self.eq13 and len(self.iz):
                X[12:12 + len(self.iz)] = self._integral_at(X[:6])[self.iz]
            # Levenberg-Marquardt where some integrals may not feed back (singular Jacobian)
            options = ({"root_method": "lm", "root_kwargs": {"options": {"xtol": 1e-15, "ftol": 1e-15}}}
                       if self.eq13 else {"root_kwargs": {"options": {"xtol": 1e-14}}})
            op = ct.find_operating_point(self.io_system(), X, [], return_result=True, **options)
            X = np.asarray(op.states, float)
        residual = float(np.abs(self.rhs(0.0, X)).max())
        if not residual <= EQUILIBRIUM_TOLERANCE:
            raise StewartPinError(f"case {self.case.name}: no equilibrium found "
                                  f"(residual {residual:.3g} of the state derivative)")
        return X

    def _zero_error_pose(self, x_guess) -> np.ndarray:
        """The pose at rest where Eq. 11's impedance error vanishes (Newton on ``e(x)``)."""
        from scipy.optimize import root

        def error(x):
            v0 = np.zeros(6)
            m = self._measure(x, v0, self.env.wrench(x, v0))
            return self.law.impedance_error(m, np.zeros(6))

        sol = root(error, x_guess, method="hybr", options={"xtol": 1e-14})
        return np.asarray(sol.x, float)

    def _integral_at(self, x) -> np.ndarray:
        """The integral that makes the plant rest at ``x`` (``e = 0`` there): ``tau`` is
        affine in it; least squares with the same value on every axis first, then the
        least change per axis, cutting axes without deflection (``rcond``)."""
        law, v0 = self.law, np.zeros(6)
        Fe = self.env.wrench(x, v0)
        m = self._measure(x, v0, Fe)
        need = self.dyn.holding_forces(x) - np.linalg.solve(self.dyn.D(x), Fe)  # tau with a = 0
        base = law.output(m, np.zeros(6), np.zeros(6))[0]
        A = np.column_stack([law.output(m, np.zeros(6), unit)[0] - base for unit in np.eye(6)])
        common = np.linalg.lstsq(A @ np.ones((6, 1)), need - base, rcond=None)[0][0]
        z = np.full(6, common)
        return z + np.linalg.lstsq(A, need - base - A @ z, rcond=1e-8)[0]

    # --- the linear loop ---------------------------------------------------------------
    def _plant_ss(self, X, tau, Fe) -> ct.StateSpace:
        x = X[:6]
        lin = self.dyn.linearize(x, tau=tau)
        Minv = np.linalg.inv(lin.Mbar)
        Ke = np.diag(np.broadcast_to(getattr(self.env, "Ke", 0.0), (6,)))
        Be = np.diag(np.broadcast_to(getattr(self.env, "Be", 0.0), (6,)))
        if hasattr(self.env, "side"):  # unilateral surface: z only
            Ke, Be = np.diag([0, 0, self.env.Ke, 0, 0, 0]), np.diag([0, 0, self.env.Be, 0, 0, 0])
        Z, I = np.zeros((6, 6)), np.eye(6)
        A = np.block([[Z, I], [-Minv @ (lin.Gbar + Ke), -Minv @ (lin.Cbar + Be)]])
        B = np.vstack([Z, Minv @ lin.Dbar])
        J = self.kin.jacobian(x)
        C = np.vstack([np.hstack([I, Z]), np.hstack([Z, I]), np.hstack([J, Z]), np.hstack([Z, J]),
                       np.hstack([-Ke, -Be])])
        outputs = ([f"x_{a}" for a in AX] + [f"v_{a}" for a in AX] + [f"l{k}" for k in range(1, 7)]
                   + [f"ld{k}" for k in range(1, 7)] + [f"Fe_{a}" for a in AX])
        return ct.ss(A, B, C, np.zeros((30, 6)), inputs=[f"tau{k}" for k in range(1, 7)],
                     outputs=outputs, states=[f"x_{a}" for a in AX] + [f"v_{a}" for a in AX],
                     name="plant")

    def _static_gain(self, X) -> np.ndarray:
        """d tau / d(measurement) for Eq. 9 (x, x_dot, Fe) or Eq. 10 (l, ld, Fe): 6 x 30."""
        D = np.zeros((6, 30))
        if isinstance(self.law, Eq10LinearLaw) and not self.eq13:
            g = self.law.gains
            D[:, 18:24], D[:, 24:30], D[:, 12:18] = g.Kv, g.Kf - g.Dbar_inv, g.Kp
            return D
        x, v = X[:6], X[6:12]
        Fe = self.env.wrench(x, v)
        h = FD_STEP
        for k in range(6):
            e = np.zeros(6)
            e[k] = h
            for col, (plus, minus) in ((k, ((perturb_pose(x, e), v, Fe), (perturb_pose(x, -e), v, Fe))),
                                       (6 + k, ((x, v + e, Fe), (x, v - e, Fe))),
                                       (24 + k, ((x, v, Fe + e * 1e3), (x, v, Fe - e * 1e3)))):
                scale = 1e3 if col >= 24 else 1.0
                tp = self.law(PoseMeasurement(0.0, np.zeros(6), np.zeros(6), plus[2], plus[0], plus[1]))
                tm = self.law(PoseMeasurement(0.0, np.zeros(6), np.zeros(6), minus[2], minus[0], minus[1]))
                D[:, col] = (tp - tm) / (2 * h * scale)
        return D

    def _eq13_terms(self, X):
        """Gain-independent pieces of Eq. 13's linearization at the equilibrium ``X``:
        ``Kp_hat*`` (Eq. 14 at ``Kx_hat*``) and ``TK = d tau / d Kx_hat = -Kf diag(J^-1 dl*)``."""
        law, g = self.law, self.law.gains
        x, v0 = X[:6], np.zeros(6)
        dl = self.kin.leg_lengths(x) - law.l0
        Fe = self.env.wrench(x, v0)
        _, _, Kx_hat = law.output(LegMeasurement(0.0, law.l0 + dl, v0, Fe), np.zeros(6),
                                  self._split(X)[2])
        return stiffness_gain(g.P, g.Kf, g.J_inv, Kx_hat), -g.Kf @ np.diag(g.J_inv @ dl)

    def feedback_integrals(self, KI: np.ndarray, GI: np.ndarray | None = None) -> np.ndarray:
        """Axes whose integral feeds back at the equilibrium (``KI``: d tau / d z, 6 x 6).

        ``Kx_hat_i`` multiplies the deflection ``(J^-1 dl*)_i``; on an axis without
        deflection its integral moves nothing: in the linear loop it would be a pole at 0
        that no other state sees (its value settles as the error decays). Such integrals
        are held at their equilibrium value and left out of the linear loop.
        """
        iz = self.iz if GI is None else np.flatnonzero(GI != 0.0)
        norms = np.linalg.norm(KI[:, iz], axis=0)
        scale = norms.max() if len(norms) else 0.0
        return iz[norms > FEEDBACK_THRESHOLD * scale] if scale > 0 else iz[:0]

    def _controller_ss(self, X, tau, period: float | None, terms=None, gains=None) -> ct.StateSpace:
        """The linear controller; for Eq. 13, ``terms`` (:meth:`_eq13_terms`) and ``gains``
        ``(Gp, GI)`` may be given to sweep the gains about one equilibrium."""
        meas = ([f"x_{a}" for a in AX] + [f"v_{a}" for a in AX] + [f"l{k}" for k in range(1, 7)]
                + [f"ld{k}" for k in range(1, 7)] + [f"Fe_{a}" for a in AX])
        outs = [f"tau{k}" for k in range(1, 7)]
        dt = 0 if period is None else period
        if not self.eq13:
            return ct.ss([], [], [], self._static_gain(X), inputs=meas, outputs=outs, dt=dt,
                         name="controller")
        law, g = self.law, self.law.gains
        Kp_hat, TK = self._eq13_terms(X) if terms is None else terms
        Gp, GI = (law.vs.Gp, law.vs.GI) if gains is None else gains
        Kx0 = self.case.impedance.Kx
        KG, KI = TK @ np.diag(Kx0 * Gp), TK @ np.diag(Kx0 * GI)
        iz = self.feedback_integrals(KI, GI)
        KI = KI[:, iz]
        nz = len(iz)
        Sl, Sld, SF = np.zeros((6, 30)), np.zeros((6, 30)), np.zeros((6, 30))
        Sl[:, 12:18], Sld[:, 18:24], SF[:, 24:30] = np.eye(6), np.eye(6), np.eye(6)
        E_y = law.Bl @ Sld + law.Kl @ Sl - law.JinvT @ SF  # de/dy without the ldd term
        T_y = Kp_hat @ Sl + g.Kv @ Sld + (g.Kf - g.Dbar_inv) @ SF  # dtau/dy at fixed Kx_hat
        Pz = np.eye(6)[iz]  # picks the integrated axes that feed back
        if period is None:  # continuous: ldd = wc (ld - r), z_dot = e, r_dot = wc (ld - r)
            wc = self.wc
            E_r = -wc * law.Ml
            E_y = E_y + wc * law.Ml @ Sld
            A = np.block([[np.zeros((nz, nz)), Pz @ E_r], [np.zeros((6, nz)), -wc * np.eye(6)]])
            B = np.vstack([Pz @ E_y, wc * Sld])
            C = np.hstack([KI, KG @ E_r])
            D = T_y + KG @ E_y
            names = [f"z_{AX[i]}" for i in iz] + [f"r{k}" for k in range(1, 7)]
            return ct.ss(A, B, C, D, inputs=meas, outputs=outs, states=names, name="controller")
        # discrete, as the simulator runs it: states [z_{k-1}, ld_{k-1}, ldd_{k-1}]
        b0, b1, a1 = law._b[0], law._b[1], law._a[1]
        T = period
        # ldd_k = b0 ld_k + b1 ld_{k-1} - a1 ldd_{k-1}
        L_y, L_p, L_q = b0 * Sld, b1 * np.eye(6), -a1 * np.eye(6)
        e_y, e_p, e_q = E_y + law.Ml @ L_y, law.Ml @ L_p, law.Ml @ L_q
        # z_k = z_{k-1} + T e_k (integrated axes); tau_k = T_y y + KG e_k + KI z_k
        A = np.block([[np.eye(nz), T * Pz @ e_p, T * Pz @ e_q],
                      [np.zeros((6, nz)), np.zeros((6, 6)), np.zeros((6, 6))],
                      [np.zeros((6, nz)), L_p, L_q]])
        B = np.vstack([T * Pz @ e_y, Sld, L_y])
        C = np.hstack([KI, KG @ e_p + T * KI @ Pz @ e_p, KG @ e_q + T * KI @ Pz @ e_q])
        D = T_y + KG @ e_y + T * KI @ Pz @ e_y
        names = ([f"z_{AX[i]}" for i in iz] + [f"ldp{k}" for k in range(1, 7)]
                 + [f"lddp{k}" for k in range(1, 7)])
        return ct.ss(A, B, C, D, inputs=meas, outputs=outs, states=names, dt=T, name="controller")

    def linearize(self, X: np.ndarray | None = None) -> LinearLoop:
        """The linear closed loop about the equilibrium (found if ``X`` is not given)."""
        X = self.equilibrium() if X is None else X
        tau, Fe, _ = self.control(X)
        plant = self._plant_ss(X, tau, Fe)
        period = None if self.case.control_rate is None else self.case.dt * samples_per_period(self.case)
        loops = []
        for T in (None, period) if period is not None else (None,):
            p = plant if T is None else ct.sample_system(plant, T, method="zoh", name="plant")
            c = self._controller_ss(X, tau, T)
            loops.append(ct.interconnect([p, c], inplist=[], outlist=list(p.output_labels),
                                         name=f"{self.case.name} closed loop"))
        return LinearLoop(self.case, X, tau, loops[0], loops[1] if len(loops) > 1 else None, period)


def linear_verdict(case: Case, sm: StewartModel) -> StabilityVerdict:
    """The stability verdict of a case's loop as simulated (discrete if sampled)."""
    return ClosedLoop(case, sm).linearize().verdict()


def _sampled_period(case: Case) -> float | None:
    return None if case.control_rate is None else case.dt * samples_per_period(case)


class GainSweep:
    """Linear verdicts of one Eq. 13 case for many gains ``(Gp, GI)``, fast.

    With an integral gain on every axis the equilibrium does not depend on the gains (the
    impedance error is zero there and ``Kx_hat*`` solves the statics), so the plant's
    linearization (continuous and sampled) and the gain-independent pieces of the law are
    computed once; each gain pair then costs two ``control.feedback`` closures and their
    poles. ``ClosedLoop.linearize`` (``control.interconnect``) gives the same poles.
    """

    def __init__(self, loop: ClosedLoop):
        if not loop.eq13 or np.any(loop.law.vs.GI == 0.0):
            raise StewartPinError(f"case {loop.case.name}: a gain sweep needs Eq. 13 with an "
                                  "integral gain on every axis")
        self.loop = loop
        self.X = loop.equilibrium()
        self.tau, Fe, _ = loop.control(self.X)
        self.plant = loop._plant_ss(self.X, self.tau, Fe)
        self.period = _sampled_period(loop.case)
        self.plant_d = (ct.sample_system(self.plant, self.period, method="zoh")
                        if self.period is not None else None)
        self.terms = loop._eq13_terms(self.X)

    def verdicts(self, Gp, GI) -> tuple[StabilityVerdict, StabilityVerdict | None]:
        """Continuous verdict and, if sampled, the discrete one, for gains ``Gp``, ``GI``."""
        gains = (np.broadcast_to(np.asarray(Gp, float), (6,)), np.broadcast_to(np.asarray(GI, float), (6,)))
        cont = verdict(ct.feedback(self.plant, self.loop._controller_ss(
            self.X, self.tau, None, self.terms, gains), sign=1))
        if self.plant_d is None:
            return cont, None
        disc = verdict(ct.feedback(self.plant_d, self.loop._controller_ss(
            self.X, self.tau, self.period, self.terms, gains), sign=1))
        return cont, disc


def stability_row(case: Case, cont: StabilityVerdict, disc: StabilityVerdict | None) -> dict:
    """One row of ``stability.csv``: the loop as simulated, and its continuous version."""
    main = disc if disc is not None else cont
    return {"case": case.name, "law": case.law, "params": case.params_name, "model": main.model,
            "max_real_pole": main.max_real_pole, "min_damping_ratio": main.min_damping_ratio,
            "stable": main.stable, "max_real_pole_continuous": cont.max_real_pole,
            "min_damping_ratio_continuous": cont.min_damping_ratio,
            "stable_continuous": cont.stable}


def pole_rows(case: Case, v: StabilityVerdict) -> list[dict]:
    """Every pole of a verdict, one row each (``poles.csv``)."""
    return [{"case": case.name, "model": v.model, "real": float(p.real), "imag": float(p.imag),
             "wn": float(w), "zeta": float(z)} for p, w, z in
            zip(sorted(v.poles, key=lambda p: (p.real, p.imag)), *_wz(v))]


def _wz(v: StabilityVerdict):
    order = np.lexsort((v.poles.imag, v.poles.real))
    wn = np.abs(v.poles)[order]
    zeta = np.where(wn > 0, -v.poles.real[order] / np.where(wn > 0, wn, 1.0), -np.sign(v.poles.real[order]))
    return wn, zeta


def stability_tables(cases, sm: StewartModel):
    """``(stability, poles)`` DataFrames for every case; a case without equilibrium or
    linear model gets a row with ``stable = False`` and the reason."""
    import pandas as pd

    rows, poles = [], []
    for case in cases:
        try:
            cont, disc = ClosedLoop(case, sm).linearize().verdicts()
        except (StewartPinError, np.linalg.LinAlgError, ValueError, FloatingPointError) as err:
            rows.append({"case": case.name, "law": case.law, "params": case.params_name,
                         "model": "none", "max_real_pole": np.nan, "min_damping_ratio": np.nan,
                         "stable": False, "reason": str(err)})
            continue
        rows.append({**stability_row(case, cont, disc), "reason": ""})
        poles += pole_rows(case, cont) + (pole_rows(case, disc) if disc is not None else [])
    return pd.DataFrame(rows), pd.DataFrame(poles)


def map_point_case(case: Case, platform_ratio: float, leg_ratio: float, gp_times_fd: float,
                   gi_times_fd: float) -> Case:
    """The Eq. 13 case at one point of a stability map: the controller's platform mass
    ``= platform_ratio x actual`` and both leg masses ``= leg_ratio x actual`` (the rest of
    its parameter set as in the case), ``Gp = gp_times_fd / |Fd|``, ``GI = gi_times_fd / |Fd|``."""
    import dataclasses

    from .laws import VaryingStiffnessGains
    from .parameters import ACTUAL

    Fd_norm = float(np.linalg.norm(case.Fd[:3]))
    base = case.params if case.params is not None else ACTUAL
    params = base.replace(platform_mass=ACTUAL.platform_mass * platform_ratio,
                          upper_leg_mass=ACTUAL.upper_leg_mass * leg_ratio,
                          lower_leg_mass=ACTUAL.lower_leg_mass * leg_ratio)
    gains = VaryingStiffnessGains(np.full(6, gp_times_fd / Fd_norm), np.full(6, gi_times_fd / Fd_norm),
                                  case.gains.acceleration, case.gains.cutoff_hz)
    return dataclasses.replace(case, params=params, gains=gains,
                               params_name=f"ratios {platform_ratio:g} {leg_ratio:g}")


def stability_map(case: Case, sm: StewartModel, platform_ratios, leg_ratios, gp_times_fd,
                  gi_times_fd, progress=None):
    """The stability map of an Eq. 13 case over estimate ratios and gains.

    Each grid point is the case with the controller's platform mass ``= ratio x actual``
    and both leg masses ``= leg ratio x actual`` (the rest of its parameter set as in the
    case), and ``Gp = gp_times_fd / |Fd|``, ``GI = gi_times_fd / |Fd|``. Returns a DataFrame,
    one row per point: the ratios and gains, the verdict of the loop as simulated
    (discrete if sampled) and of the continuous loop, and ``reason`` when a point has no
    equilibrium. ``progress(n)`` is called after each estimate with its number of points.
    """
    import pandas as pd

    if case.law != "eq13":
        raise StewartPinError(f"case {case.name}: the stability map sweeps Eq. 13's gains")
    Fd_norm = float(np.linalg.norm(case.Fd[:3]))
    gains = [(gp, gi) for gp in gp_times_fd for gi in gi_times_fd]
    rows = []
    for pr in platform_ratios:
        for lr in leg_ratios:
            point = {"platform_mass_ratio": pr, "leg_mass_ratio": lr}
            nonzero = [g for g in gains if g[1] != 0.0]
            sweep, reason = None, ""
            try:
                sweep = GainSweep(ClosedLoop(map_point_case(case, pr, lr, *(nonzero or gains)[0]), sm))
            except StewartPinError as err:
                reason = str(err)
            for gp, gi in gains:
                row = {**point, "gp_times_fd": gp, "gi_times_fd": gi, "Gp": gp / Fd_norm,
                       "GI": gi / Fd_norm}
                try:
                    if sweep is None and gi != 0.0:
                        raise StewartPinError(reason)
                    if sweep is None or gi == 0.0:
                        cont, disc = ClosedLoop(map_point_case(case, pr, lr, gp, gi), sm).linearize().verdicts()
                    else:
                        cont, disc = sweep.verdicts(gp / Fd_norm, gi / Fd_norm)
                    r = stability_row(case, cont, disc)
                    row.update({k: r[k] for k in ("model", "max_real_pole", "min_damping_ratio",
                                                  "stable", "max_real_pole_continuous",
                                                  "stable_continuous")}, reason="")
                except StewartPinError as err:
                    row.update(model="none", max_real_pole=np.nan, min_damping_ratio=np.nan,
                               stable=False, max_real_pole_continuous=np.nan,
                               stable_continuous=False, reason=str(err))
                rows.append(row)
            if progress is not None:
                progress(len(gains))
    return pd.DataFrame(rows)


SETTLED_MOTION = 1e-4
"""A run has settled when its tip moves less than this (m, and rad for the rotation) over
its last 10 %."""


def simulated_outcome(case: Case, sm: StewartModel) -> tuple[bool, str]:
    """Run the case (the nonlinear closed loop from its start) and say whether it settled:
    ended ok and the tip moved less than :data:`SETTLED_MOTION` over the last 10 %."""
    from .simulation import run_case

    r = run_case(case, sm)
    if r.status != "ok":
        return False, r.reason
    tail = r.data.iloc[int(0.9 * len(r.data)):]
    motion = float(np.abs(tail[["x", "y", "z", "rx", "ry", "rz"]].values - tail[["x", "y", "z", "rx", "ry", "rz"]].values[-1]).max())
    if motion >= SETTLED_MOTION:
        return False, f"still moving: {motion:.2e} (m or rad) over the last 10 % of the run"
    return True, ""


def map_agreement(case: Case, sm: StewartModel, grid, n: int, seed: int = 0,
                  duration: float | None = None, progress=None):
    """Simulate ``n`` points of a stability map (drawn without replacement, seeded) and
    compare: linear verdict ``stable`` against the simulation ``settled``."""
    import dataclasses

    rng = np.random.default_rng(seed)
    picks = np.sort(rng.choice(len(grid), size=min(n, len(grid)), replace=False))
    out = grid.iloc[picks].copy()
    settled, why = [], []
    for _, row in out.iterrows():
        c = map_point_case(case, row.platform_mass_ratio, row.leg_mass_ratio, row.gp_times_fd,
                           row.gi_times_fd)
        c = dataclasses.replace(c, duration=case.duration if duration is None else duration)
        ok, reason = simulated_outcome(c, sm)
        settled.append(ok)
        why.append(reason)
        if progress is not None:
            progress(1)
    out["simulation_settled"] = settled
    out["simulation_reason"] = why
    out["agree"] = out["stable"].astype(bool) == out["simulation_settled"]
    return out
