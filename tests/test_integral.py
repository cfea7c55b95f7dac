"""The integral laws ``eq10_integral`` and ``eq9_integral`` (stewart_pin.control.integral)
against independent results: the roots of Eq. 4's characteristic polynomial, Eq. 11 (and
Eq. 4's residual in the measured pose) written out with a separately filtered derivative,
Eq. 4's steady force and Eq. 7 at rest, Eq. 4 at rest in the true pose with wrong masses and
anchors, the integral modes predicted from the actual model's Eq. 3, and the study file's keys."""

import dataclasses

import numpy as np
import pytest
import scipy.signal

from stewart_pin.analysis.stability import linearize
from stewart_pin.columns import POSE
from stewart_pin.control.integral import IntegralGains, integral_gain, slowest_decay_rate
from stewart_pin.control.laws import ImpedanceModel
from stewart_pin.control.registry import LAW_REGISTRY
from stewart_pin.control.sensing import LegMeasurement, PoseMeasurement
from stewart_pin.errors import StewartPinError, StudyError
from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.parameters import table1_estimates
from stewart_pin.simulation.case import Case, build_controller
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import parse_study

FD = [0.0, 0.0, -500.0, 0.0, 0.0, 0.0]


def test_slowest_decay_rate_is_that_of_the_roots_of_eq4_against_the_spring():
    imp = ImpedanceModel.make(Mx=50.0, Bx=[1000.0, 1000.0, 1000.0, 4000.0, 200.0, 1000.0], Kx=5000.0)
    Ke = np.array([1e5, 1e5, 0.0, 0.0, 1e3, 2e4])
    Be = np.array([50.0, 0.0, 0.0, 0.0, 10.0, 3000.0])
    rates = [min(-np.roots([imp.Mx[i], imp.Bx[i] + Be[i], imp.Kx[i] + Ke[i]]).real) for i in range(6)]
    assert slowest_decay_rate(imp, Ke, Be) == pytest.approx(min(rates), rel=1e-12)
    # the paper's values: complex roots, decay (Bx + Be) / (2 Mx) = 10.5 /s on every axis
    assert slowest_decay_rate(ImpedanceModel.make(), 1e5, 50.0) == pytest.approx(10.5, rel=1e-14)


def test_the_gain_rule_is_rho_sigma_Kf_JT_and_inverts_A(sm):
    """``K_I = rho sigma A_hat^-1`` is ``rho sigma Kf J^T`` with Eq. 10's ``Kf``, and
    ``K_I A = rho sigma I`` with ``A = J^-T Mx Mbar^-1 J^T`` of the same model."""
    law = build_controller(Case.make("eq10_integral", FD, integral=0.7), sm)
    lin = TaskSpaceDynamics(sm).nominal_linearization()
    imp = ImpedanceModel.make()
    sigma = slowest_decay_rate(imp, 1e5, 50.0)
    KI = integral_gain(lin, imp, sigma, 0.7)
    assert np.allclose(law.KI, KI, rtol=1e-14, atol=0.0)
    assert np.allclose(KI, 0.7 * sigma * law.eq10.gains.Kf @ lin.J.T, rtol=1e-10, atol=1e-10 * np.abs(KI).max())
    A = np.linalg.inv(lin.J).T @ np.diag(imp.Mx) @ np.linalg.inv(lin.Mbar) @ lin.J.T
    assert np.allclose(KI @ A, 0.7 * sigma * np.eye(6), atol=1e-9 * sigma)


