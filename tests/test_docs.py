"""The documentation against the code it describes.

* ``docs/study-files.md`` against the three study-file parsers: every key the page lists
  is accepted and every key a parser accepts is listed, section by section. The parsers'
  known keys are read from their own one-line error for an unknown key (``...; known
  keys: a, b, c``), so the test does not depend on how the parsers store them; the
  simple defaults the page quotes are held against the resolved values of a parsed
  minimal study.
* ``docs/paper.md`` defines every equation number the library cites.
* The commands' ``--help`` names the reference page; the repository's documents point
  inside the repository.
* ``README.md`` is a front door: at most 200 lines, the two install commands CI runs,
  nothing of issues or sessions; the pages hold the rest.
* ``docs/cli.md`` is what ``docs/make_cli_page.py`` writes from the parsers now, and names
  every command and option of the parsers (walked here on their own).
* ``LICENSE``, ``CITATION.cff`` and ``CHANGELOG.md`` say what ``pyproject.toml`` says.
* ``studies/stability_map.toml``: the numbers its comments quote are its own values and
  what the linear analysis gives.
"""

from __future__ import annotations

import copy
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from stewart_pin.errors import StudyError
from stewart_pin.montecarlo import parse_montecarlo
from stewart_pin.outputs.stability_report import parse_stability_settings
from stewart_pin.studies.reader import parse_study

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
STUDY_FILES = (DOCS / "study-files.md").read_text()
PAPER = (DOCS / "paper.md").read_text()
UNKNOWN = "zz_not_a_key"

MINIMAL = {
    "study": {"name": "minimal"},
    "task": {"Fd": [0.0, 0.0, -500.0, 0.0, 0.0, 0.0]},
    "varying_stiffness": {"gp_times_fd": 200.0, "gi_times_fd": 2000.0},
    "estimates": {"table1": {"platform_mass": 10.0}},
    "case": [{"name": "reference", "law": "eq9", "params": "exact"},
             {"name": "eq13", "law": "eq13", "params": "table1"}],
}
MINIMAL_MC = {
    "study": {"name": "minimal_mc"},
    "task": {"Fd": [0.0, 0.0, -500.0, 0.0, 0.0, 0.0]},
    "varying_stiffness": {"gp_times_fd": 200.0, "gi_times_fd": 2000.0},
    "montecarlo": {"trials": 2},
}


HEADER_ROW = re.compile(r"^\| (---|key|NAME|`distribution`) ")
"""The header and rule rows of the page's tables."""


# --- reading the page -----------------------------------------------------------------------
def page_tables() -> dict[str, list[list[str]]]:
    """The rows of the tables under each heading whose title starts with a backticked
    section (``### `[study]` ...``), by that section; cells without their backticks."""
    tables: dict[str, list[list[str]]] = {}
    current = None
    for line in STUDY_FILES.splitlines():
        heading = re.match(r"^#{2,4} .*?`(\[\[?[\w.]+\]?\])`", line)
        if heading:
            current = heading.group(1)
            tables.setdefault(current, [])
        elif line.startswith("#"):
            current = None
        elif current and line.startswith("| ") and not HEADER_ROW.match(line):
            cells = re.split(r"(?<!\\)\|", line.strip()[1:-1])  # "\|" is a | in a cell
            tables[current].append([c.strip() for c in cells])
    return tables


def page_keys(section: str, column: int = 0) -> set[str]:
    return {re.fullmatch(r"`([^`]+)`", row[column]).group(1) for row in page_tables()[section]}


def test_every_table_row_has_the_columns_of_its_header():
    pages = [("study-files.md", STUDY_FILES), ("paper.md", PAPER)]
    pages += [(p.name, p.read_text()) for p in sorted(DOCS.glob("*.md")) if p.name not in dict(pages)]
    for name, text in pages + [("README.md", (REPO / "README.md").read_text())]:
        header = None
        for line in text.splitlines():
            if not line.startswith("|"):
                header = None
                continue
            cells = len(re.split(r"(?<!\\)\|", line.strip()[1:-1]))
            header = cells if header is None else header
            assert cells == header, (name, line)


