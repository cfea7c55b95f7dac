"""A study file's laws of one's own: ``law = "FILE.py:CLASS"`` and the case's ``options``.

The readers of ``[[case]]`` (:mod:`stewart_pin.studies.reader`) and of ``[montecarlo] laws``
(:mod:`stewart_pin.montecarlo.parsing`) call these: a law named by a study file is a
registered name or a plug-in (:mod:`stewart_pin.control.plugin`), ``FILE`` relative to the
study file's folder; its options are the table ``options`` of the case (``[case.options]``,
or ``[montecarlo.options.NAME]`` for a Monte Carlo law), reached by ``--set
case.NAME.options.KEY=VALUE`` and a ``[sweep]`` like any key.
"""

from __future__ import annotations

from pathlib import Path

from stewart_pin.control.plugin import law_entry
from stewart_pin.control.registry import LAW_REGISTRY
from stewart_pin.errors import StewartPinError, StudyError
from stewart_pin.studies.validation import fail, show


def study_folder(source: str) -> Path | None:
    """The folder a study file's plug-ins are relative to (``None``: the working directory,
    for a study parsed from a table)."""
    path = Path(source)
    return path.resolve().parent if path.is_file() else None


def resolve_law(source: str, value, where: str, key: str = "law") -> str:
    """``value`` as a law name of a case (see the module docstring), its plug-in loaded;
    a one-line :class:`~stewart_pin.errors.StudyError` naming ``where`` if it is none."""
    if not isinstance(value, str) or not value.strip():
        fail(source, where, f"{key} must be a non-empty string, got {show(value)}")
    if value in LAW_REGISTRY:
        return value
    try:
        law_entry(value, study_folder(source))
    except StewartPinError as err:
        if ":" not in value and "unknown law" in str(err):
            options = " | ".join(repr(c) for c in LAW_REGISTRY)
            fail(source, where, f"{key} must be one of {options} (or FILE.py:CLASS, package.module:CLASS, "
                                f"an installed plug-in's name), got {show(value)}")
        fail(source, where, str(err))
    return value


def law_options(source: str, table: dict, law: str, where: str) -> dict:
    """The ``options`` table of a case (``{}`` without one); only a plug-in takes one."""
    options = table.get("options", {})
    if not isinstance(options, dict):
        fail(source, where, f"options must be a table of the law's keyword options, got {show(options)}")
    if options and law in LAW_REGISTRY:
        fail(source, where, f"options apply only to a law of one's own (law is {law!r})")
    return dict(options)


def plugin_record(law: str) -> dict | None:
    """The provenance of a case's plug-in for the resolved record and the reports (``file``,
    ``class``, ``sha256``), ``None`` for a built-in law."""
    if law in LAW_REGISTRY:
        return None
    src = law_entry(law).source
    return {"file": src.path, "class": src.class_name, "sha256": src.sha256}


def montecarlo_law_options(source: str, mc: dict, laws) -> dict:
    """The options of the ``[montecarlo]`` laws of one's own, by law: the table
    ``[montecarlo.options.CLASS]`` of each (``CLASS``: the part after the colon, so that
    ``--set montecarlo.options.CLASS.KEY=VALUE`` reaches it)."""
    tables = mc.get("options", {})
    if not isinstance(tables, dict) or not all(isinstance(v, dict) for v in tables.values()):
        fail(source, "[montecarlo.options]", f"must hold one table per law of one's own, got {show(tables)}")
    by_class = {law.rpartition(":")[2]: law for law in laws if law not in LAW_REGISTRY}
    out = {}
    for name, options in tables.items():
        if name not in by_class:
            fail(source, "[montecarlo.options]", f"{name!r} is no law of one's own among the laws "
                                                 f"(classes: {', '.join(by_class) or 'none'})")
        out[by_class[name]] = dict(options)
    return out


def plugin_records(laws) -> dict:
    """``{law: {file, class, sha256}}`` of the laws of one's own among ``laws`` (a Monte Carlo
    manifest's ``plugins``)."""
    return {law: plugin_record(law) for law in laws if law not in LAW_REGISTRY}


def check_plugins(out, recorded, laws) -> None:
    """A resumed Monte Carlo study runs the law files it was started with (their sha256, in
    the manifest's ``plugins``): a changed file is a one-line error."""
    recorded = recorded if isinstance(recorded, dict) else {}
    for law, now in plugin_records(laws).items():
        was = recorded.get(law)
        if not isinstance(was, dict) or now is None:
            continue
        if was.get("sha256") != now["sha256"]:
            raise StudyError(f"{out}: made with another {law} ({was.get('file')}, sha256 "
                             f"{str(was.get('sha256'))[:12]}...; now {now['file']}, "
                             f"{now['sha256'][:12]}...); refusing to resume")


def plugin_lines(cases, stability: bool = False) -> list[str]:
    """One Markdown line per case whose law is one's own: its file, class and sha256 (and,
    for the stability report, the route of its linear form); ``[]`` without any."""
    lines = []
    for case in cases:
        if case.law in LAW_REGISTRY:
            continue
        entry = law_entry(case.law)
        src = entry.source
        text = (f"- case {case.name}: law `{case.law}` ({entry.label}), class `{src.class_name}` of "
                f"`{src.path or 'an installed module'}` (sha256 `{src.sha256 or 'not known'}`)")
        if case.law_options:
            text += f", options {case.law_options}"
        if getattr(entry.law_class, "needs_pose", False):
            text += "; reads the tip pose and twist (a sensor the paper's linear laws do without)"
        if stability:
            own = callable(getattr(entry.law_class, "linear_form", None))
            text += ("; linear form: the law's own (`linear_form`)" if own else
                     "; linear form: central differences of its `step` about the equilibrium")
        lines.append(text)
    return lines
