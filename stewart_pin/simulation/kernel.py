r"""The compiled closed loop: one whole case in C++, Pinocchio still the physics.

:func:`run_case_compiled` takes the same :class:`~stewart_pin.simulation.case.Case` as
:func:`~stewart_pin.simulation.case.simulate` and returns the same
:class:`~stewart_pin.simulation.case.CaseResult` (same columns, status strings and reason texts);
:func:`run_cases_compiled` runs many cases on threads with the GIL released
(:mod:`stewart_pin.simulation.dispatch` chooses between them and the Python loop). Kernels
(:data:`KERNELS`):

``"python"``
    :func:`~stewart_pin.simulation.case.simulate`, the reference (the oracle of the tests), not here.
``"pinocchio"``
    the same loop in C++: closed-form inverse kinematics at every RK4 stage,
    ``pinocchio::constraintDynamics`` (``mu = 0``, exact, the settings of
    :class:`~stewart_pin.model.plant.Plant`), the environment at every stage, the plant's checks,
    the singular check per sample, the law at the control rate (zero-order hold) or at every
    step (continuous mode), Eq. 13's true leg accelerations; every law of
    :data:`~stewart_pin.simulation.case.LAWS` (Eq. 9 with the pose measured or on Newton's
    forward kinematics, Eq. 10, Eq. 13 in every reading of Eq. 12), and a law written in
    Python (kind ``"python"``: no twin; the C++ calls its step once per control sample,
    the GIL taken for that call only).
``"taskspace"``
    the same, the plant's acceleration from the task-space reduction (Eq. 1)
    ``M(x) x_dd = D(x) tau + Fe - C(x, x_d)`` with ``M = G^T M_t G`` (CRBA) and
    ``C = G^T rnea(q, v, gamma)`` as :mod:`stewart_pin.model.dynamics` computes them.

What crosses to C++ is constant: the model (:func:`~stewart_pin.model.compiled.robot_spec`:
``pin.Model.saveToBinary``'s bytes, the closures as (joint, placement) pairs read from
``sm.constraints``, the arrays of :class:`~stewart_pin.model.kinematics.Kinematics`), and each law's constant matrices
(each law's ``compiled_constants()``, :mod:`stewart_pin.control.registry`); a law of kind
``"python"`` sends instead its step, ``law.compiled_step(state0)``: a callable
``f(t, l, ld, Fe, x, xd)`` of the measured signals (float64 arrays of shape (6,), copies)
returning 12 float64 values, the six leg forces and the stiffness diagonal logged in the
``Kx_*`` columns, bound to a fresh copy of the law started at the case's start state (each
spec its own: the cases of a batch run on threads). An exception it raises leaves
:func:`run_case_compiled` and :func:`run_cases_compiled` as it is (same type and message), a
result of another shape is a ``TypeError``. An environment of one's own (kind
``"python"`` of ``_kernel.EnvironmentKind``) sends its two callables likewise, through its
``compiled_constants()`` (:meth:`~stewart_pin.simulation.environment_plugin.PluginEnvironment.compiled_callables`:
``wrench`` at every Runge-Kutta stage, ``advance`` once per step), its state held in C++
(``Environment.external_state``); the one-line errors are the Python loop's. Sensor noise is
drawn here beforehand from the case's own seeded generator by
:func:`~stewart_pin.control.sensing.noise_draws`, the function
:class:`~stewart_pin.control.sensing.Sensors` draws with, so a noisy run sees the same noise.
The reason texts are the Python loop's and the plant's (each written once), chosen here from
the stop code the kernel reports.

The contract between the two sides is explicit: the kinds (``_kernel.LawKind``,
``Kernel``, ``EnvironmentKind``, ``StopCode``, ``LawFailureCode``) are C++ enums bound by
nanobind and read here by name; the shared constants (the log's column count and offsets,
the noise columns, the singular bound, the proximal settings) are checked once, when the
extension is loaded (:func:`check_contract`: a stale build is a one-line error); the rest
(step, drift bound, closure check period, Newton's settings) travels in each spec, which the
C++ validates (``ValueError`` naming the field).

The extension is loaded by :func:`stewart_pin.model.compiled.extension` (after
:mod:`pinocchio`, whose library it links to).
"""

from __future__ import annotations

