"""The console summaries never call a failure ok: ``simulate``'s table shows ``settled``, the
linear verdict and the status side by side, and a linearly unstable case counts in the exit
code as a failed one (unless marked ``may_fail``)."""

import io

import pandas as pd
import pytest
from helpers import mc_study_head, run, run_in_process

from stewart_pin.cli.progress import Progress

# 250 N with the 500 N gains: the loop of Eq. 13 is unstable at its equilibrium (its pole in
# the right half-plane), yet 0.05 s is too short for the run to leave the stroke: it ends "ok".
UNSTABLE = """
[study]
name = "unstable_short"
duration = 0.05
kernel = "taskspace"

[task]
Fd = [0, 0, -250, 0, 0, 0]

[varying_stiffness]
Gp = 0.4
GI = 4.0

[estimates.table1]
platform_mass = 10.0
upper_leg_mass = 1.5
lower_leg_mass = 5.0

[[case]]
name = "reference"
law = "eq9"
params = "exact"

[[case]]
name = "eq13_low_force"
law = "eq13"
params = "table1"
"""


def _console_row(stdout: str, case: str) -> list[str]:
    lines = [line.split() for line in stdout.splitlines()]
    header = next(words for words in lines if words[:1] == ["case"])
    row = next(words for words in lines if words[:1] == [case])
    return header, row


@pytest.mark.slow
@pytest.mark.parametrize("may_fail", [False, True])
def test_a_linearly_unstable_case_is_marked_and_fails_the_run(tmp_path, may_fail):
    study = tmp_path / "unstable.toml"
    text = UNSTABLE + ("may_fail = true\n" if may_fail else "")
    study.write_text(text)
    out = tmp_path / "out"
    proc = run("simulate", study, "--out", out, "--quiet", cwd=tmp_path)
    metrics = pd.read_csv(out / "metrics.csv").set_index("case")
    row = metrics.loc["eq13_low_force"]
    # the premise, from the written table: the run ended ok, its linear loop is unstable
    assert row.status == "ok" and not bool(row.linear_stable) and row.max_real_pole_per_s > 0
    header, words = _console_row(proc.stdout, "eq13_low_force")
    assert header[:7] == ["case", "law", "params", "status", "settled", "linear", "warning"]
    assert words[3:6] == ["ok", "no", "unstable"]
    assert "ok but linear loop unstable" in proc.stdout
    ref = metrics.loc["reference"]
    _, ref_words = _console_row(proc.stdout, "reference")
    assert ref_words[4:6] == ["yes" if ref.settled else "no", "stable" if ref.linear_stable else "unstable"]
    if may_fail:  # may_fail keeps its meaning: an expected failure does not fail the run
        assert proc.returncode == 0, proc.stderr
    else:
        assert proc.returncode == 3, proc.stderr
        assert "linear loop is unstable: eq13_low_force" in proc.stderr


def test_a_stage_that_grows_does_not_say_it_resumes():
    stream = io.StringIO()
    progress = Progress(stream=stream)
    progress.stage("tune", 1, "step")
    progress.update(1)
    progress.retotal(40)  # the grid's size, known once the screen has run
    for _ in range(39):
        progress.update(1)
    progress.close()
    text = stream.getvalue()
    assert "resuming" not in text and "already done" not in text
    assert "tune: 40/40 steps (100 %)" in text
    resumed = io.StringIO()
    Progress(stream=resumed).stage("montecarlo", 10, "trial", initial=4)
    assert "4/10 trials already done, resuming" in resumed.getvalue()


MONTECARLO = mc_study_head("broken_law", 0.05) + """
[varying_stiffness]
gp_times_fd = 200.0
gi_times_fd = 2000.0

[montecarlo]
trials = 3
seed = 5
laws = ["eq10", "eq9"]

[montecarlo.errors.platform_mass]
distribution = "uniform"
low = -0.2
high = 0.2
"""


def _cannot_build(dyn, settings):
    raise RuntimeError("this law's builder is broken")


