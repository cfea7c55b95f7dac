"""The files shipped with the package: the model, the study files, the reference pages.

The repository's top-level folders ``urdf/``, ``studies/`` and ``docs/`` (its Markdown
pages) are installed as package data under ``stewart_pin/_data/`` (``pyproject.toml``,
``[tool.scikit-build.wheel.packages]``); an editable install or a checkout on the path
leaves them at the top of the checkout. This module imports nothing heavy, so that the
command line's ``--help`` can name the installed pages quickly.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def shipped_path(folder: str, name: str) -> Path:
    """A file of the repository's top-level ``folder`` (``urdf``, ``studies``, ``docs``) as
    installed: ``stewart_pin/_data/FOLDER/NAME`` if the install has it, else the checkout's
    ``FOLDER/NAME``."""
    installed = Path(str(resources.files("stewart_pin"))) / "_data" / folder / name
    return installed if installed.exists() else Path(__file__).resolve().parents[1] / folder / name


def reference_page(name: str) -> Path:
    """A reference page as installed, e.g. ``reference_page("study-files.md")``."""
    return shipped_path("docs", name)
