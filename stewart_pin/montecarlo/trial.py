"""One trial: every law with the trial's drawn estimates, reduced to rows of the trials table.

:func:`run_trial` never raises for a failed law: a law that diverges, raises, or whose
linear verdict fails is a row with its status and reason. The verdict is the numpy one
(:mod:`stewart_pin.analysis.linear_fast`); the trials the study checks
(:meth:`MonteCarloStudy.checks`) also get python-control's, compared in ``verdict_check``.
:class:`TrialRunner` is the picklable function a worker maps over trial numbers: it
carries the study and the model's files (:class:`ModelFiles`), and loads that very model
once per worker process.
"""

from __future__ import annotations

import dataclasses
import hashlib
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np
import pandas as pd

from stewart_pin.analysis.metrics import METRIC_COLUMNS, case_metrics
from stewart_pin.columns import FORCE_Z, TIME, WRENCH
from stewart_pin.control.registry import REFERENCE_LAW
from stewart_pin.control.sensing import SensingSettings, SensorNoise
from stewart_pin.errors import StewartPinError
from stewart_pin.simulation.actuation import ActuationSettings
from stewart_pin.simulation.case import LAWS, Case, CaseResult
from stewart_pin.studies.keys import AUTO_DT
from stewart_pin.studies.validation import one_line

from .error_parameters import error_columns
from .parsing import MonteCarloStudy, trial_cases
from .streams import sample_trial
from .tasks import (
    CONTACT_TASK_COLUMNS,
    FINAL,
    REFERENCE_FINAL,
    TASK_COLUMNS,
    sample_tasks,
    vary_columns,
    vary_row,
)

RUN_OK = ("ok", "verdict_failed")
"""Statuses of a simulation that ended ok (``verdict_failed``: only the linear verdict failed)."""

TRIAL_COLUMNS = (("trial", "law", "seed", "status", "reason", "settled")
                 + tuple(c for c in METRIC_COLUMNS
                         if c not in ("case", "law", "params", "group", "status", "reason",
                                      "settled", "reference_case"))
                 + ("linear_stable", "max_real_pole_per_s", "verdict_check"))
"""The first columns of the trials table (then :func:`error_columns`)."""
VERDICT_CHECK = "verdict_check"
"""The column of the python-control check of the numpy verdict: empty where the trial is
not checked (or has no numpy verdict), else ``agree``, ``disagree`` or ``failed``
(:func:`stewart_pin.analysis.linear_fast.check_verdict`)."""

SERIES_COLUMN = "Fe_z_series"
"""The stored contact-force series of a row (chunks only, not the tables)."""


def trial_columns(study: MonteCarloStudy | None = None) -> list[str]:
    """Every column of ``trials.parquet``, in order: with ``study``, its drawn settings and
    :data:`~stewart_pin.montecarlo.tasks.TASK_COLUMNS` where it has ``vary`` tables."""
    extra = vary_columns(study.varies) + list(TASK_COLUMNS) if study is not None and study.varies else []
    if extra and study is not None and against_plane(study):
        extra += list(CONTACT_TASK_COLUMNS)
    if study is not None and _auto_step(study):
        extra.append(STEP_COLUMN)
    return list(TRIAL_COLUMNS) + error_columns() + extra


STEP_COLUMN = "dt_s"
"""The integrator step of a trial's runs (s), in a study with ``dt = "auto"``: each trial's
step follows its own plane's stiffness (the trial's reference and laws share it)."""


def _auto_step(study: MonteCarloStudy) -> bool:
    """Whether the study's step is ``dt = "auto"`` (each trial's from its own plane)."""
    return study.resolved.get("study", {}).get("dt_rule") == AUTO_DT


def against_plane(study: MonteCarloStudy) -> bool:
    """Whether the study's cases press on a plane, or an environment of one's own with a
    ``normal`` (``has_contact``): its trials get the contact columns."""
    from stewart_pin.simulation.environment import Plane

    return any(isinstance(c.environment, Plane) or getattr(c.environment, "has_contact", False)
               for c in study.cases.values())


# --- the model a trial runs on ---------------------------------------------------------

