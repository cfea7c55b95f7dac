"""Sensors and actuators: force bias, force low-pass, encoder quantization, delay,
saturation and lag (``[sensing]``, ``[actuation]``).

Checked against what can be derived: the steady state of Eq. 9 exact against the paper's
spring with a biased force reading (Eq. 4 at rest with ``Fe + b``, solved by hand), a
unity-gain filter that leaves that final force, the definitions of the delay, saturation
and lag sample by sample (the applied forces against the commanded ones of the same run),
the delay's and the filter's states in the linear loop (the discrete loop's poles against
python-control's feedback of the plant with ``z^-N`` and a filter built here from its
difference equation), the Python loop against the compiled kernels with every key on, a
run resumed from its signal state against the run in one piece, and one-line errors.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from stewart_pin.columns import APPLIED_FORCES, COLUMNS, LEG_FORCES, MEASURED_WRENCH, POSE, TWIST, WRENCH
from stewart_pin.control.sensing import SensingSettings, SensorNoise, Sensors, quantize
from stewart_pin.errors import StewartPinError, StudyError
from stewart_pin.simulation.actuation import ActuationSettings, effort_limits
from stewart_pin.simulation.case import simulate
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, parse_study, read_toml, study_path

BIAS = (3.0, -2.0, 20.0, 0.4, -0.3, 0.2)
"""A force-sensor bias (N, N m)."""


@pytest.fixture(scope="module")
def paper():
    return load_study(study_path("paper"))


def _with(case, duration=None, **keys):
    sens = {k: v for k, v in keys.items() if k in SensingSettings.__dataclass_fields__}
    act = {k: v for k, v in keys.items() if k in ActuationSettings.__dataclass_fields__}
    return dataclasses.replace(case, duration=case.duration if duration is None else duration,
                               sensing=SensingSettings(**sens), actuation=ActuationSettings(**act))


def _eq9_rest_force(case, sm, bias):
    """The final wrench of Eq. 9 with the exact model against a spring ``Fe = -Ke (x - xe)``
    (the case's, diagonal) when it reads ``Fe + b``, derived from the law and the plant at rest.

    The law commands ``D tau = M a + G - (Fe + b)`` with ``Mx a = Fe + b - Fd - Kx d``
    (Eq. 9 and Eq. 4, ``d = x - x0``); the plant at rest has ``D tau + Fe = G``. So ``M a =
    b`` and ``(Kx + Ke) d = Ke e - Fd + (I - Mx M^-1) b`` with ``e = xe - x0``: the bias is
    read as a force (``b``) and compensated as one (``-Mx M^-1 b``), ``M`` at the rest pose
    (solved by fixed point, ``M`` changes little over ``d``); ``Fe = -Ke (d - e)``.
    """
    from stewart_pin.model.dynamics import TaskSpaceDynamics

    dyn = TaskSpaceDynamics(sm)
    Ke, Kx = np.asarray(case.environment.Ke, float), np.asarray(case.impedance.Kx, float)
    Mx = np.asarray(case.impedance.Mx, float)
    x0 = dyn.kin.x0
    e = np.asarray(case.environment.xe, float) - x0
    b = np.asarray(bias, float)
    d = np.zeros(6)
    for _ in range(20):
        rhs = Ke * e - np.asarray(case.Fd, float) + b - Mx * np.linalg.solve(dyn.mass_matrix(x0 + d), b)
        d = rhs / (Kx + Ke)
    return -Ke * (d - e)


# --- the steady state -----------------------------------------------------------------------
def test_a_biased_reading_settles_where_the_law_and_the_plant_rest(sm, paper):
    """Eq. 9 exact with a bias ``b``: the final contact wrench is the rest derived by hand
    from the law and the plant's statics (:func:`_eq9_rest_force`, all six axes), not the
    unbiased one; the measured column is the true wrench plus ``b``."""
    case = paper.case("reference")  # Eq. 9 with the exact model
    biased = run_case(_with(case, 3.0, force_bias=BIAS), sm)
    plain = run_case(_with(case, 3.0), sm)
    assert biased.status == plain.status == "ok"
    want, want0 = _eq9_rest_force(case, sm, BIAS), _eq9_rest_force(case, sm, np.zeros(6))
    got = biased.data[WRENCH].to_numpy()[-1]
    scale = np.abs(want).max()
    assert np.abs(got - want).max() <= 1e-6 * scale, got - want
    assert np.abs(want - want0).max() > 1e-2 * scale  # the bias matters
    assert np.abs(plain.data[WRENCH].to_numpy()[-1] - want0).max() <= 1e-6 * scale
    assert list(plain.data.columns) == COLUMNS  # no model on: the table is unchanged
    Fm = biased.data[MEASURED_WRENCH].to_numpy()
    assert np.allclose(Fm - biased.data[WRENCH].to_numpy(), BIAS, rtol=0, atol=1e-9)


def test_a_unity_gain_low_pass_leaves_the_final_force(sm, paper):
    """A first-order low-pass has unity gain at rest: the final force is the unfiltered
    run's (and Eq. 4's rest), while the transient differs."""
    case = paper.case("reference")
    filtered = run_case(_with(case, 3.0, force_cutoff_hz=100.0), sm)
    plain = run_case(_with(case, 3.0), sm)
    assert filtered.status == "ok"
    a, b = (r.data[WRENCH].to_numpy() for r in (filtered, plain))
    scale = np.abs(b[-1]).max()
    assert np.abs(a[-1] - b[-1]).max() <= 1e-6 * scale
    assert np.abs(a[-1] - _eq9_rest_force(case, sm, np.zeros(6))).max() <= 1e-6 * scale
    assert np.abs(a - b).max() > 1e-3 * scale  # the filter changes the transient


def test_the_low_pass_is_its_difference_equation():
    """``f_k = a f_{k-1} + (1 - a) r_k``, ``a = exp(-2 pi f_c T)``, starting at rest at
    ``r_0``: the sensor's output against the recursion written here."""
    T, fc = 1e-3, 80.0
    a = np.exp(-2 * np.pi * fc * T)
    rng = np.random.default_rng(1)
    r = rng.normal(0.0, 10.0, (20, 6))
    s = Sensors(sensing=SensingSettings(force_cutoff_hz=fc), period=T)
    z = np.zeros(6)
    f = r[0]
    for k in range(20):
        f = a * f + (1 - a) * r[k]
        got = s.measure(0.0, z, z, r[k], z, z).Fe
        assert np.allclose(got, f, rtol=1e-14, atol=1e-12)


