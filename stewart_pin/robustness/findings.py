r"""Findings beyond the paper: where each law holds, computed by stated rules.

A *condition* is one closed-loop study file (e.g. ``studies/asymmetric_wrench.toml``: a
desired wrench with every component non-zero; ``studies/rotated_start.toml``: a start
rotated by 0.05 rad); a *law* is a case's law, Eq. 13 named with its reading of Eq. 12
(``eq13_leg``, ``eq13_task``, ``eq13_normalized``, ``eq13_projected``). For each condition
:func:`run_condition` runs every case, its steady state
(:func:`~stewart_pin.analysis.steady_state.steady_state_table`) and, if asked, its sensitivity to
the start (:func:`~stewart_pin.analysis.sensitivity.sensitivity_table`).

Verdicts, per condition and case of its main group (:func:`verdict_rows`):

``holds``
    the linearized loop is stable, the run settled at its equilibrium (both as in
    :mod:`~stewart_pin.analysis.steady_state`), and the final contact wrench is within
    :data:`FORCE_TOLERANCE` of the reference's, ``||Fe(end) - Fe_ref(end)|| <= 0.01
    ||Fe_ref(end)||`` (six components); and, when the sensitivity was run, the result is
    reproducible. Otherwise ``fails``, with the first reason.

Claims (a)-(e) of the paper (:mod:`~stewart_pin.outputs.claims`, their own rules) are judged per
condition and per Eq. 13 reading: each reading's case takes the place of "eq13" among the
condition's main group (:func:`claim_rows`); (f) needs the paper's claim_f group.

Monte Carlo (:func:`montecarlo_rows`): from the output folder of ``stewart-pin
montecarlo``, per law, the share of trials whose linearized loop is stable and whose final
force ``Fe_z`` is within 1 % of the exact-model reference's (``Fe_z`` only: the Monte Carlo
tables store z). A *boundary* (:func:`boundaries`) is, per family of folders (the same
errors at several sizes: anchors, leg-length offsets, noise), the largest size with at least
:data:`BOUNDARY_SHARE` of the trials doing both, every smaller size passing too.

Random tasks (:func:`task_trials`, a folder whose study has ``[montecarlo.vary]`` tables):
every trial has its own task and its own reference, so a trial *holds* for a law when its
linearized loop is stable, its run ended ok and its final wrench is within
:data:`FORCE_TOLERANCE` of its own reference's (``final_to_reference_pct <= 1``, six
components; against a plane its final normal force, ``final_normal_to_reference_pct <= 1``).
Per law, the share of trials that hold and the worst failures
(:func:`task_summary`); the share against the force's size ``|Fd|``, the angle of ``Fd``
from the axis of its cone, the environment's stiffness and the size of each drawn model
error, and where each law fails over the drawn values (:func:`task_figure`). Beside them,
each trial's floor of leg sensing (:mod:`~stewart_pin.montecarlo.trial_floors`): the share of trials
where no law that senses only leg lengths can hold, the share that holds among the others, and
each law's distance to its reference against the floor (``floor.png``).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

import numpy as np
import pandas as pd

from stewart_pin.analysis.sensitivity import sensitivity_table
from stewart_pin.analysis.steady_state import steady_state_table
from stewart_pin.columns import FORCE_Z, WRENCH
from stewart_pin.control.registry import needs_gains
from stewart_pin.errors import StudyError
from stewart_pin.model.loading import StewartModel
from stewart_pin.montecarlo.trial import NO_REFERENCE, against_plane
from stewart_pin.montecarlo.trial_floors import FLOOR, floor_figure, trial_floors
from stewart_pin.outputs.claims import evaluate_claims
from stewart_pin.outputs.stamp import RunStamp, run_stamp
from stewart_pin.studies.run import run_study

if TYPE_CHECKING:
    from stewart_pin.studies.reader import Study
    from stewart_pin.studies.run import StudyRun

FORCE_TOLERANCE = 0.01
"""Final contact wrench allowed from the reference's, relative (1 %)."""
BOUNDARY_SHARE = 0.99
"""Share of Monte Carlo trials that must be stable and within 1 % for a size to pass."""
FORCES = WRENCH


