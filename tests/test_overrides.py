"""--set SECTION.KEY=VALUE: applied to the file's table, then validated like the file."""

import pytest

from stewart_pin.errors import StudyError
from stewart_pin.overrides import apply_overrides, parse_value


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
