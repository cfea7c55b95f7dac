r"""The outputs of ``stewart-pin stability``: stability tables, a stability map and a report.

:func:`write_stability_report` linearizes the closed loop of every case of a study
(:func:`stewart_pin.analysis.stability.stability_tables`) and writes into the output folder, every
file atomically (:mod:`stewart_pin.outputs.export`):

``stability.csv``
    one row per case: ``case, law, params, group, model`` (``"discrete"`` when the
    control is sampled: the loop as simulated; ``"continuous"`` otherwise),
    ``max_real_pole_per_s`` (1/s), ``min_damping_ratio``, ``stable``, the same three for the
    continuous-time loop (``*_continuous``) and ``reason`` (why a case has no verdict).
``poles.csv``
    every pole of every case: ``case, model, real_per_s, imag_rad_per_s, wn_rad_per_s``,
    ``zeta``; a sampled case has both its continuous and its discrete poles.
``report.md``
    what was analysed and how, the stability table, the slowest modes of each case and,
    with a sweep, the map's numbers and the points where linearization and simulation
    disagree.

With a ``[stability]`` section in the study file it also sweeps one Eq. 13 case over the
controller's mass estimates and the gains of Eq. 12
(:func:`stewart_pin.analysis.stability_map.stability_map`), simulates some of the grid points with
the nonlinear plant to check the linear verdict
(:func:`stewart_pin.analysis.stability_map.map_agreement`) and writes ``stability_map.csv`` (one row
per grid point), ``map_agreement.csv`` (one row per simulated point: the grid row and
``simulation_settled``, ``simulation_reason``, ``agree``) and ``stability_map.png``
(:func:`~stewart_pin.outputs.stability_figure.stability_map_figure`).

Rule. A loop is stable when every pole has a real part below zero (below
``-stewart_pin.analysis.stability.STABLE_MARGIN``); the poles of a sampled loop (``z``) are mapped
to continuous time, ``s = log(z) / T`` with ``T`` the control period, so that every number
is in 1/s.

The ``[stability]`` section's keys are in :mod:`stewart_pin.studies.stability_settings`.

The work is in two steps: :func:`~stewart_pin.studies.stability_run.analyse_stability`
computes a :class:`~stewart_pin.studies.stability_run.StabilityResult` (the tables, the map,
the agreement with simulation; nothing written), and :func:`write_stability_report` writes it: the tables, ``report.md``
(:func:`report_markdown`) and the figure
(:func:`~stewart_pin.outputs.stability_figure.stability_map_figure`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import cast

import numpy as np
import pandas as pd

from stewart_pin.outputs.export import write_csv, write_text
from stewart_pin.outputs.stability_figure import anchor_map_figure, stability_map_figure
from stewart_pin.studies.stability_run import (
    SLOWEST_MODES,
    StabilityResult,
    analyse_cases,
    analyse_map,
    analyse_stability,
    slowest_modes,
)
from stewart_pin.studies.stability_settings import StabilitySettings, parse_stability_settings

__all__ = ["SLOWEST_MODES", "StabilityResult", "StabilitySettings", "analyse_cases", "analyse_map",
           "analyse_stability", "markdown_table",
           "parse_stability_settings", "report_markdown", "slowest_modes",
           "stability_map_figure", "summary_text", "write_stability_report"]

STABILITY_COLUMNS = ["case", "law", "params", "max_real_pole_per_s", "min_damping_ratio", "stable"]
"""The columns of ``stability.csv`` the terminal summary shows (it has more), ``stable`` as
``linear`` (:func:`console_cases`)."""
NOT_SIMULATED = ("settled: not simulated here (the per-case verdicts are linear; "
                 "`stewart-pin simulate` runs the cases)")


# --- tables ---------------------------------------------------------------------------

def _fmt(value, digits: int = 4) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "**no**"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if math.isnan(value):
            return "-"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.{digits}g}"
    text = str(value)
    return text.replace("|", "\\|").replace("\n", " ") if text else "-"


def markdown_table(df, columns=None, headers=None) -> str:
    """A DataFrame as a GitHub Markdown table (numbers to 4 significant digits)."""
    columns = list(df.columns) if columns is None else list(columns)
    headers = columns if headers is None else list(headers)
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    for _, row in df.iterrows():
        lines.append("| " + " | ".join(_fmt(row[c]) for c in columns) + " |")
    return "\n".join(lines)


# --- the report -----------------------------------------------------------------------

EXPLANATION = (
    "Why the two can disagree. The linear verdict is about the loop's equilibrium in contact: "
    "it says whether a small enough disturbance of that equilibrium dies out. The simulation "
    "starts elsewhere: at rest at the start pose, with the full desired force asked at once (a "
    "step in Fd), far from the equilibrium the linearization describes. On the way the "
    "nonlinear terms matter -- the varying stiffness of Eq. 12 multiplies the impedance error "
    "with the deflection, the leg forces are large at the start, a leg can reach the end of "
    "its stroke -- so a locally stable loop can be thrown out of its region of attraction "
    "(the run stops or wanders), while a locally unstable one can look quiet within a short "
    "run when its unstable mode is slow or barely excited. And a stable loop whose slowest "
    "pole has a time constant (1/|Re s|) that is not short against the simulated time is "
    "still moving at the end of the run and is counted as not settled (the run settles when "
    "the tip moves less than 0.1 mm over its last 10 %).")


# --- report.md and the terminal summary -----------------------------------------------

def _analysed_lines(result: StabilityResult) -> list[str]:
    from stewart_pin.analysis.stability import STABLE_MARGIN
    from stewart_pin.control.varying_stiffness import FEEDBACK_THRESHOLD

    return [
        "## What was analysed", "",
        "Each case's closed loop -- the plant with the actual parameters, the environment, and "
        "the controller computed with the case's parameter set, with every state the "
        "controller adds (for Eq. 13 the integral of the impedance error and the derivative "
        "filter of the leg rates) -- is linearized about its own equilibrium in contact "
        "(python-control: `find_operating_point`, `interconnect`). When the control is "
        "sampled, the plant is discretized with a zero-order hold and the controller is the "
        "law as the simulator runs it; that discrete loop (`model = discrete`) is the one "
        "judged, and its poles z are mapped to continuous time, s = log(z) / T (T the "
        "control period), so that every number is in 1/s. The continuous-time loop is given "
        "beside it (`*_continuous`).", "",
        "**Reduced loop.** For Eq. 13, an integral of the impedance error that does not feed "
        "back at the equilibrium -- on an axis without deflection, where the varying "
        "stiffness multiplies a zero deflection, so that its feedback is below "
        f"{FEEDBACK_THRESHOLD:g} of the largest -- moves nothing in the linear loop: it is "
        "held at its equilibrium value and left out of the linearized loop (it would be a "
        "pole at s = 0, z = 1, that no other state sees). The loop judged, continuous and "
        "sampled, therefore has fewer states than the controller runs in simulation; the "
        "poles listed are those of that reduced loop.", "",
        f"Rule: a loop is **stable** when every pole has a real part below zero "
        f"(below -{STABLE_MARGIN:g} 1/s). `max_real_pole_per_s` is the largest real part (1/s), "
        "`min_damping_ratio` the smallest damping ratio of the poles (-1 for a real "
        "unstable pole).", ""] + ([result.signals, ""] if result.signals else [])


def _cases_lines(result: StabilityResult) -> list[str]:
    table = result.table
    lines = ["## Stability of each case", "",
             markdown_table(table, ["case", "law", "params", "group", "model", "max_real_pole_per_s",
                                    "min_damping_ratio", "stable", "max_real_pole_continuous_per_s",
                                    "stable_continuous"],
                            ["case", "law", "params", "group", "model", "max Re s [1/s]",
                             "min damping", "stable", "max Re s, continuous [1/s]",
                             "stable, continuous"]), ""]
    failed = table[table["reason"].astype(str) != ""] if "reason" in table else table.iloc[:0]
    lines += [f"- {row['case']}: no verdict: {row['reason']}" for _, row in failed.iterrows()]
    if len(failed):
        lines.append("")
    lines += _equilibrium_lines(result)
    lines += ["## Slowest modes", "",
              f"The {SLOWEST_MODES} slowest distinct modes of each case's loop as judged (largest "
              "real part first); a complex mode is a conjugate pair s = a +/- bj, `count` the "
              "number of poles (or pairs) that share it. Every pole is in `poles.csv`.", ""]
    if len(result.modes):
        lines += [markdown_table(result.modes, ["case", "model", "s", "wn_rad_per_s", "zeta", "count"],
                                 ["case", "model", "pole s [1/s]", "natural frequency wn [rad/s]",
                                  "damping ratio", "count"]), ""]
    return lines


def _map_counts(result: StabilityResult) -> tuple[int, int, int, int]:
    grid, agreement = result.grid, result.agreement
    if grid is None or agreement is None:
        raise TypeError("no stability map in this result (no [stability] section)")
    return (int(grid["stable"].astype(bool).sum()),
            int((grid["reason"].fillna("").astype(str) != "").sum()),
            len(agreement), int(agreement["agree"].astype(bool).sum()))


def _out_of_reach(grid: pd.DataFrame) -> int:
    """The map's points whose equilibrium is out of reach (no verdict)."""
    from stewart_pin.analysis.stability import NO_EQUILIBRIUM_IN_REACH

    return int(grid["reason"].fillna("").astype(str).str.startswith(NO_EQUILIBRIUM_IN_REACH).sum())


