"""A law of one's own (stewart_pin.control.plugin) through every command.

The test of the mechanism: studies/own_law/eq10_law.py writes Eq. 10 from its equation with
the context alone; it must equal the built-in Eq. 10 (stewart_pin.control.laws, a separate
implementation) to 1e-9 relative in simulate, stability (poles) and Monte Carlo (every
trial). A law no one ships (a PD on forward kinematics plus a force integral, written here
from the protocol of the module docstring) runs through every command, and its integral
brings the contact wrench to Fd at the loop's equilibrium (an analytic property of the law).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import assert_one_line_error, run, run_in_process
from scipy.optimize import linear_sum_assignment

from stewart_pin import columns
from stewart_pin.control.laws import ImpedanceModel, LinearGains
from stewart_pin.control.plugin import PluginLaw, law_entry, load_plugin_class
from stewart_pin.control.registry import PLUGIN_ENTRIES
from stewart_pin.errors import PluginError, StudyError
from stewart_pin.simulation.case import Case, build_controller
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "studies" / "own_law" / "eq10_plugin.toml"
SHIPPED_MC = ROOT / "studies" / "own_law" / "eq10_plugin.toml"  # its [montecarlo] section
LAW_FILE = ROOT / "studies" / "own_law" / "eq10_law.py"
RTOL = 1e-9

KERNELS = ["python", "pinocchio", "taskspace"]
GROUPS = {"pose": columns.POSE, "twist": columns.TWIST, "leg_lengths": columns.LEG_LENGTHS,
          "leg_rates": columns.LEG_RATES, "leg_forces": columns.LEG_FORCES, "wrench": columns.WRENCH,
          "stiffness": columns.STIFFNESS, "impedance_error": columns.IMPEDANCE_ERROR}


def assert_same_series(a: pd.DataFrame, b: pd.DataFrame, rtol: float = RTOL) -> None:
    """Every logged signal equal to ``rtol`` relative to the largest value of its group (a
    component that is zero by symmetry is compared at the scale of its group)."""
    assert list(a.columns) == list(b.columns) and len(a) == len(b) > 1
    np.testing.assert_array_equal(a[columns.TIME].to_numpy(), b[columns.TIME].to_numpy())
    for name, cols in GROUPS.items():
        x, y = a[list(cols)].to_numpy(), b[list(cols)].to_numpy()
        scale = np.abs(x).max()
        assert np.abs(x - y).max() <= rtol * scale, (name, np.abs(x - y).max() / scale)


def matched_poles(p1, p2) -> float:
    """The largest relative distance between two pole sets, each pole matched to one other."""
    p1, p2 = np.asarray(p1), np.asarray(p2)
    assert p1.shape == p2.shape
    r, c = linear_sum_assignment(np.abs(p1[:, None] - p2[None, :]))
    return float(np.max(np.abs(p1[r] - p2[c]) / np.abs(p1[r])))


def shipped(*overrides):
    return load_study(SHIPPED, overrides=list(overrides))


@pytest.mark.slow
@pytest.mark.parametrize("kernel", KERNELS)
def test_shipped_eq10_law_simulates_as_the_builtin(sm, kernel):
    study = shipped(f"study.kernel={kernel}", "study.duration=0.1")
    builtin, own = study.case("eq10"), study.case("eq10_plugin")
    assert own.law == "eq10_law.py:Eq10" and own.law_options == {"stiffness_scale": 1.0}
    a, b = run_case(builtin, sm), run_case(own, sm)
    assert a.status == b.status == "ok"
    assert_same_series(a.data, b.data)
    if kernel != "python":  # the compiled run with the Python law equals the Python kernel's
        assert_same_series(run_case(own, sm, kernel="python").data, b.data, 1e-9)


@pytest.mark.slow
def test_shipped_eq10_law_has_the_builtin_poles(sm):
    from stewart_pin.analysis.stability import linearize

    study = shipped()
    one, two = linearize(study.case("eq10"), sm), linearize(study.case("eq10_plugin"), sm)
    import control as ct

    assert matched_poles(ct.poles(one.discrete), ct.poles(two.discrete)) <= RTOL
    assert matched_poles(ct.poles(one.continuous), ct.poles(two.continuous)) <= RTOL


@pytest.mark.slow
def test_central_differences_equal_the_exact_linear_form(sm):
    """The route without ``linear_form``: central differences of step give the law's exact
    (linear) gain, and the loop's poles those of the built-in Eq. 10."""
    from stewart_pin.analysis.stability import ClosedLoop

    case = shipped().case("eq10_plugin")
    law = build_controller(case, sm)
    loop = ClosedLoop(case, sm, law)
    X = loop.equilibrium_within_reach()
    op = loop.operating_point(X)
    (_, _, _, D_exact), route = law.sampled_matrices(op)
    assert route == "the law's linear form"
    law.obj.linear_form = None  # the instance has no linear form now: step is differentiated
    (A, B, C, D_fd), route = law.sampled_matrices(op)
    assert route == "central differences of step" and A.shape == (0, 0)
    assert np.abs(D_fd - D_exact).max() <= 1e-7 * np.abs(D_exact).max()
    import control as ct

    builtin = ClosedLoop(shipped().case("eq10"), sm).linearize()
    assert matched_poles(ct.poles(builtin.discrete), ct.poles(loop.linearize(X).discrete)) <= 1e-6