import time
from typing import Any, Callable, Protocol, cast

import numpy as np

from stewart_pin import columns
from stewart_pin.control.laws import diag6
from stewart_pin.control.sensing import NOISE_SIGNALS, low_pass_pole, noise_draws
from stewart_pin.errors import KinematicsError, StewartPinError
from stewart_pin.model.compiled import extension, kept_robot_spec, robot_spec
from stewart_pin.model.kinematics import FK_MAX_ITER, FK_SINGULAR, Kinematics, forward_not_converged
from stewart_pin.model.loading import StewartModel
from stewart_pin.model.plant import (
    CLOSURE_CHECK_EVERY,
    DRIFT_BOUND,
    PROXIMAL_SETTINGS,
    STATE_NOT_FINITE,
    closure_drift_text,
    rest_state,
    stop_reason,
)
from stewart_pin.simulation.actuation import SignalState, effort_limits, lag_pole
from stewart_pin.simulation.case import (
    COLUMNS,
    KERNELS,
    OUT_OF_REACH,
    ROW_NOT_FINITE,
    SINGULAR,
    SINGULAR_CONDITION,
    TAU_NOT_FINITE,
    Case,
    CaseResult,
    build_controller,
    controller_failed_text,
    reading_offsets,
    samples_per_period,
    timeseries,
)
from stewart_pin.simulation.environment import initial_environment_state

COMPILED_KERNELS = KERNELS[1:]
"""The kernels of this module (``_kernel.Kernel``'s names)."""
SINGULAR_MATRIX = "Singular matrix"
"""The text of ``numpy.linalg.LinAlgError`` for an exactly singular matrix (a law's solve)."""
PYTHON_KIND = "python"
"""The ``_kernel.LawKind`` of a law written in Python, called back once per control sample."""
_PYTHON_FIELDS = {"Kx": "Kx", "period": "T"}
"""The ``_kernel.LawConstants`` field of each value of a Python law's ``compiled_constants()``."""


class PythonLaw(Protocol):
    """What a law of kind :data:`PYTHON_KIND` has beyond :class:`~stewart_pin.control.laws.Law`."""

    def compiled_step(self, state: Any) -> Callable[..., np.ndarray]:
        """``f(t, l, ld, Fe, x, xd) -> 12 floats``, bound to a fresh copy of the law started at
        ``state``."""
        ...


def _extension():
    """The compiled module (:func:`~stewart_pin.model.compiled.extension`), its contract
    checked once, or a one-line error saying how to get it."""
    ext = extension()
    global _checked
    if not _checked:
        check_contract(ext)
        _checked = True
    return ext


_checked = False

COLUMN_GROUPS = {"time": columns.TIME, "pose": columns.POSE[0], "twist": columns.TWIST[0],
                 "leg_lengths": columns.LEG_LENGTHS[0], "leg_rates": columns.LEG_RATES[0],
                 "leg_forces": columns.LEG_FORCES[0], "wrench": columns.WRENCH[0],
                 "stiffness": columns.STIFFNESS[0], "impedance_error": columns.IMPEDANCE_ERROR[0],
                 "measured_wrench": columns.MEASURED_WRENCH[0], "applied_forces": columns.APPLIED_FORCES[0]}
"""The first column of each group of the log, by the names of ``_kernel.COLUMN_OFFSETS`` (the
last two: of :data:`~stewart_pin.columns.SIGNAL_COLUMNS`, logged after :data:`COLUMNS` when a
case has sensing or actuation)."""


