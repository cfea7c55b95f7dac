"""``stewart-pin simulate`` and ``stewart-pin paper`` through a subprocess."""


import pandas as pd
import pytest
from helpers import assert_one_line_error, run, run_in_process, two_case_study

from stewart_pin.studies.reader import study_path

SHORT = two_case_study("short", 0.05)

OUTPUTS = ("timeseries.csv", "metrics.csv", "fig3_motion.png", "fig4_force.png",
           "fig5_leg_force.png", "fig6_stiffness.png", "study.json")


@pytest.mark.slow
def test_simulate_writes_every_output(tmp_path):
    study = tmp_path / "short.toml"
    study.write_text(SHORT)
    out = tmp_path / "out"
    proc = run("simulate", study, "--out", out, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in OUTPUTS:
        assert (out / name).stat().st_size > 0, name
    assert (out / "fig4_force.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (out / "claims.md").exists()  # not a study of the paper: no claims rated
    assert "claims: not rated" in proc.stdout
    ts = pd.read_csv(out / "timeseries.csv")
    assert list(ts.case.unique()) == ["reference", "eq13"]
    assert len(ts) == 2 * 51  # 0.05 s at 1 kHz, both ends
    metrics = pd.read_csv(out / "metrics.csv")
    for column in ("case", "law", "params", "status", "final_force_z_N", "force_overshoot_pct",
                   "settling_time_s", "final_z_m", "ss_impedance_error_N", "peak_leg_force_N",
                   "rms_force_diff_to_reference_N"):
        assert column in metrics.columns
    # the table holds what the time series says
    ref = ts[ts.case == "reference"]
    row = metrics.set_index("case").loc["reference"]
    assert row.final_force_z_N == pytest.approx(ref.Fe_z_N.iloc[-1])
    assert row.peak_leg_force_N == pytest.approx(ref[[f"tau{k}_N" for k in range(1, 7)]].abs().max().max())
    assert "reference" in proc.stdout and str(out) in proc.stdout  # summary and where


@pytest.mark.slow
def test_results_are_the_same_every_time(tmp_path):
    study = tmp_path / "short.toml"
    study.write_text(SHORT)
    run("simulate", study, "--out", tmp_path / "a", "--quiet", cwd=tmp_path)
    run("simulate", study, "--out", tmp_path / "b", "--quiet", cwd=tmp_path)
    assert (tmp_path / "a" / "timeseries.csv").read_bytes() == (tmp_path / "b" / "timeseries.csv").read_bytes()


@pytest.mark.slow
def test_default_output_folder_is_under_the_current_directory(tmp_path):
    study = tmp_path / "short.toml"
    study.write_text(SHORT)
    proc = run("simulate", study, "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "stewart-pin-out" / "short" / "metrics.csv").exists()


@pytest.mark.parametrize("edit, names", [
    (lambda s: s.replace('duration = 0.05', 'duration = 0.05\nspeed = 2'), ["speed"]),
    (lambda s: s.replace('duration = 0.05', 'duration = "long"'), ["duration"]),
    (lambda s: s.replace('duration = 0.05', 'duration = -1.0'), ["duration"]),
    (lambda s: s.replace('law = "eq13"', 'law = "eq14"'), ["law"]),
    (lambda s: s.replace('platform_mass = 10.0', 'platform_mass = -10.0'), ["table1"]),
], ids=["unknown_key", "wrong_type", "negative_duration", "unknown_law", "negative_mass"])
def test_bad_study_file(tmp_path, capsys, edit, names):
    study = tmp_path / "bad.toml"
    study.write_text(edit(SHORT))
    proc = run_in_process(capsys, "simulate", study, "--out", tmp_path / "out")
    assert_one_line_error(proc, str(study), *names)
    assert not (tmp_path / "out").exists()  # nothing ran


def test_missing_study_file(tmp_path, capsys):
    assert_one_line_error(run_in_process(capsys, "simulate", tmp_path / "nope.toml"), "nope.toml")


def test_shipped_studies_are_found():
    assert study_path("paper").is_file() and study_path("paper_press_down").is_file()


@pytest.mark.slow
def test_an_interrupted_run_keeps_the_finished_cases(tmp_path):
    import signal
    import subprocess
    import sys

    study = tmp_path / "long.toml"
    # long enough (about 2 s per case compiled) that the signal lands inside the second
    # case even on a loaded machine (at 2 s simulated the run could finish first)
    study.write_text(SHORT.replace("duration = 0.05", "duration = 30.0"))
    out = tmp_path / "out"
    # Ctrl-C as a terminal sends it, whatever this suite inherited: a suite started in the
    # background of a non-interactive shell ignores SIGINT, its children too, and Python
    # then installs no KeyboardInterrupt handler (the run would end 0, not interrupted)
    proc = subprocess.Popen([sys.executable, "-m", "stewart_pin.cli.main", "simulate", study,
                             "--out", out], cwd=tmp_path, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    line = proc.stderr.readline()  # progress lines, then "case reference: ok (...)"
    while line and not line.startswith("case "):
        line = proc.stderr.readline()
    assert line.startswith("case reference: ok"), line
    proc.send_signal(signal.SIGINT)
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 130
    assert "Traceback" not in err and "interrupted" in err
    metrics = pd.read_csv(out / "metrics.csv")
    assert list(metrics.case) == ["reference"]


@pytest.mark.slow
@pytest.mark.parametrize("setting, failed", [
    ("task.Fd=[0, 0, -1e300, 0, 0, 0]", {"reference", "eq9", "eq10", "eq13"}),
    ("estimates.table1.platform_mass=1e308", {"eq9", "eq10", "eq13", "eq13_250_scaled", "eq13_250_fixed",
                                              "eq13_1000_scaled", "eq13_1000_fixed"}),
], ids=["force_1e300", "mass_1e308"])
def test_extreme_finite_values_end_diverged_without_warnings(tmp_path, setting, failed):
    """Forces of 1e300 N, a mass estimate of 1e308 kg: the cases that meet them end
    ``diverged`` with the time and the reason, no numpy warning is printed, the tables are
    written and the exit code is 3 (the run finished, some cases failed)."""
    out = tmp_path / "out"
    proc = run("simulate", study_path("paper"), "--out", out, "--quiet", "--set", "study.duration=0.02",
               "--set", setting, cwd=tmp_path)
    assert proc.returncode == 3, proc.stderr
    assert "Warning" not in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.splitlines()[-1].startswith("stewart-pin: ")
    metrics = pd.read_csv(out / "metrics.csv").set_index("case")
    bad = metrics[metrics.status != "ok"]
    assert set(bad.index) == failed and (bad.status == "diverged").all()
    assert bad.reason.str.match(r"t = \d+\.\d+ s: ").all()
    assert bad.final_force_z_N.isna().all() and bad.failed_at_s.notna().all()


def test_the_command_process_collects_less_often_and_freezes_its_objects_at_the_end(tmp_path):
    """As a command (numpy not loaded yet) ``main`` sets the collector's thresholds to
    ``GC_THRESHOLDS`` and freezes every object at its end (its process exits without
    collecting them); called where numpy is loaded (a test, a notebook) it does neither."""
    import gc
    import subprocess
    import sys

    from stewart_pin.cli.main import GC_THRESHOLDS, main

    code = ("import gc; from stewart_pin.cli.main import main; main(['--version']); "
            "print(*gc.get_threshold(), gc.get_freeze_count() > 0)")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert out.stdout.splitlines()[-1] == " ".join(map(str, GC_THRESHOLDS)) + " True", out.stderr
    before = gc.get_threshold(), gc.get_freeze_count()
    assert main(["--version"]) == 0 and (gc.get_threshold(), gc.get_freeze_count()) == before