@pytest.mark.slow
def test_shipped_eq10_law_montecarlo_every_trial(sm, tmp_path):
    """Every trial of eq10_law.py:Eq10 equals the built-in Eq. 10's; spawned workers get the
    law from the shipped source (the file is gone when they start); the manifest records its
    sha256; --resume refuses a changed file."""
    from stewart_pin.montecarlo import load_montecarlo, run_montecarlo

    folder = tmp_path / "study"
    folder.mkdir()
    shutil.copy(SHIPPED_MC, folder / SHIPPED_MC.name)
    shutil.copy(LAW_FILE, folder / LAW_FILE.name)
    sets = ["study.kernel=python", "study.duration=0.1"]
    study = load_montecarlo(folder / SHIPPED_MC.name, trials=2, overrides=sets)
    text = (folder / LAW_FILE.name).read_bytes()
    (folder / LAW_FILE.name).unlink()  # the spawned workers must use the text shipped with the task
    out = tmp_path / "mc"
    run = run_montecarlo(study, out, model=sm, workers=2)
    table = run.table.set_index(["trial", "law"])
    assert set(table["status"]) == {"ok"}
    for trial in range(2):
        a, b = table.loc[(trial, "eq10")], table.loc[(trial, "eq10_law.py:Eq10")]
        for col in table.columns:
            if "wall" not in col and isinstance(a[col], (float, np.floating)) and np.isfinite(a[col]):
                scale = 500.0 if col.endswith(("_N", "_Nm")) else abs(a[col])  # |Fd| for wrenches
                assert abs(a[col] - b[col]) <= RTOL * max(scale, abs(a[col])), (trial, col, a[col], b[col])
    manifest = json.loads((out / "manifest.json").read_text())
    record = manifest["plugins"]["eq10_law.py:Eq10"]
    assert record["sha256"] == hashlib.sha256(text).hexdigest() and record["class"] == "Eq10"
    (folder / LAW_FILE.name).write_bytes(text + b"\n# changed\n")
    PLUGIN_ENTRIES.pop("eq10_law.py:Eq10", None)
    changed = load_montecarlo(folder / SHIPPED_MC.name, trials=2, overrides=sets)
    with pytest.raises(StudyError, match=r"made with another eq10_law.py:Eq10 .*refusing to resume"):
        run_montecarlo(changed, out, model=sm, workers=1, resume=True)
    PLUGIN_ENTRIES.pop("eq10_law.py:Eq10", None)


