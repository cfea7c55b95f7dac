"""Pinocchio and yourdfpy must read the same robot from the same URDF file."""

import xml.etree.ElementTree as ET
from pathlib import Path

import pinocchio as pin
import pytest
import yourdfpy

from stewart_pin.errors import ModelError
from stewart_pin.model.crosscheck import compare_models, compare_parsers, example_robot_urdf
from stewart_pin.model.loading import default_urdf_path

TOL = 1e-9


def xml_counts(urdf: Path) -> tuple[int, int, float]:
    """Links, non-fixed joints and total mass, read with xml.etree alone."""
    root = ET.parse(urdf).getroot()
    n_joints = sum(j.get("type") != "fixed" for j in root.findall("joint"))
    mass = sum(float(m.get("value")) for m in root.iter("mass"))
    return len(root.findall("link")), n_joints, mass


def load_yourdfpy(urdf: Path) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(urdf), build_scene_graph=True, load_meshes=False,
                              load_collision_meshes=False)


def edited_copy(tmp_path: Path, edit) -> Path:
    """A copy of the Stewart URDF after ``edit(root)`` changed its XML tree."""
    tree = ET.parse(default_urdf_path())
    edit(tree.getroot())
    path = tmp_path / "stewart_edited.urdf"
    tree.write(path, xml_declaration=True)
    return path


def test_stewart_urdf_parsers_agree():
    urdf = default_urdf_path()
    report = compare_parsers(urdf, n_configurations=25, seed=1)
    n_links, n_joints, total_mass = xml_counts(urdf)

    assert report.ok(TOL), report
    assert report.n_configurations == 25
    assert report.n_links == n_links == 33
    assert report.n_joints == n_joints == 19  # 1 floating + 12 revolute + 6 prismatic
    assert report.max_mass_error <= TOL
    assert total_mass == pytest.approx(68.0, abs=TOL)
    assert pin.computeTotalMass(pin.buildModelFromUrdf(str(urdf))) == pytest.approx(68.0, abs=TOL)


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_example_robot_data_parsers_agree(robot):
    urdf = example_robot_urdf(robot)
    assert urdf.is_file() and urdf.suffix == ".urdf"
    report = compare_parsers(urdf, n_configurations=20)
    n_links, n_joints, _ = xml_counts(urdf)

    assert report.ok(TOL), report
    assert (report.n_links, report.n_joints) == (n_links, n_joints)


def test_shifted_joint_origin_is_detected(tmp_path):
    def shift_leg1_u1(root):
        origin = root.find("joint[@name='leg1_u1']/origin")
        x, y, z = map(float, origin.get("xyz").split())
        origin.set("xyz", f"{x + 1e-3!r} {y!r} {z!r}")

    shifted = edited_copy(tmp_path, shift_leg1_u1)
    pin_model = pin.buildModelFromUrdf(str(default_urdf_path()), mimic=True)
    report = compare_models(pin_model, load_yourdfpy(shifted))

    assert report.max_position_error == pytest.approx(1e-3, abs=1e-9)
    assert report.max_rotation_error <= TOL
    assert report.worst_link.startswith("leg1_")
    assert not report.ok()


def test_renamed_link_raises_model_error(tmp_path):
    def rename_leg1_upper(root):
        for element in root.iter():
            if element.tag in ("link", "parent", "child"):
                for key in ("name", "link"):
                    if element.get(key) == "leg1_upper":
                        element.set(key, "leg1_rod")

    renamed = edited_copy(tmp_path, rename_leg1_upper)
    pin_model = pin.buildModelFromUrdf(str(default_urdf_path()), mimic=True)
    with pytest.raises(ModelError, match="leg1_upper"):
        compare_models(pin_model, load_yourdfpy(renamed))


def test_changed_mass_raises_model_error(tmp_path):
    def heavier_leg1_lower(root):
        root.find("link[@name='leg1_lower']/inertial/mass").set("value", "6.000001")

    heavier = edited_copy(tmp_path, heavier_leg1_lower)
    pin_model = pin.buildModelFromUrdf(str(default_urdf_path()), mimic=True)
    with pytest.raises(ModelError, match="link 'leg1_lower' mass"):
        compare_models(pin_model, load_yourdfpy(heavier))