def test_a_sample_is_eq10_minus_KI_times_the_rectangle_rule_integral_of_eq11(sm):
    """Eq. 11 written out (``Ml = J^-T Mx J^-1`` ...), the derivative filtered by
    ``scipy.signal.lfilter`` over the whole sequence, the integral a cumulative sum."""
    case = Case.make("eq10_integral", FD, params=table1_estimates())
    law = build_controller(case, sm)
    eq10 = build_controller(dataclasses.replace(case, law="eq10", integral=None), sm)
    rng = np.random.default_rng(3)
    n, T = 12, case.period
    l0 = law.l0
    ls = l0 + 1e-3 * rng.standard_normal((n, 6))
    lds = 1e-2 * rng.standard_normal((n, 6))
    Fes = np.array(FD) + 20.0 * rng.standard_normal((n, 6))
    J_inv = np.linalg.inv(TaskSpaceDynamics(sm).nominal_linearization().J)
    imp = case.impedance
    Ml, Bl, Kl = (J_inv.T @ np.diag(v) @ J_inv for v in (imp.Mx, imp.Bx, imp.Kx))
    wc = 2 * np.pi * 100.0
    b, a = scipy.signal.bilinear([wc, 0.0], [1.0, wc], fs=1.0 / T)
    # the filter starts from the first rate (its memory at the first sample: ld_prev = ld_0)
    zi = scipy.signal.lfiltic(b, a, y=[0.0], x=[1.0])
    ldds = np.column_stack([scipy.signal.lfilter(b, a, lds[:, k], zi=zi * lds[0, k])[0] for k in range(6)])
    e = ldds @ Ml.T + lds @ Bl.T + (ls - l0) @ Kl.T - (Fes - np.array(FD)) @ J_inv
    integral = np.cumsum(e, axis=0) * T
    state = law.initial_state()
    for k in range(n):
        m = LegMeasurement(k * T, ls[k], lds[k], Fes[k])
        state, tau = law.step(state, m)
        expected = eq10.step(eq10.initial_state(), m)[1] - law.KI @ integral[k]
        assert np.allclose(tau, expected, rtol=1e-10, atol=1e-9), k
        assert np.allclose(state.integral, integral[k], rtol=1e-9, atol=1e-15)
        assert np.array_equal(state.stiffness, imp.Kx)


@pytest.mark.parametrize("kernel", ["python", "pinocchio"])
def test_with_table1_estimates_it_settles_where_eq4_says_unlike_eq10(sm, kernel):
    """Eq. 4's steady force ``Ke (Kx + Ke)^-1 Fd``: Eq. 10 misses it by over 300 N with
    Table 1's mass estimates, the integral baseline reaches it with and without them. At
    rest its ``e = 0`` is Eq. 7, ``Kx J^-1 dl = dFe`` (``dl`` the true leg lengths, ``J`` at
    ``x0``), to 1e-6 of the force; Eq. 4, ``Kx dx = dFe``, holds to first order in the
    kinematics only (``dl = J dx``): 0.05 N of 476 N here."""
    duration = 3.0 if kernel != "python" else 2.0
    reference = ImpedanceModel.make().steady_force(1e5, FD)[2]
    J_inv = np.linalg.inv(TaskSpaceDynamics(sm).nominal_linearization().J)
    finals = {}
    for law, params in (("eq10", table1_estimates()), ("eq10_integral", table1_estimates()),
                        ("eq10_integral", None)):
        result = run_case(Case.make(law, FD, duration, params=params), sm, kernel=kernel)
        assert result.status == "ok"
        last = result.data.iloc[-1]
        Fe = last[[f"Fe_{a}_N" for a in ("x", "y", "z")]].to_numpy(float)
        finals[law, params is None] = Fe[2]
        if law == "eq10_integral":
            l = last[[f"l{k}_m" for k in range(1, 7)]].to_numpy(float)
            Fe6 = last[[c for c in result.data.columns if c.startswith("Fe_")]].to_numpy(float)
            eq7 = 5000.0 * J_inv @ (l - build_controller(Case.make(law, FD), sm).l0) - (Fe6 - FD)
            assert np.abs(eq7).max() < 1e-6 * 500.0 * (1.0 if kernel != "python" else 40.0), eq7
    assert abs(finals["eq10", False] - reference) > 300.0
    tolerance = 0.05 if kernel != "python" else 0.06  # 2 s in Python: 0.4% of a 476 N step still settling
    assert abs(finals["eq10_integral", False] - reference) < tolerance
    assert abs(finals["eq10_integral", True] - reference) < tolerance


def test_eq9_integral_takes_the_same_gain_rule(sm):
    """``K_I`` of ``eq9_integral`` is that of ``eq10_integral`` for the same case: one rule."""
    for params in (None, table1_estimates()):
        laws = [build_controller(Case.make(law, FD, integral=0.7, params=params), sm)
                for law in ("eq9_integral", "eq10_integral")]
        assert np.array_equal(laws[0].KI, laws[1].KI)


