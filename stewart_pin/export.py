"""Writing results: tables (CSV) and files written atomically into the folder the user names.

Every file goes first to a temporary name in the same folder and is then renamed over its
final name (``os.replace``), so a reader or an interrupted run never sees half a file.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Callable

import pandas as pd


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp_path)`` then rename ``tmp_path`` to ``path``; return ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual permissions
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | Path, text: str) -> Path:
    """Write a text file atomically."""
    return atomic_write(path, lambda p: p.write_text(text))


def write_csv(path: str | Path, table: pd.DataFrame) -> Path:
    """Write a table as CSV (no index column) atomically."""
    return atomic_write(path, lambda p: table.to_csv(p, index=False))


def write_json(path: str | Path, data) -> Path:
    """Write JSON (indented, keys sorted) atomically."""
    return write_text(path, json.dumps(data, indent=2, sort_keys=True, default=str) + "\n")


def timeseries_table(results) -> pd.DataFrame:
    """The time series of several cases in one table, a ``case`` column first."""
    frames = [r.data.assign(case=r.case.name) for r in results]
    table = pd.concat(frames, ignore_index=True)
    return table[["case"] + [c for c in table.columns if c != "case"]]
