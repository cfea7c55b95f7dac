"""Write ``docs/cli.md``, the command-line reference, from the argparse parsers.

Every command of :func:`stewart_pin.cli.main.build_parser` gets a section: its
description, its usage, a table of its arguments with their help, and its epilog. The
installed paths the help prints for the reference pages become links to the pages.
``tests/test_docs.py`` holds the committed page to what this script writes now, so a
change of the command line that is not regenerated fails the tests. Run from anywhere::

    python docs/make_cli_page.py
"""

from __future__ import annotations

import argparse
from pathlib import Path

from stewart_pin.cli.main import build_parser
from stewart_pin.data_files import reference_page

PAGE = Path(__file__).resolve().parent / "cli.md"
WIDTH = 88
"""Columns of the usage blocks (fixed, so that the page does not depend on the terminal)."""
PAGES = ("study-files.md", "limits.md", "paper.md")
"""The reference pages the help names by their installed path."""

INTRO = """\
# The command line

`stewart-pin COMMAND ...` (also `python -m stewart_pin COMMAND ...`). `--help` works at
every level, `--version` at the top. Bad input is one line on stderr,
`stewart-pin: error: <message>`, exit code 1; the exit codes and the outputs of each
command: [outputs and columns](outputs.md). A `STUDY` argument is a path to a study file
([study files](study-files.md)); where no file is at that path, it is the name of a study
shipped with the package, as `stewart-pin studies` lists them: its path under the shipped
`studies/` folder without `.toml` (`paper`, `mass_errors`, `robustness/anchor_sizes`),
with or without `.toml`. A file at that path always wins.

This page is generated from the parsers by `docs/make_cli_page.py`.
"""


def _links(text: str) -> str:
    """The help's installed paths of the reference pages as links to the pages."""
    for name in PAGES:
        text = text.replace(str(reference_page(name)), f"[{name}]({name})")
    return text


def _cell(text: str) -> str:
    return _links(" ".join(text.split())).replace("|", "\\|")


def _section(parser: argparse.ArgumentParser, level: int) -> list[str]:
    formatter = argparse.HelpFormatter(parser.prog, width=WIDTH)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    lines = [f"{'#' * level} `{parser.prog}`", ""]
    if parser.description:
        lines += [_links(" ".join(parser.description.split())), ""]
    lines += ["```text", formatter.format_help().strip(), "```", ""]
    rows, children = [], []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help or "" for choice in action._choices_actions}
            for name, child in action.choices.items():
                rows.append((f"`{name}`", f"command: {helps.get(name, '')}"))
                children.append(child)
            continue
        invocation = formatter._format_action_invocation(action)
        rows.append((f"`{invocation}`", formatter._expand_help(action) if action.help else ""))
    if rows:
        lines += ["| argument | meaning |", "| --- | --- |"]
        lines += [f"| {_cell(a)} | {_cell(b)} |" for a, b in rows]
        lines.append("")
    if parser.epilog:
        lines += [_links(" ".join(parser.epilog.split())), ""]
    for child in children:
        lines += _section(child, min(level + 1, 3))
    return lines


def cli_page() -> str:
    """The text of ``docs/cli.md``, from the parsers as they are."""
    return INTRO + "\n" + "\n".join(_section(build_parser(), 2)).rstrip() + "\n"


if __name__ == "__main__":
    PAGE.write_text(cli_page())
    print(f"wrote {PAGE}")
