"""Sweeps: a study file with a ``[sweep]`` table run as one study per point.

A point is checked against the study it stands for, made independently: the same file
without ``[sweep]`` run with the point's values as ``--set`` options by hand. A resumed
sweep is checked against an uninterrupted one.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import pandas as pd
import pytest
from helpers import assert_one_line_error, run_in_process

from stewart_pin.cli.main import main
from stewart_pin.errors import StudyError
from stewart_pin.montecarlo import load_montecarlo, parse_montecarlo
from stewart_pin.studies.overrides import parse_value
from stewart_pin.studies.reader import load_study, parse_study
from stewart_pin.studies.sweep import parse_sweep, toml_text

REPO = Path(__file__).resolve().parents[1]

SIMULATE = """
[study]
name = "sw"
duration = 0.02

[task]
Fd = [0, 0, -500, 0, 0, 0]

[varying_stiffness]
gp_times_fd = 200.0
gi_times_fd = 2000.0

[[case]]
name = "eq13"
law = "eq13"
params = "exact"

[[case]]
name = "eq9"
law = "eq9"
params = "exact"
"""

MONTECARLO = """
[study]
name = "mcsw"
duration = 0.05

[task]
Fd = [0, 0, -500, 0, 0, 0]

[varying_stiffness]
gp_times_fd = 100.0
gi_times_fd = 1000.0

[montecarlo]
trials = 3
seed = 5
laws = ["eq10", "eq13"]
chunk_size = 1

