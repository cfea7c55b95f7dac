"""Random tasks in Monte Carlo studies (``[montecarlo.vary."KEY"]``, stewart_pin.montecarlo.tasks):
the draws against their distributions (Kolmogorov-Smirnov and moment bounds on thousands of
draws), the streams apart from the model errors', the per-trial reference against the
impedance model's steady force, and one-line errors for bad tables."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from helpers import mc_study_head
from scipy import stats

from stewart_pin.errors import StudyError
from stewart_pin.model.loading import load_model
from stewart_pin.montecarlo import parse_montecarlo, run_trial, sample_trial
from stewart_pin.montecarlo.tasks import sample_tasks, trial_overrides

BASE = mc_study_head("tasks", 1.0) + """
[varying_stiffness]
gp_times_fd = 200.0
gi_times_fd = 2000.0

[montecarlo]
trials = 10
seed = 11
laws = ["eq9"]

[montecarlo.errors.platform_mass]
distribution = "uniform"
low = -0.5
high = 0.5
"""
CONE = """
[montecarlo.vary."task.Fd"]
distribution = "cone"
axis = [1.0, 0.0, -1.0]
cone_deg = 40
magnitude_low = 100
magnitude_high = 1000
torque_std = 5
"""
VARIED = CONE + """
[montecarlo.vary."environment.Ke"]
distribution = "loguniform"
low = 2e4
high = 1e6

[montecarlo.vary."task.start"]
distribution = "normal"
std = [0.002, 0.002, 0.002, 0.01, 0.01, 0.01]
truncate = 3

[montecarlo.vary."impedance.Bx"]
distribution = "uniform"
low = [800.0, 800.0, 800.0, 800.0, 800.0, 800.0]
high = [1200.0, 1200.0, 1200.0, 1200.0, 1200.0, 1200.0]

[montecarlo.vary."varying_stiffness.error_space"]
distribution = "choice"
values = ["leg", "task"]
"""
P_FALSE_ALARM = 1e-6
"""Each statistical check below fails a correct sampler with at most this probability."""


def study(extra: str = VARIED, base: str = BASE):
    return parse_montecarlo(tomllib.loads(base + extra), "tasks.toml")


def draws(n: int, extra: str = VARIED):
    s = study(extra)
    return [sample_tasks(s.varies, s.seed, i) for i in range(n)]


def test_the_cone_is_uniform_over_its_cap_and_the_size_and_torques_follow_their_laws():
    n = 4000
    Fd = np.array([d["task.Fd"] for d in draws(n, CONE)])
    axis = np.array([1.0, 0.0, -1.0]) / math.sqrt(2.0)
    force = np.linalg.norm(Fd[:, :3], axis=1)
    cos_t = Fd[:, :3] @ axis / force
    # uniform on the cap: cos(theta) uniform on [cos 40 deg, 1]; the size uniform on [100, 1000]
    lo = math.cos(math.radians(40.0))
    assert cos_t.min() >= lo - 1e-12
    assert stats.kstest(cos_t, stats.uniform(lo, 1.0 - lo).cdf).pvalue > P_FALSE_ALARM
    assert stats.kstest(force, stats.uniform(100.0, 900.0).cdf).pvalue > P_FALSE_ALARM
    # the azimuth about the axis uniform too
    e1 = np.cross(axis, [1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.cross(axis, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    phi = np.mod(np.arctan2(Fd[:, :3] @ e2, Fd[:, :3] @ e1), 2 * np.pi)
    assert stats.kstest(phi, stats.uniform(0.0, 2 * np.pi).cdf).pvalue > P_FALSE_ALARM
    for k in range(3, 6):
        assert stats.kstest(Fd[:, k], stats.norm(0.0, 5.0).cdf).pvalue > P_FALSE_ALARM


def test_loguniform_normal_uniform_and_choice_follow_their_laws():
    n = 3000
    d = draws(n)
    Ke = np.array([x["environment.Ke"] for x in d])
    assert np.all(Ke == Ke[:, :1])  # a scalar low / high: one draw for every component
    assert stats.kstest(np.log(Ke[:, 0]), stats.uniform(math.log(2e4), math.log(1e6 / 2e4)).cdf).pvalue \
        > P_FALSE_ALARM
    start = np.array([x["task.start"] for x in d]) - np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    std = np.array([0.002, 0.002, 0.002, 0.01, 0.01, 0.01])
    z = start / std
    assert np.abs(z).max() <= 3.0
    truncated = stats.truncnorm(-3.0, 3.0)
    for k in range(6):  # each component on its own, the file's value plus the draw
        assert stats.kstest(z[:, k], truncated.cdf).pvalue > P_FALSE_ALARM
    Bx = np.array([x["impedance.Bx"] for x in d])
    for k in range(6):  # six lows and highs: each component drawn on its own
        assert stats.kstest(Bx[:, k], stats.uniform(800.0, 400.0).cdf).pvalue > P_FALSE_ALARM
    assert abs(np.corrcoef(Bx[:, 0], Bx[:, 1])[0, 1]) < 5.0 / math.sqrt(n)
    share = np.mean([x["varying_stiffness.error_space"] == "leg" for x in d])
    # binomial(n, 1/2): 5.3 standard deviations is a 1e-7 two-sided tail
    assert abs(share - 0.5) <= 5.3 * math.sqrt(0.25 / n)


def test_the_task_streams_leave_the_model_errors_as_they_were():
    plain, varied = study(""), study()
    for i in range(5):
        a, b = sample_trial(plain, i), sample_trial(varied, i)
        assert a.seed == b.seed and a.params == b.params and a.columns() == b.columns()
    # each trial's task depends on the seed and the trial number alone
    again = study()
    assert [sample_tasks(again.varies, again.seed, i) for i in (7, 3)] == \
        [sample_tasks(varied.varies, varied.seed, i) for i in (7, 3)]


def test_a_drawn_value_applies_as_set_would_apply_it():
    s = study()
    values = sample_tasks(s.varies, s.seed, 2)
    from stewart_pin.montecarlo.parsing import trial_cases

    case = trial_cases(s, values)["eq9"]
    assert np.array_equal(case.Fd, values["task.Fd"])
    assert np.array_equal(np.diag(np.asarray(case.environment.Ke)) if np.ndim(case.environment.Ke) == 2
                          else case.environment.Ke, values["environment.Ke"])
    assert all("=" in o for o in trial_overrides(values))


@pytest.mark.slow
def test_each_trial_has_its_own_reference_at_the_impedance_models_force():
    """With the exact model and Eq. 9 the run is its reference (0 % to rounding); the reference's final
    wrench is Eq. 4's steady force ``Ke (Kx + Ke)^-1 Fd`` of the trial's own task."""
    text = BASE.replace("[montecarlo.errors.platform_mass]\ndistribution = \"uniform\"\nlow = -0.5\nhigh = 0.5\n", "")
    s = parse_montecarlo(tomllib.loads(text + CONE + """
