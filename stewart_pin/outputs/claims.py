r"""The paper's claims (a)-(f), each judged by a stated rule from the measured figures.

:func:`evaluate_claims` takes the metrics table of a run (:func:`stewart_pin.analysis.metrics.metrics_table`,
the run's ``metrics.csv``), the cases' results by name, the group of every case and the
main desired force ``Fd_z``; it returns one :class:`Claim` per claim with the figures it
used, the rule in words and the verdict, which is COMPUTED from the figures by the rule
(never typed in). :func:`claims_markdown` renders them.

The cases, among group ``"main"`` (a case absent from ``groups`` counts as ``"main"``):
the reference is the Eq. 9 case with params ``"exact"``; "eq9", "eq10", "eq13" are the
cases of those laws with params other than ``"exact"`` (the first such row of the table
if there are several). ``|Fd|`` is ``|Fd_z|``.

General rule: a case that did not end ok (status != "ok") fails every condition about
itself; a competitor that did not end ok counts as worse than a case that did. A claim
whose cases are missing is "not tested".

Rules (thresholds are the module constants below):

(a) like the reference: supported if ``rms_force_diff_to_reference(eq13) <= A_RMS_FRACTION |Fd|``
    and ``|final_force(eq13) - final_force(ref)| <= A_FINAL_FRACTION |Fd|``; partly
    supported if only the final-force condition holds; else not supported.
(b) superior to Eq. 9 with the same errors: supported if eq13's RMS force difference to
    the reference and its ``ss_impedance_error_N`` are both below eq9's; partly if one is;
    else not supported.
(c) beats the other laws with errors, above all in overshoot and transient length: eq13
    against eq9 and eq10 on ``force_overshoot_pct``, ``settling_time_s`` and the RMS force
    difference to the reference; eq13 is best on a metric if no competitor is strictly
    lower (ties count as best). Supported if best on all three, partly if on at least one,
    else not supported.
(d) large leg force at the start with the stiffness very large and negative for a while:
    supported if (peak ``|tau|`` of eq13 over all legs in the first ``D_EARLY_FRACTION`` of
    the run's time span) ``>= D_PEAK_RATIO`` x (max ``|tau|`` over the legs at the last
    sample) AND ``min Kx_z < -Kx0_z`` (more negative than the nominal stiffness is
    positive); partly if one of them holds; else not supported. Both ratios and the time
    with ``Kx_z < 0`` are reported.
(e) robust to errors in platform and leg masses: this run holds one set of errors (the
    ``montecarlo`` command tests the distribution); supported if eq13 ended ok and its
    ``ss_impedance_error_N`` is ``<= E_SUPPORTED_RATIO`` of both eq9's and eq10's; partly if
    ``<= E_PARTLY_RATIO`` of both; else not supported.
(f) performance depends on Gp, good when Gp is inversely proportional to Fd: from the
    group ``"claim_f"`` cases reference_250, reference_1000, eq13_250_scaled,
    eq13_1000_scaled, eq13_250_fixed, eq13_1000_fixed (``Fd_z`` = -250 N and -1000 N;
    "scaled": Gp proportional to ``1/|Fd|``; "fixed": the 500 N gains). For each force the
    normalized RMS force difference to that force's reference, ``rms(Fe_z - Fe_z,ref) / |Fd|``
    over the common samples, from the time series, for scaled and fixed. Supported if
    scaled <= fixed at both forces, partly at one, else not supported; "not tested" if the
    group is absent (or incomplete). The main run's eq13 figure is reported too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import pandas as pd

from stewart_pin import columns as col
from stewart_pin.analysis.metrics import rms_force_difference

A_RMS_FRACTION = 0.10
"""(a): RMS force difference to the reference allowed, as a fraction of ``|Fd|``."""
A_FINAL_FRACTION = 0.01
"""(a): final force difference to the reference allowed, as a fraction of ``|Fd|``."""
D_EARLY_FRACTION = 0.10
"""(d): the "start" is this fraction of the run's time span."""
D_PEAK_RATIO = 1.5
"""(d): early peak leg force over final leg force needed for "a large leg force at the start"."""
E_SUPPORTED_RATIO = 0.05
"""(e): eq13's steady impedance error over eq9's and eq10's for "supported"."""
E_PARTLY_RATIO = 0.50
"""(e): the same ratio for "partly supported"."""
F_FORCES = (250, 1000)
"""(f): the desired force magnitudes (N) of the claim_f group."""