def test_options_reach_the_law_from_set(sm):
    study = shipped("case.eq10_plugin.options.stiffness_scale=2.0")
    case = study.case("eq10_plugin")
    assert case.law_options == {"stiffness_scale": 2.0}
    law = build_controller(case, sm)
    imp = case.impedance
    doubled = ImpedanceModel(imp.Mx, imp.Bx, 2.0 * imp.Kx)  # Eq. 10's Kp with Kx doubled, built-in code
    expected = LinearGains.from_linearization(law.context.linearization, doubled).Kp
    assert np.abs(law.obj.Kp - expected).max() <= 1e-12 * np.abs(expected).max()
    with pytest.raises(StudyError, match="options apply only to a law of one's own"):
        shipped("case.eq10.options.stiffness_scale=2.0")


@pytest.mark.slow
def test_a_class_from_python_and_the_builtin_agree(sm):
    cls = load_plugin_class(f"{LAW_FILE}:Eq10").cls
    Fd = [0, 0, -500, 0, 0, 0]
    own = Case.make(cls, Fd, 0.05, kernel="python")
    assert own.law == f"{cls.__module__}:{cls.__qualname__}" and own.name == "Eq10"
    assert law_entry(own.law).label == "Eq. 10 (plug-in)"
    builtin = Case.make("eq10", Fd, 0.05, kernel="python")
    assert_same_series(run_case(builtin, sm).data, run_case(own, sm).data)


def test_compiled_step_follows_the_contract(sm):
    """compiled_step's callable: six leg forces then the logged stiffness, from a fresh object
    (its own state), and a PluginError for a bad output."""
    case = shipped().case("eq10_plugin")
    law = build_controller(case, sm)
    cc = law.compiled_constants()
    assert cc.kind == "python" and cc.believed is None
    np.testing.assert_array_equal(cc.values["Kx"], case.impedance.Kx)
    kin = law.context.dynamics.kin
    x = kin.x0 + np.array([0.001, 0, 0.002, 0, 0.01, 0])
    l, ld, Fe = kin.leg_lengths(x), np.full(6, 0.01), np.array([0, 0, -100.0, 0, 0, 0])
    f = law.compiled_step(law.initial_state())
    out = f(0.0, l, ld, Fe, x, np.zeros(6))
    assert out.shape == (12,)
    builtin = build_controller(shipped().case("eq10"), sm)
    from stewart_pin.control.sensing import LegMeasurement

    _, tau = builtin.step(builtin.initial_state(), LegMeasurement(0.0, l, ld, Fe))
    assert np.abs(out[:6] - tau).max() <= 1e-9 * np.abs(tau).max()
    np.testing.assert_array_equal(out[6:], case.impedance.Kx)
    law.obj.step = lambda m: np.zeros(5)  # the callable has its own object: unaffected
    assert f(0.0, l, ld, Fe, x, np.zeros(6)).shape == (12,)


# --- a law no one ships, written from the protocol of the docs -------------------------------

PD_LAW = '''
import numpy as np


class PDForceIntegral:
    """A PD on the pose from forward kinematics, plus an integral of the force error."""

    label = "PD + force integral"
    tunable = {"ki": (5.0, 40.0)}

    def __init__(self, context, ki=20.0):
        self.dyn, self.x0, self.Fd, self.T = context.dynamics, context.x0, context.Fd, context.period
        self.kp, self.kd, self.ki = context.impedance.Kx, context.impedance.Bx, ki
        self.state = np.zeros(6)  # the integral of Fe - Fd (N s): all the law's memory

    def step(self, m):
        x = self.dyn.kin.forward(m.l, self.x0)
        J = self.dyn.kin.jacobian(x)
        xd = np.linalg.solve(J, m.ld)
        self.state = self.state + self.T * (m.Fe - self.Fd)
        wrench = -self.kp * (x - self.x0) - self.kd * xd - self.Fd + self.ki * self.state
        return self.dyn.holding_forces(x) + np.linalg.solve(self.dyn.D(x), wrench)
'''