# --- what the parsers accept ------------------------------------------------------------------
def known_from_error(call, pattern: str = r"known keys: (.+)$") -> list[str]:
    with pytest.raises(StudyError) as err:
        call()
    match = re.search(pattern, str(err.value))
    assert match, str(err.value)
    return [k.strip() for k in match.group(1).split(",")]


def study_known(section: str) -> list[str]:
    data = copy.deepcopy(MINIMAL)
    if section == "case":
        data["case"][1][UNKNOWN] = 1
    elif section == "estimates":
        data["estimates"]["table1"][UNKNOWN] = 1
    else:
        data.setdefault(section, {})[UNKNOWN] = 1
    return known_from_error(lambda: parse_study(data))


def mc_known(section: str) -> list[str]:
    data = copy.deepcopy(MINIMAL_MC)
    data.setdefault(section, {})[UNKNOWN] = 1
    return known_from_error(lambda: parse_montecarlo(data))


CLOSED_LOOP = {"[study]": "study", "[impedance]": "impedance", "[environment]": "environment",
               "[task]": "task", "[varying_stiffness]": "varying_stiffness", "[integral]": "integral",
               "[sensing]": "sensing", "[actuation]": "actuation", "[estimates.NAME]": "estimates",
               "[[case]]": "case"}


@pytest.mark.parametrize("heading, section", CLOSED_LOOP.items())
def test_closed_loop_keys_are_the_parsers(heading, section):
    assert page_keys(heading) == set(study_known(section))


def test_closed_loop_sections_are_the_parsers():
    data = {**copy.deepcopy(MINIMAL), UNKNOWN: {}}
    known = known_from_error(lambda: parse_study(data), r"known sections: (.+)$")
    documented = {h.replace(".NAME", "") for h in CLOSED_LOOP} | {"[stability]", "[montecarlo]", "[plant]"}
    assert set(known) == documented
    for section in known:  # each one has its own heading or a paragraph of the page
        assert f"`{section}`" in STUDY_FILES


def test_stability_keys_are_the_parsers():
    study = parse_study(copy.deepcopy(MINIMAL))
    known = known_from_error(lambda: parse_stability_settings({UNKNOWN: 1}, study, "x"))
    assert page_keys("[stability]") == set(known)
    grid = known_from_error(
        lambda: parse_stability_settings({"gp_times_fd": {"start": 0, "stop": 1, "num": 2,
                                                          UNKNOWN: 1}}, study, "x"),
        r"a grid table has (.+)$")
    assert set(grid) == {"start", "stop", "num"}
    assert "exactly the keys `start`, `stop`, `num`" in STUDY_FILES


def test_montecarlo_keys_are_the_parsers():
    assert page_keys("[montecarlo]") == set(mc_known("montecarlo"))
    # [study] as in a closed-loop study, without reference; [sensing] without seed
    assert set(mc_known("study")) == page_keys("[study]") - {"reference", "claims"}
    data = copy.deepcopy(MINIMAL_MC)
    data["sensing"] = {"seed": 1}
    with pytest.raises(StudyError, match=r"\[sensing\] seed"):
        parse_montecarlo(data)
    assert "`[study]` has no `reference` key" in STUDY_FILES
    assert "nor a `claims` key" in STUDY_FILES
    assert "`[sensing]` has no `seed` key" in STUDY_FILES
    data = {**copy.deepcopy(MINIMAL_MC), UNKNOWN: {}}
    sections = known_from_error(lambda: parse_montecarlo(data), r"known sections: (.+)$")
    for section in sections:
        assert f"`{section}`" in STUDY_FILES


def test_montecarlo_error_parameters_are_the_parsers():
    data = copy.deepcopy(MINIMAL_MC)
    data["montecarlo"]["errors"] = {UNKNOWN: {"distribution": "fixed", "value": 0.0}}
    known = known_from_error(lambda: parse_montecarlo(data), r"; known: (.+)$")
    names = {row[0].strip("`") for row in page_tables()["[montecarlo.errors.NAME]"]
             if not row[0].startswith('`"')}
    assert names == set(known)


