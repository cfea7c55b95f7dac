"""An environment of one's own (stewart_pin.simulation.environment_plugin) through the door
of the laws.

The test of the mechanism: studies/contact/own_environment.py writes the plane with Coulomb
friction from its equations; it must equal the built-in Plane (stewart_pin.simulation.
environment, a separate implementation) to 1e-9 relative in simulate and in every Monte Carlo
trial (spawned workers, the file gone: the text shipped). The central differences of a
plug-in's wrench are checked against the built-in spring-damper's exact linear form; a bad
plug-in is a one-line error naming its file, class and the time. On the compiled kernels
(the C++ calling the plug-in back at every Runge-Kutta stage) the same study gives the Python
kernel's time series (the oracle) and the built-in plane's on that kernel to the kernels'
agreement tolerance (1e-9 of each column group's range, as tests/test_contact.py), and a bad
plug-in the very line the Python kernel prints.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import pickle
import shutil
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import assert_one_line_error, run_in_process

from stewart_pin import columns
from stewart_pin.analysis.metrics import contact_metrics
from stewart_pin.errors import PluginError
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.simulation.environment import Plane, SpringDamper, believed_environment
from stewart_pin.simulation.environment_plugin import PluginEnvironment, load_environment
from stewart_pin.studies.reader import load_study

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "studies" / "contact" / "own_environment.toml"
ENV_FILE = ROOT / "studies" / "contact" / "own_environment.py"
RTOL = 1e-9
GROUPS = {"pose": columns.POSE, "twist": columns.TWIST, "leg_forces": columns.LEG_FORCES,
          "wrench": columns.WRENCH, "impedance_error": columns.IMPEDANCE_ERROR}


def builtin_twin(case):
    """The case with the built-in plane of the same keys in place of the plug-in."""
    o = case.environment.options
    return dataclasses.replace(case, environment=Plane.make(o["normal"], o["point"], o["Ke"], o["Be"],
                                                            o["friction"]))


def assert_same_series(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert list(a.columns) == list(b.columns) and len(a) == len(b) > 1
    for name, cols in GROUPS.items():
        x, y = a[list(cols)].to_numpy(), b[list(cols)].to_numpy()
        scale = np.abs(x).max()
        assert np.abs(x - y).max() <= RTOL * scale, (name, np.abs(x - y).max() / scale)


@pytest.mark.slow
def test_shipped_own_plane_simulates_as_the_builtin_plane(sm):
    study = load_study(SHIPPED, ["study.duration=0.25"])
    for name in ("reference", "eq9_integral"):
        own = study.case(name)
        assert isinstance(own.environment, PluginEnvironment) and own.kernel == "python"
        a, b = run_case(builtin_twin(own), sm), run_case(own, sm)
        assert a.status == b.status == "ok"
        assert_same_series(a.data, b.data)
        ca, cb = contact_metrics(a), contact_metrics(b)  # its normal: the contact figures of a plane
        for key in ("first_contact_s", "contact_losses", "peak_contact_force_N", "final_normal_force_N",
                    "final_tangential_force_N", "slip_m", "time_in_contact_s"):
            assert np.isfinite(cb[key]) and abs(ca[key] - cb[key]) <= RTOL * max(abs(ca[key]), 1.0), key
    # the friction acted: the tip is stuck early on (tangential force below mu Fn, no slip)
    fe = a.data[list(columns.WRENCH)].to_numpy()
    assert np.abs(fe[:, 0]).max() > 1.0


def test_own_plane_state_linear_form_and_pickle_equal_the_builtin():
    own = load_environment(f"{ENV_FILE}:OwnPlane", {"normal": [0.3, 0.0, -1.0], "point": [0.0, 0.0, 0.501],
                                                    "Ke": 2e5, "Be": 40.0, "friction": 0.4})
    plane = Plane.make([0.3, 0.0, -1.0], [0.0, 0.0, 0.501], 2e5, 40.0, 0.4)
    rng = np.random.default_rng(3)
    s1, s2 = own.initial_state(), plane.initial_state()
    for _ in range(50):  # a random walk into, along and out of the plane
        x = np.r_[rng.normal(0, 2e-3, 2), 0.5 + rng.normal(0.0, 2e-3), rng.normal(0, 1e-3, 3)]
        xd = rng.normal(0, 0.05, 6)
        np.testing.assert_allclose(own.wrench(x, xd, s1), plane.wrench(x, xd, s2), rtol=0, atol=1e-9)
        s1, s2 = own.advance(s1, x, xd), plane.advance(s2, x, xd)
        np.testing.assert_allclose(s1, s2, rtol=0, atol=1e-15)
    for got, want in zip(own.linearize(own.xe, np.zeros(6)), plane.linearize(plane.xe, np.zeros(6))):
        np.testing.assert_allclose(got, want, rtol=1e-12)
    back = pickle.loads(pickle.dumps(own))  # a worker rebuilds it from the shipped text
    assert back.options == own.options and back.source.sha256 == own.source.sha256
    np.testing.assert_array_equal(back.wrench(x, xd, s1), own.wrench(x, xd, s1))


SPRING = textwrap.dedent("""
    import numpy as np

    class Spring:                       # no state, no linearize: central differences
        def __init__(self, Ke=1e5, Be=50.0, z=0.5):
            self.Ke, self.Be = np.array([Ke, 2 * Ke, 3 * Ke, 10.0, 20.0, 30.0]), Be
            self.xe = np.array([0.0, 0.0, z, 0.0, 0.0, 0.0])
        def wrench(self, x, xd):
            return -self.Ke * (x - self.xe) - self.Be * xd