def law_name(case) -> str:
    """The case's law, Eq. 13 with its reading: ``eq13_leg``, ``eq13_normalized``, ..."""
    return f"eq13_{case.gains.error_space}" if needs_gains(case.law) else case.law


@dataclasses.dataclass
class ConditionRun:
    """One condition's study run with its steady-state and sensitivity tables."""

    study: Study
    run: StudyRun
    steady: pd.DataFrame
    sensitivity: pd.DataFrame | None


def run_condition(study, sm: StewartModel, sensitivity: bool = True, progress=None) -> ConditionRun:
    """Run every case of ``study``, then its steady state and (optionally) sensitivity."""
    run = run_study(study, sm, progress=progress)
    steady = steady_state_table(run.results, sm)
    sens = sensitivity_table(run.results, sm) if sensitivity else None
    return ConditionRun(study, run, steady, sens)


def verdict_rows(cond: ConditionRun) -> pd.DataFrame:
    """Per case of the condition (the reference excluded): the verdict and its figures."""
    ref_name = cond.study.reference
    results = {r.case.name: r for r in cond.run.results}
    ref = results.get(ref_name) if ref_name is not None else None
    ref_final = ref.data[FORCES].values[-1] if ref is not None and len(ref.data) else None
    steady = cond.steady.set_index("case")
    sens = cond.sensitivity.set_index("case") if cond.sensitivity is not None else None
    rows = []
    for name, r in results.items():
        if name == ref_name or cond.study.groups.get(name, "main") != "main":
            continue
        st = steady.loc[name]
        final = r.data[FORCES].values[-1] if len(r.data) else np.full(6, np.nan)
        gap = (float(np.linalg.norm(final - ref_final) / np.linalg.norm(ref_final))
               if ref_final is not None else np.nan)
        within = bool(np.isfinite(gap) and gap <= FORCE_TOLERANCE)
        reproducible = bool(sens.loc[name, "reproducible"]) if sens is not None else None
        reasons = [st["reason"]] if not st["settled"] else []
        if not within:
            reasons.append(f"final wrench {100 * gap:.3g} % from the reference's")
        if reproducible is False and sens is not None:
            reasons.append(sens.loc[name, "note"])
        label = law_name(r.case) + (" (exact)" if r.case.params_name == "exact" else "")
        rows.append({"condition": cond.study.name, "case": name, "law": label,
                     "status": r.status, "linear_stable": st["linear_stable"],
                     "max_real_pole_per_s": st["max_real_pole_per_s"], "settled": bool(st["settled"]),
                     "final_Fe_z_N": float(final[2]), "reference_Fe_z_N": float(ref_final[2])
                     if ref_final is not None else np.nan,
                     "final_to_reference_pct": 100 * gap, "reproducible": reproducible,
                     "verdict": "holds" if not reasons else "fails",
                     "reason": "; ".join(str(x) for x in reasons if x)})
    return pd.DataFrame(rows)


def claim_rows(cond: ConditionRun) -> pd.DataFrame:
    """Claims (a)-(e) per Eq. 13 reading of the condition (rules of :mod:`~stewart_pin.outputs.claims`)."""
    metrics = cond.run.metrics
    groups = cond.study.groups
    results = {r.case.name: r for r in cond.run.results}
    main = [c for c in cond.study.cases if groups[c.name] == "main"]
    eq13 = [c for c in main if needs_gains(c.law) and c.params_name != "exact"]
    rows = []
    for case in eq13:
        keep = [n for n in metrics["case"] if not needs_gains(results[n].case.law) or n == case.name]
        sub = metrics[metrics["case"].isin(keep)]
        for claim in evaluate_claims(sub, results, groups, float(case.Fd[2]))[:5]:
            rows.append({"condition": cond.study.name, "law": law_name(case), "claim": claim.label,
                         "verdict": claim.verdict})
    return pd.DataFrame(rows, columns=["condition", "law", "claim", "verdict"])


