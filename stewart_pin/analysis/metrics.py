r"""Figures of merit of the simulated cases, and the ideal impedance model's prediction.

:func:`impedance_model_prediction` is what Eq. 4 predicts along ``z`` when the tip follows
the impedance model exactly against the spring-damper environment (the "impedance-model
prediction" of Fig. 4, computed by :meth:`~stewart_pin.control.laws.ImpedanceModel.response_z`).
:func:`case_metrics` reduces one :class:`~stewart_pin.simulation.case.CaseResult`
to a row of numbers and :func:`metrics_table` does it for a set of cases, the RMS force
difference taken against one of them (the reference).

The metrics, all from the case's time series (one row per control sample). A number means
what its column says only for a run that ended ``ok``: for any other run the normal
columns are empty (NaN) and what it reached before failing is in the ``*_failure`` /
``failed_at_s`` columns. A row never holds an infinite figure: a run that ended ``ok``
(its samples all finite) whose figure is beyond the largest float has that cell empty
and ``reason`` naming it.

``case``, ``law``, ``params``, ``group``, ``status``, ``reason``
    The case's name, law (``eq9``, ``eq10``, ``eq13``), the name of the parameter set the
    controller computed with (``exact`` for the actual model), its group in the study, how
    the run ended (``ok`` or why it stopped, :data:`~stewart_pin.simulation.case.STATUSES`)
    and the stop reason.
``t_end_s``
    Time of the last sample kept (s).
``final_force_z_N``
    ``Fe_z`` at the last sample (N).
``force_overshoot_pct``
    ``100 (max_t |Fe_z| - |Fe_z(end)|) / |Fe_z(end)|``, floored at 0: how far the contact
    force magnitude goes beyond its final magnitude, in % of the final magnitude (0 if it
    never does; NaN if the final force is zero).
``settled``
    True when ``Fe_z`` has stayed within the 2 % band ``0.02 |Fe_z(end)|`` of its final
    value for at least the hold :func:`settle_hold` (the last 20 % of the run, and at
    least 0.1 s): a run too short to show it is not settled.
``settling_time_s``
    The time (from the first sample) of the first sample after which ``Fe_z`` stays in that
    band; the first sample's time if it never leaves it. Resolution: one control sample.
    NaN unless ``settled``.
``final_z_m``
    Tip ``z`` at the last sample (m).
``ss_impedance_error_N``, ``ss_impedance_error_Nm``
    The residual of Eq. 4 at the last sample: the Euclidean norm of its three force
    components ``imp_err_x_N`` .. ``imp_err_z_N`` (N), and of its three torque components
    ``imp_err_rx_Nm`` .. (N m) (:func:`euclidean_norm`: finite for finite components up
    to the largest float; e.g. an impedance mass ``Mx = 1e308`` makes a residual of
    ~1e293 N out of an acceleration of rounding size).
``peak_leg_force_N``
    ``max |tau_k|`` over all samples and the six legs (N).
``reference_case``
    The case the RMS difference is taken against: the case's own ``reference`` (the study
    file names it per case), else the study's reference; empty for a reference itself.
``rms_force_diff_to_reference_N``
    ``sqrt(mean((Fe_z(case) - Fe_z(ref))^2))`` over the samples whose times the two runs
    share (times matched to the nanosecond). NaN for the reference itself, when there is no
    reference, when the reference did not end ok, or when the two share no sample.
``min_stiffness_z_N_per_m``
    ``min Kx_z`` over the run (the stiffness the law used: ``Kx`` for Eq. 9 and 10,
    ``Kx_hat`` of Eq. 12 for Eq. 13), N/m.
``time_stiffness_negative_s``
    Total time with ``Kx_z < 0`` (s): each sample's stiffness is held until the next
    sample (as the law holds it), so a sample with ``Kx_z < 0`` counts the interval to the
    next sample; the last sample counts nothing.
``failed_at_s``, ``force_z_at_failure_N``, ``peak_leg_force_before_failure_N``
    Only for a run that did not end ok: the time of its last sample kept (0 when it
    stopped at its first sample, before one was kept), ``Fe_z`` there, and the largest leg
    force until then. NaN for a run that ended ok.
``wall_time_s``
    Wall-clock time of the run (s).
"""