def check_contract(ext) -> None:
    """Raise a one-line error if the compiled module ``ext`` was built from other sources
    than this Python code: its column count and offsets (:data:`COLUMN_GROUPS`), noise
    columns, singular bound, proximal settings and enums must be this side's."""
    expected = {
        "COLUMNS": len(COLUMNS),
        "COLUMN_OFFSETS": {group: (COLUMNS + columns.SIGNAL_COLUMNS).index(name)
                           for group, name in COLUMN_GROUPS.items()},
        "SIGNAL_COLUMNS": len(columns.SIGNAL_COLUMNS),
        "NOISE_COLUMNS": 6 * len(NOISE_SIGNALS),
        "SINGULAR_CONDITION": SINGULAR_CONDITION,
        "PROXIMAL_SETTINGS": tuple(PROXIMAL_SETTINGS),
        "Kernel": set(COMPILED_KERNELS),
        "EnvironmentKind": {"spring_damper", "unilateral", "plane", PYTHON_KIND},
        "StopCode": set(_STOPS) | {"none"},
        "LawFailureCode": set(_FAILURES) | {"none"},
    }
    for name, want in expected.items():
        got = getattr(ext, name, None)
        if isinstance(want, set) and got is not None:
            got = set(got.__members__)
        elif isinstance(want, tuple) and got is not None:
            got = tuple(got)
        if got != want:
            raise StewartPinError(f"the compiled kernel is stale: its {name} is {got!r}, this code's "
                                  f"{want!r}; rebuild it (pip install .)")
    # the built-in laws' kinds are checked where a law names its kind (law_constants)
    kinds = getattr(ext, "LawKind", None)
    got = None if kinds is None else set(kinds.__members__)
    if got is None or PYTHON_KIND not in got:
        raise StewartPinError(f"the compiled kernel is stale: its LawKind is {got!r}, without this code's "
                              f"{PYTHON_KIND!r}; rebuild it (pip install .)")


def _kernel_enum(kernel: str):
    """``_kernel.Kernel`` of a compiled kernel's name, or a one-line error."""
    if kernel not in COMPILED_KERNELS:
        raise StewartPinError(f"unknown kernel {kernel!r} (the compiled ones: {', '.join(COMPILED_KERNELS)})")
    return getattr(_extension().Kernel, kernel)


def _fill(obj, values: dict):
    """``obj`` (a spec of the extension) with its fields set from ``values``."""
    for name, value in values.items():
        setattr(obj, name, value)
    return obj


def law_constants(law):
    """``(constants, believed)``: the ``_kernel.LawConstants`` of a law built by
    :func:`~stewart_pin.simulation.case.build_controller` (its ``compiled_constants()``) and
    the believed model whose dynamics its twin evaluates (Eq. 9; ``None`` otherwise). A law
    of kind :data:`PYTHON_KIND` gives its stiffness ``Kx`` and control ``period`` (the
    field ``T``)."""
    ext = _extension()
    cc = law.compiled_constants()
    kind = getattr(ext.LawKind, cc.kind, None)
    if kind is None:
        raise StewartPinError(f"the compiled kernel has no twin of {type(law).__name__} (kind {cc.kind!r})")
    values = cc.values
    if cc.kind == PYTHON_KIND:
        values = {_PYTHON_FIELDS.get(name, name): value for name, value in values.items()}
    c = _fill(ext.LawConstants(), values)
    c.kind = kind
    return c, cc.believed


def law_state(law, state):
    """A state of a Python law as its compiled twin starts from it (``_kernel.LawState``)."""
    return _fill(_extension().LawState(), law.compiled_state(state))


def environment_spec(env, state=None):
    """The environment as the kernel takes it (``_kernel.Environment``), starting from
    ``state`` (a plane's: default its ``initial_state()``). One of kind :data:`PYTHON_KIND`
    (an environment of one's own) gives its callables (``compiled_constants()``' field
    ``python``), its state held by the kernel in ``external_state``."""
    ext = _extension()
    kind, values = env.compiled_constants()
    e = _fill(ext.Environment(), values)
    e.kind = getattr(ext.EnvironmentKind, kind)
    start = initial_environment_state(env) if state is None else np.asarray(state, float)
    if kind == PYTHON_KIND:
        e.external_state = start.ravel()
    elif start.size:
        e.state = start
    return e


def noise_array(case: Case, n: int, with_pose: bool) -> np.ndarray:
    """The measurement noise of samples ``0..n`` (columns: :data:`~stewart_pin.control.sensing.NOISE_SIGNALS`,
    6 each), drawn by :func:`~stewart_pin.control.sensing.noise_draws` from
    ``default_rng(case.seed)``, as :class:`~stewart_pin.control.sensing.Sensors` draws it. The
    controller's constant leg-length offsets ``b``
    (:func:`~stewart_pin.simulation.case.reading_offsets`) ride in the leg-length columns,
    ``n + b`` on every row, as ``Sensors`` adds them (the kernel adds a row to what it
    measures). Empty if noiseless and without offsets.
    """
    offsets = reading_offsets(case)
    draws = noise_draws(np.random.default_rng(case.seed), case.noise, with_pose, n + 1)
    width = 6 * len(NOISE_SIGNALS)
    if not draws and offsets is None:
        return np.zeros((0, width))
    out = np.zeros((n + 1, width))
    for j, name in enumerate(NOISE_SIGNALS):
        if name in draws:
            out[:, 6 * j:6 * j + 6] = draws[name]
    if offsets is not None:
        out[:, 0:6] += offsets
    return out


