"""Geometry as a user has it: the base's height and anchor pairs by their spacing in a
study's ``[plant]``; ``model check``'s legs at home, each under a name of its own; a leg
whose parts cannot reach its length is a one-line error."""

import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_one_line_error, run_in_process

from stewart_pin.model.check import check_report
from stewart_pin.model.geometry import anchors, nominal_legs
from stewart_pin.model.legs import leg_labels
from stewart_pin.model.loading import load_model
from stewart_pin.model.parameters import ACTUAL, layout_changes
from stewart_pin.studies.reader import load_study

REPO = Path(__file__).resolve().parents[1]

PLANT_STUDY = """
[study]
name = "mine"
duration = 0.05

[plant]
{plant}

[impedance]
Mx = 50.0
Bx = 1000.0
Kx = 5000.0

[task]
Fd = [0, 0, -500, 0, 0, 0]

[[case]]
name = "reference"
law = "eq9"
params = "exact"
"""


def study_file(tmp_path, plant: str) -> Path:
    path = tmp_path / "mine.toml"
    path.write_text(PLANT_STUDY.format(plant=plant))
    return path


def test_anchor_pairs_by_their_spacing_are_the_anchors_of_those_angles(tmp_path):
    """The spacing measured between the paper's anchors of a pair (a chord of the circle),
    given back as the key, gives the same anchors, base and platform."""
    a = anchors(ACTUAL)
    base_spacing = float(np.linalg.norm(a.base[0] - a.base[1]))
    platform_spacing = float(np.linalg.norm(a.platform[1] - a.platform[2]))
    study = load_study(study_file(tmp_path, f"base_anchor_spacing = {base_spacing!r}\n"
                                            f"platform_anchor_spacing = {platform_spacing!r}\n"))
    p = study.plant.load().parameters  # the paper's anchors again: the paper's plant
    got = anchors(p)
    assert np.allclose(got.base, a.base, atol=1e-12) and np.allclose(got.platform, a.platform, atol=1e-12)
    # every pair of the new layout is that far apart
    for k in (0, 2, 4):
        assert np.linalg.norm(got.base[k] - got.base[k + 1]) == pytest.approx(base_spacing, rel=1e-12)


def test_the_base_height_moves_the_base_not_the_legs(tmp_path):
    """The paper's platform with its base at z = 0.25 and its tip at 0.75: the same legs at
    home, the same holding forces, the universal centres at z = 0.25."""
    sm = load_study(study_file(tmp_path, "base_height = 0.25\ntip_height = 0.75\n")).plant.load()
    paper = check_report(load_model(), n_configurations=1)
    mine = check_report(sm, n_configurations=1)
    assert mine.x0[2] == pytest.approx(0.75)
    assert np.allclose(mine.leg_lengths, paper.leg_lengths, rtol=1e-12)
    assert np.allclose(mine.tau0, paper.tau0, rtol=1e-9)
    assert np.allclose(anchors(sm.parameters).base[:, 2], 0.25)


def test_model_check_prints_the_legs_at_home(tmp_path, capsys):
    """Leg lengths, strokes and margins at home, against the anchors' distances (geometry,
    not the loaded model's kinematics)."""
    proc = run_in_process(capsys, "model", "check")
    assert proc.returncode == 0, proc.stderr
    block = proc.stdout.split("Leg lengths at home (m)\n", 1)[1].split("\n\n", 1)[0].splitlines()[1:]
    _, lengths = nominal_legs(ACTUAL)
    assert len(block) == 6
    for k, line in enumerate(block):
        name, length, lo, hi, to_min, to_max = line.split()
        assert name == f"leg{k + 1}"
        assert float(length) == pytest.approx(lengths[k], abs=1e-6)
        assert (float(lo), float(hi)) == (ACTUAL.stroke_min, ACTUAL.stroke_max)
        assert float(to_min) == pytest.approx(lengths[k] - ACTUAL.stroke_min, abs=2e-6)
        assert float(to_max) == pytest.approx(ACTUAL.stroke_max - lengths[k], abs=2e-6)


@pytest.mark.parametrize("names", [[f"ball_{k}" for k in range(1, 7)], [f"w_{k}" for k in range(1, 7)]])
def test_model_check_tells_the_legs_apart(tmp_path, capsys, names):
    """Closures named ``ball_1`` .. ``ball_6`` (or MuJoCo Menagerie's ``w_1`` ..): each holding
    force and leg length under its own closure's name."""
    shutil.copy(REPO / "urdf" / "stewart.urdf", tmp_path / "stewart.urdf")
    sidecar = (REPO / "urdf" / "stewart.closures.yaml").read_text()
    for k, name in enumerate(names, start=1):
        sidecar = sidecar.replace(f"name: leg{k}_spherical", f"name: {name}")
    (tmp_path / "stewart.closures.yaml").write_text(sidecar)
    proc = run_in_process(capsys, "model", "check", "--urdf", tmp_path / "stewart.urdf")
    assert proc.returncode == 0, proc.stderr
    forces = proc.stdout.split("Holding leg forces", 1)[1].splitlines()[1:7]
    legs = proc.stdout.split("Leg lengths at home (m)\n", 1)[1].splitlines()[1:7]
    assert [line.split()[0] for line in forces] == names
    assert [line.split()[0] for line in legs] == names


def test_leg_labels():
    assert leg_labels([f"leg{k}_spherical" for k in range(1, 7)]) == [f"leg{k}" for k in range(1, 7)]
    assert leg_labels([f"strut{k}_ball_joint" for k in range(1, 7)]) == [f"strut{k}" for k in range(1, 7)]
    assert leg_labels([f"ball_{k}_closure" for k in range(1, 7)]) == [f"ball_{k}" for k in range(1, 7)]


def test_a_leg_whose_parts_cannot_reach_is_a_one_line_error(tmp_path, capsys):
    """0.3 + 0.3 m of lower and upper leg for a 0.647 m leg (the anchors' distance at the
    nominal pose): refused, naming the leg and the keys, by model check and by simulate."""
    study = study_file(tmp_path, "lower_leg_length = 0.3\nupper_leg_length = 0.3\n")
    for args in (("model", "check", "--plant", study), ("simulate", study, "--out", tmp_path / "o")):
        line = assert_one_line_error(run_in_process(capsys, *args), "[plant]", "leg1",
                                     "lower_leg_length + upper_leg_length")
        assert f"{nominal_legs(ACTUAL)[1][0]:.6g}" in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("plant, names", [
    ("base_anchor_spacing = 0.2\nbase_anchor_angles_deg = [-10, 10, 110, 130, 230, 250]\n",
     ["base_anchor_spacing", "base_anchor_angles_deg", "exclusive"]),
    ("platform_anchor_spacing = 1.2\n", ["platform_anchor_spacing"]),
    ("base_height = \"low\"\n", ["base_height"]),
], ids=["spacing_and_angles", "spacing_too_large", "height_not_a_number"])
def test_bad_layout_keys(tmp_path, capsys, plant, names):
    assert_one_line_error(run_in_process(capsys, "model", "check", "--plant", study_file(tmp_path, plant)),
                          "[plant]", *names)


def test_layout_changes_keep_the_other_keys():
    changes = layout_changes({"platform_mass": 30.0, "base_height": 0.1,
                              "base_anchor_offsets": ((0.0, 0.0, 0.01),) * 6})
    assert changes["platform_mass"] == 30.0 and "base_height" not in changes
    assert [o[2] for o in changes["base_anchor_offsets"]] == pytest.approx([0.11] * 6)
