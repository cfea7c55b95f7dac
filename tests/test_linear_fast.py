"""The numpy verdict (``linear_fast``) held against the python-control one (``stability``).

Both linearize the same closed loop about its equilibrium; they differ in how: the oracle
finds the equilibrium over the whole state (``control.find_operating_point``), keeps the
plant's ``Cbar`` and Eq. 9's twist and wrench columns as central differences (rounding,
~1e-8 N s/m and ~1e-10 relative), samples the plant with ``control.sample_system`` and closes
the loop with ``control.interconnect``; the fast path solves for the pose alone, uses their
exact values, and writes the ZOH and the closure out.

Tolerance. With ``dA = A_fast - A_oracle`` (the same states in the same order), an
eigenvalue ``l`` of the oracle's simple eigenvalue moves by at most ``kappa |dA|_2`` to first
order, ``kappa = |y| |x| / |y^H x|`` its condition number (``x``, ``y`` right and left
eigenvectors). Each pole of the fast path, matched to the nearest one of the oracle, must lie
within ``10 kappa (|dA|_2 + 100 n eps |A|_2)`` (the second term: the eigensolver's own
backward error), a bound set by each pole's conditioning, never a fixed number. Discrete
loops are compared in the z-plane (their poles are ``log(z) / T``: a pure delay ``z = 0``
is ``-inf``), the largest real part ``Re log(z) / T`` then within ``|dz| / (|z| T)``.
"""

import dataclasses

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from stewart_pin.analysis.linear_fast import fast_linear_verdict, loop_matrices, loop_verdicts
from stewart_pin.analysis.stability import STABLE_MARGIN, ClosedLoop, linear_verdict, sampled_period
from stewart_pin.control.varying_stiffness import VaryingStiffnessGains
from stewart_pin.model.parameters import ACTUAL
from stewart_pin.montecarlo import load_montecarlo
from stewart_pin.montecarlo.streams import sample_trial
from stewart_pin.simulation.environment import UnilateralSurface
from stewart_pin.studies.reader import load_study, study_path

EPS = np.finfo(float).eps


def _gains(gp_times_fd, gi_times_fd):
    return VaryingStiffnessGains(np.full(6, gp_times_fd / 500), np.full(6, gi_times_fd / 500),
                                 "filtered", 100.0)


def _sample():
    """Cases of several laws, sampled and continuous, stable and unstable, two environments."""
    paper = load_study(study_path("paper"))
    cases = {c.name: c for c in paper.in_group("main")}  # sampled at 1 kHz, Table 1
    eq13 = paper.case("eq13")
    gross = ACTUAL.replace(platform_mass=6.0, upper_leg_mass=1.0, lower_leg_mass=3.0)
    cases["eq13_gross_unstable"] = dataclasses.replace(eq13, params=gross, gains=_gains(100, 1000))
    cases["eq13_sampling_unstable"] = dataclasses.replace(eq13, params=None, gains=_gains(1000, 0))
    cases["eq13_continuous_large_gp"] = dataclasses.replace(eq13, control_rate=None,
                                                            gains=_gains(5000, 2000))
    cases["eq10_500hz"] = dataclasses.replace(paper.case("eq10"), control_rate=500.0)
    surface = UnilateralSurface.make(xe=(0.0, 0.0, 0.5, 0.0, 0.0, 0.0), side="above")
    cases["eq9_surface"] = dataclasses.replace(paper.case("eq9"), environment=surface)
    study = load_montecarlo(study_path("mass_errors"), trials=3)
    for trial in range(3):  # Monte Carlo trials as run_trial builds them (continuous)
        draw = sample_trial(study, trial)
        for law in study.laws:
            cases[f"trial{trial}-{law}"] = dataclasses.replace(
                study.cases[law], name=f"trial{trial}-{law}", params=draw.params,
                noise=draw.noise, seed=draw.seed)
    return cases


CASES = _sample()


def _condition_numbers(A):
    w, vl, vr = scipy.linalg.eig(A, left=True, right=True)
    kappa = (np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0)
             / np.abs(np.sum(vl.conj() * vr, axis=0)))
    return w, kappa


def _check_poles(A_oracle, A_fast):
    """Every fast eigenvalue within its conditioning bound of its oracle eigenvalue; returns
    the matched pairs ``(oracle, fast, bound)``."""
    assert A_fast.shape == A_oracle.shape
    dA = np.linalg.norm(A_fast - A_oracle, 2)
    scale = np.linalg.norm(A_oracle, 2)
    assert dA <= 1e-6 * scale  # the same loop, state by state
    w, kappa = _condition_numbers(A_oracle)
    mu = np.linalg.eigvals(A_fast)
    rows, cols = linear_sum_assignment(np.abs(w[:, None] - mu[None, :]))
    bound = 10.0 * kappa[rows] * (dA + 100 * len(w) * EPS * scale)
    gap = np.abs(w[rows] - mu[cols])
    assert np.all(gap <= bound), (gap / bound).max()
    return w[rows], mu[cols], bound


