"""Monte Carlo studies: streams, sampling, determinism across backends, resume after
SIGKILL, failure isolation, outputs, and every bad study file through the command line.

The studies are tiny (a few trials of 0.05-0.1 s) so that the whole file runs in about a
minute on two cores.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import assert_one_line_error, run

from stewart_pin.cli.main import main as cli_main
from stewart_pin.errors import StudyError
from stewart_pin.model.parameters import ACTUAL
from stewart_pin.montecarlo import (
    ERROR_NAMES,
    RUN_OK,
    SUMMARY_METRICS,
    error_columns,
    load_montecarlo,
    parse_montecarlo,
    run_montecarlo,
    sample_trial,
    trial_columns,
    trial_seed_sequence,
)
from stewart_pin.montecarlo.error_parameters import Distribution
from stewart_pin.studies.reader import load_study, study_path

REPO = Path(__file__).resolve().parents[1]

COMMON = """
[study]
name = "{name}"
duration = {duration}
dt = 0.001

[task]
Fd = [0, 0, -500, 0, 0, 0]

[varying_stiffness]
gp_times_fd = {gp}
gi_times_fd = 1000.0
"""

TINY = COMMON + """
[montecarlo]
trials = {trials}
seed = 11
laws = {laws}
chunk_size = {chunk}

[montecarlo.errors.platform_mass]
distribution = "uniform"
low = -0.5
high = 0.5

[montecarlo.errors.lower_leg_mass]
distribution = "normal"
std = 0.1
truncate = 3.0

[montecarlo.errors.upper_leg_inertia]
distribution = "lognormal"
sigma = 0.2
"""


def tiny(tmp_path: Path, name="tiny", trials=5, duration=0.05, laws='["eq9", "eq10", "eq13"]',
         chunk=2, gp=100.0) -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(TINY.format(name=name, trials=trials, duration=duration, laws=laws,
                                chunk=chunk, gp=gp))
    return path


def rows(out: Path) -> pd.DataFrame:
    """``trials.parquet`` without the one column that differs between runs (wall time)."""
    return pd.read_parquet(out / "trials.parquet").drop(columns="wall_time_s")


# --- streams and sampling (no simulation) ----------------------------------------------------

def test_trial_stream_is_the_ith_spawned_child():
    children = np.random.SeedSequence(1234).spawn(7)
    for i, child in enumerate(children):
        mine = trial_seed_sequence(1234, i)
        assert mine.spawn_key == child.spawn_key == (i,)
        assert np.array_equal(mine.generate_state(8), child.generate_state(8))


SAMPLING = COMMON.format(name="sampling", duration=0.05, gp=100.0) + """
[montecarlo]
trials = 300
seed = 3

[montecarlo.errors.platform_mass]
distribution = "uniform"
low = -0.4
high = 0.2

[montecarlo.errors.upper_leg_mass]
distribution = "normal"
mean = 0.1
std = 0.2
truncate = 2.0

[montecarlo.errors.lower_leg_mass]
distribution = "fixed"
value = -0.25

[montecarlo.errors.platform_inertia]
distribution = "lognormal"
sigma = 0.3

[montecarlo.errors.platform_com]
distribution = "normal"
std = 0.01

[montecarlo.errors.base_anchors]
distribution = "uniform"
low = -0.002
high = 0.002

[montecarlo.errors.noise_Fe]
distribution = "fixed"
value = 0.5