from __future__ import annotations

import math
from typing import Iterable, Mapping

import numpy as np
import pandas as pd

from stewart_pin import columns as col

SETTLING_BAND = 0.02
"""Relative band of the settling time (2 %)."""
SETTLE_HOLD_FRACTION = 0.2
"""A signal has settled when it stayed in its band over at least this fraction of the run..."""
SETTLE_HOLD_MIN_S = 0.1
"""... and at least this long (s)."""

TIME_MATCH_DECIMALS = 9
"""Sample times are matched between two runs after rounding to this many decimals (1 ns)."""

METRIC_COLUMNS = ("case", "law", "params", "group", "status", "reason", "t_end_s",
                  "final_force_z_N", "force_overshoot_pct", "settled", "settling_time_s",
                  "final_z_m", "ss_impedance_error_N", "ss_impedance_error_Nm", "peak_leg_force_N",
                  "reference_case", "rms_force_diff_to_reference_N", "min_stiffness_z_N_per_m",
                  "time_stiffness_negative_s",
                  "failed_at_s", "force_z_at_failure_N", "peak_leg_force_before_failure_N",
                  "wall_time_s")
"""Columns of :func:`metrics_table`, in order."""


def _environment_diagonals(case) -> tuple[np.ndarray, np.ndarray]:
    """The diagonals of the case's environment's ``(K, B)`` at its rest pose (in contact)."""
    env = case.environment
    K, B = env.linearize(env.xe, np.zeros(6))
    return np.diag(K), np.diag(B)


def euclidean_norm(v) -> float:
    """``sqrt(sum v_i^2)``: ``numpy.linalg.norm``, or ``math.hypot`` (no overflow in the
    squares) where the squares of finite components overflow; ``inf`` only when the norm
    itself is beyond the largest float."""
    with np.errstate(over="ignore"):  # the overflow is detected, not warned about
        n = float(np.linalg.norm(v))
    return math.hypot(*map(float, v)) if math.isinf(n) and np.isfinite(v).all() else n


def impedance_model_prediction(case, t) -> pd.DataFrame:
    """What Eq. 4 predicts along z for ``case`` (Fig. 4's impedance-model line): the
    case's impedance against its environment's z spring-damper
    (:meth:`~stewart_pin.control.laws.ImpedanceModel.response_z`), contact assumed throughout."""
    K, B = _environment_diagonals(case)
    return case.impedance.response_z(K[2], B[2], case.Fd, t)


POSE_MATCH_M = 1e-9
"""How close (m, rad) two poses must be to count as the same in :func:`exact_response_gap`."""


def exact_response_gap(case, x0) -> str | None:
    """Why :func:`impedance_model_prediction` is not this case's exact Eq. 4 response, or
    None where it is.

    The prediction solves ``Mx dz'' + (Bx + Be) dz' + (Kx + Ke) dz = -Fd_z`` from rest at
    ``dz = 0`` (:meth:`~stewart_pin.control.laws.ImpedanceModel.response_z`): exact for a
    two-sided spring-damper (``kind = "spring_damper"``) whose rest pose is the impedance's
    ``x0`` (the plant's home, ``x0``) with the run starting at rest there. A one-sided surface
    (contact may open), another environment, a spring at rest elsewhere or a start away
    from ``x0`` make it describe another run.
    """
    from stewart_pin.simulation.environment import SpringDamper

    env = case.environment
    x0 = np.asarray(x0, float)
    if not isinstance(env, SpringDamper):
        kind = "one-sided" if type(env).__name__ == "UnilateralSurface" else type(env).__name__
        return f"the environment is {kind}, not a two-sided spring-damper"
    if not np.allclose(np.asarray(env.xe, float), x0, rtol=0.0, atol=POSE_MATCH_M):
        return "the spring's rest pose is not the impedance's x0"
    start = x0 if getattr(case, "x_start", None) is None else np.asarray(case.x_start, float)
    if not np.allclose(start, x0, rtol=0.0, atol=POSE_MATCH_M):
        return "the run does not start at the impedance's x0"
    return None


