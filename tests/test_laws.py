"""The three impedance laws in closed loop on the plant (issue: control laws and Section 4).

Independent references: the impedance model (Eq. 4) with the environment, integrated by
scipy; its steady state in closed form; a halved integrator step.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stewart_pin.columns import IMPEDANCE_ERROR
from stewart_pin.control.laws import Eq10LinearLaw, ImpedanceModel, diag6
from stewart_pin.control.sensing import LegMeasurement, PoseMeasurement, Sensors
from stewart_pin.control.varying_stiffness import Eq13VaryingStiffnessLaw, VaryingStiffnessGains
from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.parameters import table1_estimates
from stewart_pin.simulation.case import Case
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.simulation.environment import SpringDamper, UnilateralSurface
from stewart_pin.studies.reader import load_study, study_path

IMP = ImpedanceModel.make(50.0, 1000.0, 5000.0)
ENV = SpringDamper.make(1e5, 50.0)
UP = np.array([0, 0, -500.0, 0, 0, 0])  # the tip pushes up against an environment above
DOWN = -UP  # the tip presses down
GAINS_UP = VaryingStiffnessGains(diag6(100 / 500), diag6(1000 / 500), "filtered", 100.0)
EST = table1_estimates()


def case(name, law, Fd=UP, params=None, **kw):
    return Case(name, law, IMP, ENV, Fd, kw.pop("duration", 1.0),
                params_name="table1" if params is not None else "exact", params=params, **kw)


@pytest.fixture(scope="module")
def paper(sm):
    """The four cases of Section 4, pushing up, as studies/paper.toml gives them."""
    study = load_study(study_path("paper"))
    return {c.name: run_case(c, sm) for c in study.in_group("main")}


def impedance_model_z(Fd_z, t):
    """Eq. 4 with the environment along z, from rest: Mx z'' + (Bx+Be) z' + (Kx+Ke) z = -Fd_z."""
    sol = solve_ivp(lambda _, s: [s[1], (-Fd_z - 1050.0 * s[1] - 105000.0 * s[0]) / 50.0],
                    (0.0, t[-1]), [0.0, 0.0], rtol=1e-12, atol=1e-15, dense_output=True)
    dz, vz = sol.sol(t)
    return dz, -1e5 * dz - 50.0 * vz


@pytest.mark.parametrize("Fd", [UP, DOWN], ids=["push_up", "press_down"])
def test_eq9_exact_follows_the_impedance_model(sm, Fd):
    # continuous mode (the law at every integrator step) with a small step: the
    # sample-and-hold error is first order in the step (5.8 N at 1 ms, 0.58 N at 0.1 ms)
    r = run_case(case("ref", "eq9", Fd=Fd, duration=0.25, dt=1e-4, control_rate=None), sm)
    assert r.status == "ok", r.reason
    dz, Fe_z = impedance_model_z(Fd[2], r.data.t_s.values)
    assert np.abs(r.data.z_m.values - 0.5 - dz).max() <= 1e-4
    assert np.abs(r.data.Fe_z_N.values - Fe_z).max() <= 1.0
    assert np.abs(r.data[["x_m", "y_m", "rx_rad", "ry_rad", "rz_rad"]].values).max() < 1e-12


def test_the_steady_force_of_eq4_is_where_its_response_settles_and_its_steady_pose():
    """``ImpedanceModel.steady_force`` (``Ke (Kx + Ke)^-1 Fd`` per axis) against two other
    ways to the same rest: the force the z response of Eq. 4 settles at after 42 time
    constants (4 s of 1 / 10.5 s), and the spring's force ``-Ke (x - xe)`` at :meth:`steady_pose`."""
    imp = ImpedanceModel.make(50.0, 1000.0, [5000.0, 4000.0, 5000.0, 300.0, 200.0, 100.0])
    Ke = np.array([1e5, 2e5, 1e5, 3e3, 2e3, 1e3])
    Fd = np.array([10.0, -20.0, -500.0, 1.0, -2.0, 3.0])
    force = imp.steady_force(Ke, Fd)
    late = imp.response_z(Ke, 50.0, Fd, np.linspace(0.0, 4.0, 4001))["Fe_z_N"].iloc[-1]
    assert force[2] == pytest.approx(late, rel=1e-9)
    x0 = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    assert np.allclose(force, -Ke * (imp.steady_pose(x0, Fd, Ke, x0) - x0), rtol=1e-12)
    assert force[2] == pytest.approx(1e5 / (5000.0 + 1e5) * -500.0, rel=1e-15)  # by hand


@pytest.mark.parametrize("Fd", [UP, DOWN], ids=["push_up", "press_down"])
def test_eq9_exact_steady_state(sm, Fd):
    r = run_case(case("ref", "eq9", Fd=Fd), sm)
    end = r.data.iloc[-1]
    dz_expected = -Fd[2] / (5000.0 + 1e5)  # dx = -(Kx + Ke)^-1 Fd
    assert abs(abs(dz_expected) - 4.762e-3) < 5e-7
    assert end.z_m - 0.5 == pytest.approx(dz_expected, abs=1e-7)
    assert end.Fe_z_N == pytest.approx(1e5 * -dz_expected, abs=0.01)
    assert abs(abs(end.Fe_z_N) - 476.2) < 0.05
    assert np.linalg.norm(end[IMPEDANCE_ERROR]) < 1e-6