STUDY = '''
[study]
name = "own_pd"
duration = {duration}

[task]
Fd = [0.0, 0.0, -200.0, 0.0, 0.0, 0.0]

[estimates.table1]
platform_mass = 10.0
upper_leg_mass = 1.5
lower_leg_mass = 5.0

[[case]]
name = "pd"
law = "pd_law.py:PDForceIntegral"
params = "table1"

[case.options]
ki = 20.0
'''

MC_STUDY = '''
[study]
name = "own_pd_mc"
duration = {duration}

[task]
Fd = [0.0, 0.0, -200.0, 0.0, 0.0, 0.0]

[montecarlo]
trials = 1
laws = ["eq10", "pd_law.py:PDForceIntegral"]

[montecarlo.options.PDForceIntegral]
ki = 20.0

[montecarlo.errors.platform_mass]
distribution = "uniform"
low = -0.3
high = 0.3
'''


@pytest.fixture
def pd_folder(tmp_path):
    (tmp_path / "pd_law.py").write_text(PD_LAW)
    (tmp_path / "pd.toml").write_text(STUDY.format(duration=0.3))
    (tmp_path / "pd_mc.toml").write_text(MC_STUDY.format(duration=0.05))
    yield tmp_path
    for key in [k for k in PLUGIN_ENTRIES if k.startswith("pd_law.py")]:
        del PLUGIN_ENTRIES[key]


@pytest.mark.slow
def test_unshipped_law_equilibrium_holds_fd(sm, pd_folder):
    """Its integral makes Fe = Fd at any rest: the equilibrium the analysis finds (by the
    continuous reading of the sampled law) has it, and the loop there is stable."""
    from stewart_pin.analysis.stability import ClosedLoop

    case = load_study(pd_folder / "pd.toml").case("pd")
    loop = ClosedLoop(case, sm)
    X = loop.equilibrium_within_reach()
    Fe = case.environment.wrench(X[:6], X[6:12])
    assert np.abs(Fe - case.Fd).max() <= 1e-6 * np.abs(case.Fd).max()
    assert loop.linearize(X).verdict().stable


@pytest.mark.slow
def test_unshipped_law_through_every_command(pd_folder, capsys):
    (pd_folder / "pd.toml").write_text(STUDY.format(duration=1.0))  # its slowest mode: -6.5 1/s
    sim = run_in_process(capsys, "simulate", pd_folder / "pd.toml", "--out", pd_folder / "sim", "--quiet")
    assert sim.returncode == 0, sim.stderr
    metrics = pd.read_csv(pd_folder / "sim" / "metrics.csv")
    assert metrics.loc[0, "status"] == "ok"
    assert abs(metrics.loc[0, "final_force_z_N"] - (-200.0)) <= 0.01 * 200.0  # the integral: Fe -> Fd
    sha = hashlib.sha256((pd_folder / "pd_law.py").read_bytes()).hexdigest()
    assert sha in sim.stdout and "PDForceIntegral" in sim.stdout
    stab = run_in_process(capsys, "stability", pd_folder / "pd.toml", "--out", pd_folder / "stab", "--quiet")
    assert stab.returncode == 0, stab.stderr
    report = (pd_folder / "stab" / "report.md").read_text()
    assert "central differences of its `step`" in report and sha in report
    table = pd.read_csv(pd_folder / "stab" / "stability.csv")
    assert bool(table.loc[0, "stable"])
    mc = run("montecarlo", pd_folder / "pd_mc.toml", "--out", pd_folder / "mc", "--quiet",
             "--workers", "1", cwd=pd_folder)
    assert mc.returncode == 0, mc.stderr
    trials = pd.read_csv(pd_folder / "mc" / "trials.csv")
    assert list(trials["status"]) == ["ok", "ok"]
    assert list(trials["law"]) == ["eq10", "pd_law.py:PDForceIntegral"]


# --- bad plug-ins: one line, nothing lost ------------------------------------------------

