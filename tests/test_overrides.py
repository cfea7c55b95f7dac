"""--set SECTION.KEY=VALUE: applied to the file's table, then validated like the file."""

import pytest

from stewart_pin.errors import StudyError
from stewart_pin.studies.overrides import apply_overrides, parse_value


def test_values_are_read_as_toml_or_kept_as_text():
    assert parse_value("300") == 300 and parse_value("1e-3") == 1e-3
    assert parse_value("true") is True and parse_value("[0, 0, -500]") == [0, 0, -500]
    assert parse_value('"filtered"') == "filtered" and parse_value("run2") == "run2"


def test_sections_deeper_tables_and_cases_by_name():
    data = {"varying_stiffness": {"gp_times_fd": 200.0}, "case": [{"name": "a"}, {"name": "eq13"}]}
    out = apply_overrides(data, ["varying_stiffness.gp_times_fd=300",
                                 "estimates.table1.platform_mass=12.5", "case.eq13.Gp=0.5"])
    assert out["varying_stiffness"]["gp_times_fd"] == 300
    assert out["estimates"]["table1"]["platform_mass"] == 12.5
    assert out["case"][1]["Gp"] == 0.5 and "Gp" not in out["case"][0]
    assert data["varying_stiffness"]["gp_times_fd"] == 200.0  # the input is not changed


@pytest.mark.parametrize("bad, words", [("nodot=1", "SECTION.KEY=VALUE"), ("study.name", "SECTION.KEY"),
                                        ("case.nosuch.Gp=1", "no [[case]] named 'nosuch'"),
                                        ("study.name.deeper=1", "not a table")])
def test_malformed_settings_are_one_line_errors(bad, words):
    with pytest.raises(StudyError, match=None) as err:
        apply_overrides({"study": {"name": "x"}, "case": [{"name": "a"}]}, [bad])
    assert words in str(err.value) and "\n" not in str(err.value)


@pytest.mark.slow
def test_set_on_the_command_line_is_validated_like_the_file_and_recorded(tmp_path, capsys):
    import json

    from helpers import assert_one_line_error, run_in_process, two_case_study

    study = tmp_path / "short.toml"
    study.write_text(two_case_study("short", 0.05))
    out = tmp_path / "out"
    proc = run_in_process(capsys, "simulate", study, "--out", out, "--quiet",
                          "--set", "varying_stiffness.gp_times_fd=300", "--set", "case.eq13.GI=2.5")
    assert proc.returncode == 0, proc.stderr
    resolved = json.loads((out / "study.json").read_text())["study"]
    assert resolved["overrides"] == ["varying_stiffness.gp_times_fd=300", "case.eq13.GI=2.5"]
    eq13 = next(c for c in resolved["cases"] if c["name"] == "eq13")
    assert eq13["gains"]["Gp"][0] == 300 / 500 and eq13["gains"]["GI"][0] == 2.5
    # a wrong value is refused with the file's own message, before anything runs
    bad = run_in_process(capsys, "simulate", study, "--out", tmp_path / "bad",
                         "--set", "study.duration=-1")
    assert_one_line_error(bad, "duration")
    unknown = run_in_process(capsys, "simulate", study, "--out", tmp_path / "bad",
                             "--set", "study.speed=2")
    assert_one_line_error(unknown, "speed")
    assert not (tmp_path / "bad").exists()


def test_a_bad_setting_is_blamed_on_the_setting_not_the_file(tmp_path, capsys):
    """The file alone is valid; the message names the first --set that makes it invalid
    (not the file); a file invalid by itself is still blamed."""
    from helpers import assert_one_line_error, run_in_process, two_case_study

    from stewart_pin.montecarlo import load_montecarlo
    from stewart_pin.studies.reader import load_study, study_path

    study = tmp_path / "short.toml"
    study.write_text(two_case_study("short", 0.05) + "\n[environment]\nKe = 1e5\n")
    for settings, blamed in ((["environment.Kee=3"], "environment.Kee=3"),
                             (["study.duration=0.1", "study.duration=-1"], "study.duration=-1"),
                             (["study.duration=-1", "environment.Ke=2e5"], "study.duration=-1")):
        with pytest.raises(StudyError) as err:
            load_study(study, settings)
        assert str(err.value).startswith(f"--set {blamed}: "), str(err.value)
        assert str(study) not in str(err.value)
    with pytest.raises(StudyError, match="^--set montecarlo.errors.platform_mass.hgh=3: .*unknown key 'hgh'"):
        load_montecarlo(study_path("mass_errors"), overrides=["montecarlo.errors.platform_mass.hgh=3"])
    broken = tmp_path / "broken.toml"
    broken.write_text(two_case_study("broken", 0.05) + "\n[environment]\nKee = 1e5\n")
    with pytest.raises(StudyError, match=f"^{broken}: .*'Kee'"):
        load_study(broken, ["study.duration=0.1"])
    proc = run_in_process(capsys, "simulate", study, "--out", tmp_path / "o", "--set", "environment.Kee=3")
    assert_one_line_error(proc, "--set environment.Kee=3: [environment]: unknown key 'Kee'")
    stab = run_in_process(capsys, "stability", study, "--out", tmp_path / "s", "--set", "stability.grid=3")
    assert_one_line_error(stab, "--set stability.grid=3: [stability]")
    assert not (tmp_path / "o").exists() and not (tmp_path / "s").exists()
