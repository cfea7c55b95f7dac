"""The plant: closure drift, energy conservation, stops with reasons (MuJoCo-Menagerie style:
the model ships with a test that simulates it)."""

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.errors import SimulationError
from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.plant import Plant, rest_state


@pytest.fixture(scope="module")
def plant(sm):
    return Plant(sm)


@pytest.fixture(scope="module")
def tau0(sm):
    return TaskSpaceDynamics(sm).holding_forces(np.r_[0, 0, 0.5, 0, 0, 0])


@pytest.mark.slow
def test_closure_drift_after_one_second_of_free_motion(plant, tau0):
    y0 = rest_state(plant.kin.x0)
    y0[6:9] = [0.01, 0.0, 0.0]  # 0.01 m/s
    run = plant.simulate(y0, 1.0, tau0)
    assert run.status == "ok", run.reason
    assert run.max_closure_residual <= 1e-9
    # the platform moves (the open-loop equilibrium under constant forces is unstable)
    assert np.abs(run.x[-1] - run.x[0]).max() > 1e-3


def test_energy_is_conserved_without_damping(sm, plant, tau0):
    y0 = rest_state(plant.kin.x0)
    y0[6:] = [0.01, 0.005, 0.02, 0.02, -0.01, 0.03]
    run = plant.simulate(y0, 0.25, tau0)
    data = sm.model.createData()

    def energy(x, xd):  # kinetic + gravity (Pinocchio) + potential of the constant leg forces
        m = plant.kin.motion(x, xd)
        return (pin.computeKineticEnergy(sm.model, data, m.q, m.v)
                + pin.computePotentialEnergy(sm.model, data, m.q) - tau0 @ plant.kin.leg_lengths(x))

    E = np.array([energy(x, xd) for x, xd in zip(run.x, run.xd)])
    kinetic = np.array([pin.computeKineticEnergy(sm.model, data, *(lambda m: (m.q, m.v))(plant.kin.motion(x, xd)))
                        for x, xd in zip(run.x, run.xd)])
    assert np.ptp(kinetic) > 0.5 * kinetic[0]  # energy is exchanged, not just kept
    assert np.abs(E - E[0]).max() <= 1e-6 * abs(E[0])
    assert np.abs(E - E[0]).max() <= 1e-6 * kinetic.max()  # also relative to the kinetic energy


def test_plant_outputs(plant, tau0):
    y = rest_state(plant.kin.x0)
    y[6:] = [0.01, 0.0, 0.02, 0.0, 0.01, 0.0]
    out = plant.outputs(y, tau0)
    assert np.allclose(out.l, plant.kin.leg_lengths(y[:6]))
    assert np.allclose(out.ld, plant.kin.jacobian(y[:6]) @ y[6:])
    assert out.closure_forces.shape == (18,) and out.closure_residual < 1e-12
    # at rest, the closure forces carry the platform's weight: their vertical parts sum to it
    # (forces on the legs in each leg's upper-frame axes; sum their world z components)
    rest = plant.outputs(rest_state(plant.kin.x0), tau0)
    data = plant.model.createData()
    q = plant.kin.inverse(plant.kin.x0).q
    pin.framesForwardKinematics(plant.model, data, q)
    fz = sum((data.oMf[leg.frame_leg].rotation @ rest.closure_forces[3 * k:3 * k + 3])[2]
             for k, leg in enumerate(plant.sm.legs))
    assert abs(abs(fz) - 20.0 * 9.81) < 1e-6


def test_leaving_the_stroke_stops_with_a_reason(plant, tau0):
    y0 = rest_state(plant.kin.x0)
    run = plant.simulate(y0, 2.0, tau0 + 200.0)  # every leg pushes out: the platform rises
    assert run.status == "out_of_reach"
    assert "stroke" in run.reason and "t = " in run.reason
    last = np.flatnonzero(np.isfinite(run.x[:, 2]))[-1]
    assert 0 < last < len(run.t) - 1  # samples until the stop are kept


def test_closure_drift_bound_stops_the_run(sm, tau0):
    strict = Plant(sm, drift_bound=0.0)  # nothing is exact enough: the first check stops it
    run = strict.simulate(rest_state(strict.kin.x0) + np.r_[np.zeros(6), 0.01, 0, 0, 0, 0, 0], 0.01, tau0)
    assert run.status == "closure_drift" and "closure residual" in run.reason


def test_bad_step_is_refused(sm):
    with pytest.raises(SimulationError, match="step"):
        Plant(sm, dt=0.0)