def test_an_eq9_integral_sample_is_eq9_minus_KI_times_the_integral_of_eq4s_residual(sm):
    """Eq. 4's residual in the measured pose, ``Mx x_dd + Bx x_dot + Kx (x - x0) - dFe``,
    mapped by ``J^-T`` (``J`` at the believed ``x0``), the twist's derivative filtered by
    ``scipy.signal.lfilter`` over the whole sequence, the integral a cumulative sum; the
    leg forces Eq. 9's with the same model minus ``K_I`` times it."""
    case = Case.make("eq9_integral", FD, params=table1_estimates())
    law = build_controller(case, sm)
    eq9 = build_controller(dataclasses.replace(case, law="eq9", integral=None), sm)
    rng = np.random.default_rng(5)
    n, T = 12, case.period
    x0 = TaskSpaceDynamics(sm).kin.x0
    xs = x0 + np.array([1e-3] * 3 + [1e-2] * 3) * rng.standard_normal((n, 6))
    xds = 1e-2 * rng.standard_normal((n, 6))
    Fes = np.array(FD) + 20.0 * rng.standard_normal((n, 6))
    J_inv = np.linalg.inv(TaskSpaceDynamics(sm).nominal_linearization().J)
    imp = case.impedance
    wc = 2 * np.pi * 100.0
    b, a = scipy.signal.bilinear([wc, 0.0], [1.0, wc], fs=1.0 / T)
    zi = scipy.signal.lfiltic(b, a, y=[0.0], x=[1.0])
    xdds = np.column_stack([scipy.signal.lfilter(b, a, xds[:, k], zi=zi * xds[0, k])[0] for k in range(6)])
    residual = imp.Mx * xdds + imp.Bx * xds + imp.Kx * (xs - x0) - (Fes - np.array(FD))
    integral = np.cumsum(residual @ J_inv, axis=0) * T
    state = law.initial_state()
    for k in range(n):
        m = PoseMeasurement(k * T, np.zeros(6), np.zeros(6), Fes[k], xs[k], xds[k])
        state, tau = law.step(state, m)
        expected = eq9.step(eq9.initial_state(), m)[1] - law.KI @ integral[k]
        assert np.allclose(tau, expected, rtol=1e-10, atol=1e-9), k
        assert np.allclose(state.integral, integral[k], rtol=1e-9, atol=1e-15)
        assert np.array_equal(state.stiffness, imp.Kx)


@pytest.mark.parametrize("kernel", ["python", "pinocchio", "taskspace"])
def test_eq9_integral_settles_at_eq4_in_the_true_pose_with_wrong_masses_and_anchors(sm, kernel):
    """Table 1's masses and 0.1 mm anchor errors: Eq. 9 misses Eq. 4's steady force by over
    300 N; ``eq9_integral`` comes to rest with ``Kx (x - x0) = Fe - Fd`` in the simulated
    pose (the six components, to 1e-4 of the force) and the contact force of the
    exact-model reference, ``Ke (Kx + Ke)^-1 Fd``, with no floor of leg sensing."""
    rng = np.random.default_rng(2)
    anchors = {key: tuple(map(tuple, 1e-4 * rng.standard_normal((6, 3))))
               for key in ("base_anchor_offsets", "platform_anchor_offsets")}
    params = table1_estimates().replace(**anchors)
    duration = 3.0
    reference = ImpedanceModel.make().steady_force(1e5, FD)
    finals = {}
    for law in ("eq9", "eq9_integral"):
        result = run_case(Case.make(law, FD, duration, params=params), sm, kernel=kernel)
        assert result.status == "ok"
        last = result.data.iloc[-1]
        Fe = last[[c for c in result.data.columns if c.startswith("Fe_")]].to_numpy(float)
        finals[law] = Fe
        if law == "eq9_integral":
            x = last[POSE].to_numpy(float)
            eq4 = 5000.0 * (x - TaskSpaceDynamics(sm).kin.x0) - (Fe - FD)
            assert np.abs(eq4).max() < 1e-4 * 500.0, eq4
    assert abs(finals["eq9"][2] - reference[2]) > 300.0
    assert np.abs(finals["eq9_integral"] - reference).max() < 1e-4 * 500.0, finals["eq9_integral"] - reference