SUPPORTED, PARTLY, NOT_SUPPORTED, NOT_TESTED = ("supported", "partly supported",
                                                "not supported", "not tested")
VERDICTS = (SUPPORTED, PARTLY, NOT_SUPPORTED, NOT_TESTED)

CLAIM_TEXTS = {
    "a": "Eq. 13 with errors behaves very like the reference.",
    "b": "[Eq. 13] is superior to Eq. 9 with the same errors.",
    "c": "[Eq. 13] beats the other laws with errors, above all in overshoot and length of "
         "the transient.",
    "d": "A large leg force at the start, when large acceleration is needed, with the "
         "stiffness very large and negative for a while, which compensates the "
         "underestimated masses.",
    "e": "[Eq. 13 is] robust to errors in platform and leg masses.",
    "f": "Performance depends on Gp, good when Gp is inversely proportional to Fd.",
}
"""The claims as docs/paper.md states them (section "What the paper claims (a)-(f)")."""

CLAIM_TITLES = {
    "a": "Eq. 13 with errors is close to the reference",
    "b": "Eq. 13 is superior to Eq. 9 with the same errors",
    "c": "Eq. 13 beats the other laws in overshoot and transient length",
    "d": "large leg force at the start, stiffness large and negative",
    "e": "robustness to mass errors",
    "f": "Gp inversely proportional to Fd works well",
}


@dataclass
class Claim:
    """One claim, the figures measured for it, the rule and the verdict the rule gives."""

    label: str
    text: str
    figures: dict[str, float]
    criterion: str
    verdict: str
    title: str = ""
    notes: str = ""

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"claim {self.label}: unknown verdict {self.verdict!r}")


def _verdict(n_met: int, n_total: int) -> str:
    """All conditions met: supported; some: partly; none: not supported."""
    if n_met >= n_total:
        return SUPPORTED
    return PARTLY if n_met > 0 else NOT_SUPPORTED


def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v)


def _lower(a: float, a_ok: bool, b: float, b_ok: bool, strict: bool = True) -> bool:
    """Is ``a`` (of a case that ended ok or not) better (lower) than ``b``?

    A case not ok is never better; an ok case beats a competitor not ok or with no value.
    """
    if not a_ok or not _finite(a):
        return False
    if not b_ok or not _finite(b):
        return True
    return a < b if strict else a <= b


def _ratio(a: float, b: float) -> float:
    if not (_finite(a) and _finite(b)):
        return float("nan")
    if b == 0.0:
        return 0.0 if a == 0.0 else float("inf")
    return float(a / b)


def _find_cases(metrics: pd.DataFrame, groups: Mapping[str, str]) -> dict[str, pd.Series]:
    """The rows of the main group's reference, eq9, eq10 and eq13 (those present)."""
    main = metrics[[groups.get(str(c), "main") == "main" for c in metrics["case"]]]
    found = {}
    exact = main["params"] == "exact"
    for key, sel in (("ref", (main["law"] == "eq9") & exact),
                     ("eq9", (main["law"] == "eq9") & ~exact),
                     ("eq10", (main["law"] == "eq10") & ~exact),
                     ("eq13", (main["law"] == "eq13") & ~exact)):
        rows = main[sel]
        if len(rows):
            found[key] = rows.iloc[0]
    return found


def _ok(row: pd.Series | None) -> bool:
    return row is not None and row["status"] == "ok"


def _f(row: pd.Series, col: str) -> float:
    v = row[col]
    return float(v) if v is not None and not (isinstance(v, str)) else float("nan")


