"""The outputs of a closed-loop study: tables, the figures of Section 4, and the claims.

:func:`write_study_report` is the last step of the data flow (results -> metrics ->
tables and plots). Into the output folder it writes ``timeseries.csv``, ``metrics.csv``,
``fig3_motion.png`` (tip z of every main case), ``fig4_force.png`` (Fe_z of every main case,
Fd, the steady force of Eq. 4 and the impedance-model response), ``fig5_leg_force.png``
(the six legs under Eq. 13), ``fig6_stiffness.png`` (the varying stiffness of Eq. 13),
``fig_claim_f.png`` (when the study has the claim (f) cases), ``claims.md`` and
``study.json``, every file atomically. Figures 5 and 6 need an Eq. 13 case in the main group; without one
they are not drawn (the summary says so).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import claims as claims_mod
from . import plots
from .export import timeseries_table, write_csv, write_json, write_text
from .plots import save_figure
from .metrics import impedance_model_prediction, metrics_table
from .model import default_urdf_path

SUMMARY_COLUMNS = ["case", "law", "params", "status", "final_force_z_N", "force_overshoot_pct",
                   "settling_time_s", "ss_impedance_error", "rms_force_diff_to_reference_N"]


def _main_cases(study, results):
    main = [r for r in results if study.groups.get(r.case.name, "main") == "main"]
    return main or list(results)


def write_study_report(study, results, out: str | Path) -> str:
    """Write every output of ``study``'s ``results`` into ``out``; return a summary table."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    by_name = {r.case.name: r for r in results}
    reference = study.reference if study.reference in by_name else None
    metrics = metrics_table(results, reference)
    metrics.insert(3, "group", [study.groups.get(n, "main") for n in metrics["case"]])
    write_csv(out / "timeseries.csv", timeseries_table(results))
    write_csv(out / "metrics.csv", metrics)
    write_json(out / "study.json", {"study": study.resolved, "source": str(study.path),
                                    "model": str(default_urdf_path())})

    main = _main_cases(study, results)
    lead = by_name.get(reference, main[0])
    Fd_z = float(lead.case.Fd[2])
    t = np.asarray(lead.data["t"].values if len(lead.data) else [0.0])
    prediction = impedance_model_prediction(lead.case, t)
    save_figure(plots.fig3_motion(main), out / "fig3_motion.png")
    save_figure(plots.fig4_force(main, prediction, Fd_z, plots.steady_contact_force(lead.case)),
                out / "fig4_force.png")
    notes = []
    eq13 = next((r for r in main if r.case.law == "eq13"), None)
    if eq13 is not None and len(eq13.data):
        save_figure(plots.fig5_leg_force(eq13, reference=by_name.get(reference)),
                    out / "fig5_leg_force.png")
        save_figure(plots.fig6_stiffness(eq13), out / "fig6_stiffness.png")
    else:
        notes.append("no Eq. 13 case in the main group: fig5 and fig6 not drawn")
    points = claims_mod.claim_f_points(by_name)
    if points:
        save_figure(plots.fig_claim_f(points), out / "fig_claim_f.png")

    if Fd_z != 0.0:
        found = claims_mod.evaluate_claims(metrics, by_name, study.groups, Fd_z)
        write_text(out / "claims.md", claims_mod.claims_markdown(
            found, f"Claims of the paper, measured: study {study.name}"))
        verdicts = "  ".join(f"({c.label}) {c.verdict}" for c in found)
    else:
        verdicts = "Fd_z = 0: claims not evaluated"
    table = metrics[[c for c in SUMMARY_COLUMNS if c in metrics.columns]]
    lines = [table.to_string(index=False, float_format=lambda v: f"{v:.4g}"), "", f"claims: {verdicts}"]
    return "\n".join(lines + notes)