def _shape(s: StabilitySettings) -> tuple[str, str]:
    """The grid's shape ``"10 x 10 x 10 x 10"`` and its axes; the anchor grid is named only
    when the map sweeps anchor errors."""
    shape = [*((len(s.anchor_error_std),) if s.anchor_swept else ()), *s.grid_shape]
    axes = ("anchor-error std x " if s.anchor_swept else "") + "platform ratio x leg ratio x Gp|Fd| x GI|Fd|"
    return " x ".join(str(n) for n in shape), axes


def _anchor_lines(s: StabilitySettings) -> list[str]:
    if not s.anchor_swept:
        return []
    return [f"  - anchor-error std [m]: {', '.join(f'{v:.4g}' for v in s.anchor_error_std)} "
            f"(the controller's base and platform anchors moved by the value times one fixed "
            f"draw of N(0, 1) per coordinate, seed {s.anchor_seed}: the same directions at every "
            "size)"]


def _no_verdict_text(n_none: int, n_reach: int) -> str:
    """The points without a verdict, counted unstable: those out of reach named apart."""
    if not n_none:
        return ""
    if not n_reach:
        return f"; {n_none} points without an equilibrium (counted unstable)"
    return (f"; {n_none} points without an equilibrium (counted unstable), {n_reach} of them with "
            "no equilibrium within reach (a leg out of its stroke or a universal joint out of its limits)")