def error_family(study) -> tuple[str, float]:
    """A Monte Carlo study's family of errors and its size (std of anchors, of the leg-length
    offsets, noise on l)."""
    errors = study.errors
    names = sorted(errors)
    with_masses = " + masses" if any(n.endswith("_mass") for n in names) else ""
    for kind, family in (("base_anchors", "anchors"), ("leg_length_offsets", "leg offsets")):
        if kind in errors:  # a study with both is in the anchors' family
            return family + with_masses, float(errors[kind].std)
    if "noise_l" in errors:
        return "noise", float(errors["noise_l"].value)
    return "+".join(names), float("nan")


def _folder_study(folder):
    """The study of a Monte Carlo output folder, checked against its manifest, and the manifest."""
    import json

    from stewart_pin.montecarlo import load_montecarlo

    manifest = json.loads((Path(folder) / "manifest.json").read_text())
    source = Path(manifest["study_file"])  # absolute; relative in folders made before 0.1
    if not source.is_file():
        raise StudyError(f"{folder}: its study file {source} is not found (a relative path is "
                         "taken from the current folder: run from the folder the study ran in)")
    overrides, point = recorded_settings(manifest)
    study = load_montecarlo(source, overrides=overrides, point=point)
    if study.sha256 != manifest.get("study_sha256"):
        raise StudyError(f"{folder}: its study file {source} changed since the run (sha256 "
                         f"{str(manifest.get('study_sha256'))[:12]}... then, {study.sha256[:12]}... "
                         "now): the reference and the sizes would not be the run's")
    return study, manifest


def recorded_settings(manifest: dict) -> tuple[list[str], int | None]:
    """The ``--set`` settings and the sweep point a Monte Carlo folder's manifest records
    (its ``resolved``: ``overrides``, the point's settings last, and ``sweep_point``)."""
    resolved = manifest.get("resolved") or {}
    overrides = list(resolved.get("overrides") or [])
    point = resolved.get("sweep_point")
    if not isinstance(point, dict):
        return overrides, None
    own = len(point.get("settings") or [])
    return overrides[:len(overrides) - own], point.get("index")


def study_label(study) -> str:
    """A Monte Carlo study's name, with its sweep point's folder for a point of a sweep."""
    point = study.resolved.get("sweep_point")
    return f"{study.name}/{point['folder']}" if point else study.name


def montecarlo_rows(folder, sm: StewartModel) -> pd.DataFrame:
    """Per law of a Monte Carlo output folder: shares stable, within 1 %, both (empty for a
    folder of random tasks: :func:`task_trials`)."""
    from stewart_pin.montecarlo import Store, compute_reference

    study, manifest = _folder_study(folder)
    if study.varies:
        return pd.DataFrame()
    trials = Store(folder).read_chunks()
    trials = trials[trials["trial"] < manifest["trials"]]
    ref_final = float(compute_reference(study, sm)[FORCE_Z].values[-1])
    family, size = error_family(study)
    rows = []
    for law, t in trials.groupby("law", sort=False):
        name = law_name(study.cases[law])
        stable = t["linear_stable"].astype("boolean").fillna(False).to_numpy(bool)
        within = (np.abs(t["final_force_z_N"].to_numpy(float) - ref_final)
                  <= FORCE_TOLERANCE * abs(ref_final)) & t["status"].isin(["ok", "verdict_failed"]).to_numpy()
        rows.append({"study": study_label(study), "family": family, "size_m": size, "law": name,
                     "trials": len(t), "share_stable": stable.mean(), "share_within_1pct": within.mean(),
                     "share_both": (stable & within).mean(), "reference_Fe_z_N": ref_final})
    return pd.DataFrame(rows)


