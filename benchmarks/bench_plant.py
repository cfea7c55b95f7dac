"""Benchmark of the plant (issue: the closed-chain Stewart platform).

Prints, measured in the same run so that machine noise affects both sides alike:
1. one constrained-dynamics evaluation through the project (``Plant.tip_acceleration``:
   inverse kinematics of every joint, generalized forces, ``pin.constraintDynamics``, tip
   acceleration) against a bare ``pin.constraintDynamics`` call on the same state, and
   their ratio (goal: <= 1.5);
2. the wall time of one simulated second of the plant at the default step (RK4, 1 ms),
   with the closure drift it ends with (goal: <= 60 ms, drift <= 1e-9 m).

Run: ``python benchmarks/bench_plant.py``.
"""

import time

import numpy as np
import pinocchio as pin

from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.loading import load_model
from stewart_pin.model.plant import Plant, rest_state


def best_of(fn, repeat=7, number=2000):
    """Best mean time (s) of ``number`` calls over ``repeat`` rounds."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def main():
    sm = load_model()
    plant = Plant(sm)
    tau0 = TaskSpaceDynamics(sm).holding_forces(plant.kin.x0)
    x = plant.kin.x0 + np.r_[0.01, -0.005, 0.003, 0.02, 0.01, -0.03]
    xd = np.r_[0.01, 0.02, -0.01, 0.05, 0.0, 0.02]
    wrench = np.r_[0.0, 0.0, -500.0, 0.0, 0.0, 0.0]
    m = plant.kin.motion(x, xd)
    gen = plant.generalized_forces(m.platform_rotation, tau0, wrench)
    model, data = sm.model, sm.model.createData()
    cds = [c.createData() for c in sm.constraints]
    pin.initConstraintDynamics(model, data, sm.constraints, cds)
    prox = pin.ProximalSettings(1e-12, 0.0, 1)

    t_bare = best_of(lambda: pin.constraintDynamics(model, data, m.q, m.v, gen, sm.constraints, cds, prox))
    t_proj = best_of(lambda: plant.tip_acceleration(x, xd, tau0, wrench))
    print(f"constrained dynamics, bare pin.constraintDynamics : {t_bare * 1e6:8.1f} us")
    print(f"constrained dynamics, through Plant.tip_acceleration: {t_proj * 1e6:8.1f} us")
    print(f"ratio project / bare                                : {t_proj / t_bare:8.2f}  (goal <= 1.5)")

    y0 = rest_state(plant.kin.x0)
    y0[6] = 0.01
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        run = plant.simulate(y0, 1.0, tau0)
        walls.append(time.perf_counter() - t0)
    steps = len(run.t) - 1
    print(f"one simulated second, dt = {plant.dt * 1e3:.1f} ms RK4 ({steps} steps, "
          f"{4 * steps} evaluations): {min(walls) * 1e3:8.1f} ms  (goal <= 60 ms)")
    print(f"  per step {min(walls) / steps * 1e6:.1f} us = {min(walls) / steps / t_bare:.1f} x one bare "
          f"constraintDynamics; closure drift after 1 s: {run.max_closure_residual:.2e} m "
          f"(bound 1e-9), status {run.status}")
    print(f"  floor set by Pinocchio alone (4 bare calls per step): {4 * steps * t_bare * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
