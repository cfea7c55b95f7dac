"""The outputs of a closed-loop study: tables, the figures of Section 4, and the claims.

:func:`write_study_report` is the last step of the data flow (results -> metrics ->
tables and plots). Into the output folder it writes ``timeseries.csv``, ``metrics.csv``,
``fig3_motion.png`` (tip z of every main case), ``fig4_force.png`` (Fe_z of every main case,
Fd, the steady force of Eq. 4 and the impedance-model response), ``fig5_leg_force.png``
(the six legs under Eq. 13), ``fig6_stiffness.png`` (the varying stiffness of Eq. 13),
``fig_claim_f.png`` (when the study has the claim (f) cases), ``contact.csv`` and
``fig_contact.png`` (when a case is against a plane: the contact figures of
:func:`~stewart_pin.analysis.metrics.contact_metrics`), ``claims.md`` and
``study.json``, every file atomically. Figures 5 and 6 need an Eq. 13 case in the main group; without one
they are not drawn (the summary says so).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from stewart_pin import columns as col
from stewart_pin.analysis.metrics import contact_table, exact_response_gap, impedance_model_prediction
from stewart_pin.control.registry import needs_gains
from stewart_pin.outputs import claims as claims_mod
from stewart_pin.outputs.export import write_csv, write_json, write_text
from stewart_pin.simulation.case import CaseResult
from stewart_pin.simulation.environment import Plane
from stewart_pin.studies.plugins import plugin_lines
from stewart_pin.studies.run import StudyRun, relative_path

SUMMARY_COLUMNS = ["case", "law", "params", "status", "settled", "linear", "warning",
                   "final_force_z_N", "force_overshoot_pct",
                   "settling_time_s", "ss_impedance_error_N", "rms_force_diff_to_reference_N"]
"""The columns of the console summary: ``status`` (how the run ended), ``settled``,
``linear`` (the linear verdict of the loop at its equilibrium: ``stable``, ``unstable``, or
empty where there is none) side by side, and ``warning`` (:func:`case_warning`)."""
NOT_SETTLED = "ok but not settled"
LINEAR_UNSTABLE = "ok but linear loop unstable"
INTERRUPTED_NOTE = ("**This run was interrupted**: only the cases listed in metrics.csv "
                    "finished; the claims below are judged on those alone.")


def linearly_unstable(metrics) -> list[str]:
    """The cases of a metrics table whose linearized loop is unstable (``linear_stable``
    false; a case without a linear verdict is not one)."""
    if "linear_stable" not in metrics.columns:
        return []
    unstable = metrics["linear_stable"].astype("boolean").eq(False).fillna(False).to_numpy(bool)
    return [str(c) for c in metrics["case"][unstable]]


def case_warning(row) -> str:
    """What the console says beside a case that ended ``ok`` but is not a success:
    :data:`LINEAR_UNSTABLE` (its linear loop has a pole in the right half-plane, whatever
    its short run shows), else :data:`NOT_SETTLED` (its run ended before it settled); empty
    otherwise (a case that did not end ok says so in its ``status``)."""
    if row.get("status") != "ok":
        return ""
    stable = row.get("linear_stable")
    if stable is not None and not _missing(stable) and not bool(stable):
        return LINEAR_UNSTABLE
    settled = row.get("settled")
    if settled is not None and not _missing(settled) and not bool(settled):
        return NOT_SETTLED
    return ""


def _missing(value) -> bool:
    import pandas as pd

    return bool(pd.isna(value))


def console_table(metrics):
    """The console summary of a metrics table: :data:`SUMMARY_COLUMNS`, ``settled`` as
    ``yes``/``no``, ``linear`` from ``linear_stable`` (empty: no linear verdict)."""
    table = metrics.copy()
    table["warning"] = [case_warning(row) for row in table.to_dict("records")]
    if "settled" in table.columns:
        table["settled"] = ["" if _missing(v) else ("yes" if bool(v) else "no") for v in table["settled"]]
    if "linear_stable" in table.columns:
        table["linear"] = ["" if _missing(v) else ("stable" if bool(v) else "unstable")
                           for v in table["linear_stable"]]
    return table[[c for c in SUMMARY_COLUMNS if c in table.columns]]


def _main_cases(study, results):
    main = [r for r in results if study.groups.get(r.case.name, "main") == "main"]
    return main or list(results)


def _sha256(path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except (OSError, TypeError):
        return None


def provenance(run: StudyRun) -> dict:
    """``study.json``: every setting, the model really used, versions, how the run ended."""
    study, sm = run.study, run.model
    return {"study": study.resolved, "source": relative_path(study.path),
            "model": {"urdf": relative_path(sm.urdf_path), "urdf_sha256": _sha256(sm.urdf_path),
                      "sidecar": relative_path(sm.sidecar_path),
                      "sidecar_sha256": _sha256(sm.sidecar_path)},
            "versions": run.versions, "interrupted": run.interrupted,
            "cases_finished": [r.case.name for r in run.results],
            "cases_planned": [c.name for c in study.cases],
            "wall_time_s": round(run.wall_time_s, 3)}


def _lead(run: StudyRun) -> tuple[CaseResult, CaseResult | None]:
    """The case the figures and claims are about (the study's reference if it ran, else
    the first main case), and the reference's result (None if it did not run)."""
    by_name = {r.case.name: r for r in run.results}
    reference = by_name.get(run.study.reference or "")
    return (reference or _main_cases(run.study, run.results)[0]), reference


