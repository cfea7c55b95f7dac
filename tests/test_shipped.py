"""The files shipped with the package: studies run by name, their listing, the reference
pages the help names, and the stamp of a generated page.

The shipped files are found the way an installed package finds them
(:func:`stewart_pin.data_files.shipped_path`); the lists they are held to are read here from
the repository's own folders, so a study or a page the install does not ship fails.
"""

from __future__ import annotations

import datetime
import json
import os
import re
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from stewart_pin.cli.main import main
from stewart_pin.errors import StudyError
from stewart_pin.outputs.stamp import cpu_model, run_stamp
from stewart_pin.studies.catalogue import find_study, shipped_studies
from stewart_pin.studies.reader import load_study, study_path

REPO = Path(__file__).resolve().parents[1]
REPO_STUDIES = sorted((REPO / "studies").rglob("*.toml"))
"""Every study file of the repository (studies/*.toml and studies/robustness/*.toml)."""


def name_of(path: Path) -> str:
    return path.relative_to(REPO / "studies").with_suffix("").as_posix()


# --- by name ------------------------------------------------------------------------------
def test_every_study_file_is_shipped_under_its_name():
    shipped = shipped_studies()
    assert set(shipped) == {name_of(p) for p in REPO_STUDIES}
    for path in REPO_STUDIES:
        assert shipped[name_of(path)].read_bytes() == path.read_bytes(), name_of(path)


def test_a_name_finds_the_shipped_file_and_a_file_wins(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert find_study("paper") == study_path("paper")
    assert find_study("paper.toml") == study_path("paper")
    assert find_study("robustness/anchor_sizes").name == "anchor_sizes.toml"
    Path("paper").write_text("[study]\nname = 'mine'\n")  # a file of that path wins
    assert find_study("paper") == Path("paper")
    with pytest.raises(StudyError, match=r"^no_such: study file not found, and no shipped study"):
        find_study("no_such")


@pytest.mark.parametrize("command", [["simulate"], ["stability"], ["montecarlo", "--out", "x"],
                                     ["robustness"]])
def test_every_study_command_takes_a_name(command, tmp_path, monkeypatch, capsys):
    """An unknown name is the one-line error of the name rule (so the command resolves names)."""
    monkeypatch.chdir(tmp_path)
    args = command[:1] + ["no_such_study"] + command[1:]
    assert main(args) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no shipped study has that name" in err, err


@pytest.mark.slow
def test_a_shipped_study_runs_by_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # no file called paper_press_down here
    assert main(["simulate", "paper_press_down", "--out", "out", "--quiet",
                 "--set", "study.duration=0.02"]) == 0
    provenance = json.loads((tmp_path / "out" / "study.json").read_text())
    assert Path(provenance["source"]) == study_path("paper_press_down")
    metrics = pd.read_csv(tmp_path / "out" / "metrics.csv")
    assert list(metrics["case"]) == [c.name for c in load_study(study_path("paper_press_down")).cases]


# --- the listing --------------------------------------------------------------------------
def test_studies_lists_every_study_file_with_its_description(capsys):
    assert main(["studies"]) == 0
    out = capsys.readouterr().out
    listed = dict(re.findall(r"^(\S+)  \((simulate|stability|montecarlo)\)$", out, re.MULTILINE))
    assert set(listed) == {name_of(p) for p in REPO_STUDIES}
    for path in REPO_STUDIES:
        data = tomllib.loads(path.read_text())
        expected = ("montecarlo" if "montecarlo" in data else "stability" if "stability" in data
                    else "simulate")
        assert listed[name_of(path)] == expected, path.name
        words = data["study"]["description"].split()[:4]  # the description's start, under the name
        block = out.split(f"\n{name_of(path)}  (", 1)[1].split("\n")[1]
        assert block.split()[:4] == words, path.name


# --- the reference pages the help names ---------------------------------------------------
@pytest.mark.parametrize("command", ["simulate", "paper", "stability", "montecarlo", "robustness"])
def test_help_names_pages_that_exist(command, capsys):
    assert main([command, "--help"]) == 0
    out = capsys.readouterr().out
    pages = re.findall(r"(/\S+\.md)", out)
    assert any(p.endswith("study-files.md") for p in pages), out
    for page in pages:  # whole paths (never split across lines), each an existing file
        assert Path(page).is_file(), page
        assert Path(page).read_text() == (REPO / "docs" / Path(page).name).read_text()


def test_the_install_ships_the_markdown_pages():
    with open(REPO / "pyproject.toml", "rb") as f:
        packages = tomllib.load(f)["tool"]["scikit-build"]["wheel"]["packages"]
    assert packages["stewart_pin/_data/docs"] == "docs"


# --- the stamp of a generated page --------------------------------------------------------
def test_run_stamp_names_the_machine_the_date_and_the_load():
    before = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0)
    stamp = run_stamp()
    after = datetime.datetime.now(datetime.timezone.utc)
    assert before <= datetime.datetime.fromisoformat(stamp.date) <= after
    assert stamp.machine.startswith(f"{os.cpu_count()} cores, {cpu_model()}, Python ")
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file() and "model name" in cpuinfo.read_text():
        first = next(line for line in cpuinfo.read_text().splitlines() if line.startswith("model name"))
        assert cpu_model() == first.split(":", 1)[1].strip()
    assert stamp.load is not None and len(stamp.load) == 3 and min(stamp.load) >= 0
    line = stamp.markdown()
    assert stamp.code in line and stamp.date in line and f"{stamp.load[0]:.2f}" in line
    from stewart_pin import __version__

    assert stamp.code.startswith(f"stewart-pin {__version__}")