[montecarlo.errors.noise_l]
distribution = "lognormal"
sigma = 0.5
mu = -11.0
"""


FALSE_ALARM = 1e-6
"""Probability that a statistical check of the draws fails although they follow the study."""


def _assert_normal(y, mu: float, sigma: float) -> None:
    """``y`` (n draws) against N(mu, sigma), each check two-sided at FALSE_ALARM / 3: the mean
    (``|mean - mu| <= z sigma / sqrt(n)``, z the normal quantile), the variance
    (``(n - 1) s^2 / sigma^2`` inside the chi-square interval with n - 1 degrees of freedom)
    and the median (the count below ``mu`` inside the Binomial(n, 1/2) interval)."""
    from scipy import stats

    y = np.asarray(y, float)
    n, a = y.size, FALSE_ALARM / 3
    assert abs(y.mean() - mu) <= stats.norm.ppf(1 - a / 2) * sigma / np.sqrt(n), y.mean()
    q = (n - 1) * y.var(ddof=1) / sigma**2
    assert stats.chi2.ppf(a / 2, n - 1) <= q <= stats.chi2.ppf(1 - a / 2, n - 1), np.sqrt(q / (n - 1)) * sigma
    lo, hi = stats.binom.interval(1 - a, n, 0.5)
    assert lo <= (y < mu).sum() <= hi, (y < mu).sum()


def test_sampling_follows_the_distributions_and_applies_the_errors():
    study = parse_montecarlo(tomllib.loads(SAMPLING), "sampling.toml")
    draws = [sample_trial(study, i) for i in range(study.trials)]
    cols = pd.DataFrame([d.columns() for d in draws])
    assert list(cols.columns) == error_columns()
    pm = cols["err_platform_mass"]
    assert pm.between(-0.4, 0.2).all() and pm.std() > 0.1
    ul = cols["err_upper_leg_mass"]
    assert ul.between(0.1 - 2 * 0.2, 0.1 + 2 * 0.2).all() and abs(ul.mean() - 0.1) < 0.05
    assert (cols["err_lower_leg_mass"] == -0.25).all()
    # lognormal: log(1 + e) ~ N(0, 0.3) for an inertia, log(noise) ~ N(-11, 0.5)
    _assert_normal(np.log1p(cols["err_platform_inertia"]), mu=0.0, sigma=0.3)
    _assert_normal(np.log(cols["noise_l_m"]), mu=-11.0, sigma=0.5)
    # 300 draws bound sigma to about +/- 20 % at this false-alarm rate; the distribution
    # itself, with 200 000 draws, to +/- 1 %
    big = Distribution("lognormal", sigma=0.3, mu=0.2)
    _assert_normal(np.log1p(big.sample(np.random.default_rng(8), 200_000)), mu=0.2, sigma=0.3)
    _assert_normal(np.log(big.sample(np.random.default_rng(9), 200_000, lognormal_offset=0.0)), mu=0.2, sigma=0.3)
    with pytest.raises(AssertionError):  # a sigma 2 % off is told apart
        _assert_normal(np.log1p(big.sample(np.random.default_rng(8), 200_000)), mu=0.2, sigma=0.306)
    com = cols[["err_platform_com_x_m", "err_platform_com_y_m", "err_platform_com_z_m"]]
    assert com.std().between(0.007, 0.013).all()
    anchors = cols[[f"err_base_anchor{k}_{c}_m" for k in range(1, 7) for c in "xyz"]]
    assert anchors.abs().max().max() <= 0.002 and anchors.std().min() > 0.0005
    assert (cols[[f"err_platform_anchor{k}_{c}_m" for k in range(1, 7) for c in "xyz"]] == 0).all().all()
    assert (cols["err_upper_leg_com_m"] == 0).all()  # not listed: exact
    assert (cols["noise_Fe_N"] == 0.5).all() and (cols["noise_ld_m_per_s"] == 0).all()
    assert (cols["noise_l_m"] > 0).all()
    d = draws[0]
    assert d.params.platform_mass == pytest.approx(ACTUAL.platform_mass * (1 + cols["err_platform_mass"][0]))
    assert d.params.lower_leg_mass == pytest.approx(ACTUAL.lower_leg_mass * 0.75)
    assert d.params.platform_inertia_scale == pytest.approx(1 + cols["err_platform_inertia"][0])
    assert d.params.upper_leg_inertia_scale == 1.0
    assert np.allclose(d.params.base_anchor_offsets, anchors.iloc[0].to_numpy().reshape(6, 3))
    assert np.allclose(d.params.platform_com_offset,
                       cols.loc[0, ["err_platform_com_x_m", "err_platform_com_y_m", "err_platform_com_z_m"]])
    assert d.noise.Fe == 0.5 and d.noise.l == cols["noise_l_m"][0]
    assert len({dr.seed for dr in draws}) == len(draws)  # one noise seed per trial
    # a trial's draws depend on the master seed and its id only; adding an error to the
    # file leaves the other parameters' draws unchanged
    again = sample_trial(study, 17)
    assert again.columns() == draws[17].columns() and again.seed == draws[17].seed
    data = tomllib.loads(SAMPLING)
    data["montecarlo"]["errors"]["upper_leg_com"] = {"distribution": "normal", "std": 0.01}
    more = parse_montecarlo(data, "more.toml")
    changed = sample_trial(more, 17).columns()
    assert changed["err_upper_leg_com_m"] != 0.0
    assert {k: v for k, v in changed.items() if k != "err_upper_leg_com_m"} == \
        {k: v for k, v in draws[17].columns().items() if k != "err_upper_leg_com_m"}


def test_the_shipped_studies_load():
    mass = load_montecarlo(study_path("mass_errors"))
    assert mass.trials == 1000 and mass.laws == ("eq9", "eq10", "eq13")
    assert set(mass.errors) == {"platform_mass", "upper_leg_mass", "lower_leg_mass"}
    full = load_montecarlo(REPO / "studies" / "full_errors.toml", trials=20)
    assert full.trials == 20 and full.trials_in_file == 1000 and full.trials_override == 20
    assert {"platform_inertia", "platform_com", "upper_leg_com", "base_anchors",
            "platform_anchors"} <= set(full.errors)
    # the closed-loop settings are those of the paper's study
    paper_eq13 = load_study(study_path("paper")).case("eq13")
    mine = mass.cases["eq13"]
    assert np.allclose(mine.gains.Gp, paper_eq13.gains.Gp) and np.allclose(mine.Fd, paper_eq13.Fd)
    assert mine.duration == paper_eq13.duration and mine.dt == paper_eq13.dt
    # the control rate too: every law sampled at the file's 1 kHz (it ran continuously once)
    assert {c.control_rate for c in mass.cases.values()} == {paper_eq13.control_rate} == {1000.0}
    slow = load_montecarlo(study_path("mass_errors"), overrides=["study.control_rate=500"])
    assert {c.control_rate for c in slow.cases.values()} == {500.0}
    cont = load_montecarlo(study_path("mass_errors"), overrides=['study.control_rate="continuous"'])
    assert {c.control_rate for c in cont.cases.values()} == {None}


# --- determinism across backends --------------------------------------------------------------

@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    """A tiny study run with one worker (in this process): its folder and study file."""
    tmp = tmp_path_factory.mktemp("mc1")
    study = tiny(tmp)
    run_montecarlo(load_montecarlo(study), tmp / "out", workers=1)
    return tmp / "out", study


@pytest.mark.slow
def test_results_are_identical_with_1_and_2_workers_and_a_dask_cluster(one_worker, tmp_path):
    out1, study_file = one_worker
    study = load_montecarlo(study_file)
    run_montecarlo(study, tmp_path / "w2", workers=2)
    import warnings

    from distributed import LocalCluster

    # no fixed port: the dashboard off and the scheduler's HTTP server on a free port
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None,
                          scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as cluster:
            run_montecarlo(study, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert not [w for w in caught if "already in use" in str(w.message)]
    reference = rows(out1)
    assert len(reference) == 5 * 3 and (reference.status == "ok").all()
    pd.testing.assert_frame_equal(rows(tmp_path / "w2"), reference)
    pd.testing.assert_frame_equal(rows(tmp_path / "dask"), reference)


@pytest.mark.slow
def test_outputs_hold_one_row_per_trial_and_law_and_their_summary(one_worker):
    out, _ = one_worker
    for name in ("manifest.json", "trials.parquet", "trials.csv", "summary.csv", "envelope.csv",
                 "boxplots.png", "force_envelope.png"):
        assert (out / name).stat().st_size > 0, name
    for name in ("boxplots.png", "force_envelope.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = pd.read_parquet(out / "trials.parquet")
    assert list(table.columns) == trial_columns()
    assert list(zip(table.trial, table.law)) == [(i, law) for i in range(5) for law in ("eq9", "eq10", "eq13")]
    assert table.groupby("trial").seed.nunique().eq(1).all() and table.seed.nunique() == 5
    assert table.linear_stable.all() and (table.max_real_pole_per_s < 0).all()
    csv = pd.read_csv(out / "trials.csv")
    assert list(csv.columns) == trial_columns() and len(csv) == len(table)
    assert np.allclose(csv.final_force_z_N, table.final_force_z_N)
    # the parameters of every trial are in its rows, the same for every law
    assert table.groupby("trial")[error_columns()].nunique().eq(1).all().all()
    summary = pd.read_csv(out / "summary.csv")
    assert set(summary.law) == {"eq9", "eq10", "eq13"}
    assert set(summary.metric) == set(SUMMARY_METRICS)
    row = summary.set_index(["law", "metric"]).loc[("eq13", "final_force_z_N")]
    values = table[table.law == "eq13"].final_force_z_N.to_numpy()
    assert row.n == 5 and row.trials == 5 and row.share_ok == 1.0
    assert row.p50 == pytest.approx(np.percentile(values, 50))
    assert row.p5 == pytest.approx(np.percentile(values, 5))
    assert row["mean"] == pytest.approx(values.mean())
    assert row["std"] == pytest.approx(values.std(ddof=1))
    assert row.share_settled == pytest.approx(table[table.law == "eq13"].settled.mean())
    # check_every = 50 (the default): trial 0 alone also has python-control's verdict
    checked = table.verdict_check.notna()
    assert (checked == (table.trial == 0)).all() and (table.verdict_check[checked] == "agree").all()
    assert csv.verdict_check.isna().sum() == 4 * 3  # the rows not checked: empty cells
    envelope = pd.read_csv(out / "envelope.csv")
    e13 = envelope[envelope.law == "eq13"]
    assert len(e13) == 11 and e13.t_s.iloc[-1] == pytest.approx(0.05)  # every 5 ms over 0.05 s
    assert (e13.Fe_z_p5_N <= e13.Fe_z_p50_N).all() and (e13.Fe_z_p50_N <= e13.Fe_z_p95_N).all()
    assert (e13.n == 5).all()


# --- the python-control check of the numpy verdict ---------------------------------------------

def test_check_every_picks_trials_by_number_and_0_checks_none(tmp_path, capsys):
    study = tiny(tmp_path, trials=3, laws='["eq10"]')
    every2 = load_montecarlo(study, overrides=["montecarlo.check_every=2"])
    assert [every2.checks(i) for i in range(5)] == [True, False, True, False, True]
    assert every2.resolved["montecarlo"]["check_every"] == 2
    off = load_montecarlo(study, overrides=["montecarlo.check_every=0"])
    assert not any(off.checks(i) for i in range(100))
    t2 = run_montecarlo(every2, tmp_path / "every2", workers=1).table
    assert t2.verdict_check.tolist() == ["agree", pd.NA, "agree"]
    t0 = run_montecarlo(off, tmp_path / "off", workers=1).table
    assert t0.verdict_check.isna().all()
    # the rows are those of the unchecked run but for the check
    cols = [c for c in trial_columns() if c not in ("verdict_check", "wall_time_s")]
    pd.testing.assert_frame_equal(t2[cols], t0[cols])
    assert "python-control" not in capsys.readouterr().err  # every check agreed: no warning


def test_a_verdict_at_the_stability_edge_disagrees_and_is_a_warning(sm):
    """Two real verdicts of one loop: the numpy verdict of a case (stable), and
    python-control's of the same loop with its poles moved to within the stability margin
    (every eigenvalue shifted by one real number): they disagree, and the table's warning
    counts it."""
    import control as ct

    from stewart_pin.analysis.linear_fast import (
        AGREE,
        DISAGREE,
        compare_verdicts,
        fast_linear_verdict,
        loop_matrices,
    )
    from stewart_pin.analysis.stability import STABLE_MARGIN, ClosedLoop, verdict
    from stewart_pin.montecarlo.summaries import verdict_check_warning
    from stewart_pin.simulation.case import Case

    case = Case.make("eq10", [0, 0, -500, 0, 0, 0], duration=0.05, control_rate=None)
    fast = fast_linear_verdict(case, sm)
    A, _ = loop_matrices(ClosedLoop(case, sm))
    same = verdict(ct.ss(A, np.zeros((len(A), 1)), np.zeros((1, len(A))), 0.0))
    assert fast.stable and compare_verdicts(fast, same) == AGREE
    shift = -(fast.max_real_pole + STABLE_MARGIN / 2)  # max Re s = -STABLE_MARGIN / 2
    edge = verdict(ct.ss(A + shift * np.eye(len(A)), np.zeros((len(A), 1)), np.zeros((1, len(A))), 0.0))
    assert not edge.stable and edge.max_real_pole == pytest.approx(-STABLE_MARGIN / 2, abs=1e-6)
    assert compare_verdicts(fast, edge) == DISAGREE
    table = pd.DataFrame({"trial": [0, 0, 50], "law": ["eq9", "eq10", "eq10"],
                          "verdict_check": pd.array([AGREE, compare_verdicts(fast, edge), None],
                                                    dtype="string")})
    line = verdict_check_warning(table)
    assert line is not None and "in 1 of 2 checked rows" in line and "disagree 1" in line
    assert "trial 0 eq10" in line and "\n" not in line
    assert verdict_check_warning(table.iloc[[0, 2]]) is None


def test_an_existing_study_file_keeps_its_hash_and_check_every_enters_it(tmp_path):
    import hashlib

    path = tiny(tmp_path)
    before = load_montecarlo(path)
    assert before.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()  # of the bytes, as before
    assert before.check_every == 50
    path.write_text(path.read_text().replace("chunk_size = 2", "chunk_size = 2\ncheck_every = 50"))
    after = load_montecarlo(path)
    assert after.check_every == 50 and after.sha256 != before.sha256


@pytest.mark.slow
def test_a_run_on_worker_processes_ends_without_leaked_compiled_objects(tmp_path):
    """The workers keep compiled twins (the believed models' specs and dynamics, kept per
    model): they must be freed before the extension at each worker's exit, or nanobind
    reports them leaked on stderr."""
    study = tiny(tmp_path, name="workers", trials=4, duration=0.05)
    done = run("montecarlo", study, "--out", tmp_path / "out", "--workers", "2", "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "leaked" not in done.stderr and "nanobind" not in done.stderr, done.stderr


# --- resume -----------------------------------------------------------------------------------

@pytest.mark.slow
def test_a_run_killed_with_sigkill_resumes_without_duplicates(tmp_path):
    study = tiny(tmp_path, name="killme", trials=100, duration=0.1, laws='["eq10"]', chunk=1)
    n = 14
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "stewart_pin.cli.main", "montecarlo",
                             str(study), "--out", str(out), "--trials", str(n), "--workers", "1"],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    chunks = out / "chunks"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if chunks.is_dir() and any(p.suffix == ".parquet" for p in chunks.iterdir()):
            break
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    stored = sorted(p.name for p in chunks.glob("chunk-*.parquet"))
    assert 1 <= len(stored) < n
    assert not (out / "trials.parquet").exists()

    resumed = run("montecarlo", study, "--out", out, "--resume", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    assert "already done" in resumed.stdout
    assert "montecarlo: " in resumed.stderr and "trials/s" in resumed.stderr  # quiet lines, no bar
    after = sorted(p.name for p in chunks.glob("chunk-*.parquet"))
    assert after[:len(stored)] == stored  # nothing rewritten
    done_before = sum(len(pd.read_parquet(chunks / s)) for s in stored)
    assert len(after) == len(stored) + (n - done_before)  # chunk_size 1: one per new trial

    resumed_rows = rows(out)
    assert len(resumed_rows) == n and not resumed_rows.duplicated(["trial", "law"]).any()
    assert list(resumed_rows.trial) == list(range(n))
    run_montecarlo(load_montecarlo(study, trials=n), tmp_path / "straight", workers=1)
    pd.testing.assert_frame_equal(resumed_rows, rows(tmp_path / "straight"))


@pytest.mark.slow
def test_resume_refuses_another_study_file_and_a_used_folder_needs_resume(tmp_path, capsys):
    study = tiny(tmp_path, trials=1, laws='["eq10"]')
    out = tmp_path / "out"
    assert cli_main(["montecarlo", str(study), "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    # the same folder again without --resume
    assert cli_main(["montecarlo", str(study), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--resume" in err and str(out) in err
    # --resume with a changed study file
    other = tiny(tmp_path, name="other", trials=1, laws='["eq10"]', duration=0.06)
    assert cli_main(["montecarlo", str(other), "--out", str(out), "--resume", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("stewart-pin: error: ") and err.count("\n") == 1
    assert "different study file" in err and "refusing to resume" in err
    # --resume of a folder that holds no study
    assert cli_main(["montecarlo", str(study), "--out", str(tmp_path / "new"), "--resume"]) == 1
    assert "nothing to resume" in capsys.readouterr().err
    # resuming a finished study runs nothing and keeps the rows
    before = rows(out)
    assert cli_main(["montecarlo", str(study), "--out", str(out), "--resume", "--quiet"]) == 0
    assert "0 trials run, 1 already done" in capsys.readouterr().out
    pd.testing.assert_frame_equal(rows(out), before)


# --- failure isolation ------------------------------------------------------------------------

@pytest.mark.slow
def test_a_diverging_or_raising_trial_is_a_row_and_the_others_complete(tmp_path, monkeypatch):
    import stewart_pin.simulation.dispatch as simulation
    from stewart_pin.control.varying_stiffness import VaryingStiffnessGains

    real = simulation.run_case

    def forced(case, sm, *args, **kwargs):
        if case.name == "trial1-eq13":  # ten times the gain: gp_times_fd = 1000 diverges
            g = case.gains
            case = dataclasses.replace(case, gains=VaryingStiffnessGains(
                g.Gp * 10.0, g.GI, g.acceleration, g.cutoff_hz))
            kwargs["controller"] = None  # the trial's law was built for the unchanged case
        if case.name == "trial3-eq10":
            raise RuntimeError("forced failure for the test")
        return real(case, sm, *args, **kwargs)

    monkeypatch.setattr(simulation, "run_case", forced)
    study = tiny(tmp_path, trials=5, duration=0.1, laws='["eq10", "eq13"]')
    result = run_montecarlo(load_montecarlo(study), tmp_path / "out", workers=1)
    table = result.table.set_index(["trial", "law"])
    diverged = table.loc[(1, "eq13")]
    assert diverged.status not in RUN_OK and diverged.reason.startswith("t = ")
    assert "outside its stroke" in diverged.reason or "finite" in diverged.reason
    assert not diverged.settled and np.isnan(diverged.settling_time_s)
    raised = table.loc[(3, "eq10")]
    assert raised.status == "error" and "RuntimeError: forced failure for the test" in raised.reason
    assert np.isnan(raised.final_force_z_N)
    others = table.drop(index=[(1, "eq13"), (3, "eq10")])
    assert len(others) == 8 and (others.status == "ok").all()
    assert table.loc[(3, "eq13")].status == "ok"  # the same trial's other law ran
    summary = result.summary.set_index(["law", "metric"])
    assert summary.loc[("eq13", "final_force_z_N")].n == 4
    assert summary.loc[("eq13", "final_force_z_N")].share_ok == pytest.approx(0.8)


# --- bad study files through the command line -------------------------------------------------

GOOD_MC = """
[montecarlo]
trials = 3
seed = 1