def test_eq10_exact_stays_close_to_eq9_exact(sm, paper):
    """Eq. 10 is exact to first order only. Stated bound, over the paper run: its contact
    force within 1.5 % of |Fd| (7.5 N; measured 5.7 N at the 7 mm peak deflection) and its
    tip within 0.1 mm of Eq. 9 exact; in steady state within 0.6 % (3 N; measured 2.65 N)."""
    ref = paper["reference"].data
    lin = run_case(case("eq10x", "eq10"), sm).data
    assert np.abs(lin.Fe_z_N - ref.Fe_z_N).max() <= 7.5
    assert np.abs(lin.z_m - ref.z_m).max() <= 1e-4
    assert abs(lin.Fe_z_N.iloc[-1] - ref.Fe_z_N.iloc[-1]) <= 3.0


def _tail_bound(t, signal, rate, window):
    """What is left at the end of a transient whose modes decay at ``rate`` (1/s, < 0) or
    faster: the largest ``|signal|`` over ``window`` (at least one period of the slowest
    oscillation, so its envelope at the window's end is below that), times
    ``exp(rate (t_end - window end))``."""
    inside = (t >= window[0]) & (t <= window[1])
    return np.abs(signal[inside]).max() * np.exp(rate * (t[-1] - window[1]))


def test_eq13_with_estimates_settles_while_eq9_and_eq10_do_not(sm, paper):
    """Eq. 13 against its equilibrium, found by the linearization (a second method): at it,
    Eq. 11's leg-space error is zero (the integral), which leaves the world-axis residual of
    Eq. 4 and the contact force off the reference's by second-order terms of Eq. 5 only
    (``dl - J dx ~ |dx|^2 / l``: at most ``Kx |dx|^2 / l_min`` of force). The 1 s run
    ends on the tail of its transient about that equilibrium, whose modes decay at least as
    fast as the loop's slowest pole (-7.0 1/s, oscillating at 18.7 rad/s): at most the
    largest deviation over one period from 0.5 s, times that decay from the period's end to
    1 s. Measured at 1 s: impedance error z 0.023 N, the equilibrium's -0.045 N, the tail
    0.068 N (bound 0.69 N); contact force 0.16 N from the equilibrium's (bound 1.8 N),
    equilibrium 0.035 N from the reference's (second-order bound 0.18 N)."""
    from stewart_pin.analysis.stability import ClosedLoop

    case = paper["eq13"].case
    loop = ClosedLoop(case, sm)
    lin = loop.linearize()
    x_eq = lin.equilibrium[:6]
    fe_eq = loop.env.wrench(x_eq, np.zeros(6))[2]
    dx = x_eq - loop.kin.x0
    kz = float(case.impedance.Kx[2])
    e_eq = kz * dx[2] - (fe_eq - case.Fd[2])  # Eq. 4 at rest, along z
    v = lin.verdict()
    dominant = max(v.poles, key=lambda p: p.real)
    assert v.stable and dominant.imag != 0.0
    window = (0.5, 0.5 + 2 * np.pi / abs(dominant.imag))
    d = paper["eq13"].data
    t, e_z, fz = d.t_s.to_numpy(), d.imp_err_z_N.to_numpy(), d.Fe_z_N.to_numpy()
    assert paper["eq13"].status == "ok"
    assert abs(e_z[-1] - e_eq) <= _tail_bound(t, e_z - e_eq, v.max_real_pole, window)
    assert abs(fz[-1] - fe_eq) <= _tail_bound(t, fz - fe_eq, v.max_real_pole, window)
    ref_final = paper["reference"].data.Fe_z_N.iloc[-1]
    second_order = kz * float(dx @ dx) / float(loop.kin.leg_lengths(loop.kin.x0).min())
    assert abs(e_eq) <= second_order and abs(fe_eq - ref_final) <= second_order
    assert np.abs(d.iloc[-1][[c for c in d.columns if c.startswith("imp_err") and c != "imp_err_z_N"]]).max() < 1e-6
    err = {name: np.linalg.norm(r.data.iloc[-1][[c for c in r.data.columns if c.startswith("imp_err")]])
           for name, r in paper.items()}
    # Eq. 9 and Eq. 10 with the estimates leave the uncompensated weight, amplified (~345 N)
    assert err["eq9"] >= 300.0 and err["eq10"] >= 300.0
    # the paper's account of Fig. 6: the stiffness goes large and negative
    assert paper["eq13"].data.Kx_z_N_per_m.min() < -5000.0


