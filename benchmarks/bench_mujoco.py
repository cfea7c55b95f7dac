"""Side by side with MuJoCo: the same platform, its accuracy and its cost, in one run.

MuJoCo is an optional dependency of this benchmark only (``pip install ".[bench]"``). The
MJCF is written from the project's loaded model (``benchmarks/mjcf.py``: the same bodies,
masses, inertias and joint axes, the six spherical joints as ``connect`` equalities, a motor
on each leg). Prints:

1. the model check: total mass on both sides, and MuJoCo's joint accelerations at the
   nominal pose at rest under the project's holding forces (zero for the same statics);
2. accuracy: the tip's position error over 0.5 s after a +5 N step on leg 1 from rest at
   the nominal pose (open loop), against the project's Python plant (RK4, 1 ms; its own
   error is printed too: the same run at a 4x finer step), and the largest closure gap,
   for each MuJoCo setting;
3. cost, in alternating rounds (best of ``--rounds``): milliseconds per simulated second
   of MuJoCo stepping the open-loop platform (``mujoco.rollout``, 1000 steps of 1 ms, in C)
   at each setting, and of the project's whole Eq. 13 case of ``studies/paper.toml`` (the
   law built, the closed loop simulated, the result table made) on each kernel; the ratios
   of MuJoCo's time to each kernel's (above 1: the project is faster).

Compare figures only within one run: the machine's load moves them (the load averages are
printed first and last).

Run: ``python benchmarks/bench_mujoco.py [--rounds N]``.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # numpy's idle threads would take the other core

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from mjcf import mjcf_text, qpos_from_pinocchio  # noqa: E402

import stewart_pin as sp  # noqa: E402
from stewart_pin.model.kinematics import Kinematics  # noqa: E402
from stewart_pin.model.plant import Plant, rest_state  # noqa: E402

try:
    import mujoco
    from mujoco import rollout
except ImportError:  # pragma: no cover - the optional extra
    raise SystemExit("bench_mujoco.py needs MuJoCo: pip install '.[bench]'") from None

SETTINGS = {
    "Euler, MuJoCo defaults": dict(integrator="Euler"),
    "RK4, MuJoCo defaults": dict(integrator="RK4"),
    "RK4, solref .002 1, solimp .99 .999 .001": dict(integrator="RK4", solref=(0.002, 1),
                                                     solimp=(0.99, 0.999, 0.001)),
    "RK4, refsafe off, solref .001 1, solimp .9999 .9999 .001": dict(
        integrator="RK4", solref=(0.001, 1), solimp=(0.9999, 0.9999, 0.001), refsafe=False),
}
"""The MuJoCo settings compared (1 ms step each)."""
MICROMETRE = "RK4, solref .002 1, solimp .99 .999 .001"
"""The setting whose accuracy is about a micrometre: the one the goal's ratio is taken against."""
STEP_N, STEP_T = 5.0, 0.5


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def mujoco_model(sm, **setting):
    return mujoco.MjModel.from_xml_string(mjcf_text(sm, **setting))