def test_montecarlo_distributions_are_the_parsers():
    rows = [r for r in page_tables()["[montecarlo.errors.NAME]"] if r[0].startswith('`"')]
    documented: dict[str, set[str]] = {}
    for row in rows:
        documented.setdefault(row[0].strip('`"'), set()).add(row[1].strip("`"))
    data = copy.deepcopy(MINIMAL_MC)
    data["montecarlo"]["errors"] = {"platform_com": {"distribution": UNKNOWN}}
    kinds = known_from_error(lambda: parse_montecarlo(data),
                             r"distribution must be one of (.+), got")
    kinds = [k.strip(" '") for k in kinds[0].split("|")]
    assert set(documented) == set(kinds)
    for kind in kinds:
        data["montecarlo"]["errors"] = {"platform_com": {"distribution": kind, UNKNOWN: 1}}
        keys = known_from_error(lambda: parse_montecarlo(data))
        assert set(keys) - {"distribution"} == documented[kind], kind


# --- the defaults the page quotes ----------------------------------------------------------------
def _literal(cell: str):
    """The value of a default cell that is one TOML literal in backticks, else None."""
    match = re.fullmatch(r"`([^`]+)`", cell)
    if not match:
        return None
    try:
        return tomllib.loads(f"v = {match.group(1)}")["v"]
    except tomllib.TOMLDecodeError:
        return None


def _same(documented, used) -> bool:
    if isinstance(documented, dict):  # a grid table {start, stop, num}
        return np.allclose(np.linspace(documented["start"], documented["stop"],
                                       documented["num"]), used)
    if isinstance(used, list) and not isinstance(documented, list):
        return all(v == documented for v in used)  # a diagonal given as one number
    return documented == used


@pytest.mark.parametrize("heading, section", [(h, s) for h, s in CLOSED_LOOP.items()
                                              if s not in ("estimates", "case")])
def test_closed_loop_defaults(heading, section):
    data = copy.deepcopy(MINIMAL)
    data.setdefault(section, {})  # an empty section: its defaults (recorded only when present, as [integral])
    resolved = parse_study(data).resolved[section]
    checked = 0
    for key, _type, _unit, default, *_ in page_tables()[heading]:
        value = _literal(default)
        if value is not None and key.strip("`") in resolved:
            assert _same(value, resolved[key.strip("`")]), (key, default)
            checked += 1
    assert checked >= 1 or section == "task"


def test_estimate_defaults_are_the_actual_parameters():
    from stewart_pin.model.parameters import ACTUAL

    for key, _type, _unit, default, *_ in page_tables()["[estimates.NAME]"]:
        value = _literal(default)
        if value is not None:
            assert np.allclose(value, getattr(ACTUAL, key.strip("`"))), key


def test_stability_and_montecarlo_defaults():
    study = parse_study(copy.deepcopy(MINIMAL))
    resolved = parse_stability_settings({}, study, "x").resolved()
    for key, _type, _unit, default, *_ in page_tables()["[stability]"]:
        value = _literal(default)
        if value is not None:
            assert _same(value, resolved[key.strip("`")]), key
    mc = parse_montecarlo(copy.deepcopy(MINIMAL_MC)).resolved["montecarlo"]
    for key, _type, _unit, default, *_ in page_tables()["[montecarlo]"]:
        value = _literal(default)
        if value is not None:
            assert _same(value, mc[key.strip("`")]), key


