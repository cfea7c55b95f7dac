"""Every script under examples/ runs as a user would run it, and writes what it says."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))
WRITES = {"01_one_case.py": ["one_case_force.png"], "02_study_tables.py": ["study_metrics.csv"],
          "03_gain_sweep.py": [],
          "04_small_montecarlo.py": ["montecarlo/summary.csv", "montecarlo/trials.csv"],
          "05_own_law.py": ["own_law_metrics.csv"]}


def test_every_example_is_listed():
    assert [p.name for p in EXAMPLES] == sorted(WRITES)


@pytest.mark.slow
@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, str(script), str(out)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    for name in WRITES[script.name]:
        assert (out / name).stat().st_size > 0, name


@pytest.mark.slow
def test_own_law_example_matches_the_builtin(tmp_path):
    """05_own_law.py: the law file's Eq. 10 and the built-in one, the same run and poles."""
    import re

    import pandas as pd

    script = next(p for p in EXAMPLES if p.name == "05_own_law.py")
    proc = subprocess.run([sys.executable, str(script), str(tmp_path)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    apart = float(re.search(r"apart by at most (\S+) relative", proc.stdout).group(1))
    assert apart <= 1e-9
    poles = re.findall(r"pole (\S+) 1/s, stable: (\w+)", proc.stdout)
    assert len(poles) == 2 and poles[0][1] == poles[1][1] == "True"
    assert abs(float(poles[0][0]) - float(poles[1][0])) <= 1e-5 * abs(float(poles[0][0]))  # 6 decimals
    metrics = pd.read_csv(tmp_path / "own_law_metrics.csv")
    assert list(metrics["case"]) == ["eq10", "own_eq10"]
    a, b = metrics["final_force_z_N"]
    assert abs(a - b) <= 1e-9 * abs(a)
