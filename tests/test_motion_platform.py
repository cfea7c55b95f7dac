"""The shipped large platform (studies/hexapods/motion_platform.toml): a 2633 kg hexapod on
MathWorks' Simscape Stewart platform geometry, held to results computed here from its
numbers alone."""

import copy
import dataclasses
import json
import re

import control as ct
import numpy as np
import pandas as pd
import pytest
from helpers import assert_one_line_error, run_in_process, static_leg_forces

from stewart_pin.analysis.stability import ClosedLoop
from stewart_pin.errors import StewartPinError
from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.geometry import write_description
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.loading import load_model
from stewart_pin.montecarlo import load_montecarlo, run_montecarlo
from stewart_pin.montecarlo.streams import sample_trial
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, parse_study, read_toml, study_path

PATH = study_path("hexapods/motion_platform")
RAW = read_toml(PATH)[0]
PLANT = RAW["plant"]


@pytest.fixture(scope="module")
def study():
    return load_study(PATH)


@pytest.fixture(scope="module")
def big(study):
    return study.plant.load()


def test_the_plant_is_the_files_numbers(study, big):
    assert big.parameters is not None and big.parameters.base_radius == 3.0
    assert big.total_mass() == pytest.approx(PLANT["platform_mass"] + 6 * (
        PLANT["upper_leg_mass"] + PLANT["lower_leg_mass"]), rel=1e-12)
    assert big.total_mass() == pytest.approx(2633.06, abs=0.01)
    np.testing.assert_allclose(Kinematics(big).x0, [0.0, 0.0, 2.0, 0.0, 0.0, 0.0], atol=1e-15)
    assert study.resolved["environment"]["location"] == [0.0, 0.0, 2.0, 0.0, 0.0, 0.0]


def test_holding_forces_are_the_static_balance(big):
    tau = TaskSpaceDynamics(big).holding_forces(Kinematics(big).x0)
    expected = static_leg_forces(PLANT)
    assert np.all(expected > 0.0)  # the legs push the plate up
    np.testing.assert_allclose(tau, expected, rtol=1e-9)


def test_every_case_simulates_and_is_stable(study, big):
    for case in study.cases:
        result = run_case(case, big)
        assert result.status == "ok", (case.name, result.reason)
        loop = ClosedLoop(case, big)
        assert loop.linearize(loop.equilibrium_within_reach()).verdict().stable, case.name


def test_eq9_exact_settles_at_the_impedance_models_force(study, big):
    """Eq. 4 against the spring at x0: ``Fe = Ke (Kx + Ke)^-1 Fd``; the transient decays at
    least as ``exp(-sigma t)``, ``sigma = min (Bx + Be) / (2 Mx)`` (the slowest axis), from at
    most twice the final force (the overshoot is below 100 %)."""
    case = study.case("reference")
    imp, env = case.impedance, case.environment
    expected = env.Ke / (imp.Kx + env.Ke) * case.Fd
    data = run_case(case, big).data
    final = data[[c for c in data.columns if c.startswith("Fe_")]]
    sigma = float(np.min((imp.Bx + env.Be) / (2 * imp.Mx)))
    bound = 2.0 * np.exp(-sigma * case.duration) * np.abs(expected).max()
    assert np.abs(final.to_numpy()[-1] - expected).max() <= bound
    assert expected[2] == pytest.approx(-9523.81, abs=0.01)


def test_eq9_exact_poles_are_the_impedance_models(study, big):
    case = study.case("reference")
    imp, env = case.impedance, case.environment
    poles = np.sort_complex(ct.poles(ClosedLoop(case, big).linearize().continuous))
    expected = np.sort_complex(np.concatenate([
        np.roots([imp.Mx[i], imp.Bx[i] + env.Be[i], imp.Kx[i] + env.Ke[i]]) for i in range(6)]))
    assert len(poles) == 12
    for root in expected:  # repeated roots (three axes share them) scatter ~1e-8
        assert np.abs(poles - root).min() <= 1e-6 * abs(root), (root, poles)


def test_the_urdf_route_gives_the_parameter_routes_results(study, big, tmp_path):
    write_description(big.parameters, tmp_path / "motion_platform.urdf")
    data = copy.deepcopy(RAW)
    data["plant"] = {"urdf": str(tmp_path / "motion_platform.urdf")}
    by_urdf = parse_study(data)
    sm = by_urdf.plant.load()
    assert sm.parameters == big.parameters
    for case, twin in zip(study.cases, by_urdf.cases):
        a, b = run_case(case, big), run_case(twin, sm)
        assert (a.status, a.reason) == (b.status, b.reason)
        assert a.data.equals(b.data), case.name


