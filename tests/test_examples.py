"""Every script under examples/ runs as a user would run it, and writes what it says."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))
WRITES = {"01_one_case.py": ["one_case_force.png"], "02_study_tables.py": ["study_metrics.csv"],
          "03_gain_sweep.py": [],
          "04_small_montecarlo.py": ["montecarlo/summary.csv", "montecarlo/trials.csv"]}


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