def _missing(label: str, needed, found, criterion: str) -> Claim | None:
    lost = [k for k in needed if k not in found]
    if not lost:
        return None
    return Claim(label, CLAIM_TEXTS[label], {}, criterion, NOT_TESTED, CLAIM_TITLES[label],
                 notes="missing case(s) in group main: " + ", ".join(lost))


def _claim_a(c, Fd) -> Claim:
    crit = (f"Supported if the RMS difference of Fe_z between eq13 and the reference is "
            f"<= {100 * A_RMS_FRACTION:g} % of |Fd| and their final Fe_z differ by "
            f"<= {100 * A_FINAL_FRACTION:g} % of |Fd|; partly supported if only the "
            f"final-force condition holds; else not supported (eq13 or the reference not "
            f"ending ok fails both).")
    miss = _missing("a", ("ref", "eq13"), c, crit)
    if miss:
        return miss
    e13, ref = c["eq13"], c["ref"]
    rms = _f(e13, "rms_force_diff_to_reference_N")
    dfin = abs(_f(e13, "final_force_z_N") - _f(ref, "final_force_z_N"))
    both_ok = _ok(e13) and _ok(ref)
    rms_ok = both_ok and _finite(rms) and rms <= A_RMS_FRACTION * Fd
    fin_ok = both_ok and _finite(dfin) and dfin <= A_FINAL_FRACTION * Fd
    verdict = SUPPORTED if (rms_ok and fin_ok) else PARTLY if fin_ok else NOT_SUPPORTED
    figures = {"rms Fe_z diff eq13 to ref [N]": rms,
               "rms diff / |Fd| [%]": 100 * rms / Fd,
               "final Fe_z eq13 [N]": _f(e13, "final_force_z_N"),
               "final Fe_z ref [N]": _f(ref, "final_force_z_N"),
               "|final diff| / |Fd| [%]": 100 * dfin / Fd}
    return Claim("a", CLAIM_TEXTS["a"], figures, crit, verdict, CLAIM_TITLES["a"])


def _claim_b(c) -> Claim:
    crit = ("Supported if eq13's RMS Fe_z difference to the reference and its steady "
            "impedance error (norm of the Eq. 4 residual at the last sample) are both "
            "strictly below eq9's (same errors); partly supported if one is; else not "
            "supported (eq13 not ending ok loses; eq9 not ending ok loses).")
    miss = _missing("b", ("eq9", "eq13"), c, crit)
    if miss:
        return miss
    e13, e9 = c["eq13"], c["eq9"]
    conds = [_lower(_f(e13, col), _ok(e13), _f(e9, col), _ok(e9))
             for col in ("rms_force_diff_to_reference_N", "ss_impedance_error_N")]
    figures = {"rms Fe_z diff to ref, eq13 [N]": _f(e13, "rms_force_diff_to_reference_N"),
               "rms Fe_z diff to ref, eq9 [N]": _f(e9, "rms_force_diff_to_reference_N"),
               "ss impedance error, eq13": _f(e13, "ss_impedance_error_N"),
               "ss impedance error, eq9": _f(e9, "ss_impedance_error_N")}
    return Claim("b", CLAIM_TEXTS["b"], figures, crit, _verdict(sum(conds), 2), CLAIM_TITLES["b"])


_C_METRICS = (("force_overshoot_pct", "force overshoot [%]"),
              ("settling_time_s", "2 % settling time [s]"),
              ("rms_force_diff_to_reference_N", "rms Fe_z diff to ref [N]"))


