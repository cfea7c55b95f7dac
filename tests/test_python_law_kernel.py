"""A law written in Python on the compiled kernels (``_kernel.LawKind.python``).

The compiled kernels integrate the plant in C++ and call the law's step, a Python callable,
once per control sample. Checked against two independent references: the built-in compiled
Eq. 10 (the same law wrapped as a Python law must give the same run, to rounding: the
callable computes Eq. 10 with numpy, the twin with Eigen) and the Python kernel running the
same law object (the oracle, at the kernels' measured spread: tests/test_kernel.py's
tolerance of Eq. 10, and for a law with memory ten times the Python kernel's own spread with
its start moved by 1e-15 m, measured here).

The law adapter here is this test's own, per the plug-in contract (a class with
``compiled_constants()`` of kind ``"python"``, ``compiled_step(state)``, ``initial_state()``,
``step()``, ``stiffness()``, ``needs_pose``, ``needs_true_acceleration``).
"""

import dataclasses

import numpy as np
import pytest
from test_kernel import FACTOR, GROUPS, PERTURBED, disagreement

from stewart_pin import columns
from stewart_pin.control.laws import CompiledConstants
from stewart_pin.control.sensing import LegMeasurement, PoseMeasurement, SensorNoise
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.plant import rest_state
from stewart_pin.simulation import kernel
from stewart_pin.simulation.case import build_controller, simulate
from stewart_pin.simulation.kernel import COMPILED_KERNELS, run_case_compiled, run_cases_compiled
from stewart_pin.studies.reader import load_study, study_path


class CallbackLaw:
    """A built-in law (``inner``, memoryless or not) as a Python law: its step called back
    from C++ (the adapter of the plug-in contract, reduced to what the kernels use)."""

    needs_true_acceleration = False

    def __init__(self, inner, period, calls=None):
        self.inner, self.period = inner, period
        self.needs_pose = inner.needs_pose
        self.calls = calls  # a list to record each call's arguments in, or None

    def initial_state(self):
        return self.inner.initial_state()

    def step(self, state, m, ldd_true=None):
        return self.inner.step(state, m, ldd_true)

    def stiffness(self, state):
        return self.inner.stiffness(state)

    def compiled_constants(self):
        return CompiledConstants("python", {"Kx": self.inner.imp.Kx, "period": self.period}, None)

    def compiled_step(self, state):
        # the built-in laws keep no state between calls (it is passed in and out): the
        # callable holds its own, from ``state``
        inner, calls = self.inner, self.calls
        held = [state]

        def step(t, l, ld, Fe, x, xd):
            if calls is not None:
                calls.append((t, l.copy(), ld.copy(), Fe.copy(), x.copy(), xd.copy()))
            m = PoseMeasurement(t, l, ld, Fe, x, xd) if inner.needs_pose else LegMeasurement(t, l, ld, Fe)
            held[0], tau = inner.step(held[0], m)
            return np.concatenate([tau, inner.stiffness(held[0])])

        return step


@dataclasses.dataclass(frozen=True)
class ForceIntegral:
    """The state of :class:`Eq10ForceIntegral`: the integral of the force error (N s)."""

    z: np.ndarray
    stiffness: np.ndarray


class Eq10ForceIntegral:
    """A law with memory that has no twin: Eq. 10 plus ``ki Dbar^-1 int (Fe - Fd) dt``
    (rectangle rule, this sample included), which brings the contact force towards ``Fd``."""

    needs_pose = False

    def __init__(self, eq10, ki, T):
        self.eq10, self.ki, self.T, self.imp = eq10, ki, T, eq10.imp

    def initial_state(self):
        return ForceIntegral(np.zeros(6), self.imp.Kx.copy())

    def step(self, state, m, ldd_true=None):
        z = state.z + (m.Fe - self.eq10.Fd) * self.T
        tau = self.eq10.output(m) + self.ki * self.eq10.gains.Dbar_inv @ z
        return ForceIntegral(z, state.stiffness), tau

    def stiffness(self, state):
        return state.stiffness


def _case(name="eq10", duration=0.3, **changes):
    return dataclasses.replace(load_study(study_path("paper")).case(name), duration=duration, **changes)


def _callback(case, sm, calls=None):
    return CallbackLaw(build_controller(case, sm), case.period, calls)


def _worst_column(a, b) -> float:
    """Worst, over every column of the log but time, of max |a - b| over the largest
    magnitude of the column's group in ``a`` (the impedance error's: at least the wrench's,
    as tests/test_kernel.py's ``disagreement``)."""
    A, B = a.data.to_numpy(), b.data.to_numpy()
    assert A.shape == B.shape and np.array_equal(A[:, 0], B[:, 0])
    worst = 0.0
    for g in GROUPS:
        scale = np.abs(A[:, g]).max()
        if g == GROUPS[-1]:
            scale = max(scale, np.abs(A[:, GROUPS[-3]]).max())
        if scale > 0.0:
            worst = max(worst, (np.abs(A[:, g] - B[:, g]).max(axis=0) / scale).max())
    return worst


