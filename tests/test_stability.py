"""Stability of the linearized closed loop, held against independent results and simulation."""

import dataclasses

import control as ct
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from scipy.signal import find_peaks

from stewart_pin.analysis.stability import ClosedLoop, GainSweep, linear_verdict, stability_tables
from stewart_pin.columns import POSE
from stewart_pin.control.varying_stiffness import VaryingStiffnessGains
from stewart_pin.model.dynamics import perturb_pose
from stewart_pin.model.parameters import ACTUAL
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, study_path

AXES = ["x", "y", "z", "rx", "ry", "rz"]


@pytest.fixture(scope="module")
def paper():
    return load_study(study_path("paper"))


def gains(gp_times_fd, gi_times_fd):
    return VaryingStiffnessGains(np.full(6, gp_times_fd / 500), np.full(6, gi_times_fd / 500),
                                 "filtered", 100.0)


def test_eq9_exact_poles_are_those_of_the_impedance_model(sm, paper):
    loop = ClosedLoop(paper.case("reference"), sm).linearize()
    poles = np.sort_complex(ct.poles(loop.continuous))
    # det(Mx s^2 + (Bx + Be) s + (Kx + Ke)) = 0, per axis 50 s^2 + 1050 s + 105000
    per_axis = np.roots([50.0, 1000.0 + 50.0, 5000.0 + 1e5])
    assert np.allclose(per_axis, np.roots([1.0, 21.0, 2100.0]))
    assert len(poles) == 12
    for root in per_axis:  # each root six times (one per axis); repeated roots scatter ~1e-8
        near = np.abs(poles - root) <= 1e-6 * abs(root)
        assert near.sum() == 6, (root, poles)
    assert isinstance(loop.continuous, ct.StateSpace)



@pytest.mark.parametrize("name", ["eq9", "eq13"])
def test_the_loop_as_simulated_alone_is_the_same_discrete_loop(sm, paper, name):
    """``linearize(continuous=False)`` (the linear verdicts beside a run) builds the sampled
    loop alone: the same matrices and verdict, no continuous loop."""
    loop = ClosedLoop(paper.case(name), sm)
    X = loop.equilibrium_within_reach()
    both, alone = loop.linearize(X), loop.linearize(X, continuous=False)
    assert alone.continuous is None and both.continuous is not None
    for m in "ABCD":
        assert np.array_equal(getattr(both.discrete, m), getattr(alone.discrete, m)), m
    v, w = alone.verdict(), both.verdict()
    assert (v.model, v.stable, v.max_real_pole) == ("discrete", w.stable, w.max_real_pole)
    assert np.array_equal(v.poles, w.poles)
    with pytest.raises(ValueError, match="continuous=False"):
        alone.verdicts()

def _fd_jacobian(loop, X, h=1e-7):
    cols = []
    for k in range(len(X)):
        e = np.zeros(len(X))
        e[k] = h * max(1.0, abs(X[k]))
        cols.append((loop.rhs(0.0, X + e) - loop.rhs(0.0, X - e)) / (2 * e[k]))
    return np.column_stack(cols)


@pytest.mark.parametrize("name", ["reference", "eq9", "eq10", "eq13"])
def test_linearization_agrees_with_finite_differences_of_the_closed_loop(sm, paper, name):
    loop = ClosedLoop(paper.case(name), sm)
    X = loop.equilibrium()
    assert np.abs(loop.rhs(0.0, X)).max() < 1e-6  # it is an equilibrium
    lin = loop.linearize(X)
    names = list(loop.io_system().state_labels)
    keep = [names.index(label.split("_", 1)[1]) for label in lin.continuous.state_labels]
    A_fd = _fd_jacobian(loop, X)[np.ix_(keep, keep)]
    assert np.abs(A_fd - lin.continuous.A).max() <= 1e-7 * np.abs(A_fd).max()
    if name == "eq13":  # about its equilibrium: the integral holds a large negative stiffness
        _, _, e = loop.control(X)
        assert np.abs(e).max() < 1e-6


def test_gain_sweep_matches_the_interconnected_loop(sm, paper):
    case = paper.case("eq13")
    sweep = GainSweep(ClosedLoop(case, sm))
    for gp, gi in ((50.0, 500.0), (200.0, 1500.0)):
        direct = ClosedLoop(dataclasses.replace(case, gains=gains(gp, gi)), sm).linearize().verdicts()
        fast = sweep.verdicts(gp / 500, gi / 500)
        for a, b in zip(direct, fast):
            T = 1.0 if a.model == "continuous" else 1e-3
            # compare in the z-plane for the sampled loop (log of z ~ 1e-16 is noise), each
            # pole with its match (a sort may put a conjugate pair whose real parts differ
            # by rounding in either order)
            za, zb = (np.exp(v.poles * T) if a.model == "discrete" else v.poles for v in (a, b))
            assert len(za) == len(zb)
            rows, cols = linear_sum_assignment(np.abs(za[:, None] - zb[None, :]))
            assert np.allclose(za[rows], zb[cols], rtol=1e-8, atol=1e-9)


