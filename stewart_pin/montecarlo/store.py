"""The output folder of a Monte Carlo study: manifest, chunks and their checksums, the lock.

``chunks/chunk-NNNNN.parquet`` holds finished trials, written atomically; beside each one,
``chunk-NNNNN.parquet.sha256`` (the ``sha256sum`` format) records the sha256 of its bytes,
written before the chunk takes its name. :meth:`Store.verify` checks every chunk against
its checksum: a chunk that does not match (or has none) is reported, moved into
``chunks/set-aside/`` (renamed, never deleted) and its trials count as not done. A run
holds an exclusive lock (``fcntl.flock``) on ``.lock`` in the folder, so that two runs
cannot write one folder at once.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import re
import sys
from pathlib import Path
from typing import Callable, Iterator

import pandas as pd

from stewart_pin.errors import StudyError
from stewart_pin.outputs.export import atomic_write, write_json, write_text

from .error_parameters import error_columns
from .trial import VERDICT_CHECK, error_text, rows_frame, typed

FORMAT = "stewart-pin-montecarlo/2"
"""Format tag of ``manifest.json`` (``/2``: chunk checksums, the model's files)."""
FORMATS_READ = ("stewart-pin-montecarlo/1", FORMAT)
"""Manifests :func:`~stewart_pin.montecarlo.run_montecarlo` resumes (a ``/1`` folder has no
checksums: its chunks are set aside and run again)."""

CHUNK_RE = re.compile(r"^chunk-(\d+)\.parquet$")
CHECKSUM_SUFFIX = ".sha256"
SET_ASIDE = "set-aside"
LOCK_NAME = ".lock"


def stderr_line(text: str) -> None:
    """Print one warning line on stderr (the default ``notify`` of a store)."""
    print(f"stewart-pin: warning: {text}", file=sys.stderr, flush=True)


class Store:
    """The output folder: manifest, chunks, and the tables built from them.

    ``notify(text)`` is called with one line for each chunk set aside.
    """

    def __init__(self, out, notify: Callable[[str], None] | None = None):
        self.out = Path(out)
        self.chunks = self.out / "chunks"
        self.manifest_path = self.out / "manifest.json"
        self.notify = notify if notify is not None else stderr_line
        self._next_index: int | None = None

    # --- the lock ---

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the folder's exclusive lock; another holder makes it fail at once."""
        path = self.out / LOCK_NAME
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise StudyError(f"{self.out}: another stewart-pin montecarlo run is using "
                                 f"this folder (it holds {path}); wait for it to end or stop "
                                 "it") from None
            yield
        finally:
            os.close(fd)  # closing releases the lock

    # --- the manifest ---

    def read_manifest(self) -> dict:
        try:
            return json.loads(self.manifest_path.read_text())
        except FileNotFoundError:
            raise StudyError(f"{self.out}: no manifest.json, nothing to resume (run without "
                             "--resume to start the study)") from None
        except (OSError, ValueError) as err:
            raise StudyError(f"{self.manifest_path}: unreadable manifest ({err})") from None

    def write_manifest(self, manifest: dict) -> None:
        write_json(self.manifest_path, manifest)

    # --- chunks ---

    def chunk_files(self) -> list[Path]:
        """The stored chunks, in index order."""
        if not self.chunks.is_dir():
            return []
        files = [p for p in self.chunks.iterdir() if CHUNK_RE.match(p.name)]
        return sorted(files, key=_index)

    def holds_study(self) -> bool:
        """Whether the folder holds finished trials (a manifest alone is a start that
        stopped before its first chunk: it does not block a new run)."""
        return bool(self.chunk_files())

    def clean_temporaries(self) -> None:
        """Remove the temporary files a killed run left, and the checksum files whose chunk
        never took its name (never a finished chunk)."""
        if not self.chunks.is_dir():
            return
        for p in self.chunks.iterdir():
            if p.name.startswith(".") and p.name.endswith(".tmp"):
                p.unlink(missing_ok=True)
            elif p.name.endswith(CHECKSUM_SUFFIX) and not p.with_suffix("").exists():
                p.unlink(missing_ok=True)

    def write_chunk(self, rows: list[dict]) -> Path:
        """Write ``rows`` as the next chunk, its checksum first; return its path."""
        if self._next_index is None:
            files = self.chunk_files()
            self._next_index = _index(files[-1]) + 1 if files else 1
        path = self.chunks / f"chunk-{self._next_index:05d}.parquet"
        self._next_index += 1
        df = rows_frame(rows)

        def write(tmp: Path) -> None:
            df.to_parquet(tmp, index=False)
            digest = hashlib.sha256(tmp.read_bytes()).hexdigest()
            write_text(_checksum_path(path), f"{digest}  {path.name}\n")

        return atomic_write(path, write)

    def verify(self) -> list[Path]:
        """Check every chunk against its checksum; set aside (and report) those that do
        not match. Returns the paths they were moved to."""
        moved = []
        for path in self.chunk_files():
            recorded = _recorded(path)
            actual = hashlib.sha256(path.read_bytes()).hexdigest()
            if recorded == actual:
                continue
            target = self._set_aside(path)
            why = ("has no checksum" if recorded is None else
                   f"does not match its checksum (recorded {recorded[:12]}..., found "
                   f"{actual[:12]}...)")
            self.notify(f"{path} {why}: set aside as {target}; its trials run again")
            moved.append(target)
        return moved

    def _set_aside(self, path: Path) -> Path:
        folder = self.chunks / SET_ASIDE
        folder.mkdir(exist_ok=True)
        target, n = folder / path.name, 1
        while target.exists():
            target, n = folder / f"{path.name}.{n}", n + 1
        os.replace(path, target)
        checksum = _checksum_path(path)
        if checksum.exists():
            os.replace(checksum, target.with_name(target.name + CHECKSUM_SUFFIX))
        return target

    def stored_trials(self) -> set[int]:
        """The trial numbers in the chunks (their ``trial`` column only)."""
        done: set[int] = set()
        for f in self.chunk_files():
            done.update(int(t) for t in self._read(f, ["trial"])["trial"])
        return done

    def read_chunks(self, below: int | None = None) -> pd.DataFrame:
        """Every stored row of a trial ``< below`` (duplicates of a (trial, law) dropped,
        the first kept)."""
        frames = []
        for f in self.chunk_files():
            df = self._read(f)
            frames.append(df if below is None else df[df["trial"] < below])
        if not frames:
            return rows_frame([])
        df = pd.concat(frames, ignore_index=True).drop_duplicates(["trial", "law"], keep="first")
        for c in error_columns():  # a kind added since the folder was written: it was exact then
            if c not in df.columns:
                df[c] = 0.0
        if VERDICT_CHECK not in df.columns:  # written before the check: no trial was checked
            df[VERDICT_CHECK] = None
        return typed(df)

    @staticmethod
    def _read(path: Path, columns=None) -> pd.DataFrame:
        try:
            return pd.read_parquet(path, columns=columns)
        except Exception as err:  # noqa: BLE001 -- a damaged file is named
            raise StudyError(f"{path}: unreadable chunk ({error_text(err)})") from None


def _index(path: Path) -> int:
    match = CHUNK_RE.match(path.name)
    return int(match.group(1)) if match else -1


def _checksum_path(chunk: Path) -> Path:
    return chunk.with_name(chunk.name + CHECKSUM_SUFFIX)


def _recorded(chunk: Path) -> str | None:
    try:
        text = _checksum_path(chunk).read_text().split()
    except OSError:
        return None
    return text[0] if text else None
