"""Validation helpers shared by the study-file readers: one-line messages naming the key.

The three TOML readers -- :mod:`stewart_pin.studies.reader` (the closed-loop sections),
:mod:`stewart_pin.montecarlo` (``[montecarlo]``) and :mod:`stewart_pin.studies.stability_settings`
(``[stability]``) -- report every problem as one :class:`~stewart_pin.errors.StudyError`
line ``SOURCE: WHERE TEXT``, e.g. ``studies/x.toml: [montecarlo] trials must be an
integer > 0, got 0``. This module holds what they share: how a value is shown in a
message, what counts as a number, the unknown-key check with its "did you mean" hint, the
table, integer and size-limit checks.
"""

from __future__ import annotations

import difflib
import json
import math
from typing import Iterable, NoReturn

import numpy as np

from stewart_pin.errors import StudyError


def one_line(text) -> str:
    """``text`` with every run of white space (new lines too) made one space."""
    return " ".join(str(text).split())


def show(value) -> str:
    """A value as a message shows it: TOML-like (JSON), on one line, at most 80 characters."""
    if isinstance(value, str):
        text = repr(value)
    else:
        try:
            text = json.dumps(value, default=str)
        except (TypeError, ValueError):
            text = repr(value)
    text = one_line(text)
    return text if len(text) <= 80 else text[:77] + "..."


def is_number(value) -> bool:
    """A TOML integer or float that is finite (``true`` / ``false`` are not numbers)."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def is_integer(value) -> bool:
    """A TOML integer (not a boolean, not a float)."""
    return isinstance(value, int) and not isinstance(value, bool)


def fail(source: str, where: str, text: str) -> NoReturn:
    """Raise the one-line :class:`StudyError` ``SOURCE: WHERE TEXT``."""
    raise StudyError(one_line(f"{source}: {where} {text}"))


def close_match(name: str, known: Iterable[str]) -> str | None:
    """The known name closest to a misspelt ``name``, or None."""
    hint = difflib.get_close_matches(name, list(known), n=1)
    return hint[0] if hint else None


def did_you_mean(name: str, known: Iterable[str], form: str = "{!r}") -> str:
    """`` (did you mean 'x'?)`` for the closest known name, or ``""``."""
    hint = close_match(name, known)
    return f" (did you mean {form.format(hint)}?)" if hint is not None else ""


def check_keys(source: str, table: dict, known, where: str) -> None:
    """Every key of ``table`` is one of ``known``; else ``WHERE: unknown key 'k' ...``."""
    for key in table:
        if key not in known:
            fail(source, f"{where}:", f"unknown key {key!r}{did_you_mean(key, known)}; "
                                      f"known keys: {', '.join(known)}")


def table(source: str, data: dict, key: str, where: str, required: bool = False,
          form: str = "") -> dict:
    """The sub-table ``data[key]`` (``{}`` when absent and not ``required``)."""
    value = data.get(key)
    if value is None:
        if required:
            fail(source, where, "section is required")
        return {}
    if not isinstance(value, dict):
        fail(source, where, f"must be a table{form}, got {show(value)}")
    return value


def integer(source: str, data: dict, key: str, where: str, default: int | None = None,
            minimum: int = 0) -> int:
    """``data[key]``, an integer ``>= minimum`` (``default`` when absent; required when
    ``default`` is None)."""
    if key not in data:
        if default is None:
            fail(source, where, f"{key} is required")
        return int(default)
    value = data[key]
    if not (is_integer(value) and value >= minimum):
        what = "an integer > 0" if minimum == 1 else f"an integer >= {minimum}"
        fail(source, where, f"{key} must be {what}, got {show(value)}")
    return int(value)


def at_most(source: str, where: str, what: str, value: float, limit: float, name: str,
            unit: str = "") -> None:
    """Refuse ``value > limit``: ``WHERE WHAT = VALUE is above the limit LIMIT (NAME, see
    docs/limits.md)``; ``name`` is the limit's constant in :mod:`stewart_pin.studies.limits`."""
    if value > limit:
        unit = f" {unit}" if unit else ""
        fail(source, where, f"{what} = {_number(value)}{unit} is above the limit of "
                            f"{_number(limit)}{unit} (stewart_pin.studies.limits.{name}, see "
                            "docs/limits.md)")


def _number(value) -> str:
    return str(value) if is_integer(value) else f"{value:.6g}"


def _in_range(value: float, rng: str) -> bool:
    return {"positive": value > 0.0, "non-negative": value >= 0.0, "any": True}[rng]


def _a(rng: str) -> str:
    return {"positive": "a positive number", "non-negative": "a non-negative number",
            "any": "a number"}[rng]


def _numbers(rng: str) -> str:
    return {"positive": "6 positive numbers", "non-negative": "6 non-negative numbers",
            "any": "6 numbers"}[rng]


class TableReader:
    """Typed reads of a TOML table's values, each failure one :class:`StudyError` line
    ``SOURCE: WHERE: TEXT`` naming the file, the section and the key (the study readers
    subclass it)."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, text: str) -> NoReturn:
        fail(self.source, where, text)

    # --- tables and keys ---

    def table(self, data: dict, key: str, required: bool = False) -> dict:
        value = data.get(key)
        if value is None:
            if required:
                self.fail(f"[{key}]", "section is required")
            return {}
        if not isinstance(value, dict):
            self.fail(f"[{key}]", f"must be a table (a [{key}] section), got {show(value)}")
        return value

    def check_keys(self, table: dict, known, where: str) -> None:
        check_keys(self.source, table, known, where)

    # --- values ---

    def number(self, table: dict, key: str, where: str, default=None, rng: str = "positive",
               unit: str = "") -> float:
        if key not in table:
            if default is None:
                self.fail(where, f"{key} is required")
            return float(default)
        value = table[key]
        if not is_number(value) or not _in_range(float(value), rng):
            unit = f" ({unit})" if unit else ""
            self.fail(where, f"{key} must be {_a(rng)}{unit}, got {show(value)}")
        return float(value)

    def diagonal(self, table: dict, key: str, where: str, default=None,
                 rng: str = "positive") -> np.ndarray:
        if key not in table:
            if default is None:
                self.fail(where, f"{key} is required")
            return np.broadcast_to(np.asarray(default, float), (6,)).copy()
        value = table[key]
        ok = (is_number(value) and _in_range(float(value), rng)) or (
            isinstance(value, list) and len(value) == 6
            and all(is_number(v) and _in_range(float(v), rng) for v in value))
        if not ok:
            self.fail(where, f"{key} must be {_a(rng)} or {_numbers(rng)}, got {show(value)}")
        return np.broadcast_to(np.asarray(value, float), (6,)).copy()

    def vector6(self, table: dict, key: str, where: str, default=None) -> np.ndarray:
        if key not in table:
            if default is None:
                self.fail(where, f"{key} is required (6 numbers)")
            return np.array(default, float)
        value = table[key]
        if not (isinstance(value, list) and len(value) == 6 and all(is_number(v) for v in value)):
            self.fail(where, f"{key} must be 6 numbers, got {show(value)}")
        return np.array(value, float)

    def string(self, table: dict, key: str, where: str, default=None, choices=None) -> str:
        if key not in table:
            if default is None:
                self.fail(where, f"{key} is required")
            return default
        value = table[key]
        if choices is not None:
            if value not in choices:
                options = " | ".join(repr(c) for c in choices)
                self.fail(where, f"{key} must be one of {options}, got {show(value)}")
        elif not isinstance(value, str) or not value.strip():
            self.fail(where, f"{key} must be a non-empty string, got {show(value)}")
        return value
