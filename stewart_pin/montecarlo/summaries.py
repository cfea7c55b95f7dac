"""Summaries of the trials table: ``summary.csv``, ``envelope.csv`` and the terminal text."""

from __future__ import annotations

import math
import warnings
from typing import Iterable

import numpy as np
import pandas as pd

from stewart_pin.columns import TIME

from .trial import NO_REFERENCE, RUN_OK, SERIES_COLUMN, VERDICT_CHECK

SUMMARY_METRICS = ("final_force_z_N", "force_overshoot_pct", "settling_time_s", "final_z_m",
                   "ss_impedance_error_N", "ss_impedance_error_Nm", "peak_leg_force_N",
                   "rms_force_diff_to_reference_N",
                   "min_stiffness_z_N_per_m", "time_stiffness_negative_s", "max_real_pole_per_s",
                   "wall_time_s")
"""The metrics summarised per law in ``summary.csv``."""
ENVELOPE = ("Fe_z_p5_N", "Fe_z_p50_N", "Fe_z_p95_N")
"""The percentile columns of ``envelope.csv`` (of ``Fe_z`` over the ok trials)."""


def summary_table(table: pd.DataFrame, laws: Iterable[str]) -> pd.DataFrame:
    """``summary.csv``: per law and metric, the statistics (see the module docstring)."""
    records = []
    for law in laws:
        d = table[(table["law"] == law) & (table["status"] != NO_REFERENCE)]  # judged trials only
        ok = d[d["status"].isin(RUN_OK)]
        verdicts = d["linear_stable"].dropna()
        n = len(d)
        shares = {"trials": n,
                  "share_ok": float((d["status"] == "ok").mean()) if n else math.nan,
                  "share_settled": float(d["settled"].mean()) if n else math.nan,
                  "share_linear_stable": float(verdicts.astype(bool).mean())
                  if len(verdicts) else math.nan}
        for metric in SUMMARY_METRICS:
            source = d if metric == "max_real_pole_per_s" else ok
            v = source[metric].to_numpy(float)
            v = v[np.isfinite(v)]
            if v.size:
                p5, p50, p95 = np.percentile(v, [5, 50, 95])
                stats = {"n": int(v.size), "mean": float(v.mean()),
                         "std": float(v.std(ddof=1)) if v.size > 1 else math.nan,
                         "p5": float(p5), "p50": float(p50), "p95": float(p95)}
            else:
                stats = {"n": 0, **{k: math.nan for k in ("mean", "std", "p5", "p50", "p95")}}
            records.append({"law": law, "metric": metric, **stats, **shares})
    return pd.DataFrame(records, columns=["law", "metric", "n", "mean", "std", "p5", "p50",
                                          "p95", "trials", "share_ok", "share_settled",
                                          "share_linear_stable"])


def envelope_table(table: pd.DataFrame, laws: Iterable[str], step: float,
                   duration: float) -> pd.DataFrame:
    """``envelope.csv``: per law and time (``t_s``), the number ``n`` of ok trials that reached
    it and the p5 / p50 / p95 of their ``Fe_z`` (:data:`ENVELOPE`)."""
    n_t = int(round(duration / step)) + 1
    t = np.round(np.arange(n_t) * step, 9)
    frames = []
    for law in laws:
        d = table[(table["law"] == law) & table["status"].isin(RUN_OK)]
        block = np.full((len(d), n_t), np.nan)
        for row, series in enumerate(d[SERIES_COLUMN]):
            s = np.asarray(series, float)[:n_t]
            block[row, :s.size] = s
        counts = np.isfinite(block).sum(axis=0)
        with warnings.catch_warnings():  # a time no trial reached: NaN, without a warning
            warnings.simplefilter("ignore", RuntimeWarning)
            p5, p50, p95 = (np.nanpercentile(block, [5, 50, 95], axis=0) if len(d)
                            else np.full((3, n_t), np.nan))
        frames.append(pd.DataFrame({"law": law, TIME: t, "n": counts, ENVELOPE[0]: p5,
                                    ENVELOPE[1]: p50, ENVELOPE[2]: p95}))
    return pd.concat(frames, ignore_index=True)


def percent(share: float) -> str:
    """A share as the terminal shows it: a whole percent only when exact (0 or 1), else one
    decimal, and never "100 %" or "0 %" for a share that is not (">99.9%", "<0.1%")."""
    if not np.isfinite(share):
        return ""
    if share in (0.0, 1.0):
        return f"{100 * share:.0f}%"
    text = f"{100 * share:.1f}%"
    return {"100.0%": ">99.9%", "0.0%": "<0.1%"}.get(text, text)