BAD = '''
import numpy as np


class Raises:
    def __init__(self, context):
        self.tau0 = context.linearization.tau0

    def step(self, m):
        if m.t > 0.0025:
            raise RuntimeError("boom")
        return self.tau0


class Shape:
    def __init__(self, context):
        pass

    def step(self, m):
        return np.zeros(5)


class NotFinite:
    def __init__(self, context):
        pass

    def step(self, m):
        return np.full(6, np.nan)


class NoStep:
    def __init__(self, context):
        pass


class Ctor:
    def __init__(self, context):
        raise ValueError("bad gain")

    def step(self, m):
        return np.zeros(6)
'''

BAD_STUDY = '''
[study]
name = "bad"
duration = 0.005
kernel = "python"

[task]
Fd = [0.0, 0.0, -200.0, 0.0, 0.0, 0.0]

[[case]]
name = "builtin"
law = "eq10"
params = "exact"

[[case]]
name = "own"
law = "bad.py:{cls}"
params = "exact"
'''


@pytest.mark.parametrize("cls, words", [
    pytest.param("Raises", ["t = 0.003 s", "RuntimeError: boom", "the 1 finished cases are written"],
                 marks=pytest.mark.slow),
    pytest.param("Shape", ["t = 0 s", "shape (5,)"], marks=pytest.mark.slow),
    ("NotFinite", ["t = 0 s", "non-finite"]),
    ("NoStep", ["no method step"]),
    ("Ctor", ["Ctor(context) raised ValueError: bad gain"]),
    ("Missing", ["no class 'Missing'"]),
])
def test_a_bad_plugin_is_one_line(capsys, tmp_path, cls, words):
    (tmp_path / "bad.py").write_text(BAD)
    kept = cls in ("Raises", "Shape")  # a built-in case before the bad one: its outputs are kept
    text = BAD_STUDY.format(cls=cls)
    if not kept:  # the bad case first (no case finishes: nothing to write but the error)
        text = text.replace('name = "builtin"\nlaw = "eq10"', 'name = "own2"\nlaw = "bad.py:%s"' % cls)
    (tmp_path / "s.toml").write_text(text)
    proc = run_in_process(capsys, "simulate", tmp_path / "s.toml", "--out", tmp_path / "o", "--quiet")
    assert_one_line_error(proc, str(tmp_path / "bad.py"), cls, *words)
    if kept:
        assert list(pd.read_csv(tmp_path / "o" / "metrics.csv")["case"]) == ["builtin"]
    PLUGIN_ENTRIES.pop(f"bad.py:{cls}", None)


def test_a_missing_law_file_is_one_line(capsys, tmp_path):
    (tmp_path / "s.toml").write_text(BAD_STUDY.format(cls="X").replace("bad.py", "gone.py"))
    proc = run_in_process(capsys, "stability", tmp_path / "s.toml", "--out", tmp_path / "o")
    assert_one_line_error(proc, str(tmp_path / "gone.py"), "cannot read the law file")


def test_plugins_refused(capsys, tmp_path, monkeypatch):
    (tmp_path / "bad.py").write_text(BAD)
    (tmp_path / "s.toml").write_text(BAD_STUDY.format(cls="Shape"))
    proc = run_in_process(capsys, "stability", tmp_path / "s.toml", "--out", tmp_path / "o", "--no-plugins")
    assert_one_line_error(proc, "bad.py:Shape", "plug-ins are refused")
    monkeypatch.setenv("STEWART_PIN_NO_PLUGINS", "1")
    proc = run_in_process(capsys, "simulate", tmp_path / "s.toml", "--out", tmp_path / "o")
    assert_one_line_error(proc, "bad.py:Shape", "plug-ins are refused")
    monkeypatch.delenv("STEWART_PIN_NO_PLUGINS")
    assert law_entry("eq10").source is None  # the built-ins are not plug-ins: never refused