def _map_lines(result: StabilityResult) -> list[str]:
    s = result.settings
    n_stable, n_none, n_sim, n_agree = _map_counts(result)
    est, gains = result.estimate, result.gains
    if s is None or est is None or gains is None:
        raise TypeError("no stability map in this result (no [stability] section)")
    shape, axes = _shape(s)
    lines = ["## Stability map", "",
             f"Case **{s.case}** (Eq. 13) swept over the controller's mass estimates "
             "and the gains of Eq. 12: each grid point is the case with the platform mass "
             "estimate = platform ratio x actual, both leg masses (upper and lower) = leg "
             "ratio x actual (one ratio for both; the Table 1 legs, 1.5 of 2 kg and 5 of "
             "6 kg, are at their total-mass ratio (1.5 + 5) / (2 + 6) = 0.8125), and "
             "Gp = gp_times_fd / |Fd|, GI = gi_times_fd / |Fd| on every axis.", "",
             f"- grid: {shape} = {s.grid_size} points ({axes})",
             *_anchor_lines(s),
             f"  - platform mass ratio: {', '.join(f'{v:.4g}' for v in s.platform_mass_ratio)}",
             f"  - leg mass ratio: {', '.join(f'{v:.4g}' for v in s.leg_mass_ratio)}",
             f"  - Gp |Fd| [-]: {', '.join(f'{v:.4g}' for v in s.gp_times_fd)}",
             f"  - GI |Fd| [1/s]: {', '.join(f'{v:.4g}' for v in s.gi_times_fd)}",
             f"- the case itself: platform ratio {est[0]:.4g}, leg ratio {est[1]:.4g}, "
             f"Gp |Fd| = {gains[0]:.4g}, GI |Fd| = {gains[1]:.4g} 1/s",
             f"- stable points: {n_stable} of {s.grid_size} "
             f"({100.0 * n_stable / s.grid_size:.1f} %)"
             + _no_verdict_text(n_none, _out_of_reach(cast(pd.DataFrame, result.grid))),
             "- figure: `stability_map.png` (left: the mass estimates at the case's gains; "
             "right: the gains at the case's estimate"
             + (", at the smallest anchor error; `stability_map_anchor.png`: anchor-error std "
                "against Gp |Fd|" if s.anchor_swept else "") + "); every point: `stability_map.csv`",
             "", "### Linearization against simulation", "",
             f"{n_sim} grid points (drawn at random, seed {s.seed}) were simulated "
             f"with the nonlinear plant for {s.sim_duration:g} s from the study's start "
             "and judged *settled* when the run ended normally and the tip moved less than "
             "0.1 mm over its last 10 %. **" + f"{n_agree} of {n_sim} points agree**"
             + (f" ({100.0 * n_agree / n_sim:.0f} %)" if n_sim else "")
             + " with the linear verdict (stable = settled). Every simulated point: "
             "`map_agreement.csv`.", ""]
    if s.simulate > s.grid_size:
        lines += [f"(`simulate = {s.simulate}` is more than the grid has: every point "
                  "was simulated.)", ""]
    return lines + _disagreement_lines(cast(pd.DataFrame, result.agreement)) + [EXPLANATION, ""]