def task_trials(folder) -> pd.DataFrame:
    """The rows of a folder of random tasks with ``holds``, the trial's ``floor_pct``
    (:func:`~stewart_pin.montecarlo.trial_floors.trial_floors`) and the task's features: ``Fd_N``
    (``|Fd|`` of the force), ``angle_deg`` (of the force from its cone's axis, where ``Fd`` is
    drawn in a cone), ``Ke_N_per_m`` (the drawn stiffness's first component) and, per drawn
    model error, ``size_<name>`` (its largest absolute component)."""
    from stewart_pin.montecarlo import Store
    from stewart_pin.montecarlo.error_parameters import ERROR_PARAMETERS

    study, manifest = _folder_study(folder)
    t = Store(folder).read_chunks()
    t = t[t["trial"] < manifest["trials"]].drop(columns=["Fe_z_series"], errors="ignore").copy()
    t["law"] = [law_name(study.cases[law]) for law in t["law"]]
    stable = t["linear_stable"].astype("boolean").fillna(False).to_numpy(bool)
    # against a plane the normal force (with friction the tangential force at rest depends on
    # where the tip stuck: stewart_pin.montecarlo.tasks.CONTACT_TASK_COLUMNS)
    gap = "final_normal_to_reference_pct" if "final_normal_to_reference_pct" in t else "final_to_reference_pct"
    within = t[gap].to_numpy(float) <= 100.0 * FORCE_TOLERANCE
    t["holds"] = stable & within & (t["status"] == "ok").to_numpy()
    t.insert(0, "study", study_label(study))
    if not against_plane(study):  # the floor is the spring-damper's (NaN against a plane)
        t = t.merge(trial_floors(study, sorted(set(t["trial"]))), on="trial", how="left")
    varies = {v.key: v for v in study.varies}
    force_columns = [c for c in t.columns if c.startswith("vary_task_Fd_") and c.endswith("_N")]
    if len(force_columns) == 3:
        force = t[force_columns].to_numpy(float)
        t["Fd_N"] = np.linalg.norm(force, axis=1)
        cone = varies.get("task.Fd")
        if cone is not None and cone.kind == "cone":
            axis = np.asarray(cone.params["axis"], float) / np.linalg.norm(cone.params["axis"])
            cos = np.clip(force @ axis / np.where(t["Fd_N"] > 0, t["Fd_N"], 1.0), -1.0, 1.0)
            t["angle_deg"] = np.degrees(np.arccos(cos))
    if "vary_environment_Ke_x_N_per_m" in t:
        t["Ke_N_per_m"] = t["vary_environment_Ke_x_N_per_m"]
    for name, p in ERROR_PARAMETERS.items():
        columns = [c for c in p.columns if c in t]
        if name in study.errors and columns and p.kind != "noise":
            t[f"size_{name}"] = t[columns].abs().max(axis=1)
    return t


TASK_FEATURES = ("Fd_N", "angle_deg", "Ke_N_per_m")
"""The task features the share of holding trials is shown against (:func:`task_figure`)."""


def task_summary(trials: pd.DataFrame, worst: int = 3) -> pd.DataFrame:
    """Per study and law: trials, the shares stable, ended ok and holding, and the ``worst``
    failures (the trials furthest from their reference's final wrench, or that did not end
    ok, with their drawn force and stiffness). The trials without a reference (status
    ``no_reference``: their exact-model reference did not end ok, or ends out of contact)
    are counted in ``trials_no_reference`` and left out of ``trials`` and every share.

    With the trials' ``floor_pct``, also: ``share_floor_above_1pct``, the share of trials
    whose floor of leg sensing exceeds :data:`FORCE_TOLERANCE` (no law that senses only leg
    lengths can hold there); ``share_holds_floor_below_1pct``, the share that holds among the
    others; ``fails_floor_below_1pct`` and ``holds_floor_above_1pct``, the trials (counts)
    where the law's verdict is not the floor's (both zero: it fails exactly where the floor
    is above 1 %)."""
    rows = []
    for (study, law), g in trials.groupby(["study", "law"], sort=False):
        unjudged = int((g["status"] == NO_REFERENCE).sum())
        g = g[g["status"] != NO_REFERENCE]  # a task beyond the platform: no law is judged on it
        failed = g[~g["holds"]].copy()
        failed["_key"] = failed["final_to_reference_pct"].fillna(np.inf)
        failed = failed.sort_values("_key", ascending=False).head(worst)
        notes = []
        for r in failed.itertuples():
            off = r.final_to_reference_pct
            what = f"{off:.3g} % off" if r.status == "ok" and np.isfinite(off) else str(r.status)
            task = ", ".join(f"{k} {getattr(r, k):.4g}" for k in TASK_FEATURES if k in g)
            notes.append(f"trial {r.trial}: {what}" + (f" ({task})" if task else ""))
        rows.append({"study": study, "law": law, "trials": len(g), "trials_no_reference": unjudged,
                     "share_stable": g["linear_stable"].astype("boolean").fillna(False).mean(),
                     "share_ok": (g["status"] == "ok").mean(), "share_holds": g["holds"].mean(),
                     **_floor_shares(g), "worst_failures": "; ".join(notes)})
    return pd.DataFrame(rows)