@pytest.mark.slow
def test_montecarlo_row_says_why_a_plugin_failed(sm, tmp_path):
    from stewart_pin.montecarlo import load_montecarlo, run_montecarlo

    (tmp_path / "bad.py").write_text(BAD)
    text = MC_STUDY.format(duration=0.005).replace("pd_law.py:PDForceIntegral", "bad.py:Raises")
    (tmp_path / "mc.toml").write_text(text.replace("[montecarlo.options.PDForceIntegral]\nki = 20.0\n", ""))
    run = run_montecarlo(load_montecarlo(tmp_path / "mc.toml", trials=2), tmp_path / "o", model=sm, workers=1)
    table = run.table.set_index(["trial", "law"])
    for trial in range(2):
        assert table.loc[(trial, "eq10"), "status"] == "ok"
        row = table.loc[(trial, "bad.py:Raises")]
        assert row["status"] == "error"
        assert "bad.py:Raises: step at t = 0.003 s raised RuntimeError: boom" in row["reason"]
    PLUGIN_ENTRIES.pop("bad.py:Raises", None)


def test_an_installed_plugin_by_entry_point(tmp_path, monkeypatch):
    """law = "mylab_pd" after pip install mylab-laws: an entry point of stewart_pin.laws."""
    import importlib

    pkg = tmp_path / "mylab_laws"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(textwrap.dedent(PD_LAW))
    info = tmp_path / "mylab_laws-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: mylab-laws\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[stewart_pin.laws]\nmylab_pd = mylab_laws:PDForceIntegral\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    entry = law_entry("mylab_pd")
    assert entry.label == "PD + force integral" and entry.tunable == {"ki": (5.0, 40.0)}
    assert entry.source.path == str((pkg / "__init__.py").resolve())
    case = Case.make("mylab_pd", [0, 0, -200, 0, 0, 0], 0.01, kernel="python", law_options={"ki": 10.0})
    assert case.law == "mylab_pd"
    PLUGIN_ENTRIES.pop("mylab_pd", None)


def test_adapter_state_round_trip(sm, pd_folder):
    """The law's state is assigned before step and read after: the same run resumed from a
    state is the run continued (the law keeps no other memory)."""
    case = dataclasses.replace(load_study(pd_folder / "pd.toml").case("pd"), duration=0.004)
    law = build_controller(case, sm)
    assert isinstance(law, PluginLaw) and law.continuous_state_names == tuple(f"s{i}" for i in range(6))
    from stewart_pin.control.sensing import LegMeasurement

    kin = law.context.dynamics.kin
    m = LegMeasurement(0.0, kin.leg_lengths(kin.x0), np.zeros(6), np.array([0, 0, -150.0, 0, 0, 0]))
    s1, tau1 = law.step(law.initial_state(), m)
    s2, tau2 = law.step(s1, m)
    np.testing.assert_allclose(s1, law.context.period * (m.Fe - case.Fd), rtol=1e-15)
    np.testing.assert_allclose(s2, 2 * s1, rtol=1e-15)
    _, again = law.step(s1, m)  # the same state in, the same forces out
    np.testing.assert_array_equal(again, tau2)
    with pytest.raises(PluginError):
        law.step(np.full(6, np.nan), m)


@pytest.mark.slow
def test_tune_a_law_with_tunable_options(sm, pd_folder):
    """tune screens the declared range of ki; its numpy verdicts are python-control's."""
    from stewart_pin.analysis.stability import linear_verdict
    from stewart_pin.studies.tuning import OPTION_GRID_POINTS, tune, with_options

    (pd_folder / "pd.toml").write_text(STUDY.format(duration=0.05))
    study = load_study(pd_folder / "pd.toml")
    result = tune(study, "pd", sm)
    table = result.table
    assert list(table["ki"]) == list(np.linspace(5.0, 40.0, OPTION_GRID_POINTS))
    row = table.iloc[2]
    oracle = linear_verdict(with_options(study.case("pd"), {"ki": row["ki"]}), sm)
    assert bool(row["linear_stable"]) == oracle.stable
    assert abs(row["linear_max_real_pole_per_s"] - oracle.max_real_pole) <= 1e-6 * abs(oracle.max_real_pole)
    snippet = result.snippet()
    assert ("ki = " in snippet and "--set case.pd.options.ki=" in snippet) or "no candidate" in snippet