def _disagreement_lines(agreement: pd.DataFrame) -> list[str]:
    bad = agreement[~agreement["agree"].astype(bool)]
    if not len(bad):
        return ["No simulated point disagrees with its linear verdict.", ""]
    pole = bad["max_real_pole_per_s"].to_numpy(float)
    bad = bad.assign(
        linear=np.where(bad["stable"].astype(bool), "stable", "unstable"),
        simulation=np.where(bad["simulation_settled"].astype(bool), "settled", "not settled"),
        time_constant_s=np.where(pole < 0, -1.0 / np.minimum(pole, -1e-300), np.nan))
    return ["Points where they disagree:", "",
            markdown_table(bad, ["anchor_error_std", "platform_mass_ratio", "leg_mass_ratio", "gp_times_fd",
                                 "gi_times_fd", "max_real_pole_per_s", "time_constant_s", "linear",
                                 "simulation", "simulation_reason"],
                           ["anchor std [m]", "platform ratio", "leg ratio", "Gp \\|Fd\\|", "GI \\|Fd\\| [1/s]",
                            "max Re s [1/s]", "slowest time constant [s]", "linear",
                            "simulation", "why (simulation)"]), ""]


def _equilibrium_lines(result: StabilityResult) -> list[str]:
    """Each case's equilibrium: the pose its loop is linearized about and the environment's
    wrench on the tip there (or why there is none)."""
    if not result.equilibria:
        return []
    rows = []
    for e in result.equilibria:
        if e["x"] is None:
            rows.append({"case": e["case"], "x": "none", "Fe": "none"})
        else:
            rows.append({"case": e["case"], "x": "[" + ", ".join(f"{v:.6g}" for v in e["x"]) + "]",
                         "Fe": "[" + ", ".join(f"{v:.6g}" for v in e["Fe"]) + "]"})
    return ["## Equilibrium of each case", "",
            "The pose `x*` each loop is linearized about (within every leg's stroke and every "
            "universal joint's limits, else no verdict) and the environment's wrench `Fe*` on "
            "the tip there.", "",
            markdown_table(pd.DataFrame(rows), ["case", "x", "Fe"],
                           ["case", "x* [m, rad]", "Fe* [N, N m]"]), ""]


