"""Closed-form inverse kinematics, Newton forward kinematics and J, against independent checks."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import random_poses

from stewart_pin.errors import KinematicsError
from stewart_pin.model.dynamics import perturb_pose
from stewart_pin.model.kinematics import Kinematics, condition_number, exp3, log3, rotation_vector_rate
from stewart_pin.model.loading import closure_residuals


@pytest.fixture(scope="module")
def kin(sm):
    return Kinematics(sm)


def test_closures_hold_at_ik_of_random_poses(sm, kin):
    worst = 0.0
    data = sm.model.createData()
    for x in random_poses(200, seed=1):
        q = kin.inverse(x, check=True).q
        # the residual is measured on Pinocchio's forward kinematics of the tree
        worst = max(worst, closure_residuals(sm, q, data).max())
        # and the tip frame of the tree is where it was asked to be
        pin.framesForwardKinematics(sm.model, data, q)
        tip = data.oMf[sm.tip_frame]
        assert np.allclose(tip.translation, x[:3], atol=1e-14)
        assert np.allclose(tip.rotation, exp3(x[3:]), atol=1e-14)
    assert worst <= 1e-12


def test_ik_fk_round_trip(kin):
    worst = 0.0
    for x in random_poses(100, seed=2):
        x_fk = kin.forward(kin.leg_lengths(x))
        worst = max(worst, np.abs(x_fk - x).max())
    assert worst <= 1e-10


def test_fk_does_not_converge_gives_clear_error(kin):
    with pytest.raises(KinematicsError, match="did not converge"):
        kin.forward(kin.leg_lengths(kin.x0) + np.array([0.3, -0.3, 0.3, -0.3, 0.3, -0.3]),
                    max_iter=3)


def test_jacobian_against_finite_differences(kin):
    h = 1e-6
    for x in random_poses(20, seed=3):
        J = kin.jacobian(x)
        fd = np.column_stack([(kin.leg_lengths(perturb_pose(x, e)) - kin.leg_lengths(perturb_pose(x, -e)))
                              / (2 * h) for e in np.eye(6) * h])
        assert np.abs(J - fd).max() < 1e-8


def test_joint_velocities_and_accelerations_against_finite_differences(sm, kin):
    rng = np.random.default_rng(4)
    h = 1e-6
    for x in random_poses(10, seed=5):
        xd, xdd = rng.normal(size=6), rng.normal(size=6)
        m = kin.motion(x, xd, xdd)
        qp, qm = kin.inverse(perturb_pose(x, h * xd)).q, kin.inverse(perturb_pose(x, -h * xd)).q
        assert np.abs(pin.difference(sm.model, qm, qp) / (2 * h) - m.v).max() < 1e-7
        # acceleration: the joint velocities along the trajectory with x_dot(t) = xd + t xdd;
        # to second order the pose moves by t xd + t^2/2 xdd (with the rotation in world axes)
        def v_at(t):
            return kin.motion(perturb_pose(x, t * xd + 0.5 * t * t * xdd), xd + t * xdd).v
        hh = 1e-5
        fd_a = (v_at(hh) - v_at(-hh)) / (2 * hh)
        assert np.abs(fd_a - m.a).max() < 1e-5 * max(1.0, np.abs(m.a).max())


def test_accelerations_agree_with_pinocchio_closure_kinematics(sm, kin):
    """The leg tip and the platform anchor have the same classical acceleration (Pinocchio)."""
    rng = np.random.default_rng(6)
    data = sm.model.createData()
    x = random_poses(1, seed=7)[0]
    m = kin.motion(x, rng.normal(size=6), rng.normal(size=6))
    pin.forwardKinematics(sm.model, data, m.q, m.v, m.a)
    pin.updateFramePlacements(sm.model, data)
    for leg in sm.legs:
        a1 = pin.getFrameClassicalAcceleration(sm.model, data, leg.frame_leg, pin.LOCAL_WORLD_ALIGNED)
        a2 = pin.getFrameClassicalAcceleration(sm.model, data, leg.frame_platform, pin.LOCAL_WORLD_ALIGNED)
        assert np.abs(a1.linear - a2.linear).max() < 1e-10


def test_velocity_map_is_the_closure_nullspace(sm, kin):
    data = sm.model.createData()
    cds = [c.createData() for c in sm.constraints]
    pin.initConstraintDynamics(sm.model, data, sm.constraints, cds)
    x = random_poses(1, seed=8)[0]
    m = kin.motion(x, np.zeros(6))
    pin.constraintDynamics(sm.model, data, m.q, m.v, np.zeros(sm.model.nv), sm.constraints, cds)
    Jc = pin.getConstraintsJacobian(sm.model, data, sm.constraints, cds)
    G = kin.velocity_map(x)
    assert np.abs(Jc @ G).max() < 1e-12
    assert np.linalg.matrix_rank(Jc) == 18 and sm.model.nv - 18 == 6
    y = np.random.default_rng(9).normal(size=sm.model.nv)
    assert np.allclose(kin.velocity_map_transpose(x, y), G.T @ y, atol=1e-12)


def test_rotation_vector_rate_against_finite_differences():
    rng = np.random.default_rng(10)
    for _ in range(5):
        theta, w = rng.normal(size=3) * 0.8, rng.normal(size=3)
        h = 1e-6
        fd = (log3(exp3(h * w) @ exp3(theta)) - log3(exp3(-h * w) @ exp3(theta))) / (2 * h)
        assert np.allclose(rotation_vector_rate(theta, w), fd, atol=1e-8)


def test_conditioning_and_stroke(kin):
    assert condition_number(kin.jacobian(kin.x0)) == pytest.approx(2.6412, abs=1e-4)
    # a pose that rotates the platform by nearly 90 deg about z brings the legs towards a
    # singularity: the condition number grows
    c = [condition_number(kin.jacobian(np.r_[0, 0, 0.5, 0, 0, a])) for a in (0.0, 0.4, 0.8)]
    assert c[0] < c[1] < c[2]
    with pytest.raises(KinematicsError, match="leg.*stroke"):
        kin.inverse(np.r_[0, 0, 1.0, 0, 0, 0], check=True)
    with pytest.raises(KinematicsError, match="universal angle"):
        kin.check_reach(kin.leg_lengths(kin.x0), np.full(6, 0.7), np.zeros(6))