""")


def test_central_differences_equal_the_exact_linear_form_and_believed_rebuilds(tmp_path):
    (tmp_path / "spring.py").write_text(SPRING)
    env = load_environment("spring.py:Spring", {"Ke": 3e4}, tmp_path)
    twin = SpringDamper.make([3e4, 6e4, 9e4, 10.0, 20.0, 30.0], 50.0, [0, 0, 0.5, 0, 0, 0])
    x = np.array([1e-3, -2e-3, 0.499, 0.01, 0.0, -0.02])
    for got, want in zip(env.linearize(x, np.zeros(6)), twin.linearize(x, np.zeros(6))):
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6)
    believed = believed_environment(dataclasses.replace(env, believed={"Ke": 1e6}))
    assert believed.obj.Ke[0] == 1e6 and env.obj.Ke[0] == 3e4  # the plant keeps the true one


STUDY = textwrap.dedent("""
    [study]
    name = "bad_env"
    duration = 0.02
    dt = 0.001
    control_rate = 1000.0
    kernel = "python"

    [environment]
    kind = "{kind}"

    [task]
    Fd = [0.0, 0.0, -100.0, 0.0, 0.0, 0.0]

    [[case]]
    name = "a"
    law = "eq9"
    params = "exact"
""")

BAD = textwrap.dedent("""
    import numpy as np

    class Base:
        xe = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
        def wrench(self, x, xd):
            return np.zeros(6) if x[2] < 0.0 else self.bad(x)

    class Shape(Base):
        def bad(self, x):
            return np.zeros(3)

    class NotFinite(Base):
        def bad(self, x):
            return np.full(6, np.nan)

    class Raises(Base):
        def bad(self, x):
            raise RuntimeError("surface gone")

    class AdvanceRaises(Base):
        def initial_state(self):
            return np.zeros(2)
        def wrench(self, x, xd, state):
            return np.zeros(6)
        def advance(self, state, x, xd):
            raise RuntimeError("anchor lost")
