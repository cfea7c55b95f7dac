"""The findings report: its boundary rule, and the command end to end on a short study."""

import numpy as np
import pandas as pd

from stewart_pin.cli.main import main
from stewart_pin.montecarlo.findings import BOUNDARY_SHARE, FORCE_TOLERANCE, boundaries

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
    assert "| eq13_normalized | holds |" in text or "| eq13_normalized | fails |" in text
    v = pd.read_csv(out / "verdicts.csv").set_index("case")
    for name, row in v.iterrows():  # the verdict is the rule applied to the row's figures
        rule = (row.linear_stable == True and row.settled and row.reproducible  # noqa: E712
                and row.final_to_reference_pct <= 100 * FORCE_TOLERANCE)
        assert (row.verdict == "holds") == bool(rule), name
    assert v.loc["eq13_leg", "linear_stable"] == False  # noqa: E712  (the +0.9 1/s pole)
    assert v.loc["eq13_leg", "verdict"] == "fails"
    mc = pd.read_csv(out / "montecarlo.csv")
    assert list(mc.law) == ["eq13_normalized"] and mc.trials.iloc[0] == 2
    assert (out / "boundaries.png").is_file() and (out / "claims.csv").is_file()
