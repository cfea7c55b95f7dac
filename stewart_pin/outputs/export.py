"""Writing results: tables (CSV) and files written atomically into the folder the user names.

Every file goes first to a temporary name in the same folder and is then renamed over its
final name (``os.replace``), so a reader or an interrupted run never sees half a file.

A whole run's folder is written the same way (:class:`OutputFolder`): it is checked before
anything runs (created, a probe file written and removed), the run writes into a fresh
hidden sibling, and :meth:`OutputFolder.commit` swaps that sibling in whole at the end, so
the files of one run never mix with an older run's (a figure not drawn this time cannot
stay from last time). A run that fails to start leaves nothing behind.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
import pandas as pd

from stewart_pin.errors import StewartPinError

SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
"""A name that may be used as one folder name: letters, digits, ``.``, ``_``, ``-``, not
starting with a dot or a dash."""
NAME_MAX = 255
"""Longest file name (bytes) on the file systems this runs on."""


class OutputError(StewartPinError):
    """An output path that cannot be written: it names the path and the reason."""


def safe_name(name: str, what: str = "name") -> str:
    """``name`` if it is one safe path component (:data:`SAFE_NAME`), else an
    :class:`OutputError` saying why (``../x``, ``a/b``, ``.hidden`` are refused)."""
    if not SAFE_NAME.fullmatch(name) or name in (".", ".."):
        raise OutputError(f"{what} {name!r} cannot be used as a folder name: use letters, "
                          "digits, '.', '_' and '-' only, starting with a letter or digit")
    if len(name.encode()) > NAME_MAX:
        raise OutputError(f"{what} {name[:40]!r}... is longer than {NAME_MAX} bytes")
    return name


class OutputFolder:
    """The folder a run writes, checked first and swapped in whole at the end.

    Parameters
    ----------
    out : path
        The folder the user named. It may exist (a previous run: replaced whole at
        :meth:`commit`); it must not be a file. Its parents are created.

    Notes
    -----
    ``path`` is where the run writes (a hidden sibling ``.NAME.partial-*``);
    :meth:`commit` puts it in place of ``out``; :meth:`discard` removes it.
    """

    def __init__(self, out: str | Path):
        self.out = Path(out)
        if len(self.out.name.encode()) > NAME_MAX:
            raise OutputError(f"{self.out}: the folder name is longer than {NAME_MAX} bytes")
        if self.out.exists() and not self.out.is_dir():
            raise OutputError(f"{self.out}: exists and is not a folder")
        missing = [p for p in [self.out.parent, *self.out.parent.parents] if not p.exists()]
        try:
            self.out.parent.mkdir(parents=True, exist_ok=True)
            self.path = Path(tempfile.mkdtemp(prefix=".sp-partial-", dir=self.out.parent))
            probe = self.path / ".probe"
            probe.write_text("probe")
            probe.unlink()
        except OSError as err:
            for p in missing:  # leave nothing behind: the parents this call made
                try:
                    p.rmdir()
                except OSError:
                    break
            raise OutputError(f"{self.out}: cannot write the output folder "
                              f"({err.strerror or err})") from None
        self._created_parents = missing

    def commit(self) -> Path:
        """Replace ``out`` by the run's folder (an older run's folder is removed)."""
        old = None
        if self.out.exists():
            old = Path(tempfile.mkdtemp(prefix=".sp-old-", dir=self.out.parent))
            os.replace(self.out, old / "run")
        os.replace(self.path, self.out)
        os.chmod(self.out, 0o777 & ~_umask())
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return self.out

    def discard(self) -> None:
        """Remove the run's folder (a failed start: nothing is left behind)."""
        shutil.rmtree(self.path, ignore_errors=True)
        for p in self._created_parents:
            try:
                p.rmdir()
            except OSError:
                break