def _claim_c(c) -> Claim:
    crit = ("eq13 against eq9 and eq10 (with errors) on the force overshoot, the 2 % settling "
            "time of Fe_z and the RMS Fe_z difference to the reference; eq13 is best on a "
            "metric if no competitor is strictly lower (ties count as best; a competitor not "
            "ending ok or without a value counts as worse; eq13 not ending ok is never best). "
            "Supported if best on all three, partly supported if on at least one, else not "
            "supported.")
    miss = _missing("c", ("eq13",), c, crit)
    if miss:
        return miss
    others = [k for k in ("eq9", "eq10") if k in c]
    if not others:
        return Claim("c", CLAIM_TEXTS["c"], {}, crit, NOT_TESTED, CLAIM_TITLES["c"],
                     notes="neither eq9 nor eq10 with errors in group main")
    e13 = c["eq13"]
    figures, n_best = {}, 0
    for metric, name in _C_METRICS:
        for k in ["eq13"] + others:
            figures[f"{name}, {k}"] = _f(c[k], metric)
        best = all(not _lower(_f(c[k], metric), _ok(c[k]), _f(e13, metric), _ok(e13))
                   for k in others) and _ok(e13) and _finite(_f(e13, metric))
        n_best += best
    figures["metrics where eq13 is best (of 3)"] = float(n_best)
    notes = "" if len(others) == 2 else f"only {others[0]} present as a competitor"
    return Claim("c", CLAIM_TEXTS["c"], figures, crit, _verdict(n_best, 3), CLAIM_TITLES["c"], notes)


def _claim_d(c, results: Mapping) -> Claim:
    crit = (f"Supported if eq13's peak |tau| (all legs) in the first {100 * D_EARLY_FRACTION:g} % "
            f"of the run's time span is >= {D_PEAK_RATIO:g} x the largest |tau| at the last "
            f"sample AND min Kx_z < -Kx0_z (the varying stiffness gets more negative than the "
            f"nominal stiffness is positive); partly supported if one of them holds; else not "
            f"supported.")
    miss = _missing("d", ("eq13",), c, crit)
    if miss:
        return miss
    name = str(c["eq13"]["case"])
    if name not in results or len(results[name].data) == 0:
        return Claim("d", CLAIM_TEXTS["d"], {}, crit, NOT_TESTED, CLAIM_TITLES["d"],
                     notes=f"no time series for case {name}")
    r = results[name]
    d = r.data
    t = d[col.TIME].to_numpy(float)
    tau = np.abs(d[col.LEG_FORCES].to_numpy(float))
    early = t <= t[0] + D_EARLY_FRACTION * (t[-1] - t[0])
    peak_early = float(np.max(tau[early]))
    final = float(np.max(tau[-1]))
    ratio = _ratio(peak_early, final)
    kx0 = float(np.atleast_1d(r.case.impedance.Kx)[2])
    kz = d[col.STIFFNESS_Z].to_numpy(float)
    kmin = float(np.min(kz))
    t_neg = float(np.sum(np.diff(t)[kz[:-1] < 0.0])) if t.size > 1 else 0.0
    c1 = _finite(ratio) and ratio >= D_PEAK_RATIO
    c2 = kmin < -kx0
    figures = {"peak |tau| in first 10 % [N]": peak_early,
               "max |tau| at last sample [N]": final,
               "ratio early peak / final": ratio,
               "min Kx_z [N/m]": kmin,
               "Kx0_z [N/m]": kx0,
               "ratio min Kx_z / Kx0_z": _ratio(kmin, kx0),
               "time with Kx_z < 0 [s]": t_neg,
               "run time span [s]": float(t[-1] - t[0])}
    notes = "" if r.status == "ok" else f"eq13 did not end ok: {r.status} ({r.reason})"
    return Claim("d", CLAIM_TEXTS["d"], figures, crit, _verdict(c1 + c2, 2), CLAIM_TITLES["d"], notes)


