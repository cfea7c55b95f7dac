"""Every column of every table carries its unit in its name, and the table of the
time-series columns on the outputs page (docs/outputs.md) is the code's list (a second
source, read from the text); the unit suffixes the page lists are those the rule knows."""

import dataclasses
import re
from pathlib import Path

import numpy as np
import pandas as pd

from stewart_pin import columns as col
from stewart_pin.analysis.stability import stability_tables
from stewart_pin.montecarlo import SUMMARY_METRICS, trial_columns
from stewart_pin.montecarlo.summaries import envelope_table
from stewart_pin.montecarlo.trial import SERIES_COLUMN
from stewart_pin.robustness.findings import boundaries
from stewart_pin.simulation.case import COLUMNS
from stewart_pin.studies.reader import load_study, study_path
from stewart_pin.studies.run import run_study

OUTPUTS_PAGE = Path(__file__).resolve().parents[1] / "docs" / "outputs.md"
UNIT = re.compile(r"_(s|m|rad|m_per_s|rad_per_s|N|Nm|N_per_m|Nm_per_rad|per_s|pct)$")
"""The unit suffixes the outputs page lists."""
UNITLESS = {"case", "law", "params", "group", "status", "reason", "settled", "reference_case",
            "reproducible", "sensitivity_note", "linear_stable", "steady_state_reason", "trial",
            "seed", "model", "stable", "stable_continuous", "min_damping_ratio",
            "min_damping_ratio_continuous", "zeta", "n", "family", "trials", "verdict_check"}
"""Labels, flags, counts and damping ratios: no unit."""
RELATIVE = re.compile(r"^(err_[a-z_]+_(mass|inertia)|share_[a-z_0-9]+)$")
"""The Monte Carlo's relative errors of masses and inertias, shares of trials: no unit."""


def without_unit(names) -> list[str]:
    return [c for c in names if not (UNIT.search(c) or c in UNITLESS or RELATIVE.match(c))]


def page_timeseries_columns() -> list[str]:
    """The names in the page's time-series table, ``a1_x``..``a6_x`` ranges expanded."""
    text = OUTPUTS_PAGE.read_text()
    table = text.split("`timeseries.csv` (one row per control sample")[1].split("\n\n")[1]
    names = []
    for line in table.splitlines()[2:]:
        cell = line.split("|")[1]
        for a, b in re.findall(r"`([^`]+)`(?:\.\.`([^`]+)`)?", cell):
            if not b:
                names.append(a)
                continue
            (pa, ka, ua), (pb, kb, ub) = (re.fullmatch(r"([a-z]+)(\d)(_.*)", n).groups() for n in (a, b))
            assert (pa, ua) == (pb, ub)
            names += [f"{pa}{k}{ua}" for k in range(int(ka), int(kb) + 1)]
    return names


def test_outputs_page_lists_the_time_series_columns_in_order():
    assert page_timeseries_columns() == list(COLUMNS)


def test_outputs_page_lists_the_unit_suffixes_of_the_rule():
    text = OUTPUTS_PAGE.read_text()
    listed = text.split("carries it at the end of its name:")[1].split(". A name without")[0]
    suffixes = re.findall(r"`_([A-Za-z_]+)`", listed)
    assert set(suffixes) == set(UNIT.pattern.split("(")[1].split(")")[0].split("|"))


def test_every_column_of_the_tables_has_its_unit(sm):
    """The tables of ``simulate``/``paper`` (time series, metrics with the steady state and
    the sensitivity), ``stability`` (stability, poles), ``montecarlo`` (trials, summary
    metrics, envelope) and the findings' boundaries: each name ends with a unit, or is a
    label, flag, count or relative error."""
    study = load_study(study_path("paper"))
    cases = tuple(dataclasses.replace(c, duration=0.05) for c in study.cases[:2])
    run = run_study(dataclasses.replace(study, cases=cases), sm)
    stability, poles = stability_tables(cases, sm)
    envelope = envelope_table(pd.DataFrame({"law": ["eq9"], "status": ["ok"],
                                            SERIES_COLUMN: [np.zeros(3)]}), ["eq9"], 0.01, 0.02)
    bounds = boundaries(pd.DataFrame({"family": ["anchors"], "law": ["eq13_leg"], "size_m": [1e-4],
                                      "share_both": [1.0], "trials": [10]}))
    tables = {"timeseries": run.timeseries.columns, "metrics": run.metrics.columns,
              "stability": stability.columns, "poles": poles.columns, "trials": trial_columns(),
              "summary metrics": SUMMARY_METRICS, "envelope": envelope.columns,
              "boundaries": bounds.columns}
    assert len(run.metrics) == 2 and len(poles) > 0
    for name, names in tables.items():
        assert without_unit(names) == [], name


def test_the_rule_tells_a_unit_from_none():
    """The check above can fail: the old names had no unit."""
    assert without_unit(["Fe_z", "t", "ss_impedance_error", "min_stiffness_z", "max_real_pole",
                         "err_base_anchor1_x", "noise_l"]) == ["Fe_z", "t", "ss_impedance_error",
                                                                "min_stiffness_z", "max_real_pole",
                                                                "err_base_anchor1_x", "noise_l"]
    assert without_unit([col.FORCE_Z, col.STIFFNESS_Z, "err_platform_mass", "zeta"]) == []