def atomic_write(path: str | Path, write: Callable[[Path], object]) -> Path:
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
    """Write a table as CSV (no index column) atomically: the bytes of
    ``table.to_csv(path, index=False)``. A long table of numbers (a time series,
    :func:`plain_table`) is formatted in C++ (``_kernel.write_csv``, the GIL released;
    ``benchmarks/bench_csv.py`` measures it against :func:`plain_csv`, itself about twice
    pandas' speed) where the compiled extension loads, else by :func:`plain_csv`: the same
    bytes (``tests/test_outputs.py``)."""
    if not plain_table(table):
        return atomic_write(path, lambda p: table.to_csv(p, index=False))
    ext = _compiled()

    def write(p: Path) -> None:
        if ext is not None:
            compiled_csv(ext, p, table)
            return
        with open(p, "w", encoding="utf-8", newline="") as f:
            f.writelines(plain_csv(table))

    return atomic_write(path, write)


def compiled_csv(ext, path: str | Path, table: pd.DataFrame) -> None:
    """Write a :func:`plain_table` to ``path`` with the compiled writer (``ext``: the
    extension); a failure to open or write is an ``OSError`` naming the file, as Python's."""
    columns = [np.ascontiguousarray(c.to_numpy(), dtype=np.float64) if c.dtype == np.float64
               else c.fillna("").tolist() for _, c in table.items()]
    try:
        ext.write_csv(str(path), list(table.columns), columns, len(table), os.linesep)
    except RuntimeError as err:  # the C++ writer's "PATH: reason"
        raise OSError(str(err)) from None


def _compiled():
    """The compiled extension, or None where it does not load (:func:`write_csv` then
    formats in Python)."""
    from stewart_pin.model.compiled import CompiledUnavailable, extension

    try:
        return extension()
    except CompiledUnavailable:
        return None


CSV_QUOTED = frozenset(',"\r\n')
"""Characters that make the csv module quote a field (pandas' ``QUOTE_MINIMAL``)."""
CSV_ROWS = 10_000
"""Rows formatted at a time by :func:`plain_csv`: the texts of that many rows are held at
once, however long the table."""


def plain_table(table: pd.DataFrame) -> bool:
    """Whether :func:`plain_csv` takes ``table``: float and string columns (at least two),
    names and strings that need no quotes."""
    names = list(table.columns)
    if len(names) < 2 or not all(isinstance(n, str) for n in names) or not _unquoted(names):
        return False
    for i in range(len(names)):
        column = table.iloc[:, i]
        if isinstance(column.dtype, pd.StringDtype):
            if not _unquoted(column.dropna().unique()):
                return False
        elif column.dtype != np.float64:
            return False
    return True


def plain_csv(table: pd.DataFrame) -> Iterator[str]:
    """The text ``table.to_csv(index=False)`` writes for a :func:`plain_table`, in pieces
    (the header, then :data:`CSV_ROWS` rows at a time).

    A float is written as its ``repr`` (the shortest text that reads back to the same float,
    what pandas writes), a missing value as nothing: formatted here column by column and
    joined, instead of pandas' conversion to text and the csv module's writer.
    """
    yield ",".join(table.columns) + os.linesep
    for start in range(0, len(table), CSV_ROWS):
        rows = table.iloc[start:start + CSV_ROWS]
        columns = [_csv_column(rows.iloc[:, i]) for i in range(rows.shape[1])]
        yield "".join(",".join(row) + os.linesep for row in zip(*columns))


def _csv_column(column: pd.Series) -> list[str]:
    """The texts of a float64 or string column as pandas writes them."""
    if column.dtype == np.float64:
        values = column.to_numpy()
        texts = list(map(repr, values.tolist()))
        return ["" if t == "nan" else t for t in texts] if np.isnan(values).any() else texts
    return column.fillna("").tolist()


def _unquoted(texts) -> bool:
    """Whether the csv module writes each of ``texts`` without quotes."""
    return not any(CSV_QUOTED.intersection(t) for t in texts)


def write_json(path: str | Path, data) -> Path:
    """Write JSON (indented, keys sorted) atomically."""
    return write_text(path, json.dumps(data, indent=2, sort_keys=True, default=str) + "\n")
