"""Sweeps: one study file, several studies. The ``[sweep]`` table and its points.

A ``[sweep]`` table lists settings, each as ``--set`` takes it (``SECTION.KEY``, deeper
tables with more dots, ``case.NAME.KEY``), with the values it takes::

    [sweep]
    "montecarlo.errors.base_anchors.std" = [1e-6, 1e-5]
    "varying_stiffness.error_space" = ["leg", "normalized"]

Several keys give their product, the first key slowest (4 points above). ``zip = true``
pairs every key's values by position instead (equal lengths); ``zip = [[KEY, KEY, ...],
...]`` pairs the keys of each group by position and takes the product of the groups and
the keys in no group (a group sits at the place of its first key). A *point* is the study
file without ``[sweep]``, with the point's values applied as ``--set KEY=VALUE`` after the
user's own ``--set`` (:func:`select_point`); its folder name is its index and the value of
the first key of each axis (``03-std=1e-05-error_space=normalized``).

Every problem is one :class:`~stewart_pin.errors.StudyError` line naming the file and the
key; a point whose settings the study refuses names the point and the key
(``FILE: [sweep] point 3 (03-...): montecarlo.errors.base_anchors.std = -1: ...``).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from typing import Any

from stewart_pin.errors import StudyError
from stewart_pin.studies.limits import MAX_SWEEP_POINTS
from stewart_pin.studies.validation import show

SWEEP = "sweep"
"""The table's name in a study file."""
ZIP = "zip"
"""The one key of ``[sweep]`` that is not a setting (a setting has at least one dot)."""
FOLDER_VALUE_CHARS = 24
"""Longest value in a point's folder name (the full values are in ``sweep.csv``)."""


@dataclass(frozen=True)
class SweepPoint:
    """One point: its ``index``, ``values`` (key to value, in the table's order), the
    ``settings`` it adds (``KEY=VALUE`` as ``--set`` reads them) and its ``folder`` name."""

    index: int
    values: dict
    settings: tuple[str, ...]
    folder: str


@dataclass(frozen=True)
class Sweep:
    """A ``[sweep]`` table: ``values`` per key (in the table's order) and ``axes``, groups of
    keys that move together, slowest first."""

    source: str
    values: dict
    axes: tuple[tuple[str, ...], ...]

    @property
    def size(self) -> int:
        """The number of points."""
        return math.prod(len(self.values[axis[0]]) for axis in self.axes)

    def point(self, index: int) -> SweepPoint:
        """Point ``index`` (0 <= index < size), the last axis fastest."""
        positions, rest = [], index
        for axis in reversed(self.axes):
            n = len(self.values[axis[0]])
            positions.append(rest % n)
            rest //= n
        at = dict(zip(reversed(self.axes), positions))
        values = {}
        for key in self.values:
            axis = next(a for a in self.axes if key in a)
            values[key] = self.values[key][at[axis]]
        settings = tuple(f"{key}={toml_text(v)}" for key, v in values.items())
        width = max(2, len(str(self.size - 1)))
        parts = [f"{index:0{width}d}"] + [f"{_name_part(a[0])}={_folder_value(values[a[0]])}"
                                          for a in self.axes]
        return SweepPoint(index, values, settings, "-".join(parts))

    def points(self) -> list[SweepPoint]:
        """Every point, in order."""
        return [self.point(i) for i in range(self.size)]


