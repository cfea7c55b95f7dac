"""Leg-length offsets: the controller reads ``l + b`` (issue 9, item 4).

Checked against independent results: the first-order shift of the static equilibrium
(from the plant's linearization at the unbiased equilibrium and the law's gains), the
closed form of Eq. 13's equilibrium (``Kx J^-1 (J dx + b) = dFe``), a long simulation, the
unchanged Eq. 9 with the pose measured, bit-identical runs with zero offsets, and the old
stream layout of the Monte Carlo draws derived here from ``numpy`` alone.
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pandas as pd
import pytest

from stewart_pin.analysis.linear_fast import fast_linear_verdict
from stewart_pin.analysis.stability import ClosedLoop
from stewart_pin.columns import POSE
from stewart_pin.control.sensing import SensorNoise, Sensors
from stewart_pin.errors import ParameterError, StudyError
from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.parameters import ACTUAL
from stewart_pin.montecarlo import ERROR_NAMES, error_columns, load_montecarlo, parse_montecarlo, sample_trial
from stewart_pin.robustness.findings import boundaries, error_family
from stewart_pin.simulation.case import build_controller, reading_offsets
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.simulation.kernel import noise_array
from stewart_pin.studies.reader import load_study, parse_study, study_path

B = (1e-4, -5e-5, 3e-5, -8e-5, 6e-5, -2e-5)
"""A fixed offset vector (m) of the leg-length readings."""
ZERO = (0.0,) * 6


@pytest.fixture(scope="module")
def paper():
    return load_study(study_path("paper"))


def with_offsets(case, b, name="offsets"):
    p = case.params if case.params is not None else ACTUAL
    return dataclasses.replace(case, params=p.replace(leg_length_offsets=tuple(b)), params_name=name)


# --- where the offsets act ------------------------------------------------------------------
def test_sensors_read_the_offset_lengths_and_nothing_else():
    l, ld, Fe, x, xd = (np.linspace(0.6, 0.7, 6), np.full(6, 0.01), np.arange(6.0), np.ones(6), np.zeros(6))
    m = Sensors(leg_length_offsets=B, with_pose=True).measure(0.0, l, ld, Fe, x, xd)
    assert np.array_equal(m.l, l + np.asarray(B)) and np.array_equal(m.ld, ld)
    assert np.array_equal(m.Fe, Fe) and np.array_equal(m.x, x)
    # with noise: the same noise draws as without offsets, the offsets added on top
    noise = SensorNoise(l=1e-6, ld=1e-5)
    biased = Sensors(noise, seed=3, leg_length_offsets=B).measure(0.0, l, ld, Fe, x, xd)
    plain = Sensors(noise, seed=3).measure(0.0, l, ld, Fe, x, xd)
    assert np.allclose(biased.l - plain.l, B, rtol=0, atol=1e-15) and np.array_equal(biased.ld, plain.ld)


def test_offsets_belong_to_the_controllers_parameter_set(sm, paper):
    case = paper.case("eq10")
    assert reading_offsets(case) is None and reading_offsets(paper.case("reference")) is None
    assert reading_offsets(with_offsets(case, ZERO)) is None
    assert np.array_equal(reading_offsets(with_offsets(case, B)), B)
    # the controller's model is not changed by them (they are not geometry)
    a, b = build_controller(case, sm), build_controller(with_offsets(case, B), sm)
    assert np.array_equal(a.gains.Kp, b.gains.Kp) and np.array_equal(a.l0, b.l0)


def test_noise_array_carries_the_offsets_alone(paper):
    case = with_offsets(dataclasses.replace(paper.case("eq10"), duration=0.01), B)
    arr = noise_array(case, 10, with_pose=False)
    assert arr.shape == (11, 30)
    assert np.array_equal(arr[:, :6], np.tile(B, (11, 1))) and not arr[:, 6:].any()
    assert noise_array(with_offsets(case, ZERO), 10, with_pose=False).shape == (0, 30)
    noisy = dataclasses.replace(case, noise=SensorNoise(l=1e-6, Fe=0.1), seed=4)
    plain = dataclasses.replace(noisy, params=paper.case("eq10").params)
    got, without = noise_array(noisy, 10, False), noise_array(plain, 10, False)
    assert np.array_equal(got[:, 6:], without[:, 6:]) and without[:, :6].all()
    assert np.allclose(got[:, :6] - without[:, :6], np.tile(B, (11, 1)), rtol=0, atol=1e-18)


@pytest.mark.parametrize("name", ["eq10", "eq13", "eq9"])
def test_zero_offsets_are_bit_identical_to_none(sm, paper, name):
    case = dataclasses.replace(paper.case(name), duration=0.1)
    zero = with_offsets(case, ZERO, case.params_name)
    for kernel in ("python", "pinocchio"):
        a, b = run_case(case, sm, kernel=kernel), run_case(zero, sm, kernel=kernel)
        assert a.data.equals(b.data) and a.status == b.status
    va, vb = fast_linear_verdict(case, sm), fast_linear_verdict(zero, sm)
    assert np.array_equal(va.poles, vb.poles)


def test_eq9_with_the_pose_measured_ignores_the_offsets(sm, paper):
    """Eq. 9 reads the pose, not the leg lengths: runs and verdict unchanged (bit for bit)."""
    case = dataclasses.replace(paper.case("eq9"), duration=0.2)
    biased = with_offsets(case, B)
    for kernel in ("python", "pinocchio"):
        assert run_case(case, sm, kernel=kernel).data.equals(run_case(biased, sm, kernel=kernel).data)
    assert np.array_equal(fast_linear_verdict(case, sm).poles, fast_linear_verdict(biased, sm).poles)
    eq9_fk = dataclasses.replace(case, law="eq9_fk")  # the pose estimated from l + b: it moves
    assert not run_case(eq9_fk, sm).data.equals(run_case(with_offsets(eq9_fk, B), sm).data)


# --- the equilibrium moves as predicted -----------------------------------------------------
@pytest.mark.parametrize("leg", [0, 2, 5])
def test_eq10_equilibrium_moves_by_the_first_order_prediction(sm, paper, leg):
    """A bias ``b`` on one leg adds ``Kp b`` to Eq. 10's forces. At rest the plant's
    statics linearized at the unbiased equilibrium ``x*`` (``Dbar*``, ``Gbar*`` with the
    forces there, ``J*``; environment ``dFe = -Ke dx``) give the shift

    ``dx = -[Dbar* (Kp J* - (Kf - Dbar0^-1) Ke) - Gbar* - Ke]^-1 Dbar* Kp b``

    to first order in ``b``; the stability analysis's biased equilibrium (a new nonlinear
    root) agrees to second order (measured 1.9e-5 to 3.0e-5 relative at 0.1 mm), and a 1.5 s
    simulation settles there."""
    case = dataclasses.replace(paper.case("eq10"), params=ACTUAL, params_name="exact")
    b = np.zeros(6)
    b[leg] = 1e-4
    loop0 = ClosedLoop(case, sm)
    X0 = loop0.equilibrium()
    g = loop0.law.gains
    lin = TaskSpaceDynamics(sm).linearize(X0[:6], tau=loop0.control(X0)[0])
    Ke = np.diag(case.environment.linearize(X0[:6], np.zeros(6))[0]) * np.eye(6)
    A = lin.Dbar @ (g.Kp @ lin.J - (g.Kf - g.Dbar_inv) @ Ke) - lin.Gbar - Ke
    predicted = -np.linalg.solve(A, lin.Dbar @ g.Kp @ b)
    biased = with_offsets(case, b)
    X1 = ClosedLoop(biased, sm).equilibrium()
    shift = X1[:6] - X0[:6]
    assert np.abs(predicted).max() > 3e-6
    assert np.abs(shift - predicted).max() <= 1e-3 * np.abs(predicted).max()
    r = run_case(dataclasses.replace(biased, duration=1.5), sm)
    final = r.data[POSE].to_numpy(float)[-1]
    assert r.status == "ok" and np.abs(final - X1[:6]).max() <= 1e-2 * np.abs(shift).max()


def test_eq13_equilibrium_is_the_zero_error_pose_of_the_biased_readings(sm, paper):
    """Eq. 13 with an integral on every axis rests where its error (Eq. 11) vanishes for the
    readings ``l + b``. Its gains are taken at ``x0`` (``J0 = J(x0)``) while the legs move
    about the unbiased rest ``X0`` (``J1 = J(X0)``, pushed 4.8 mm from ``x0``), so to first
    order in ``b``: ``Kx J0^-1 (J1 dx + b) = dFe = -Ke dx``, i.e.
    ``dx = -(Kx J0^-1 J1 + Ke)^-1 Kx J0^-1 b``. What this leaves out is second order: the
    legs' curvature, relative ``|dx| / l`` to the first-order terms (``l``: the shortest leg),
    which bounds the difference (measured 7e-8 relative, the bound 1.2e-5). With ``J1 = J0``
    (``dx = -(Kx + Ke)^-1 Kx J0^-1 b``, per axis) the neglected first-order term is
    ``(Kx J0^-1 J1 + Ke)^-1 Kx (J0^-1 J1 - I) dx``: at most ``max Kx / (Kx + Ke)`` times
    ``||J0^-1 J1 - I||`` relative, plus the second-order part (measured 2.70e-4, the bound
    2.82e-4)."""
    from stewart_pin.model.kinematics import Kinematics
    from stewart_pin.studies.reader import X0 as NOMINAL

    case = paper.case("eq13")  # Table 1 estimates, the literal reading
    loop0, loop1 = ClosedLoop(case, sm), ClosedLoop(with_offsets(case, B), sm)
    X0, X1 = loop0.equilibrium(), loop1.equilibrium()
    shift = X1[:6] - X0[:6]
    kin = Kinematics(sm)
    J0_inv, J1 = loop0.law.gains.J_inv, kin.jacobian(X0[:6])
    assert np.allclose(np.linalg.inv(J0_inv), kin.jacobian(np.asarray(NOMINAL)), rtol=0, atol=1e-12)
    Kx = case.impedance.Kx
    Ke = np.diag(case.environment.linearize(X0[:6], np.zeros(6))[0])
    second_order = np.abs(shift).max() / kin.leg_lengths(X0[:6]).min()
    b = np.asarray(B)
    first_order = -np.linalg.solve(np.diag(Kx) @ J0_inv @ J1 + np.diag(Ke), np.diag(Kx) @ J0_inv @ b)
    assert np.abs(shift - first_order).max() <= second_order * np.abs(first_order).max()
    per_axis = -(Kx / (Kx + Ke)) * (J0_inv @ b)
    jacobian_change = np.max(Kx / (Kx + Ke)) * np.linalg.norm(J0_inv @ J1 - np.eye(6), 2)
    assert np.abs(shift - per_axis).max() <= (jacobian_change + second_order) * np.abs(per_axis).max()


# --- study files -----------------------------------------------------------------------------
MINIMAL = """
[study]
name = "x"
[task]
Fd = [0, 0, -500, 0, 0, 0]
[[case]]
name = "a"
law = "eq10"
params = "biased"
[estimates.biased]
platform_mass = 10.0
leg_length_offsets = {value}
"""


@pytest.mark.parametrize("bad", [(0.0,) * 5, (0.0,) * 5 + (float("nan"),), ("a",) * 6, ((0.0,),) * 6])
def test_parameter_set_refuses_offsets_of_the_wrong_shape_or_type(bad):
    with pytest.raises(ParameterError, match="^parameter leg_length_offsets must be 6 finite offsets in metres$"):
        ACTUAL.replace(leg_length_offsets=bad)


def test_estimates_key_sets_the_offsets():
    study = parse_study(tomllib.loads(MINIMAL.format(value="[1e-4, 0, 0, 0, 0, -2e-5]")), "x.toml")
    assert study.case("a").params.leg_length_offsets == (1e-4, 0.0, 0.0, 0.0, 0.0, -2e-5)
    assert study.resolved["estimates"]["biased"]["leg_length_offsets"] == [1e-4, 0, 0, 0, 0, -2e-5]


@pytest.mark.parametrize("value", ["[1e-4, 0, 0]", "0.001", '["a", 0, 0, 0, 0, 0]',
                                   "[[0, 0, 0], [0, 0, 0]]"])
def test_estimates_key_of_the_wrong_shape_or_type_is_one_error_naming_it(value):
    with pytest.raises(StudyError) as err:
        parse_study(tomllib.loads(MINIMAL.format(value=value)), "x.toml")
    text = str(err.value)
    assert "\n" not in text and "[estimates.biased]" in text and "leg_length_offsets" in text


MC = """
[study]
name = "offsets"
duration = 0.05
[task]
Fd = [0, 0, -500, 0, 0, 0]
[varying_stiffness]
gp_times_fd = 200.0
gi_times_fd = 2000.0
[montecarlo]
trials = 40
seed = 5
laws = ["eq10"]
[montecarlo.errors.leg_length_offsets]
distribution = "normal"
std = 1e-5
truncate = 3.0
"""


def test_montecarlo_kind_draws_six_offsets_into_unit_columns():
    study = parse_montecarlo(tomllib.loads(MC), "offsets.toml")
    draws = [sample_trial(study, i) for i in range(study.trials)]
    cols = pd.DataFrame([d.columns() for d in draws])
    names = [f"err_leg_offset{k}_m" for k in range(1, 7)]
    assert names == [c for c in error_columns() if "leg_offset" in c]
    off = cols[names].to_numpy()
    assert np.abs(off).max() <= 3e-5 and 0.7e-5 < off.std() < 1.3e-5
    assert np.array_equal(np.asarray(draws[3].params.leg_length_offsets), off[3])
    assert not cols.drop(columns=names + ["noise_l_m", "noise_ld_m_per_s", "noise_Fe_N"]).to_numpy().any()
    assert sample_trial(study, 7).columns() == draws[7].columns()  # trial i alone decides


def test_montecarlo_kind_rejects_lognormal():
    data = tomllib.loads(MC)
    data["montecarlo"]["errors"]["leg_length_offsets"] = {"distribution": "lognormal", "sigma": 0.1}
    with pytest.raises(StudyError, match=r"leg_length_offsets.*lognormal"):
        parse_montecarlo(data, "offsets.toml")


def _old_layout(study, trial: int):
    """The draws as the registry made them before ``leg_length_offsets`` existed: 14
    parameters on children 0..13 of the trial's stream, the noise seed on child 14."""
    children = np.random.SeedSequence(study.seed, spawn_key=(trial,)).spawn(15)
    values = {}
    for j, name in enumerate(ERROR_NAMES[:14]):
        dist = study.errors.get(name)
        if dist is not None:
            kind_noise = name.startswith("noise_")
            size = {"base_anchors": 18, "platform_anchors": 18, "platform_com": 3}.get(name, 1)
            values[name] = dist.sample(np.random.default_rng(children[j]), size,
                                       lognormal_offset=0.0 if kind_noise else 1.0)
    return values, int(children[14].generate_state(1)[0])


@pytest.mark.parametrize("path, point", [("full_errors", None), ("robustness/anchor_mass", 2),
                                         ("robustness/noise_levels", 2)])  # point 2: mid noise, leg
def test_existing_studies_draw_what_they_drew(path, point):
    from pathlib import Path

    study = load_montecarlo(Path(study_path("paper")).parent / f"{path}.toml", trials=5, point=point)
    for trial in range(5):
        draw = sample_trial(study, trial)
        values, seed = _old_layout(study, trial)
        assert draw.seed == seed
        for name, v in values.items():
            assert np.array_equal(np.atleast_1d(draw.values[name]).ravel(), v), name
        assert not any(v for k, v in draw.columns().items() if "leg_offset" in k)


def test_boundary_of_the_leg_offset_family():
    study = parse_montecarlo(tomllib.loads(MC), "offsets.toml")
    assert error_family(study) == ("leg offsets", 1e-5)
    mc = pd.DataFrame({"family": "leg offsets", "law": "eq10", "size_m": [1e-6, 1e-5, 1e-4, 1e-3],
                       "share_both": [1.0, 0.99, 0.5, 0.0], "trials": 100})
    assert boundaries(mc).largest_passing_size_m.tolist() == [1e-5]
