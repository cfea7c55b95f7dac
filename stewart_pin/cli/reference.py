"""What the commands' ``--help`` says of study arguments and of the reference pages.

The reference pages are installed with the package (:func:`stewart_pin.data_files.reference_page`),
so ``--help`` prints the path of the page on this install; the help text keeps that path
whole on its line (:class:`HelpFormatter`).
"""

from __future__ import annotations

import argparse
import textwrap

from stewart_pin.data_files import reference_page

STUDY_ARGUMENT = ("study file (TOML), or the name of a shipped study ('stewart-pin studies' "
                  "lists them), e.g. {example}; a file at that path wins over a shipped study")
"""The help of a ``STUDY`` argument (``{example}``: a shipped study's name)."""


def study_files_epilog() -> str:
    """The epilog of the commands that read study files: where the format is described."""
    return (f"Study-file format (every key, unit, default, range): {reference_page('study-files.md')} ; "
            f"size limits: {reference_page('limits.md')}")


class HelpFormatter(argparse.HelpFormatter):
    """argparse's formatter, but a path (or any long word) is never split across lines."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        return textwrap.fill(" ".join(text.split()), width, initial_indent=indent,
                             subsequent_indent=indent, break_long_words=False,
                             break_on_hyphens=False)