def _floor_shares(g: pd.DataFrame) -> dict:
    """The floor's columns of :func:`task_summary` for one study and law (none without floors)."""
    if FLOOR not in g or not g[FLOOR].notna().any():
        return {}
    above = g[FLOOR].to_numpy(float) > 100.0 * FORCE_TOLERANCE  # NaN: not above
    holds = g["holds"].to_numpy(bool)
    return {"share_floor_above_1pct": above.mean(),
            "share_holds_floor_below_1pct": holds[~above].mean() if (~above).any() else np.nan,
            "fails_floor_below_1pct": int((~holds & ~above).sum()),
            "holds_floor_above_1pct": int((holds & above).sum())}


def _binned_share(x: np.ndarray, holds: np.ndarray, edges: np.ndarray):
    idx = np.clip(np.digitize(x, edges) - 1, 0, len(edges) - 2)
    centres = 0.5 * (edges[:-1] + edges[1:])
    share = np.array([holds[idx == k].mean() if np.any(idx == k) else np.nan for k in range(len(edges) - 1)])
    return centres, share


def task_figure(trials: pd.DataFrame, path, columns: int = 4) -> None:
    """``tasks.png``: the share of trials that hold against each task feature and each drawn
    error's size (eight bins, logarithmic for the stiffness and the errors), per law; then,
    per law, the trials over the force's size and angle, those that fail marked."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    from stewart_pin.montecarlo.plots import _save

    features = [c for c in TASK_FEATURES if c in trials] + [c for c in trials.columns if c.startswith("size_")]
    laws = list(dict.fromkeys(trials["law"]))
    scatter = laws if "Fd_N" in trials and "angle_deg" in trials else []
    rows_f, rows_s = -(-len(features) // columns), -(-len(scatter) // columns)
    fig = Figure(figsize=(3.8 * columns, 3.2 * (rows_f + rows_s) + 0.4))
    axes = fig.subplots(max(rows_f + rows_s, 1), columns, squeeze=False).ravel()
    for ax in axes:
        ax.set_visible(False)
    for ax, feature in zip(axes, features):
        x = trials[feature].to_numpy(float)
        log = feature == "Ke_N_per_m" or feature.startswith("size_")
        finite = x[np.isfinite(x) & ((x > 0) if log else True)]
        if finite.size == 0 or finite.min() == finite.max():
            continue
        ax.set_visible(True)
        edges = (np.geomspace(finite.min(), finite.max(), 9) if log else np.linspace(finite.min(), finite.max(), 9))
        for law in laws:
            g = trials[trials["law"] == law]
            centres, share = _binned_share(g[feature].to_numpy(float), g["holds"].to_numpy(bool), edges)
            ax.plot(centres, 100.0 * share, "o-", ms=3, label=law)
        if log:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set(xlabel=feature, ylabel="trials that hold [%]", ylim=(-5, 105))
        ax.legend(fontsize=6)
    for ax, law in zip(axes[rows_f * columns:], scatter):
        ax.set_visible(True)
        g = trials[trials["law"] == law]
        ok = g["holds"].to_numpy(bool)
        ax.scatter(g["Fd_N"][ok], g["angle_deg"][ok], s=6, c="tab:green", label="holds")
        ax.scatter(g["Fd_N"][~ok], g["angle_deg"][~ok], s=14, c="tab:red", marker="x", label="fails")
        ax.set(title=f"{law}: {100.0 * ok.mean():.1f} % of {len(g)} hold", xlabel="|Fd| [N]",
               ylabel="angle of Fd from its axis [deg]")
        ax.legend(fontsize=6)
    _save(fig, path)


def boundaries(mc: pd.DataFrame) -> pd.DataFrame:
    """Per family and law: the largest size whose share_both >= 0.99, every smaller one too."""
    rows = []
    for (family, law), g in mc.groupby(["family", "law"], sort=False):
        g = g.sort_values("size_m")
        passed = g["share_both"].to_numpy() >= BOUNDARY_SHARE
        first_fail = int(np.argmin(passed)) if not passed.all() else len(passed)
        largest = float(g["size_m"].iloc[first_fail - 1]) if first_fail > 0 else np.nan
        rows.append({"family": family, "law": law, "largest_passing_size_m": largest,
                     "sizes_tested_m": ", ".join(f"{s:g}" for s in g["size_m"]),
                     "share_both": ", ".join(f"{v:.3f}" for v in g["share_both"]),
                     "trials": ", ".join(str(int(n)) for n in g["trials"])})
    return pd.DataFrame(rows)


def _md_table(df: pd.DataFrame) -> list[str]:
    def cell(v):
        if isinstance(v, float):
            return "" if np.isnan(v) else f"{v:.4g}"
        return str(v).replace("|", "\\|")
    lines = ["| " + " | ".join(df.columns) + " |", "|" + "---|" * len(df.columns)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return lines + [""]


def findings_markdown(verdicts: pd.DataFrame, claims: pd.DataFrame, mc: pd.DataFrame,
                      bounds: pd.DataFrame, figures: Iterable[str] = (),
                      stamp: RunStamp | None = None, tasks: pd.DataFrame | None = None) -> str:
    """The findings page: the verdict table (conditions x laws), claims, Monte Carlo,
    boundaries; under its title the ``stamp`` of the run (:mod:`~stewart_pin.outputs.stamp`)."""
    lines = ["# Findings: where each law holds", ""]
    if stamp is not None:
        lines += [stamp.markdown(), ""]
    lines += [
             "Every verdict below is computed by the rule stated with it (stewart_pin/robustness/findings.py), "
             "from the runs of this folder.", "",
             "## Laws x conditions", "",
             "`holds`: linear loop stable, settled within 1 % of its equilibrium, final wrench within "
             "1 % of the reference's, reproducible under a 1e-12 m change of the start.", ""]
    if len(verdicts):
        grid = verdicts.pivot_table(index="law", columns="condition", values="verdict",
                                    aggfunc="first", sort=False)
        lines += _md_table(grid.reset_index())
        lines += ["### Figures per case", ""]
        lines += _md_table(verdicts[["condition", "law", "status", "linear_stable", "max_real_pole_per_s",
                                     "settled", "final_Fe_z_N", "reference_Fe_z_N",
                                     "final_to_reference_pct", "reproducible", "verdict", "reason"]])
    if len(claims):
        lines += ["## The paper's claims (a)-(e) x conditions x Eq. 13 readings", "",
                  "Rules: stewart_pin/outputs/claims.py (each reading's case in the place of Eq. 13).", ""]
        grid = claims.pivot_table(index=["condition", "law"], columns="claim", values="verdict",
                                  aggfunc="first", sort=False)
        lines += _md_table(grid.reset_index())
    if len(mc):
        lines += ["## Monte Carlo", "", "Shares of trials: linear loop stable; final Fe_z within "
                  "1 % of the exact-model reference's; both.", ""]
        lines += _md_table(mc)
    if tasks is not None and len(tasks):
        lines += ["## Random tasks", "", "Share of trials that hold: linear loop stable, run ended ok, final "
                  "wrench within 1 % of the trial's own exact-model reference's (six components).", ""]
        if "share_floor_above_1pct" in tasks:
            lines += ["Floor of leg sensing (stewart_pin/analysis/sensing_floor.py): where an ideal law that reads "
                      "only leg lengths, realizing Eq. 4 exactly in the pose its kinematic model "
                      "believes, settles; `share_floor_above_1pct`: trials whose floor is more than 1 % "
                      "from the reference (no leg-sensing law can hold there); "
                      "`share_holds_floor_below_1pct`: the share that holds among the others; "
                      "`fails_floor_below_1pct`, `holds_floor_above_1pct`: trials where the law's "
                      "verdict differs from the floor's.", ""]
        lines += _md_table(tasks)
    if len(bounds):
        lines += ["## Boundaries", "", f"Largest error size with >= {100 * BOUNDARY_SHARE:g} % of "
                  "the trials stable and within 1 % (every smaller size passing too; sizes: "
                  "anchor std in m, leg offsets: leg-length offset std in m, noise: leg-length "
                  "noise std in m with its rate and force noise); empty: none passes.", ""]
        lines += _md_table(bounds)
    lines += ["![" + f + "]" + f"({f})" for f in figures]  # (split: not a link in this source)
    return "\n".join(lines) + "\n"


def boundary_figure(mc: pd.DataFrame, path) -> None:
    """Share of trials stable and within 1 % against the error size, per family and law."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    families = list(dict.fromkeys(mc["family"]))
    fig, axes = plt.subplots(1, len(families), figsize=(5 * len(families), 4), squeeze=False)
    for ax, family in zip(axes[0], families):
        for law, g in mc[mc["family"] == family].groupby("law", sort=False):
            g = g.sort_values("size_m")
            ax.semilogx(g["size_m"], g["share_both"], "o-", label=law)
        ax.axhline(BOUNDARY_SHARE, color="gray", ls=":")
        ax.set(title=family, xlabel="error size (std) [m]", ylabel="share stable and within 1 %",
               ylim=(-0.05, 1.05))
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_findings(studies, folders, out: Path, sm: StewartModel, sensitivity: bool = True,
                   progress=None) -> pd.DataFrame:
    """Run the conditions, read the Monte Carlo folders, write the findings into ``out``.

    Writes ``verdicts.csv``, ``claims.csv``, ``metrics.csv`` (every case's metrics,
    :mod:`~stewart_pin.analysis.metrics`), ``steady_state.csv``, ``sensitivity.csv``
    (if run), ``montecarlo.csv``, ``boundaries.csv``, ``boundaries.png`` (if there are
    Monte Carlo folders), ``tasks.csv`` (:func:`task_summary`), ``task_trials.csv`` and
    ``tasks.png`` and ``floor.png`` (if there are folders of random tasks) and ``findings.md``, stamped with the
    code, date, machine and load of the run (:func:`~stewart_pin.outputs.stamp.run_stamp`). Returns the verdict table.
    """
    out = Path(out)
    verdicts, claims, steady, sens, metrics = [], [], [], [], []
    for study in studies:
        cond = run_condition(study, sm, sensitivity, progress)
        metrics.append(cond.run.metrics.assign(condition=study.name))
        verdicts.append(verdict_rows(cond))
        claims.append(claim_rows(cond))
        steady.append(cond.steady.assign(condition=study.name))
        if cond.sensitivity is not None:
            sens.append(cond.sensitivity.assign(condition=study.name))
    cat = lambda frames: pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()  # noqa: E731
    verdicts, claims = cat(verdicts), cat(claims)
    mc = cat([montecarlo_rows(f, sm) for f in folders])
    tasks = cat([task_trials(f) for f in folders if _folder_study(f)[0].varies])
    bounds = boundaries(mc) if len(mc) else pd.DataFrame()
    figures = []
    if len(mc):
        boundary_figure(mc, out / "boundaries.png")
        figures.append("boundaries.png")
    summary = task_summary(tasks) if len(tasks) else pd.DataFrame()
    if len(tasks):
        task_figure(tasks, out / "tasks.png")
        figures.append("tasks.png")
        if FLOOR in tasks and tasks[FLOOR].notna().any():
            floor_figure(tasks, out / "floor.png", 100.0 * FORCE_TOLERANCE)
            figures.append("floor.png")
        tasks.to_csv(out / "task_trials.csv", index=False)
    for name, df in (("verdicts", verdicts), ("claims", claims), ("metrics", cat(metrics)),
                     ("steady_state", cat(steady)),
                     ("sensitivity", cat(sens)), ("montecarlo", mc), ("boundaries", bounds),
                     ("tasks", summary)):
        if len(df):
            df.to_csv(out / f"{name}.csv", index=False)
    text = findings_markdown(verdicts, claims, mc, bounds, figures, run_stamp(), summary)
    (out / "findings.md").write_text(text)
    return verdicts