[montecarlo.errors.base_anchors]
distribution = "normal"
std = 1e-5
"""

SIM_SWEEP = """
[sweep]
"varying_stiffness.gp_times_fd" = [150.0, 250.0]
"varying_stiffness.error_space" = ["leg", "normalized"]
"""

MC_SWEEP = """
[sweep]
"montecarlo.errors.base_anchors.std" = [1e-6, 1e-3]
"""


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def settings_of(sweep_folder: Path, index: int) -> list[str]:
    return json.loads((sweep_folder / "sweep.json").read_text())["points"][index]["settings"]


def folder_of(sweep_folder: Path, index: int) -> Path:
    return sweep_folder / pd.read_csv(sweep_folder / "sweep.csv")["folder"][index]


def metrics(folder: Path) -> pd.DataFrame:
    return pd.read_csv(folder / "metrics.csv").drop(columns="wall_time_s")


def trials(folder: Path) -> pd.DataFrame:
    return pd.read_parquet(folder / "trials.parquet").drop(columns="wall_time_s")


# --- the table -----------------------------------------------------------------------------------
def test_several_keys_give_their_product_the_first_key_slowest():
    sweep = parse_sweep({"a.x": [1, 2, 3], "b.y": ["p", "q"]}, "f.toml")
    assert sweep.size == 6
    assert [p.values for p in sweep.points()] == [
        {"a.x": a, "b.y": b} for a in (1, 2, 3) for b in ("p", "q")]
    assert [p.folder for p in sweep.points()][:2] == ["00-x=1-y=p", "01-x=1-y=q"]
    assert sweep.point(5).settings == ("a.x=3", 'b.y="q"')


def test_zip_pairs_the_values_by_position_and_groups_sit_at_their_first_key():
    both = parse_sweep({"a.x": [1, 2], "b.y": ["p", "q"], "zip": True}, "f.toml")
    assert [p.values for p in both.points()] == [{"a.x": 1, "b.y": "p"}, {"a.x": 2, "b.y": "q"}]
    assert [p.folder for p in both.points()] == ["00-x=1", "01-x=2"]  # a group: its first key
    grouped = parse_sweep({"a.x": [1, 2], "c.z": [True, False, True], "b.y": ["p", "q"],
                           "zip": [["b.y", "a.x"]]}, "f.toml")
    assert grouped.size == 6  # (x, y) paired, times z, (x, y) slowest
    assert [(p.values["a.x"], p.values["b.y"], p.values["c.z"]) for p in grouped.points()] == [
        (x, y, z) for x, y in ((1, "p"), (2, "q")) for z in (True, False, True)]


def test_dotted_keys_not_in_quotes_are_the_same_settings():
    table = tomllib.loads('[sweep]\nmontecarlo.errors.base_anchors.std = [1e-6]\n"study.name" = ["a"]\n')
    assert list(parse_sweep(table["sweep"], "f").values) == ["montecarlo.errors.base_anchors.std",
                                                            "study.name"]


@pytest.mark.parametrize("value", [1e-06, 43.125037891350104, 0.1, -0.0, 7, True, "leg", 'a "b" \\ c',
                                   ["eq9", "eq13"], [0, 0, -500.5, 0, 0, 1e300], {"a": 1, "b": [2.5]},
                                   math.inf])
def test_a_value_is_set_as_the_text_that_reads_back_as_it(value):
    assert parse_value(toml_text(value)) == value
    assert type(parse_value(toml_text(value))) is type(value)


def test_folder_names_are_safe_and_short():
    sweep = parse_sweep({"study.name": ["a/b c", "x" * 200], "case.eq13.Gp": [[1e-6, 2.0]]}, "f")
    names = [p.folder for p in sweep.points()]
    assert names[0] == "00-name=a_b_c-Gp=1e-06+2"
    assert all(len(n) < 80 and "/" not in n for n in names), names


BAD = [
    ({"study.duration": 0.1}, "[sweep] study.duration must be a non-empty array"),
    ({"study.duration": []}, "[sweep] study.duration must be a non-empty array"),
    ({"duration": [1.0]}, "[sweep] 'duration': a key is a setting as --set takes it"),
    ({"study.duration": [0.1], " study . duration ": [0.2]}, "the setting study.duration is given twice"),
    ({"study": {"duration": [0.1]}, "study.duration": [0.2]}, "the setting study.duration is given twice"),
    ({"sweep.zip": [True]}, "a sweep does not set its own table"),
    ({"a.x": [1, 2], "b.y": [1], "zip": True}, "zip pairs values by position: the keys it pairs "
                                              "need as many values each, got a.x 2, b.y 1"),
    ({"a.x": [1], "zip": [["a.y"]]}, "zip: 'a.y' is not a key of the sweep"),
    ({"a.x": [1], "b.y": [2], "zip": [["a.x"], ["a.x", "b.y"]]}, "zip: a.x is in two groups"),
    ({"a.x": [1], "zip": "yes"}, "zip must be true, false or an array of groups of keys"),
    ({"zip": True}, "[sweep] has no setting to sweep"),
    ({f"a.k{i}": [1, 2] for i in range(11)}, "2048 points is above the limit of 1000"),
]


@pytest.mark.parametrize("table, message", BAD, ids=[m for _, m in BAD])
def test_a_bad_sweep_table_is_one_line_naming_the_file_and_the_key(table, message):
    with pytest.raises(StudyError) as err:
        parse_sweep(table, "f.toml")
    text = str(err.value)
    assert text.startswith("f.toml: [sweep]") and message in text and "\n" not in text, text


def test_a_bad_sweep_table_stops_the_command_before_anything_runs(tmp_path, capsys):
    path = write(tmp_path, "s.toml", SIMULATE + '[sweep]\n"study.duration" = 0.1\n')
    proc = run_in_process(capsys, "simulate", path, "--out", tmp_path / "out")
    assert_one_line_error(proc, "s.toml", "[sweep] study.duration must be a non-empty array")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", ["simulate", "montecarlo"])
def test_every_point_is_checked_before_the_first_runs(command, tmp_path, capsys):
    """The last point's value is refused: nothing runs, the error names the point and the key."""
    base = SIMULATE if command == "simulate" else MONTECARLO
    path = write(tmp_path, "s.toml", base + '[sweep]\n"study.duration" = [0.02, 0.04, -1.0]\n')
    proc = run_in_process(capsys, command, path, "--out", tmp_path / "out")
    assert_one_line_error(proc, "s.toml: [sweep] point 2 (02-duration=-1)",
                          "study.duration = -1.0: [study] duration must be a positive number")
    assert not (tmp_path / "out").exists()


def test_a_bad_user_setting_is_still_blamed_on_its_set(tmp_path, capsys):
    path = write(tmp_path, "s.toml", SIMULATE + SIM_SWEEP)
    proc = run_in_process(capsys, "simulate", path, "--out", tmp_path / "out",
                          "--set", "environment.Kee=3")
    assert_one_line_error(proc, "--set environment.Kee=3: [environment]: unknown key 'Kee'")