def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class ModelFiles:
    """The files of the model a study runs on (URDF and closure sidecar) and their sha256."""

    urdf: str
    urdf_sha256: str
    sidecar: str
    sidecar_sha256: str
    home: tuple | None = None  # the model's home when not the zero configuration's ([plant] home)

    @classmethod
    def of(cls, sm) -> "ModelFiles | None":
        """The files ``sm`` was loaded from (None for a model built without files)."""
        urdf, sidecar = getattr(sm, "urdf_path", None), getattr(sm, "sidecar_path", None)
        if urdf is None or sidecar is None:
            return None
        home = getattr(sm, "home", None)
        return cls(str(urdf), _sha256(urdf), str(sidecar), _sha256(sidecar),
                   None if home is None else tuple(float(v) for v in home))

    def record(self) -> dict:
        """As the manifest records it (``home`` only when there is one)."""
        out = dataclasses.asdict(self)
        if self.home is None:
            del out["home"]
        else:
            out["home"] = list(self.home)
        return out

    def load(self):
        """Load this model, after checking that its files are still those of the study."""
        from stewart_pin.model.source import load_model

        for path, digest in ((self.urdf, self.urdf_sha256), (self.sidecar, self.sidecar_sha256)):
            if _sha256(Path(path)) != digest:
                raise StewartPinError(f"{path}: the model file changed since the study "
                                      "started (its sha256 differs)")
        return load_model(self.urdf, self.sidecar, home=self.home)


_LOADED: dict = {}
_LOADED_LOCK = threading.Lock()


def _loaded(files: ModelFiles):
    with _LOADED_LOCK:  # one load per process and model (a Dask worker may run threads)
        if files not in _LOADED:
            _LOADED[files] = files.load()
        return _LOADED[files]


def environment_sources(study: MonteCarloStudy) -> list:
    """The provenance (with the text) of the study's environment of one's own, if any: shipped
    to the workers, which re-read it where a trial draws its keys (``[montecarlo.vary]``)."""
    return list({id(s): s for c in study.cases.values()
                 if (s := getattr(c.environment, "source", None)) is not None}.values())


class TrialRunner:
    """``runner(trial) -> outcome``: :func:`run_trial` on the study's model.

    In the process that made it, it uses the model given; pickled to a worker, it carries
    the study and :class:`ModelFiles` only, and loads that model once per process, and the
    source text of every law of one's own the study names
    (:func:`~stewart_pin.control.plugin.plugin_sources`) and of its environment of one's own
    (:func:`environment_sources`): a worker (a spawned process, a Dask worker on another
    machine) installs them from that text, without the user's files.
    """

    def __init__(self, study: MonteCarloStudy, model, files: ModelFiles | None):
        self.study, self.files, self._model = study, files, model

    def __getstate__(self) -> dict:
        if self.files is None:
            raise StewartPinError("a model built without files (no urdf_path) can run the "
                                  "trials only in this process (workers = 1)")
        from stewart_pin.control.plugin import plugin_sources

        return {"study": self.study, "files": self.files, "plugins": plugin_sources(self.study.laws),
                "environments": environment_sources(self.study)}

    def __setstate__(self, state: dict) -> None:
        from stewart_pin.control.plugin import install_files, install_sources

        install_files(state.get("environments", ()))
        install_sources(state.get("plugins", ()))
        self.study, self.files, self._model = state["study"], state["files"], None

    def model(self):
        """The model this runner's trials run on."""
        if self._model is None:
            self._model = _loaded(self.files)
        return self._model

    def __call__(self, trial: int) -> dict:
        return run_trial(self.study, trial, self.model())


# --- the reference and one trial -------------------------------------------------------

def reference_case(study: MonteCarloStudy) -> Case:
    """Eq. 9 with the exact parameters, exact sensing and actuation (no noise, no bias,
    filter, quantization, delay, saturation or lag), the study's settings."""
    return _reference_of(study.cases)


def _reference_of(templates: dict) -> Case:
    template = templates.get(REFERENCE_LAW) or next(iter(templates.values()))
    return dataclasses.replace(template, name="reference", law=REFERENCE_LAW, params_name="exact",
                               params=None, gains=None, noise=SensorNoise(), seed=0, law_options={},
                               sensing=SensingSettings(), actuation=ActuationSettings())


def compute_reference(study: MonteCarloStudy, sm) -> pd.DataFrame:
    """The reference's ``t_s`` and ``Fe_z_N`` on model ``sm`` (the RMS force difference is
    taken against it)."""
    from stewart_pin.simulation.dispatch import run_case

    result = run_case(reference_case(study), sm)
    return result.data[[TIME, FORCE_Z]].reset_index(drop=True)


def error_text(err: BaseException) -> str:
    """An exception as one short line: ``Type: message``."""
    return one_line(f"{type(err).__name__}: {err}")[:500]


