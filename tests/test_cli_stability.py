"""``stewart-pin stability`` through a subprocess."""

import numpy as np
import pandas as pd
import pytest
from helpers import assert_one_line_error, run, two_case_study

from stewart_pin.studies.reader import study_path

TINY = two_case_study("tiny", 0.2) + """
[stability]
case = "eq13"
platform_mass_ratio = [0.5, 1.0]
leg_mass_ratio = { start = 0.8125, stop = 1.0, num = 2 }
gp_times_fd = [-100.0, 100.0]
gi_times_fd = [500.0, 1000.0]
simulate = 2
sim_duration = 0.2
"""


@pytest.mark.slow
def test_paper_study_tables_and_report(tmp_path):
    out = tmp_path / "out"
    proc = run("stability", study_path("paper"), "--out", out, "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in ("stability.csv", "poles.csv", "report.md"):
        assert (out / name).stat().st_size > 0, name
    assert not (out / "stability_map.png").exists()  # no [stability] section: no map
    table = pd.read_csv(out / "stability.csv", keep_default_na=False)
    for column in ("case", "law", "params", "max_real_pole_per_s", "min_damping_ratio", "stable"):
        assert column in table.columns
    ref = table.set_index("case").loc["reference"]
    assert str(ref.stable) == "True" and float(ref.max_real_pole_per_s) < 0
    # Eq. 9 with the exact model makes the loop Eq. 4 with the environment on every axis:
    # Mx s^2 + (Bx + Be) s + (Kx + Ke) = 50 s^2 + 1050 s + 105000
    poles = pd.read_csv(out / "poles.csv")
    ref_poles = poles[(poles.case == "reference") & (poles.model == "continuous")]
    s = ref_poles.real_per_s.to_numpy() + 1j * ref_poles.imag_rad_per_s.to_numpy()
    roots = np.roots([50.0, 1050.0, 105000.0])
    assert len(s) == 12
    for p in s:
        assert np.min(np.abs(roots - p) / np.abs(roots)) < 1e-6, p
    report = (out / "report.md").read_text()
    assert "paper" in report and "log(z)" in report and "| reference |" in report
    # the reduced loop is said in the report itself, not only in a docstring
    assert "**Reduced loop.**" in report and "left out of the linearized loop" in report
    assert "reference" in proc.stdout and str(out) in proc.stdout


@pytest.mark.slow
def test_sweep_writes_map_and_agreement(tmp_path):
    study = tmp_path / "tiny.toml"
    study.write_text(TINY)
    proc = run("stability", study, cwd=tmp_path)  # default output folder, progress lines
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "stewart-pin-out" / "tiny-stability"
    grid = pd.read_csv(out / "stability_map.csv")
    assert len(grid) == 16
    assert sorted(grid.leg_mass_ratio.unique()) == [0.8125, 1.0]
    assert grid.Gp.abs().max() == pytest.approx(100.0 / 500.0)
    agreement = pd.read_csv(out / "map_agreement.csv")
    assert len(agreement) == 2
    for column in ("stable", "simulation_settled", "agree", "simulation_reason"):
        assert column in agreement.columns
    assert (out / "stability_map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text()
    assert "16 points" in report and f"{int(agreement.agree.sum())} of 2 points agree" in report
    assert "stability map" in proc.stderr  # progress lines when stderr is not a terminal


@pytest.mark.slow
@pytest.mark.parametrize("edit, names", [
    (lambda s: s.replace("simulate = 2", "simulations = 2"), ["[stability]", "simulations"]),
    (lambda s: s.replace("[0.5, 1.0]", "[-0.5, 1.0]"), ["[stability] platform_mass_ratio"]),
    (lambda s: s.replace('case = "eq13"', 'case = "reference"'), ["[stability] case", "eq9"]),
    (lambda s: s.replace("simulate = 2", 'simulate = "two"'), ["[stability] simulate"]),
    (lambda s: s.replace("num = 2 }", "num = 2.5 }"), ["[stability] leg_mass_ratio", "num"]),
    # size limits (stewart_pin.studies.limits), refused before the grid is made or anything runs
    (lambda s: s.replace("num = 2 }", "num = 10000000000 }"),
     ["[stability] leg_mass_ratio num = 10000000000 is above the limit of 1000000",
      "MAX_MAP_POINTS"]),
    (lambda s: s.replace("[0.5, 1.0]", "{ start = 0.5, stop = 1.0, num = 1000 }")
     .replace("[-100.0, 100.0]", "{ start = -100, stop = 100, num = 1000 }"),
     ["[stability] the map's points", "= 4000000 is above the limit of 1000000"]),
    (lambda s: s.replace("simulate = 2", "simulate = 1000000"),
     ["[stability] simulate = 1000000 is above the limit of 10000", "MAX_SIMULATED_POINTS"]),
    (lambda s: s.replace("sim_duration = 0.2", "sim_duration = 1e9"),
     ["[stability] sim_duration = 1e+09 s is above the limit", "MAX_DURATION_S"]),
], ids=["unknown_key", "negative_ratio", "not_eq13", "wrong_type", "bad_grid_table",
        "grid_num_limit", "map_points_limit", "simulate_limit", "sim_duration_limit"])
def test_bad_stability_settings(tmp_path, edit, names):
    study = tmp_path / "bad.toml"
    study.write_text(edit(TINY))
    proc = run("stability", study, "--out", tmp_path / "out", cwd=tmp_path)
    assert_one_line_error(proc, str(study), *names)
    assert not (tmp_path / "out").exists()  # nothing ran


@pytest.mark.slow
def test_the_analysis_is_computed_apart_from_the_files(tmp_path, monkeypatch, sm):
    """``analyse_stability`` writes nothing; ``report_markdown`` of its result is what
    ``write_stability_report`` writes."""
    import tomllib

    from stewart_pin.outputs.stability_report import analyse_stability, report_markdown, write_stability_report
    from stewart_pin.studies.reader import parse_study

    study = parse_study(tomllib.loads(TINY.replace("simulate = 2", "simulate = 1")), "tiny.toml")
    monkeypatch.chdir(tmp_path)
    result = analyse_stability(study, sm)
    assert list(tmp_path.iterdir()) == []
    assert list(result.table["case"]) == ["reference", "eq13"] and len(result.grid) == 16
    assert len(result.agreement) == 1
    write_stability_report(study, tmp_path / "out", sm)
    assert (tmp_path / "out" / "report.md").read_text() == report_markdown(result)
    written = pd.read_csv(tmp_path / "out" / "stability_map.csv")
    assert np.allclose(written["max_real_pole_per_s"], result.grid["max_real_pole_per_s"])


def test_the_integral_baseline_has_its_modes_in_the_report(tmp_path):
    """An ``eq10_integral`` case through ``stewart-pin stability``: stable, and with the
    exact model at ``Fd = 0`` (the loop rests at ``x0``) six continuous poles at
    ``-rho sigma`` (``sigma = (Bx + Be) / (2 Mx) = 10.5 /s``), within the filtered
    derivative's shift (~1e-3 at 100 Hz: tests/test_integral.py)."""
    study = tmp_path / "integral.toml"
    study.write_text(two_case_study("integral", 0.2) + """
[integral]
rho = 0.6

[[case]]
name = "integral"
law = "eq10_integral"
params = "table1"

[[case]]
name = "integral_exact"
law = "eq10_integral"
params = "exact"
Fd = [0, 0, 0, 0, 0, 0]
""")
    out = tmp_path / "out"
    proc = run("stability", study, "--out", out, "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(out / "stability.csv", keep_default_na=False).set_index("case")
    assert table.loc["integral", "law"] == "eq10_integral"
    assert str(table.loc["integral", "stable"]) == "True"
    poles = pd.read_csv(out / "poles.csv")
    exact = poles[(poles.case == "integral_exact") & (poles.model == "continuous")]
    s = exact.real_per_s.to_numpy() + 1j * exact.imag_rad_per_s.to_numpy()
    assert np.sum(np.abs(s + 0.6 * 10.5) < 1.2e-3 * 0.6 * 10.5) == 6
