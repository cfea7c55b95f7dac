r"""The compiled closed loop (issue 10): one whole case in C++, Pinocchio still the physics.

:func:`run_case_compiled` takes the same :class:`~stewart_pin.simulation.case.Case` as
:func:`~stewart_pin.simulation.case.run_case` and returns the same
:class:`~stewart_pin.simulation.case.CaseResult` (same columns, status strings and reason texts);
:func:`run_cases_compiled` runs many cases on threads with the GIL released. Kernels
(:data:`KERNELS`):

``"python"``
    :func:`~stewart_pin.simulation.case.run_case` itself, the reference (the oracle of the tests).
``"pinocchio"``
    the same loop in C++: closed-form inverse kinematics at every RK4 stage,
    ``pinocchio::constraintDynamics`` (``mu = 0``, exact, the settings of
    :class:`~stewart_pin.model.plant.Plant`), the environment at every stage, the plant's checks,
    the singular check per sample, the law at the control rate (zero-order hold) or at every
    step (continuous mode), Eq. 13's true leg accelerations; every law of
    :data:`~stewart_pin.simulation.case.LAWS` (Eq. 9 with the pose measured or on Newton's
    forward kinematics, Eq. 10, Eq. 13 in every reading of Eq. 12).
``"taskspace"``
    the same, the plant's acceleration from the task-space reduction (Eq. 1)
    ``M(x) x_dd = D(x) tau + Fe - C(x, x_d)`` with ``M = G^T M_t G`` (CRBA) and
    ``C = G^T rnea(q, v, gamma)`` as :mod:`stewart_pin.model.dynamics` computes them.

What crosses to C++ is constant: the model as ``pin.Model.saveToString()``, the closures as
(joint, placement) pairs read from ``sm.constraints``, the arrays of
:class:`~stewart_pin.model.kinematics.Kinematics`, and each law's constant matrices
(:func:`law_constants`). Sensor noise is drawn here beforehand from the case's own seeded
generator in exactly the order :class:`~stewart_pin.control.sensing.Sensors` draws it (per sample:
``l``, ``l_dot``, ``Fe``, then ``x``, ``x_dot`` for Eq. 9, each only if its deviation is
positive), so a noisy run sees the same noise. The reason texts are written here from what
the kernel reports, with the plant's own formatting.

The extension is linked against the ``pin`` wheel's ``libpinocchio_default.so`` without an
RPATH: importing :mod:`pinocchio` first (below) loads that library, and the extension's
dependency then resolves to it by its soname.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
import pinocchio as pin  # loads libpinocchio_default.so before the extension (see above)

from stewart_pin.control.laws import Eq9NonlinearLaw, Eq10LinearLaw, diag6
from stewart_pin.control.pose_estimation import FK_LAW_TOLERANCE, Eq9ForwardKinematicsLaw, PoseEstimate
from stewart_pin.control.varying_stiffness import Eq13VaryingStiffnessLaw, VaryingStiffnessState
from stewart_pin.errors import KinematicsError, StewartPinError
from stewart_pin.model.kinematics import FK_MAX_ITER, FK_SINGULAR, Kinematics, forward_not_converged
from stewart_pin.model.loading import StewartModel
from stewart_pin.model.plant import DRIFT_BOUND, rest_state
from stewart_pin.simulation.case import (
    COLUMNS,
    KERNELS,
    SINGULAR_CONDITION,
    Case,
    CaseResult,
    build_controller,
    reading_offsets,
    run_case,
    samples_per_period,
)
from stewart_pin.simulation.environment import SpringDamper, UnilateralSurface

CLOSURE_CHECK_EVERY = 10
"""Steps between two closure-residual measurements (as :class:`~stewart_pin.model.plant.Plant`)."""
PIN_VERSION = "4.1.0"
"""The ``pin`` version the extension is built against (its library name has no version)."""
SINGULAR_MATRIX = "Singular matrix"
"""The text of ``numpy.linalg.LinAlgError`` for an exactly singular matrix (a law's solve)."""


def _extension():
    """The compiled module, or a one-line error saying how to get it."""
    if pin.__version__ != PIN_VERSION:
        raise StewartPinError(f"the compiled kernel needs pin=={PIN_VERSION}, found {pin.__version__}")
    try:
        from stewart_pin import _kernel
    except ImportError as err:
        raise StewartPinError(f"the compiled kernel is not available ({err}); reinstall stewart-pin "
                              "with a C++ compiler (pip install .)") from None
    return _kernel


def _kernel_index(kernel: str) -> int:
    if kernel not in KERNELS[1:]:
        raise StewartPinError(f"unknown kernel {kernel!r} (one of {', '.join(KERNELS)})")
    return KERNELS.index(kernel) - 1


def robot_spec(sm: StewartModel):
    """The constant data of a loaded model as the kernel takes it (``_kernel.RobotSpec``)."""
    ext = _extension()
    kin = Kinematics(sm)
    ks = ext.KinematicsSpec()
    ks.nq, ks.nv = kin.nq, kin.nv
    ks.aT, ks.bT, ks.s = kin.aT, kin.bT, kin.s
    ks.Ru = [np.ascontiguousarray(kin.Ru3[:, :, k]) for k in range(6)]
    ks.iq = [[int(i) for i in row] for row in kin.iq]
    ks.iv = [[int(i) for i in row] for row in kin.iv]
    ks.iq_ff, ks.iv_ff = int(kin.iq_ff), int(kin.iv_ff)
    ks.R_ff0, ks.t_ff0, ks.r_tip, ks.x0 = kin.R_ff0, kin.t_ff0, kin.r_tip, kin.x0
    ks.stroke = kin.stroke
    ks.ulim = kin.universal_limits.reshape(6, 4)  # q1 lo, q1 hi, q2 lo, q2 hi
    closures = []
    for cm in sm.constraints:
        c = ext.ClosureSpec()
        c.joint1, c.joint2 = int(cm.joint1_id), int(cm.joint2_id)
        c.placement1, c.placement2 = cm.joint1_placement.homogeneous, cm.joint2_placement.homogeneous
        closures.append(c)
    spec = ext.RobotSpec()
    spec.model_text = sm.model.saveToString()
    spec.closures = closures
    spec.frame_leg = [int(g.frame_leg) for g in sm.legs]
    spec.frame_platform = [int(g.frame_platform) for g in sm.legs]
    spec.kin = ks
    return spec


_DYNAMICS: dict[int, tuple] = {}
_DYNAMICS_KEPT = 8


def _kept(sm: StewartModel) -> tuple:
    """``(sm, robot_spec(sm), compiled dynamics)``, made once per actual model and kept for
    the last :data:`_DYNAMICS_KEPT` models: a Monte Carlo worker simulates and linearizes
    the same actual model in every trial (the controllers' believed models, new in every
    trial, are not kept). A model is not changed in place once loaded
    (:func:`~stewart_pin.model.loading.apply_parameters` makes a new one)."""
    kept = _DYNAMICS.get(id(sm))
    if kept is None or kept[0] is not sm:
        if len(_DYNAMICS) >= _DYNAMICS_KEPT:
            _DYNAMICS.pop(next(iter(_DYNAMICS)))
        spec = robot_spec(sm)
        kept = _DYNAMICS[id(sm)] = (sm, spec, _extension().TaskSpaceDynamics(spec))
    return kept


def compiled_dynamics(sm: StewartModel):
    """The compiled task-space dynamics of ``sm`` (``_kernel.TaskSpaceDynamics``, the twin of
    :class:`~stewart_pin.model.dynamics.TaskSpaceDynamics`), kept per model (:func:`_kept`). Its
    methods hold the GIL, so threads may share it."""
    return _kept(sm)[2]


def static_linearization(sm: StewartModel, x, tau, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``(M, Gbar)`` of Eq. 3 at rest at pose ``x`` under leg forces ``tau``, compiled: what
    :meth:`~stewart_pin.model.dynamics.TaskSpaceDynamics.linearize` gives with ``velocity=False``
    (the same central differences of step ``h``, to rounding)."""
    M, G = compiled_dynamics(sm).static_linearization(np.asarray(x, float), np.asarray(tau, float),
                                                       float(h))
    return np.asarray(M), np.asarray(G)


COMPILED_LAWS = ("eq9", "eq9_fk", "eq10", "eq13")
"""The laws with a C++ twin in ``cpp/laws.cpp`` (Eq. 13 in every reading of Eq. 12)."""


def has_compiled_twin(case: Case) -> bool:
    """Whether the case's law has its per-sample arithmetic in ``cpp/laws.cpp``
    (:data:`COMPILED_LAWS`: every law of :data:`~stewart_pin.simulation.case.LAWS`). A case
    whose law had none would run on the Python kernel whatever its setting (so that the
    result never depends on the kernel)."""
    return case.law in COMPILED_LAWS


def law_constants(law):
    """The constant matrices of a law built by :func:`~stewart_pin.simulation.case.build_controller`.

    Returns ``(constants, believed)``: a ``_kernel.LawConstants`` and, for Eq. 9, the
    believed :class:`~stewart_pin.model.loading.StewartModel` whose task-space dynamics the law
    inverts (``None`` for the linear laws, whose model is in their gains); Eq. 9 on forward
    kinematics adds Newton's tolerance and iteration count (its kinematics is the believed
    model's). Eq. 10: ``Kv``, ``Kp``, ``Kf``, ``Dbar^-1``, ``tau0``, ``l0``, ``Fd``; Eq. 13
    adds ``P``, ``J^-1``, the matrices of its reading's error ``e = Em ldd + Eb ld + Ek dl -
    Ef dFe`` (all at ``x0``, as the Python law has them; ``"projected"``: its one row
    first, the others zero, and ``scalar_error``), Eq. 12's ``Gp``, ``GI``, the period
    ``T`` and the Tustin coefficients of its filtered derivative. Adding a law means a
    branch here, its C++ twin in ``cpp/laws.cpp`` and its rows in ``tests/test_kernel.py``.
    """
    c = _extension().LawConstants()
    imp = law.imp
    c.Mx, c.Bx, c.Kx, c.Fd = imp.Mx, imp.Bx, imp.Kx, law.Fd
    if isinstance(law, Eq9ForwardKinematicsLaw):
        c.kind, c.x0 = 3, law.x0
        c.fk_tol, c.fk_max_iter = FK_LAW_TOLERANCE, FK_MAX_ITER
        return c, law.dyn.sm
    if isinstance(law, Eq9NonlinearLaw):
        c.kind, c.x0 = 0, law.x0
        return c, law.dyn.sm
    if not isinstance(law, Eq10LinearLaw):
        raise StewartPinError(f"the compiled kernel has no twin of {type(law).__name__}")
    g = law.gains
    c.kind = 1
    c.Kv, c.Kp, c.Kf, c.P = g.Kv, g.Kp, g.Kf, g.P
    c.Dbar_inv, c.J_inv, c.tau0, c.l0 = g.Dbar_inv, g.J_inv, g.tau0, law.l0
    if isinstance(law, Eq13VaryingStiffnessLaw):
        c.kind = 2
        c.Em, c.Eb, c.Ek, c.Ef = (_six_rows(E) for E in (law.Em, law.Eb, law.Ek, law.Ef))
        c.scalar_error = law.U is not None
        c.Gp, c.GI = diag6(law.vs.Gp, "Gp"), diag6(law.vs.GI, "GI")
        c.T = float(law.T)
        c.b0, c.b1, c.a1 = float(law.filter_b[0]), float(law.filter_b[1]), float(law.filter_a[1])
        c.true_acceleration = bool(law.needs_true_acceleration)
    return c, None


def _six_rows(E: np.ndarray) -> np.ndarray:
    """An ``r x 6`` matrix (``r <= 6``) as 6 x 6, the rows below ``r`` zero."""
    out = np.zeros((6, 6))
    out[:E.shape[0]] = E
    return out


def law_state(state):
    """A state of a Python law as the compiled law starts from it (``_kernel.LawState``):
    Eq. 13's integral (padded to six) and derivative filter memory, Eq. 9 on forward
    kinematics' last pose estimate (its warm start); the memoryless laws have none."""
    s = _extension().LawState()
    if isinstance(state, VaryingStiffnessState):
        s.integral = np.pad(np.asarray(state.integral, float), (0, 6 - len(state.integral)))
        s.has_prev = state.ld_prev is not None
        if state.ld_prev is not None:
            s.ld_prev = np.asarray(state.ld_prev, float)
        s.ldd_prev = np.asarray(state.ldd_prev, float)
    elif isinstance(state, PoseEstimate):
        s.pose = np.asarray(state.x, float)
    return s


def environment_spec(env):
    """The environment as the kernel takes it (``_kernel.Environment``)."""
    e = _extension().Environment()
    if isinstance(env, SpringDamper):
        e.kind, e.Ke, e.Be, e.xe = 0, env.Ke, env.Be, env.xe
    elif isinstance(env, UnilateralSurface):
        e.kind, e.xe, e.above = 1, env.xe, env.side == "above"
        e.Ke, e.Be = np.full(6, env.Ke), np.full(6, env.Be)
    else:
        raise StewartPinError(f"the compiled kernel has no twin of {type(env).__name__}")
    return e


def noise_array(case: Case, n: int, with_pose: bool) -> np.ndarray:
    """The measurement noise of samples ``0..n`` (rows: ``l, l_dot, Fe, x, x_dot``, 6 each).

    Drawn in one call from ``default_rng(case.seed)``: the same numbers, in the same order,
    as :class:`~stewart_pin.control.sensing.Sensors` draws sample by sample. The controller's
    constant leg-length offsets ``b`` (:func:`~stewart_pin.simulation.case.reading_offsets`)
    ride in the leg-length columns, ``n + b`` on every row, as ``Sensors`` adds them (the
    kernel adds a row to what it measures). Empty if noiseless and without offsets.
    """
    offsets = reading_offsets(case)
    stds = [case.noise.l, case.noise.ld, case.noise.Fe]
    stds += [case.noise.x, case.noise.xd] if with_pose else [0.0, 0.0]
    active = [k for k, s in enumerate(stds) if s > 0.0]
    if not active and offsets is None:
        return np.zeros((0, 30))
    out = np.zeros((n + 1, 30))
    if active:
        scale = np.repeat([stds[k] for k in active], 6)
        draws = np.random.default_rng(case.seed).normal(0.0, np.broadcast_to(scale, (n + 1, scale.size)))
        for j, k in enumerate(active):
            out[:, 6 * k:6 * k + 6] = draws[:, 6 * j:6 * j + 6]
    if offsets is not None:
        out[:, 0:6] += offsets
    return out


def case_spec(case: Case, sm: StewartModel, kernel: str, y0=None, state0=None, robots=None,
              controller=None):
    """The ``_kernel.CaseSpec`` of one case (``robots``: a cache of robot specs by model;
    ``controller``: the case's law if already built)."""
    ext = _extension()
    robots = {} if robots is None else robots

    def robot(m):
        if id(m) not in robots:
            robots[id(m)] = (m, _kept(m)[1] if m is sm else robot_spec(m))
        return robots[id(m)][1]

    per = samples_per_period(case)
    n = int(round(case.duration / (case.dt * per)))
    law = build_controller(case, sm) if controller is None else controller
    s = ext.CaseSpec()
    s.kernel = _kernel_index(kernel)
    s.plant = robot(sm)
    s.law, believed = law_constants(law)
    if believed is not None:
        s.believed = robot(believed)
    s.env = environment_spec(case.environment)
    s.dt, s.per, s.n = float(case.dt), int(per), int(n)
    s.drift_bound, s.closure_check_every = DRIFT_BOUND, CLOSURE_CHECK_EVERY
    x0 = Kinematics(sm).x0
    s.y0 = rest_state(x0 if case.x_start is None else case.x_start) if y0 is None else np.array(y0, float)
    s.state0 = law_state(law.initial_state() if state0 is None else state0)
    imp = case.impedance
    s.Mx, s.Bx, s.Kx, s.Fd = imp.Mx, imp.Bx, imp.Kx, diag6(case.Fd)
    s.noise = noise_array(case, n, law.needs_pose)
    return s


_STOPS = {1: ("diverged", "state is no longer finite"), 2: ("diverged", "leg forces are no longer finite"),
          5: ("singular", f"leg Jacobian condition number above {SINGULAR_CONDITION:g}"),
          6: ("diverged", "a logged value is no longer finite")}
CONTROLLER_FAILED = 7
"""The kernel's stop code of a law that could not give leg forces (``cpp/simulation.hpp``)."""


def _failure_text(failure: int, residual: float) -> str:
    """What the Python law raises for the compiled law's failure code (``cpp/laws.hpp``)."""
    if failure == 1:
        return FK_SINGULAR
    if failure == 2:
        return str(forward_not_converged(FK_MAX_ITER, residual))
    return SINGULAR_MATRIX


def _result(case: Case, sm: StewartModel, out, wall: float) -> CaseResult:
    """The CaseResult of one kernel output (rows, k, stop code, residual, lengths, q1, q2,
    law failure)."""
    rows, k, code, residual, lengths, q1, q2, failure = out
    status, reason = "ok", ""
    if code:
        if code in _STOPS:
            status, text = _STOPS[code]
        elif code == CONTROLLER_FAILED:
            status, text = "controller_failed", f"controller: {_failure_text(failure, residual)}"
        elif code == 4:
            status = "closure_drift"
            text = f"closure residual {residual:.3e} m exceeds the bound {DRIFT_BOUND:.1e} m"
        else:
            status, text = "out_of_reach", "a leg left its stroke or a universal joint its limits"
            try:
                Kinematics(sm).check_reach(lengths, q1, q2)
            except KinematicsError as err:
                text = str(err)
        reason = f"t = {k * samples_per_period(case) * case.dt:.4f} s: {text}"
    return CaseResult(case, pd.DataFrame(rows, columns=COLUMNS), status, reason, wall)


def run_case_compiled(case: Case, sm: StewartModel, kernel: str = "pinocchio", progress=None,
                      y0: np.ndarray | None = None, state0=None, controller=None) -> CaseResult:
    """:func:`~stewart_pin.simulation.case.run_case` on a kernel of :data:`KERNELS`.

    Same arguments (``progress`` is called once, at the end, with the samples done), same
    :class:`~stewart_pin.simulation.case.CaseResult`; never raises for a diverging run.
    """
    if kernel == "python" or not has_compiled_twin(case):
        return run_case(case, sm, progress=progress, y0=y0, state0=state0, kernel="python",
                        controller=controller)
    started = time.perf_counter()
    out = _extension().run_case(case_spec(case, sm, kernel, y0, state0, controller=controller))
    if progress is not None:
        progress(out[1])
    return _result(case, sm, out, time.perf_counter() - started)


def run_cases_compiled(cases: list[Case], sm: StewartModel, kernel: str = "pinocchio",
                       threads: int = 2, controllers: list | None = None) -> list[CaseResult]:
    """Many cases on ``threads`` threads, the GIL released while they run.

    Each case has its own Pinocchio ``Data`` and settings in C++; the results are in the
    order of ``cases``, and each ``wall_time_s`` is the batch's wall time over its size.
    ``controllers``: each case's law already built (as in :func:`run_case_compiled`).
    """
    started = time.perf_counter()
    laws = [None] * len(cases) if controllers is None else list(controllers)
    if len(laws) != len(cases):
        raise StewartPinError(f"{len(laws)} controllers for {len(cases)} cases")
    if kernel == "python" or not all(has_compiled_twin(c) for c in cases):
        return [run_case(c, sm, kernel=kernel, controller=law) for c, law in zip(cases, laws)]
    robots: dict = {}
    specs = [case_spec(c, sm, kernel, robots=robots, controller=law) for c, law in zip(cases, laws)]
    outs = _extension().run_cases(specs, int(threads))
    wall = (time.perf_counter() - started) / max(1, len(cases))
    return [_result(c, sm, o, wall) for c, o in zip(cases, outs)]


def tip_acceleration(sm: StewartModel, kernel: str, x, xd, tau, Fe) -> np.ndarray:
    """The tip acceleration of a compiled kernel's plant at one state (for the tests)."""
    return np.asarray(_extension().tip_acceleration(robot_spec(sm), _kernel_index(kernel),
                                                    np.asarray(x, float), np.asarray(xd, float),
                                                    np.asarray(tau, float), np.asarray(Fe, float)))