@pytest.mark.slow
def test_a_montecarlo_law_that_could_not_run_is_an_error_and_its_rows_are_kept(
        tmp_path, capsys, monkeypatch):
    """Every trial of eq10 ends in ``error`` (its builder raises: a software failure): one
    error line naming it, exit 1, and both laws' rows written; eq9's rows are results."""
    import dataclasses

    from stewart_pin.control import registry

    broken = dataclasses.replace(registry.LAW_REGISTRY["eq10"], build=_cannot_build)
    monkeypatch.setitem(registry.LAW_REGISTRY, "eq10", broken)
    study = tmp_path / "broken.toml"
    study.write_text(MONTECARLO)
    out = tmp_path / "out"
    proc = run_in_process(capsys, "montecarlo", study, "--out", out, "--workers", "1", "--quiet")
    assert proc.returncode == 1
    errors = [line for line in proc.stderr.splitlines() if line.startswith("stewart-pin: error:")]
    assert len(errors) == 1 and "law eq10" in errors[0] and "all 3 of its trials" in errors[0]
    assert "Traceback" not in proc.stderr
    table = pd.read_parquet(out / "trials.parquet")
    assert sorted(table.law.unique()) == ["eq10", "eq9"] and len(table) == 6
    assert (table[table.law == "eq10"].status == "error").all()
    eq9 = table[table.law == "eq9"]
    assert (eq9.status == "ok").all()
    # the terminal's shares: eq10 ended ok in none of its trials; the verdict share names its count
    line = next(words.split() for words in proc.stdout.splitlines() if words.startswith("eq10 "))
    assert line[1:3] == ["3", "0%"]
    assert line[4] == "-" and line[5] == str(int(table[table.law == "eq10"].linear_stable.notna().sum()))
    assert "eq10: 3 error" in proc.stdout and "eq9: 3 ok" in proc.stdout
    assert "share of the trials with a linear verdict" in proc.stdout


def test_physical_failures_are_counted_not_errors():
    """A law whose trials diverge or leave the reach is a result: counted by status, not
    reported as a law that could not run."""
    from stewart_pin.montecarlo.summaries import laws_that_could_not_run, status_counts

    table = pd.DataFrame({"law": ["eq13"] * 4 + ["eq9"] * 2,
                          "status": ["ok", "diverged", "out_of_reach", "diverged", "error", "error"],
                          "reason": ["", "x", "y", "x", "boom", "boom"]})
    assert status_counts(table, "eq13") == "1 ok, 2 diverged, 1 out_of_reach"
    marked = pd.DataFrame({"law": ["eq13"] * 3, "status": ["ok"] * 3, "reason": [""] * 3,
                           "linear_stable": [True, False, None], "settled": [True, True, False]})
    assert status_counts(marked, "eq13") == "3 ok (1 ok but linear loop unstable; 1 ok but not settled)"
    assert laws_that_could_not_run(table, ["eq13", "eq9"]) == [("eq9", 2, "boom")]


@pytest.mark.slow
def test_stability_prints_no_verdict_where_there_is_none(tmp_path):
    """``stability``'s table: the linear verdict beside the status; a case without an
    equilibrium in reach has an empty verdict (not "unstable") and its reason as status."""
    study = tmp_path / "stability.toml"
    study.write_text(UNSTABLE + '\n[[case]]\nname = "far"\nlaw = "eq9"\nparams = "exact"\n'
                     'Fd = [0, 0, -1e6, 0, 0, 0]\n')
    out = tmp_path / "out"
    proc = run("stability", study, "--out", out, "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(out / "stability.csv").set_index("case")
    header, ref = _console_row(proc.stdout, "reference")
    column = header.index("linear")
    assert header[column + 1] == "status"
    _, unstable = _console_row(proc.stdout, "eq13_low_force")
    assert ref[column] == ("stable" if table.loc["reference"].stable else "unstable")
    assert unstable[column:column + 2] == ["unstable", "ok"] and not table.loc["eq13_low_force"].stable
    far = next(line for line in proc.stdout.splitlines() if line.split()[:1] == ["far"])
    assert str(table.loc["far"].reason) in far and "unstable" not in far and " stable" not in far
    assert "settled: not simulated here" in proc.stdout