def test_a_small_monte_carlo_study_draws_on_the_plants_masses(tmp_path):
    mc = load_montecarlo(study_path("hexapods/motion_platform_masses"), trials=2)
    draw = sample_trial(mc, 1)
    e = draw.values
    assert draw.params.platform_mass == pytest.approx(PLANT["platform_mass"] * (1 + e["platform_mass"]))
    assert draw.params.base_radius == 3.0
    run_montecarlo(mc, tmp_path / "mc", workers=1)
    trials = pd.read_parquet(tmp_path / "mc" / "trials.parquet")
    assert len(trials) == 2 * 3 and (trials.status == "ok").all()
    # trial 1's Eq. 9 is a case believing the drawn parameters, run alone
    template = mc.cases["eq9"]
    alone = run_case(dataclasses.replace(template, params=draw.params, params_name="trial1"),
                     load_study(PATH).plant.load())
    row = trials[(trials.trial == 1) & (trials.law == "eq9")].iloc[0]
    assert row.final_force_z_N == pytest.approx(alone.data["Fe_z_N"].iloc[-1], rel=1e-12)


# --- the model commands on the plant (--plant STUDY) ------------------------------------------
HOME = [0.05, -0.03, 2.1, 0.02, -0.01, 0.05]


def _study_with(tmp_path, limit: float | None = None, home=None):
    """The shipped study file with another effort limit and a [plant] home, in ``tmp_path``."""
    text = PATH.read_text()
    if limit is not None:
        text = text.replace("actuator_effort_limit = 50000.0", f"actuator_effort_limit = {limit!r}")
    if home is not None:
        text = text.replace("\n[plant]\n", f"\n[plant]\nhome = {home!r}\n", 1)
    path = tmp_path / "platform.toml"
    path.write_text(text)
    return path


def test_model_check_reports_at_home_and_warns_above_the_effort_limit(tmp_path, capsys):
    """At a [plant] home off the zero configuration the printed forces are the static balance
    there; a 5000 N limit below them is a warning on stderr, the exit code stays 0."""
    proc = run_in_process(capsys, "model", "check", "--plant", _study_with(tmp_path, 5000.0, HOME))
    assert proc.returncode == 0, proc.stderr
    printed = re.search(r"x0 = \[(.*)\] \(m, rad\)", proc.stdout).group(1)
    np.testing.assert_allclose([float(v) for v in printed.split()], HOME, rtol=1e-6)
    tau = np.array([float(v) for v in re.findall(r"^\s*leg\d\s+(-?[\d.]+) N$", proc.stdout, re.MULTILINE)])
    expected = static_leg_forces(PLANT, HOME)
    np.testing.assert_allclose(tau, expected, atol=1e-6, rtol=1e-9)
    assert float(re.search(r"worst\s+(\S+) m", proc.stdout).group(1)) < 1e-12  # closed at home
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("stewart-pin: warning: "), proc.stderr
    over = [k + 1 for k in range(6) if expected[k] > 5000.0]
    assert 0 < len(over) < 6  # some legs above the limit at this pose, not all
    assert re.findall(r"leg(\d) ([\d.]+) N", lines[0]) == [(str(k), f"{expected[k - 1]:.6g}") for k in over]
    assert "effort limit (5000 N)" in lines[0]


def test_model_check_of_the_shipped_plant_does_not_warn(capsys):
    """The file's 50 kN limit is above the 5184 N that hold the plate at home."""
    proc = run_in_process(capsys, "model", "check", "--plant", "hexapods/motion_platform")
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert "x0 = [0 0 2 0 0 0]" in proc.stdout
    tau = [float(v) for v in re.findall(r"^\s*leg\d\s+(-?[\d.]+) N$", proc.stdout, re.MULTILINE)]
    np.testing.assert_allclose(tau, static_leg_forces(PLANT), atol=1e-6)
    assert tau[0] == pytest.approx(5184.09, abs=0.01)


def test_model_commands_refuse_plant_and_files_together(tmp_path, capsys):
    for command in (["check", "--urdf", "x.urdf"], ["check", "--sidecar", "x.yaml"],
                    ["plot", "--out", tmp_path / "x.png", "--urdf", "x.urdf"],
                    ["crosscheck", "--urdf", "x.urdf"], ["crosscheck", "--robot", "ur5"]):
        proc = run_in_process(capsys, "model", *command, "--plant", "hexapods/motion_platform")
        assert_one_line_error(proc, "--plant", "exclusive")
    assert_one_line_error(run_in_process(capsys, "model", "check", "--plant", tmp_path / "none.toml"),
                          "none.toml")
    assert list(tmp_path.iterdir()) == []