@pytest.fixture(scope="module")
def both(sm):
    out = {}
    for name, case in CASES.items():
        loop = ClosedLoop(case, sm)
        lin = loop.linearize()
        fast = ClosedLoop(case, sm)
        out[name] = (lin, fast, loop_matrices(fast), loop_verdicts(fast))
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_fast_verdict_has_the_oracles_poles_and_verdict(both, name):
    lin, fast, (A_cont, A_disc), (v_cont, v_disc) = both[name]
    o_cont, o_disc = lin.verdicts()
    assert np.abs(fast.equilibrium(reduced=True) - lin.equilibrium).max() <= 1e-12
    w, mu, bound = _check_poles(np.asarray(lin.continuous.A), A_cont)
    assert v_cont.stable == o_cont.stable
    k = np.argmax(w.real)
    assert abs(v_cont.max_real_pole - o_cont.max_real_pole) <= bound[k] + 1e-12
    if lin.discrete is None:
        assert A_disc is None and v_disc is None
        return
    T = sampled_period(lin.case)
    w, mu, bound = _check_poles(np.asarray(lin.discrete.A), A_disc)
    assert v_disc.stable == o_disc.stable and v_disc.model == o_disc.model == "discrete"
    k = np.argmax(np.log(np.abs(w)))
    assert abs(v_disc.max_real_pole - o_disc.max_real_pole) <= bound[k] / (abs(w[k]) * T) + 1e-12
    assert np.isclose(v_disc.min_damping_ratio, o_disc.min_damping_ratio, rtol=1e-6, atol=1e-9)


def test_the_sample_covers_what_it_should(both):
    """Sampled and continuous loops, both verdicts, every law, not at the margin."""
    verdicts = {name: (lin.verdict(), lin.discrete is not None) for name, (lin, *_) in both.items()}
    assert {v.stable for v, _ in verdicts.values()} == {True, False}
    assert {sampled for _, sampled in verdicts.values()} == {True, False}
    assert {c.law for c in CASES.values()} >= {"eq9", "eq10", "eq13"}
    assert all(abs(v.max_real_pole + STABLE_MARGIN) > 1e-6 for v, _ in verdicts.values())


@pytest.mark.parametrize("name", ["eq13", "eq13_gross_unstable", "trial0-eq9", "trial1-eq10", "eq9",
                                  "eq9_surface"])
def test_fast_linear_verdict_is_the_verdict_of_the_loop_as_simulated(sm, name):
    case = CASES[name]
    fast, oracle = fast_linear_verdict(case, sm), linear_verdict(case, sm)
    assert fast.model == oracle.model and fast.stable == oracle.stable
    assert fast.max_real_pole == pytest.approx(oracle.max_real_pole, rel=1e-8, abs=1e-9)


def test_the_compiled_plant_terms_are_the_python_linearization():
    """``compiled.static_linearization`` (C++, what the fast verdict uses) against
    ``TaskSpaceDynamics.linearize(velocity=False)`` (Python, its oracle) away from the
    nominal pose, under forces other than the holding ones, on the actual and on a gross
    parameter set. ``Mbar`` to rounding; ``Gbar`` (central differences of step ``h`` of
    ``f = C(x, 0) - D(x) tau``) within the rounding the two evaluations of ``f`` carry
    over the step, ``100 eps max|terms| / h`` (the terms: ``C`` and ``D tau``)."""
    from stewart_pin.model.compiled import static_linearization
    from stewart_pin.model.dynamics import FD_STEP, TaskSpaceDynamics
    from stewart_pin.model.loading import apply_parameters, load_model

    sm = load_model()
    gross = apply_parameters(sm, ACTUAL.replace(platform_mass=6.0, upper_leg_mass=1.0,
                                                lower_leg_mass=3.0))
    offset = np.array([0.012, -0.021, 0.034, 0.021, -0.013, 0.032])
    for model in (sm, gross):
        dyn = TaskSpaceDynamics(model)
        x = dyn.kin.x0 + offset
        tau = dyn.holding_forces(x) + np.linspace(-40.0, 60.0, 6)
        lin = dyn.linearize(x, tau=tau, velocity=False)
        M, G = static_linearization(model, x, tau, FD_STEP)
        assert np.abs(M - lin.Mbar).max() <= 100 * EPS * np.abs(lin.Mbar).max()
        terms = max(np.abs(dyn.bias(x, np.zeros(6))).max(), np.abs(dyn.D(x) @ tau).max())
        assert np.abs(G - lin.Gbar).max() <= 100 * EPS * terms / FD_STEP
        assert np.abs(lin.Gbar).max() > 1e3 * 100 * EPS * terms / FD_STEP  # the bound is tight