def _rows6(a) -> np.ndarray:
    """A state of the sensing and actuation chain as the kernel takes it: rows of 6 (none: 0 rows)."""
    return np.zeros((0, 6)) if a is None else np.atleast_2d(np.asarray(a, float))


def signal_specs(case: Case, sm: StewartModel, signals0: SignalState | None = None):
    """``(SensingSpec, ActuationSpec)`` of the case's sensing and actuation (the poles of
    :func:`~stewart_pin.control.sensing.low_pass_pole` and
    :func:`~stewart_pin.simulation.actuation.lag_pole` at the control period), starting from
    ``signals0`` if given."""
    ext = _extension()
    sens, act, T = case.sensing, case.actuation, case.period
    st = SignalState() if signals0 is None else signals0
    s = _fill(ext.SensingSpec(), {"force_bias": np.array(sens.force_bias, float),
                                  "force_pole": low_pass_pole(sens.force_cutoff_hz, T),
                                  "encoder_resolution": float(sens.encoder_resolution),
                                  "force_filter0": _rows6(st.force_filter)})
    a = _fill(ext.ActuationSpec(), {"delay_samples": int(sens.delay_samples), "saturate": bool(act.saturate),
                                    "lag_pole": lag_pole(act.lag_s, T), "lagged": act.lag_s > 0.0,
                                    "delay_line0": _rows6(st.delay_line), "lag0": _rows6(st.lag)})
    if act.saturate:
        a.limits = effort_limits(sm)
    return s, a


def case_spec(case: Case, sm: StewartModel, kernel: str, y0=None, state0=None, controller=None,
              signals0: SignalState | None = None, env_state0=None):
    """The ``_kernel.CaseSpec`` of one case (``controller``: the case's law if already built;
    the models' robot specs are kept, :func:`kept_robot_spec`; ``signals0``: the sensing and
    actuation state to start from)."""
    ext = _extension()
    per = samples_per_period(case)
    n = int(round(case.duration / (case.dt * per)))
    law = build_controller(case, sm) if controller is None else controller
    s = ext.CaseSpec()
    s.kernel = _kernel_enum(kernel)
    s.plant = kept_robot_spec(sm)
    s.law, believed = law_constants(law)
    if believed is not None:
        s.believed = kept_robot_spec(believed)
    s.env = environment_spec(case.environment, env_state0)
    s.dt, s.per, s.n = float(case.dt), int(per), int(n)
    s.drift_bound, s.closure_check_every = DRIFT_BOUND, CLOSURE_CHECK_EVERY
    x0 = np.array(s.plant.kin.x0, float)  # the kept spec's: Kinematics(sm).x0
    s.y0 = rest_state(x0 if case.x_start is None else case.x_start) if y0 is None else np.array(y0, float)
    start = law.initial_state() if state0 is None else state0
    if s.law.kind == ext.LawKind.python:  # its state stays in Python, bound to its step
        s.python_step = cast(PythonLaw, law).compiled_step(start)
    else:
        s.state0 = law_state(law, start)
    imp = case.impedance
    s.Mx, s.Bx, s.Kx, s.Fd = imp.Mx, imp.Bx, imp.Kx, diag6(case.Fd)
    s.noise = noise_array(case, n, law.needs_pose)
    if case.signals_on:
        s.sensing, s.actuation = signal_specs(case, sm, signals0)
        s.signals = True
    return s


_STOPS = {"state_not_finite": "diverged", "tau_not_finite": "diverged", "row_not_finite": "diverged",
          "singular": "singular", "closure_drift": "closure_drift", "out_of_reach": "out_of_reach",
          "controller_failed": "controller_failed"}