def test_press_down_needs_negative_gains(sm):
    """Pressing down, Eq. 12 with positive gains makes the error worse; negative ones
    compensate (docs/paper.md, Section 4)."""
    neg = VaryingStiffnessGains(diag6(-0.2), diag6(-2.0), "filtered", 100.0)
    pos = VaryingStiffnessGains(diag6(0.2), diag6(2.0), "filtered", 100.0)
    good = run_case(case("neg", "eq13", Fd=DOWN, params=EST, gains=neg), sm)
    bad = run_case(case("pos", "eq13", Fd=DOWN, params=EST, gains=pos), sm)
    final = lambda r: np.linalg.norm(r.data.iloc[-1][[c for c in r.data.columns if c.startswith("imp_err")]])  # noqa: E731
    assert good.status == "ok" and final(good) < 5.0
    assert bad.status != "ok" or final(bad) > 10 * final(good)


def test_halving_the_integrator_step_changes_little(sm, paper):
    for name, r in paper.items():
        c = r.case
        fine = run_case(Case(c.name, c.law, c.impedance, c.environment, c.Fd, c.duration,
                             c.params_name, c.params, dt=c.dt / 2, control_rate=c.control_rate,
                             gains=c.gains), sm).data
        coarse = r.data
        assert np.array_equal(fine.t_s.values, coarse.t_s.values)  # both sampled at 1 kHz
        assert np.abs(fine.Fe_z_N.values - coarse.Fe_z_N.values).max() <= 0.1, name


def test_linear_laws_cannot_read_the_pose(sm, monkeypatch):
    m = LegMeasurement(0.0, np.full(6, 0.65), np.zeros(6), np.zeros(6))
    with pytest.raises(AttributeError):
        m.x  # noqa: B018
    with pytest.raises((AttributeError, TypeError)):
        object.__setattr__(m, "x", np.zeros(6))  # slots: no pose can be attached
    dyn = TaskSpaceDynamics(sm)
    lin = dyn.linearize()
    l0 = dyn.kin.leg_lengths(dyn.kin.x0)
    for law in (Eq10LinearLaw(lin, IMP, UP, l0), Eq13VaryingStiffnessLaw(lin, IMP, UP, l0, GAINS_UP, 1e-3)):
        assert law.needs_pose is False
        assert np.all(np.isfinite(law.step(law.initial_state(), m)[1]))  # runs on leg signals alone
    # in closed loop, the linear laws are handed nothing but LegMeasurement
    seen = []
    original = Sensors.measure

    def spy(self, *args):
        out = original(self, *args)
        seen.append(type(out))
        return out

    monkeypatch.setattr(Sensors, "measure", spy)
    for law in ("eq10", "eq13"):
        seen.clear()
        run_case(case(law, law, params=EST, gains=GAINS_UP, duration=0.02), sm, kernel="python")
        assert seen and set(seen) == {LegMeasurement}
    seen.clear()
    run_case(case("eq9", "eq9", duration=0.02), sm, kernel="python")
    assert set(seen) == {PoseMeasurement}


def test_true_acceleration_option_and_noise_are_reproducible(sm):
    g = VaryingStiffnessGains(diag6(0.2), diag6(2.0), "true", 100.0)
    from stewart_pin.control.sensing import SensorNoise
    noise = SensorNoise(l=1e-6, ld=1e-5, Fe=0.5)
    a = run_case(case("t", "eq13", params=EST, gains=g, duration=0.3, noise=noise, seed=7), sm)
    b = run_case(case("t", "eq13", params=EST, gains=g, duration=0.3, noise=noise, seed=7), sm)
    c = run_case(case("t", "eq13", params=EST, gains=g, duration=0.3, noise=noise, seed=8), sm)
    assert a.status == "ok"
    assert a.data.equals(b.data)
    assert not a.data.equals(c.data)


def test_unilateral_surface_acts_only_in_contact():
    above = UnilateralSurface.make(1e5, 50.0, side="above")
    x0 = np.r_[0, 0, 0.5, 0, 0, 0]
    assert above.wrench(x0 + [0, 0, 0.001, 0, 0, 0], np.zeros(6))[2] == pytest.approx(-100.0)
    assert above.wrench(x0 - [0, 0, 0.001, 0, 0, 0], np.zeros(6))[2] == 0.0
    below = UnilateralSurface.make(1e5, 50.0, side="below")
    assert below.wrench(x0 - [0, 0, 0.001, 0, 0, 0], np.zeros(6))[2] == pytest.approx(100.0)
    assert np.count_nonzero(below.wrench(x0 - [0.1, 0.1, 0.001, 0.1, 0.1, 0.1], np.zeros(6))) == 1


def test_a_diverging_run_ends_with_a_status_not_an_exception(sm):
    wild = VaryingStiffnessGains(diag6(2.0), diag6(10.0), "filtered", 100.0)  # far too large
    r = run_case(case("wild", "eq13", params=EST, gains=wild), sm)
    assert r.status in ("out_of_reach", "diverged", "singular", "controller_failed")
    assert r.reason.startswith("t = ")
    assert len(r.data) > 1 and np.all(np.isfinite(r.data.values))  # rows until then kept