def test_the_compiled_inverse_dynamics_are_the_python_ones():
    """``CompiledTaskSpaceDynamics`` (what the fast verdict evaluates Eq. 9 on) against
    ``TaskSpaceDynamics`` at random states off the nominal pose, on the actual model and a
    gross parameter set: ``M(x)`` and the leg forces of random accelerations and wrenches to
    rounding (``100 eps`` of the terms), the holding forces too."""
    from stewart_pin.model.compiled import CompiledTaskSpaceDynamics
    from stewart_pin.model.dynamics import TaskSpaceDynamics
    from stewart_pin.model.loading import apply_parameters, load_model

    sm = load_model()
    gross = apply_parameters(sm, ACTUAL.replace(platform_mass=6.0, upper_leg_mass=1.0, lower_leg_mass=3.0))
    rng = np.random.default_rng(3)
    for model in (sm, gross):
        py, cc = TaskSpaceDynamics(model), CompiledTaskSpaceDynamics(model)
        for _ in range(5):
            x = py.kin.x0 + rng.uniform(-0.02, 0.02, 6)
            xd, xdd = rng.normal(0.0, 0.3, 6), rng.normal(0.0, 3.0, 6)
            Fe = rng.normal(0.0, 200.0, 6)
            M = py.mass_matrix(x)
            assert np.abs(cc.mass_matrix(x) - M).max() <= 100 * EPS * np.abs(M).max()
            tau = py.leg_forces(x, xd, xdd, Fe)
            terms = max(np.abs(py.wrench_for_acceleration(x, xd, xdd)).max(), np.abs(Fe).max())
            scale = terms * np.abs(np.linalg.inv(py.D(x))).sum(axis=1).max()  # |D^-1| |rhs|
            assert np.abs(cc.leg_forces(x, xd, xdd, Fe) - tau).max() <= 100 * EPS * scale
            hold = py.holding_forces(x)
            assert np.abs(cc.holding_forces(x) - hold).max() <= 100 * EPS * scale


def test_a_pole_at_z_zero_is_a_stable_pure_delay_on_both_paths():
    """A discrete pole at exactly ``z = 0`` maps to ``s = -inf`` (not ``-inf + nan j``): a loop
    whose other poles are stable is stable, on the numpy path and on python-control's."""
    import control as ct

    from stewart_pin.analysis.stability import poles_verdict, verdict

    T = 1e-3
    z = np.array([0.0, 0.99, 0.5 + 0.3j, 0.5 - 0.3j])
    fast = poles_verdict(z, T)
    assert fast.stable and fast.max_real_pole == pytest.approx(np.log(0.99) / T, rel=1e-12)
    assert fast.poles[0] == complex(-np.inf, 0.0)
    A = np.array([[0.0, 0, 0, 0], [0, 0.99, 0, 0], [0, 0, 0.5, 0.3], [0, 0, -0.3, 0.5]])
    sys = ct.ss(A, np.ones((4, 1)), np.ones((1, 4)), 0.0, dt=T)
    oracle = verdict(sys)
    assert oracle.stable and oracle.max_real_pole == pytest.approx(fast.max_real_pole, rel=1e-12)
    assert not poles_verdict(np.array([0.0, 1.01]), T).stable  # an unstable pole still counts


@pytest.mark.parametrize("dt", [None, 1e-3])
def test_the_one_verdict_rule_has_control_damp_frequencies_and_damping(dt):
    """:func:`poles_verdict`, the rule both paths call, computes ``wn`` and ``zeta`` itself:
    they are python-control's ``damp`` of the same system, pole by pole (a pole at ``z = 0``
    aside, which ``damp`` leaves as ``log(0)``)."""
    import control as ct

    from stewart_pin.analysis.stability import verdict

    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6)) - (3.0 * np.eye(6) if dt is None else 0.0)
    A = A / (1.0 if dt is None else 1.1 * np.abs(np.linalg.eigvals(A)).max())
    sys = ct.ss(A, np.ones((6, 1)), np.ones((1, 6)), 0.0, dt=0 if dt is None else dt)
    wn, zeta, poles = ct.damp(sys, doprint=False)
    v = verdict(sys)
    order = np.argsort(np.asarray(poles, complex))  # the same poles: match them by value
    mine = np.argsort(np.exp(v.poles * dt) if dt else v.poles)
    assert np.allclose(v.wn[mine], wn[order], rtol=1e-12)
    assert np.allclose(v.zeta[mine], zeta[order], rtol=1e-12, atol=1e-15)
    assert v.stable == bool(np.max(np.log(np.abs(poles)) / dt if dt else np.real(poles)) < 0)
