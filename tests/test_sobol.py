"""Sobol studies (``[montecarlo] method = "sobol"``, stewart_pin.montecarlo.sobol): the rows of
Saltelli's scheme mapped to each table's distribution, and the indices against what the laws'
structure implies: Eq. 9 with the pose measured reads no leg length, so leg-length offsets
explain none of its variance (exactly zero), while the platform mass explains most of it."""

from __future__ import annotations

import tomllib

import numpy as np
import pandas as pd
import pytest
from helpers import mc_study_head, run
from scipy import stats

from stewart_pin.errors import StudyError
from stewart_pin.montecarlo import parse_montecarlo, sample_trial

STUDY = mc_study_head("sobol", 0.3) + """
[montecarlo]
method = "sobol"
base_samples = 16
seed = 5
laws = ["eq9"]

[montecarlo.errors.platform_mass]
distribution = "uniform"
low = -0.5
high = 0.5

[montecarlo.errors.leg_length_offsets]
distribution = "normal"
std = 0.0001
truncate = 3.0

[montecarlo.errors.lower_leg_mass]
distribution = "fixed"
value = 0.1
"""


def test_the_trials_are_saltellis_rows_mapped_to_each_distribution():
    data = tomllib.loads(STUDY.replace("base_samples = 16", "base_samples = 1024"))
    s = parse_montecarlo(data, "sobol.toml")
    assert s.trials == 1024 * (2 + 2)  # two sources (the fixed table is none): N (G + 2)
    draws = [sample_trial(s, i) for i in range(0, s.trials, 4)]  # the A matrix's rows
    mass = np.array([d.values["platform_mass"] for d in draws])
    offsets = np.array([d.values["leg_length_offsets"] for d in draws])
    assert np.all([d.values["lower_leg_mass"] == 0.1 for d in draws])
    # a scrambled Sobol sequence is more even than random draws: a KS test holds easily
    assert stats.kstest(mass, stats.uniform(-0.5, 1.0).cdf).pvalue > 1e-6
    for k in range(6):
        assert stats.kstest(offsets[:, k] / 1e-4, stats.truncnorm(-3, 3).cdf).pvalue > 1e-6
    # Saltelli's structure: row 4j+1 is A with the first source's columns from B
    a, ab, b = sample_trial(s, 0), sample_trial(s, 1), sample_trial(s, 3)
    assert ab.values["platform_mass"] == b.values["platform_mass"]
    assert np.array_equal(ab.values["leg_length_offsets"], a.values["leg_length_offsets"])


@pytest.mark.parametrize("change, message", [
    (("base_samples = 16", "base_samples = 12"), "base_samples must be a power of 2"),
    (("method = \"sobol\"", "method = \"sobol\"\ntrials = 10"), "trials follows from base_samples"),
    (("method = \"sobol\"", "method = \"morris\""), "method must be one of 'random' | 'sobol'"),
])
def test_a_bad_sobol_table_is_one_error_line(change, message):
    old, new = change
    with pytest.raises(StudyError) as err:
        parse_montecarlo(tomllib.loads(STUDY.replace(old, new)), "sobol.toml")
    assert message in str(err.value) and "\n" not in str(err.value)


@pytest.mark.slow
def test_the_indices_follow_the_laws_structure(tmp_path):
    study = tmp_path / "sobol.toml"
    study.write_text(STUDY)
    proc = run("montecarlo", study, "--out", tmp_path / "out", "--workers", "1", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(tmp_path / "out" / "sobol.csv")
    assert (table.status == "ok").all() and (table.trials == 64).all()
    by = table.set_index(["output", "source"])
    for output in ("final_force_error_N", "max_real_pole_per_s"):
        # Eq. 9 with the pose measured reads no leg length: its runs do not change at all
        assert by.loc[(output, "leg_length_offsets"), "ST"] == 0.0
        assert by.loc[(output, "leg_length_offsets"), "S1"] == 0.0
        assert by.loc[(output, "platform_mass"), "ST"] > 0.5
    assert (tmp_path / "out" / "sobol.png").stat().st_size > 0


def test_the_shipped_sobol_study_has_twelve_sources_and_its_trial_count():
    from stewart_pin.montecarlo import load_montecarlo
    from stewart_pin.montecarlo.sobol import sources
    from stewart_pin.studies.reader import study_path

    s = load_montecarlo(study_path("sobol_errors"))
    assert len(sources(s.errors)) == 12 and s.base_samples == 512
    assert s.trials == 512 * (12 + 2) == len(s.sobol_rows)