# --- read directly -------------------------------------------------------------------------------
def test_a_sweep_file_read_directly_says_how_to_run_it_unless_a_point_is_chosen(tmp_path):
    path = write(tmp_path, "s.toml", SIMULATE + SIM_SWEEP)
    with pytest.raises(StudyError, match=r"s.toml: a sweep of 4 studies \(\[sweep\]\): run it with "
                                         r"'stewart-pin simulate' or 'stewart-pin montecarlo'.*--point N"):
        load_study(path)
    study = load_study(path, ["study.duration=0.01"], point=3)
    assert study.resolved["overrides"] == ["study.duration=0.01", "varying_stiffness.gp_times_fd=250.0",
                                           'varying_stiffness.error_space="normalized"']
    assert study.resolved["sweep_point"]["folder"] == "03-gp_times_fd=250-error_space=normalized"
    assert study.case("eq13").gains.error_space == "normalized" and study.cases[0].duration == 0.01
    with pytest.raises(StudyError, match=r"--point 4: the sweep has points 0 to 3"):
        load_study(path, point=4)
    with pytest.raises(StudyError, match=r"--point 0: the file has no \[sweep\] table"):
        load_study(write(tmp_path, "plain.toml", SIMULATE), point=0)
    with pytest.raises(StudyError, match="a sweep of 4 studies"):
        parse_study(tomllib.loads(SIMULATE + SIM_SWEEP))
    with pytest.raises(StudyError, match="a sweep of 2 studies"):
        parse_montecarlo(tomllib.loads(MONTECARLO + MC_SWEEP))
    with pytest.raises(StudyError, match="a sweep of 2 studies"):
        load_montecarlo(write(tmp_path, "m.toml", MONTECARLO + MC_SWEEP))


def test_stability_reads_one_point_and_refuses_the_whole_sweep(tmp_path, capsys):
    path = write(tmp_path, "s.toml", SIMULATE + SIM_SWEEP)
    proc = run_in_process(capsys, "stability", path, "--out", tmp_path / "st")
    assert_one_line_error(proc, "s.toml: a sweep of 4 studies")
    assert main(["stability", str(path), "--point", "3", "--out", str(tmp_path / "st"), "--quiet"]) == 0
    by_hand = write(tmp_path, "plain.toml", SIMULATE)
    assert main(["stability", str(by_hand), "--out", str(tmp_path / "hand"), "--quiet",
                 *[a for s in settings_of_point(path, 3) for a in ("--set", s)]]) == 0
    a, b = (pd.read_csv(tmp_path / d / "poles.csv") for d in ("st", "hand"))
    pd.testing.assert_frame_equal(a, b)
    # each report names what it read over the file: the point, or the --set options
    point = load_study(path, point=3).resolved["sweep_point"]
    report = (tmp_path / "st" / "report.md").read_text()
    assert f"- sweep point 3 (`{point['folder']}`)" in report
    assert all(f"`{setting}`" in report for setting in point["settings"])
    by_hand_report = (tmp_path / "hand" / "report.md").read_text()
    assert "sweep point" not in by_hand_report and f"`{point['settings'][0]}`" in by_hand_report


def settings_of_point(path: Path, index: int) -> list[str]:
    return list(load_study(path, point=index).resolved["sweep_point"]["settings"])


