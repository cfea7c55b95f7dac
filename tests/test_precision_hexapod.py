"""The shipped precision hexapod (studies/hexapods/precision_hexapod.toml): a URDF written the
way a CAD exporter writes one (urdf/write_precision_hexapod.py), held to results computed
here from its numbers alone, to the same platform given as parameters, and to the file as
Pinocchio reads it before its legs are re-expressed."""

import copy
import dataclasses
import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import control as ct
import numpy as np
import pandas as pd
import pinocchio as pin
import pytest
from helpers import NUMBER, assert_same_description, description_difference, static_leg_forces

from stewart_pin.analysis.stability import ClosedLoop
from stewart_pin.errors import ModelError, StudyError
from stewart_pin.model.check import check_report
from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.groups import apply_estimates, plant_values
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.legs import recognise_leg
from stewart_pin.model.source import load_model
from stewart_pin.montecarlo import load_montecarlo, run_montecarlo
from stewart_pin.montecarlo.streams import sample_trial
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, parse_study, read_toml, study_path

REPO = Path(__file__).resolve().parents[1]
URDF = REPO / "urdf" / "precision_hexapod.urdf"
SIDECAR = REPO / "urdf" / "precision_hexapod.closures.yaml"
PATH = study_path("hexapods/precision_hexapod")
RAW = read_toml(PATH)[0]