def test_encoder_quantization_reads_whole_steps():
    l = np.array([0.61234, 0.70001, 0.655049, 0.655051, 0.6, 0.65])
    q = 1e-4
    got = Sensors(sensing=SensingSettings(encoder_resolution=q)).measure(
        0.0, l, np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)).l
    assert np.all(np.abs(got - l) <= q / 2 + 1e-15)
    assert np.allclose(got / q, np.round(got / q), rtol=0, atol=1e-9)
    assert np.array_equal(quantize(l, 0.0), l)


# --- delay, saturation, lag: the applied forces against the commanded ones -------------------
def test_delay_saturation_and_lag_by_their_definitions(sm, paper):
    N, lag, T = 2, 4e-3, paper.case("eq10").period
    case = _with(paper.case("eq10"), 0.05, delay_samples=N, saturate=True, lag_s=lag)
    r = simulate(case, sm)
    u = r.data[LEG_FORCES].to_numpy()
    applied = r.data[APPLIED_FORCES].to_numpy()
    limits = effort_limits(sm)
    v = np.vstack([np.tile(u[0], (N, 1)), u[:-N]])  # u_{k-N}, u_0 before
    s = np.clip(v, -limits, limits)
    a = np.exp(-T / lag)
    want = np.empty_like(s)
    prev = s[0]
    for k in range(len(s)):
        prev = want[k] = a * prev + (1 - a) * s[k]
    assert np.allclose(applied, want, rtol=1e-13, atol=1e-9)


def test_saturation_clips_at_the_effort_limits(sm, paper):
    """A desired force beyond what the legs can give: the applied forces stay within the
    model's effort limits while the commanded ones exceed them."""
    case = dataclasses.replace(_with(paper.case("eq10"), 0.02, saturate=True), Fd=np.array([0, 0, -6e4, 0, 0, 0.0]))
    r = simulate(case, sm)
    limits = effort_limits(sm)
    u, applied = r.data[LEG_FORCES].to_numpy(), r.data[APPLIED_FORCES].to_numpy()
    assert np.abs(u).max() > limits.max()
    assert np.all(np.abs(applied) <= limits + 1e-9)
    assert np.allclose(applied, np.clip(u, -limits, limits), rtol=0, atol=1e-9)