def _start_along_slowest_mode(loop, lin, eps):
    """Plant state and integral of the equilibrium moved along the discrete loop's slowest mode."""
    w, V = np.linalg.eig(lin.discrete.A)
    j = np.argmax(np.abs(w))
    v = V[:, j] * np.exp(-1j * np.angle(V[np.argmax(np.abs(V[:12, j])), j]))
    v = v.real / np.abs(v.real[:12]).max()
    X = lin.equilibrium
    y0 = X[:12].copy()
    y0[:6] = perturb_pose(X[:6], eps * v[:6])
    y0[6:12] += eps * v[6:12]
    z = np.zeros(6)
    iz = loop.law.integrated_axes
    z[iz] = X[12:12 + len(iz)]
    for k, label in enumerate(lin.discrete.state_labels):
        if "_z_" in label:
            z[AXES.index(label.split("_z_")[1])] += eps * v[k]
    start = dataclasses.replace(loop.law.initial_state(), integral=z)
    return y0, start, np.log(w[j]) / lin.period


def _deviation(result, X):
    d = result.data
    return d.t_s.values, np.linalg.norm(d[POSE].values - X[:6], axis=1)


def test_stable_case_decays_at_the_slowest_pole_rate(sm, paper):
    case = paper.case("eq13")  # Table 1 estimates, the paper's gains
    loop = ClosedLoop(case, sm)
    lin = loop.linearize()
    v = lin.verdict()
    assert v.stable and v.model == "discrete"
    y0, z0, slowest = _start_along_slowest_mode(loop, lin, 1e-4)
    assert slowest.real == pytest.approx(v.max_real_pole)
    r = run_case(dataclasses.replace(case, duration=1.0), sm, y0=y0, state0=z0)
    t, dev = _deviation(r, lin.equilibrium)
    assert r.status == "ok" and dev[-1] < 1e-2 * dev[0]  # the simulation settles too
    peaks, _ = find_peaks(dev)  # the slowest mode is oscillatory: fit its envelope
    peaks = peaks[t[peaks] >= 0.2]
    rate = np.polyfit(t[peaks], np.log(dev[peaks]), 1)[0]
    assert rate == pytest.approx(slowest.real, rel=0.10)


def test_unstable_case_grows_at_the_slowest_pole_rate(sm, paper):
    # a gross underestimate (platform 6 kg for 20, legs half their mass): unstable
    est = ACTUAL.replace(platform_mass=6.0, upper_leg_mass=1.0, lower_leg_mass=3.0)
    case = dataclasses.replace(paper.case("eq13"), params=est, params_name="gross", gains=gains(100, 1000))
    loop = ClosedLoop(case, sm)
    lin = loop.linearize()
    v = lin.verdict()
    assert not v.stable and v.max_real_pole > 5.0
    assert linear_verdict(case, sm).stable is False
    y0, z0, slowest = _start_along_slowest_mode(loop, lin, 1e-7)
    r = run_case(dataclasses.replace(case, duration=0.5), sm, y0=y0, state0=z0)
    t, dev = _deviation(r, lin.equilibrium)
    assert dev.max() > 100 * dev[0]  # the simulation leaves the equilibrium
    window = (t >= 0.1) & (t <= 0.35)  # exponential phase, deviation still small
    rate = np.polyfit(t[window], np.log(dev[window]), 1)[0]
    assert rate == pytest.approx(slowest.real, rel=0.10)


def test_sampling_makes_a_continuously_stable_loop_unstable(sm, paper):
    """A large Gp: the stiffness of Eq. 12 acts on an error a sample old and flips sign
    every sample. The continuous-time analysis misses it; the sampled one does not."""
    case = dataclasses.replace(paper.case("eq13"), params=None, params_name="exact",
                               gains=gains(1000.0, 0.0))
    loop = ClosedLoop(case, sm)
    lin = loop.linearize()
    cont, disc = lin.verdicts()
    assert cont.stable and not disc.stable
    worst = disc.poles[np.argmax(disc.poles.real)]
    assert abs(worst.imag) == pytest.approx(np.pi / lin.period)  # z < 0: flips every sample
    X = lin.equilibrium
    y0 = X[:12].copy()
    y0[2] += 1e-7
    r = run_case(dataclasses.replace(case, duration=0.1), sm, y0=y0)
    t, dev = _deviation(r, X)
    assert r.status != "ok" or dev.max() > 1e3 * dev[0]  # the simulation diverges
    k = r.data.Kx_z_N_per_m.values - r.data.Kx_z_N_per_m.values[0]
    early = k[1:8]  # while the deviation is still small (it grows ~4.6 x per sample)
    assert np.all(np.sign(early[1:]) != np.sign(early[:-1]))  # the stiffness flips every sample


def test_stability_table_rows(sm, paper):
    table, poles = stability_tables(paper.in_group("main"), sm)
    assert list(table.case) == ["reference", "eq9", "eq10", "eq13"]
    assert table.stable.all()
    assert set(poles.case) == set(table.case)
    ref = poles[(poles.case == "reference") & (poles.model == "continuous")]
    assert np.allclose(np.sort(ref.real_per_s.values), -10.5, atol=1e-6)


