"""Closed-loop simulation: the plant with the actual parameters, a controller with its own.

A :class:`Case` is one run: a law, the parameter set the controller computes with, the
environment, the desired wrench, the duration and the rates. :func:`simulate` is the
Python loop (the reference; :func:`stewart_pin.simulation.dispatch.run_case` chooses it or a
compiled kernel): it builds the plant (always the loaded, actual model), the controller
(from ``apply_parameters`` of the case's estimates, or the actual model for ``"exact"``),
and the sensors, then steps:

* at each control sample ``t_k`` (default 1 kHz) the sensors read the true ``l``,
  ``l_dot``, ``Fe`` (and ``x``, ``x_dot`` for Eq. 9), the law computes ``tau_k``;
* the plant integrates over the sample period with ``tau_k`` held (zero-order hold), the
  environment's wrench evaluated at every Runge-Kutta stage. ``control_rate=None`` is the
  continuous mode: the law is evaluated at every integrator step.

The time series (one row per sample, :data:`COLUMNS`) holds the state, the leg forces, the
contact wrench, the stiffness diagonal the law used (``Kx`` for Eq. 9 and Eq. 10,
``Kx_hat`` for Eq. 13), and the impedance error: the residual of Eq. 4 in world axes,
``Mx x_dd + Bx x_dot + Kx (x - x0) - (Fe - Fd)``, from the plant's true acceleration (zero
when the impedance model is followed). A run that leaves the valid region (non-finite
state, a leg out of its stroke, closure drift, a near-singular Jacobian, a controller that
fails) ends with a status and a reason (the texts below, each written once); the rows
computed until then are kept.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import cast

import numpy as np
import pandas as pd

from stewart_pin import columns
from stewart_pin.control.believed import believed_model
from stewart_pin.control.integral import IntegralGains
from stewart_pin.control.laws import ImpedanceModel, Law, diag6
from stewart_pin.control.plugin import law_entry as plugin_law_entry
from stewart_pin.control.registry import LAW_REGISTRY, LawSettings, class_key, law_entry
from stewart_pin.control.sensing import SensingSettings, SensorNoise, Sensors
from stewart_pin.control.varying_stiffness import VaryingStiffnessGains
from stewart_pin.defaults import DEFAULTS
from stewart_pin.errors import PluginError, StewartPinError
from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.groups import Estimates
from stewart_pin.model.loading import StewartModel
from stewart_pin.model.plant import Plant, PlantStop, rest_state, stop_reason
from stewart_pin.model.source import is_paper_model
from stewart_pin.simulation.actuation import ActuationSettings, Actuators, SignalState, effort_limits
from stewart_pin.simulation.environment import (
    Environment,
    SpringDamper,
    advance_environment,
    believed_environment,
    environment_wrench,
    initial_environment_state,
)
from stewart_pin.simulation.environment_plugin import EnvironmentPluginError

LAW_LABELS = {name: entry.label for name, entry in LAW_REGISTRY.items()}
"""The laws a case may name (:data:`~stewart_pin.control.registry.LAW_REGISTRY`), and how tables
and figures label them."""
LAWS = tuple(LAW_LABELS)
KERNELS = ("python", "pinocchio", "taskspace")
"""How a case is simulated: the Python reference (:func:`simulate`), the compiled loop on
``pinocchio::constraintDynamics``, or the compiled task-space loop (:mod:`stewart_pin.simulation.kernel`;
:mod:`stewart_pin.simulation.dispatch` chooses)."""
DEFAULT_KERNEL: str = DEFAULTS["study"]["kernel"]
"""The kernel a case runs on unless it says otherwise (the compiled constraintDynamics loop:
the Python one's results to ~1e-12, many times faster)."""
STATUSES = {
    "ok": "the run reached its duration",
    "diverged": "the state or the leg forces are no longer finite",
    "out_of_reach": "a leg left its stroke or a universal joint its limits",
    "closure_drift": "the closure residual exceeded the plant's bound",
    "singular": "the leg Jacobian became near-singular",
    "controller_failed": "the law raised an error",
}
"""How a run ends (``CaseResult.status``), with what each status means."""
SINGULAR_CONDITION = 1e6
"""A leg Jacobian with a larger condition number stops the run as singular."""

SINGULAR = f"leg Jacobian condition number above {SINGULAR_CONDITION:g}"
"""The reason of a run stopped by a near-singular leg Jacobian (``singular``)."""
TAU_NOT_FINITE = "leg forces are no longer finite"
"""The reason of a run whose law gave non-finite leg forces (``diverged``)."""
ROW_NOT_FINITE = "a logged value is no longer finite"
"""The reason of a run with a non-finite value in its log (``diverged``)."""
OUT_OF_REACH = STATUSES["out_of_reach"]
"""The reason of a run out of reach when the leg or joint is not known (the plant names it)."""


def controller_failed_text(err: object) -> str:
    """The reason of a run whose law raised ``err`` (``controller_failed``)."""
    return f"controller: {err}"

COLUMNS = columns.COLUMNS
"""Columns of a case's time series, each name ending with its unit (:mod:`~stewart_pin.columns`)."""


@dataclass(frozen=True)
class Case:
    """One closed-loop run. ``params=None`` means the controller knows the exact model.

    ``group`` names the set of cases it belongs to in its study (``"main"``: the paper's
    figures); ``may_fail`` marks a case expected to leave the valid region (its failure is
    reported, but does not make the command's exit code 3); ``reference`` names the case its
    RMS force difference is taken against (default: the study's reference); ``kernel``
    which implementation simulates it (:data:`KERNELS`); ``x_start = None`` starts at rest
    at the model's nominal pose; ``integral`` holds the settings of the integral laws
    (``eq10_integral``, ``eq9_integral``; their defaults if not given, ``None`` for the other
    laws). ``law`` is a registered name or a law of one's own (a class, ``FILE.py:CLASS``,
    ``package.module:CLASS`` or an installed plug-in's name, :mod:`stewart_pin.control.plugin`;
    a class is kept as its name ``module:class``), ``law_options`` the keyword options its
    class is built with. The defaults are the study format's (:data:`stewart_pin.defaults.DEFAULTS`)."""

    name: str
    law: str
    impedance: ImpedanceModel
    environment: Environment
    Fd: np.ndarray
    duration: float
    params_name: str = "exact"
    params: Estimates | None = None
    dt: float = DEFAULTS["study"]["dt"]
    control_rate: float | None = DEFAULTS["study"]["control_rate"]
    gains: VaryingStiffnessGains | None = None
    noise: SensorNoise = field(default_factory=SensorNoise)
    seed: int = DEFAULTS["sensing"]["seed"]
    x_start: np.ndarray | None = None
    group: str = DEFAULTS["case"]["group"]
    may_fail: bool = DEFAULTS["case"]["may_fail"]
    reference: str | None = None
    kernel: str = DEFAULT_KERNEL
    integral: IntegralGains | None = None
    law_options: dict = field(default_factory=dict)
    sensing: SensingSettings = field(default_factory=SensingSettings)
    actuation: ActuationSettings = field(default_factory=ActuationSettings)

    @property
    def signals_on(self) -> bool:
        """True when a sensing or actuation model is on: the time series then has the
        measured wrench and the applied leg forces (:data:`~stewart_pin.columns.SIGNAL_COLUMNS`)."""
        return self.sensing.any or self.actuation.any

    @property
    def period(self) -> float:
        """The control period (s): the sample time of the law, one integrator step in
        continuous mode (``control_rate = None``)."""
        return self.dt * samples_per_period(self)

    @classmethod
    def make(cls, law: str, Fd, duration: float = DEFAULTS["study"]["duration"], *,
             name: str | None = None,
             impedance: ImpedanceModel | None = None, environment: Environment | None = None,
             params: Estimates | None = None, params_name: str | None = None,
             gains=None, model: StewartModel | None = None, **options) -> "Case":
        """A case from plain numbers, the study format's defaults
        (:data:`stewart_pin.defaults.DEFAULTS`, the paper's settings) for what is not given:
        the same case as a study file with the same keys.

        Parameters
        ----------
        law : str or class
            The control law: a registered name (``"eq9"``, ``"eq10"``, ``"eq13"``, ``"eq9_fk"``,
            ``"eq10_integral"``, ``"eq9_integral"``,
            :data:`~stewart_pin.control.registry.LAW_REGISTRY`) or a law of one's own: its
            class, ``"FILE.py:CLASS"`` (relative to the working directory),
            ``"package.module:CLASS"`` or an installed plug-in's name
            (:mod:`stewart_pin.control.plugin`).
        Fd : sequence of 6 floats
            The desired wrench (the environment's wrench on the tip, N and N m).
        duration : float
            Simulated time (s).
        impedance, environment : optional
            Default ``ImpedanceModel.make()`` (Mx 50, Bx 1000, Kx 5000: the paper's, for
            the paper's manipulator only) and ``SpringDamper.make(model=model)`` (Ke 1e5,
            Be 50, at the model's home).
        model : StewartModel, optional
            The plant the case runs on, whose home the environment's default rest pose is
            (the paper's nominal pose without it). A model other than the paper's needs
            ``impedance``.
        params : StewartParameters, optional
            What the controller believes (default: the exact model).
        gains : VaryingStiffnessGains or (Gp, GI), optional
            Eq. 13's gains; each a number (every axis) or six.
        **options
            ``integral``: the integral laws'
            :class:`~stewart_pin.control.integral.IntegralGains`, or its ``rho`` alone.
            Any other :class:`Case` field (``dt``, ``control_rate``, ``noise``, ``seed``,
            ``x_start``, ``group``, ``may_fail``); ``law_options``: the keyword options of a
            law of one's own.
        """
        if gains is not None and not isinstance(gains, VaryingStiffnessGains):
            gains = VaryingStiffnessGains(*gains)
        if impedance is None and model is not None and not is_paper_model(model):
            raise StewartPinError(f"case {name or law}: a model other than the paper's needs an "
                                  "impedance (the paper's 50, 1000, 5000 suit its 68 kg platform)")
        if isinstance(law, type):
            name = name or law.__name__
        if options.get("integral") is not None and not isinstance(options["integral"], IntegralGains):
            options["integral"] = IntegralGains(options["integral"])
        return cls(name or law, law, impedance or ImpedanceModel.make(),
                   environment or SpringDamper.make(model=model), Fd, duration,
                   params_name or ("exact" if params is None else "estimates"), params,
                   gains=gains, **options)

    def __post_init__(self):
        object.__setattr__(self, "Fd", np.array(self.Fd, float))
        if self.Fd.shape != (6,):
            raise StewartPinError(f"case {self.name}: Fd must be 6 numbers")
        if self.x_start is not None:
            object.__setattr__(self, "x_start", np.array(self.x_start, float))
        if self.kernel not in KERNELS:
            raise StewartPinError(f"case {self.name}: unknown kernel {self.kernel!r} (one of {', '.join(KERNELS)})")
        try:
            entry = plugin_law_entry(self.law)  # a law of one's own is loaded when first named
        except StewartPinError as err:
            raise StewartPinError(f"case {self.name}: {err}") from None
        if isinstance(self.law, type):
            object.__setattr__(self, "law", class_key(self.law))
        if self.law_options and entry.source is None:
            raise StewartPinError(f"case {self.name}: options apply only to a law of one's own "
                                  f"({entry.label} takes its settings from the study's sections)")
        object.__setattr__(self, "law_options", dict(self.law_options))
        if entry.needs_gains and self.gains is None:
            raise StewartPinError(f"case {self.name}: {entry.label} needs Gp and GI")
        if entry.needs_integral and self.integral is None:
            object.__setattr__(self, "integral", IntegralGains())
        if not self.duration > 0 or not self.dt > 0:
            raise StewartPinError(f"case {self.name}: duration and dt must be positive")
        problem = None
        if self.signals_on:  # a control period that is not whole steps is refused by its readers
            try:
                period = self.period
            except StewartPinError:
                period = self.dt
            problem = self.sensing.problem(period) or self.actuation.problem()
            if not problem and self.sensing.delay_samples and self.control_rate is None:
                problem = ("delay_samples needs a sampled control (control_rate in Hz): a delay of "
                           "integrator steps has no linear model in the continuous loop")
        if problem:
            raise StewartPinError(f"case {self.name}: {problem}")


@dataclass
class CaseResult:
    """The outcome of one case: time series, status (``ok`` or why it stopped), timing."""

    case: Case
    data: pd.DataFrame
    status: str = "ok"
    reason: str = ""
    wall_time_s: float = 0.0
    signals: SignalState | None = None  # the sensing and actuation state before the last sample


def samples_per_period(case: Case) -> int:
    """Integrator steps per control sample (1 in continuous mode)."""
    if case.control_rate is None:
        return 1
    ratio = 1.0 / (case.control_rate * case.dt)
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise StewartPinError(f"case {case.name}: the control period 1/{case.control_rate:g} s "
                              f"is not a whole number of integrator steps of {case.dt:g} s")
    return n


def reading_offsets(case: Case) -> np.ndarray | None:
    r"""The constant offsets ``b`` (m) of the leg-length readings the case's law receives.

    They are a kinematic error of the controller's model
    (``StewartParameters.leg_length_offsets`` of ``case.params``): the law reads
    ``l_i + b_i`` where leg ``i`` is ``l_i`` long; the plant is not changed. Eq. 10 then
    computes ``Kp (l + b - l0)``, the same as a zero ``l0 - b``; Eq. 13 reads ``dl = l + b -
    l0`` in its error (Eq. 11); Eq. 9 on forward kinematics estimates the pose from ``l + b``.
    Eq. 9 with the pose measured does not read leg lengths: its results do not change.
    ``None`` for the exact model or when every offset is zero (the readings are then
    computed exactly as without offsets).
    """
    if case.params is None:
        return None
    b = np.asarray(case.params.leg_length_offsets, float)
    return b if np.any(b) else None


def believed_dynamics(case: Case, sm: StewartModel) -> TaskSpaceDynamics:
    """The dynamics the case's controller believes: ``sm`` with the case's parameter set (a
    new object, of the model made once per parameter set,
    :func:`~stewart_pin.control.believed.believed_model`)."""
    return TaskSpaceDynamics(believed_model(sm, case.params))


def build_controller(case: Case, sm: StewartModel, believed: TaskSpaceDynamics | None = None) -> Law:
    """The case's law, computed with the case's parameter set (not the plant's), built by its
    entry of :data:`~stewart_pin.control.registry.LAW_REGISTRY`.

    ``believed``: :func:`believed_dynamics` of the case if already made (the laws of one
    Monte Carlo trial share one parameter set, hence one model and one Eq. 3 linearization).
    """
    dyn = believed_dynamics(case, sm) if believed is None else believed
    entry = law_entry(case.law)
    settings = LawSettings(case.impedance, case.Fd, case.gains if entry.needs_gains else None,
                           case.period if entry.needs_period else None)
    if entry.source is not None:  # a law of one's own: its options and the believed environment
        settings = dataclasses.replace(settings, options=case.law_options,
                                       environment=believed_environment(case.environment))
    if entry.needs_integral:
        env = believed_environment(case.environment)  # the design reads what it believes
        K, B = env.linearize(env.xe, np.zeros(6))
        settings = dataclasses.replace(settings, integral=case.integral, contact=(np.diag(K), np.diag(B)))
    return entry.build(dyn, settings)


def simulate(case: Case, sm: StewartModel, plant: Plant | None = None, progress=None,
             y0: np.ndarray | None = None, state0=None, controller: Law | None = None,
             signals0: SignalState | None = None, env_state0: np.ndarray | None = None) -> CaseResult:
    """Simulate one case on the actual model ``sm`` in Python (the reference of the compiled
    kernels); never raises for a diverging run.

    ``plant``: a :class:`~stewart_pin.model.plant.Plant` of ``sm`` to reuse (if its step is the
    case's). ``progress``, if given, is called with the number of samples done since its
    last call. ``y0`` (``[x; x_dot]``) and ``state0`` (a state of the case's law, e.g. Eq. 13's
    with an integral of the impedance error) start the run elsewhere than at rest at
    ``x_start`` with the law's initial state. ``controller``: the case's law already built by
    :func:`build_controller` (laws keep no state between calls, so it can be shared).
    ``signals0``: the state of the sensing and actuation chain to start from
    (:mod:`~stewart_pin.simulation.actuation`); ``CaseResult.signals`` is the state before
    its last sample, so a run from that sample's ``[x, x_dot]`` and the law's state there,
    with these signals, continues the run exactly.
    ``env_state0``: the environment's state to start from (a plane's friction anchor,
    :class:`~stewart_pin.simulation.environment.Plane`; default its ``initial_state()``),
    advanced once per integrator step and held over its Runge-Kutta stages.
    """
    started = time.perf_counter()
    per = samples_per_period(case)
    plant = plant if plant is not None and plant.dt == case.dt else Plant(sm, dt=case.dt)
    kin = plant.kin
    law = build_controller(case, sm) if controller is None else controller
    state = law.initial_state() if state0 is None else state0
    # sensing and actuation (off by default): the measured wrench, the applied leg forces
    sig0 = SignalState() if signals0 is None else signals0
    sensors = Sensors(case.noise, case.seed, with_pose=law.needs_pose,
                      leg_length_offsets=reading_offsets(case), sensing=case.sensing,
                      period=case.period, force_filter0=sig0.force_filter)
    actuators = Actuators(case.sensing, case.actuation, case.period,
                          effort_limits(sm) if case.actuation.saturate else None, sig0)
    width = len(COLUMNS) + (len(columns.SIGNAL_COLUMNS) if case.signals_on else 0)
    env = case.environment
    x0 = kin.x0
    Fd = diag6(case.Fd)
    imp = case.impedance
    n = int(round(case.duration / (case.dt * per)))
    rows = np.full((n + 1, width), np.nan)
    y = rest_state(x0 if case.x_start is None else case.x_start) if y0 is None else np.array(y0, float)
    ldd_true = np.zeros(6)  # the platform starts at rest
    status, reason, k, now = "ok", "", 0, 0.0
    signals = sig0
    env_state = initial_environment_state(env) if env_state0 is None else np.array(env_state0, float)
    wrench_of = lambda s: environment_wrench(env, s[:6], s[6:], env_state)  # noqa: E731
    try:
        for k in range(n + 1):
            t = now = k * per * case.dt
            x, xd = y[:6], y[6:]
            Fe = wrench_of(y)
            J = kin.jacobian(x)
            if np.linalg.cond(J) > SINGULAR_CONDITION:
                raise PlantStop("singular", SINGULAR)
            l, ld = kin.leg_lengths(x), J @ xd
            signals = SignalState(sensors.force_filter, actuators.line, actuators.last)
            try:
                m = sensors.measure(t, l, ld, Fe, x, xd)
                state, tau = law.step(state, m, ldd_true)
            except PluginError:  # a law of one's own that fails: a one-line error, not a status
                raise
            except (StewartPinError, np.linalg.LinAlgError, FloatingPointError, ValueError) as err:
                raise PlantStop("controller_failed", controller_failed_text(err)) from None
            if not np.all(np.isfinite(tau)):
                raise PlantStop("diverged", TAU_NOT_FINITE)
            tau_cmd, tau = tau, actuators.apply(tau)  # the commanded, the applied forces
            k1 = plant.derivative(y, tau, Fe)  # its acceleration part is the true x_dd
            row = np.concatenate([[t], x, xd, l, ld, tau_cmd, Fe, law.stiffness(state),
                                  imp.residual(x - x0, xd, k1[6:], Fe - Fd)]
                                 + ([m.Fe, tau] if case.signals_on else []))
            if not np.all(np.isfinite(row)):
                raise PlantStop("diverged", ROW_NOT_FINITE)
            rows[k] = row
            if k == n:
                break
            for j in range(per):
                now = t + j * case.dt  # (an environment of one's own that fails: named with it)
                y = plant.step(y, tau, wrench_of, k1=k1 if j == 0 else None)
                plant.check(y, closures=(k * per + j) % plant.closure_check_every == 0)
                env_state = advance_environment(env, env_state, y[:6], y[6:])
            if law.needs_true_acceleration:
                xn, xdn = y[:6], y[6:]
                acc = plant.tip_acceleration(xn, xdn, tau, wrench_of(y))
                ldd_true = cast(np.ndarray, kin.motion(xn, xdn, acc).a)[plant.iv_legs]
            if progress is not None:
                progress(1)
    except EnvironmentPluginError as err:
        raise err.at(now) from None
    except PlantStop as stop:
        status, reason = stop.status, stop_reason(k * per * case.dt, str(stop))
    filled = rows[~np.isnan(rows[:, 0])]
    return CaseResult(case, timeseries(filled), status, reason, time.perf_counter() - started, signals)


_COLUMN_INDEX: pd.Index | None = None


def timeseries(rows: np.ndarray) -> pd.DataFrame:
    """A case's time series: ``rows`` (one per control sample) under :data:`COLUMNS` (and
    :data:`~stewart_pin.columns.SIGNAL_COLUMNS` when they are wider: a case with sensing or
    actuation). The
    column labels are one ``pd.Index`` made once and shared (an ``Index`` is immutable; made
    anew it cost about a quarter of a millisecond, some 1 % of a one-second compiled case)."""
    global _COLUMN_INDEX
    if rows.shape[1] != len(COLUMNS):
        return pd.DataFrame(rows, columns=COLUMNS + columns.SIGNAL_COLUMNS)
    if _COLUMN_INDEX is None:
        _COLUMN_INDEX = pd.Index(COLUMNS)
    return pd.DataFrame(rows, columns=_COLUMN_INDEX)
