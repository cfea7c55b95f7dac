"""The ``stewart-pin model`` commands, run as a user runs them.

In a subprocess where the exit code and stderr are the behaviour, in-process
(:func:`stewart_pin.cli.main.main`) where a subprocess adds nothing. Every figure ``model
check`` prints is held against an independent computation here; every bad input must give
a non-zero exit, exactly one line on stderr naming the file or element, and no traceback;
``model urdf`` and ``model plot`` print the files they really wrote and never replace a
file that is not their own previous output without ``--force``.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers import assert_one_line_error, assert_same_description, run

from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.geometry import anchors
from stewart_pin.model.loading import load_model
from stewart_pin.model.parameters import ACTUAL, N_LEGS

REPO = Path(__file__).resolve().parents[1]
COMMITTED_URDF = REPO / "urdf" / "stewart.urdf"
COMMITTED_SIDECAR = REPO / "urdf" / "stewart.closures.yaml"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def model_copy(tmp_path: Path) -> Path:
    """A copy of the committed URDF and its sidecar in ``tmp_path``; returns the URDF path."""
    shutil.copy(COMMITTED_URDF, tmp_path / "stewart.urdf")
    shutil.copy(COMMITTED_SIDECAR, tmp_path / "stewart.closures.yaml")
    return tmp_path / "stewart.urdf"


# --- model check: the figures ------------------------------------------------------------
@pytest.fixture(scope="module")
def check_output(tmp_path_factory) -> str:
    proc = run("model", "check", cwd=tmp_path_factory.mktemp("check"))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    return proc.stdout


def _value(text: str, label: str) -> str:
    match = re.search(rf"^\s*{re.escape(label)}\s+(\S+)", text, re.MULTILINE)
    assert match, f"no line {label!r} in:\n{text}"
    return match.group(1)


@pytest.mark.slow
def test_check_degrees_of_freedom(check_output):
    nv, rows = int(_value(check_output, "tree velocity dimension nv")), \
        int(_value(check_output, "closure constraint rows"))
    rank = int(_value(check_output, "constraint Jacobian rank"))
    mobility = int(_value(check_output, "mobility nv - rank"))
    # independently: the closure Jacobian as differences of the two frames' point Jacobians
    sm = load_model()
    model, data = sm.model, sm.model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    pin.updateFramePlacements(model, data)
    rows_j = [pin.getFrameJacobian(model, data, leg.frame_leg, pin.LOCAL_WORLD_ALIGNED)[:3]
              - pin.getFrameJacobian(model, data, leg.frame_platform, pin.LOCAL_WORLD_ALIGNED)[:3]
              for leg in sm.legs]
    Jc = np.vstack(rows_j)
    # 6 legs x (2 universal + 1 prismatic) + free flyer 6
    assert nv == 3 * N_LEGS + 6 == model.nv
    assert rows == 3 * N_LEGS == Jc.shape[0]
    assert rank == np.linalg.matrix_rank(Jc) == 18
    assert mobility == 6 == nv - rank


@pytest.mark.slow
def test_check_masses(check_output):
    total = float(re.search(r"^\s*total\s+([\d.]+) kg$", check_output, re.MULTILINE).group(1))
    bodies = re.findall(r"^\s*(\w+)\s+(\w+)\s+([\d.]+) kg$", check_output, re.MULTILINE)
    masses = {body: float(m) for body, _, m in bodies}
    expected_total = ACTUAL.platform_mass + N_LEGS * (ACTUAL.upper_leg_mass + ACTUAL.lower_leg_mass)
    urdf_total = sum(float(m.get("value")) for m in ET.parse(COMMITTED_URDF).getroot().iter("mass"))
    assert expected_total == pytest.approx(68.0)
    assert total == pytest.approx(68.0, abs=5e-4)
    assert urdf_total == pytest.approx(68.0)
    assert len(masses) == 3 * N_LEGS + 1
    assert sum(masses.values()) == pytest.approx(68.0, abs=5e-3)
    assert masses["platform"] == pytest.approx(ACTUAL.platform_mass)
    for k in range(1, N_LEGS + 1):
        assert masses[f"leg{k}_lower"] == pytest.approx(ACTUAL.lower_leg_mass)
        assert masses[f"leg{k}_upper"] == pytest.approx(ACTUAL.upper_leg_mass)
        assert masses[f"leg{k}_cross"] == 0.0


@pytest.mark.slow
def test_check_closure_residual(check_output):
    worst = float(_value(check_output, "worst"))
    assert 0.0 <= worst < 1e-12
    # independently: the anchors of the parameters against Pinocchio's frames
    sm = load_model()
    data = sm.model.createData()
    pin.framesForwardKinematics(sm.model, data, pin.neutral(sm.model))
    a = anchors(ACTUAL)
    tip = np.array([0.0, 0.0, ACTUAL.tip_height])
    for k, leg in enumerate(sm.legs):
        assert np.allclose(data.oMf[leg.frame_leg].translation, a.platform[k] + tip, atol=1e-12)


@pytest.mark.slow
def test_check_holding_forces(check_output):
    tau0 = np.array([float(v) for v in
                     re.findall(r"^\s*leg\d\s+(-?[\d.]+) N$", check_output, re.MULTILINE)])
    assert tau0.shape == (N_LEGS,)
    sm = load_model()
    kin_x0 = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    assert np.allclose(tau0, TaskSpaceDynamics(sm).holding_forces(kin_x0), atol=1e-6)
    # independently: those leg forces hold the closed chain still (constrained dynamics)
    model, data = sm.model, sm.model.createData()
    cdatas = [c.createData() for c in sm.constraints]
    tau = np.zeros(model.nv)
    tau[sm.actuated_v] = tau0
    pin.initConstraintDynamics(model, data, sm.constraints, cdatas)
    ddq = pin.constraintDynamics(model, data, pin.neutral(model), np.zeros(model.nv), tau,
                                 sm.constraints, cdatas)
    assert np.max(np.abs(ddq)) < 1e-6
    # the printed pose is the nominal one
    assert "x0 = [0 0 0.5 0 0 0]" in check_output


@pytest.mark.slow
def test_check_condition_number(check_output):
    cond = float(_value(check_output, "condition number"))
    # independently: J rows [u, r x u] from the parameters' anchors
    a = anchors(ACTUAL)
    c = a.platform + np.array([0.0, 0.0, ACTUAL.tip_height])
    u = (c - a.base) / np.linalg.norm(c - a.base, axis=1)[:, None]
    r = c - np.array([0.0, 0.0, ACTUAL.tip_height])
    J = np.hstack([u, np.cross(r, u)])
    assert cond == pytest.approx(np.linalg.cond(J), abs=1e-4)
    assert cond == pytest.approx(2.64, abs=0.01)


@pytest.mark.slow
def test_check_names_the_files(check_output):
    assert str(COMMITTED_URDF.name) in _value(check_output, "URDF")
    assert "stewart.closures.yaml" in check_output


@pytest.mark.slow
def test_check_explicit_files(model_copy, tmp_path):
    proc = run("model", "check", "--urdf", model_copy,
               "--sidecar", model_copy.with_name("stewart.closures.yaml"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert str(model_copy) in proc.stdout


# --- model urdf, model plot ----------------------------------------------------------------
def test_urdf_writes_the_committed_description(tmp_path):
    out = tmp_path / "stewart.urdf"
    proc = run("model", "urdf", "--out", out, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert_same_description(out.read_text(), COMMITTED_URDF.read_text(), str(out))
    sidecar = tmp_path / "stewart.closures.yaml"
    assert_same_description(sidecar.read_text(), COMMITTED_SIDECAR.read_text(), str(sidecar))
    assert str(out) in proc.stdout and str(sidecar) in proc.stdout


@pytest.mark.slow
def test_plot_writes_png(tmp_path):
    out = tmp_path / "nominal.png"
    proc = run("model", "plot", "--out", out, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = out.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 20_000


@pytest.mark.slow
def test_plot_at_a_pose(tmp_path):
    out = tmp_path / "moved.png"
    proc = run("model", "plot", "--out", out, "--pose", "0.03", "-0.02", "0.52", "0.05",
               "-0.05", "0.2", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:8] == PNG_SIGNATURE


def test_draw_manipulator_axes():
    from stewart_pin.model.drawing import draw_manipulator, manipulator_points

    sm = load_model()
    x0 = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    ax = draw_manipulator(sm, x0)
    spans = [np.ptp(lim) for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    assert np.allclose(spans, spans[0])
    assert "0.500" in ax.get_title() and ax.get_xlabel() == "x (m)"
    pts = manipulator_points(sm, x0)
    a = anchors(ACTUAL)
    assert np.allclose(pts["base"], a.base, atol=1e-12)
    assert np.allclose(pts["platform"], pts["sphere"], atol=1e-12)
    lower = np.linalg.norm(pts["lower_end"] - pts["base"], axis=1)
    upper = np.linalg.norm(pts["sphere"] - pts["upper_start"], axis=1)
    assert np.allclose(lower, ACTUAL.lower_leg_length)
    assert np.allclose(upper, ACTUAL.upper_leg_length)


# --- the command line itself ---------------------------------------------------------------
@pytest.mark.slow
def test_version_and_help(tmp_path):
    proc = run("--version", cwd=tmp_path)
    assert proc.returncode == 0 and re.fullmatch(r"stewart-pin \d+\.\d+\.\d+\n", proc.stdout)
    for args in ([], ["model"], ["model", "check"], ["model", "urdf"], ["model", "plot"]):
        proc = run(*args, "--help", cwd=tmp_path)
        assert proc.returncode == 0, (args, proc.stderr)
        assert proc.stdout.startswith("usage: stewart-pin"), args


@pytest.mark.parametrize("args", [[], ["model"], ["model", "frobnicate"], ["model", "urdf"],
                                  ["model", "plot", "--out", "x.png", "--pose", "0", "0"],
                                  ["model", "plot", "--out", "x.png", "--pose", "0", "0", "nan",
                                   "0", "0", "0"]])
def test_usage_errors_exit_2(args, tmp_path):
    proc = run(*args, cwd=tmp_path)
    assert proc.returncode == 2, (args, proc.stderr)
    assert "Traceback" not in proc.stderr and "usage: stewart-pin" in proc.stderr


def test_console_script(tmp_path):
    script = Path(sys.executable).with_name("stewart-pin")
    if not script.exists():
        pytest.skip(f"no stewart-pin script beside {sys.executable}")
    proc = subprocess.run([str(script), "--version"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.startswith("stewart-pin ")


# --- bad input: one line on stderr, exit 1, no traceback -----------------------------------
@pytest.mark.slow
def test_missing_urdf(tmp_path):
    missing = tmp_path / "nowhere.urdf"
    assert_one_line_error(run("model", "check", "--urdf", missing, cwd=tmp_path), str(missing))


@pytest.mark.slow
def test_malformed_urdf(model_copy, tmp_path):
    broken = tmp_path / "broken.urdf"
    text = COMMITTED_URDF.read_text()
    broken.write_text(text[: len(text) // 2])  # cut in the middle of an element
    shutil.copy(COMMITTED_SIDECAR, tmp_path / "broken.closures.yaml")
    line = assert_one_line_error(run("model", "check", "--urdf", broken, cwd=tmp_path),
                                 str(broken))
    assert "malformed" in line


@pytest.mark.slow
def test_sidecar_with_unknown_frame(model_copy, tmp_path):
    odd = tmp_path / "odd.closures.yaml"
    text = COMMITTED_SIDECAR.read_text()
    assert "frame2: leg4_sphere_platform" in text
    odd.write_text(text.replace("frame2: leg4_sphere_platform", "frame2: leg4_sphere_nowhere"))
    proc = run("model", "check", "--urdf", model_copy, "--sidecar", odd, cwd=tmp_path)
    assert_one_line_error(proc, str(odd), "leg4_sphere_nowhere")


def _edit_urdf(path: Path, edit) -> None:
    tree = ET.parse(path)
    edit(tree.getroot())
    tree.write(path, xml_declaration=True, encoding="utf-8")


@pytest.mark.slow
def test_closure_that_does_not_close(model_copy, tmp_path):
    def shift_anchor(root):
        joint = next(j for j in root.iter("joint") if j.get("name") == "leg3_sphere_platform_fixed")
        origin = joint.find("origin")
        xyz = [float(v) for v in origin.get("xyz").split()]
        xyz[0] += 0.01  # 1 cm
        origin.set("xyz", " ".join(repr(v) for v in xyz))

    _edit_urdf(model_copy, shift_anchor)
    line = assert_one_line_error(run("model", "check", "--urdf", model_copy, cwd=tmp_path),
                                 str(model_copy), "leg3")
    assert "close" in line


@pytest.mark.slow
def test_non_positive_mass(model_copy, tmp_path):
    def negative_mass(root):
        link = next(k for k in root.iter("link") if k.get("name") == "leg2_lower")
        link.find("inertial/mass").set("value", "-1")

    _edit_urdf(model_copy, negative_mass)
    line = assert_one_line_error(run("model", "check", "--urdf", model_copy, cwd=tmp_path),
                                 str(model_copy), "leg2_lower")
    assert "mass" in line


@pytest.mark.slow
def test_non_physical_inertia(model_copy, tmp_path):
    def negative_inertia(root):
        link = next(k for k in root.iter("link") if k.get("name") == "leg4_upper")
        link.find("inertial/inertia").set("ixx", "-5")

    _edit_urdf(model_copy, negative_inertia)
    line = assert_one_line_error(run("model", "check", "--urdf", model_copy, cwd=tmp_path),
                                 str(model_copy), "leg4_upper")
    assert "positive semi-definite" in line


@pytest.mark.slow
def test_urdf_that_the_urdf_parser_rejects(model_copy, tmp_path):
    # well-formed XML, but a joint names a link that does not exist: Pinocchio's URDF
    # parser prints several lines on stderr before it fails; the CLI folds them into one
    def dangling_parent(root):
        joint = next(j for j in root.iter("joint") if j.get("name") == "leg2_u2")
        joint.find("parent").set("link", "leg2_nowhere")

    _edit_urdf(model_copy, dangling_parent)
    assert_one_line_error(run("model", "check", "--urdf", model_copy, cwd=tmp_path),
                          str(model_copy), "leg2_nowhere")


@pytest.mark.slow
def test_pose_out_of_reach(tmp_path):
    out = tmp_path / "far.png"
    proc = run("model", "plot", "--out", out, "--pose", "0", "0", "1.5", "0", "0", "0",
               cwd=tmp_path)
    line = assert_one_line_error(proc, "leg")
    assert "stroke" in line
    assert not out.exists()


def test_unwritable_output(tmp_path):
    out = tmp_path / "no_such_folder" / "stewart.urdf"
    assert_one_line_error(run("model", "urdf", "--out", out, cwd=tmp_path), str(out))


@pytest.mark.slow
def test_crosscheck_on_a_robot_written_by_others(tmp_path):
    proc = run("model", "crosscheck", "--robot", "ur5", "--configurations", "5", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "ur5_robot.urdf" in proc.stdout and "yes" in proc.stdout.splitlines()[-1]
    assert_one_line_error(run("model", "crosscheck", "--robot", "nao", cwd=tmp_path), "nao")


# --- the model check in the library --------------------------------------------------------
@pytest.mark.slow
def test_check_report_is_what_the_command_prints(check_output):
    from stewart_pin.model.check import check_report, format_check_report

    report = check_report(load_model())
    assert format_check_report(report) + "\n" == check_output
    assert report.mobility == 6 and report.rank == 18
    report.check()  # sound: no error


def test_check_report_refuses_a_wrong_mobility():
    import dataclasses

    from stewart_pin.errors import ModelError
    from stewart_pin.model.check import check_report

    # the chain with one spherical closure left out: 15 rows of rank 15, mobility 24 - 15 = 9
    sm = load_model()
    five = dataclasses.replace(sm, constraints=list(sm.constraints)[:5])
    report = check_report(five, n_configurations=2)
    assert (report.closure_rows, report.rank, report.mobility) == (15, 15, 9)
    with pytest.raises(ModelError, match="mobility is 9, expected 6"):
        report.check()


# --- model plot / model urdf: what is written, and never over a stranger's file --------------
def _main(capsys, *args) -> tuple[int, str, str]:
    from stewart_pin.cli.main import main

    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def _printed_path(stdout: str, label: str) -> Path:
    match = re.search(rf"^{label}\s+(.+)$", stdout, re.MULTILINE)
    assert match, stdout
    return Path(match.group(1))


@pytest.mark.slow
def test_plot_without_extension_prints_the_file_it_writes(tmp_path, capsys):
    code, out, _ = _main(capsys, "model", "plot", "--out", tmp_path / "drawing")
    assert code == 0
    written = _printed_path(out, "plot")
    assert sorted(tmp_path.iterdir()) == [written] == [tmp_path / "drawing.png"]
    assert written.read_bytes()[:8] == PNG_SIGNATURE


@pytest.mark.slow
@pytest.mark.parametrize("name", ["again.png", "again.svg", "again.pdf"])
def test_plot_replaces_its_own_previous_output(tmp_path, capsys, name):
    out = tmp_path / name
    assert _main(capsys, "model", "plot", "--out", out)[0] == 0
    first = out.stat().st_mtime_ns
    code, stdout, err = _main(capsys, "model", "plot", "--out", out, "--pose", "0", "0", "0.52",
                              "0", "0", "0.1")
    assert code == 0, err
    assert _printed_path(stdout, "plot") == out and out.stat().st_mtime_ns >= first
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # no temporary left


@pytest.mark.slow
def test_plot_refuses_a_strangers_file(tmp_path):
    notes = tmp_path / "notes.png"
    notes.write_text("my notes, not a drawing\n")
    line = assert_one_line_error(run("model", "plot", "--out", notes, cwd=tmp_path), str(notes))
    assert "--force" in line
    assert notes.read_text() == "my notes, not a drawing\n"
    proc = run("model", "plot", "--out", notes, "--force", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert notes.read_bytes()[:8] == PNG_SIGNATURE


@pytest.mark.slow
def test_plot_in_a_format_without_a_mark_needs_force_to_replace(tmp_path, capsys):
    out = tmp_path / "drawing.jpg"
    assert _main(capsys, "model", "plot", "--out", out)[0] == 0
    assert out.read_bytes()[:2] == b"\xff\xd8"  # JPEG
    code, _, err = _main(capsys, "model", "plot", "--out", out)
    assert code == 1 and "--force" in err and len(err.splitlines()) == 1
    assert _main(capsys, "model", "plot", "--out", out, "--force")[0] == 0


def test_plot_unknown_extension(tmp_path, capsys):
    code, _, err = _main(capsys, "model", "plot", "--out", tmp_path / "drawing.xyz")
    assert code == 1 and "unknown image format 'xyz'" in err
    assert list(tmp_path.iterdir()) == []


def test_urdf_replaces_its_own_previous_output(model_copy, tmp_path, capsys):
    # the committed description (a previous output) in place: replaced without --force
    code, out, err = _main(capsys, "model", "urdf", "--out", model_copy)
    assert code == 0, err
    assert _printed_path(out, "URDF") == model_copy
    assert _printed_path(out, "sidecar") == model_copy.with_name("stewart.closures.yaml")
    assert_same_description(model_copy.read_text(), COMMITTED_URDF.read_text(), str(model_copy))


@pytest.mark.slow
def test_urdf_refuses_a_strangers_file(tmp_path):
    mine = tmp_path / "mine.urdf"
    mine.write_text('<?xml version="1.0"?>\n<robot name="mine"/>\n')
    line = assert_one_line_error(run("model", "urdf", "--out", mine, cwd=tmp_path), str(mine))
    assert "--force" in line
    assert mine.read_text().endswith('<robot name="mine"/>\n')
    assert not (tmp_path / "mine.closures.yaml").exists()
    proc = run("model", "urdf", "--out", mine, "--force", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert_same_description(mine.read_text(), COMMITTED_URDF.read_text(), str(mine))


def test_urdf_refuses_a_strangers_sidecar_and_writes_nothing(tmp_path, capsys):
    sidecar = tmp_path / "new.closures.yaml"
    sidecar.write_text("closures: []\n")
    code, _, err = _main(capsys, "model", "urdf", "--out", tmp_path / "new.urdf")
    assert code == 1 and str(sidecar) in err and len(err.splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.closures.yaml"]
    assert sidecar.read_text() == "closures: []\n"


def _older_header(text: str) -> str:
    """``text`` with the header an earlier version wrote: the writer's old module name, no
    parameters line."""
    text = text.replace("stewart_pin.model.geometry.", "stewart_pin.geometry.")
    return re.sub(r"\n\s*parameters: \{.*\} -->", " -->", text)


def test_urdf_refuses_a_generated_file_of_other_parameters(tmp_path, capsys):
    from stewart_pin.model.parameters import table1_estimates
    from stewart_pin.outputs.model_files import write_urdf

    theirs = tmp_path / "estimates.urdf"
    write_urdf(theirs, params=table1_estimates())
    before = theirs.read_bytes()
    code, _, err = _main(capsys, "model", "urdf", "--out", theirs)
    assert code == 1 and len(err.splitlines()) == 1 and str(theirs) in err
    assert "other parameters" in err and "--force" in err
    assert theirs.read_bytes() == before
    # the same file as an earlier version wrote it: still this tool's, still refused
    theirs.write_text(_older_header(before.decode()))
    code, _, err = _main(capsys, "model", "urdf", "--out", theirs)
    assert code == 1 and "other parameters" in err
    code, _, err = _main(capsys, "model", "urdf", "--out", theirs, "--force")
    assert code == 0, err
    assert_same_description(theirs.read_text(), COMMITTED_URDF.read_text(), str(theirs))


def test_urdf_replaces_an_earlier_versions_output_of_the_same_parameters(tmp_path, capsys):
    old = tmp_path / "stewart.urdf"
    old.write_text(_older_header(COMMITTED_URDF.read_text()))
    (tmp_path / "stewart.closures.yaml").write_text(
        COMMITTED_SIDECAR.read_text().replace("stewart_pin.model.geometry.", "stewart_pin.geometry."))
    assert "stewart_pin.model.geometry" not in old.read_text()
    code, _, err = _main(capsys, "model", "urdf", "--out", old)
    assert code == 0, err
    assert_same_description(old.read_text(), COMMITTED_URDF.read_text(), str(old))


def test_a_loaded_model_knows_the_parameters_it_was_written_from(tmp_path):
    from stewart_pin.model.parameters import table1_estimates
    from stewart_pin.outputs.model_files import write_urdf

    est = table1_estimates()
    path, _ = write_urdf(tmp_path / "est.urdf", params=est)
    sm = load_model(path)
    assert sm.parameters == est
    # the model is made of them: 10 + 6 (1.5 + 5) kg by hand, the masses the URDF holds
    assert sm.total_mass() == pytest.approx(10.0 + 6 * (1.5 + 5.0), rel=1e-12)
    assert load_model().parameters == ACTUAL
    # edited by hand (a mass changed), or written by others: the parameters are not known
    path.write_text(path.read_text().replace('<mass value="10.0"/>', '<mass value="11.0"/>', 1))
    assert load_model(path).total_mass() == pytest.approx(50.0, rel=1e-12)
    assert load_model(path).parameters is None
    older = tmp_path / "old.urdf"
    older.write_text(_older_header(COMMITTED_URDF.read_text()))
    shutil.copy(COMMITTED_SIDECAR, tmp_path / "old.closures.yaml")
    assert load_model(older).parameters is None


def test_a_models_repr_is_one_line():
    text = repr(load_model())
    assert "\n" not in text and len(text) < 200, text
    assert text.startswith("StewartModel(") and "nv=24" in text and "total_mass=68 kg" in text