def impedance_model_steady_force(case) -> float:
    """The contact force along z at which that prediction settles (Fig. 4's steady line):
    ``Ke (Kx + Ke)^-1 Fd_z`` (:meth:`~stewart_pin.control.laws.ImpedanceModel.steady_force`)
    with the environment's z stiffness in contact."""
    K, _ = _environment_diagonals(case)
    return float(case.impedance.steady_force(K, case.Fd)[2])


def _time_key(t) -> np.ndarray:
    return np.round(np.asarray(t, float), TIME_MATCH_DECIMALS)


def rms_force_difference(data: pd.DataFrame, ref: pd.DataFrame, column: str = col.FORCE_Z) -> float:
    """RMS of ``data[column] - ref[column]`` over the sample times the two share; NaN if none."""
    ka, kb = _time_key(data[col.TIME]), _time_key(ref[col.TIME])
    if ka.shape == kb.shape and ka.size and np.array_equal(ka, kb) and np.all(np.diff(ka) > 0):
        # the same increasing sample times (a Monte Carlo trial against its reference): the
        # pairs the general path below would match, in the same order
        diff = np.asarray(data[column], float) - np.asarray(ref[column], float)
        return float(np.sqrt(np.mean(diff ** 2)))
    a = pd.Series(np.asarray(data[column], float), index=ka)
    b = pd.Series(np.asarray(ref[column], float), index=kb)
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


def settle_hold(t) -> float:
    """How long a signal must stay in its band to count as settled: the last
    :data:`SETTLE_HOLD_FRACTION` of the run, and at least :data:`SETTLE_HOLD_MIN_S`."""
    t = np.asarray(t, float)
    span = float(t[-1] - t[0]) if t.size else 0.0
    return max(SETTLE_HOLD_FRACTION * span, SETTLE_HOLD_MIN_S)


def settling(t, signal, tolerance) -> tuple[bool, float]:
    """``(settled, settling_time)`` of ``signal`` (samples, or samples x channels) about
    its final value within ``tolerance`` (a number or one per channel).

    The settling time is the time (from ``t[0]``) of the first sample after which every
    channel stays within ``tolerance`` of its final value; the signal has settled when it
    then stays there for at least :func:`settle_hold`. The time is NaN unless settled.
    """
    t = np.asarray(t, float)
    y = np.asarray(signal, float)
    if t.size == 0:
        return False, float("nan")
    y = y.reshape(len(t), -1)
    outside = np.flatnonzero(np.any(np.abs(y - y[-1]) > tolerance, axis=1))
    start = t[0] if outside.size == 0 else t[min(outside[-1] + 1, len(t) - 1)]
    settled = bool(t[-1] - start >= settle_hold(t) - 1e-12)
    return settled, float(start - t[0]) if settled else float("nan")


def settling_time(t, force, band: float = SETTLING_BAND) -> float:
    """Time (from ``t[0]``) after which ``force`` stays within ``band |force[-1]|`` of
    ``force[-1]`` (:func:`settling`); NaN if it does not stay there long enough."""
    f = np.asarray(force, float)
    if f.size == 0:
        return float("nan")
    return settling(t, f, band * abs(f[-1]))[1]


def time_below(t, value, threshold: float = 0.0) -> float:
    """Total time with ``value < threshold``, each sample held until the next one."""
    t = np.asarray(t, float)
    v = np.asarray(value, float)
    if t.size < 2:
        return 0.0
    return float(np.sum(np.diff(t)[v[:-1] < threshold]))