"""The status of each ``_kernel.StopCode`` but ``none``."""
_TEXTS = {"state_not_finite": STATE_NOT_FINITE, "tau_not_finite": TAU_NOT_FINITE,
          "row_not_finite": ROW_NOT_FINITE, "singular": SINGULAR}
"""The reason of each stop code without data (the others': :func:`_result`)."""
_FAILURES = {"fk_singular": lambda residual: FK_SINGULAR,
             "fk_not_converged": lambda residual: str(forward_not_converged(FK_MAX_ITER, residual)),
             "singular_matrix": lambda residual: SINGULAR_MATRIX}
"""What the Python law raises for each ``_kernel.LawFailureCode`` but ``none``."""


def _result(case: Case, sm: StewartModel, out, wall: float) -> CaseResult:
    """The CaseResult of one kernel output (rows, k, stop code, residual, lengths, q1, q2,
    law failure)."""
    rows, k, code, residual, lengths, q1, q2, failure, (filt, line, lag) = out
    status, reason = "ok", ""
    if code.name != "none":
        status = _STOPS[code.name]
        if code.name == "controller_failed":
            law_text = _FAILURES[failure.name]
            text = controller_failed_text(law_text(residual))
        elif code.name == "closure_drift":
            text = closure_drift_text(residual, DRIFT_BOUND)
        elif code.name == "out_of_reach":
            text = OUT_OF_REACH
            try:
                Kinematics(sm).check_reach(lengths, q1, q2)
            except KinematicsError as err:
                text = str(err)
        else:
            text = _TEXTS[code.name]
        reason = stop_reason(k * samples_per_period(case) * case.dt, text)
    signals = SignalState(*(None if a.shape[0] == 0 else (a[0] if name != "line" else np.array(a))
                            for name, a in (("filter", filt), ("line", line), ("lag", lag))))
    return CaseResult(case, timeseries(rows), status, reason, wall, signals)


def run_case_compiled(case: Case, sm: StewartModel, kernel: str = "pinocchio", progress=None,
                      y0: np.ndarray | None = None, state0=None, controller=None,
                      signals0: SignalState | None = None, env_state0: np.ndarray | None = None) -> CaseResult:
    """:func:`~stewart_pin.simulation.case.simulate` on a compiled kernel (:data:`COMPILED_KERNELS`).

    Same arguments (``progress`` is called once, at the end, with the samples done), same
    :class:`~stewart_pin.simulation.case.CaseResult`; never raises for a diverging run.
    """
    started = time.perf_counter()
    out = _extension().run_case(case_spec(case, sm, kernel, y0, state0, controller=controller,
                                          signals0=signals0, env_state0=env_state0))
    if progress is not None:
        progress(out[1])
    return _result(case, sm, out, time.perf_counter() - started)


def run_cases_compiled(cases: list[Case], sm: StewartModel, kernel: str = "pinocchio",
                       threads: int = 2, controllers: list | None = None) -> list[CaseResult]:
    """Many cases on one compiled kernel, on ``threads`` threads, the GIL released.

    Each case has its own Pinocchio ``Data`` and settings in C++; the results are in the
    order of ``cases``, and each ``wall_time_s`` is the batch's wall time over its size.
    ``controllers``: each case's law already built (as in :func:`run_case_compiled`). An
    exception of a worker thread (e.g. a spec the C++ refuses) is raised here.
    """
    started = time.perf_counter()
    laws = [None] * len(cases) if controllers is None else list(controllers)
    if len(laws) != len(cases):
        raise StewartPinError(f"{len(laws)} controllers for {len(cases)} cases")
    specs = [case_spec(c, sm, kernel, controller=law) for c, law in zip(cases, laws)]
    outs = _extension().run_cases(specs, int(threads))
    wall = (time.perf_counter() - started) / max(1, len(cases))
    return [_result(c, sm, o, wall) for c, o in zip(cases, outs)]


def tip_acceleration(sm: StewartModel, kernel: str, x, xd, tau, Fe) -> np.ndarray:
    """The tip acceleration of a compiled kernel's plant at one state (for the tests)."""
    return np.asarray(_extension().tip_acceleration(robot_spec(sm), _kernel_enum(kernel),
                                                    np.asarray(x, float), np.asarray(xd, float),
                                                    np.asarray(tau, float), np.asarray(Fe, float)))