def verdict_check_warning(table: pd.DataFrame) -> str | None:
    """One line when a row's check of the numpy verdict by python-control did not agree
    (column ``verdict_check``: ``disagree`` or ``failed``), with the counts and the first
    rows; None when every checked row agrees (or none was checked)."""
    # imported on use: the check's values come with python-control, which the command
    # does not load otherwise
    from stewart_pin.analysis.linear_fast import AGREE

    checked = table[table[VERDICT_CHECK].notna()]
    bad = checked[checked[VERDICT_CHECK] != AGREE]
    if bad.empty:
        return None
    counts = ", ".join(f"{value} {n}" for value, n in bad[VERDICT_CHECK].value_counts().sort_index().items())
    first = ", ".join(f"trial {t} {law}" for t, law in zip(bad["trial"][:5], bad["law"][:5]))
    more = ", ..." if len(bad) > 5 else ""
    return (f"the numpy verdict was not confirmed by python-control's in {len(bad)} of "
            f"{len(checked)} checked rows ({counts}: {first}{more}); see the column "
            f"{VERDICT_CHECK} of trials.csv")


def status_counts(table: pd.DataFrame, law: str) -> str:
    """How a law's trials ended, counted: ``"18 ok, 2 diverged"`` (statuses by count, then
    name), and of the ``ok`` ones those whose linear loop is unstable or which have not
    settled (``"(1 ok but linear loop unstable; 2 ok but not settled)"``). A physical failure
    (out of reach, diverged, ...) is a result and is counted here like ``ok``; ``error`` (the
    law could not run) is too."""
    d = table[table["law"] == law]
    counts = d["status"].astype(str).value_counts()
    order = sorted(counts.items(), key=lambda kv: (kv[0] != "ok", -kv[1], kv[0]))
    text = ", ".join(f"{n} {status}" for status, n in order)
    ok = d[d["status"].astype(str) == "ok"]
    marks = []
    if "linear_stable" in ok.columns:
        unstable = int(ok["linear_stable"].astype("boolean").eq(False).fillna(False).sum())
        if unstable:
            marks.append(f"{unstable} ok but linear loop unstable")
    if "settled" in ok.columns:
        unsettled = int((ok["settled"].astype("boolean").eq(False).fillna(False)).sum())
        if unsettled:
            marks.append(f"{unsettled} ok but not settled")
    return text + (f" ({'; '.join(marks)})" if marks else "")


def laws_that_could_not_run(table: pd.DataFrame, laws: Iterable[str]) -> list[tuple[str, int, str]]:
    """The laws every one of whose trials ended in ``error`` (a software failure: the law
    could not run, not a physical outcome), as ``(law, trials, first reason)``; a law
    without a trial is not one."""
    found = []
    for law in laws:
        d = table[table["law"] == law]
        if len(d) and (d["status"].astype(str) == "error").all():
            found.append((law, len(d), str(d["reason"].iloc[0])))
    return found


def summary_text(run, laws: Iterable[str]) -> str:
    """A short per-law summary for the terminal (``run``: a
    :class:`~stewart_pin.montecarlo.runner.MonteCarloRun`, or anything with its ``summary``
    and ``table``).

    ``ok`` and ``settled`` are shares of the law's trials, ``stable`` the share of its trials
    that have a linear verdict, their number beside it (``of``; ``-``: no share, no trial
    to take it over); under the table, per law, how its trials ended (:func:`status_counts`).
    """
    s = run.summary.set_index(["law", "metric"])
    table = getattr(run, "table", None)
    lines = [f"{'law':<6} {'trials':>6} {'ok':>6} {'settled':>8} {'stable':>7} {'of':>5}  "
             f"{'final Fe_z [N] p50 (p5..p95)':<32} {'overshoot % p50':>15} "
             f"{'settling s p50':>14}"]
    ended = []
    for law in laws:
        if (law, "final_force_z_N") not in s.index:
            continue
        f = s.loc[(law, "final_force_z_N")]
        o = s.loc[(law, "force_overshoot_pct")]
        st = s.loc[(law, "settling_time_s")]
        verdicts = "" if table is None else str(int(table.loc[table["law"] == law, "linear_stable"].notna().sum()))
        lines.append(f"{law:<6} {int(f.trials):>6} {percent(f.share_ok) or '-':>6} "
                     f"{percent(f.share_settled) or '-':>8} {percent(f.share_linear_stable) or '-':>7} "
                     f"{verdicts:>5}  "
                     f"{f.p50:>9.1f} ({f.p5:.1f}..{f.p95:.1f}){'':<4} {o.p50:>15.1f} "
                     f"{st.p50:>14.3f}")
        if table is not None:
            ended.append(f"{law}: {status_counts(table, law)}")
    lines.append("ok, settled: shares of the trials; stable: share of the trials with a linear "
                 "verdict (of: their number)")
    if ended:
        lines.append("ended: " + "; ".join(ended))
    if table is not None and (table["status"] == NO_REFERENCE).any():
        n = int(table.loc[table["status"] == NO_REFERENCE, "trial"].nunique())
        lines.append(f"{n} trials without a reference (their own exact-model reference did not end ok, or "
                     f"ends out of contact: no task to judge a law on) are left out of the shares")
    return "\n".join(lines)
