"""Every script under examples/ runs as a user would run it, and what it prints and writes is
right: its numbers against a second computation made here (the Python kernel against the
compiled one it runs, numpy's linear verdict against python-control's, pandas' aggregation of
the trials against the summary), its files present and parsable, its tables read back."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


def _run(script: Path, tmp_path: Path) -> tuple[str, Path]:
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, str(script), str(out)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    return proc.stdout, out


def _number(pattern: str, text: str) -> float:
    found = re.search(pattern, text)
    assert found, (pattern, text)
    return float(found.group(1))


def _check_one_case(stdout: str, out: Path, sm) -> None:
    """Eq. 13 with Table 1's estimates, 0.5 s: the final force as the Python kernel (the
    oracle) gives it, to the printed 0.1 N; the verdict as the numpy route gives it, to the
    printed 0.01 1/s; the figure a PNG of the size Matplotlib saves."""
    import matplotlib.image

    import stewart_pin as sp
    from stewart_pin.analysis.linear_fast import fast_linear_verdict

    case = sp.Case.make("eq13", Fd=[0, 0, -500, 0, 0, 0], duration=0.5,
                        params=sp.table1_estimates(), gains=(0.4, 4.0))
    assert stdout.startswith("ok final Fe_z = ")
    oracle = sp.run_case(case, sm, kernel="python").data["Fe_z_N"].iloc[-1]
    assert abs(_number(r"final Fe_z = (-?[\d.]+) N", stdout) - oracle) <= 0.05 + 1e-6
    v = fast_linear_verdict(case, sm)
    assert f"linear loop ({v.model}):" in stdout and f"stable: {v.stable}" in stdout
    assert abs(_number(r"pole (-?[\d.]+) 1/s", stdout) - v.max_real_pole) <= 0.005 + 1e-6
    image = matplotlib.image.imread(out / "one_case_force.png")
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
    assert f"wrote {out / 'one_case_force.png'}" in stdout


def _check_study_tables(stdout: str, out: Path, sm) -> None:
    """The paper's main cases at 0.3 s: the CSV read back has them, each ``ok``, its final
    forces the printed ones and the reference case's the Python kernel's."""
    import dataclasses

    import stewart_pin as sp

    study = sp.load_study(sp.study_path("paper"))
    main = study.in_group("main")
    metrics = pd.read_csv(out / "study_metrics.csv")
    assert list(metrics["case"]) == [c.name for c in main]
    assert list(metrics["law"]) == [c.law for c in main] and (metrics["status"] == "ok").all()
    printed = {line.split()[0]: float(line.split()[3]) for line in stdout.splitlines()
               if len(line.split()) == 4 and line.split()[2] == "ok"}
    assert printed.keys() == set(metrics["case"])
    for row in metrics.itertuples():
        assert abs(printed[row.case] - row.final_force_z_N) <= 1e-6 * abs(row.final_force_z_N)
    reference = dataclasses.replace(main[0], duration=0.3)
    oracle = sp.run_case(reference, sm, kernel="python").data["Fe_z_N"].iloc[-1]
    assert metrics["final_force_z_N"].iloc[0] == pytest.approx(oracle, rel=1e-6)


def _check_gain_sweep(stdout: str, out: Path, sm) -> None:
    """Each printed verdict of the sampled loop (python-control's, through GainSweep) as numpy's
    route gives it for that gain: stable or not, the largest real part to the printed 0.01."""
    import stewart_pin as sp
    from stewart_pin.analysis.linear_fast import fast_linear_verdict

    lines = [line for line in stdout.splitlines() if line.startswith("Gp |Fd| =")]
    assert len(lines) == 5
    for line in lines:
        gp_times_fd = _number(r"Gp \|Fd\| =\s+([\d.]+):", line)
        case = sp.Case.make("eq13", Fd=[0, 0, -500, 0, 0, 0], params=sp.table1_estimates(),
                            gains=(gp_times_fd / 500.0, 4.0))
        v = fast_linear_verdict(case, sm)
        assert f"sampled loop stable {v.stable!s:5}," in line
        assert abs(_number(r"largest real part\s+(-?[\d.]+) 1/s", line) - v.max_real_pole) <= 0.005 + 1e-6


def _check_small_montecarlo(stdout: str, out: Path, sm) -> None:
    """6 trials x 2 laws in ``trials.csv``, the drawn platform mass error within the file's
    uniform [-0.5, 0.5] and the same for both laws of a trial; ``summary.csv``'s count, mean
    and standard deviation of each metric the trials' own (pandas); the listed files there."""
    trials = pd.read_csv(out / "montecarlo" / "trials.csv")
    assert len(trials) == 12 and set(trials["law"]) == {"eq10", "eq13"}
    assert sorted(trials["trial"].unique()) == list(range(6))
    drawn = trials.pivot(index="trial", columns="law", values="err_platform_mass")
    assert (drawn["eq10"] == drawn["eq13"]).all() and drawn.abs().max().max() <= 0.5
    assert drawn["eq10"].nunique() == 6
    summary = pd.read_csv(out / "montecarlo" / "summary.csv")
    assert len(summary) > 0
    for row in summary.itertuples():
        values = trials.loc[trials["law"] == row.law, row.metric].to_numpy(float)
        values = values[np.isfinite(values)]
        assert row.n == len(values), (row.law, row.metric)
        if len(values):
            assert row.mean == pytest.approx(values.mean(), rel=1e-9, abs=1e-300)
        if len(values) > 1:
            assert row.std == pytest.approx(values.std(ddof=1), rel=1e-6, abs=1e-300)
    listed = re.search(r"wrote (\[.*\])", stdout)
    assert listed
    names = ast.literal_eval(listed.group(1))  # the example prints a list of file names
    assert {"summary.csv", "trials.csv", "manifest.json"} <= set(names)
    assert all((out / "montecarlo" / name).exists() for name in names)


def _check_own_law(stdout: str, out: Path, sm) -> None:
    """The law file's Eq. 10 beside the built-in one: the printed largest relative difference of
    the two runs within 1e-9, both poles stable and equal to their six printed decimals, and the
    metrics table read back: both cases, the same final force to 1e-9 relative."""
    apart = _number(r"apart by at most (\S+) relative", stdout)
    assert apart <= 1e-9
    poles = re.findall(r"pole (\S+) 1/s, stable: (\w+)", stdout)
    assert len(poles) == 2 and poles[0][1] == poles[1][1] == "True"
    assert abs(float(poles[0][0]) - float(poles[1][0])) <= 1e-5 * abs(float(poles[0][0]))  # 6 decimals
    metrics = pd.read_csv(out / "own_law_metrics.csv")
    assert list(metrics["case"]) == ["eq10", "own_eq10"]
    a, b = metrics["final_force_z_N"]
    assert abs(a - b) <= 1e-9 * abs(a)


CHECKS = {"01_one_case.py": _check_one_case, "02_study_tables.py": _check_study_tables,
          "03_gain_sweep.py": _check_gain_sweep, "04_small_montecarlo.py": _check_small_montecarlo,
          "05_own_law.py": _check_own_law}


def test_every_example_is_checked():
    assert [p.name for p in EXAMPLES] == sorted(CHECKS)


@pytest.mark.slow
@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_prints_and_writes_what_a_second_computation_gives(script, tmp_path, sm):
    stdout, out = _run(script, tmp_path)
    CHECKS[script.name](stdout, out, sm)