def _writer():
    spec = importlib.util.spec_from_file_location("write_precision_hexapod",
                                                  REPO / "urdf" / "write_precision_hexapod.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


WRITER = _writer()
P = WRITER.PARAMETERS


@pytest.fixture(scope="module")
def study():
    return load_study(PATH)


@pytest.fixture(scope="module")
def small(study):
    return study.plant.load()


@pytest.fixture(scope="module")
def by_parameters(study):
    """The same platform as ``[plant]`` parameters (written by the project's own writer)."""
    data = copy.deepcopy(RAW)
    data["plant"] = {k: (list(map(list, v)) if isinstance(v, tuple) and isinstance(v[0], tuple)
                         else list(v) if isinstance(v, tuple) else v)
                     for k, v in vars(P).items()
                     if getattr(P, k) != getattr(type(P)(), k)}
    twin = parse_study(data)
    return twin, twin.plant.load()


def test_the_committed_files_are_what_the_writer_writes():
    assert_same_description(URDF.read_text(), WRITER.urdf_text(), "precision_hexapod.urdf")
    assert_same_description(SIDECAR.read_text(), WRITER.sidecar_text(), "precision_hexapod.closures.yaml")


def _last_digit_changed(text: str) -> str:
    """``text`` with every number of more than 12 significant digits one unit off in its
    last digit (as another CPU's float library may write it)."""
    def bump(match):
        token = match.group(0)
        mantissa, _, exponent = token.lower().partition("e")
        digits = mantissa.lstrip("-+").replace(".", "").lstrip("0")
        if len(digits) <= 12:
            return token
        last = int(mantissa[-1])
        return mantissa[:-1] + str(last - 1 if last else 1) + (token[len(mantissa):] if exponent else "")
    return re.sub(NUMBER, bump, text)


def test_the_committed_file_check_passes_when_the_last_digit_differs_and_fails_on_a_real_change():
    """The comparison above holds across CPUs whose float text differs in its last digit, and
    still catches a change of the model (a millimetre, a gram)."""
    text = WRITER.urdf_text()
    other_cpu = _last_digit_changed(text)
    assert other_cpu != text and sum(a != b for a, b in zip(other_cpu, text)) > 50
    assert description_difference(other_cpu, text) is None
    moved = text.replace(repr(WRITER.PARAMETERS.platform_mass), repr(WRITER.PARAMETERS.platform_mass + 1e-3), 1)
    assert moved != text and description_difference(moved, text) is not None
    renamed = text.replace("strut1_pivot_a", "strut1_pivot_b", 1)
    assert description_difference(renamed, text) is not None


def test_the_file_is_not_in_the_projects_convention():
    """What the loader has to recognise: world-aligned joint frames, unaligned axes, prismatic
    axes both ways along the legs, the universal sign flipped on half the legs."""
    model = pin.buildModelFromUrdf(str(URDF))
    kinds = {model.joints[j].shortname() for j in range(1, model.njoints)}
    assert kinds == {"JointModelFreeFlyer", "JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"}
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    pin.framesForwardKinematics(model, data, q0)
    legs = [recognise_leg(model, data, model.getFrameId(f"strut{k}_ball"), "test") for k in range(1, 7)]
    assert [g.sigma2 for g in legs] == [1, -1] * 3 and [g.sigma3 for g in legs] == [1, -1] * 3
    assert max(abs(g.beta) for g in legs) < 1e-12
    for j in range(1, model.njoints):
        assert np.allclose(data.oMi[j].rotation, np.eye(3)) or model.names[j] == "top_plate_float"


def _tilted_first_axes(tmp_path, angle: float = 0.3) -> Path:
    """The file with each leg's first universal axis turned by ``angle`` towards its leg (still
    orthogonal to the second axis and meeting it): the leg is no longer orthogonal to the
    first axis at the zero configuration, its ``beta`` is ``angle``."""
    text = URDF.read_text()
    for k in range(6):
        start = text.index(f'<joint name="strut{k + 1}_pivot_a"')
        at = text.index('<axis xyz="', start) + len('<axis xyz="')
        end = text.index('"', at)
        e1 = np.array([float(v) for v in text[at:end].split()])
        origin = text.index('<origin xyz="', start) + len('<origin xyz="')
        a = np.array([float(v) for v in text[origin:text.index('"', origin)].split()])
        top = text.index('<origin xyz="', text.index(f'<joint name="top_plate_socket{k + 1}_mount"')) + 13
        # the leg's direction from its base anchor to its top anchor at home (world)
        R = np.array([[np.cos(WRITER.PLATE_TURN), -np.sin(WRITER.PLATE_TURN), 0.0],
                      [np.sin(WRITER.PLATE_TURN), np.cos(WRITER.PLATE_TURN), 0.0], [0.0, 0.0, 1.0]])
        b = R @ np.array([float(v) for v in text[top:text.index('"', top)].split()]) + [0, 0, 0.104]
        n = (b - a) / np.linalg.norm(b - a)
        turned = np.cos(angle) * e1 + np.sin(angle) * n
        text = text[:at] + " ".join(repr(float(v)) for v in turned) + text[end:]
    (tmp_path / "tilted.urdf").write_text(text)
    (tmp_path / "tilted.closures.yaml").write_text(SIDECAR.read_text())
    return tmp_path / "tilted.urdf"


@pytest.mark.parametrize("tilted", [False, True])
def test_the_reexpressed_legs_keep_every_body_where_the_file_puts_it(tilted, tmp_path):
    """At a pose away from home, the loaded model's configuration (closed-form kinematics)
    mapped to the file's own coordinates (q2 = sigma2 (q2' - beta), q3 = sigma3 q3') puts every
    link of Pinocchio's reading of the file where the loaded model has it, and both models
    have the same kinetic energy for the mapped velocities; also with the first universal
    axes tilted towards the legs (beta = 0.3 rad)."""
    path = _tilted_first_axes(tmp_path) if tilted else URDF
    small = load_model(path)
    original = pin.buildModelFromUrdf(str(path))
    zero = original.createData()
    pin.computeJointJacobians(original, zero, pin.neutral(original))
    pin.framesForwardKinematics(original, zero, pin.neutral(original))
    kin = Kinematics(small)
    x = kin.x0 + np.array([0.003, -0.002, 0.004, 0.02, -0.03, 0.05])
    xd = np.array([0.01, -0.02, 0.015, 0.1, 0.2, -0.3])
    motion = kin.motion(x, xd)
    q, v = motion.q.copy(), motion.v.copy()
    for leg in small.legs:
        g = recognise_leg(original, zero, original.getFrameId(small.model.frames[leg.frame_leg].name), "test")
        for joint, sign, shift in ((g.u2, g.sigma2, g.beta), (g.prismatic, g.sigma3, 0.0)):
            iq, iv = small.model.idx_qs[joint], small.model.idx_vs[joint]
            q[iq], v[iv] = sign * (q[iq] - shift), sign * v[iv]
    a, b = small.model.createData(), original.createData()
    pin.framesForwardKinematics(small.model, a, motion.q)
    pin.framesForwardKinematics(original, b, q)
    worst = 0.0
    for f, frame in enumerate(original.frames):
        if frame.type == pin.FrameType.BODY:
            mine = a.oMf[small.model.getFrameId(frame.name)]
            worst = max(worst, float(np.linalg.norm(mine.translation - b.oMf[f].translation)),
                        float(np.linalg.norm(mine.rotation - b.oMf[f].rotation)))
    assert worst < 1e-14
    e1 = pin.computeKineticEnergy(small.model, a, motion.q, motion.v)
    e2 = pin.computeKineticEnergy(original, b, q, v)
    assert e1 == pytest.approx(e2, rel=1e-13) and e1 > 0.0
    betas = [recognise_leg(original, zero, original.getFrameId(small.model.frames[g.frame_leg].name),
                           "test").beta for g in small.legs]
    np.testing.assert_allclose(betas, 0.3 if tilted else 0.0, atol=1e-9)
    # the closures close at home, where the file's zero configuration puts the legs
    report = check_report(small, n_configurations=1)
    assert report.worst_residual < 1e-14


def test_holding_forces_are_the_static_balance(small):
    tau = TaskSpaceDynamics(small).holding_forces(Kinematics(small).x0)
    expected = static_leg_forces(vars(P))
    assert np.all(expected > 0.0)
    np.testing.assert_allclose(tau, expected, rtol=1e-9)


def test_home_is_the_tool_centre_point_at_the_zero_configuration(study, small):
    np.testing.assert_allclose(Kinematics(small).x0, [0.0, 0.0, P.tip_height, 0.0, 0.0, 0.0], atol=1e-15)
    assert study.resolved["environment"]["location"] == pytest.approx([0.0, 0.0, 0.11, 0.0, 0.0, 0.0])


def test_every_case_simulates_and_is_stable(study, small):
    for case in study.cases:
        result = run_case(case, small)
        assert result.status == "ok", (case.name, result.reason)
        loop = ClosedLoop(case, small)
        assert loop.linearize(loop.equilibrium_within_reach()).verdict().stable, case.name


def test_eq9_exact_settles_at_the_impedance_models_force(study, small):
    case = study.case("reference")
    imp, env = case.impedance, case.environment
    expected = env.Ke / (imp.Kx + env.Ke) * case.Fd
    data = run_case(case, small).data
    final = data[[c for c in data.columns if c.startswith("Fe_")]].to_numpy()[-1]
    sigma = float(np.min((imp.Bx + env.Be) / (2 * imp.Mx)))
    assert np.abs(final - expected).max() <= 2.0 * np.exp(-sigma * case.duration) * np.abs(expected).max()
    assert expected[2] == pytest.approx(-20.0 * 4e4 / 4.2e4, rel=1e-12)


def test_eq9_exact_poles_are_the_impedance_models(study, small):
    case = study.case("reference")
    imp, env = case.impedance, case.environment
    poles = np.sort_complex(ct.poles(ClosedLoop(case, small).linearize().continuous))
    expected = np.concatenate([np.roots([imp.Mx[i], imp.Bx[i] + env.Be[i], imp.Kx[i] + env.Ke[i]])
                               for i in range(6)])
    assert len(poles) == 12
    for root in expected:
        assert np.abs(poles - root).min() <= 1e-6 * abs(root), (root, poles)


def test_the_cad_urdf_and_the_parameters_give_the_same_runs(study, small, by_parameters):
    """The CAD-style file and the project's writer, from the same geometry and masses: the
    same holding forces and, case by case, the same trajectories (to rounding; the two
    models' joint frames differ, so their sums are made in another order)."""
    twin, sm = by_parameters
    assert sm.parameters == P
    np.testing.assert_allclose(TaskSpaceDynamics(small).holding_forces(Kinematics(small).x0),
                               TaskSpaceDynamics(sm).holding_forces(Kinematics(sm).x0), rtol=1e-12)
    for case, other in zip(study.cases, twin.cases):
        a, b = run_case(case, small), run_case(other, sm)
        assert (a.status, b.status) == ("ok", "ok")
        A, B = a.data.drop(columns="wall_time_s", errors="ignore"), b.data.drop(columns="wall_time_s", errors="ignore")
        assert list(A.columns) == list(B.columns)
        family = {"rad": "m", "Nm": "N"}  # positions and angles; forces and torques
        kind = {c: family.get(c.rsplit("_", 1)[-1], c.rsplit("_", 1)[-1]) for c in B.columns}
        for unit in set(kind.values()):  # each kind of quantity against its largest
            cols = [c for c in B.columns if kind[c] == unit]
            scale = max(float(np.abs(B[cols].to_numpy()).max()), 1e-300)
            assert np.abs(A[cols].to_numpy() - B[cols].to_numpy()).max() <= 1e-9 * scale, (case.name, unit)


# --- what is not a 6-UPS leg: one line naming the joint ---------------------------------

def _mutated(tmp_path, old: str, new: str, sidecar: str | None = None) -> Path:
    text = URDF.read_text()
    assert old in text, old
    (tmp_path / "h.urdf").write_text(text.replace(old, new, 1))
    (tmp_path / "h.closures.yaml").write_text(sidecar if sidecar is not None else SIDECAR.read_text())
    return tmp_path / "h.urdf"


def _axis_line(joint: str) -> str:
    text = URDF.read_text()
    start = text.index(f'<joint name="{joint}"')
    at = text.index("<axis", start)
    return text[at:text.index("/>", at) + 2]


def _tilted(line: str, by: float) -> str:
    values = [float(v) for v in line.split('"')[1].split()]
    values[0] += by
    return '<axis xyz="' + " ".join(repr(v) for v in values) + '"/>'


@pytest.mark.parametrize("case", ["orthogonal", "intersect", "prismatic", "no_prismatic", "massless"])
def test_a_leg_that_is_not_6_ups_is_one_line_naming_its_joint(tmp_path, case):
    if case == "orthogonal":
        path, expect = _mutated(tmp_path, _axis_line("strut2_pivot_b"), _tilted(_axis_line("strut2_pivot_b"), 1e-3)), \
            "strut2_pivot_a and strut2_pivot_b: the universal axes are not orthogonal"
    elif case == "intersect":
        old = '<child link="strut3_housing"/>\n    <origin xyz="0.0 0.0 0.0"'
        path, expect = _mutated(tmp_path, old, old.replace('"0.0 0.0 0.0"', '"0.0 0.0 0.001"')), \
            "strut3_pivot_a and strut3_pivot_b: the universal axes do not intersect"
    elif case == "prismatic":
        path, expect = _mutated(tmp_path, _axis_line("strut4_drive"), _tilted(_axis_line("strut4_drive"), 1e-3)), \
            "joint strut4_drive: the prismatic axis is not along the leg"
    elif case == "no_prismatic":
        path, expect = _mutated(tmp_path, '<joint name="strut5_drive" type="prismatic">',
                                '<joint name="strut5_drive" type="revolute">'), \
            "a 6-UPS leg is base -> revolute -> revolute -> prismatic -> strut5_ball, found base -> " \
            "strut5_pivot_a (revolute) -> strut5_pivot_b (revolute) -> strut5_drive (revolute)"
    else:
        text = URDF.read_text()
        start = text.index('<link name="strut6_rod">')
        block = text[start:text.index("</link>", start) + len("</link>")]
        path, expect = _mutated(tmp_path, block, '<link name="strut6_rod"/>'), \
            "joint strut6_drive: the moving subtree has no mass"
    with pytest.raises(ModelError) as err:
        load_model(path)
    assert expect in str(err.value) and "\n" not in str(err.value)
    out = subprocess.run([sys.executable, "-m", "stewart_pin", "model", "check", "--urdf", str(path)],
                         capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode != 0 and expect in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr


def test_five_closures_and_a_home_out_of_reach_are_one_line(tmp_path):
    text = SIDECAR.read_text()
    five = text[:text.index("  - name: strut6_ball_joint")]
    path = _mutated(tmp_path, "<robot", "<robot", sidecar=five)
    with pytest.raises(ModelError, match="expected 6 closures"):
        load_model(path)
    shutil.copy(SIDECAR, tmp_path / "h.closures.yaml")
    with pytest.raises(ModelError, match=r"the home pose is out of reach \(strut\d: length .* outside its stroke"):
        load_model(path, home=[0.0, 0.0, 0.11 + 0.03, 0.0, 0.0, 0.0])


def test_a_zero_configuration_that_does_not_close_needs_a_home(tmp_path):
    """The top plate's floating joint 5 mm higher: the zero configuration no longer closes
    (a one-line error asking for the home); with the home given, the model loads and its
    home is that pose, in reach and closed."""
    path = _mutated(tmp_path, '<origin xyz="0.0 0.0 0.104" rpy="0.0 0.0 0.5235987755982988"/>',
                    '<origin xyz="0.0 0.0 0.109" rpy="0.0 0.0 0.5235987755982988"/>')
    with pytest.raises(ModelError, match="does not close at the zero configuration .*give the home pose"):
        load_model(path)
    sm = load_model(path, home=[0.0, 0.0, 0.11, 0.0, 0.0, 0.0])
    kin = Kinematics(sm)
    np.testing.assert_allclose(kin.x0, [0.0, 0.0, 0.11, 0.0, 0.0, 0.0])
    reference = load_model(URDF)
    np.testing.assert_allclose(TaskSpaceDynamics(sm).holding_forces(kin.x0),
                               TaskSpaceDynamics(reference).holding_forces(Kinematics(reference).x0),
                               rtol=1e-9)


# --- estimates on a URDF plant: its body groups ------------------------------------------

def test_the_groups_are_the_writers_bodies(small):
    own = plant_values(small)
    assert (own.platform_mass, own.lower_leg_mass, own.upper_leg_mass) == pytest.approx(
        (P.platform_mass, P.lower_leg_mass, P.upper_leg_mass), rel=1e-12)
    light = apply_estimates(small, own.replace(platform_mass=1.2, upper_leg_mass=0.03))
    assert light.total_mass() == pytest.approx(small.total_mass() - 0.3 - 6 * 0.03, rel=1e-12)
    # the upper legs' rotational inertia about their centres of mass scales with their mass
    leg = small.legs[0]
    np.testing.assert_allclose(light.model.inertias[leg.prismatic].inertia,
                               0.5 * small.model.inertias[leg.prismatic].inertia, rtol=1e-12)


def test_a_geometry_estimate_on_a_urdf_plant_is_one_line():
    data = copy.deepcopy(RAW)
    data["plant"] = {"urdf": str(URDF)}
    data["estimates"] = {"wide": {"base_radius": 0.11}}
    data["case"] = [{"name": "reference", "law": "eq9", "params": "exact"},
                    {"name": "wide", "law": "eq10", "params": "wide"}]
    with pytest.raises(StudyError, match=r"\[estimates.wide\] base_radius cannot apply to a URDF plant") as err:
        parse_study(data)
    assert "\n" not in str(err.value)


def test_a_small_monte_carlo_study_draws_on_the_groups_masses(tmp_path, small):
    mc = load_montecarlo(study_path("hexapods/precision_hexapod_masses"), trials=2)
    draw = sample_trial(mc, 1)
    assert draw.params.platform_mass == pytest.approx(P.platform_mass * (1 + draw.values["platform_mass"]))
    assert draw.params.lower_leg_mass == pytest.approx(P.lower_leg_mass * (1 + draw.values["lower_leg_mass"]))
    run_montecarlo(mc, tmp_path / "mc", workers=1)
    trials = pd.read_parquet(tmp_path / "mc" / "trials.parquet")
    assert len(trials) == 2 * 3 and (trials.status == "ok").all()
    template = mc.cases["eq10"]
    alone = run_case(dataclasses.replace(template, params=draw.params, params_name="trial1"), small)
    row = trials[(trials.trial == 1) & (trials.law == "eq10")].iloc[0]
    assert row.final_force_z_N == pytest.approx(alone.data["Fe_z_N"].iloc[-1], rel=1e-12)


def test_yourdfpy_reads_the_cad_style_file_as_pinocchio_does():
    """A second parser of the file: every link's pose at random configurations and every mass."""
    from stewart_pin.model.crosscheck import compare_parsers

    report = compare_parsers(URDF, n_configurations=5)
    assert report.ok() and report.n_joints == 19
    assert report.max_position_error < 1e-12 and report.max_mass_error == 0.0