""")


@pytest.mark.parametrize("cls, what", [("Shape", "returned shape (3,), not (6,)"),
                                       ("NotFinite", "returned a non-finite value"),
                                       ("Raises", "wrench raised RuntimeError: surface gone")])
def test_a_bad_environment_is_one_line_naming_file_class_and_time(capsys, tmp_path, cls, what):
    (tmp_path / "bad.py").write_text(BAD)
    (tmp_path / "s.toml").write_text(STUDY.format(kind=f"bad.py:{cls}"))
    proc = run_in_process(capsys, "simulate", tmp_path / "s.toml", "--out", tmp_path / "o")
    assert_one_line_error(proc, f"{tmp_path / 'bad.py'}:{cls}", what, "at t = 0 s")


def test_missing_file_class_and_refused_are_one_line(capsys, tmp_path, monkeypatch):
    (tmp_path / "bad.py").write_text(BAD)
    for kind, names in (("gone.py:Shape", (str(tmp_path / "gone.py"), "cannot read the environment file")),
                        ("bad.py:Nothing", (str(tmp_path / "bad.py"), "no class 'Nothing'")),
                        ("no_such_environment", ("kind must be one of", "stewart_pin.environments"))):
        (tmp_path / "s.toml").write_text(STUDY.format(kind=kind))
        proc = run_in_process(capsys, "simulate", tmp_path / "s.toml", "--out", tmp_path / "o")
        assert_one_line_error(proc, "[environment]", *names)
    monkeypatch.setenv("STEWART_PIN_NO_PLUGINS", "1")
    (tmp_path / "s.toml").write_text(STUDY.format(kind="bad.py:Shape"))
    proc = run_in_process(capsys, "simulate", tmp_path / "s.toml", "--out", tmp_path / "o")
    assert_one_line_error(proc, "bad.py:Shape", "plug-ins are refused")


ENTRY_POINT_MODULE = textwrap.dedent("""
    import numpy as np

    class Wall:
        def __init__(self, Ke=1e5):
            self.Ke, self.xe = Ke, np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
        def wrench(self, x, xd):
            return np.r_[0.0, 0.0, min(0.0, -self.Ke * (x[2] - 0.5)), 0.0, 0.0, 0.0]
""")


def test_an_installed_entry_point_and_a_module_class(tmp_path, monkeypatch):
    (tmp_path / "mylab_walls.py").write_text(ENTRY_POINT_MODULE)
    dist = tmp_path / "mylab_walls-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: mylab-walls\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[stewart_pin.environments]\nmylab_wall = mylab_walls:Wall\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    x = np.array([0.0, 0.0, 0.501, 0.0, 0.0, 0.0])
    for spec in ("mylab_wall", "mylab_walls:Wall"):
        env = load_environment(spec, {"Ke": 2e5})
        np.testing.assert_allclose(env.wrench(x, np.zeros(6)), [0, 0, -200.0, 0, 0, 0], rtol=1e-12)
        assert env.source.path == str((tmp_path / "mylab_walls.py").resolve())
    with pytest.raises(PluginError, match="entry-point group stewart_pin.environments"):
        load_environment("mylab_ceiling")


MC = textwrap.dedent("""
    [montecarlo]
    trials = 2
    seed = 7
    laws = ["eq9_integral"]

    [montecarlo.errors.platform_mass]
    distribution = "uniform"
    low = -0.3
    high = 0.3
