r"""Figures of merit of the simulated cases, and the ideal impedance model's prediction.

:func:`impedance_model_prediction` is what Eq. 4 predicts along ``z`` when the tip follows
the impedance model exactly against the spring-damper environment (the "impedance-model
prediction" of Fig. 4, computed by :meth:`~stewart_pin.laws.ImpedanceModel.response_z`). :func:`case_metrics` reduces one :class:`~stewart_pin.simulation.CaseResult`
to a row of numbers and :func:`metrics_table` does it for a set of cases, the RMS force
difference taken against one of them (the reference).

The metrics, all from the case's time series (one row per control sample):

``case``, ``law``, ``params``, ``status``, ``reason``
    The case's name, law (``eq9``, ``eq10``, ``eq13``), the name of the parameter set the
    controller computed with (``exact`` for the actual model), how the run ended (``ok`` or
    why it stopped) and the stop reason.
``t_end_s``
    Time of the last sample kept (s): the duration for a run that ended ok.
``final_force_z_N``
    ``Fe_z`` at the last sample (N).
``force_overshoot_pct``
    ``100 (max_t |Fe_z| - |Fe_z(end)|) / |Fe_z(end)|``, floored at 0: how far the contact
    force magnitude goes beyond its final magnitude, in % of the final magnitude (0 if it
    never does; NaN if the final force is zero).
``settling_time_s``
    2 % band: the time (from the first sample) of the first sample after which ``Fe_z``
    stays within ``0.02 |Fe_z(end)|`` of ``Fe_z(end)``; the first sample's time if it
    never leaves the band. Resolution: one control sample. NaN if the run did not end ok.
``final_z_m``
    Tip ``z`` at the last sample (m).
``ss_impedance_error``
    Euclidean norm of the six ``imp_err_*`` (the residual of Eq. 4) at the last sample
    (N and N m mixed, as the residual is).
``peak_leg_force_N``
    ``max |tau_k|`` over all samples and the six legs (N).
``rms_force_diff_to_reference_N``
    ``sqrt(mean((Fe_z(case) - Fe_z(ref))^2))`` over the samples whose times the two runs
    share (times matched to the nanosecond). NaN for the reference itself, when there is no
    reference, or when the two share no sample.
``min_stiffness_z``
    ``min Kx_z`` over the run (the stiffness the law used: ``Kx`` for Eq. 9 and 10,
    ``Kx_hat`` of Eq. 12 for Eq. 13), N/m.
``time_stiffness_negative_s``
    Total time with ``Kx_z < 0`` (s): each sample's stiffness is held until the next
    sample (as the law holds it), so a sample with ``Kx_z < 0`` counts the interval to the
    next sample; the last sample counts nothing.
``wall_time_s``
    Wall-clock time of the run (s).

A run that did not end ok still gets a row: every metric that can be computed from the
samples kept is (only the settling time is then NaN); a run with no sample at all gets NaN.
"""

from __future__ import annotations

from typing import Iterable, Mapping

import numpy as np
import pandas as pd

SETTLING_BAND = 0.02
"""Relative band of the settling time (2 %)."""

TIME_MATCH_DECIMALS = 9
"""Sample times are matched between two runs after rounding to this many decimals (1 ns)."""

METRIC_COLUMNS = ("case", "law", "params", "status", "reason", "t_end_s", "final_force_z_N",
                  "force_overshoot_pct", "settling_time_s", "final_z_m", "ss_impedance_error",
                  "peak_leg_force_N", "rms_force_diff_to_reference_N", "min_stiffness_z",
                  "time_stiffness_negative_s", "wall_time_s")
"""Columns of :func:`metrics_table`, in order."""

_IMP_ERR = [f"imp_err_{a}" for a in ("x", "y", "z", "rx", "ry", "rz")]
_TAU = [f"tau{k}" for k in range(1, 7)]


def impedance_model_prediction(case, t) -> pd.DataFrame:
    """What Eq. 4 predicts along z for ``case`` (Fig. 4's impedance-model line): the
    case's impedance against its environment's z spring-damper
    (:meth:`~stewart_pin.laws.ImpedanceModel.response_z`), contact assumed throughout."""
    env = case.environment
    K, B = env.linearize(env.xe, np.zeros(6))
    return case.impedance.response_z(K[2, 2], B[2, 2], case.Fd, t)


def _time_key(t) -> np.ndarray:
    return np.round(np.asarray(t, float), TIME_MATCH_DECIMALS)