@pytest.mark.parametrize("kernel_name", COMPILED_KERNELS)
def test_eq10_called_back_equals_the_built_in_twin(sm, kernel_name):
    """Eq. 10 as a Python law on a compiled kernel: the built-in twin's run on every column
    (rounding only: numpy's and Eigen's sums in another order), and the stiffness columns are
    what the callable returned."""
    case = _case()
    twin = run_case_compiled(case, sm, kernel_name)
    got = run_case_compiled(case, sm, kernel_name, controller=_callback(case, sm))
    assert (got.status, got.reason) == (twin.status, twin.reason) == ("ok", "")
    assert _worst_column(twin, got) < 1e-12
    kx = got.data.filter(like="Kx_").to_numpy()
    assert np.array_equal(kx, np.broadcast_to(case.impedance.Kx, kx.shape))


@pytest.mark.slow
@pytest.mark.parametrize("kernel_name", COMPILED_KERNELS)
def test_eq10_called_back_agrees_with_the_python_kernel(sm, kernel_name):
    """The same law object on the Python kernel (the oracle): within the tolerance of Eq. 10
    between kernels (tests/test_kernel.py, scenario ``eq10``, the same case)."""
    case = _case()
    law = _callback(case, sm)
    ref = simulate(case, sm, controller=law)
    got = run_case_compiled(case, sm, kernel_name, controller=law)
    assert (got.status, got.reason) == (ref.status, ref.reason) == ("ok", "")
    assert disagreement(ref, got) < FACTOR * PERTURBED["eq10"]


@pytest.mark.slow
def test_a_law_with_memory_agrees_with_the_python_kernel(sm):
    """A law with a state and no twin (Eq. 10 with a force integral) on both compiled kernels
    against the Python kernel, within ten times the Python kernel's own spread (its start
    moved by 1e-15 m along z); the integral acts (the run differs from Eq. 10's)."""
    case = _case()
    eq10 = build_controller(case, sm)
    law = CallbackLaw(Eq10ForceIntegral(eq10, 2.0, case.period), case.period)
    ref = simulate(case, sm, controller=law)
    y0 = rest_state(Kinematics(sm).x0)
    y0[2] += 1e-15
    spread = disagreement(ref, simulate(case, sm, controller=law, y0=y0))
    assert 0.0 < spread < 1e-11
    assert disagreement(ref, simulate(case, sm, controller=eq10)) > 1e-3
    for kernel_name in COMPILED_KERNELS:
        got = run_case_compiled(case, sm, kernel_name, controller=law)
        assert (got.status, got.reason) == (ref.status, ref.reason) == ("ok", "")
        assert disagreement(ref, got) < FACTOR * spread


class Failure(RuntimeError):
    pass


def _raising(at):
    def step(t, l, ld, Fe, x, xd):
        if t >= at:
            raise Failure(f"no forces at t = {t:.3f} s")
        return np.zeros(12)
    return step


class _StepOnly(CallbackLaw):
    """A law whose compiled step is ``f`` (its other members those of ``inner``)."""

    def __init__(self, inner, period, f):
        super().__init__(inner, period)
        self.f = f

    def compiled_step(self, state):
        return self.f


@pytest.mark.parametrize("kernel_name", COMPILED_KERNELS)
def test_an_exception_of_the_step_comes_out_unchanged(sm, kernel_name):
    """An exception raised by the callable leaves run_case and run_cases (on 2 threads, next to
    good cases) as itself: its type and message, not a status."""
    case = _case(duration=0.05)
    inner = build_controller(case, sm)
    bad = _StepOnly(inner, case.period, _raising(0.01))
    with pytest.raises(Failure, match=r"^no forces at t = 0\.010 s$"):
        run_case_compiled(case, sm, kernel_name, controller=bad)
    with pytest.raises(Failure, match=r"^no forces at t = 0\.010 s$"):
        run_cases_compiled([case] * 3, sm, kernel_name, threads=2,
                           controllers=[_callback(case, sm), bad, _callback(case, sm)])
    ok = run_cases_compiled([case] * 2, sm, kernel_name, threads=2, controllers=[_callback(case, sm)] * 2)
    assert [r.status for r in ok] == ["ok", "ok"]  # the kernel is still usable


@pytest.mark.parametrize("result,text", [
    (np.zeros(11), r"shape \(11,\) and dtype float64"),
    (np.zeros(12, np.float32), r"shape \(12,\) and dtype float32"),
    ([0.0] * 12, r"<class 'list'>"),
])
def test_a_result_of_another_shape_or_type_is_a_type_error(sm, result, text):
    case = _case(duration=0.01)
    law = _StepOnly(build_controller(case, sm), case.period, lambda *args: result)
    with pytest.raises(TypeError, match=rf"^the Python law's step returned .*{text}.*not a float64 array of 12"):
        run_case_compiled(case, sm, "pinocchio", controller=law)