""")


@pytest.mark.slow
def test_montecarlo_ships_the_environment_file_and_on_a_compiled_kernel_equals_the_builtin(sm, tmp_path):
    from stewart_pin.montecarlo import load_montecarlo, run_montecarlo

    folder = tmp_path / "study"
    folder.mkdir()
    text = SHIPPED.read_text() + MC
    (folder / "own.toml").write_text(text)
    (folder / "plane.toml").write_text(text.replace('kind = "own_environment.py:OwnPlane"', 'kind = "plane"'))
    shutil.copy(ENV_FILE, folder / ENV_FILE.name)
    sets = ["study.duration=0.1"]  # the plug-in on a compiled kernel, the built-in plane on Python's
    own = load_montecarlo(folder / "own.toml", overrides=sets + ['study.kernel="pinocchio"'])
    plane = load_montecarlo(folder / "plane.toml", overrides=sets)
    assert {c.kernel for c in own.cases.values()} == {"pinocchio"} != {c.kernel for c in plane.cases.values()}
    raw = (folder / ENV_FILE.name).read_bytes()
    (folder / ENV_FILE.name).unlink()  # the spawned workers must use the text shipped with the task
    a = run_montecarlo(own, tmp_path / "own", model=sm, workers=2).table.set_index(["trial", "law"])
    b = run_montecarlo(plane, tmp_path / "plane", model=sm, workers=1).table.set_index(["trial", "law"])
    assert set(a["status"]) == {"ok"} and list(a.index) == list(b.index)
    for col in a.columns:
        if "wall" in col or not pd.api.types.is_float_dtype(a[col]):
            continue
        x, y = a[col].to_numpy(), b[col].to_numpy()
        ok = np.isfinite(y)
        np.testing.assert_array_equal(np.isfinite(x), ok)
        scale = 300.0 if col.endswith(("_N", "_Nm")) else np.abs(y[ok]).max(initial=0.0)
        assert np.abs(x[ok] - y[ok]).max(initial=0.0) <= RTOL * max(scale, 1.0), col
    manifest = json.loads((tmp_path / "own" / "manifest.json").read_text())
    record = manifest["environment_plugin"]
    assert record["sha256"] == hashlib.sha256(raw).hexdigest() and record["class"] == "OwnPlane"


def test_own_plane_stability_verdict_equals_the_builtin(sm):
    """The linear verdict about the equilibrium in contact: the same poles as the built-in
    plane's (its linearize against Plane.linearize, through ClosedLoop); a plane out of reach
    ("no contact at the equilibrium", through in_contact) alike."""
    from stewart_pin.analysis.stability import linear_verdict

    case = load_study(SHIPPED).case("eq9_integral")
    a, b = linear_verdict(builtin_twin(case), sm), linear_verdict(case, sm)
    assert a.stable == b.stable
    pa, pb = np.sort_complex(np.asarray(a.poles)), np.sort_complex(np.asarray(b.poles))
    assert pa.size == pb.size > 0
    np.testing.assert_allclose(pb, pa, rtol=1e-6)
    far = dataclasses.replace(case, environment=dataclasses.replace(
        case.environment, options={**case.environment.options, "point": [0.0, 0.0, 0.6]}))
    with pytest.raises(Exception, match="no contact at the equilibrium") as own:
        linear_verdict(far, sm)
    with pytest.raises(Exception, match="no contact at the equilibrium") as builtin:
        linear_verdict(builtin_twin(far), sm)
    assert type(own.value) is type(builtin.value)


@pytest.mark.slow
def test_montecarlo_drawing_an_own_environments_key_in_workers_without_the_file(sm, tmp_path):
    """[montecarlo.vary] environment.Ke: each trial re-reads the study, naming the file again;
    the spawned workers read its shipped text (the file is gone) and every trial equals the
    built-in plane's with the same draw."""
    from stewart_pin.montecarlo import load_montecarlo, run_montecarlo

    vary = MC + '\n[montecarlo.vary."environment.Ke"]\ndistribution = "loguniform"\nlow = 5e4\nhigh = 2e5\n'
    folder = tmp_path / "study"
    folder.mkdir()
    text = SHIPPED.read_text() + vary
    (folder / "own.toml").write_text(text)
    (folder / "plane.toml").write_text(text.replace('kind = "own_environment.py:OwnPlane"', 'kind = "plane"'))
    shutil.copy(ENV_FILE, folder / ENV_FILE.name)
    sets = ["study.duration=0.05"]
    own = load_montecarlo(folder / "own.toml", overrides=sets)
    plane = load_montecarlo(folder / "plane.toml", overrides=sets)
    (folder / ENV_FILE.name).unlink()
    a = run_montecarlo(own, tmp_path / "own", model=sm, workers=2).table.set_index(["trial", "law"])
    b = run_montecarlo(plane, tmp_path / "plane", model=sm, workers=1).table.set_index(["trial", "law"])
    assert set(a["status"]) <= {"ok", "verdict_failed"} and list(a.index) == list(b.index)
    assert a.filter(like="Ke").nunique().max() == 2  # two trials, two drawn stiffnesses
    for col in ("final_force_z_N", "rms_force_diff_to_reference_N"):
        np.testing.assert_allclose(a[col].to_numpy(), b[col].to_numpy(), rtol=0, atol=RTOL * 300.0)