# --- the linear loop -------------------------------------------------------------------------
def _independent_discrete_loop(loop, T, N, fc):
    """The discrete loop built with python-control from parts: the plant (zero-order hold),
    ``z^-N`` on every leg force (``ct.tf``), the filter ``(1 - a) z / (z - a)`` on each
    wrench channel, closed by ``ct.feedback`` with the law (positive feedback)."""
    import control as ct

    X = loop.equilibrium_within_reach()
    tau, _, _ = loop.control(X)
    plant = ct.sample_system(loop.plant_ss(X, tau), T, method="zoh")
    delay = ct.tf([1.0], [1.0] + [0.0] * N, T) if N else ct.tf([1.0], [1.0], T)
    legs = ct.append(*[ct.tf2ss(delay)] * 6)
    a = np.exp(-2 * np.pi * fc * T)
    filt = ct.tf2ss(ct.tf([1 - a, 0.0], [1.0, -a], T))
    through = ct.ss(np.zeros((0, 0)), np.zeros((0, 24)), np.zeros((24, 0)), np.eye(24), T)
    outs = ct.append(through, *[filt] * 6)
    forward = ct.series(legs, plant, outs)
    closed = ct.feedback(forward, loop.law.linearize(loop.operating_point(X), T), sign=1)
    return np.linalg.eigvals(np.asarray(closed.A))


def _match(a, b):
    """The largest distance of a pole of ``a`` to its nearest in ``b`` and back."""
    d = np.abs(a[:, None] - b[None, :])
    return max(d.min(axis=1).max(), d.min(axis=0).max())


@pytest.mark.parametrize("N", [1, 2])
def test_the_delay_and_filter_states_of_the_discrete_loop(sm, paper, N):
    """The numpy loop (:func:`loop_matrices`) and python-control's (``interconnect``) with
    ``6 N`` delay and 6 filter states have the poles of the loop put together here with
    ``z^-N`` and the filter's transfer function; the delay moves the poles."""
    from stewart_pin.analysis.linear_fast import loop_matrices
    from stewart_pin.analysis.stability import ClosedLoop

    fc = 200.0
    case = _with(paper.case("eq10"), delay_samples=N, force_cutoff_hz=fc)
    loop = ClosedLoop(case, sm)
    T = case.period
    _, disc = loop_matrices(loop)
    lin = loop.linearize()
    n_plain = loop_matrices(ClosedLoop(_with(paper.case("eq10")), sm))[1].shape[0]
    assert disc.shape[0] == n_plain + 6 * N + 6
    assert lin.discrete.A.shape == disc.shape
    want = _independent_discrete_loop(loop, T, N, fc)
    assert want.size == disc.shape[0]
    z_fast, z_ct = np.linalg.eigvals(disc), np.linalg.eigvals(np.asarray(lin.discrete.A))
    assert _match(z_fast, want) <= 1e-6 and _match(z_ct, want) <= 1e-6
    plain = np.linalg.eigvals(loop_matrices(ClosedLoop(_with(paper.case("eq10")), sm))[1])
    assert np.abs(np.abs(z_fast).max() - np.abs(plain).max()) > 1e-4


def test_the_lag_states_of_the_continuous_and_discrete_loops(sm, paper):
    """A lag of ``T_a``: 6 more states in both loops, the continuous one with the poles of
    the plant's loop in series with ``1 / (T_a s + 1)`` put together with python-control."""
    import control as ct

    from stewart_pin.analysis.linear_fast import loop_matrices
    from stewart_pin.analysis.stability import ClosedLoop

    lag = 2e-3
    case = _with(paper.case("eq10"), lag_s=lag)
    loop = ClosedLoop(case, sm)
    cont, disc = loop_matrices(loop)
    X = loop.equilibrium_within_reach()
    tau, _, _ = loop.control(X)
    legs = ct.append(*[ct.tf2ss(ct.tf([1.0], [lag, 1.0]))] * 6)
    law = loop.law.linearize(loop.operating_point(X), None)
    closed = ct.feedback(ct.series(legs, loop.plant_ss(X, tau)), law, sign=1)
    want = np.linalg.eigvals(np.asarray(closed.A))
    got = np.linalg.eigvals(cont)
    assert got.size == want.size
    assert _match(got, want) <= 1e-6 * np.abs(want).max()
    assert disc.shape[0] == cont.shape[0]


# --- the compiled kernels and the resume --------------------------------------------------
EVERY_KEY = dict(force_bias=BIAS, force_cutoff_hz=150.0, encoder_resolution=1e-6, delay_samples=2,
                 saturate=True, lag_s=3e-3)


