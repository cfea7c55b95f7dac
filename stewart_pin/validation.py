"""Validation helpers shared by the study-file readers: one-line messages naming the key.

The three TOML readers -- :mod:`stewart_pin.studies` (the closed-loop sections),
:mod:`stewart_pin.montecarlo` (``[montecarlo]``) and :mod:`stewart_pin.stability_settings`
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

from .errors import StudyError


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
    docs/limits.md)``; ``name`` is the limit's constant in :mod:`stewart_pin.limits`."""
    if value > limit:
        unit = f" {unit}" if unit else ""
        fail(source, where, f"{what} = {_number(value)}{unit} is above the limit of "
                            f"{_number(limit)}{unit} (stewart_pin.limits.{name}, see "
                            "docs/limits.md)")


def _number(value) -> str:
    return str(value) if is_integer(value) else f"{value:.6g}"
