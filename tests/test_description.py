"""The committed URDF is what the generator writes; parameter sets make estimated models."""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers import assert_same_description

from stewart_pin.errors import ParameterError
from stewart_pin.model.geometry import anchors, nominal_legs, sidecar_text, urdf_text
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.loading import apply_parameters, closure_residuals, default_urdf_path
from stewart_pin.model.parameters import ACTUAL, table1_estimates

REPO = Path(__file__).resolve().parents[1]


def test_committed_urdf_is_generated():
    committed = REPO / "urdf" / "stewart.urdf"
    # the same numbers to DESCRIPTION_RTOL: another CPU's float text may differ in its last digit
    assert_same_description(committed.read_text(), urdf_text(ACTUAL),
                            "regenerate: stewart-pin model urdf --out urdf/stewart.urdf")
    assert_same_description((REPO / "urdf" / "stewart.closures.yaml").read_text(), sidecar_text(ACTUAL),
                            "stewart.closures.yaml")
    assert default_urdf_path().read_text() == committed.read_text()  # what the install ships: a copy


def test_urdf_holds_table1(sm):
    root = ET.parse(default_urdf_path()).getroot()
    masses = {l.get("name"): float(l.find("inertial/mass").get("value"))
              for l in root.iter("link") if l.find("inertial") is not None}
    assert masses["platform"] == 20.0
    assert all(masses[f"leg{k}_upper"] == 2.0 and masses[f"leg{k}_lower"] == 6.0 for k in range(1, 7))
    assert sm.total_mass() == pytest.approx(20.0 + 6 * 8.0, abs=1e-12)
    kin = Kinematics(sm)
    # anchors on 0.6 m circles, tip 0.5 m above the base centre
    assert np.allclose(np.linalg.norm(kin.aT[:2], axis=0), 0.6, atol=1e-15)
    assert np.allclose(np.linalg.norm(kin.bT[:2], axis=0), 0.6, atol=1e-15)
    assert np.allclose(kin.x0, [0, 0, 0.5, 0, 0, 0])
    assert closure_residuals(sm, pin.neutral(sm.model)).max() < 1e-15


def test_table1_estimates_change_masses_and_scale_inertias(sm):
    est = apply_parameters(sm, table1_estimates())
    by_name = {n: est.model.inertias[j] for j, n in enumerate(est.model.names)}
    actual = {n: sm.model.inertias[j] for j, n in enumerate(sm.model.names)}
    assert by_name["platform_free"].mass == 10.0
    assert by_name["leg1_prismatic"].mass == 1.5 and by_name["leg4_u2"].mass == 5.0
    assert est.total_mass() == pytest.approx(10.0 + 6 * 6.5)
    # same shapes, uniform density: inertia about the centre of mass scales with the mass
    for name, ratio in (("platform_free", 0.5), ("leg2_prismatic", 0.75), ("leg5_u2", 5 / 6)):
        assert np.allclose(by_name[name].inertia, ratio * actual[name].inertia, rtol=1e-14)
        assert np.allclose(by_name[name].lever, actual[name].lever)
    # the loaded model is untouched
    assert sm.model.inertias[sm.platform_joint].mass == 20.0


def test_anchor_and_com_errors_move_the_estimated_model(sm):
    rng = np.random.default_rng(3)
    offsets = rng.normal(scale=0.005, size=(6, 3))
    p = ACTUAL.replace(base_anchor_offsets=tuple(map(tuple, offsets)),
                       platform_com_offset=(0.01, 0.0, -0.02), lower_leg_com_offset=0.03)
    est = apply_parameters(sm, p)
    kin = Kinematics(est)
    assert np.allclose(kin.aT.T, anchors(ACTUAL).base + offsets, atol=1e-15)
    assert np.allclose(kin.leg_lengths(kin.x0), nominal_legs(p)[1], atol=1e-14)
    assert closure_residuals(est, pin.neutral(est.model)).max() < 1e-14
    assert np.allclose(est.model.inertias[est.platform_joint].lever, [0.01, 0.0, -0.02])
    assert est.model.inertias[est.legs[0].u2].lever[2] == pytest.approx(0.225 + 0.03)


@pytest.mark.parametrize("change", [dict(platform_mass=0.0), dict(upper_leg_mass=-1.0),
                                    dict(stroke_min=0.9), dict(lower_leg_inertia_scale=0.0)])
def test_bad_parameters_are_refused(change):
    with pytest.raises(ParameterError, match=next(iter(change)).split("_inertia")[0]):
        ACTUAL.replace(**change)


def test_the_universal_frames_cross_product_is_numpys_to_the_bit():
    """``geometry._cross`` (the universal frames of a parameter set) takes the products and
    differences of ``np.cross``: every bit the same, signed zeros included, on random
    vectors with zero components; and ``a x b`` is orthogonal to both."""
    from stewart_pin.model.geometry import _cross

    rng = np.random.default_rng(5)
    for _ in range(2000):
        a, b = rng.normal(size=3), rng.normal(size=3)
        a[rng.integers(0, 3)] = rng.choice([0.0, -0.0])
        c = _cross(a, b)
        assert c.tobytes() == np.cross(a, b).tobytes()
        assert abs(c @ a) <= 1e-12 * np.linalg.norm(a) ** 2 * np.linalg.norm(b)