def toml_text(value: Any) -> str:
    """``value`` as TOML text that :func:`~stewart_pin.studies.overrides.parse_value` reads
    back as the same value (a string quoted, floats exact)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(toml_text(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_text(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"not a value a setting takes: {show(value)}")


def _name_part(key: str) -> str:
    return _safe(key.rsplit(".", 1)[-1])


def _folder_value(value: Any) -> str:
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, float):
        text = f"{value:.6g}"
    elif isinstance(value, list):
        text = "+".join(_folder_value(v) for v in value)
    elif isinstance(value, dict):
        text = "+".join(f"{k}_{_folder_value(v)}" for k, v in value.items())
    else:
        text = str(value)
    return _safe(text)[:FOLDER_VALUE_CHARS] or "_"


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._+-]", "_", text)


def _flatten(table: dict, prefix: str, out: list) -> None:
    """The settings of ``[sweep]``: a dotted key not in quotes is a nested table."""
    for key, value in table.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            _flatten(value, f"{path}.", out)
        else:
            out.append((path, value))


def parse_sweep(table: Any, source: str) -> Sweep:
    """Validate a ``[sweep]`` table; every problem is one :class:`StudyError` line."""
    where = f"{source}: [{SWEEP}]"
    if not isinstance(table, dict):
        raise StudyError(f"{where} must be a table, got {show(table)}")
    zipped = table.get(ZIP, False)
    entries: list = []
    _flatten({k: v for k, v in table.items() if k != ZIP}, "", entries)
    values: dict[str, list] = {}
    for raw, value in entries:
        parts = [p.strip() for p in raw.split(".")]
        key = ".".join(parts)
        if len(parts) < 2 or not all(parts):
            raise StudyError(f"{where} {raw!r}: a key is a setting as --set takes it, SECTION.KEY "
                             "(e.g. \"varying_stiffness.error_space\"), or zip")
        if parts[0] == SWEEP:
            raise StudyError(f"{where} {raw!r}: a sweep does not set its own table")
        if key in values:
            raise StudyError(f"{where} {raw!r}: the setting {key} is given twice")
        if not isinstance(value, list) or not value:
            raise StudyError(f"{where} {key} must be a non-empty array of the values it takes, "
                             f"got {show(value)}")
        for v in value:
            try:
                toml_text(v)
            except TypeError as err:
                raise StudyError(f"{where} {key}: {err}") from None
        values[key] = value
    if not values:
        raise StudyError(f"{where} has no setting to sweep: give \"SECTION.KEY\" = [values, ...]")
    groups = _groups(zipped, values, where)
    for group in groups:
        lengths = {k: len(values[k]) for k in group}
        if len(set(lengths.values())) > 1:
            shown = ", ".join(f"{k} {n}" for k, n in lengths.items())
            raise StudyError(f"{where} zip pairs values by position: the keys it pairs need as "
                             f"many values each, got {shown}")
    axes = []
    for key in values:  # in the table's order: a group at the place of its first key
        axis = next((g for g in groups if key in g), (key,))
        if axis not in axes:
            axes.append(axis)
    count = math.prod(len(values[a[0]]) for a in axes)
    if count > MAX_SWEEP_POINTS:
        raise StudyError(f"{where}: {count} points is above the limit of {MAX_SWEEP_POINTS} "
                         "(stewart_pin.studies.limits.MAX_SWEEP_POINTS, see docs/limits.md)")
    return Sweep(source, values, tuple(axes))


def _groups(zipped: Any, values: dict, where: str) -> list[tuple[str, ...]]:
    """The groups of keys ``zip`` pairs (``true``: every key in one group)."""
    if zipped is True:
        return [tuple(values)]
    if zipped is False:
        return []
    shape = ("zip must be true, false or an array of groups of keys, e.g. "
             "[[\"KEY\", \"KEY\"]], got ")
    if not isinstance(zipped, list) or not all(isinstance(g, list) and g for g in zipped):
        raise StudyError(f"{where} {shape}{show(zipped)}")
    groups, seen = [], set()
    for group in zipped:
        keys = []
        for raw in group:
            key = ".".join(p.strip() for p in raw.split(".")) if isinstance(raw, str) else raw
            if key not in values:
                raise StudyError(f"{where} zip: {show(raw)} is not a key of the sweep "
                                 f"(keys: {', '.join(values)})")
            if key in seen:
                raise StudyError(f"{where} zip: {key} is in two groups")
            seen.add(key)
            keys.append(key)
        groups.append(tuple(sorted(keys, key=list(values).index)))
    return groups


def sweep_of(data: Any, source: str) -> Sweep | None:
    """The file's sweep (``None`` without a ``[sweep]`` table)."""
    if not isinstance(data, dict) or SWEEP not in data:
        return None
    return parse_sweep(data[SWEEP], source)


def refuse_sweep(data: Any, source: str) -> None:
    """A one-line :class:`StudyError` when ``data`` has a ``[sweep]`` table: a sweep file is
    run point by point (:func:`select_point`)."""
    sweep = sweep_of(data, source)
    if sweep is not None:
        raise StudyError(f"{source}: a sweep of {sweep.size} studies ([sweep]): run it with "
                         "'stewart-pin simulate' or 'stewart-pin montecarlo' (one study per point), "
                         f"or read one point with --point N (0 <= N < {sweep.size})")


def select_point(data: dict, source: str, overrides, point: int | None):
    """The table, settings and labels a study is read with: ``(data, settings, labels,
    point)``.

    Without ``point``: ``data`` and ``overrides`` as they are (a ``[sweep]`` table is
    refused: :func:`refuse_sweep`). With ``point``: ``data`` without ``[sweep]``, the
    ``overrides`` then the point's settings, each setting's label for the messages
    (``--set KEY=VALUE`` or ``FILE: [sweep] point N (FOLDER): KEY = VALUE``) and the
    :class:`SweepPoint`.
    """
    settings = list(overrides)
    labels = [f"--set {s}" for s in settings]
    if point is None:
        refuse_sweep(data, source)
        return data, settings, labels, None
    sweep = sweep_of(data, source)
    if sweep is None:
        raise StudyError(f"{source}: --point {point}: the file has no [sweep] table")
    if not (isinstance(point, int) and 0 <= point < sweep.size):
        raise StudyError(f"{source}: --point {point}: the sweep has points 0 to {sweep.size - 1}")
    p = sweep.point(point)
    data = {k: v for k, v in data.items() if k != SWEEP}
    labels += [f"{source}: [sweep] point {point} ({p.folder}): {k} = {toml_text(v)}"
               for k, v in p.values.items()]
    return data, settings + list(p.settings), labels, p


def point_record(p: SweepPoint) -> dict:
    """What a point's outputs record of it (``resolved["sweep_point"]``)."""
    return {"index": p.index, "folder": p.folder, "settings": list(p.settings)}