def test_montecarlo_laws_default_is_the_parsers_and_the_docstring_points_to_the_page():
    """The page quotes the default of ``laws`` with a note (not a bare literal, which the test
    above reads): its literal is the laws a study without the key runs; the module's
    docstring does not restate the format, it names the page."""
    import stewart_pin.montecarlo as mc

    row = next(r for r in page_tables()["[montecarlo]"] if r[0] == "`laws`")
    documented = tomllib.loads("v = " + re.match(r"`([^`]+)`", row[3]).group(1))["v"]
    assert parse_montecarlo(copy.deepcopy(MINIMAL_MC)).laws == tuple(documented)
    assert "docs/study-files.md" in mc.__doc__


# --- the paper page ------------------------------------------------------------------------------
def test_paper_page_defines_every_equation_the_library_cites():
    defined = {int(n) for n in re.findall(r"\(Eq\. (\d+)[a-c]?\)", PAPER)}
    assert defined == set(range(1, 15))
    cited = set()
    for path in (REPO / "stewart_pin").rglob("*.py"):
        cited |= {int(n) for n in re.findall(r"\bEq\. ?(\d+)", path.read_text())}
    assert cited and cited <= defined, sorted(cited - defined)
    for claim in "abcdef":
        assert f"**({claim})**" in PAPER


def test_paper_page_table1_is_the_parameters():
    from stewart_pin.model.parameters import ACTUAL, table1_estimates

    est = table1_estimates()
    rows = {m.group(1): (float(m.group(2)), float(m.group(3))) for m in
            re.finditer(r"^\| (.+?) \| ([\d.]+) (?:m|kg) \| ([\d.]+) (?:m|kg) \|$", PAPER,
                        re.MULTILINE)}
    assert rows == {
        "radius of the base": (ACTUAL.base_radius, est.base_radius),
        "radius of the platform": (ACTUAL.platform_radius, est.platform_radius),
        "mass of the platform": (ACTUAL.platform_mass, est.platform_mass),
        "mass of an upper leg": (ACTUAL.upper_leg_mass, est.upper_leg_mass),
        "mass of a lower leg": (ACTUAL.lower_leg_mass, est.lower_leg_mass),
    }


# --- where the documents point --------------------------------------------------------------------
@pytest.mark.parametrize("command", ["simulate", "paper", "stability", "montecarlo"])
def test_help_names_the_study_file_reference(command, capsys):
    from stewart_pin.cli.main import main

    assert main([command, "--help"]) == 0
    assert "docs/study-files.md" in capsys.readouterr().out


OWN_DOCUMENTS = [REPO / "README.md", *DOCS.glob("*.md"), *(REPO / "studies").glob("*.toml"),
                 *(REPO / "cli").glob("*"), *sorted((REPO / "stewart_pin").rglob("*.py")),
                 *(REPO / "examples").glob("*.py")]
"""The documents and sources this test holds to point inside the repository."""


def _pointing_outside(path: Path) -> list[str]:
    """What ``path`` names outside the repository: a path of the machine it was written on, or
    a relative Markdown link whose target does not exist (no exemption: every page it links to
    is in the repository)."""
    text = path.read_text()
    wrong = [outside for outside in ("READING.md", "/work/", "shared/paper", "shared/notes") if outside in text]
    for link in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
        if not re.match(r"^[a-z]+://", link) and not (path.parent / link).resolve().exists():
            wrong.append(link)
    return wrong


@pytest.mark.parametrize("path", OWN_DOCUMENTS, ids=lambda p: p.relative_to(REPO).as_posix())
def test_documents_point_inside_the_repository(path):
    assert _pointing_outside(path) == []


def test_a_link_to_a_missing_page_is_found(tmp_path):
    """The check itself: a link to a page that is not there (``limits.md`` included), a
    machine's path; an existing page, an anchor and a web address pass."""
    (tmp_path / "here.md").write_text("x")
    page = tmp_path / "page.md"
    page.write_text("[a](here.md) [b](here.md#part) [c](https://example.org/x.md) [d](limits.md)"
                    " [e](sub/gone.md#y) see /work/notes")
    assert _pointing_outside(page) == ["/work/", "limits.md", "sub/gone.md"]


# --- studies/stability_map.toml: its comments are true -------------------------------------------
MAP_FILE = REPO / "studies" / "stability_map.toml"