def _law_row(study: MonteCarloStudy, trial: int, law: str, draw, sm, reference, believed,
             templates: dict) -> dict:
    from stewart_pin.simulation.case import believed_dynamics, build_controller
    from stewart_pin.simulation.dispatch import run_case

    row: dict = {"law": law}
    case = controller = None
    try:
        case = dataclasses.replace(templates[law], name=f"trial{trial}-{law}",
                                   params_name=f"trial{trial}", params=draw.params,
                                   noise=draw.noise, seed=draw.seed)
        if believed.get("dyn") is None:  # the trial's one parameter set, for every law
            believed["dyn"] = believed_dynamics(case, sm)
        controller = build_controller(case, sm, believed["dyn"])  # for the run and the verdict
        if _auto_step(study):
            row[STEP_COLUMN] = float(case.dt)
        result = run_case(case, sm, controller=controller)
        metrics = case_metrics(result, reference)
        row.update({k: v for k, v in metrics.items() if k not in ("case", "law", "params")})
        row[SERIES_COLUMN] = result.data[FORCE_Z].to_numpy(float)[::study.series_every].copy()
        if study.varies and result.status == "ok" and reference is not None:
            row.update(_final_wrenches(result, reference))
        if study.varies and reference is not None and against_plane(study):
            row.update(_contact_figures(result, reference))
    except Exception as err:
        row.update({"status": "error", "reason": error_text(err)})
    if case is not None:
        try:
            from stewart_pin.analysis.linear_fast import check_verdict, fast_linear_verdict

            verdict = fast_linear_verdict(case, sm, controller)
            row["linear_stable"] = bool(verdict.stable)
            row["max_real_pole_per_s"] = float(verdict.max_real_pole)
            if study.checks(trial):
                row[VERDICT_CHECK] = check_verdict(verdict, case, sm, controller)
        except Exception as err:
            text = f"linear verdict: {error_text(err)}"
            if row.get("status", "ok") == "ok":
                row["status"], row["reason"] = "verdict_failed", text
            else:
                row["reason"] = f"{row.get('reason', '')}; {text}".lstrip("; ")
    return row


def _final_wrenches(result: CaseResult, reference: CaseResult) -> dict:
    """The run's and its reference's final wrench, and their distance (%, six components)."""
    final = np.array([result.data[c].iat[-1] for c in WRENCH], float)
    ref = np.array([reference.data[c].iat[-1] for c in WRENCH], float)
    norm = float(np.linalg.norm(ref))
    return {**dict(zip(FINAL, map(float, final))), **dict(zip(REFERENCE_FINAL, map(float, ref))),
            "final_to_reference_pct": 100.0 * float(np.linalg.norm(final - ref)) / norm if norm > 0 else np.nan}


def _contact_figures(result: CaseResult, reference: CaseResult) -> dict:
    """:data:`~stewart_pin.montecarlo.tasks.CONTACT_TASK_COLUMNS` of a run on a plane (the
    final normal forces only for a run that ended ok)."""
    from stewart_pin.analysis.metrics import contact_metrics, contact_normal, final_normal_force

    figures = contact_metrics(result)
    out = {"first_contact_s": figures["first_contact_s"], "contact_losses": figures["contact_losses"]}
    if result.status == "ok" and len(result.data) and len(reference.data):
        n = contact_normal(result.case.environment)
        fn, fn_ref = final_normal_force(result.data, n), final_normal_force(reference.data, n)
        out.update(final_normal_force_N=float(fn), reference_final_normal_force_N=float(fn_ref),
                   final_normal_to_reference_pct=100.0 * abs(fn - fn_ref) / fn_ref if fn_ref > 0 else np.nan)
    return out


def _trial_task(study: MonteCarloStudy, trial: int, base: dict, sm):
    """A trial's law templates and reference: the study's, or, with ``vary`` tables, those of
    the trial's drawn settings, its reference run here (Eq. 9, exact model, its own task)."""
    if not study.varies:
        reference = None
        if study.reference is not None and len(study.reference):
            reference = CaseResult(reference_case(study), study.reference)
        return study.cases, reference
    from stewart_pin.simulation.dispatch import run_case

    values = sample_tasks(study.varies, study.seed, trial)
    base.update(vary_row(study.varies, values))
    templates = trial_cases(study, values)
    reference = run_case(_reference_of(templates), sm)
    if reference.status != "ok":
        raise NoReference(f"the trial's reference (Eq. 9, exact model) ended {reference.status}: "
                          f"{reference.reason}")
    if against_plane(study):
        from stewart_pin.analysis.metrics import contact_normal, final_normal_force

        n = contact_normal(reference.case.environment)
        if n is not None and not final_normal_force(reference.data, n) > 0.0:
            raise NoReference("the trial's reference (Eq. 9, exact model) ends out of contact: the "
                              "impedance's equilibrium lies in free space (the force too small for the gap)")
    return templates, reference


class NoReference(StewartPinError):
    """A trial whose own reference (Eq. 9 with the exact model and sensing, on the trial's
    task) did not end ok, or, against a plane, ends out of contact: the task is beyond what
    the platform and the impedance can do (a leg past its stroke, a joint past its range),
    or no contact task at all (the desired force smaller than the impedance's stiffness
    times the gap: Eq. 4's equilibrium in free space), so no law is run or judged on it."""