[montecarlo.vary."environment.Ke"]
distribution = "loguniform"
low = 5e4
high = 2e5
"""), "tasks.toml")
    sm = load_model()
    Kx = 5000.0
    for trial in (0, 1):
        row = run_trial(s, trial, sm)["rows"][0]
        assert row["status"] == "ok", row["reason"]
        # the trial's Eq. 9 believes the actual parameters rebuilt into a model: rounding only
        assert row["final_to_reference_pct"] < 1e-9
        Fd = np.array([row[f"vary_task_Fd_{a}_{'N' if k < 3 else 'Nm'}"]
                       for k, a in enumerate(("x", "y", "z", "rx", "ry", "rz"))])
        Ke = row["vary_environment_Ke_x_N_per_m"]
        expected = Ke / (Kx + Ke) * Fd[:3]
        final = np.array([row[f"reference_final_Fe_{a}_N"] for a in "xyz"])
        assert np.linalg.norm(final - expected) <= 0.01 * np.linalg.norm(expected)


@pytest.mark.parametrize("table, message", [
    ('[montecarlo.vary."task.nope"]\ndistribution = "uniform"\nlow = 0\nhigh = 1\n', "'task.nope' cannot be drawn"),
    ('[montecarlo.vary."environment.Ke"]\ndistribution = "cone"\n', "\"cone\" applies to \"task.Fd\" only"),
    ('[montecarlo.vary."environment.Ke"]\ndistribution = "uniform"\nlow = 2\nhigh = 1\n', "low must be below high"),
    ('[montecarlo.vary."environment.Ke"]\ndistribution = "loguniform"\nlow = 0\nhigh = 1\n',
     "low must be a positive number"),
    ('[montecarlo.vary."environment.kind"]\ndistribution = "uniform"\nlow = 0\nhigh = 1\n', "is a label"),
    ('[montecarlo.vary."environment.Ke"]\ndistribution = "normal"\nsigma = 1\n', "unknown key 'sigma'"),
    ('[montecarlo.vary."environment.Ke"]\ndistribution = "uniform"\nlow = -2\nhigh = -1\n',
     "outside its domain (environment.Ke > 0)"),
    ('[montecarlo.vary."environment.kind"]\ndistribution = "choice"\nvalues = ["rubber"]\n',
     "[montecarlo.vary] (trial 0 draws"),
])
def test_a_bad_vary_table_is_one_error_line(table, message):
    with pytest.raises(StudyError) as err:
        study(table)
    text = str(err.value)
    assert "\n" not in text and message in text, text


@pytest.mark.parametrize("name, sign", [("tasks_push_up", -1.0), ("tasks_press_down", 1.0)])
def test_the_shipped_random_task_studies_load_with_their_stated_tasks(name, sign):
    from stewart_pin.montecarlo import load_montecarlo
    from stewart_pin.studies.reader import study_path

    s = load_montecarlo(study_path(name))
    varies = {v.key: v for v in s.varies}
    assert set(varies) == {"task.Fd", "task.start", "environment.Ke"}
    cone = varies["task.Fd"].params
    assert cone["axis"] == [0.0, 0.0, sign] and cone["cone_deg"] == 60.0
    assert (cone["magnitude_low"], cone["magnitude_high"], cone["torque_std"]) == (100.0, 1000.0, 5.0)
    assert {"platform_mass", "upper_leg_mass", "lower_leg_mass", "base_anchors", "platform_anchors"} == set(s.errors)
    Fd = np.array([sample_tasks(s.varies, s.seed, i)["task.Fd"] for i in range(200)])
    assert np.all(sign * Fd[:, 2] >= 0.5 * np.linalg.norm(Fd[:, :3], axis=1) - 1e-9)  # within 60 deg


@pytest.mark.slow
def test_the_findings_judge_each_trial_against_its_own_reference(tmp_path):
    """The share is the rule's (stable, ended ok, within 1 % of the trial's own reference),
    recomputed here from the raw columns; the laws believing a platform 50 % heavier settle
    away from Eq. 4's force in every trial, and the failures are listed with their task."""
    import pandas as pd
    from helpers import run

    text = BASE.replace('laws = ["eq9"]', 'laws = ["eq9", "eq10"]').replace("trials = 10", "trials = 3")
    text = text.replace('distribution = "uniform"\nlow = -0.5\nhigh = 0.5', 'distribution = "fixed"\nvalue = 0.5')
    study = tmp_path / "tasks.toml"
    study.write_text(text + CONE)
    proc = run("montecarlo", study, "--out", tmp_path / "mc", "--workers", "1", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    proc = run("robustness", "--montecarlo", tmp_path / "mc", "--out", tmp_path / "f", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "share_floor_above_1pct" in proc.stdout and "eq10" in proc.stdout  # the shares, printed
    trials = pd.read_csv(tmp_path / "mc" / "trials.csv")
    summary = pd.read_csv(tmp_path / "f" / "tasks.csv").set_index("law")
    for law, g in trials.groupby("law"):
        holds = (g.linear_stable.astype(bool) & (g.status == "ok") & (g.final_to_reference_pct <= 1.0)).mean()
        assert summary.loc[law, "share_holds"] == holds
    eq10 = trials[trials.law == "eq10"]
    assert (eq10.final_to_reference_pct > 1.0).all()
    assert summary.loc["eq10", "share_holds"] == 0.0 and "trial 0" in summary.loc["eq10", "worst_failures"]
    # only a mass is wrong: no leg-sensing law has a floor, every trial is a law's to hold
    per_trial = pd.read_csv(tmp_path / "f" / "task_trials.csv")
    assert (per_trial.floor_pct < 1e-9).all()
    assert (summary.share_floor_above_1pct == 0.0).all()
    assert (summary.share_holds_floor_below_1pct == summary.share_holds).all()
    assert (summary.holds_floor_above_1pct == 0).all()
    assert summary.loc["eq10", "fails_floor_below_1pct"] == 3
    assert "## Random tasks" in (tmp_path / "f" / "findings.md").read_text()
    assert (tmp_path / "f" / "tasks.png").stat().st_size > 0
    assert (tmp_path / "f" / "floor.png").stat().st_size > 0


def test_a_monte_carlo_study_takes_the_integral_baselines_rho_and_may_draw_it():
    text = BASE.replace('laws = ["eq9"]', 'laws = ["eq10_integral"]') + "\n[integral]\nrho = 2.0\n"
    s = parse_montecarlo(tomllib.loads(text), "tasks.toml")
    assert s.cases["eq10_integral"].integral.rho == 2.0
    varied = parse_montecarlo(tomllib.loads(text + """
[montecarlo.vary."integral.rho"]
distribution = "uniform"
low = 0.5
high = 3.0
"""), "tasks.toml")
    from stewart_pin.montecarlo.parsing import trial_cases

    values = sample_tasks(varied.varies, varied.seed, 4)
    assert 0.5 <= values["integral.rho"] <= 3.0
    assert trial_cases(varied, values)["eq10_integral"].integral.rho == values["integral.rho"]
