"""``stewart-pin studies``: the shipped study files, by name, with their descriptions.

Every command that reads a study file also takes the name of a shipped study
(:mod:`stewart_pin.studies.catalogue`: a file at that path wins), e.g.
``stewart-pin simulate paper``.
"""

from __future__ import annotations

import argparse
import shutil
import textwrap

from .reference import HelpFormatter


def register(sub) -> None:
    p = sub.add_parser(
        "studies", help="list the shipped study files by name",
        formatter_class=HelpFormatter,
        description="List the study files shipped with the package: each one's name (what "
                    "'simulate', 'stability', 'montecarlo' and 'robustness' take in place of a "
                    "path), the command it is written for and the first line of its description. "
                    "A STUDY argument is a path; where no file is at that path, it is a shipped "
                    "study's name (its path under the shipped studies folder without .toml, "
                    "with or without .toml).")
    p.set_defaults(func=cmd_studies)


def listing(width: int) -> str:
    """The listing :func:`cmd_studies` prints, ``width`` columns wide."""
    from stewart_pin.data_files import shipped_path
    from stewart_pin.studies.catalogue import describe, shipped_studies

    lines = [f"Shipped studies ({shipped_path('studies', '')}); run one by name, "
             "e.g. 'stewart-pin simulate paper'.", ""]
    for name, path in shipped_studies().items():
        study = describe(name, path)
        lines.append(f"{study.name}  ({study.command})")
        if study.description:
            lines.append(textwrap.shorten(study.description, max(width - 4, 20), placeholder=" ...",
                                          initial_indent="    "))
    return "\n".join(lines)


def cmd_studies(args: argparse.Namespace) -> int:
    print(listing(shutil.get_terminal_size().columns))
    return 0
