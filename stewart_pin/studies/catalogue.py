"""The study files shipped with the package, found by name.

A study argument of the command line is a path; where no file is at that path, it is the
*name* of a shipped study: its path under the shipped ``studies/`` folder without
``.toml`` (``paper``, ``mass_errors``, ``robustness/anchor_sizes``), given with or
without ``.toml``. A file always wins over a shipped study of the same name.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from stewart_pin.data_files import shipped_path
from stewart_pin.errors import StudyError


@dataclass(frozen=True)
class ShippedStudy:
    """One shipped study file: its name, path, the command it is for and its description."""

    name: str
    path: Path
    command: str
    """``montecarlo`` (a ``[montecarlo]`` section), ``stability`` (a ``[stability]``
    section) or ``simulate``."""
    description: str


def shipped_studies() -> dict[str, Path]:
    """Every shipped study file by name, sorted (``robustness/...`` after the top level)."""
    folder = shipped_path("studies", "")
    paths = sorted(folder.rglob("*.toml"), key=lambda p: (len(p.relative_to(folder).parts), p))
    return {p.relative_to(folder).with_suffix("").as_posix(): p for p in paths}


def find_study(study: str | Path) -> Path:
    """The file a study argument names: the path itself if something is there, else the
    shipped study of that name; neither is a one-line :class:`~stewart_pin.errors.StudyError`."""
    path = Path(study)
    if path.exists():
        return path
    shipped = shipped_studies()
    name = path.as_posix().removesuffix(".toml")
    if name in shipped:
        return shipped[name]
    raise StudyError(f"{study}: study file not found, and no shipped study has that name "
                     "('stewart-pin studies' lists them)")


def describe(name: str, path: Path) -> ShippedStudy:
    """A shipped study's command and the first line of its ``[study] description``."""
    with open(path, "rb") as f:
        data = tomllib.load(f)
    command = next((k for k in ("montecarlo", "stability") if k in data), "simulate")
    description = str(data.get("study", {}).get("description", "")).strip()
    return ShippedStudy(name, path, command, description.splitlines()[0] if description else "")
