"""The findings report: its boundary rule, and the command end to end on a short study."""

import os
import re
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from stewart_pin.cli.main import main
from stewart_pin.columns import WRENCH
from stewart_pin.robustness.findings import (
    BOUNDARY_SHARE,
    FORCE_TOLERANCE,
    ConditionRun,
    boundaries,
    verdict_rows,
)

STUDY = """
[study]
name = "tiny"
duration = 0.3
[task]
Fd = [40.0, -25.0, -500.0, 10.0, -6.0, 4.0]
[varying_stiffness]
gp_times_fd = 30.0
gi_times_fd = 300.0
error_space = "normalized"
[estimates.table1]
platform_mass = 10.0
[[case]]
name = "reference"
law = "eq9"
params = "exact"
[[case]]
name = "eq13_normalized"
law = "eq13"
params = "table1"
[[case]]
name = "eq13_leg"
law = "eq13"
params = "table1"
error_space = "leg"
gp_times_fd = 200.0
gi_times_fd = 2000.0
"""

MC = """
[study]
name = "tiny_mc"
duration = 0.2
[task]
Fd = [0.0, 0.0, -500.0, 0.0, 0.0, 0.0]
[varying_stiffness]
gp_times_fd = 30.0
gi_times_fd = 300.0
error_space = "normalized"
[montecarlo]
trials = 2
laws = ["eq13"]
[montecarlo.errors.base_anchors]
distribution = "normal"
std = 1e-6
truncate = 3.0
"""


def test_boundary_is_the_largest_size_passing_with_every_smaller_one():
    mc = pd.DataFrame({"family": "anchors", "law": "x", "size_m": [1e-4, 1e-6, 1e-5, 1e-3],
                       "share_both": [0.9, 1.0, BOUNDARY_SHARE, 1.0], "trials": 100})
    row = boundaries(mc).iloc[0]
    assert row.largest_passing_size_m == 1e-5  # 1e-3 passes again but 1e-4 does not
    none = boundaries(mc.assign(share_both=0.5)).iloc[0]
    assert np.isnan(none.largest_passing_size_m)


def _hand_made_condition() -> ConditionRun:
    """A condition whose verdicts the rule's text decides by hand (module docstring of
    findings: stable and settled, final wrench within 1 % of the reference's, reproducible).
    The reference ends at Fe = (0, 0, -476, 0, 0, 0); the cases' figures are chosen about
    each threshold."""
    ref_final = np.array([0.0, 0.0, -476.0, 0.0, 0.0, 0.0])
    cases = {  # name: (final wrench, settled, reason of the steady state, reproducible)
        "holds": (ref_final + [0, 0, 4.7, 0, 0, 0], True, "", True),  # 0.99 % off
        "off_by_1_1pct": (ref_final + [0, 0, -5.2, 0, 0, 0], True, "", True),  # 1.09 % off
        "lateral": (ref_final + [3.0, 0, 0, 0, 0, 4.0], True, "", True),  # 5 / 476 = 1.05 % off
        "unstable": (ref_final, False, "linear loop unstable (pole +0.9 1/s)", True),
        "fragile": (ref_final, True, "", False),
    }
    study = SimpleNamespace(name="hand", reference="reference",
                            groups={"reference": "main", **{n: "main" for n in cases}})

    def result(name, final):
        data = pd.DataFrame([np.zeros(6), final], columns=list(WRENCH))
        case = SimpleNamespace(name=name, law="eq13" if name != "reference" else "eq9",
                               params_name="exact" if name == "reference" else "table1",
                               gains=SimpleNamespace(error_space="leg"))
        return SimpleNamespace(case=case, data=data, status="ok")

    results = [result("reference", ref_final)] + [result(n, c[0]) for n, c in cases.items()]
    steady = pd.DataFrame([{"case": "reference", "settled": True, "reason": "", "linear_stable": True,
                            "max_real_pole_per_s": -7.0}] +
                          [{"case": n, "settled": c[1], "reason": c[2], "linear_stable": c[1],
                            "max_real_pole_per_s": -7.0 if c[1] else 0.9} for n, c in cases.items()])
    sens = pd.DataFrame([{"case": n, "reproducible": c[3], "note": "" if c[3] else "not reproducible"}
                         for n, c in cases.items()] + [{"case": "reference", "reproducible": True, "note": ""}])
    return ConditionRun(study, SimpleNamespace(results=results), steady, sens)  # type: ignore[arg-type]


def test_verdict_rule_on_a_hand_made_condition():
    v = verdict_rows(_hand_made_condition()).set_index("case")
    assert "reference" not in v.index
    assert dict(v.verdict) == {"holds": "holds", "off_by_1_1pct": "fails", "lateral": "fails",
                               "unstable": "fails", "fragile": "fails"}
    assert v.loc["holds", "reason"] == ""
    assert v.loc["holds", "final_to_reference_pct"] == pytest.approx(100 * 4.7 / 476.0)
    assert v.loc["off_by_1_1pct", "reason"] == "final wrench 1.09 % from the reference's"
    assert v.loc["lateral", "final_to_reference_pct"] == pytest.approx(100 * 5.0 / 476.0)  # all six count
    assert v.loc["unstable", "reason"] == "linear loop unstable (pole +0.9 1/s)"
    assert v.loc["fragile", "reason"] == "not reproducible"


@pytest.mark.slow
def test_robustness_command_writes_findings_computed_by_its_rule(tmp_path, capsys):
    study, mc_file = tmp_path / "tiny.toml", tmp_path / "tiny_mc.toml"
    study.write_text(STUDY)
    mc_file.write_text(MC)
    assert main(["montecarlo", str(mc_file), "--out", str(tmp_path / "mc"), "--workers", "1",
                 "--quiet"]) == 0
    out = tmp_path / "findings"
    assert main(["robustness", str(study), "--montecarlo", str(tmp_path / "mc"), "--out", str(out),
                 "--quiet"]) == 0
    text = (out / "findings.md").read_text()
    stamp = text.splitlines()[2]  # under the title: the run's code, date, machine and load
    assert re.fullmatch(r"Generated by stewart-pin \S+(, commit \S+)? on \S+; (\d+) cores, .+; "
                        r"load average [\d.]+ / [\d.]+ / [\d.]+ \(1 / 5 / 15 min\) at the end of the run\.",
                        stamp), stamp
    assert f"; {os.cpu_count()} cores, " in stamp
    v = pd.read_csv(out / "verdicts.csv").set_index("case")
    assert f"| eq13_normalized | {v.loc['eq13_normalized', 'verdict']} |" in text  # the page shows the table's
    for name, row in v.iterrows():  # the verdict is the rule applied to the row's figures
        rule = (row.linear_stable == True and row.settled and row.reproducible  # noqa: E712
                and row.final_to_reference_pct <= 100 * FORCE_TOLERANCE)
        assert (row.verdict == "holds") == bool(rule), name
    assert v.loc["eq13_leg", "linear_stable"] == False  # noqa: E712  (the +0.9 1/s pole)
    assert v.loc["eq13_leg", "verdict"] == "fails"
    mc = pd.read_csv(out / "montecarlo.csv")
    assert list(mc.law) == ["eq13_normalized"] and mc.trials.iloc[0] == 2
    assert (out / "boundaries.png").is_file() and (out / "claims.csv").is_file()