def test_non_finite_forces_end_the_run_as_in_python(sm):
    """Leg forces that are not finite end the run as on the Python kernel (diverged, the
    same reason and samples)."""
    case = _case(duration=0.02)

    def step(t, l, ld, Fe, x, xd):
        return np.full(12, np.nan if t >= 0.005 else 0.0)

    class Law(_StepOnly):
        def step(self, state, m, ldd_true=None):
            return state, step(m.t, m.l, m.ld, m.Fe, None, None)[:6]

    law = Law(build_controller(case, sm), case.period, step)
    ref = simulate(case, sm, controller=law)
    got = run_case_compiled(case, sm, "taskspace", controller=law)
    assert (got.status, got.reason) == (ref.status, ref.reason) and ref.status == "diverged"
    assert got.data.shape == ref.data.shape


@pytest.mark.parametrize("kernel_name", COMPILED_KERNELS)
def test_two_threads_give_the_runs_one_by_one(sm, kernel_name):
    """run_cases on 2 threads with two Python laws (each case its own step and state, the law
    with memory among them): each run equal to the same case run alone."""
    case = _case(duration=0.1)
    other = _case(duration=0.1, Fd=(0.0, 0.0, -300.0, 0.0, 0.0, 0.0))
    eq10 = build_controller(other, sm)
    laws = [_callback(case, sm), CallbackLaw(Eq10ForceIntegral(eq10, 2.0, other.period), other.period)]
    together = run_cases_compiled([case, other], sm, kernel_name, threads=2, controllers=laws)
    for c, law, got in zip([case, other], laws, together):
        alone = run_case_compiled(c, sm, kernel_name, controller=law)
        assert got.status == alone.status == "ok"
        assert np.array_equal(got.data.to_numpy(), alone.data.to_numpy())


@pytest.mark.parametrize("name", ["eq10", "eq9"])
def test_noise_reaches_the_callable_as_for_the_built_in_law(sm, name):
    """With sensor noise, the callable gets at every sample the true signals of the log plus
    the kernel's noise rows (:func:`~stewart_pin.simulation.kernel.noise_array`, tested
    against plain draws in tests/test_kernel_contract.py; the pose and twist noisy for a law
    given the pose only), the first sample what the Python kernel's sensors give the same law,
    and the run is the built-in twin's (Eq. 10 to rounding; Eq. 9, whose dynamics the
    callable evaluates in Python, at the kernels' spread of tests/test_kernel.py)."""
    noise = SensorNoise(l=1e-6, ld=1e-5, Fe=0.5, x=1e-6, xd=1e-5)
    case = _case(name, duration=0.05, noise=noise, seed=7)
    calls, first = [], []
    law = _callback(case, sm, calls)
    got = run_case_compiled(case, sm, "pinocchio", controller=law)
    tolerance = 1e-12 if name == "eq10" else FACTOR * PERTURBED["eq9_noise"]
    assert _worst_column(run_case_compiled(case, sm, "pinocchio"), got) < tolerance
    assert len(calls) == len(got.data) and [c[0] for c in calls] == list(got.data[columns.TIME])
    rows = kernel.noise_array(case, len(got.data) - 1, law.needs_pose)
    for j, group in enumerate([columns.LEG_LENGTHS, columns.LEG_RATES, columns.WRENCH,
                               columns.POSE, columns.TWIST]):
        measured = np.array([c[1 + j] for c in calls])
        true = got.data[group].to_numpy()
        assert np.allclose(measured - true, rows[:, 6 * j:6 * j + 6], rtol=0.0,
                           atol=1e-14 * max(1.0, np.abs(true).max())), group
        assert np.any(rows[:, 6 * j:6 * j + 6]) == (j < 3 or law.needs_pose)

    class Recorded(CallbackLaw):
        def step(self, state, m, ldd_true=None):
            first.append(m)
            return super().step(state, m, ldd_true)

    simulate(dataclasses.replace(case, duration=case.period), sm,
             controller=Recorded(build_controller(case, sm), case.period))
    signals = ["l", "ld", "Fe"] + (["x", "xd"] if law.needs_pose else [])
    for j, signal in enumerate(signals):
        want = getattr(first[0], signal)
        assert np.allclose(calls[0][1 + j], want, rtol=1e-14, atol=1e-15), signal


def test_a_python_law_spec_needs_its_step(sm):
    ext = kernel._extension()
    case = _case(duration=0.01)
    spec = kernel.case_spec(case, sm, "pinocchio", controller=_callback(case, sm))
    assert spec.law.kind == ext.LawKind.python and callable(spec.python_step)
    ext.run_case(spec)
    spec.python_step = None
    with pytest.raises(ValueError, match=r"^CaseSpec\.python_step: "):
        ext.run_case(spec)
    with pytest.raises(TypeError, match=r"CaseSpec\.python_step: not callable"):
        spec.python_step = 3.0