def test_model_urdf_writes_the_plants_parameters(tmp_path, capsys, big):
    out = tmp_path / "platform.urdf"
    proc = run_in_process(capsys, "model", "urdf", "--out", out, "--plant", "hexapods/motion_platform")
    assert proc.returncode == 0, proc.stderr
    (tmp_path / "twin").mkdir()
    write_description(big.parameters, tmp_path / "twin" / "platform.urdf")  # the writer, called directly
    for name in ("platform.urdf", "platform.closures.yaml"):
        assert (tmp_path / name).read_bytes() == (tmp_path / "twin" / name).read_bytes()
    assert load_model(out).parameters == big.parameters
    # a URDF plant: nothing to write
    (tmp_path / "by_urdf.toml").write_text('[plant]\nurdf = "platform.urdf"\n')
    assert_one_line_error(run_in_process(capsys, "model", "urdf", "--out", tmp_path / "again.urdf",
                                         "--plant", tmp_path / "by_urdf.toml"),
                          "platform.urdf", "nothing to write")
    assert not (tmp_path / "again.urdf").exists()


@pytest.mark.slow
def test_model_plot_and_crosscheck_take_the_plant(tmp_path, capsys, big):
    study_file = _study_with(tmp_path, home=HOME)
    proc = run_in_process(capsys, "model", "plot", "--out", tmp_path / "home.png", "--plant", study_file)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "home.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    proc = run_in_process(capsys, "model", "crosscheck", "--plant", study_file, "--configurations", "3")
    assert proc.returncode == 0, proc.stderr
    assert str(big.urdf_path) in proc.stdout and proc.stdout.splitlines()[-1].split()[2] == "yes"


# --- no verdict where the equilibrium is out of reach ------------------------------------------
def _leg_lengths(pose) -> np.ndarray:
    """Leg lengths at a pose without rotation, from the file's anchors alone."""
    p = PLANT
    tb, tp = np.radians(p["base_anchor_angles_deg"]), np.radians(p["platform_anchor_angles_deg"])
    a = np.c_[p["base_radius"] * np.cos(tb), p["base_radius"] * np.sin(tb), np.zeros(6)]
    r = np.c_[p["platform_radius"] * np.cos(tp), p["platform_radius"] * np.sin(tp), np.zeros(6)]
    return np.linalg.norm(r + np.asarray(pose, float)[:3] - a, axis=1)


SWING_FD, FAR_FD = -2e5, -5e5
"""The desired pushes (N, z) of the two cases below, against a soft spring ``Ke = Kx``."""


