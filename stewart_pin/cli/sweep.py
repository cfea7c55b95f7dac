"""Running a sweep file (a study file with ``[sweep]``): one study per point.

``stewart-pin simulate SWEEP.toml --out DIR`` and ``stewart-pin montecarlo SWEEP.toml --out
DIR`` read and check every point first (:mod:`stewart_pin.studies.sweep`), then run each
point's study into ``DIR/<point folder>`` as the command runs a study file, and keep in
``DIR``:

``sweep.json``
    what made the folder (format :data:`FORMAT`): the command, the sweep file and the sha256
    of its bytes with the ``--set`` settings, those settings, the ``--trials`` value, and per
    point its index, folder, values, settings, status and wall time.
``sweep.csv``
    one row per point: ``index``, ``folder``, one column per swept key (lists and tables as
    TOML text), ``status`` (``pending``, ``ok``, ``cases_failed``: simulate's exit code 3,
    ``interrupted``, ``error``) and ``wall_time_s``.

Both are rewritten after every point. ``--resume`` continues a sweep: a simulate point that
finished (``ok`` or ``cases_failed``, its folder present) is not run again; a Monte Carlo
point continues its own store (``--resume`` of that folder). A folder made by another sweep
file, other ``--set`` settings or the other command is refused. Ctrl-C keeps every point
finished and what the point under way saved (its finished cases or trials).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterator

import pandas as pd

FORMAT = "stewart-pin-sweep/1"
MANIFEST = "sweep.json"
TABLE = "sweep.csv"
LOCK = ".lock"
FINISHED = ("ok", "cases_failed")
"""Statuses of a simulate point that ``--resume`` does not run again."""


def is_sweep(path) -> bool:
    """Whether the study file at ``path`` has a ``[sweep]`` table."""
    from stewart_pin.studies.reader import read_toml
    from stewart_pin.studies.sweep import SWEEP

    return SWEEP in read_toml(path)[0]


def sweep_digest(path, overrides) -> str:
    """The sha256 of the sweep file's bytes and the ``--set`` settings (as a Monte Carlo
    study's hash)."""
    raw = Path(path).read_bytes()
    return hashlib.sha256(raw + (json.dumps(list(overrides)).encode() if overrides else b"")).hexdigest()


@contextlib.contextmanager
def _lock(out: Path) -> Iterator[None]:
    from stewart_pin.errors import StudyError

    fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise StudyError(f"{out}: another stewart-pin sweep is using this folder") from None
        yield
    finally:
        os.close(fd)


def _value_text(value):
    from stewart_pin.studies.sweep import toml_text

    return toml_text(value) if isinstance(value, (list, dict)) else value