def report_markdown(result: StabilityResult) -> str:
    """The text of ``report.md``."""
    groups = "; ".join(f"{g} ({', '.join(names)})" for g, names in result.groups.items())
    lines = [f"# Stability of the linearized closed loop: study {result.study_name}", "",
             f"- study file: `{result.source}`",
             *([f"- sweep point {result.sweep_point['index']} (`{result.sweep_point['folder']}`)"]
               if result.sweep_point else []),
             *([f"- settings over the file's: {', '.join(f'`{o}`' for o in result.overrides)}"]
               if result.overrides else []),
             f"- model (the plant, actual parameters): `{result.model_path}`",
             f"- cases: {len(result.table)}, by group: {groups}", ""]
    if result.plugins:  # laws of one's own: what ran, and how their linear form was taken
        lines += ["## Laws of one's own", "", *result.plugins, ""]
    lines += _analysed_lines(result) + _cases_lines(result)
    if result.settings is not None:
        lines += _map_lines(result)
    else:
        lines += ["No `[stability]` section in the study file: no stability map (see "
                  "`stewart_pin/studies/stability_settings.py` for its keys).", ""]
    return "\n".join(lines)


def console_cases(table: pd.DataFrame) -> pd.DataFrame:
    """The per-case table the command prints: :data:`STABILITY_COLUMNS` with ``stable`` as
    ``linear`` (``stable``, ``unstable``, or empty where the case has no verdict: no
    equilibrium or no linear model) beside ``status`` (``ok``, or why there is no verdict)."""
    shown = table[STABILITY_COLUMNS].copy()
    reasons = table["reason"].fillna("").astype(str) if "reason" in table.columns else pd.Series("", index=table.index)
    shown["linear"] = ["" if reason else ("stable" if bool(stable) else "unstable")
                       for stable, reason in zip(table["stable"], reasons)]
    shown["status"] = [reason or "ok" for reason in reasons]
    return shown.drop(columns="stable")


def summary_text(result: StabilityResult) -> str:
    """The short summary the command prints."""
    table = result.table
    lines = [console_cases(table).to_string(index=False, float_format=lambda v: f"{v:.4g}"),
             NOT_SIMULATED]
    if result.settings is not None:
        s = result.settings
        n_stable, _, n_sim, n_agree = _map_counts(result)
        shape, _ = _shape(s)
        lines += ["", f"stability map of case {s.case}: {shape} = {s.grid_size} points, "
                      f"{100.0 * n_stable / s.grid_size:.1f} % stable; simulation: {n_agree} "
                      f"of {n_sim} points agree with the linear verdict"]
    return "\n".join(lines)


# --- writing --------------------------------------------------------------------------

def write_stability_report(study, out, sm, progress=None) -> str:
    """Linearize every case of ``study`` (and sweep its ``[stability]`` section, if any)
    and write the tables, the map and ``report.md`` into ``out``; return a short summary
    for the terminal.

    ``sm`` is the actual model (the plant). ``progress``: None, a callable ``progress(n)``
    called after every ``n`` grid or simulated points, or an object with ``update(n)`` and,
    optionally, ``stage(name, total)`` (called before each stage: ``"cases"``, ``"map"``
    with the grid size, ``"simulate"`` with the number of simulated points).
    """
    out = Path(out)
    result = analyse_cases(study, sm, progress)
    write_csv(out / "stability.csv", result.table)  # kept if the map is interrupted
    write_csv(out / "poles.csv", result.poles)
    settings = parse_stability_settings(study.extensions.get("stability"), study,
                                        result.source)
    if settings is not None:
        analyse_map(result, study, sm, settings, progress)
        write_csv(out / "stability_map.csv", result.grid)
        write_csv(out / "map_agreement.csv", result.agreement)
        # analyse_map set result.settings (to settings), result.gains and result.estimate
        stability_map_figure(result.grid, out / "stability_map.png",
                             case_name=settings.case, gains=cast(tuple[float, float], result.gains),
                             estimate=cast(tuple[float, float], result.estimate),
                             estimate_label=result.estimate_label, period=result.period)
        grid = cast(pd.DataFrame, result.grid)
        if settings.anchor_swept and (grid["anchor_error_std"] > 0.0).any():
            anchor_map_figure(grid, out / "stability_map_anchor.png", case_name=settings.case,
                              gains=cast(tuple[float, float], result.gains),
                              estimate=cast(tuple[float, float], result.estimate), period=result.period)
    write_text(out / "report.md", report_markdown(result))
    return summary_text(result)