def test_a_sweep_reaches_the_options(tmp_path):
    shutil.copy(LAW_FILE, tmp_path / LAW_FILE.name)
    text = SHIPPED.read_text() + '\n[sweep]\n"case.eq10_plugin.options.stiffness_scale" = [1.0, 3.0]\n'
    (tmp_path / "sweep.toml").write_text(text)
    assert load_study(tmp_path / "sweep.toml", point=1).case("eq10_plugin").law_options == {"stiffness_scale": 3.0}
    record = load_study(tmp_path / "sweep.toml", point=0).resolved["cases"][2]["plugin"]
    assert record["sha256"] == hashlib.sha256(LAW_FILE.read_bytes()).hexdigest()
    assert record["file"] == str((tmp_path / LAW_FILE.name).resolve()) and record["options"] == {"stiffness_scale": 1.0}


@pytest.mark.slow
def test_montecarlo_takes_a_law_class_from_python(sm, tmp_path):
    """``load_montecarlo(laws=[cls, ...])``: a law class given from Python (its module loaded
    from a file that is gone before the spawned workers start) runs in every trial on the
    compiled kernel, each trial equal to the built-in Eq. 10's."""
    import importlib.util

    from stewart_pin.montecarlo import load_montecarlo, run_montecarlo

    module_file = tmp_path / "my_laws_for_mc.py"
    module_file.write_bytes(LAW_FILE.read_bytes())
    spec = importlib.util.spec_from_file_location("my_laws_for_mc", module_file)
    module = importlib.util.module_from_spec(spec)
    sys.modules["my_laws_for_mc"] = module
    spec.loader.exec_module(module)
    try:
        folder = tmp_path / "study"
        folder.mkdir()
        shutil.copy(SHIPPED_MC, folder / SHIPPED_MC.name)
        shutil.copy(LAW_FILE, folder / LAW_FILE.name)  # the file's [[case]] names it
        study = load_montecarlo(folder / SHIPPED_MC.name, trials=2, overrides=["study.duration=0.1"],
                                laws=["eq10", module.Eq10])
        name = "my_laws_for_mc:Eq10"
        assert study.laws == ("eq10", name)
        module_file.unlink()  # the workers get the module's text with the task
        run = run_montecarlo(study, tmp_path / "mc", model=sm, workers=2)
        table = run.table.set_index(["trial", "law"])
        assert set(table["status"]) == {"ok"}
        for trial in range(2):
            a, b = table.loc[(trial, "eq10")], table.loc[(trial, name)]
            for col in ("final_force_z_N", "rms_force_diff_to_reference_N"):
                assert abs(a[col] - b[col]) <= RTOL * max(500.0, abs(a[col])), (trial, col)
    finally:
        sys.modules.pop("my_laws_for_mc", None)
        PLUGIN_ENTRIES.pop("my_laws_for_mc:Eq10", None)


def test_a_laws_context_holds_the_environment_it_believes(sm):
    """``[environment.believed]``: the law's context has the believed stiffness and damping; the
    case (the plant's side) keeps the true ones."""
    from stewart_pin.simulation.environment import SpringDamper, with_believed

    true = SpringDamper.make(1e6, 80.0, sm_home(sm))
    case = Case.make(load_plugin_class(f"{LAW_FILE}:Eq10").cls, [0, 0, -500, 0, 0, 0], 0.01,
                     environment=with_believed(true, {"Ke": np.full(6, 1e5), "Be": np.full(6, 50.0)}))
    law = build_controller(case, sm)
    assert np.all(law.context.environment.Ke == 1e5) and np.all(law.context.environment.Be == 50.0)
    assert np.all(case.environment.Ke == 1e6) and np.all(case.environment.Be == 80.0)


def sm_home(sm):
    from stewart_pin.model.kinematics import Kinematics

    return Kinematics(sm).x0