def case_metrics(result, reference=None) -> dict:
    """The metrics of one case (see the module docstring); ``reference``: a CaseResult or None.

    The RMS force difference is NaN when ``reference`` is None, is ``result`` itself or did
    not end ok. A run that did not end ok has NaN in every normal column and its figures
    in the ``*_failure`` columns.
    """
    case = result.case
    d = result.data
    nan = float("nan")
    row: dict[str, object] = {k: nan for k in METRIC_COLUMNS}
    row.update(case=case.name, law=case.law, params=case.params_name, group=case.group,
               status=result.status, reason=result.reason, settled=False,
               reference_case="" if reference is None or reference is result else reference.case.name,
               wall_time_s=float(result.wall_time_s))
    if len(d) == 0:  # stopped at its first sample (t = 0), before any was kept
        if result.status != "ok":
            row["failed_at_s"] = 0.0
        return row
    values = d.to_numpy(float)  # one array: the columns below by position (pandas is slow here)
    at = {name: k for k, name in enumerate(d.columns)}
    t = values[:, at[col.TIME]]
    fz = values[:, at[col.FORCE_Z]]
    taus = np.abs(values[:, [at[c] for c in col.LEG_FORCES]])
    row["t_end_s"] = float(t[-1])
    if result.status != "ok":
        row.update(failed_at_s=float(t[-1]), force_z_at_failure_N=float(fz[-1]),
                   peak_leg_force_before_failure_N=float(np.max(taus)))
        return row
    row["final_force_z_N"] = float(fz[-1])
    row["force_overshoot_pct"] = force_overshoot_pct(fz)
    row["settled"], row["settling_time_s"] = settling(t, fz, SETTLING_BAND * abs(fz[-1]))
    row["final_z_m"] = float(values[-1, at[col.Z]])
    residual = values[-1, [at[c] for c in col.IMPEDANCE_ERROR]]
    row["ss_impedance_error_N"] = euclidean_norm(residual[:3])
    row["ss_impedance_error_Nm"] = euclidean_norm(residual[3:])
    row["peak_leg_force_N"] = float(np.max(taus))
    if row["reference_case"] and reference.status == "ok" and len(reference.data):
        row["rms_force_diff_to_reference_N"] = rms_force_difference(d, reference.data)
    kz = values[:, at[col.STIFFNESS_Z]]
    row["min_stiffness_z_N_per_m"] = float(np.min(kz))
    row["time_stiffness_negative_s"] = time_below(t, kz, 0.0)
    infinite = [k for k, v in row.items() if isinstance(v, float) and math.isinf(v)]
    if infinite:  # finite samples, a figure beyond the largest float: left empty, said why
        row.update({k: nan for k in infinite})
        row["reason"] = f"{', '.join(infinite)} beyond the largest float (left empty)"
    return row


def metrics_table(results: Iterable | Mapping, reference_name: str | None) -> pd.DataFrame:
    """One row of :func:`case_metrics` per case, the RMS difference taken against the
    case's own ``reference`` if it names one, else the case named ``reference_name`` (NaN
    for a reference itself, and where there is no such case).

    ``results``: CaseResults as a list or a mapping (its values are used).
    """
    items = list(results.values()) if isinstance(results, Mapping) else list(results)
    by_name = {r.case.name: r for r in items}
    rows = []
    for r in items:
        ref = by_name.get(r.case.reference or reference_name or "")
        rows.append(case_metrics(r, None if ref is r else ref))
    return pd.DataFrame(rows, columns=list(METRIC_COLUMNS))


CONTACT_COLUMNS = ("case", "law", "status", "first_contact_s", "contact_losses",
                   "peak_contact_force_N", "final_normal_force_N", "final_tangential_force_N",
                   "slip_m", "time_in_contact_s")
"""Columns of :func:`contact_table` (``contact.csv``), in order (:func:`contact_metrics`)."""


def contact_normal(env) -> np.ndarray | None:
    """The unit normal of an environment with a notion of contact (the direction of its
    force on the tip: a :class:`~stewart_pin.simulation.environment.Plane`'s ``normal``,
    ``-z`` or ``+z`` for a unilateral surface above or below), else ``None``."""
    normal = getattr(env, "normal", None)
    if normal is not None:
        return np.asarray(normal, float)
    side = getattr(env, "side", None)
    return None if side is None else np.array([0.0, 0.0, -1.0 if side == "above" else 1.0])