[montecarlo.errors.platform_mass]
distribution = "uniform"
low = -0.5
high = 0.5
"""

BAD = {
    "unknown_key": ('[montecarlo]\ntrials = 3\ntrails = 4\n', ["[montecarlo]", "'trails'"]),
    "unknown_parameter": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.platform_mas]\n'
                          'distribution = "fixed"\nvalue = 0.1\n', ["platform_mas", "platform_mass"]),
    "unknown_distribution_key": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.platform_mass]\n'
                                 'distribution = "uniform"\nlow = -0.1\nhigh = 0.1\nstd = 1\n',
                                 ["[montecarlo.errors.platform_mass]", "'std'"]),
    "unknown_distribution": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.platform_mass]\n'
                             'distribution = "gaussian"\n', ["[montecarlo.errors.platform_mass]", "distribution"]),
    "trials_wrong_type": ('[montecarlo]\ntrials = "10"\n', ["[montecarlo]", "trials"]),
    "trials_float": ('[montecarlo]\ntrials = 10.0\n', ["[montecarlo]", "trials"]),
    "trials_zero": ('[montecarlo]\ntrials = 0\n', ["[montecarlo]", "trials", "> 0"]),
    "trials_negative": ('[montecarlo]\ntrials = -5\n', ["[montecarlo]", "trials"]),
    "trials_missing": ('[montecarlo]\nseed = 1\n', ["[montecarlo]", "trials is required"]),
    "seed_negative": ('[montecarlo]\ntrials = 3\nseed = -1\n', ["[montecarlo]", "seed"]),
    "laws_wrong": ('[montecarlo]\ntrials = 3\nlaws = ["eq9", "eq11"]\n', ["[montecarlo]", "laws"]),
    "laws_string": ('[montecarlo]\ntrials = 3\nlaws = "eq9"\n', ["[montecarlo]", "laws"]),
    "chunk_zero": ('[montecarlo]\ntrials = 3\nchunk_size = 0\n', ["[montecarlo]", "chunk_size"]),
    "check_every_negative": ('[montecarlo]\ntrials = 3\ncheck_every = -1\n',
                             ["[montecarlo] check_every must be an integer >= 0, got -1"]),
    "check_every_float": ('[montecarlo]\ntrials = 3\ncheck_every = 2.5\n',
                          ["[montecarlo]", "check_every", "2.5"]),
    "low_wrong_type": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.platform_mass]\n'
                       'distribution = "uniform"\nlow = "a"\nhigh = 0.1\n',
                       ["[montecarlo.errors.platform_mass]", "low"]),
    "mass_uniform_low": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.platform_mass]\n'
                         'distribution = "uniform"\nlow = -1.0\nhigh = 0.1\n',
                         ["[montecarlo.errors.platform_mass] low must be > -1",
                          "a mass cannot be non-positive"]),
    "mass_fixed": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.upper_leg_mass]\n'
                   'distribution = "fixed"\nvalue = -1.5\n',
                   ["[montecarlo.errors.upper_leg_mass] value must be > -1", "mass"]),
    "mass_normal_no_truncate": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.lower_leg_mass]\n'
                                'distribution = "normal"\nstd = 0.1\n',
                                ["[montecarlo.errors.lower_leg_mass]", "truncate is required"]),
    "mass_normal_wide": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.lower_leg_mass]\n'
                         'distribution = "normal"\nstd = 0.4\ntruncate = 3\n',
                         ["[montecarlo.errors.lower_leg_mass]", "truncate", "too wide"]),
    "inertia_uniform_low": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.platform_inertia]\n'
                            'distribution = "uniform"\nlow = -2\nhigh = 0\n',
                            ["[montecarlo.errors.platform_inertia] low must be > -1",
                             "an inertia cannot be non-positive"]),
    "noise_negative": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.noise_Fe]\n'
                       'distribution = "fixed"\nvalue = -0.1\n',
                       ["[montecarlo.errors.noise_Fe]", "noise"]),
    "offset_lognormal": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.base_anchors]\n'
                         'distribution = "lognormal"\nsigma = 0.1\n',
                         ["[montecarlo.errors.base_anchors]", "lognormal"]),
    "uniform_reversed": ('[montecarlo]\ntrials = 3\n[montecarlo.errors.platform_com]\n'
                         'distribution = "uniform"\nlow = 0.1\nhigh = -0.1\n',
                         ["[montecarlo.errors.platform_com]", "low must be below high"]),
    "no_montecarlo": ('', ["[montecarlo]", "required"]),
    # a study file's [[case]] beside [montecarlo] is checked as simulate checks it
    "bad_case_given": (GOOD_MC + '[[case]]\nname = "a"\nlaw = "eq99"\nparams = "exact"\n',
                       ["[[case]]", "eq99"]),
    "sensing_seed": (GOOD_MC + '[sensing]\nseed = 4\n', ["[sensing]", "seed"]),
    "noise_twice": (GOOD_MC + '[sensing]\nnoise_l = 1e-6\n[montecarlo.errors.noise_l]\n'
                    'distribution = "fixed"\nvalue = 1e-6\n', ["noise_l", "[sensing]"]),
    "shared_section_checked": (GOOD_MC + '[impedance]\nMx = -1\n', ["[impedance]", "Mx"]),
    "study_reference": (GOOD_MC, ["[study]", "'reference'"]),
}
STUDY_HEAD = """
[study]
name = "bad"
duration = 0.05
{extra}
[task]
Fd = [0, 0, -500, 0, 0, 0]

