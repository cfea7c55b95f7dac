"""Task-space dynamics (Eq. 1-3) against Pinocchio's constrained dynamics and statics."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import random_poses

from stewart_pin.model.dynamics import TaskSpaceDynamics, perturb_pose
from stewart_pin.model.geometry import anchors
from stewart_pin.model.loading import apply_parameters
from stewart_pin.model.parameters import ACTUAL, table1_estimates
from stewart_pin.model.plant import Plant


@pytest.fixture(scope="module")
def dyn(sm):
    return TaskSpaceDynamics(sm)


@pytest.mark.parametrize("params", [None, table1_estimates()], ids=["actual", "estimates"])
def test_task_space_acceleration_equals_constrained_dynamics(sm, params):
    model = sm if params is None else apply_parameters(sm, params)
    dyn, plant = TaskSpaceDynamics(model), Plant(model)
    rng = np.random.default_rng(11)
    worst = 0.0
    for x in random_poses(25, seed=12):
        xd = rng.normal(size=6) * 0.3
        tau, wrench = rng.normal(size=6) * 200.0, rng.normal(size=6) * 100.0
        M, C, D = dyn.terms(x, xd)
        a_task = np.linalg.solve(M, D @ tau + wrench - C)
        a_pin = plant.tip_acceleration(x, xd, tau, wrench)  # Lagrange multipliers, pin
        worst = max(worst, np.abs(a_task - a_pin).max() / np.abs(a_pin).max())
    assert worst <= 1e-8


def test_D_equals_the_leg_rows_of_the_velocity_map(sm, dyn):
    """D maps leg forces to the tip wrench; its transpose is the velocity map's leg rows."""
    for x in random_poses(5, seed=13):
        G = dyn.kin.velocity_map(x)
        assert np.abs(dyn.D(x) - G[sm.actuated_v].T).max() < 1e-14


def test_mass_matrix_is_symmetric_positive_definite(dyn):
    M = dyn.mass_matrix(random_poses(1, seed=14)[0])
    assert np.allclose(M, M.T, atol=1e-14)
    assert np.linalg.eigvalsh(M).min() > 0


def _independent_jacobian(p, x):
    """J from the anchor geometry alone (rows [u_k, b_k x u_k] at a level pose)."""
    a = anchors(p)
    c = a.platform + x[:3]
    u = (c - a.base) / np.linalg.norm(c - a.base, axis=1)[:, None]
    return np.c_[u, np.cross(c - x[:3], u)]


def test_holding_forces_with_massless_legs_solve_the_statics(sm):
    massless = apply_parameters(sm, ACTUAL)
    for leg in massless.legs:
        for joint in (leg.u1, leg.u2, leg.prismatic):
            massless.model.inertias[joint] = pin.Inertia.Zero()
    dyn = TaskSpaceDynamics(massless)
    for x in (np.r_[0, 0, 0.5, 0, 0, 0], np.r_[0.02, -0.01, 0.52, 0, 0, 0]):
        weight = np.array([0, 0, -20.0 * 9.81, 0, 0, 0])  # platform only, at the tip (its CoM)
        f = np.linalg.solve(_independent_jacobian(ACTUAL, x).T, -weight)
        assert np.allclose(dyn.holding_forces(x), f, rtol=1e-12, atol=1e-10)


def test_plant_at_rest_under_holding_forces(sm, dyn):
    plant = Plant(sm)
    for x in (plant.kin.x0, random_poses(1, seed=15)[0]):
        tau0 = dyn.holding_forces(x)
        assert np.abs(plant.tip_acceleration(x, np.zeros(6), tau0)).max() <= 1e-9


def test_linearization_predicts_small_motions(sm, dyn):
    """Eq. 3 predicts the plant's acceleration near x0 to second order in the deviation."""
    lin = dyn.linearize()
    assert np.allclose(lin.Mbar, lin.Mbar.T, atol=1e-13)
    assert np.abs(lin.Cbar).max() < 1e-6  # frictionless: C is quadratic in x_dot
    plant = Plant(sm)
    rng = np.random.default_rng(16)
    direction = np.r_[rng.normal(size=3) * 1e-3, rng.normal(size=3) * 1e-3]
    dtau_dir = rng.normal(size=6)
    errors = []
    for eps in (1.0, 0.5, 0.25):
        dx, dtau = eps * direction, eps * dtau_dir
        x = perturb_pose(lin.x0, dx)
        a_true = plant.tip_acceleration(x, np.zeros(6), lin.tau0 + dtau)
        a_lin = np.linalg.solve(lin.Mbar, lin.Dbar @ dtau - lin.Gbar @ dx)
        errors.append(np.abs(a_true - a_lin).max())
    # the error of the linear model shrinks like eps^2 (first-order terms exact); a wrong
    # Gbar, Dbar or Mbar would leave an error shrinking like eps
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.5) & (ratios < 4.5)), ratios


def test_gbar_symmetric_part_matches_second_difference_of_potential(sm, dyn):
    """For the conservative statics under constant tau0, Gbar is the Hessian of the potential
    V(x) = V_gravity(q(x)) - tau0 . l(x), hence symmetric (checked by a second method)."""
    lin = dyn.linearize()
    data = sm.model.createData()

    def V(x):
        q = dyn.kin.inverse(x).q
        return pin.computePotentialEnergy(sm.model, data, q) - lin.tau0 @ dyn.kin.leg_lengths(x)

    h = 1e-4
    H = np.empty((6, 6))
    E = np.eye(6) * h
    for i in range(6):
        for j in range(6):
            H[i, j] = (V(perturb_pose(lin.x0, E[i] + E[j])) - V(perturb_pose(lin.x0, E[i] - E[j]))
                       - V(perturb_pose(lin.x0, -E[i] + E[j])) + V(perturb_pose(lin.x0, -E[i] - E[j]))) / (4 * h * h)
    # translational block: the Hessian of the potential in [p] coordinates
    assert np.allclose(lin.Gbar[:3, :3], H[:3, :3], rtol=1e-4, atol=1e-3)
    assert np.allclose(lin.Gbar[:3, :3], lin.Gbar[:3, :3].T, atol=1e-6)
