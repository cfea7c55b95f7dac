"""Eq. 9 on forward kinematics (``eq9_fk``) against Eq. 9 with the pose measured, and the
readings of Eq. 12 against their definitions."""

import dataclasses

import numpy as np

from stewart_pin.columns import POSE, WRENCH
from stewart_pin.control.sensing import LegMeasurement
from stewart_pin.simulation.case import build_controller
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, study_path


def test_eq9_fk_with_exact_parameters_equals_the_reference(sm):
    """Exact model, noiseless sensors: the estimated pose is the true one to the forward
    kinematics' tolerance, so the run is the reference's (asymmetric wrench: all six axes move)."""
    study = load_study(study_path("asymmetric_wrench"))
    short = lambda c: dataclasses.replace(c, duration=0.2)  # noqa: E731
    ref = run_case(short(study.case("reference")), sm)
    fk = run_case(short(study.case("eq9_fk_exact")), sm)
    assert ref.status == fk.status == "ok"
    diff = np.abs(ref.data.values - fk.data.values).max(axis=0)
    cols = dict(zip(ref.data.columns, diff))
    assert max(cols[c] for c in POSE) < 1e-9
    assert max(cols[c] for c in WRENCH) < 1e-4


def test_eq9_fk_estimate_inverts_the_leg_lengths(sm):
    study = load_study(study_path("asymmetric_wrench"))
    law = build_controller(study.case("eq9_fk_exact"), sm)
    kin = law.dyn.kin
    x = np.array([0.003, -0.002, 0.51, 0.02, -0.01, 0.03])
    v = np.array([0.01, 0.02, -0.01, 0.1, -0.05, 0.02])
    xh, vh = law.estimate(kin.leg_lengths(x), kin.jacobian(x) @ v, None)
    assert np.abs(xh - x).max() < 1e-11
    assert np.abs(vh - v).max() < 1e-9


def _law(sm, name):
    return build_controller(load_study(study_path("asymmetric_wrench")).case(name), sm)


def test_task_and_normalized_readings_follow_their_definitions(sm):
    """``task``: e_x = J^T e_leg; ``normalized``: e_x scaled by -|Fd| / Fd_i; ``projected``:
    the scalar -Fd . e_x / |Fd|, computed from the literal reading's leg error."""
    leg, task = _law(sm, "eq13_leg"), _law(sm, "eq13_task")
    norm, proj = _law(sm, "eq13_normalized"), _law(sm, "eq13_projected")
    rng = np.random.default_rng(3)
    m = LegMeasurement(0.0, leg.l0 + rng.normal(0, 1e-3, 6), rng.normal(0, 1e-2, 6),
                       rng.normal(0, 50.0, 6))
    ldd = rng.normal(0, 0.1, 6)
    e_leg = leg.impedance_error(m, ldd)
    J = np.linalg.inv(leg.gains.J_inv)
    e_x = J.T @ e_leg
    np.testing.assert_allclose(task.impedance_error(m, ldd), e_x, rtol=1e-9, atol=1e-9)
    Fd = leg.Fd
    F = np.linalg.norm(Fd[:3])
    np.testing.assert_allclose(norm.impedance_error(m, ldd), -F / Fd * e_x, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(proj.impedance_error(m, ldd), [-Fd @ e_x / F], rtol=1e-9, atol=1e-9)
