"""The plane (:class:`~stewart_pin.simulation.environment.Plane`): the unilateral surface is
one, its impact transient against an independent integration (scipy's ``solve_ivp`` of the
one-axis equation), its stiction and sliding against Coulomb's law, its study keys' one-line
errors, and what the controller believes."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stewart_pin.errors import StudyError
from stewart_pin.simulation.case import Case, build_controller
from stewart_pin.simulation.environment import (
    Plane,
    SpringDamper,
    UnilateralSurface,
    advance_environment,
    believed_environment,
    environment_wrench,
    initial_environment_state,
)
from stewart_pin.studies.reader import load_study

TILT = math.radians(20.0)
NORMAL = (math.sin(TILT), 0.0, -math.cos(TILT))


@pytest.mark.parametrize("side, normal", [("above", (0, 0, -1)), ("below", (0, 0, 1))])
def test_unilateral_is_a_plane(side, normal):
    """The same wrench at random states, in and out of contact, approaching and leaving."""
    rng = np.random.default_rng(4)
    surface = UnilateralSurface.make(Ke=3e4, Be=70.0, xe=(0.1, 0.2, 0.5, 0, 0, 0), side=side)
    plane = Plane.make(normal, (0.3, -0.1, 0.5), Ke=3e4, Be=70.0)
    contacts = 0
    for _ in range(500):
        x = np.r_[rng.normal(0, 0.01, 2), 0.5 + rng.normal(0, 0.002), rng.normal(0, 0.1, 3)]
        xd = rng.normal(0, 0.2, 6)
        want = surface.wrench(x, xd)
        np.testing.assert_array_equal(plane.wrench(x, xd, plane.initial_state()), want)
        contacts += want[2] != 0.0
    assert 100 < contacts < 400  # both regimes were drawn
    np.testing.assert_array_equal(plane.linearize(np.zeros(6), np.zeros(6))[0],
                                  surface.linearize(np.zeros(6), np.zeros(6))[0])


def _rk4_point_mass(env, mass, force, p0, v0, dt, steps):
    """A point mass under a ``force`` (3, or a function of time) and the environment, RK4,
    the environment's state advanced once per step (as the closed loops do); its positions
    per step."""
    y = np.r_[p0, v0].astype(float)
    s = initial_environment_state(env)
    force_at = force if callable(force) else (lambda t: force)

    def f(t, y):
        x, xd = np.r_[y[:3], np.zeros(3)], np.r_[y[3:], np.zeros(3)]
        return np.r_[y[3:], (force_at(t) + environment_wrench(env, x, xd, s)[:3]) / mass]

    out = [y[:3].copy()]
    for k in range(steps):
        t = k * dt
        k1 = f(t, y)
        k2 = f(t + 0.5 * dt, y + 0.5 * dt * k1)
        k3 = f(t + 0.5 * dt, y + 0.5 * dt * k2)
        k4 = f(t + dt, y + dt * k3)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        s = advance_environment(env, s, np.r_[y[:3], np.zeros(3)], np.r_[y[3:], np.zeros(3)])
        out.append(y[:3].copy())
    return np.array(out)


@pytest.mark.slow
def test_impact_transient_against_solve_ivp():
    """A 5 kg mass 2 mm from a tilted plane, thrown at it at 0.3 m/s and pushed by 100 N
    along -normal: its distance to the plane against the one-axis equation
    ``m s'' = max(0, -Ke s - Be s') - F`` integrated by solve_ivp (rtol 1e-11): the impact,
    the bounce and the settling on ``s = -F / Ke``."""
    Ke, Be, m, F, gap, v0 = 2e5, 400.0, 5.0, 100.0, 0.002, 0.3
    n = np.array(NORMAL)
    point = np.array([0.01, -0.02, 0.5])
    plane = Plane.make(n, point, Ke=Ke, Be=Be, friction=0.3)
    dt, steps = 5e-5, 6000
    p = _rk4_point_mass(plane, m, -F * n, point + gap * n, -v0 * n, dt, steps)
    s_rk4 = (p - point) @ n
    tangential = p - point - np.outer(s_rk4, n)
    assert np.abs(tangential).max() < 1e-12  # a normal motion raises no friction

    def rhs(t, y):
        return [y[1], (max(0.0, -Ke * y[0] - Be * y[1]) - F) / m]

    t = dt * np.arange(steps + 1)
    ref = solve_ivp(rhs, (0, t[-1]), [gap, -v0], t_eval=t, rtol=1e-11, atol=1e-14, max_step=1e-4)
    assert ref.success
    assert s_rk4.min() < -0.5 * F / Ke and (s_rk4 > 0).sum() > 10  # it hit, then flew free
    np.testing.assert_allclose(s_rk4, ref.y[0], rtol=0, atol=1e-7)  # RK4 at the kinks of max()
    assert abs(s_rk4[-1] + F / Ke) < 1e-7


@pytest.mark.slow
@pytest.mark.parametrize("ratio", [0.5, 0.9])
def test_stiction_holds_below_the_cone(ratio):
    """Pressed with 200 N and pulled sideways by a load ramped in 0.2 s to ``ratio`` mu Fn:
    it deflects the stick spring by ``ratio mu Fn / Kt`` and no more (no creep over the
    last 0.2 s of 0.6 s)."""
    mu, Fn, m = 0.4, 200.0, 5.0
    n = np.array(NORMAL)
    t_dir = np.array([math.cos(TILT), 0.0, math.sin(TILT)])  # in the plane
    plane = Plane.make(n, np.zeros(3), Ke=1e5, Be=400.0, friction=mu, Kt=5e4, Bt=400.0)
    p0 = -Fn / 1e5 * n  # at rest on its normal equilibrium
    load = lambda t: -Fn * n + ratio * mu * Fn * min(1.0, t / 0.2) * t_dir  # noqa: E731
    p = _rk4_point_mass(plane, m, load, p0, np.zeros(3), 1e-4, 6000)
    slip = (p - p0) @ t_dir
    # the anchor is set at the end of the first step in contact (frictionless before)
    np.testing.assert_allclose(slip[-1] - slip[1], ratio * mu * Fn / 5e4, rtol=1e-6)
    assert abs(slip[-1] - slip[5000]) < 1e-9  # the ramp's ringing gone, no drift


@pytest.mark.slow
def test_sliding_beyond_the_cone():
    """Pulled by 1.5 mu Fn the mass slides with Coulomb's law: ``a = (F_t - mu Fn) / m``."""
    mu, Fn, m, dt = 0.4, 200.0, 5.0, 1e-4
    n = np.array(NORMAL)
    t_dir = np.array([math.cos(TILT), 0.0, math.sin(TILT)])
    plane = Plane.make(n, np.zeros(3), Ke=1e5, Be=400.0, friction=mu, Kt=5e4, Bt=400.0)
    p0 = -Fn / 1e5 * n
    p = _rk4_point_mass(plane, m, -Fn * n + 1.5 * mu * Fn * t_dir, p0, np.zeros(3), dt, 5000)
    slip = (p - p0) @ t_dir
    a = 0.5 * mu * Fn / m
    # once sliding, its speed grows at a: the second difference of the slip over 0.1 s
    v1 = (slip[3001] - slip[2999]) / (2 * dt)
    v2 = (slip[4001] - slip[3999]) / (2 * dt)
    np.testing.assert_allclose((v2 - v1) / 0.1, a, rtol=1e-4)


def test_anchor_is_released_out_of_contact():
    plane = Plane.make((0, 0, -1), (0, 0, 0.5), friction=0.5)
    s = plane.advance(plane.initial_state(), np.r_[0.1, 0, 0.5001, 0, 0, 0], np.zeros(6))
    np.testing.assert_array_equal(s, [1.0, 0.1, 0.0, 0.5001])  # set at the tip on contact
    s = plane.advance(s, np.r_[0.1, 0, 0.4999, 0, 0, 0], np.zeros(6))
    np.testing.assert_array_equal(s, np.zeros(4))


PLANE_STUDY = """
[study]
name = "plane"
[task]
Fd = [0, 0, -100, 0, 0, 0]
[[case]]
name = "reference"
law = "eq9"
params = "exact"
[environment]
kind = "plane"
KEYS
"""


@pytest.mark.parametrize("keys, pattern", [
    ("normal = [0, 0, 0]", r"\[environment\] normal must not be zero"),
    ("friction = -0.1", r"\[environment\] friction must be a non-negative number"),
    ("normal = [0, 1]", r"\[environment\] normal must be 3 numbers"),
    ("Ke = [1e5, 1e5, 1e5, 1e5, 1e5, 1e5]", r"\[environment\] Ke must be a positive number"),
    ("location = [0, 0, 0.5, 0, 0, 0]", r"\[environment\]: unknown key 'location'"),
    ("Ke = 1e9", r"\[study\] dt = 0.001 s is too coarse for the plane's stiffness"),
    ("side = 'above'", r"\[environment\]: unknown key 'side'"),
    ("[environment.believed]\nKe = -1", r"\[environment.believed\] Ke must be a positive number"),
])
def test_bad_plane_keys(tmp_path, keys, pattern):
    path = tmp_path / "x.toml"
    path.write_text(PLANE_STUDY.replace("KEYS", keys))
    with pytest.raises(StudyError, match=pattern) as info:
        load_study(path)
    assert "\n" not in str(info.value)


def test_plane_study_keys(tmp_path):
    """The keys read as given (the normal made unit), believed values recorded."""
    path = tmp_path / "x.toml"
    path.write_text(PLANE_STUDY.replace("KEYS", "normal = [0, 0, -2]\nfriction = 0.3\n"
                                                "[environment.believed]\nKe = 5e4"))
    study = load_study(path)
    env = study.cases[0].environment
    assert isinstance(env, Plane) and env.friction == 0.3 and env.Ke == 1e5
    np.testing.assert_array_equal(env.normal, [0, 0, -1])
    assert believed_environment(env).Ke == 5e4 and believed_environment(env).Kt == env.Kt
    assert study.resolved["environment"]["believed"] == {"Ke": 5e4}


def test_believed_environment_feeds_the_design_rule(sm):
    """The integral laws' gain rule reads the believed Ke, the plant the true one; without
    ``believed`` the design reads the true values (existing studies unchanged)."""
    true = SpringDamper.make(Ke=1e6, Be=2000.0)  # its rule's rate (Bx + Be) / 2 Mx differs
    believed = dataclasses.replace(true, believed={"Ke": np.full(6, 1e5), "Be": np.full(6, 50.0)})
    assert believed_environment(true) is true
    np.testing.assert_array_equal(believed_environment(believed).Ke, np.full(6, 1e5))
    np.testing.assert_allclose(believed.wrench(np.r_[0, 0, 0.501, 0, 0, 0], np.zeros(6))[2], -1e3)  # true Ke
    base = Case.make("eq10_integral", [0, 0, -500, 0, 0, 0], environment=SpringDamper.make(Ke=1e5))
    want = build_controller(base, sm).compiled_constants().values
    got = build_controller(dataclasses.replace(base, environment=believed), sm).compiled_constants().values
    other = build_controller(dataclasses.replace(base, environment=true), sm).compiled_constants().values
    for key in want:
        np.testing.assert_array_equal(np.asarray(got[key]), np.asarray(want[key]))
    assert any(not np.array_equal(np.asarray(other[k]), np.asarray(want[k])) for k in want)


def _approach_case(gap, duration=0.12, **options):
    """Eq. 9 with the exact model approaching a tilted plane with friction ``gap`` m ahead,
    pressing 300 N with a tangential pull beyond the cone."""
    n = np.array(NORMAL)
    plane = Plane.make(n, np.array([0, 0, 0.5]) - gap * n, Ke=2e5, Be=50.0, friction=0.2)
    Fd = np.r_[300.0 * n + 80.0 * np.array([math.cos(TILT), 0.0, math.sin(TILT)]), np.zeros(3)]
    return Case.make("eq9", Fd, duration, environment=plane, **options)


@pytest.mark.slow
@pytest.mark.parametrize("kernel", ["pinocchio", "taskspace"])
def test_compiled_plane_agrees_with_python(sm, kernel):
    """Impact, sticking and sliding on a tilted plane: the compiled loop's time series is the
    Python loop's (the oracle) to 1e-9 of each column group's range; and from a given
    friction anchor (``env_state0``, a resumed run) as well."""
    from stewart_pin.simulation.dispatch import run_case

    anchor = np.r_[1.0, 0.0005, 0.0, 0.5]  # stuck 0.5 mm along x of the start
    for case, state in ((_approach_case(0.001), None), (_approach_case(0.0), anchor)):
        a = run_case(case, sm, kernel="python", env_state0=state)
        b = run_case(case, sm, kernel=kernel, env_state0=state)
        assert a.status == b.status == "ok" and len(a.data) == len(b.data)
        fe = a.data[["Fe_x_N", "Fe_y_N", "Fe_z_N"]].to_numpy()
        assert (fe @ np.array(NORMAL) > 0).any()  # it touched
        for cols in (["x_m", "y_m", "z_m"], ["Fe_x_N", "Fe_y_N", "Fe_z_N"]):
            x, y = a.data[cols].to_numpy(), b.data[cols].to_numpy()
            assert np.abs(x - y).max() <= 1e-9 * max(np.ptp(x), 1e-12), cols


def test_contact_metrics_of_a_known_path():
    """A path made by hand: the tip slides along x at 0.1 m/s on a tilted plane, pressed in
    over 0.2-0.4 s and 0.6-1.0 s (1 kHz): first contact at 0.2 s, one loss, 0.6 s in
    contact, a tangential travel of 0.1 m/s times the intervals in contact at both ends
    (0.199 s + 0.4 s), the peak and final normal force those of the path's deepest and
    last samples; every cell empty for the six-axis spring."""
    import pandas as pd

    from stewart_pin.analysis.metrics import contact_metrics
    from stewart_pin.columns import COLUMNS
    from stewart_pin.simulation.case import CaseResult

    n = np.array(NORMAL)
    tangent = np.array([math.cos(TILT), 0.0, math.sin(TILT)])
    plane = Plane.make(n, np.zeros(3), Ke=1e5, Be=0.0)
    t = np.round(np.arange(1001) * 1e-3, 12)
    depth = np.where(((t >= 0.2) & (t < 0.4)) | (t >= 0.6), 1e-3 * (1.0 + t), -1e-3)
    p = np.outer(0.1 * t, tangent) - np.outer(depth, n)
    data = pd.DataFrame(np.zeros((len(t), len(COLUMNS))), columns=COLUMNS)
    data["t_s"] = t
    data[["x_m", "y_m", "z_m"]] = p
    data[["Fe_x_N", "Fe_y_N", "Fe_z_N"]] = [plane.wrench(np.r_[q, 0, 0, 0], np.zeros(6))[:3] for q in p]
    case = Case.make("eq9", [0, 0, -100, 0, 0, 0], environment=plane)
    row = contact_metrics(CaseResult(case, data))
    assert row["first_contact_s"] == 0.2 and row["contact_losses"] == 1
    np.testing.assert_allclose(row["time_in_contact_s"], 0.6, rtol=1e-9)
    np.testing.assert_allclose(row["slip_m"], 0.1 * (0.199 + 0.4), rtol=1e-9)
    np.testing.assert_allclose(row["peak_contact_force_N"], 1e5 * 2e-3, rtol=1e-9)
    np.testing.assert_allclose(row["final_normal_force_N"], 1e5 * 2e-3, rtol=1e-9)
    assert row["final_tangential_force_N"] < 1e-9
    stopped = contact_metrics(CaseResult(case, data, status="out_of_reach", reason="stopped"))
    assert stopped["first_contact_s"] == 0.2 and stopped["status"] == "out_of_reach"
    assert all(np.isnan(stopped[k]) for k in ("contact_losses", "peak_contact_force_N", "final_normal_force_N",
                                              "final_tangential_force_N", "slip_m", "time_in_contact_s"))
    spring = contact_metrics(CaseResult(dataclasses.replace(case, environment=SpringDamper.make()), data))
    assert all(np.isnan(spring[k]) for k in ("first_contact_s", "contact_losses", "slip_m"))


def test_random_contact_tasks_draw_planes_within_their_ranges():
    """The shipped random contact tasks: each drawn normal a unit vector within 30 deg of -z,
    each point within its box, each Ke within 5e3..1e7; the believed Ke stays the file's."""
    from stewart_pin.montecarlo.parsing import load_montecarlo, trial_cases
    from stewart_pin.montecarlo.tasks import sample_tasks
    from stewart_pin.studies.reader import study_path

    mc = load_montecarlo(study_path("contact/random_tasks"))
    angles = []
    for trial in range(200):
        v = sample_tasks(mc.varies, mc.seed, trial)
        n = np.array(v["environment.normal"])
        assert abs(np.linalg.norm(n) - 1.0) < 1e-12
        angles.append(math.degrees(math.acos(-n[2])))
        assert np.all(np.array(v["environment.point"]) >= [-0.005, -0.005, 0.5])
        assert np.all(np.array(v["environment.point"]) <= [0.005, 0.005, 0.51])
        assert 5e3 <= v["environment.Ke"] <= 1e7
        assert 50.0 <= v["sensing.force_cutoff_hz"] <= 500.0 and v["sensing.delay_samples"] in (0, 1, 2)
    assert max(angles) <= 30.0 and max(angles) > 25.0
    env = trial_cases(mc, v)["eq9_integral"].environment
    assert env.Ke == v["environment.Ke"] and believed_environment(env).Ke == 1e5
    np.testing.assert_allclose(trial_cases(mc, v)["eq9_integral"].Fd[:3], v["task.press"] * env.normal)