def _comment(marker: str) -> str:
    """The comment of the last line that starts with ``marker`` (the [stability] section
    comes last)."""
    line = [line for line in MAP_FILE.read_text().splitlines() if line.startswith(marker)][-1]
    return line.split("#", 1)[1]


def test_stability_map_comments_quote_its_values():
    data = tomllib.loads(MAP_FILE.read_text())
    study = parse_study(data)
    settings = parse_stability_settings(data["stability"], study, str(MAP_FILE))
    vs, est, fd = data["varying_stiffness"], data["estimates"]["table1"], 500.0
    assert np.linalg.norm(data["task"]["Fd"][:3]) == fd
    # [varying_stiffness]: "Gp = 200/500 = 0.4 1/N, GI = 2000/500 = 4.0 1/(N s)"
    quoted = re.search(r"Gp = ([\d.]+)/500 = ([\d.]+) 1/N, GI = ([\d.]+)/500 = ([\d.]+) 1/\(N s\)",
                       _comment("[varying_stiffness]"))
    assert quoted, _comment("[varying_stiffness]")
    gp_fd, gp, gi_fd, gi = (float(v) for v in quoted.groups())
    assert (gp_fd, gi_fd) == (vs["gp_times_fd"], vs["gi_times_fd"])
    assert (gp, gi) == (gp_fd / fd, gi_fd / fd)
    # the grids hold the case's own point
    assert est["platform_mass"] / 20.0 == 0.5 in settings.platform_mass_ratio
    legs = (est["upper_leg_mass"] + est["lower_leg_mass"]) / (2.0 + 6.0)
    assert legs == 0.8125 in settings.leg_mass_ratio
    assert vs["gp_times_fd"] in settings.gp_times_fd and vs["gi_times_fd"] in settings.gi_times_fd
    # the grids the comments spell out
    for key in ("platform_mass_ratio", "gp_times_fd", "gi_times_fd"):
        quoted = [v.strip() for v in _comment(f"{key} =").split(",") if v.strip() != "..."]
        values = [float(v) for v in quoted]
        grid = getattr(settings, key)
        assert values[0] == grid[0] and values[-1] == grid[-1] and set(values) <= set(grid), key
        if "..." in _comment(f"{key} ="):
            assert values[1] == pytest.approx(grid[1]), key
    # the description's "10 x 10 x 10 x 10 points), 20 of them also simulated"
    shape = re.search(r"\((\d+) x (\d+) x (\d+) x (\d+) points\), (\d+) of them",
                      data["study"]["description"]).groups()
    assert tuple(int(v) for v in shape[:4]) == settings.grid_shape
    assert int(shape[4]) == settings.simulated


def test_stability_map_comment_on_the_stable_band(sm):
    """The comment names the grid's Gp |Fd| values that are linearly stable at the case's
    own estimates and GI |Fd|; the linear analysis of those points must say the same."""
    from stewart_pin.analysis.stability_map import stability_map

    data = tomllib.loads(MAP_FILE.read_text())
    study = parse_study(data)
    settings = parse_stability_settings(data["stability"], study, str(MAP_FILE))
    match = re.search(r"stable from Gp \|Fd\| = (-?\d+) to (-?\d+)",
                      MAP_FILE.read_text().replace("\n#", ""))
    assert match, "the comment on the stable band"
    low, high = (float(v) for v in match.groups())
    grid = stability_map(study.case(settings.case), sm, [0.5], [0.8125], settings.gp_times_fd,
                         [data["varying_stiffness"]["gi_times_fd"]])
    stable = sorted(grid.loc[grid["stable"].astype(bool), "gp_times_fd"])
    assert (stable[0], stable[-1]) == (low, high)
    assert stable == [g for g in settings.gp_times_fd if low <= g <= high]  # one band


def test_studies_comments_name_the_format_page():
    for path in (REPO / "studies").glob("*.toml"):
        assert "docs/study-files.md" in path.read_text(), path.name