def _write(out: Path, record: dict) -> None:
    from stewart_pin.outputs.export import write_csv, write_json

    record["updated"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    write_json(out / MANIFEST, record)
    rows = [{"index": p["index"], "folder": p["folder"],
             **{k: _value_text(v) for k, v in p["values"].items()},
             "status": p["status"], "wall_time_s": p["wall_time_s"]} for p in record["points"]]
    write_csv(out / TABLE, pd.DataFrame(rows))


def _start(out: Path, record: dict, resume: bool) -> dict:
    """The record to run with: a new one, or the folder's when resuming (checked)."""
    from stewart_pin.errors import StudyError

    manifest = out / MANIFEST
    if not resume:
        if manifest.exists():
            raise StudyError(f"{out}: already holds a sweep ({MANIFEST}); pass --resume to "
                             "continue it, or choose another --out")
        if out.is_dir() and any(p.name != LOCK for p in out.iterdir()):
            raise StudyError(f"{out}: exists and is not a sweep folder (no {MANIFEST}); choose "
                             "another --out")
        return record
    try:
        was = json.loads(manifest.read_text())
    except FileNotFoundError:
        raise StudyError(f"{out}: no {MANIFEST}, nothing to resume (run without --resume to "
                         "start the sweep)") from None
    except (OSError, ValueError) as err:
        raise StudyError(f"{manifest}: unreadable sweep manifest ({err})") from None
    if was.get("format") != FORMAT:
        raise StudyError(f"{manifest}: not a sweep manifest (format {was.get('format')!r})")
    if was.get("command") != record["command"]:
        raise StudyError(f"{out}: a sweep of 'stewart-pin {was.get('command')}', not of "
                         f"'stewart-pin {record['command']}'; refusing to resume")
    if was.get("study_sha256") != record["study_sha256"]:
        raise StudyError(f"{out}: made by a different sweep file or other --set settings (sha256 "
                         f"{str(was.get('study_sha256'))[:12]}... of {was.get('study_file')}, now "
                         f"{record['study_sha256'][:12]}...); refusing to resume")
    for point, old in zip(record["points"], was.get("points", [])):
        point["status"], point["wall_time_s"] = old.get("status", "pending"), old.get("wall_time_s")
    record["created"] = was.get("created", record["created"])
    return record


def run_sweep(command: str, path, overrides, out: Path, load: Callable[[int], object],
              run: Callable[[object, Path], str], *, resume: bool, quiet: bool,
              trials: int | None = None) -> list[str]:
    """Check every point (``load(index)`` gives its study), then run each (``run(study,
    folder)`` gives its status) into ``out``; return the points' statuses.

    ``--resume`` (``resume``) skips the simulate points already finished; every other point
    is run (a Monte Carlo point's ``run`` resumes its own store). Ctrl-C marks the point
    under way ``interrupted``, writes the sweep's table and stops.
    """
    from stewart_pin.errors import StewartPinError
    from stewart_pin.studies.reader import read_toml
    from stewart_pin.studies.run import relative_path
    from stewart_pin.studies.sweep import sweep_of

    sweep = sweep_of(read_toml(path)[0], str(path))
    assert sweep is not None
    points = sweep.points()
    studies = [load(p.index) for p in points]  # every point checked before anything runs
    now = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    record: dict[str, Any] = {
        "format": FORMAT, "command": command, "study_file": str(Path(path).resolve()),
        "study_sha256": sweep_digest(path, overrides), "overrides": list(overrides),
        "trials_override": trials, "keys": list(sweep.values), "axes": [list(a) for a in sweep.axes],
        "points": [{"index": p.index, "folder": p.folder, "values": p.values,
                    "settings": list(p.settings), "status": "pending", "wall_time_s": None}
                   for p in points],
        "created": now}
    existed = out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise StewartPinError(f"{out}: cannot create the output folder ({err.strerror or err})") from None
    with _lock(out):
        try:
            record = _start(out, record, resume)
        except StewartPinError:
            if not existed:  # a refused start leaves nothing behind
                shutil.rmtree(out, ignore_errors=True)
            raise
        _write(out, record)
        say = (lambda text: None) if quiet else (lambda text: print(text, file=sys.stderr, flush=True))
        for study, point in zip(studies, record["points"]):
            folder = out / point["folder"]
            label = f"sweep: {point['folder']} ({point['index'] + 1}/{len(points)})"
            if command == "simulate" and point["status"] in FINISHED and folder.is_dir():
                say(f"{label}: {point['status']} already, not run again")
                continue
            say(f"{label}: running")
            started = time.perf_counter()
            point["status"] = "error"
            try:
                point["status"] = run(study, folder)
            except KeyboardInterrupt:
                point["status"] = "interrupted"
                print(f"stewart-pin: sweep interrupted; the finished points are kept in "
                      f"{relative_path(out)}/ (sweep.csv); continue with --resume", file=sys.stderr)
                raise
            finally:
                point["wall_time_s"] = round(time.perf_counter() - started, 3)
                _write(out, record)
            say(f"{label}: {point['status']} ({point['wall_time_s']:.1f} s)")
    return [p["status"] for p in record["points"]]


def print_table(out: Path) -> None:
    """The sweep's table on stdout, and where it is."""
    table = pd.read_csv(out / TABLE, dtype=str, keep_default_na=False)
    print(table.to_string(index=False))
    print(f"\n{len(table)} points; sweep table in {out / TABLE}")