# --- simulate ------------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_simulate_sweep_point_is_the_study_run_by_hand_and_resumes(tmp_path, capsys, monkeypatch):
    import stewart_pin.cli.simulate as simulate

    path = write(tmp_path, "s.toml", SIMULATE + SIM_SWEEP)
    whole = tmp_path / "whole"
    # the readings "normalized" at these gains have an unstable linear loop: their points end
    # "cases_failed" (simulate's exit code 3 for them), and so does the sweep
    assert main(["simulate", str(path), "--out", str(whole), "--quiet", "--set", "study.duration=0.01"]) == 3
    table = pd.read_csv(whole / "sweep.csv")
    assert list(table.columns) == ["index", "folder", "varying_stiffness.gp_times_fd",
                                   "varying_stiffness.error_space", "status", "wall_time_s"]
    assert table["status"].tolist() == ["ok", "cases_failed", "ok", "cases_failed"]
    assert table["folder"].tolist() == ["00-gp_times_fd=150-error_space=leg",
                                        "01-gp_times_fd=150-error_space=normalized",
                                        "02-gp_times_fd=250-error_space=leg",
                                        "03-gp_times_fd=250-error_space=normalized"]
    by_hand = write(tmp_path, "plain.toml", SIMULATE)
    for i in (1, 2):
        settings = ["study.duration=0.01", *settings_of(whole, i)]
        assert main(["simulate", str(by_hand), "--out", str(tmp_path / f"hand{i}"), "--quiet",
                     *[a for s in settings for a in ("--set", s)]]) == (3 if i == 1 else 0)
        pd.testing.assert_frame_equal(metrics(folder_of(whole, i)), metrics(tmp_path / f"hand{i}"))
        recorded = json.loads((folder_of(whole, i) / "study.json").read_text())["study"]["overrides"]
        assert recorded == settings
    assert main(["simulate", str(path), "--point", "2", "--out", str(tmp_path / "point2"), "--quiet",
                 "--set", "study.duration=0.01"]) == 0  # one point alone: an ordinary folder
    assert not (tmp_path / "point2" / "sweep.csv").exists()
    pd.testing.assert_frame_equal(metrics(folder_of(whole, 2)), metrics(tmp_path / "point2"))
    # Ctrl-C during the third point: the first two are kept, the sweep resumes from the third
    real, calls = simulate.run_and_report, []

    def stop_at_third(*args, **kwargs):
        calls.append(args[1])
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(simulate, "run_and_report", stop_at_third)
    resumed = tmp_path / "resumed"
    args = ["simulate", str(path), "--out", str(resumed), "--set", "study.duration=0.01"]
    assert main(args) == 130
    assert pd.read_csv(resumed / "sweep.csv")["status"].tolist() == ["ok", "cases_failed", "interrupted", "pending"]
    assert "continue with --resume" in capsys.readouterr().err
    monkeypatch.setattr(simulate, "run_and_report", real)
    kept = (folder_of(resumed, 0) / "study.json").read_bytes()
    assert main(args + ["--resume"]) == 3
    err = capsys.readouterr().err
    assert err.count("already, not run again") == 2
    assert (folder_of(resumed, 0) / "study.json").read_bytes() == kept
    for i in range(4):
        pd.testing.assert_frame_equal(metrics(folder_of(resumed, i)), metrics(folder_of(whole, i)))


def test_a_sweep_folder_is_refused_to_another_file_command_or_without_resume(tmp_path, capsys):
    path = write(tmp_path, "s.toml", SIMULATE + '[sweep]\n"study.duration" = [0.01]\n')
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--quiet"]) == 0
    proc = run_in_process(capsys, "simulate", path, "--out", out)
    assert_one_line_error(proc, "already holds a sweep (sweep.json); pass --resume")
    proc = run_in_process(capsys, "simulate", path, "--out", out, "--resume", "--set", "study.name=other")
    assert_one_line_error(proc, "made by a different sweep file or other --set settings", "refusing to resume")
    path.write_text(path.read_text().replace("[0.01]", "[0.01, 0.02]"))
    proc = run_in_process(capsys, "simulate", path, "--out", out, "--resume")
    assert_one_line_error(proc, "made by a different sweep file")
    mc = write(tmp_path, "m.toml", MONTECARLO + '[sweep]\n"study.duration" = [0.01]\n')
    proc = run_in_process(capsys, "montecarlo", mc, "--out", out, "--resume")
    assert_one_line_error(proc, "a sweep of 'stewart-pin simulate', not of 'stewart-pin montecarlo'")
    proc = run_in_process(capsys, "montecarlo", mc, "--out", tmp_path / "none", "--resume")
    assert_one_line_error(proc, "no sweep.json, nothing to resume")
    assert not (tmp_path / "none").exists()
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    proc = run_in_process(capsys, "simulate", path, "--out", tmp_path / "other")
    assert_one_line_error(proc, "exists and is not a sweep folder")
    proc = run_in_process(capsys, "simulate", write(tmp_path, "plain.toml", SIMULATE), "--out", out,
                          "--resume")
    assert_one_line_error(proc, "--resume continues a sweep")