def _claim_e(c) -> Claim:
    crit = (f"One set of mass errors in this run (the montecarlo command tests the "
            f"distribution of errors). Supported if eq13 ended ok and its steady impedance "
            f"error is <= {100 * E_SUPPORTED_RATIO:g} % of both eq9's and eq10's; partly "
            f"supported if <= {100 * E_PARTLY_RATIO:g} % of both; else not supported (a "
            f"competitor not ending ok counts as meeting the ratio).")
    miss = _missing("e", ("eq13",), c, crit)
    if miss:
        return miss
    others = [k for k in ("eq9", "eq10") if k in c]
    if not others:
        return Claim("e", CLAIM_TEXTS["e"], {}, crit, NOT_TESTED, CLAIM_TITLES["e"],
                     notes="neither eq9 nor eq10 with errors in group main")
    e13 = c["eq13"]
    ss13 = _f(e13, "ss_impedance_error_N")
    figures = {"ss impedance error, eq13": ss13}
    worst = 0.0
    for k in others:
        figures[f"ss impedance error, {k}"] = _f(c[k], "ss_impedance_error_N")
        ratio = _ratio(ss13, _f(c[k], "ss_impedance_error_N"))
        figures[f"ratio eq13 / {k}"] = ratio
        if _ok(c[k]):
            worst = max(worst, ratio) if _finite(ratio) else float("inf")
    figures["eq13 ended ok (1/0)"] = float(_ok(e13))
    if not _ok(e13) or not _finite(ss13):
        verdict = NOT_SUPPORTED
    elif worst <= E_SUPPORTED_RATIO:
        verdict = SUPPORTED
    elif worst <= E_PARTLY_RATIO:
        verdict = PARTLY
    else:
        verdict = NOT_SUPPORTED
    notes = "" if len(others) == 2 else f"only {others[0]} present as a competitor"
    return Claim("e", CLAIM_TEXTS["e"], figures, crit, verdict, CLAIM_TITLES["e"], notes)


def normalized_rms_to_reference(result, reference) -> float:
    """``rms(Fe_z - Fe_z,ref) / |Fd_z of the reference case|`` over the common samples."""
    if len(result.data) == 0 or len(reference.data) == 0:
        return float("nan")
    fd = abs(float(np.atleast_1d(reference.case.Fd)[2]))
    return rms_force_difference(result.data, reference.data) / fd if fd > 0 else float("nan")


def claim_f_points(results: Mapping) -> list[dict]:
    """Claim (f)'s figures per force of :data:`F_FORCES` present in ``results``: ``Fd_abs``,
    ``variant`` (``"scaled"``, ``"fixed"``), ``rms_pct`` (the normalized RMS difference to
    ``reference_F`` in %, NaN where the Eq. 13 run did not end ok), ``status``, and for a
    run that did not end ok ``rms_pct_before_failure`` (the same over the samples it kept,
    as claims.md reports it; NaN for a run that ended ok) and ``failed_at_s``."""
    points = []
    for F in F_FORCES:
        ref = results.get(f"reference_{F}")
        for variant in ("scaled", "fixed"):
            run = results.get(f"eq13_{F}_{variant}")
            if ref is None or run is None:
                continue
            ok = run.status == "ok"
            value = 100 * normalized_rms_to_reference(run, ref)
            end = float(run.data[col.TIME].iloc[-1]) if len(run.data) else 0.0
            points.append({"Fd_abs": float(F), "variant": variant,
                           "rms_pct": value if ok else float("nan"), "status": run.status,
                           "rms_pct_before_failure": float("nan") if ok else value,
                           "failed_at_s": float("nan") if ok else end})
    return points