@pytest.mark.parametrize("law", ["eq9", "eq10", "eq13"])
def test_compiled_kernels_agree_with_python_with_every_key_on(sm, paper, law):
    case = dataclasses.replace(_with(paper.case(law), 0.1, **EVERY_KEY),
                               noise=SensorNoise(l=1e-7, ld=1e-6, Fe=0.5))
    ref = simulate(case, sm)
    assert ref.status == "ok" and list(ref.data.columns[-12:]) == MEASURED_WRENCH + APPLIED_FORCES
    for kernel in ("pinocchio", "taskspace"):
        got = run_case(case, sm, kernel=kernel)
        assert (got.status, got.reason) == (ref.status, ref.reason)
        assert list(got.data.columns) == list(ref.data.columns)
        a, b = got.data.to_numpy(), ref.data.to_numpy()
        scale = np.abs(b).max(axis=0) + 1e-12
        assert np.all(np.abs(a - b) <= 1e-7 * scale), (kernel, np.abs(a - b).max(axis=0))
        for name in ("force_filter", "delay_line", "lag"):
            x, y = getattr(got.signals, name), getattr(ref.signals, name)
            assert np.allclose(x, y, rtol=1e-7, atol=1e-7), name


@pytest.mark.parametrize("kernel", ["python", "pinocchio"])
def test_a_run_resumed_from_its_signal_state_continues_exactly(sm, paper, kernel):
    """Run 40 samples, then resume the last one from its pose, twist and signal state
    (filter, delay line, lag) for 40 more: the rows of a run of 80 samples."""
    keys = dict(force_cutoff_hz=150.0, delay_samples=2, lag_s=3e-3, force_bias=BIAS)
    whole = run_case(_with(paper.case("eq10"), 0.08, **keys), sm, kernel=kernel)
    first = run_case(_with(paper.case("eq10"), 0.04, **keys), sm, kernel=kernel)
    last = first.data.iloc[-1]
    y0 = np.r_[last[POSE].to_numpy(), last[TWIST].to_numpy()]
    rest = run_case(_with(paper.case("eq10"), 0.04, **keys), sm, kernel=kernel, y0=y0,
                    signals0=first.signals)
    a = rest.data.drop(columns="t_s").to_numpy()
    b = whole.data.drop(columns="t_s").to_numpy()[40:]
    scale = np.abs(b).max(axis=0) + 1e-12
    assert np.all(np.abs(a - b) <= 1e-9 * scale)


# --- bad keys --------------------------------------------------------------------------------
@pytest.mark.parametrize("section, key, value, text", [
    ("sensing", "force_cutoff_hz", 600.0, "force_cutoff_hz must be from 0 (no filter) to the Nyquist rate 500 Hz"),
    ("sensing", "delay_samples", 1.5, "delay_samples must be an integer >= 0, got 1.5"),
    ("sensing", "delay_samples", -1, "delay_samples must be an integer >= 0, got -1"),
    ("sensing", "force_bias", [1.0, 2.0, 3.0, 4.0, 5.0], "force_bias must be 6 numbers"),
    ("sensing", "encoder_resolution", -1e-6, "encoder_resolution must be a non-negative number (m)"),
    ("actuation", "lag_s", -0.01, "lag_s must be a non-negative number (s)"),
    ("actuation", "saturate", 1, "saturate must be true or false"),
    ("actuation", "lag", 0.01, "lag"),
])
def test_bad_sensing_and_actuation_keys_are_one_line_errors(section, key, value, text):
    data, _ = read_toml(study_path("paper"))
    data.setdefault(section, {})[key] = value
    with pytest.raises(StudyError) as err:
        parse_study(data)
    msg = str(err.value)
    assert text in msg and "\n" not in msg and f"[{section}]" in msg


def test_a_case_refuses_a_cutoff_above_the_nyquist_rate(paper):
    with pytest.raises(StewartPinError, match="Nyquist rate 500 Hz"):
        _with(paper.case("eq9"), force_cutoff_hz=501.0)


def test_a_delay_needs_a_sampled_control(paper):
    with pytest.raises(StewartPinError, match="delay_samples needs a sampled control"):
        dataclasses.replace(_with(paper.case("eq9"), delay_samples=1), control_rate=None)


def test_sensing_keys_are_recorded_only_when_given(paper):
    assert "force_bias" not in paper.resolved["sensing"] and "actuation" not in paper.resolved
    data, _ = read_toml(study_path("paper"))
    data["sensing"] = {"force_cutoff_hz": 100.0}
    data["actuation"] = {"lag_s": 1e-3}
    study = parse_study(data)
    assert study.resolved["sensing"]["force_cutoff_hz"] == 100.0
    assert study.resolved["actuation"] == {"saturate": False, "lag_s": 1e-3}
    case = study.case("eq9")
    assert case.sensing.force_cutoff_hz == 100.0 and case.actuation.lag_s == 1e-3