def test_eq9_integral_refuses_the_simulators_acceleration(sm):
    with pytest.raises(StewartPinError, match="acceleration must be 'filtered'"):
        build_controller(Case.make("eq9_integral", FD, integral=IntegralGains(acceleration="true")), sm)


@pytest.mark.parametrize("law", ["eq10_integral", "eq9_integral"])
@pytest.mark.parametrize("cutoff_hz, bound", [(100.0, 1.2e-3), (1e3, 1.2e-4), (1e4, 1.2e-5)])
def test_exact_model_linear_poles_include_the_integral_modes(sm, law, cutoff_hz, bound):
    """``d tau_I / dt = -K_I A tau_I``: six poles at ``-eig(K_I A)``, ``A = J^-T Mx Mbar^-1
    J^T`` from the actual model's Eq. 3 at ``x0`` (``Fd = 0``: the loop rests at ``x0``,
    where Eq. 3 is that of the loop). The filtered derivative moves them by ``~ rate / wc``:
    the bound shrinks tenfold per decade of the cutoff."""
    case = Case.make(law, [0.0] * 6, integral=IntegralGains(0.8, cutoff_hz=cutoff_hz),
                     control_rate=None)
    lin = TaskSpaceDynamics(sm).nominal_linearization()
    A = np.linalg.inv(lin.J).T @ np.diag(case.impedance.Mx) @ np.linalg.inv(lin.Mbar) @ lin.J.T
    predicted = -np.linalg.eigvals(build_controller(case, sm).KI @ A)
    poles = list(np.linalg.eigvals(linearize(case, sm).continuous.A))
    for p in predicted:
        j = int(np.argmin(np.abs(np.array(poles) - p)))
        assert abs(poles[j] - p) <= bound * abs(p), (p, poles[j])
        poles.pop(j)


STUDY = """
[study]
name = "integral"
duration = 0.01
[task]
Fd = [0, 0, -500, 0, 0, 0]
{integral}
[estimates.table1]
platform_mass = 10.0
upper_leg_mass = 1.5
lower_leg_mass = 5.0
[[case]]
name = "baseline"
law = "eq10_integral"
params = "table1"
"""


def test_study_file_rho_reaches_the_case_and_its_record():
    study = parse_study(_toml(STUDY.format(integral="[integral]\nrho = 0.3")))
    case = study.case("baseline")
    assert case.integral == IntegralGains(0.3)
    assert study.resolved["cases"][0]["integral"]["rho"] == 0.3
    assert parse_study(_toml(STUDY.format(integral=""))).case("baseline").integral == IntegralGains()
    assert "eq10_integral" in LAW_REGISTRY
    eq9 = parse_study(_toml(STUDY.format(integral="[integral]\nrho = 0.3").replace('law = "eq10_integral"',
                                                                                  'law = "eq9_integral"')))
    assert eq9.case("baseline").integral == IntegralGains(0.3)


@pytest.mark.parametrize("section, message", [
    ("[integral]\nrho = -1.0", "[integral] rho must be a positive number"),
    ("[integral]\nrho = 'fast'", "[integral] rho must be a positive number"),
    ("[integral]\nKI = 3.0", "[integral]: unknown key 'KI'"),
])
def test_bad_integral_keys_are_one_line_errors(section, message):
    with pytest.raises(StudyError) as err:
        parse_study(_toml(STUDY.format(integral=section)))
    text = str(err.value)
    assert "\n" not in text and message in text, text


def _toml(text):
    import tomllib

    return tomllib.loads(text)


def test_the_compiled_twin_refuses_gains_of_eq12(sm):
    """The twin runs Eq. 13's sample with ``Gp = GI = 0`` (so ``Kx_hat = Kx``); a spec with
    another ``Gp`` is refused by the contract's check, naming the field."""
    from stewart_pin.simulation import kernel

    spec = kernel.case_spec(Case.make("eq10_integral", FD, 0.01), sm, "pinocchio")
    ext = kernel._extension()
    assert ext.run_case(spec) is not None  # as made, the spec is valid
    law = spec.law
    law.Gp = np.full(6, 0.1)
    spec.law = law
    with pytest.raises(ValueError, match=r"^CaseSpec\.law\.Gp: "):
        ext.run_case(spec)