def _claim_f(c, results: Mapping, groups: Mapping[str, str], Fd) -> Claim:
    crit = ("From the claim_f group (Fd_z = -250 N and -1000 N): for each force, the RMS Fe_z "
            "difference to that force's reference over |Fd|, for eq13 with Gp scaled as "
            "1/|Fd| and eq13 with the fixed 500 N gains. Supported if scaled <= fixed at both "
            "forces, partly supported at one, else not supported (a case, reference included, "
            "not ending ok fails at its force; a fixed case not ending ok loses); not tested "
            "if the group is absent or incomplete.")
    figures = {}
    if "eq13" in c:
        figures["main run: rms diff eq13 to ref / |Fd| [%]"] = \
            100 * _f(c["eq13"], "rms_force_diff_to_reference_N") / Fd
    in_group = {n for n, g in groups.items() if g == "claim_f"}
    if not in_group:
        return Claim("f", CLAIM_TEXTS["f"], figures, crit, NOT_TESTED, CLAIM_TITLES["f"],
                     notes="group claim_f absent from this run")
    needed = [f"{p}_{F}{s}" for F in F_FORCES
              for p, s in (("reference", ""), ("eq13", "_scaled"), ("eq13", "_fixed"))]
    lost = [n for n in needed if n not in in_group or n not in results]
    if lost:
        return Claim("f", CLAIM_TEXTS["f"], figures, crit, NOT_TESTED, CLAIM_TITLES["f"],
                     notes="claim_f group incomplete, missing: " + ", ".join(lost))
    n_met = 0
    for F in F_FORCES:
        ref = results[f"reference_{F}"]
        sc, fx = results[f"eq13_{F}_scaled"], results[f"eq13_{F}_fixed"]
        ns, nf = normalized_rms_to_reference(sc, ref), normalized_rms_to_reference(fx, ref)
        figures[f"Fd {F} N: rms diff / |Fd|, scaled Gp [%]"] = 100 * ns
        figures[f"Fd {F} N: rms diff / |Fd|, fixed Gp [%]"] = 100 * nf
        n_met += (ref.status == "ok") and _lower(ns, sc.status == "ok", nf, fx.status == "ok",
                                                 strict=False)
    figures["forces where scaled <= fixed (of 2)"] = float(n_met)
    return Claim("f", CLAIM_TEXTS["f"], figures, crit, _verdict(n_met, 2), CLAIM_TITLES["f"])


def evaluate_claims(metrics: pd.DataFrame, results: Mapping, groups: Mapping[str, str],
                    Fd_z: float) -> list[Claim]:
    """Judge claims (a)-(f) by the rules of the module docstring.

    ``metrics``: the run's metrics table (columns of :data:`stewart_pin.analysis.metrics.METRIC_COLUMNS`,
    the RMS difference taken against the main reference); ``results``: CaseResult by case
    name (time series for (d) and (f)); ``groups``: group by case name (absent: "main");
    ``Fd_z``: the main desired force (N), used as ``|Fd|``.
    """
    Fd = abs(float(Fd_z))
    if not Fd > 0:
        raise ValueError("Fd_z must be non-zero")
    c = _find_cases(metrics, groups)
    return [_claim_a(c, Fd), _claim_b(c), _claim_c(c), _claim_d(c, results), _claim_e(c),
            _claim_f(c, results, groups, Fd)]


def _fmt(v: float) -> str:
    if not _finite(v):
        return "NaN" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)
    return f"{v:.4g}"


def _cell(text: str) -> str:
    """Text safe in a Markdown table cell (pipes escaped)."""
    return str(text).replace("|", "\\|")


def claims_markdown(claims: list[Claim], title: str) -> str:
    """A Markdown page: title, where the numbers come from, then one section per claim."""
    lines = [f"# {title}", "",
             "The figures below come from the metrics.csv of the same run (one row per "
             "case) and, for (d) and (f), from the cases' time series. Every verdict is "
             "computed from these figures by the criterion stated with it, not typed in. "
             "Forces are the environment's wrench on the tip (the simulator's sign "
             "convention); |Fd| is the magnitude of the main desired force.", ""]
    for cl in claims:
        lines += [f"## ({cl.label}) {cl.title or cl.text}", "", f"> {cl.text}", ""]
        if cl.figures:
            lines += ["| figure | value |", "|---|---:|"]
            lines += [f"| {_cell(k)} | {_cell(_fmt(v))} |" for k, v in cl.figures.items()]
            lines.append("")
        lines += [f"Criterion: {cl.criterion}", ""]
        if cl.notes:
            lines += [f"Note: {cl.notes}", ""]
        lines += [f"Verdict: **{cl.verdict}**", ""]
    return "\n".join(lines)