# --- Monte Carlo: the sensing keys drawn per trial ----------------------------------------
def _mc(extra: str):
    import tomllib

    from helpers import mc_study_head

    from stewart_pin.montecarlo import parse_montecarlo

    base = mc_study_head("sensing_tasks", 0.05) + """
[montecarlo]
trials = 4
seed = 5
laws = ["eq9", "eq10"]
"""
    return parse_montecarlo(tomllib.loads(base + extra), "sensing_tasks.toml")


SENSING_VARY = """
[montecarlo.vary."sensing.force_cutoff_hz"]
distribution = "loguniform"
low = 50.0
high = 500.0

[montecarlo.vary."sensing.delay_samples"]
distribution = "choice"
values = [0, 1, 2]

[montecarlo.vary."sensing.force_bias"]
distribution = "uniform"
low = [-5.0, -5.0, -5.0, 0.0, 0.0, 0.0]
high = [5.0, 5.0, 5.0, 0.1, 0.1, 0.1]
"""


def test_a_trial_draws_the_sensing_keys_and_its_reference_senses_exactly():
    from stewart_pin.montecarlo.parsing import trial_cases
    from stewart_pin.montecarlo.tasks import sample_tasks
    from stewart_pin.montecarlo.trial import _reference_of

    s = _mc(SENSING_VARY)
    for trial in range(4):
        values = sample_tasks(s.varies, s.seed, trial)
        assert 50.0 <= values["sensing.force_cutoff_hz"] <= 500.0 and values["sensing.delay_samples"] in (0, 1, 2)
        cases = trial_cases(s, values)
        for case in cases.values():
            assert case.sensing.force_cutoff_hz == values["sensing.force_cutoff_hz"]
            assert case.sensing.delay_samples == values["sensing.delay_samples"]
            assert case.sensing.force_bias == tuple(values["sensing.force_bias"])
        ref = _reference_of(cases)
        assert not ref.signals_on and ref.law == "eq9" and ref.params is None


@pytest.mark.parametrize("table, text", [
    ('[montecarlo.vary."sensing.force_cutoff_hz"]\ndistribution = "uniform"\nlow = 10.0\nhigh = 600.0\n',
     "force_cutoff_hz must be at most the Nyquist rate 500 Hz"),
    ('[montecarlo.vary."sensing.delay_samples"]\ndistribution = "uniform"\nlow = 0.0\nhigh = 2.0\n',
     "delay_samples takes whole numbers >= 0"),
    ('[montecarlo.vary."sensing.delay_samples"]\ndistribution = "choice"\nvalues = [0, 1.5]\n',
     "delay_samples takes whole numbers >= 0"),
    ('[montecarlo.vary."actuation.lag_s"]\ndistribution = "normal"\nstd = 0.001\n', "lag_s must stay >= 0"),
    ('[montecarlo.vary."sensing.encoder_resolution"]\ndistribution = "uniform"\nlow = -1e-6\nhigh = 1e-6\n',
     "encoder_resolution must be >= 0"),
])
def test_a_sensing_draw_outside_its_domain_is_refused_when_the_file_is_read(table, text):
    with pytest.raises(StudyError) as err:
        _mc("\n" + table)
    assert text in str(err.value) and "\n" not in str(err.value)


def test_outputs_page_lists_the_signal_columns_in_order():
    """docs/outputs.md's second time-series table names :data:`SIGNAL_COLUMNS`, in order."""
    import re
    from pathlib import Path

    from stewart_pin.columns import SIGNAL_COLUMNS

    text = (Path(__file__).resolve().parents[1] / "docs" / "outputs.md").read_text()
    table = text.split("has twelve more\ncolumns after these")[1].split("\n\n")[1]
    names = [n for line in table.splitlines()[2:] for n in re.findall(r"`([^`]+)`", line.split("|")[1])]
    assert names == SIGNAL_COLUMNS


@pytest.mark.parametrize("command", ["simulate", "stability"])
def test_a_bad_sensing_key_on_the_command_line_is_one_line_exit_1(capsys, tmp_path, command):
    from helpers import assert_one_line_error, run_in_process

    proc = run_in_process(capsys, command, study_path("contact/sensing"), "--out", tmp_path / "out",
                          "--set", "sensing.delay_samples=0.5")
    assert_one_line_error(proc, "[sensing]", "delay_samples")
    assert not (tmp_path / "out").exists()