def rms_force_difference(data: pd.DataFrame, ref: pd.DataFrame, column: str = "Fe_z") -> float:
    """RMS of ``data[column] - ref[column]`` over the sample times the two share; NaN if none."""
    a = pd.Series(np.asarray(data[column], float), index=_time_key(data["t"]))
    b = pd.Series(np.asarray(ref[column], float), index=_time_key(ref["t"]))
    a = a[~a.index.duplicated()]
    b = b[~b.index.duplicated()]
    common = a.index.intersection(b.index)
    if len(common) == 0:
        return float("nan")
    diff = a.loc[common].to_numpy() - b.loc[common].to_numpy()
    return float(np.sqrt(np.mean(diff ** 2)))


def force_overshoot_pct(force) -> float:
    """``100 max(0, max|F| - |F_end|) / |F_end|``; NaN if ``F_end`` is zero or there is no sample."""
    f = np.asarray(force, float)
    if f.size == 0:
        return float("nan")
    final = abs(f[-1])
    if final == 0.0:
        return float("nan")
    return float(100.0 * max(0.0, np.max(np.abs(f)) - final) / final)


def settling_time(t, force, band: float = SETTLING_BAND) -> float:
    """Time (from ``t[0]``) of the first sample after which ``force`` stays within
    ``band |force[-1]|`` of ``force[-1]``; NaN if there is no sample."""
    t = np.asarray(t, float)
    f = np.asarray(force, float)
    if f.size == 0:
        return float("nan")
    final = f[-1]
    outside = np.flatnonzero(np.abs(f - final) > band * abs(final))
    if outside.size == 0:
        return 0.0
    return float(t[outside[-1] + 1] - t[0])


def time_below(t, value, threshold: float = 0.0) -> float:
    """Total time with ``value < threshold``, each sample held until the next one."""
    t = np.asarray(t, float)
    v = np.asarray(value, float)
    if t.size < 2:
        return 0.0
    return float(np.sum(np.diff(t)[v[:-1] < threshold]))


def case_metrics(result, reference=None) -> dict:
    """The metrics of one case (see the module docstring); ``reference``: a CaseResult or None.

    The RMS force difference is NaN when ``reference`` is None or is ``result`` itself.
    """
    case = result.case
    d = result.data
    nan = float("nan")
    row = {"case": case.name, "law": case.law, "params": case.params_name,
           "status": result.status, "reason": result.reason}
    ok = result.status == "ok"
    if len(d) == 0:
        row.update({k: nan for k in METRIC_COLUMNS if k not in row})
        row["wall_time_s"] = float(result.wall_time_s)
        return row
    t = d["t"].to_numpy(float)
    fz = d["Fe_z"].to_numpy(float)
    row["t_end_s"] = float(t[-1])
    row["final_force_z_N"] = float(fz[-1])
    row["force_overshoot_pct"] = force_overshoot_pct(fz)
    row["settling_time_s"] = settling_time(t, fz) if ok else nan
    row["final_z_m"] = float(d["z"].iloc[-1])
    row["ss_impedance_error"] = float(np.linalg.norm(d[_IMP_ERR].iloc[-1].to_numpy(float)))
    row["peak_leg_force_N"] = float(np.max(np.abs(d[_TAU].to_numpy(float))))
    if reference is None or reference is result or len(reference.data) == 0:
        row["rms_force_diff_to_reference_N"] = nan
    else:
        row["rms_force_diff_to_reference_N"] = rms_force_difference(d, reference.data)
    kz = d["Kx_z"].to_numpy(float)
    row["min_stiffness_z"] = float(np.min(kz))
    row["time_stiffness_negative_s"] = time_below(t, kz, 0.0)
    row["wall_time_s"] = float(result.wall_time_s)
    return {k: row[k] for k in METRIC_COLUMNS}


def metrics_table(results: Iterable | Mapping, reference_name: str | None) -> pd.DataFrame:
    """One row of :func:`case_metrics` per case, the RMS difference against the case named
    ``reference_name`` (NaN for that case itself, and for all if there is no such case).

    ``results``: CaseResults as a list or a mapping (its values are used).
    """
    items = list(results.values()) if isinstance(results, Mapping) else list(results)
    ref = next((r for r in items if r.case.name == reference_name), None)
    rows = [case_metrics(r, None if r is ref else ref) for r in items]
    return pd.DataFrame(rows, columns=list(METRIC_COLUMNS))
