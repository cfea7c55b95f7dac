"""The contract between the Python side and the compiled kernel (stewart_pin._kernel).

The C++ validates every spec it is given (a bad one raises ValueError naming the field,
before anything runs), carries a worker thread's exception back to Python, takes only the
kinds its enums define, and its shared constants are checked against the Python side's
when it is loaded. The sensor noise both sides see comes from one function,
:func:`stewart_pin.control.sensing.noise_draws`: checked here against draws made the
plain way, signal by signal and sample by sample.
"""

import dataclasses
import types

import numpy as np
import pytest

from stewart_pin.control.sensing import SensorNoise, Sensors
from stewart_pin.errors import StewartPinError
from stewart_pin.simulation import kernel
from stewart_pin.studies.reader import load_study, study_path


@pytest.fixture(scope="module")
def ext():
    return kernel._extension()


def _case(name="eq10", duration=0.01):
    return dataclasses.replace(load_study(study_path("paper")).case(name), duration=duration)


def _robot_with(robot, **kin_or_robot):
    """A copy of ``robot`` (a ``_kernel.RobotSpec``) with fields replaced (``kin_*``: of its
    kinematics)."""
    ks = robot.kin
    for name, value in kin_or_robot.items():
        if name.startswith("kin_"):
            setattr(ks, name[4:], value)
    robot.kin = ks
    for name, value in kin_or_robot.items():
        if not name.startswith("kin_"):
            setattr(robot, name, value)
    return robot


def _bad(field):
    """A mutation of a valid spec that makes ``field`` wrong."""
    def nan_row(a):
        a = np.array(a, float)
        a.flat[0] = np.nan
        return a

    return {
        "noise": lambda s: setattr(s, "noise", np.zeros((s.n, 30))),
        "n": lambda s: setattr(s, "n", -1),
        "dt": lambda s: setattr(s, "dt", float("nan")),
        "per": lambda s: setattr(s, "per", 0),
        "closure_check_every": lambda s: setattr(s, "closure_check_every", 0),
        "drift_bound": lambda s: setattr(s, "drift_bound", 0.0),
        "y0": lambda s: setattr(s, "y0", np.r_[np.inf, np.zeros(11)]),
        "law.T": lambda s: _set_law(s, T=0.0),
        "law.fk_max_iter": lambda s: _set_law(s, fk_max_iter=0),
        "Fd": lambda s: setattr(s, "Fd", nan_row(s.Fd)),
        "env.Ke": lambda s: _set_env(s, Ke=nan_row(s.env.Ke)),
        "plant.model_binary": lambda s: setattr(s, "plant", _robot_with(s.plant, model_binary=b"not a model")),
        "plant.closures": lambda s: setattr(s, "plant", _robot_with(s.plant, closures=_closures(s.plant, 999))),
        "plant.frame_leg": lambda s: setattr(s, "plant", _robot_with(s.plant, frame_leg=[10 ** 6] * 6)),
        "plant.kin.nq": lambda s: setattr(s, "plant", _robot_with(s.plant, kin_nq=s.plant.kin.nq + 1)),
        "plant.kin.iq": lambda s: setattr(s, "plant", _robot_with(
            s.plant, kin_iq=[[0, 1, s.plant.kin.nq]] + [list(r) for r in s.plant.kin.iq[1:]])),
    }[field]


def _set_law(s, **values):
    law = s.law
    for k, v in values.items():
        setattr(law, k, v)
    s.law = law


def _set_env(s, **values):
    env = s.env
    for k, v in values.items():
        setattr(env, k, v)
    s.env = env


def _closures(robot, joint):
    closures = list(robot.closures)
    closures[0].joint2 = joint
    return closures


FIELDS = ["noise", "n", "dt", "per", "closure_check_every", "drift_bound", "y0", "law.T",
          "law.fk_max_iter", "Fd", "env.Ke", "plant.model_binary", "plant.closures", "plant.frame_leg", "plant.kin.nq",
          "plant.kin.iq"]


@pytest.mark.parametrize("field", FIELDS)
def test_a_bad_spec_raises_value_error_naming_the_field(sm, ext, field):
    spec = kernel.case_spec(_case(), sm, "pinocchio")
    ext.run_case(spec)  # the spec as made is valid
    _bad(field)(spec)
    with pytest.raises(ValueError, match=rf"^CaseSpec\.{field.replace('.', '[.]')}: "):
        ext.run_case(spec)