def _eq13_case(run: StudyRun) -> CaseResult | None:
    """The first Eq. 13 case of the main group (Figs. 5 and 6), None if there is none or
    it has no time series."""
    eq13 = next((r for r in _main_cases(run.study, run.results) if needs_gains(r.case.law)), None)
    return eq13 if eq13 is not None and len(eq13.data) else None


def _response_gap(run: StudyRun) -> str | None:
    """Why Fig. 4's exact impedance-model response is not drawn for this run (None: drawn):
    :func:`~stewart_pin.analysis.metrics.exact_response_gap` of the lead case at the
    plant's home."""
    from stewart_pin.model.kinematics import Kinematics

    if not run.results:
        return None
    return exact_response_gap(_lead(run)[0].case, Kinematics(run.model).x0)


def figure_notes(run: StudyRun) -> list[str]:
    """Notes on the figures :func:`write_figures` does not draw, or draws in part, for this run."""
    notes = [] if _eq13_case(run) is not None else ["no Eq. 13 case in the main group: fig5 and fig6 not drawn"]
    gap = _response_gap(run)
    if gap is not None:
        notes.append(f"fig4: the impedance model's exact response (Eq. 4) is not drawn: {gap}")
    return notes


def figure_names(study, paper: bool) -> dict[str, str]:
    """The first words of each figure's title: the paper's figure numbers (``paper``: the
    ``stewart-pin paper`` command), else the study's name."""
    if paper:
        return {f"fig{k}": f"Fig. {k}" for k in (3, 4, 5, 6)}
    return {f"fig{k}": str(study.name) for k in (3, 4, 5, 6)}


def write_figures(run: StudyRun, out: Path, paper: bool = False) -> list[str]:
    """Figs. 3-6 and claim (f)'s into ``out``, titled by :func:`figure_names`; returns notes
    on figures not drawn (:func:`figure_notes`). Fig. 4's exact impedance-model response
    is drawn only where it is exact (:func:`~stewart_pin.analysis.metrics.exact_response_gap`),
    else the figure says why it is not."""
    from stewart_pin.outputs import plots  # Matplotlib, imported where used
    from stewart_pin.outputs.plots import save_figure

    by_name = {r.case.name: r for r in run.results}
    main = _main_cases(run.study, run.results)
    lead, reference = _lead(run)
    names = figure_names(run.study, paper)
    gap = _response_gap(run)
    t = np.asarray(lead.data[col.TIME].values if len(lead.data) else [0.0])
    prediction = impedance_model_prediction(lead.case, t) if gap is None else None
    note = None if gap is None else f"impedance model (Eq. 4) not drawn: {gap}"
    save_figure(plots.fig3_motion(main, name=names["fig3"]), out / "fig3_motion.png")
    save_figure(plots.fig4_force(main, prediction, float(lead.case.Fd[2]),
                                 plots.steady_contact_force(lead.case), name=names["fig4"],
                                 note=note), out / "fig4_force.png")
    eq13 = _eq13_case(run)
    if eq13 is not None:
        save_figure(plots.fig5_leg_force(eq13, reference=reference, name=names["fig5"]),
                    out / "fig5_leg_force.png")
        save_figure(plots.fig6_stiffness(eq13, name=names["fig6"]), out / "fig6_stiffness.png")
    points = claims_mod.claim_f_points(by_name)
    if points:
        save_figure(plots.fig_claim_f(points), out / "fig_claim_f.png")
    if _has_plane(run):  # contact figures and table: only where a case runs against a plane
        save_figure(plots.fig_contact(run.results), out / "fig_contact.png")
    return figure_notes(run)