def _reach_study(tmp_path) -> tuple:
    """The platform against a soft spring (``Ke = Kx = 2e5``, no damping) under a lightly
    damped impedance: ``swing`` settles (linearly) 0.5 m above home, within the stroke, but
    overshoots out of it on the way; ``far``'s equilibrium, 1.25 m above home, is out of it."""
    data = copy.deepcopy(RAW)
    for key in ("estimates", "varying_stiffness"):
        data.pop(key)
    data["study"].update(name="reach", duration=0.3)
    data["impedance"] = {"Mx": [2000.0] * 3 + [1000.0] * 3, "Bx": [4000.0] * 3 + [28284.0] * 3,
                         "Kx": 200000.0}
    data["environment"] = {"kind": "spring_damper", "Ke": 2e5, "Be": 0.0}
    data["case"] = [{"name": "swing", "law": "eq9", "params": "exact", "Fd": [0, 0, SWING_FD, 0, 0, 0]},
                    {"name": "far", "law": "eq9", "params": "exact", "Fd": [0, 0, FAR_FD, 0, 0, 0]}]
    lines = []
    for section, table in data.items():
        if section == "case":
            continue
        lines.append(f"[{section}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in table.items()]
    for case in data["case"]:
        lines += ["[[case]]", *(f"{k} = {json.dumps(v)}" for k, v in case.items())]
    path = tmp_path / "reach.toml"
    path.write_text("\n".join(lines) + "\n")
    # Eq. 4 against the spring at home: (Kx + Ke) dz = -Fd_z
    equilibria = {name: np.r_[0.0, 0.0, PLANT["tip_height"] - fd / 4e5, 0.0, 0.0, 0.0]
                  for name, fd in (("swing", SWING_FD), ("far", FAR_FD))}
    return path, equilibria


def test_stability_reports_an_equilibrium_out_of_reach(tmp_path, capsys):
    path, eq = _reach_study(tmp_path)
    assert _leg_lengths(eq["swing"]).max() < PLANT["stroke_max"] < _leg_lengths(eq["far"]).max()
    out = tmp_path / "out"
    proc = run_in_process(capsys, "stability", path, "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(out / "stability.csv", keep_default_na=False).set_index("case")
    far = table.loc["far"]
    assert far["reason"].startswith("no equilibrium within reach: leg") and "stroke" in far["reason"]
    assert far["stable"] in (False, "False") and far["max_real_pole_per_s"] == ""
    assert table.loc["swing", "reason"] == "" and table.loc["swing", "stable"] in (True, "True")
    assert set(pd.read_csv(out / "poles.csv")["case"]) == {"swing"}
    report = (out / "report.md").read_text()
    assert "- far: no verdict: no equilibrium within reach: leg" in report
    row = re.search(r"^\| swing \| \[(.*?)\] \| \[(.*?)\] \|$", report, re.MULTILINE)
    np.testing.assert_allclose([float(v) for v in row.group(1).split(",")], eq["swing"], atol=1e-6)
    np.testing.assert_allclose([float(v) for v in row.group(2).split(",")],
                               [0, 0, 2e5 * SWING_FD / 4e5, 0, 0, 0], atol=1e-3)  # Ke dz = Ke (Kx + Ke)^-1 Fd
    assert re.search(r"^\| far \| none \| none \|$", report, re.MULTILINE)


def test_simulate_says_the_linear_verdict_is_local(tmp_path, capsys):
    """``swing``'s loop is stable about its equilibrium, but its run leaves the stroke."""
    path, _ = _reach_study(tmp_path)
    proc = run_in_process(capsys, "simulate", path, "--out", tmp_path / "out", "--quiet")
    assert proc.returncode == 3, proc.stderr  # both cases failed
    metrics = pd.read_csv(tmp_path / "out" / "metrics.csv", keep_default_na=False).set_index("case")
    swing, far = metrics.loc["swing"], metrics.loc["far"]
    assert swing["status"] == "out_of_reach" and swing["linear_stable"] in (True, "True")
    assert "the linear verdict is local" in swing["steady_state_reason"]
    assert far["linear_stable"] == "" and "no equilibrium within reach" in far["steady_state_reason"]


def _far(case):
    """``case`` pushing with 5 MN against the file's stiff spring: (Kx + Ke) dz = 5e6 N puts
    its equilibrium 1.19 m above home, every leg beyond its stroke."""
    return dataclasses.replace(case, Fd=np.array([0.0, 0.0, -5e6, 0.0, 0.0, 0.0]))


def test_a_stability_map_has_no_verdict_out_of_reach(study, big, tmp_path):
    from stewart_pin.analysis.stability import NO_EQUILIBRIUM_IN_REACH
    from stewart_pin.analysis.stability_map import stability_map
    from stewart_pin.outputs.stability_figure import _slice, stability_map_figure

    dz = 5e6 / (2e5 + 4e6)
    assert _leg_lengths([0.0, 0.0, 2.0 + dz]).min() > PLANT["stroke_max"]
    case = _far(study.case("eq13"))
    grid = stability_map(case, big, [0.8, 1.0], [1.0], [100.0, 200.0], [2000.0])
    assert len(grid) == 4 and not grid["stable"].any() and not grid["stable_continuous"].any()
    assert grid["reason"].str.startswith(NO_EQUILIBRIUM_IN_REACH + ": leg").all()
    assert grid["max_real_pole_per_s"].isna().all()
    *_, category = _slice(grid, "gp_times_fd", "gi_times_fd", {"platform_mass_ratio": 1.0, "leg_mass_ratio": 1.0})
    assert (category == 2).all()  # drawn as "no equilibrium within reach"
    stability_map_figure(grid, tmp_path / "map.png", case_name="eq13", gains=(100.0, 2000.0),
                         estimate=(1.0, 1.0))
    assert (tmp_path / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # in reach, the same map point has a verdict: the ratios are the plant's own masses'
    near = stability_map(study.case("eq13"), big, [0.8], [0.9], [100.0], [2000.0])
    assert (near["reason"] == "").all() and near["stable"].all()


def test_tune_has_no_candidate_out_of_reach(study, big):
    from stewart_pin.analysis.linear_fast import fast_linear_verdict
    from stewart_pin.analysis.stability import NO_EQUILIBRIUM_IN_REACH
    from stewart_pin.studies.tuning import _Screen, tune

    case = _far(study.case("eq13"))
    screen = _Screen(case, big)
    stable, pole, reason = screen(100.0, 2000.0)
    assert not stable and np.isnan(pole) and reason.startswith(NO_EQUILIBRIUM_IN_REACH)
    with pytest.raises(StewartPinError, match=NO_EQUILIBRIUM_IN_REACH):
        fast_linear_verdict(_far(study.case("eq9")), big)  # the numpy path, as a Monte Carlo trial's
    far_study = dataclasses.replace(study, cases=(case,))
    result = tune(far_study, "eq13", big)
    assert result.best is None and not result.table.admissible.any()
    assert result.table.reason.str.startswith(NO_EQUILIBRIUM_IN_REACH).all()