NO_REFERENCE = "no_reference"
"""The status of every row of a trial whose reference did not end ok or, against a plane,
ends out of contact (:class:`NoReference`): its cells are empty, its reason the reference's;
the summaries' shares are over the other trials (:func:`~.summaries.summary_table`,
:func:`stewart_pin.robustness.findings.task_summary`)."""


def run_trial(study: MonteCarloStudy, trial: int, sm) -> dict:
    """Run trial ``trial`` on model ``sm``: every law with its estimates; never raises for a
    failed law.

    Returns ``{"trial": trial, "rows": [one dict per law]}``; each row holds the columns
    of :func:`trial_columns` and the force series (``Fe_z_series``).
    """
    base: dict = {"trial": int(trial)}
    try:
        draw = sample_trial(study, trial)
        base["seed"] = draw.seed
        base.update(draw.columns())
    except Exception as err:  # a draw the parameter set rejects: every law fails
        base.setdefault("seed", -1)
        rows = [{**base, "law": law, "status": "error",
                 "reason": f"sampling the estimates: {error_text(err)}"} for law in study.laws]
        return {"trial": int(trial), "rows": [complete_row(r, study) for r in rows]}
    try:
        templates, reference = _trial_task(study, trial, base, sm)
    except NoReference as err:  # a task beyond the platform: no law is judged on it
        rows = [{**base, "law": law, "status": NO_REFERENCE, "reason": one_line(str(err))[:500]}
                for law in study.laws]
        return {"trial": int(trial), "rows": [complete_row(r, study) for r in rows]}
    except Exception as err:  # the trial's drawn task cannot run: every law fails
        rows = [{**base, "law": law, "status": "error", "reason": f"the trial's task: {error_text(err)}"}
                for law in study.laws]
        return {"trial": int(trial), "rows": [complete_row(r, study) for r in rows]}
    believed: dict = {}  # the controllers' model of this trial's estimates, made once
    rows = [complete_row({**base, **_law_row(study, trial, law, draw, sm, reference, believed, templates)}, study)
            for law in study.laws]
    return {"trial": int(trial), "rows": rows}


# --- the row schema --------------------------------------------------------------------

def complete_row(row: dict, study: MonteCarloStudy | None = None) -> dict:
    """A row with every column of ``study``'s table (NaN / None where nothing was computed)
    and ``settled``."""
    nan = float("nan")
    out = {c: row.get(c, nan) for c in trial_columns(study)}
    out["seed"] = int(row.get("seed", -1))
    out["status"] = str(row.get("status", "error"))
    out["reason"] = str(row.get("reason", ""))
    out["linear_stable"] = row.get("linear_stable")
    out["max_real_pole_per_s"] = row.get("max_real_pole_per_s", nan)
    out[VERDICT_CHECK] = row.get(VERDICT_CHECK)
    # the metrics' one rule (stewart_pin.analysis.metrics.settling), and never with an unstable loop
    out["settled"] = bool(out["status"] in RUN_OK and row.get("settled") is True
                          and out["linear_stable"] is not False)
    series = row.get(SERIES_COLUMN)
    out[SERIES_COLUMN] = np.asarray(series if series is not None else [], float)
    return out


def rows_frame(rows: Iterable[dict]) -> pd.DataFrame:
    """Trial rows as a typed table, sorted by trial then law (in :data:`LAWS` order); the
    columns of a study's ``vary`` tables follow where the rows have them."""
    rows = list(rows)
    base = trial_columns()
    extra = [c for c in rows[0] if c not in base and c != SERIES_COLUMN] if rows else []
    return typed(pd.DataFrame(rows, columns=base + extra + [SERIES_COLUMN]))


def typed(df: pd.DataFrame) -> pd.DataFrame:
    """The trials table with its column types, sorted by trial then law."""
    df = df.copy()
    df["trial"] = df["trial"].astype("int64")
    df["seed"] = df["seed"].astype("int64")
    df["law"] = df["law"].astype(str)
    df["status"] = df["status"].astype(str)
    df["reason"] = df["reason"].fillna("").astype(str)
    df["settled"] = df["settled"].astype(bool)
    df["linear_stable"] = df["linear_stable"].astype("boolean")
    df[VERDICT_CHECK] = df[VERDICT_CHECK].astype("string")
    for c in trial_columns():
        if c not in ("trial", "seed", "law", "status", "reason", "settled", "linear_stable",
                     VERDICT_CHECK):
            df[c] = df[c].astype("float64")
    order = {law: k for k, law in enumerate(LAWS)}
    df = df.assign(_law=df["law"].map(order)).sort_values(["trial", "_law"], kind="stable")
    return df.drop(columns="_law").reset_index(drop=True)
