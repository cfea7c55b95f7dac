"""One file per study: a study file with ``[[case]]`` and ``[estimates]`` also carries
``[montecarlo]``; ``stewart-pin montecarlo`` runs its laws over the file's own sections, as
it does for the same sections written as a Monte Carlo file alone."""

import pandas as pd
import pytest
from helpers import run_in_process, two_case_study

from stewart_pin.montecarlo import load_montecarlo
from stewart_pin.studies.reader import load_study

MONTECARLO = """
[montecarlo]
trials = 2
seed = 4
laws = ["eq10", "eq13"]

[montecarlo.errors.platform_mass]
distribution = "uniform"
low = -0.3
high = 0.3
"""
KERNEL = 'duration = 0.05\nkernel = "taskspace"\nreference = "reference"\nclaims = "none"'


def _files(tmp_path):
    """The study with [[case]], [estimates] and [montecarlo]; the same closed-loop sections
    with [montecarlo] alone (the Monte Carlo file a user had to write beside it)."""
    whole = two_case_study("bench", 0.05).replace("duration = 0.05", KERNEL) + MONTECARLO
    study = tmp_path / "bench.toml"
    study.write_text(whole)
    alone = whole.split("[estimates.table1]")[0].replace(
        '\nreference = "reference"\nclaims = "none"', "") + MONTECARLO
    mc = tmp_path / "bench_mc.toml"
    mc.write_text(alone)
    return study, mc


def test_a_study_file_with_montecarlo_reads_as_the_montecarlo_file_alone(tmp_path):
    study, mc = _files(tmp_path)
    whole, alone = load_montecarlo(study), load_montecarlo(mc)
    assert "[[case]]" not in mc.read_text() and "[estimates" not in mc.read_text()
    assert whole.resolved == alone.resolved
    assert whole.laws == alone.laws == ("eq10", "eq13") and whole.trials == 2
    # and the file is still a closed-loop study, its [montecarlo] kept aside
    loaded = load_study(study)
    assert [c.name for c in loaded.cases] == ["reference", "eq13"]
    assert loaded.extensions["montecarlo"]["trials"] == 2


@pytest.mark.slow
def test_montecarlo_of_a_study_file_runs_the_same_trials(tmp_path, capsys):
    study, mc = _files(tmp_path)
    tables = []
    for path, out in ((study, tmp_path / "whole"), (mc, tmp_path / "alone")):
        proc = run_in_process(capsys, "montecarlo", path, "--out", out, "--workers", "1", "--quiet")
        assert proc.returncode == 0, proc.stderr
        tables.append(pd.read_parquet(out / "trials.parquet").drop(columns="wall_time_s"))
    pd.testing.assert_frame_equal(tables[0], tables[1])
    proc = run_in_process(capsys, "simulate", study, "--out", tmp_path / "sim", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "[montecarlo] is not run by simulate" in proc.stderr
    assert set(pd.read_csv(tmp_path / "sim" / "metrics.csv").case) == {"reference", "eq13"}