def test_overflowing_gains_are_a_run_that_diverges_as_in_python(sm):
    """A law's gains are results of the controller's model, not checked: an estimate of
    1e308 kg makes Eq. 10's overflow, and the compiled run ends as the Python one does."""
    from stewart_pin.simulation.dispatch import run_case

    case = _case("eq10", 0.02)
    case = dataclasses.replace(case, params=case.params.replace(platform_mass=1e308))
    with np.errstate(over="ignore", invalid="ignore"):  # the overflow is the point
        spec = kernel.case_spec(case, sm, "pinocchio")
    assert not np.all(np.isfinite(spec.law.Kp))
    ref = run_case(case, sm, kernel="python")
    for k in kernel.COMPILED_KERNELS:
        got = run_case(case, sm, kernel=k)
        assert (got.status, got.reason) == (ref.status, ref.reason) and ref.status == "diverged"


def test_eq9_without_the_believed_model_is_refused(sm, ext):
    spec = kernel.case_spec(_case("eq9"), sm, "pinocchio")
    spec.believed = ext.RobotSpec()
    with pytest.raises(ValueError, match=r"^CaseSpec\.believed\.model_binary: empty"):
        ext.run_case(spec)


def test_kinds_are_the_bound_enums_only(sm, ext):
    """A law kind, kernel or environment kind is a member of its enum: a value outside it is
    refused (no silent default for an unknown one)."""
    spec = kernel.case_spec(_case(), sm, "taskspace")
    assert spec.kernel == ext.Kernel.taskspace and spec.law.kind == ext.LawKind.eq10
    law, env = spec.law, spec.env
    for obj, field, enum in ((law, "kind", ext.LawKind), (spec, "kernel", ext.Kernel),
                             (env, "kind", ext.EnvironmentKind)):
        for wrong in (len(enum.__members__), -1, "eq10"):
            with pytest.raises(TypeError):
                setattr(obj, field, wrong)


def test_an_exception_in_a_worker_thread_is_raised_in_python(sm, ext):
    """``run_cases`` runs every spec on worker threads: a spec that fails there raises its
    ValueError from the call (the other threads stop), the process lives on."""
    good = [kernel.case_spec(_case(), sm, "pinocchio") for _ in range(3)]
    bad = kernel.case_spec(_case(), sm, "pinocchio")
    _bad("noise")(bad)
    with pytest.raises(ValueError, match=r"^CaseSpec\.noise: "):
        ext.run_cases(good[:2] + [bad] + good[2:], 2)
    with pytest.raises(ValueError, match=r"^CaseSpec\.noise: "):
        ext.run_cases([bad], 1)
    assert len(ext.run_cases(good, 2)) == 3  # still usable


def test_a_stale_build_is_a_one_line_error(ext):
    """The constants shared with the Python side are checked when the module is loaded."""
    kernel.check_contract(ext)  # this build matches
    names = ["COLUMNS", "COLUMN_OFFSETS", "NOISE_COLUMNS", "SINGULAR_CONDITION", "PROXIMAL_SETTINGS",
             "Kernel", "EnvironmentKind", "StopCode", "LawFailureCode", "LawKind", "SIGNAL_COLUMNS"]
    built_in_kinds = types.SimpleNamespace(__members__={k: v for k, v in ext.LawKind.__members__.items()
                                                        if k != "python"})
    for name, wrong in [("COLUMNS", ext.COLUMNS + 1), ("SINGULAR_CONDITION", 1e7),
                        ("SIGNAL_COLUMNS", ext.SIGNAL_COLUMNS - 6),
                        ("COLUMN_OFFSETS", {**ext.COLUMN_OFFSETS, "applied_forces": 50}),
                        ("COLUMN_OFFSETS", {**ext.COLUMN_OFFSETS, "wrench": 30}),
                        ("PROXIMAL_SETTINGS", (1e-10, 0.0, 1)), ("StopCode", None),
                        ("LawKind", None), ("LawKind", built_in_kinds)]:
        stale = types.SimpleNamespace(**{n: getattr(ext, n) for n in names})
        setattr(stale, name, wrong)
        with pytest.raises(StewartPinError, match=rf"compiled kernel is stale: its {name} is"):
            kernel.check_contract(stale)


NOISE = SensorNoise(l=1e-6, ld=1e-5, Fe=0.5, x=1e-6, xd=1e-5)


@pytest.mark.parametrize("noise,with_pose", [(NOISE, True), (NOISE, False),
                                             (SensorNoise(ld=1e-5, xd=2e-5), True),
                                             (SensorNoise(Fe=0.3), False)])