[varying_stiffness]
gp_times_fd = 100.0
gi_times_fd = 1000.0
"""


def _bad_file(tmp_path: Path, key: str) -> Path:
    body, _ = BAD[key]
    extra = 'reference = "eq9"\n' if key == "study_reference" else ""
    path = tmp_path / f"{key}.toml"
    path.write_text(STUDY_HEAD.format(extra=extra) + body)
    return path


@pytest.mark.parametrize("key", sorted(BAD))
def test_each_bad_study_file_is_one_error_line_from_the_cli(key, tmp_path, capsys):
    path = _bad_file(tmp_path, key)
    out = tmp_path / "out"
    assert cli_main(["montecarlo", str(path), "--out", str(out)]) == 1
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"stewart-pin: error: {path}: "), captured.err
    for name in BAD[key][1]:
        assert name in lines[0], (name, lines[0])
    assert "Traceback" not in captured.err
    assert not out.exists()  # nothing ran, nothing was written
    with pytest.raises(StudyError):
        load_montecarlo(path)


@pytest.mark.slow
@pytest.mark.parametrize("key", ["trials_zero", "mass_uniform_low", "mass_normal_no_truncate",
                                 "unknown_key"])
def test_bad_study_files_through_the_installed_command(key, tmp_path):
    path = _bad_file(tmp_path, key)
    proc = run("montecarlo", path, "--out", tmp_path / "out", cwd=tmp_path)
    assert_one_line_error(proc, str(path), *BAD[key][1])
    assert not (tmp_path / "out").exists()


def test_every_error_name_is_documented_and_has_columns():
    import stewart_pin.montecarlo as mc

    page = (REPO / "docs" / "study-files.md").read_text()
    for name in ERROR_NAMES:  # in the format's reference, which the docstring points to
        assert f"| `{name}` |" in page, name
    assert "docs/study-files.md" in mc.__doc__
    assert len(error_columns()) == len(set(error_columns())) == 6 + 3 + 2 + 36 + 3 + 6


# --- hard edges: limits, laziness, checksums, the lock, failed starts, Dask addresses -------

LIMITS = {
    "trials": ("trials = 5", "trials = 1000000",
               ["[montecarlo] trials = 1000000 is above the limit of 100000", "MAX_TRIALS"]),
    "chunk_size": ("chunk_size = 2", "chunk_size = 1000000",
                   ["[montecarlo] chunk_size = 1000000", "MAX_CHUNK_SIZE"]),
    "duration": ("duration = 0.05", "duration = 1e9",
                 ["[study] duration = 1e+09 s is above the limit of 1000 s", "MAX_DURATION_S"]),
    "dt": ("dt = 0.001", "dt = 1e-300", ["[study] dt = 1e-300 s is below the limit", "MIN_DT_S"]),
    "steps": ("dt = 0.001", "dt = 1e-6",  # with duration = 50 s: 5e7 steps
              ["[study] duration / dt = 5e+07 integrator steps is above the limit of 1000000",
               "MAX_STEPS_PER_RUN"]),
}


@pytest.mark.parametrize("key", sorted(LIMITS))
def test_a_study_above_a_size_limit_is_refused_before_it_starts(key, tmp_path, capsys):
    old, new, names = LIMITS[key]
    path = tiny(tmp_path)
    text = path.read_text()
    assert old in text
    if key == "steps":
        text = text.replace("duration = 0.05", "duration = 50.0")
    path.write_text(text.replace(old, new))
    out = tmp_path / "out"
    assert cli_main(["montecarlo", str(path), "--out", str(out)]) == 1
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"stewart-pin: error: {path}: "), lines
    for name in names:
        assert name in lines[0], (name, lines[0])
    assert not out.exists()


def test_trials_option_above_the_limit_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli_main(["montecarlo", str(tiny(tmp_path)), "--out", str(out),
                     "--trials", "1000000"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--trials 1000000 is above the limit of 100000" in err
    assert not out.exists()


def test_every_limit_is_documented_with_its_value():
    import stewart_pin.studies.limits as limits

    doc = (REPO / "docs" / "limits.md").read_text()
    names = [n for n in dir(limits) if n.isupper()]
    assert len(names) == 8
    for name in names:
        value = getattr(limits, name)
        row = next(line for line in doc.splitlines() if line.startswith(f"| `{name}` |"))
        shown = row.split("|")[2].strip().split()[0]
        assert float(shown) == value, (name, shown, value)


def _cheap_trial(trial: int) -> dict:
    """A stand-in for a trial that costs nothing: one row of a law that did not run."""
    from stewart_pin.montecarlo.trial import complete_row

    return {"trial": trial, "rows": [complete_row({"trial": trial, "law": "eq10",
                                                   "status": "error", "reason": "cheap"})]}


class _StopAfter:
    """An executor that runs ``n`` items in this process, then stops the run (as Ctrl-C
    would), recording the type of what it was given."""

    slots = window = 1

    def __init__(self, n: int):
        self.n, self.given = n, None

    def map(self, fn, items):
        self.given = type(items)
        for k, item in enumerate(items):
            if k == self.n:
                raise KeyboardInterrupt
            yield fn(item)

    def close(self):
        pass


@pytest.mark.slow
def test_memory_does_not_grow_with_the_number_of_trials(tmp_path):
    """The trials are generated lazily and stored chunk by chunk: 10 times more trials
    take no more memory at their peak (their rows, kept after their chunk is written,
    would take megabytes), and starting a study of the largest size allowed builds no list
    of its trials (100000 numbers would take 3.6 MB)."""
    import tracemalloc

    from stewart_pin.montecarlo import SerialExecutor, Store, execute_trials
    from stewart_pin.studies.limits import MAX_TRIALS

    study = load_montecarlo(tiny(tmp_path, laws='["eq10"]', chunk=50))

    def peak(n, executor, name):
        store = Store(tmp_path / name)
        store.chunks.mkdir(parents=True)
        tracemalloc.start()
        try:
            ran = execute_trials(store, dataclasses.replace(study, trials=n), _cheap_trial,
                                 executor, set(), None)
        except KeyboardInterrupt:
            ran = None
        top = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return top, ran, store

    small, ran, _ = peak(200, SerialExecutor(), "small")
    large, ran, store = peak(2000, SerialExecutor(), "large")
    assert ran == 2000 and len(store.chunk_files()) == 40
    assert store.stored_trials() == set(range(2000))
    assert large < small + 2_000_000, (small, large)
    spy = _StopAfter(10)
    started, ran, store = peak(MAX_TRIALS, spy, "huge")
    assert ran is None and store.stored_trials() == set(range(10))  # flushed when stopped
    assert spy.given not in (list, tuple, set, range) and started < 2_000_000, started


@pytest.mark.slow
def test_executors_consume_their_items_lazily_and_workers_have_one_blas_thread():
    import itertools

    from stewart_pin.montecarlo import ProcessExecutor, SerialExecutor

    first = list(itertools.islice(SerialExecutor().map(abs, itertools.count(-5)), 3))
    assert first == [5, 4, 3]  # an endless iterable: only what is asked for is taken
    before = os.environ.get("OPENBLAS_NUM_THREADS")
    pool = ProcessExecutor(2)
    assert sorted(pool.map(abs, range(-6, 0))) == [1, 2, 3, 4, 5, 6]
    assert set(pool.map(os.getenv, ["OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"])) == {"1"}
    assert os.environ.get("OPENBLAS_NUM_THREADS") == before  # the parent's is left alone
    lazy = ProcessExecutor(2).map(abs, itertools.count(-100))
    assert len(list(itertools.islice(lazy, 10))) == 10
    lazy.close()  # stops the pool


@pytest.fixture
def stored(tmp_path, capsys):
    """A finished 4-trial study (one chunk per trial), run through the command line; its
    stderr is in ``stored.err``."""
    study = tiny(tmp_path, trials=4, laws='["eq10"]', chunk=1)
    out = tmp_path / "out"
    assert cli_main(["montecarlo", str(study), "--out", str(out), "--workers", "1"]) == 0
    return study, out, capsys.readouterr().err


@pytest.mark.slow
def test_chunks_have_checksums_and_a_changed_chunk_is_set_aside_and_run_again(stored, capsys):
    import hashlib
    import json

    study, out, err = stored
    estimate = [line for line in err.splitlines() if "cost estimate" in line]
    assert len(estimate) == 1 and "after 2 trials" in estimate[0], err
    assert "s per trial" in estimate[0] and "in all for the 4 trials to run" in estimate[0]
    chunks = sorted((out / "chunks").glob("chunk-*.parquet"))
    assert len(chunks) == 4
    for chunk in chunks:
        recorded = Path(f"{chunk}.sha256").read_text().split()
        assert recorded == [hashlib.sha256(chunk.read_bytes()).hexdigest(), chunk.name]
    manifest = json.loads((out / "manifest.json").read_text())
    from stewart_pin.model.loading import default_urdf_path

    assert manifest["model"]["urdf_sha256"] == \
        hashlib.sha256(default_urdf_path().read_bytes()).hexdigest()
    before = rows(out)
    # change a number of one chunk; the file still parses
    victim = chunks[1]
    df = pd.read_parquet(victim)
    df["final_force_z_N"] = df["final_force_z_N"] + 1.0
    df.to_parquet(victim, index=False)
    assert cli_main(["montecarlo", str(study), "--out", str(out), "--resume", "--quiet"]) == 0
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and str(victim) in lines[0] and "set aside" in lines[0], lines
    assert "1 trials run, 3 already done" in captured.out
    assert (out / "chunks" / "set-aside" / victim.name).exists()  # renamed, not deleted
    pd.testing.assert_frame_equal(rows(out), before)  # the trial ran again, same rows


@pytest.mark.slow
def test_resume_with_fewer_trials_than_stored_is_refused(stored, capsys):
    study, out, _ = stored
    names = sorted(p.name for p in (out / "chunks").iterdir())
    assert cli_main(["montecarlo", str(study), "--out", str(out), "--resume", "--trials", "2"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "already holds 4 trials" in err and "--trials 2" in err
    assert sorted(p.name for p in (out / "chunks").iterdir()) == names


@pytest.mark.slow
def test_a_second_run_on_a_locked_folder_fails_at_once(stored, capsys):
    from stewart_pin.montecarlo import Store

    study, out, _ = stored
    with Store(out).lock():  # as a run in progress holds it
        started = time.perf_counter()
        assert cli_main(["montecarlo", str(study), "--out", str(out), "--resume",
                         "--trials", "6"]) == 1
        elapsed = time.perf_counter() - started
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "another stewart-pin montecarlo run is using" in err
    assert elapsed < 30  # it did not wait for the lock (nor run the 2 trials left)
    assert len(list((out / "chunks").glob("chunk-*.parquet"))) == 4


@pytest.mark.slow
def test_resume_refuses_a_folder_made_with_another_model(stored, capsys):
    import json

    study, out, _ = stored
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["model"]["urdf_sha256"] = "0" * 64
    (out / "manifest.json").write_text(json.dumps(manifest))
    assert cli_main(["montecarlo", str(study), "--out", str(out), "--resume", "--quiet"]) == 1
    assert "made with another model" in capsys.readouterr().err


@pytest.mark.slow
def test_a_failed_start_leaves_no_folder_and_a_bare_manifest_does_not_block(tmp_path,
                                                                           monkeypatch):
    import stewart_pin.montecarlo.runner as runner
    from stewart_pin.errors import SimulationError

    study = load_montecarlo(tiny(tmp_path, trials=1, laws='["eq10"]'))
    out = tmp_path / "new" / "out"

    def failing(*args, **kwargs):
        raise SimulationError("the reference failed")

    monkeypatch.setattr(runner, "compute_reference", failing)
    with pytest.raises(SimulationError):
        run_montecarlo(study, out, workers=1)
    assert not out.exists()
    monkeypatch.undo()
    # a start killed before its first chunk: a manifest and no chunk
    out.mkdir(parents=True)
    (out / "manifest.json").write_text("{}")
    result = run_montecarlo(study, out, workers=1)
    assert result.ran == 1 and len(result.table) == 1


@pytest.mark.slow
@pytest.mark.parametrize("address", ["tcp://::bad::", "foo://host:1", "tcp://127.0.0.1:x",
                                     "inproc://x"])
def test_a_malformed_scheduler_address_is_one_line_at_once(address, tmp_path):
    study = tiny(tmp_path, trials=1, laws='["eq10"]')
    started = time.perf_counter()
    proc = run("montecarlo", study, "--out", tmp_path / "out", "--scheduler", address,
               cwd=tmp_path)
    assert_one_line_error(proc, "--scheduler", address, "not a Dask scheduler address")
    assert time.perf_counter() - started < 60  # no connection tried (its timeout is 10 s)
    assert not (tmp_path / "out").exists()


def test_box_plots_draw_the_points_of_a_law_with_few_trials():
    from stewart_pin.montecarlo.plots import BOX_METRICS, FEW_TRIALS, boxplot_figure

    rng = np.random.default_rng(0)

    def table(n_eq9, n_eq13):
        recs = [{"trial": i, "law": law, "status": "ok",
                 **{m: float(rng.normal()) for m, _ in BOX_METRICS}}
                for law, n in (("eq9", n_eq9), ("eq13", n_eq13)) for i in range(n)]
        return pd.DataFrame(recs)

    t = table(5, FEW_TRIALS + 5)
    fig = boxplot_figure(t, ["eq9", "eq13"])
    for ax, (metric, _) in zip(fig.axes, BOX_METRICS):
        points = [line for line in ax.get_lines() if line.get_gid() == "trial-points"]
        assert len(points) == 1  # eq9 only: eq13 has enough trials for its box
        x, y = points[0].get_data()
        assert np.all(np.abs(np.asarray(x) - 1) < 0.5)  # over the first box
        assert sorted(y) == sorted(t[t.law == "eq9"][metric])


@pytest.mark.slow
def test_building_the_tables_checks_the_chunks_too(stored):
    from stewart_pin.montecarlo import Store, build_outputs

    study, out, _ = stored
    victim = sorted((out / "chunks").glob("chunk-*.parquet"))[2]
    df = pd.read_parquet(victim)
    df["peak_leg_force_N"] = 0.0
    df.to_parquet(victim, index=False)
    lines: list[str] = []
    _, table, summary = build_outputs(Store(out, notify=lines.append), load_montecarlo(study))
    assert len(lines) == 2, lines
    assert str(victim) in lines[0] and "does not match its checksum" in lines[0]
    assert "1 of 4 trials are not stored" in lines[1] and "--resume" in lines[1]
    assert sorted(table.trial) == [0, 1, 3] and (table.peak_leg_force_N > 0).all()
    assert summary.set_index(["law", "metric"]).loc[("eq10", "final_force_z_N")].n == 3


@pytest.mark.slow
def test_findings_read_a_folder_from_anywhere_an_older_folder_and_refuse_a_changed_study(
        tmp_path, monkeypatch):
    """``robustness --montecarlo`` reads a folder's study from the manifest's absolute path
    (from any working folder), reads a folder written before an error kind existed (its
    columns read as exact, 0), and refuses a study file changed since the run, naming why."""
    import json

    from stewart_pin.model.loading import load_model
    from stewart_pin.montecarlo import Store
    from stewart_pin.montecarlo.error_parameters import error_columns
    from stewart_pin.robustness.findings import montecarlo_rows

    study = tiny(tmp_path, trials=2, laws='["eq10"]')
    out = tmp_path / "out"
    run_montecarlo(load_montecarlo(study), out, workers=1)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    sm = load_model()
    got = montecarlo_rows(out, sm)
    assert got.trials.tolist() == [2] and got.share_stable.tolist() == [1.0]
    # an older folder: a relative study path, and chunks without a kind added since
    manifest = out / "manifest.json"
    m = json.loads(manifest.read_text())
    m["study_file"] = study.name
    manifest.write_text(json.dumps(m))
    with pytest.raises(StudyError, match="not found.*run from the folder the study ran in"):
        montecarlo_rows(out, sm)
    monkeypatch.chdir(tmp_path)
    added = [c for c in error_columns() if c.startswith("err_leg_offset")]
    assert Store(out).read_chunks().verdict_check.tolist() == ["agree", pd.NA]
    for chunk in Store(out).chunk_files():
        pd.read_parquet(chunk).drop(columns=added + ["verdict_check"]).to_parquet(chunk)
    table = Store(out).read_chunks()
    assert (table[added].to_numpy() == 0.0).all() and len(table) == 2
    assert table.verdict_check.isna().all()  # written before the check: none checked
    assert montecarlo_rows(out, sm).equals(got)
    study.write_text(study.read_text().replace("duration = 0.05", "duration = 0.06"))
    with pytest.raises(StudyError, match="changed since the run"):
        montecarlo_rows(out, sm)


def test_the_terminal_summary_never_rounds_a_share_to_all_or_none():
    """``percent``: exact shares as whole percents, others to one decimal, and a share just
    below 1 (or above 0) never shown as 100 % (0 %): 997 stable trials of 1000 is 99.7 %."""
    from stewart_pin.montecarlo.summaries import percent

    assert [percent(v) for v in (1.0, 0.0, 0.997, 0.9996, 0.0004, 0.5)] == [
        "100%", "0%", "99.7%", ">99.9%", "<0.1%", "50.0%"]
    assert percent(float("nan")) == ""


def test_the_integral_baseline_runs_in_a_small_study(tmp_path):
    """``eq10_integral`` beside Eq. 10 through the command line: a row per trial, the same
    drawn estimates, a stable linear loop, python-control's verdict agreeing on trial 0; its
    integral brings the contact force closer to Eq. 4's (476 N) than Eq. 10's, trial by trial."""
    study = tiny(tmp_path, name="integral", trials=3, duration=0.3, laws='["eq10", "eq10_integral"]')
    proc = run("montecarlo", study, "--out", tmp_path / "out", "--workers", "1", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    table = pd.read_parquet(tmp_path / "out" / "trials.parquet")
    assert list(zip(table.trial, table.law)) == [(i, law) for i in range(3) for law in ("eq10", "eq10_integral")]
    assert (table.status == "ok").all() and table.linear_stable.all()
    assert table.groupby("trial")[error_columns()].nunique().eq(1).all().all()
    assert (table.verdict_check[table.trial == 0] == "agree").all()
    force = table.pivot(index="trial", columns="law", values="final_force_z_N")
    eq4 = 1e5 / (5000.0 + 1e5) * -500.0  # Ke (Kx + Ke)^-1 Fd_z
    assert ((force.eq10_integral - eq4).abs() < (force.eq10 - eq4).abs()).all()
