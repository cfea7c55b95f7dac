"""``[montecarlo.vary."KEY"]`` refuses, when the file is read, a distribution whose support
leaves the key's domain (stewart_pin.montecarlo.tasks.DOMAINS, check_domain).

Checked against the sections' own reader (each key's domain as ``--set`` finds it: a value
at or past the bound refused, one inside accepted), and against the sampler: a refused
table is one whose draws do leave the domain in some trial, though trial 0's need not.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from helpers import mc_study_head

from stewart_pin.errors import StudyError
from stewart_pin.montecarlo import parse_montecarlo
from stewart_pin.montecarlo.tasks import DOMAINS, SIGNAL_DOMAINS, UNITS, Vary, sample_tasks
from stewart_pin.studies.overrides import apply_overrides
from stewart_pin.studies.reader import parse_settings

BASE = mc_study_head("domains", 0.05) + """
[integral]
rho = 1.0

[montecarlo]
trials = 4
seed = 11
laws = ["eq10"]
"""
NUMERIC = [k for k, unit in UNITS.items() if unit != "" or k.startswith("varying_stiffness.g")
           or k == "integral.rho"]
"""The keys a trial may draw that take numbers (the others are labels)."""
SIX = ("task.Fd", "task.start", "environment.location", "sensing.force_bias")
THREE = ("environment.point",)
PLANE = ("environment.point", "environment.Kt", "environment.Bt", "environment.friction", "task.press")
"""The keys of a plane (and of its task's force along the normal): read against a plane."""
PLANE_BASE = BASE.replace("[environment]\n", '[environment]\nkind = "plane"\nnormal = [0.0, 0.0, -1.0]\n'
                          'point = [0.0, 0.0, 0.5]\n').replace("location = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]\n", "")
PLANE_BASE = PLANE_BASE.replace("Fd = [0.0, 0.0, -500.0, 0.0, 0.0, 0.0]", "press = 500.0")
DIRECTIONS = ("environment.normal",)
"""Drawn as a cone about an axis, not as numbers (its zero is refused by the plane's reader)."""


def _reads(key: str, value: float) -> bool:
    """Whether the sections' reader takes ``key = value`` (six, or three, of it for a vector key)."""
    size = 6 if key in SIX else 3 if key in THREE else 1
    text = f"[{', '.join([repr(value)] * size)}]" if size > 1 else repr(value)
    base = PLANE_BASE if key in PLANE else BASE
    try:
        parse_settings(apply_overrides(tomllib.loads(base), [f"{key}={text}"]), "x.toml")
    except StudyError:
        return False
    return True


def _domain(key: str) -> str | None:
    """The key's domain as the Monte Carlo tables state it: :data:`DOMAINS`, or for a sensing
    or actuation key :data:`SIGNAL_DOMAINS` (its Nyquist bound is far above the values tried)."""
    if key in SIGNAL_DOMAINS:
        domain = SIGNAL_DOMAINS[key][1]
        return "non-negative" if domain in ("nyquist", "non-negative", "whole") else domain
    return DOMAINS.get(key)


@pytest.mark.parametrize("key", [k for k in NUMERIC if k not in DIRECTIONS])
def test_each_keys_domain_is_the_one_its_section_reads(key):
    """``positive``: 0 refused, a small positive value taken; ``non-negative``: -1 refused, 0
    taken; unbounded: -1 and 0 taken."""
    domain = _domain(key)
    assert _reads(key, 0.5)
    assert _reads(key, 0.0) == (domain in (None, "non-negative"))
    assert _reads(key, -1.0) == (domain is None)


def _study(table: str):
    return parse_montecarlo(tomllib.loads(BASE + table), "x.toml")


def _ids(value):
    """Test ids: the key and the distribution's kind (not the table's text)."""
    return value if isinstance(value, str) and "\n" not in value else None


def _refused(table: str) -> str:
    with pytest.raises(StudyError) as err:
        _study(table)
    return str(err.value)


REFUSED = [
    # uniform: its support [low, high] reaches below 0 (or to 0 for a positive key)
    ("environment.Ke", 'distribution = "uniform"\nlow = -1e5\nhigh = 1e6', "uniform", "> 0"),
    ("environment.Ke", 'distribution = "uniform"\nlow = 0.0\nhigh = 1e6', "uniform", "> 0"),
    ("impedance.Kx", 'distribution = "uniform"\nlow = [4000.0, 4000.0, -1.0, 4000.0, 4000.0, 4000.0]\n'
                     'high = [6000.0, 6000.0, 6000.0, 6000.0, 6000.0, 6000.0]', "uniform", "> 0"),
    ("environment.Be", 'distribution = "uniform"\nlow = -1.0\nhigh = 10.0', "uniform", ">= 0"),
    # normal: unbounded support, so refused for a bounded key unless truncated inside it
    ("environment.Ke", 'distribution = "normal"\nstd = 1.0', "normal", "> 0"),
    ("integral.rho", 'distribution = "normal"\nstd = 0.1', "normal", "> 0"),
    ("environment.Ke", 'distribution = "normal"\nstd = 5e4\ntruncate = 3.0', "normal", "> 0"),
    # choice: one value outside
    ("impedance.Mx", 'distribution = "choice"\nvalues = [50.0, -50.0]', "choice", "> 0"),
    ("varying_stiffness.cutoff_hz", 'distribution = "choice"\nvalues = [20.0, 0.0]', "choice", "> 0"),
]


@pytest.mark.parametrize("key, body, kind, bound", REFUSED, ids=_ids)
def test_a_support_outside_the_domain_is_refused_when_read(key, body, kind, bound):
    text = _refused(f'[montecarlo.vary."{key}"]\n{body}\n')
    assert "\n" not in text and text.startswith(f'x.toml: [montecarlo.vary."{key}"]')
    assert f'distribution "{kind}"' in text and f"{key} {bound}" in text, text


ACCEPTED = [
    ("environment.Ke", 'distribution = "uniform"\nlow = 1e4\nhigh = 1e6'),
    ("environment.Be", 'distribution = "uniform"\nlow = 0.0\nhigh = 10.0'),  # 0 is in its domain
    ("environment.Ke", 'distribution = "loguniform"\nlow = 1e-3\nhigh = 1e6'),  # always > 0
    ("environment.Ke", 'distribution = "normal"\nstd = 2e4\ntruncate = 3.0'),  # 1e5 - 6e4 > 0
    ("task.start", 'distribution = "normal"\nstd = 0.001'),  # unbounded key: no truncate needed
    ("varying_stiffness.gp_times_fd", 'distribution = "uniform"\nlow = -10.0\nhigh = 10.0'),
    ("impedance.Mx", 'distribution = "choice"\nvalues = [40.0, 60.0]'),
]


@pytest.mark.parametrize("key, body", ACCEPTED, ids=_ids)
def test_a_support_inside_the_domain_is_read(key, body):
    study = _study(f'[montecarlo.vary."{key}"]\n{body}\n')
    assert [v.key for v in study.varies] == [key]


def test_a_key_of_a_section_the_file_does_not_give_is_drawn_about_its_default():
    """``integral.rho`` in a study without ``[integral]``: ``normal`` draws about the default
    rho (1.0), truncated at 3 std of 0.1 (within [0.7, 1.3]); a truncation reaching 0 refused."""
    base = BASE.replace("[integral]\nrho = 1.0\n", "")
    assert "[integral]" not in base
    table = '[montecarlo.vary."integral.rho"]\ndistribution = "normal"\nstd = 0.1\ntruncate = {t}\n'
    study = parse_montecarlo(tomllib.loads(base + table.format(t=3.0)), "x.toml")
    draws = np.array([sample_tasks(study.varies, study.seed, trial)["integral.rho"] for trial in range(200)])
    assert np.all(np.abs(draws - 1.0) <= 0.3) and abs(draws.mean() - 1.0) < 0.05
    with pytest.raises(StudyError, match=r"integral\.rho > 0"):
        parse_montecarlo(tomllib.loads(base + table.format(t=10.0)), "x.toml")


def test_a_refused_table_draws_outside_in_some_trial_not_necessarily_the_first():
    """The uniform on ``[-1e5, 1e6]`` for Ke (the first refused above): with a master seed
    whose trial 0 draws a positive stiffness, the sampler itself, run on the table as the file
    gives it, draws a negative one in some of 100 trials, so a check of the first draw alone
    would have let it through; the file with that seed is refused."""
    vary = Vary("environment.Ke", "uniform", [1e5] * 6, {"low": -1e5, "high": 1e6})

    def draws(seed):
        return np.array([sample_tasks((vary,), seed, trial)["environment.Ke"] for trial in range(100)])

    seed = next(s for s in range(100) if (draws(s)[0] > 0).all())
    assert (draws(seed) <= 0).any()
    table = '[montecarlo.vary."environment.Ke"]\ndistribution = "uniform"\nlow = -1e5\nhigh = 1e6\n'
    with pytest.raises(StudyError, match=r"environment\.Ke > 0"):
        parse_montecarlo(tomllib.loads(BASE.replace("seed = 11", f"seed = {seed}") + table), "x.toml")