def tip_path_mujoco(sm, mm, q0, tau, n) -> tuple[np.ndarray, float]:
    """Tip positions over ``n`` steps under constant ``tau``, and the largest closure gap."""
    d = mujoco.MjData(mm)
    d.qpos[:] = qpos_from_pinocchio(sm, mm, q0)
    d.ctrl[:] = tau
    mujoco.mj_forward(mm, d)
    path, gap = [d.site("tip").xpos.copy()], 0.0
    pairs = [(d.site(f"c{k}_0"), d.site(f"c{k}_1")) for k in range(len(sm.constraints))]
    for _ in range(n):
        mujoco.mj_step(mm, d)
        path.append(d.site("tip").xpos.copy())
        gap = max(gap, max(float(np.linalg.norm(a.xpos - b.xpos)) for a, b in pairs))
    return np.array(path), gap


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="alternating timing rounds (default 5)")
    args = parser.parse_args()
    print(f"load averages {load()}; mujoco {mujoco.__version__}, pin {__import__('pinocchio').__version__}")
    sm = sp.load_model()
    kin = Kinematics(sm)
    x0 = kin.x0
    q0 = kin.inverse(x0).q
    hold = sp.TaskSpaceDynamics(sm).holding_forces(x0)

    # 1. the model: the leg forces that hold it at rest, from MuJoCo's own statics
    mm = mujoco_model(sm)
    d = mujoco.MjData(mm)
    d.qpos[:] = qpos_from_pinocchio(sm, mm, q0)
    mujoco.mj_forward(mm, d)
    moment = np.zeros((mm.nu, mm.nv))
    mujoco.mju_sparse2dense(moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
    jac = d.efc_J.reshape(d.nefc, mm.nv)
    # S tau + Jc^T lambda = bias (gravity at rest): the six leg forces and the closure forces
    solution = np.linalg.lstsq(np.hstack([moment.T, jac.T]), d.qfrc_bias, rcond=None)[0]
    print(f"\n1. model: mass {sm.total_mass():.6f} kg (Pinocchio), {mm.body_mass.sum():.6f} kg (MuJoCo); "
          f"holding forces at the nominal pose {hold[0]:.6f} N on leg 1 (project), MuJoCo's statics "
          f"differ by {np.abs(solution[:mm.nu] - hold).max():.1e} N at most")

    # 2. accuracy against the project's Python plant
    tau = hold.copy()
    tau[0] += STEP_N
    n = int(round(STEP_T / 1e-3))
    reference = Plant(sm).simulate(rest_state(x0), STEP_T, tau)
    finer = Plant(sm, dt=0.25e-3).simulate(rest_state(x0), STEP_T, tau)
    ref_path = reference.x[:, :3]
    own = float(np.abs(finer.x[::4, :3] - ref_path).max())
    print(f"\n2. accuracy: tip position error over {STEP_T} s after +{STEP_N:g} N on leg 1, against the "
          f"project's Python plant (RK4, 1 ms; against itself at 0.25 ms: {own:.1e} m)")
    print(f"   {'MuJoCo setting (1 ms step)':58s} {'tip error':>10s} {'closure gap':>12s}")
    for name, setting in SETTINGS.items():
        path, gap = tip_path_mujoco(sm, mujoco_model(sm, **setting), q0, tau, n)
        err = float(np.linalg.norm(path - ref_path, axis=1).max())
        print(f"   {name:58s} {err:10.1e} {gap:12.1e} m")

    # 3. cost, alternating rounds
    steps = 1000
    contenders = {}
    for name, setting in SETTINGS.items():
        model = mujoco_model(sm, **setting)
        data = mujoco.MjData(model)
        data.qpos[:] = qpos_from_pinocchio(sm, model, q0)
        mujoco.mj_forward(model, data)
        state0 = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
        mujoco.mj_getState(model, data, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        ctrl = np.tile(hold, (1, steps, 1))
        out = np.empty((1, steps, state0.size))
        contenders[f"MuJoCo {name}"] = (lambda model=model, data=data, state0=state0, ctrl=ctrl, out=out:
                                        rollout.rollout(model, data, state0[None], ctrl, state=out))
    study = sp.load_study(sp.study_path("paper"))
    eq13 = dataclasses.replace(study.case("eq13"), duration=1.0)
    for kernel in ("taskspace", "pinocchio", "python"):
        case = dataclasses.replace(eq13, kernel=kernel)
        contenders[f"project Eq. 13 case, {kernel} kernel"] = lambda case=case: sp.run_case(case, sm)
    for fn in contenders.values():  # warm: imports, first-call allocations
        fn()
    times = {k: [] for k in contenders}
    for _ in range(args.rounds):
        for k, fn in contenders.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    best = {k: 1e3 * min(v) for k, v in times.items()}  # ms per simulated second (1 s each)
    print(f"\n3. cost, ms per simulated second, best of {args.rounds} alternating rounds (1 ms steps):")
    for k, v in best.items():
        print(f"   {k:74s} {v:8.1f}")
    target = best[f"MuJoCo {MICROMETRE}"]
    print(f"\n   MuJoCo at micrometre accuracy ({MICROMETRE}) over each kernel's whole Eq. 13 case:")
    for kernel in ("taskspace", "pinocchio", "python"):
        mine = best[f"project Eq. 13 case, {kernel} kernel"]
        print(f"   {kernel:10s} {target:7.1f} / {mine:7.1f} ms = {target / mine:5.2f}x")
    print(f"\nload averages {load()}")


if __name__ == "__main__":
    main()
