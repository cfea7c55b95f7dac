"""Settings given on the command line: ``--set SECTION.KEY=VALUE`` over a study file's table.

An override is applied to the table the TOML file gives, before validation, so a value
set this way is checked exactly as the same value in the file would be (same one-line
messages). ``VALUE`` is read as a TOML value (``300``, ``1e-3``, ``true``,
``[0, 0, -500, 0, 0, 0]``, ``"filtered"``); a bare word that is not TOML is taken as a
string (``--set varying_stiffness.acceleration=true`` is the boolean ``true``;
``--set study.name=run2`` the string ``"run2"``).

Paths: ``SECTION.KEY`` (``varying_stiffness.gp_times_fd``), deeper tables with more dots
(``estimates.table1.platform_mass``, ``montecarlo.errors.platform_mass.high``), and one
case of the ``[[case]]`` array by its name: ``case.NAME.KEY`` (``case.eq13.Gp=0.5``).

Blame. When the file alone is valid and a setting makes it invalid, the message names that
setting instead of the file (``--set environment.Kee=3: [environment]: unknown key 'Kee'
...``): :func:`parse_overridden` applies the settings one by one and blames the first after
which validation fails.
"""

from __future__ import annotations

import copy
import tomllib
from typing import Callable, TypeVar

from stewart_pin.errors import StudyError

T = TypeVar("T")


def parse_value(text: str):
    """A TOML value, or the text itself as a string when it is not one."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _case_table(data: dict, name: str, label: str) -> dict:
    cases = data.get("case")
    if isinstance(cases, list):
        for table in cases:
            if isinstance(table, dict) and table.get("name") == name:
                return table
    known = ", ".join(str(t.get("name")) for t in cases or [] if isinstance(t, dict))
    raise StudyError(f"{label}: no [[case]] named {name!r} (cases: {known or 'none'})")


def apply_overrides(data: dict, settings: list[str], labels: list[str] | None = None) -> dict:
    """A copy of the study table ``data`` with every ``SECTION.KEY=VALUE`` of ``settings``
    applied in order; a malformed setting is a one-line :class:`StudyError` that starts
    with its label (default ``--set SETTING``; a sweep's point names itself)."""
    out = copy.deepcopy(data)
    for k, setting in enumerate(settings):
        label = labels[k] if labels is not None else f"--set {setting}"
        path, sep, text = setting.partition("=")
        keys = [k.strip() for k in path.split(".")]
        if not sep or len(keys) < 2 or not all(keys):
            raise StudyError(f"{label}: expected SECTION.KEY=VALUE, e.g. "
                             "varying_stiffness.gp_times_fd=300")
        if keys[0] == "case":
            if len(keys) < 3:
                raise StudyError(f"{label}: a case is set as case.NAME.KEY=VALUE")
            table, keys = _case_table(out, keys[1], label), keys[2:]
        else:
            table = out
        for key in keys[:-1]:
            table = table.setdefault(key, {})
            if not isinstance(table, dict):
                raise StudyError(f"{label}: {key} is not a table in the study file")
        table[keys[-1]] = parse_value(text.strip())
    return out


def parse_overridden(data: dict, settings: list[str], source: str, parse: Callable[[dict], T],
                     labels: list[str] | None = None) -> T:
    """``parse(apply_overrides(data, settings))``; when that raises a :class:`StudyError` and
    the file alone (``source``) is valid, the error names the first setting after which
    ``parse`` fails instead of the file (module docstring), by its label (default
    ``--set SETTING``)."""
    labels = labels if labels is not None else [f"--set {s}" for s in settings]
    merged = apply_overrides(data, settings, labels)  # a malformed setting: its own message
    try:
        return parse(merged)
    except StudyError as err:
        blamed, text = labels[-1] if labels else None, str(err)
        for k in range(len(settings)):
            try:
                parse(apply_overrides(data, settings[:k]))
            except StudyError as earlier:
                if k == 0:
                    raise err from None  # the file itself is invalid: blame it
                blamed, text = labels[k - 1], str(earlier)
                break
        if blamed is None:
            raise
        prefix = f"{source}: "
        text = text[len(prefix):] if text.startswith(prefix) else text
        raise StudyError(f"{blamed}: {text}") from None
