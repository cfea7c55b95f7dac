"""The shipped large platform (studies/hexapods/motion_platform.toml): a 2633 kg hexapod on
MathWorks' Simscape Stewart platform geometry, held to results computed here from its
numbers alone."""

import copy
import dataclasses

import control as ct
import numpy as np
import pandas as pd
import pytest

from stewart_pin.analysis.stability import ClosedLoop
from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.geometry import write_description
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.montecarlo import load_montecarlo, run_montecarlo
from stewart_pin.montecarlo.streams import sample_trial
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, parse_study, read_toml, study_path

PATH = study_path("hexapods/motion_platform")
RAW = read_toml(PATH)[0]
PLANT = RAW["plant"]


@pytest.fixture(scope="module")
def study():
    return load_study(PATH)


@pytest.fixture(scope="module")
def big(study):
    return study.plant.load()


def test_the_plant_is_the_files_numbers(study, big):
    assert big.parameters is not None and big.parameters.base_radius == 3.0
    assert big.total_mass() == pytest.approx(PLANT["platform_mass"] + 6 * (
        PLANT["upper_leg_mass"] + PLANT["lower_leg_mass"]), rel=1e-12)
    assert big.total_mass() == pytest.approx(2633.06, abs=0.01)
    np.testing.assert_allclose(Kinematics(big).x0, [0.0, 0.0, 2.0, 0.0, 0.0, 0.0], atol=1e-15)
    assert study.resolved["environment"]["location"] == [0.0, 0.0, 2.0, 0.0, 0.0, 0.0]


def _static_leg_forces() -> np.ndarray:
    """Leg forces holding the plant at home, from the file's anchors and masses alone.

    Anchors ``a_k`` (base) and ``p_k`` (top, tip at ``h`` above the base centre); leg ``k``
    along ``n_k = (p_k - a_k) / l_k``. The leg (lower body with centre of mass ``L_l / 2``
    from the universal joint, upper body ending at the sphere, centre of mass ``l - L_u / 2``)
    turns about the universal joint freely but about its own axis: the moments about it give
    the sphere's force on the leg across the leg, ``f_perp = -(M / l) (g - (g . n) n)``,
    ``M = m_l L_l / 2 + m_u (l - L_u / 2)``. With ``f_k = a_k n_k + f_perp_k``, the top plate
    (weight at the tip) balances ``sum f_k = m_p g`` and ``sum r_k x f_k = 0``: six equations
    for the six ``a_k``; the upper body along the leg, ``tau_k + f_k . n_k + m_u g . n_k = 0``.
    """
    p = PLANT
    g = np.array([0.0, 0.0, -9.81])
    tb, tp = np.radians(p["base_anchor_angles_deg"]), np.radians(p["platform_anchor_angles_deg"])
    a = np.c_[p["base_radius"] * np.cos(tb), p["base_radius"] * np.sin(tb), np.zeros(6)]
    r = np.c_[p["platform_radius"] * np.cos(tp), p["platform_radius"] * np.sin(tp), np.zeros(6)]
    d = r + [0.0, 0.0, p["tip_height"]] - a
    length = np.linalg.norm(d, axis=1)
    n = d / length[:, None]
    moment = p["lower_leg_mass"] * p["lower_leg_length"] / 2 + p["upper_leg_mass"] * (
        length - p["upper_leg_length"] / 2)
    f_perp = -(moment / length)[:, None] * (g - (n @ g)[:, None] * n)
    A = np.vstack([n.T, np.cross(r, n).T])
    rhs = np.r_[p["platform_mass"] * g - f_perp.sum(axis=0), -np.cross(r, f_perp).sum(axis=0)]
    along = np.linalg.solve(A, rhs)
    return -along - p["upper_leg_mass"] * (n @ g)