def test_noise_is_drawn_once_in_one_order(noise, with_pose):
    """The kernel's noise rows and the Python sensors' readings against draws made the plain
    way (one ``normal`` call per signal and sample, in the order l, l_dot, Fe, x, x_dot, the
    signals with a positive deviation only), bit for bit."""
    n, seed = 20, 11
    stds = [noise.l, noise.ld, noise.Fe] + ([noise.x, noise.xd] if with_pose else [0.0, 0.0])
    rng = np.random.default_rng(seed)
    plain = np.zeros((n + 1, 30))
    for k in range(n + 1):
        for j, std in enumerate(stds):
            if std > 0.0:
                plain[k, 6 * j:6 * j + 6] = rng.normal(0.0, std, 6)
    case = dataclasses.replace(_case(), noise=noise, seed=seed)
    assert np.array_equal(kernel.noise_array(case, n, with_pose), plain)
    sensors = Sensors(noise, seed, with_pose=with_pose)
    truth = [np.linspace(0.1, 0.6, 6) * (j + 1) for j in range(5)]
    for k in range(n + 1):
        m = sensors.measure(k * 1e-3, *truth)
        got = [m.l, m.ld, m.Fe] + ([m.x, m.xd] if with_pose else [])
        for j, value in enumerate(got):
            want = truth[j] + plain[k, 6 * j:6 * j + 6] if stds[j] > 0.0 else truth[j]
            assert np.array_equal(value, want), (k, j)


@pytest.mark.parametrize("law", ["eq9", "eq10", "eq13"])
@pytest.mark.parametrize("Mx", [0.0, -50.0, np.nan, np.inf])
def test_a_law_whose_inertia_is_not_positive_is_refused(sm, ext, law, Mx):
    """Eq. 4's ``Mx`` divides in every law (Eq. 9's desired acceleration, Eq. 10's gains): a
    law's spec with one axis of ``Mx`` zero, negative or not finite is refused before the run,
    naming ``law.Mx``."""
    spec = kernel.case_spec(_case(law), sm, "pinocchio")
    ext.run_case(spec)  # the spec as made is valid
    _set_law(spec, Mx=np.r_[np.full(5, 50.0), Mx])
    with pytest.raises(ValueError, match=r"^CaseSpec\.law\.Mx: .*positive and finite"):
        ext.run_case(spec)


@pytest.mark.parametrize("law,field,value,match", [
    ("eq13", "b0", np.nan, "law.b0"), ("eq13", "Gp", np.full(6, np.inf), "law.Gp"),
    ("eq9", "x0", np.r_[np.nan, np.zeros(5)], "law.x0"), ("eq10", "Fd", np.full(6, np.nan), "law.Fd"),
    ("eq10", "Kx", np.full(6, np.inf), "law.Kx"), ("eq10", "Bx", np.full(6, np.nan), "law.Bx")])
def test_a_law_setting_of_its_kind_is_checked(sm, ext, law, field, value, match):
    spec = kernel.case_spec(_case(law), sm, "pinocchio")
    _set_law(spec, **{field: value})
    with pytest.raises(ValueError, match=rf"^CaseSpec\.{match.replace('.', '[.]')}: "):
        ext.run_case(spec)


def test_a_failing_solve_of_eq9_ends_as_the_python_law_does(sm, ext):
    """Eq. 9's leg forces solve ``D(x)^T``-systems: a believed geometry that is planar (every
    anchor, the tip offset and the base at z = 0, no frame rotation) with the pose measured at
    the origin makes every leg horizontal, so ``D = J^T`` has a zero row and its solve fails
    at the first sample. The run ends as the Python law's does for that matrix: numpy's
    ``LinAlgError`` text as ``controller_failed``, at t = 0, no row logged (no forces of an
    unfinished solve)."""
    from stewart_pin.model.plant import stop_reason
    from stewart_pin.simulation.case import controller_failed_text

    case = _case("eq9")
    spec = kernel.case_spec(case, sm, "pinocchio")
    ks = spec.believed.kin
    aT, bT = np.array(ks.aT), np.array(ks.bT)
    aT[2], bT[2] = 0.0, 0.0
    r_tip = np.array(ks.r_tip)
    r_tip[2] = 0.0
    spec.believed = _robot_with(spec.believed, kin_aT=aT, kin_bT=bT, kin_r_tip=r_tip, kin_R_ff0=np.eye(3),
                                kin_t_ff0=np.zeros(3))
    noise = np.zeros((spec.n + 1, 30))
    noise[0, 18:24] = -np.asarray(spec.y0)[:6]  # the pose measured at the origin
    spec.noise = noise
    D = np.zeros((6, 6))  # D = J^T at that pose: its row of the z translation is zero
    D[[0, 1, 3, 4, 5]] = np.random.default_rng(0).normal(size=(5, 6))
    with pytest.raises(np.linalg.LinAlgError) as err:
        np.linalg.solve(D, np.ones(6))
    out = ext.run_case(spec)
    got = kernel._result(case, sm, out, 0.0)
    assert (got.status, got.reason) == ("controller_failed", stop_reason(0.0, controller_failed_text(err.value)))
    assert len(got.data) == 0