# --- montecarlo ----------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_montecarlo_sweep_point_is_the_study_run_by_hand_resumes_and_reads_in_robustness(
        tmp_path, capsys):
    from stewart_pin.model.loading import load_model
    from stewart_pin.robustness.findings import montecarlo_rows

    path = write(tmp_path, "m.toml", MONTECARLO + MC_SWEEP)
    whole = tmp_path / "whole"
    assert main(["montecarlo", str(path), "--out", str(whole), "--workers", "1", "--quiet"]) == 0
    assert pd.read_csv(whole / "sweep.csv")["folder"].tolist() == ["00-std=1e-06", "01-std=0.001"]
    by_hand = write(tmp_path, "plain.toml", MONTECARLO)
    hand = tmp_path / "hand"
    assert main(["montecarlo", str(by_hand), "--out", str(hand), "--workers", "1", "--quiet",
                 "--set", settings_of(whole, 1)[0]]) == 0
    pd.testing.assert_frame_equal(trials(folder_of(whole, 1)), trials(hand))
    assert main(["montecarlo", str(path), "--point", "0", "--out", str(tmp_path / "point0"),
                 "--workers", "1", "--quiet"]) == 0
    pd.testing.assert_frame_equal(trials(folder_of(whole, 0)), trials(tmp_path / "point0"))
    # stopped after 2 of 3 trials per point, resumed: each point continues its own store
    resumed = tmp_path / "resumed"
    args = ["montecarlo", str(path), "--out", str(resumed), "--workers", "1", "--quiet"]
    assert main(args + ["--trials", "2"]) == 0
    assert main(args + ["--resume", "--trials", "3"]) == 0
    assert "3 trials x 2 laws (1 trials run, 2 already done)" in capsys.readouterr().out
    for i in (0, 1):
        pd.testing.assert_frame_equal(trials(folder_of(resumed, i)), trials(folder_of(whole, i)))
    # robustness: a sweep folder is its points; a run with --set reads too (its settings applied)
    sm = load_model()
    point = montecarlo_rows(folder_of(whole, 1), sm)
    assert point["study"].tolist() == ["mcsw/01-std=0.001"] * 2 and point["size_m"].tolist() == [1e-3] * 2
    pd.testing.assert_frame_equal(point.drop(columns="study"), montecarlo_rows(hand, sm).drop(columns="study"))
    assert main(["robustness", "--montecarlo", str(whole), "--out", str(tmp_path / "rob"), "--quiet"]) == 0
    read = pd.read_csv(tmp_path / "rob" / "montecarlo.csv")
    assert read["study"].tolist() == ["mcsw/00-std=1e-06"] * 2 + ["mcsw/01-std=0.001"] * 2
    bounds = pd.read_csv(tmp_path / "rob" / "boundaries.csv")
    assert bounds["sizes_tested_m"].tolist() == ["1e-06, 0.001"] * 2


@pytest.mark.slow
def test_a_sweep_file_gives_robustness_one_condition_per_point(tmp_path, capsys):
    """Each point is a condition named after it, with the verdicts of the study written by
    hand with the point's value."""
    path = write(tmp_path, "s.toml", SIMULATE + '[sweep]\n"varying_stiffness.gp_times_fd" = [150.0, 250.0]\n')
    by_hand = write(tmp_path, "plain.toml", SIMULATE.replace("gp_times_fd = 200.0", "gp_times_fd = 250.0"))
    for study, out in ((path, "rob"), (by_hand, "hand")):
        assert main(["robustness", str(study), "--out", str(tmp_path / out), "--quiet",
                     "--no-sensitivity"]) == 0
    verdicts, hand = (pd.read_csv(tmp_path / d / "verdicts.csv") for d in ("rob", "hand"))
    assert verdicts["condition"].unique().tolist() == ["sw/00-gp_times_fd=150", "sw/01-gp_times_fd=250"]
    point = verdicts[verdicts["condition"] == "sw/01-gp_times_fd=250"].reset_index(drop=True)
    pd.testing.assert_frame_equal(point.drop(columns="condition"), hand.drop(columns="condition"))


def test_robustness_refuses_a_simulate_sweep_and_points_not_run(tmp_path, capsys):
    path = write(tmp_path, "s.toml", SIMULATE + '[sweep]\n"study.duration" = [0.01]\n')
    assert main(["simulate", str(path), "--out", str(tmp_path / "sim"), "--quiet"]) == 0
    proc = run_in_process(capsys, "robustness", "--montecarlo", tmp_path / "sim", "--out", tmp_path / "r")
    assert_one_line_error(proc, "a sweep of 'stewart-pin simulate', not of Monte Carlo studies")
    sweep = tmp_path / "sim" / "sweep.json"
    record = json.loads(sweep.read_text())
    record["command"] = "montecarlo"
    sweep.write_text(json.dumps(record))
    proc = run_in_process(capsys, "robustness", "--montecarlo", tmp_path / "sim", "--out", tmp_path / "r")
    assert_one_line_error(proc, "1 point(s) have not run (00-duration=0.01, ...)", "--resume")
    proc = run_in_process(capsys, "robustness", "--montecarlo", tmp_path, "--out", tmp_path / "r")
    assert_one_line_error(proc, "not a Monte Carlo output folder nor a sweep of them")


# --- the shipped sweeps --------------------------------------------------------------------------