def columns_array(data: pd.DataFrame, names) -> np.ndarray:
    """The columns ``names`` of ``data`` as one float array, one column each (a column at a
    time: pandas' selection of a column list is slow in a Monte Carlo trial's loop)."""
    return np.column_stack([data[c].to_numpy(float) for c in names])


def contact_forces(data: pd.DataFrame, normal) -> tuple[np.ndarray, np.ndarray]:
    """``(Fn, Ft)`` per sample: the contact force along ``normal``, ``Fn = n^T f``, and the
    size of its tangential part ``|f - Fn n|`` (N), ``f`` the force of the ``Fe_*`` columns."""
    n = np.asarray(normal, float)
    f = columns_array(data, col.WRENCH[:3])
    fn = f @ n
    return fn, np.linalg.norm(f - np.outer(fn, n), axis=1)


def final_normal_force(data: pd.DataFrame, normal) -> float:
    """``Fn = n^T f`` at the last sample (N): :func:`contact_forces`' last normal force,
    from the last row alone."""
    return float(np.array([data[c].iat[-1] for c in col.WRENCH[:3]], float) @ np.asarray(normal, float))


def contact_metrics(result) -> dict:
    r"""The contact figures of one case, from its time series and its environment's normal
    :math:`n` (:func:`contact_normal`); the tip is in contact at a sample where
    :math:`F_n = n^T f > 0`.

    ``first_contact_s``
        The time of the first sample in contact (empty: never).
    ``contact_losses``
        How many times contact is lost after the first contact (a sample in contact followed
        by one out of it; empty: never in contact).
    ``peak_contact_force_N``
        ``max Fn`` over the run (N; empty unless the run ended ``ok``).
    ``final_normal_force_N``, ``final_tangential_force_N``
        ``Fn`` and ``|f - Fn n|`` at the last sample (N; empty unless the run ended ``ok``).
    ``slip_m``
        The tip's tangential travel while in contact, ``sum |P (p_{k+1} - p_k)|`` over the
        sample intervals in contact at both ends, ``P = I - n n^T`` (m).
    ``time_in_contact_s``
        The time spent in contact, each sample's state held to the next (s).

    Every figure is empty (NaN) where the environment has no notion of contact (the
    six-axis spring) or the run kept no sample; all but ``first_contact_s`` (a time that was
    reached) are empty for a run that did not end ``ok`` (its status says why), as in
    :func:`case_metrics`.
    """
    case, d = result.case, result.data
    nan = float("nan")
    row: dict[str, object] = {k: nan for k in CONTACT_COLUMNS}
    row.update(case=case.name, law=case.law, status=result.status)
    n = contact_normal(case.environment)
    if n is None or len(d) == 0:
        return row
    t = d[col.TIME].to_numpy(float)
    fn, ft = contact_forces(d, n)
    touching = fn > 0.0
    if touching.any():
        row["first_contact_s"] = float(t[np.argmax(touching)])
    if result.status != "ok":  # the figures of the whole run: empty for a run that stopped early
        return row
    if touching.any():
        row["contact_losses"] = int(np.sum(touching[:-1] & ~touching[1:]))
    row["peak_contact_force_N"] = float(max(0.0, fn.max()))
    row["final_normal_force_N"], row["final_tangential_force_N"] = float(fn[-1]), float(ft[-1])
    p = columns_array(d, col.POSE[:3])
    step = np.diff(p, axis=0)
    step = step - np.outer(step @ n, n)
    both = touching[:-1] & touching[1:]
    row["slip_m"] = float(np.linalg.norm(step[both], axis=1).sum())
    row["time_in_contact_s"] = float(np.sum(np.diff(t)[touching[:-1]]))
    return row


def contact_table(results: Iterable | Mapping) -> pd.DataFrame:
    """One row of :func:`contact_metrics` per case."""
    items = list(results.values()) if isinstance(results, Mapping) else list(results)
    return pd.DataFrame([contact_metrics(r) for r in items], columns=list(CONTACT_COLUMNS))