def test_holding_forces_are_the_static_balance(big):
    tau = TaskSpaceDynamics(big).holding_forces(Kinematics(big).x0)
    expected = _static_leg_forces()
    assert np.all(expected > 0.0)  # the legs push the plate up
    np.testing.assert_allclose(tau, expected, rtol=1e-9)


def test_every_case_simulates_and_is_stable(study, big):
    for case in study.cases:
        result = run_case(case, big)
        assert result.status == "ok", (case.name, result.reason)
        loop = ClosedLoop(case, big)
        assert loop.linearize(loop.equilibrium_within_reach()).verdict().stable, case.name


def test_eq9_exact_settles_at_the_impedance_models_force(study, big):
    """Eq. 4 against the spring at x0: ``Fe = Ke (Kx + Ke)^-1 Fd``; the transient decays at
    least as ``exp(-sigma t)``, ``sigma = min (Bx + Be) / (2 Mx)`` (the slowest axis), from at
    most twice the final force (the overshoot is below 100 %)."""
    case = study.case("reference")
    imp, env = case.impedance, case.environment
    expected = env.Ke / (imp.Kx + env.Ke) * case.Fd
    data = run_case(case, big).data
    final = data[[c for c in data.columns if c.startswith("Fe_")]]
    sigma = float(np.min((imp.Bx + env.Be) / (2 * imp.Mx)))
    bound = 2.0 * np.exp(-sigma * case.duration) * np.abs(expected).max()
    assert np.abs(final.to_numpy()[-1] - expected).max() <= bound
    assert expected[2] == pytest.approx(-9523.81, abs=0.01)


def test_eq9_exact_poles_are_the_impedance_models(study, big):
    case = study.case("reference")
    imp, env = case.impedance, case.environment
    poles = np.sort_complex(ct.poles(ClosedLoop(case, big).linearize().continuous))
    expected = np.sort_complex(np.concatenate([
        np.roots([imp.Mx[i], imp.Bx[i] + env.Be[i], imp.Kx[i] + env.Ke[i]]) for i in range(6)]))
    assert len(poles) == 12
    for root in expected:  # repeated roots (three axes share them) scatter ~1e-8
        assert np.abs(poles - root).min() <= 1e-6 * abs(root), (root, poles)


def test_the_urdf_route_gives_the_parameter_routes_results(study, big, tmp_path):
    write_description(big.parameters, tmp_path / "motion_platform.urdf")
    data = copy.deepcopy(RAW)
    data["plant"] = {"urdf": str(tmp_path / "motion_platform.urdf")}
    by_urdf = parse_study(data)
    sm = by_urdf.plant.load()
    assert sm.parameters == big.parameters
    for case, twin in zip(study.cases, by_urdf.cases):
        a, b = run_case(case, big), run_case(twin, sm)
        assert (a.status, a.reason) == (b.status, b.reason)
        assert a.data.equals(b.data), case.name


def test_a_small_monte_carlo_study_draws_on_the_plants_masses(tmp_path):
    mc = load_montecarlo(study_path("hexapods/motion_platform_masses"), trials=2)
    draw = sample_trial(mc, 1)
    e = draw.values
    assert draw.params.platform_mass == pytest.approx(PLANT["platform_mass"] * (1 + e["platform_mass"]))
    assert draw.params.base_radius == 3.0
    run_montecarlo(mc, tmp_path / "mc", workers=1)
    trials = pd.read_parquet(tmp_path / "mc" / "trials.parquet")
    assert len(trials) == 2 * 3 and (trials.status == "ok").all()
    # trial 1's Eq. 9 is a case believing the drawn parameters, run alone
    template = mc.cases["eq9"]
    alone = run_case(dataclasses.replace(template, params=draw.params, params_name="trial1"),
                     load_study(PATH).plant.load())
    row = trials[(trials.trial == 1) & (trials.law == "eq9")].iloc[0]
    assert row.final_force_z_N == pytest.approx(alone.data["Fe_z_N"].iloc[-1], rel=1e-12)