# --- the front door and the site -----------------------------------------------------------------
README = (REPO / "README.md").read_text()
HISTORY = re.compile(r"\bissues? \d+|\bthis (session|machine|work)\b|\bthe end of this\b|\bsession\b",
                     re.IGNORECASE)
"""Development-log wording that documentation does not use."""


def test_readme_is_a_front_door():
    assert len(README.splitlines()) <= 200
    assert not HISTORY.search(README), HISTORY.search(README)
    for command in ('python -m venv .venv && . .venv/bin/activate && pip install . && stewart-pin paper',
                    'python -m venv .venv && . .venv/bin/activate && pip install ".[test]" && pytest'):
        assert command in README
    ci = (REPO / ".ci" / "run").read_text()
    assert 'pip install ".[test]"' in ci and "\npytest\n" in ci and "sphinx-build -W" in ci
    figure = re.search(r"!\[[^]]*\]\((docs/[\w.-]+\.png)\)", README).group(1)
    assert (REPO / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import inspect

    from stewart_pin.outputs.report import write_figures

    assert f'out / "{Path(figure).name}"' in inspect.getsource(write_figures)  # one paper writes


@pytest.mark.parametrize("path", sorted(DOCS.glob("*.md")), ids=lambda p: p.name)
def test_pages_read_as_documentation(path):
    match = HISTORY.search(path.read_text())
    assert not match, match


def _cli_page_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_cli_page", DOCS / "make_cli_page.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_cli_page_is_the_parsers():
    assert (DOCS / "cli.md").read_text() == _cli_page_module().cli_page(), \
        "regenerate: python docs/make_cli_page.py"


def test_cli_page_names_every_command_and_option():
    import argparse

    from stewart_pin.cli.main import build_parser

    page = (DOCS / "cli.md").read_text()
    headings = set(re.findall(r"^#{2,3} `([^`]+)`$", page, re.MULTILINE))

    def walk(parser):
        yield parser
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for child in action.choices.values():
                    yield from walk(child)

    parsers = list(walk(build_parser()))
    assert headings == {p.prog for p in parsers}
    for parser in parsers:
        section = page.split(f"`{parser.prog}`\n", 1)[1].split("\n#", 1)[0]
        for action in parser._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"`{option}" in section or f", {option}" in section, (parser.prog, option)
            if not action.option_strings and action.help and action.help != argparse.SUPPRESS:
                assert " ".join(action.help.split())[:40].replace("|", "\\|") in section, \
                    (parser.prog, action.dest)


def test_licence_citation_and_changelog_agree_with_pyproject():
    import yaml

    with open(REPO / "pyproject.toml", "rb") as f:
        project = tomllib.load(f)["project"]
    assert project["license"] == {"text": "BSD-3-Clause"}
    licence = (REPO / "LICENSE").read_text()
    assert licence.startswith("BSD 3-Clause License\n\nCopyright (c) 2026, the stewart-pin developers\n")
    assert licence.count("\n\n") >= 5 and "3. Neither the name of the copyright holder" in licence
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert {"message", "title", "authors"} <= set(cff) and cff["version"] == project["version"]
    assert cff["license"] == "BSD-3-Clause"
    for ref in cff["references"]:  # the schema's required keys of a reference
        assert {"type", "title", "authors"} <= set(ref) and ref["authors"]
    paper = [r for r in cff["references"] if r["type"] == "conference-paper"]
    assert len(paper) == 1
    changelog = (REPO / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in changelog and f"## [{project['version']}]" in changelog



def test_plant_keys_are_the_parsers():
    """[plant]: the file keys of its table and every [estimates.NAME] key but leg_length_offsets."""
    known = set(study_known("plant"))
    assert page_keys("[plant]") == {"urdf", "sidecar", "home"}
    assert known == page_keys("[plant]") | (page_keys("[estimates.NAME]") - {"leg_length_offsets"})
    assert "any\n`[estimates.NAME]` key but `leg_length_offsets`" in STUDY_FILES