def _has_plane(run: StudyRun) -> bool:
    """Whether a case of the run is against a :class:`~stewart_pin.simulation.environment.Plane`
    or an environment of one's own with a ``normal`` (``has_contact``): ``contact.csv`` and
    ``fig_contact.png`` are written for it; the other studies' outputs stay as they are."""
    return any(isinstance(r.case.environment, Plane) or getattr(r.case.environment, "has_contact", False)
               for r in run.results)


def write_result_outputs(run: StudyRun, out: str | Path, paper: bool = False) -> None:
    """The outputs that need the simulated cases alone (not their linear verdicts or
    reruns): ``timeseries.csv`` and the figures, into the folder ``out``.

    :func:`write_study_report` writes them unless told they are written (the command line
    writes them during :func:`~stewart_pin.studies.run.run_study`, while the reruns run).
    ``paper``: the figures titled as the paper's (:func:`figure_names`).
    """
    if run.results:
        out = Path(out)
        write_csv(out / "timeseries.csv", run.timeseries)
        write_figures(run, out, paper)


def write_study_report(run: StudyRun, out: str | Path, results_written: bool = False,
                       paper: bool = False) -> str:
    """Write every output of a study run into the folder ``out``; return a summary text.

    ``out`` is written as it is (the command line gives the hidden folder of an
    :class:`~stewart_pin.outputs.export.OutputFolder`, swapped in whole afterwards).
    ``results_written``: :func:`write_result_outputs` has written this run's time series and
    figures into ``out`` already; ``paper``: the figures titled as the paper's
    (``stewart-pin paper``; else by the study's name).
    """
    out = Path(out)
    if not run.results:
        write_json(out / "study.json", provenance(run))
        return "no case finished"
    study, by_name = run.study, {r.case.name: r for r in run.results}
    metrics = run.metrics
    if not results_written:
        write_result_outputs(run, out, paper)
    write_csv(out / "metrics.csv", metrics)
    if _has_plane(run):
        write_csv(out / "contact.csv", contact_table(run.results))
    write_json(out / "study.json", provenance(run))
    notes = figure_notes(run)
    Fd_z = float(_lead(run)[0].case.Fd[2])
    if getattr(study, "claims", "none") != "paper":
        verdicts = "not rated (the study does not declare [study] claims = \"paper\")"
    elif Fd_z != 0.0:
        found = claims_mod.evaluate_claims(metrics, by_name, study.groups, Fd_z)
        text = claims_mod.claims_markdown(found, f"Claims of the paper, measured: study {study.name}")
        if run.interrupted:
            head, rest = text.split("\n", 1)
            text = f"{head}\n\n{INTERRUPTED_NOTE}\n{rest}"
        write_text(out / "claims.md", text)
        verdicts = "  ".join(f"({c.label}) {c.verdict}" for c in found)
    else:
        verdicts = "Fd_z = 0: claims not evaluated"
    table = console_table(metrics)
    lines = [table.to_string(index=False, float_format=lambda v: f"{v:.4g}"), "", f"claims: {verdicts}"]
    own = plugin_lines(study.cases)
    if own:  # laws of one's own: the file and sha256 that ran (also in study.json)
        lines += ["", "laws of one's own:", *(line[2:] for line in own)]
    return "\n".join(lines + notes)