# --- the stability map over anchor errors (issue 9, item 4) ---------------------------------
ANCHOR = 1e-4  # m: the anchor-error std of the map points below


def test_anchor_errors_are_one_seeded_draw_scaled():
    from stewart_pin.errors import ParameterError
    from stewart_pin.model.parameters import with_anchor_errors

    assert with_anchor_errors(ACTUAL, 0.0, 3) is ACTUAL
    small, large = (with_anchor_errors(ACTUAL, s, 3) for s in (1e-5, 3e-5))
    for name in ("base_anchor_offsets", "platform_anchor_offsets"):
        a, b = np.array(getattr(small, name)), np.array(getattr(large, name))
        assert np.allclose(b, 3.0 * a, rtol=1e-12, atol=0) and np.abs(a).max() > 0  # one direction
        assert np.std(a) == pytest.approx(1e-5, rel=0.5)  # 18 draws of std 1e-5
    other = with_anchor_errors(ACTUAL, 1e-5, 4)
    assert not np.allclose(other.base_anchor_offsets, small.base_anchor_offsets)
    with pytest.raises(ParameterError, match="anchor error std"):
        with_anchor_errors(ACTUAL, -1e-6)


def test_anchor_map_point_grows_at_its_linear_pole(sm, paper):
    """The literal reading with 0.1 mm anchor errors: the map's largest real pole (from the
    gain sweep) is the growth rate of a simulation started along that mode."""
    from stewart_pin.analysis.stability_map import map_point_case, stability_map

    case = paper.case("eq13")
    row = stability_map(case, sm, [0.5], [0.8125], [200.0], [2000.0],
                        anchor_error_std=[ANCHOR]).iloc[0]
    assert row.anchor_error_std == ANCHOR and not row.stable and row.max_real_pole_per_s > 1.0
    point = map_point_case(case, 0.5, 0.8125, 200.0, 2000.0, ANCHOR)
    assert point.params.platform_mass == 10.0 and np.abs(point.params.base_anchor_offsets).max() > 0
    loop = ClosedLoop(point, sm)
    lin = loop.linearize()
    slowest, rate = _growth_along_slowest_mode(loop, lin, point, sm)
    assert slowest.real == pytest.approx(row.max_real_pole_per_s, rel=1e-6)
    assert rate == pytest.approx(row.max_real_pole_per_s, rel=0.10)


def _growth_along_slowest_mode(loop, lin, case, sm):
    """``(slowest pole, growth rate)``: the run of ``case`` for 1 s from 1e-8 along the
    loop's slowest mode, its deviation from the equilibrium fitted over 0.3-0.9 s."""
    y0, z0, slowest = _start_along_slowest_mode(loop, lin, 1e-8)
    r = run_case(dataclasses.replace(case, duration=1.0), sm, y0=y0, state0=z0)
    t, dev = _deviation(r, lin.equilibrium)
    window = (t >= 0.3) & (t <= 0.9)
    return slowest, np.polyfit(t[window], np.log(dev[window]), 1)[0]


LEG_OFFSETS = (1e-4, -5e-5, 3e-5, -8e-5, 6e-5, -2e-5)
"""The controller's leg-length offsets (m) of the test below."""


def test_leg_offsets_make_the_literal_reading_grow_at_its_linear_pole(sm, paper):
    """Leg-length readings off by ~0.1 mm: the literal reading's loop about the biased
    equilibrium has an unstable pole, and a simulation started along that mode grows at
    its rate; without the offsets the same loop is stable (the verdict sees them)."""
    case = paper.case("eq13")
    biased = dataclasses.replace(case, params=case.params.replace(leg_length_offsets=LEG_OFFSETS))
    assert linear_verdict(case, sm).stable
    loop = ClosedLoop(biased, sm)
    lin = loop.linearize()
    v = lin.verdict()
    assert not v.stable and v.max_real_pole > 1.0
    slowest, rate = _growth_along_slowest_mode(loop, lin, biased, sm)
    assert slowest.real == pytest.approx(v.max_real_pole, rel=1e-6)
    assert rate == pytest.approx(v.max_real_pole, rel=0.10)


def test_anchor_map_agrees_with_simulation(sm, paper):
    """At 0.1 mm anchor errors the literal reading is unstable and the projected one (one
    integral along Fd) stable; simulations of those map points say the same."""
    from stewart_pin.analysis.stability_map import map_agreement, stability_map

    case = paper.case("eq13")
    for space, gp, stable in (("leg", 200.0, False), ("projected", 43.125, True)):
        c = dataclasses.replace(case, gains=dataclasses.replace(case.gains, error_space=space))
        grid = stability_map(c, sm, [0.5], [0.8125], [gp], [10.0 * gp], anchor_error_std=[ANCHOR])
        assert list(grid.stable) == [stable], space
        out = map_agreement(c, sm, grid, 1, duration=1.0)
        assert out.agree.all() and list(out.simulation_settled) == [stable], (space, out.simulation_reason)