def assert_kernels_agree(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Two kernels' time series: every column group to 1e-9 of its range (tests/test_contact.py);
    the impedance error (a residual of wrenches, zero to rounding for an exact law) to 1e-9 of
    the wrench's range."""
    assert list(a.columns) == list(b.columns) and len(a) == len(b) > 1
    wrench = np.ptp(a[list(columns.WRENCH)].to_numpy())
    for name, cols in GROUPS.items():
        x, y = a[list(cols)].to_numpy(), b[list(cols)].to_numpy()
        scale = max(wrench, 1.0) if name == "impedance_error" else max(np.ptp(x), 1e-12)
        assert np.abs(x - y).max() <= 1e-9 * scale, name


@pytest.mark.slow
@pytest.mark.parametrize("kernel", ["pinocchio", "taskspace"])
def test_shipped_own_plane_on_a_compiled_kernel_equals_python_and_the_builtin(sm, kernel):
    """The plane with friction (its state: the stick anchor, advanced once per step) on a
    compiled kernel: the Python kernel's series and the built-in plane's on the same kernel,
    from rest and from a given anchor (env_state0: a resumed run); the contact figures alike."""
    case = load_study(SHIPPED, ["study.duration=0.1"]).case("eq9_integral")
    anchor = np.r_[1.0, 0.0002, 0.0, 0.5]  # stuck 0.2 mm along x of the start
    for state in (None, anchor):
        own = run_case(case, sm, kernel=kernel, env_state0=state)
        oracle = run_case(case, sm, kernel="python", env_state0=state)
        builtin = run_case(builtin_twin(case), sm, kernel=kernel, env_state0=state)
        assert own.status == oracle.status == builtin.status == "ok"
        assert_kernels_agree(oracle.data, own.data)
        assert_kernels_agree(builtin.data, own.data)
    fe = own.data[list(columns.WRENCH)].to_numpy()
    assert np.abs(fe[:, 0]).max() > 1.0 and fe[:, 2].min() < -100.0  # pressed, friction acting
    ca, cb = contact_metrics(builtin), contact_metrics(own)
    for key in ("first_contact_s", "peak_contact_force_N", "final_tangential_force_N", "slip_m"):
        assert np.isfinite(cb[key]) and abs(ca[key] - cb[key]) <= 1e-9 * max(abs(ca[key]), 1.0), key


@pytest.mark.parametrize("kernel", ["pinocchio", "taskspace"])
def test_a_stateless_own_environment_on_a_compiled_kernel_equals_python(sm, tmp_path, kernel):
    """A plug-in without state (no advance called) on a compiled kernel: the Python kernel's
    series, and the built-in spring-damper's of the same stiffnesses on that kernel."""
    (tmp_path / "spring.py").write_text(SPRING)
    env = load_environment("spring.py:Spring", {"Ke": 3e4}, tmp_path)
    twin = SpringDamper.make([3e4, 6e4, 9e4, 10.0, 20.0, 30.0], 50.0, [0, 0, 0.5, 0, 0, 0])
    case = dataclasses.replace(load_study(SHIPPED, ["study.duration=0.05"]).case("reference"), environment=env)
    own, oracle = run_case(case, sm, kernel=kernel), run_case(case, sm, kernel="python")
    builtin = run_case(dataclasses.replace(case, environment=twin), sm, kernel=kernel)
    assert own.status == oracle.status == builtin.status == "ok"
    assert_kernels_agree(oracle.data, own.data)
    assert_kernels_agree(builtin.data, own.data)


LIMIT = textwrap.dedent("""
    import numpy as np

    class Limit:                        # a plane that gives way beyond 2 mm of penetration
        xe = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
        def wrench(self, x, xd):
            depth = x[2] - 0.5
            if depth > 2e-3:
                raise RuntimeError(f"worn through at {depth * 1e3:.1f} mm")
            return np.r_[0.0, 0.0, min(0.0, -1e5 * depth - 50.0 * xd[2]), 0.0, 0.0, 0.0]
""")


@pytest.mark.parametrize("cls", ["Shape", "NotFinite", "Raises", "AdvanceRaises"])
def test_a_bad_environment_on_a_compiled_kernel_is_the_python_kernels_line(capsys, tmp_path, cls):
    """A plug-in whose wrench raises, returns another shape or a non-finite value, or whose
    advance raises, on a compiled kernel: the one line the Python kernel prints (file, class,
    what, time), exit 1."""
    (tmp_path / "bad.py").write_text(BAD)
    lines = {}
    for kernel in ("python", "pinocchio"):
        (tmp_path / "s.toml").write_text(STUDY.format(kind=f"bad.py:{cls}").replace("python", kernel))
        proc = run_in_process(capsys, "simulate", tmp_path / "s.toml", "--out", tmp_path / "o")
        lines[kernel] = assert_one_line_error(proc, f"{tmp_path / 'bad.py'}:{cls}", "at t = 0 s")
    assert lines["pinocchio"] == lines["python"]


@pytest.mark.slow
def test_a_failing_environment_keeps_the_finished_case_on_a_compiled_kernel(capsys, tmp_path):
    """Two cases on a compiled kernel, the second pressing deeper than the plug-in allows: the
    Python kernel's line (the time of the failing step), the first case's outputs written."""
    (tmp_path / "limit.py").write_text(LIMIT)
    text = STUDY.format(kind="limit.py:Limit").replace("duration = 0.02", "duration = 0.1") + textwrap.dedent("""
        [[case]]
        name = "deep"
        law = "eq9"
        params = "exact"
        Fd = [0.0, 0.0, -400.0, 0.0, 0.0, 0.0]
    """)
    text = text.replace("[task]\n", "[task]\nstart = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]\n")
    lines = {}
    for kernel in ("python", "taskspace"):
        (tmp_path / "s.toml").write_text(text.replace('kernel = "python"', f'kernel = "{kernel}"'))
        out = tmp_path / kernel
        proc = run_in_process(capsys, "simulate", tmp_path / "s.toml", "--out", out, "--quiet")
        lines[kernel] = assert_one_line_error(proc, f"{tmp_path / 'limit.py'}:Limit", "worn through",
                                              "the 1 finished cases are written")
        assert list(pd.read_csv(out / "metrics.csv")["case"]) == ["a"]
    assert lines["taskspace"] == lines["python"].replace(str(tmp_path / "python"), str(tmp_path / "taskspace"))


def test_the_kernels_bridge_checks_what_it_is_given(sm, tmp_path):
    """The bridge itself (a spec's callables replaced): a result of another shape or dtype is
    a TypeError naming what it was, a spec of kind python without callables is refused naming
    the field, a setting that is not a pair of callables too."""
    from stewart_pin.simulation import kernel

    ext = kernel._extension()
    (tmp_path / "spring.py").write_text(SPRING)
    env = load_environment("spring.py:Spring", {}, tmp_path)
    case = dataclasses.replace(load_study(SHIPPED, ["study.duration=0.01"]).case("reference"), environment=env)
    spec = kernel.case_spec(case, sm, "pinocchio")
    assert spec.env.kind == ext.EnvironmentKind.python and spec.env.python[1] is None  # no state: no advance
    e = spec.env
    for result, text in ((np.zeros(3), r"shape \(3,\) and dtype float64"),
                         (np.zeros(6, np.float32), r"shape \(6,\) and dtype float32"), ([0.0] * 6, "<class 'list'>")):
        e.python = (lambda t, x, xd, state, r=result: r, None)
        spec.env = e
        with pytest.raises(TypeError, match=rf"^the Python environment's wrench returned .*{text}, not a float64 "
                                            "array of 6 values$"):
            ext.run_case(spec)
    e.python = None
    spec.env = e
    with pytest.raises(ValueError, match=r"^CaseSpec\.env\.python: "):
        ext.run_case(spec)
    with pytest.raises(TypeError, match=r"not a pair \(wrench, advance or None\) of callables"):
        e.python = (1.0, None)


def test_a_spec_run_twice_and_two_threads_give_the_run_alone(sm):
    """The state lives in each run's copy of the environment: the same spec run twice, and two
    cases on two threads (calling Python in turns), give the run alone, bit for bit."""
    from stewart_pin.simulation import kernel

    case = load_study(SHIPPED, ["study.duration=0.05"]).case("eq9_integral")
    spec = kernel.case_spec(case, sm, "taskspace")
    first, again = kernel._extension().run_case(spec)[0], kernel._extension().run_case(spec)[0]
    np.testing.assert_array_equal(first, again)
    alone = kernel.run_case_compiled(case, sm, "taskspace")
    np.testing.assert_array_equal(alone.data.to_numpy(), first)
    for r in kernel.run_cases_compiled([case, case], sm, "taskspace", threads=2):
        assert r.status == "ok"
        np.testing.assert_array_equal(r.data.to_numpy(), first)
