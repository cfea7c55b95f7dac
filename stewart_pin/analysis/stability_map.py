r"""Stability maps: one case's linear verdict over a grid of mass estimates and gains.

:func:`stability_map` sweeps a case over the controller's platform and leg mass estimates
(ratios to the plant's) and Eq. 12's gains ``Gp |Fd|``, ``GI |Fd|``, each point's verdict from
its linearized loop (:class:`~stewart_pin.analysis.stability.ClosedLoop`, one equilibrium per
estimate and :class:`~stewart_pin.analysis.stability.GainSweep` over its gains), optionally
with drawn anchor errors; :func:`map_agreement` simulates some of its points with the
nonlinear plant and says where the simulation agrees with the linear verdict
(:func:`simulated_outcome`).
"""

from __future__ import annotations

import numpy as np

from stewart_pin import columns as col
from stewart_pin.analysis.stability import ClosedLoop, GainSweep, stability_row
from stewart_pin.control.registry import needs_gains
from stewart_pin.control.varying_stiffness import Eq13VaryingStiffnessLaw
from stewart_pin.errors import StewartPinError
from stewart_pin.model.loading import StewartModel
from stewart_pin.simulation.case import Case


def map_point_case(case: Case, platform_ratio: float, leg_ratio: float, gp_times_fd: float,
                   gi_times_fd: float, anchor_error_std: float = 0.0, anchor_seed: int = 0,
                   actual=None) -> Case:
    """The Eq. 13 case at one point of a stability map: the controller's platform mass
    ``= platform_ratio x actual`` and both leg masses ``= leg_ratio x actual`` (the rest of
    its parameter set as in the case), ``Gp = gp_times_fd / |Fd|``, ``GI = gi_times_fd / |Fd|``,
    and its base and platform anchors off by ``anchor_error_std`` (m) times the fixed draw
    of ``anchor_seed`` (:func:`~stewart_pin.model.parameters.with_anchor_errors`; 0: as in the case).
    ``actual``: the plant's parameters (:func:`plant_parameters`; default the paper's ``ACTUAL``)."""
    import dataclasses

    from stewart_pin.model.parameters import ACTUAL, StewartParameters, with_anchor_errors

    if case.gains is None:
        raise StewartPinError(f"case {case.name}: a stability-map point needs Eq. 13's gains")
    actual = ACTUAL if actual is None else actual
    Fd_norm = float(np.linalg.norm(case.Fd[:3]))
    base = case.params if case.params is not None else actual
    if not isinstance(base, StewartParameters):
        raise StewartPinError(f"case {case.name}: a stability map needs a plant made of parameters "
                              "(its estimate ratios are of StewartParameters masses)")
    params = base.replace(platform_mass=actual.platform_mass * platform_ratio,
                          upper_leg_mass=actual.upper_leg_mass * leg_ratio,
                          lower_leg_mass=actual.lower_leg_mass * leg_ratio)
    params = with_anchor_errors(params, anchor_error_std, anchor_seed)
    gains = dataclasses.replace(case.gains, Gp=np.full(6, gp_times_fd / Fd_norm),
                                GI=np.full(6, gi_times_fd / Fd_norm))
    name = f"ratios {platform_ratio:g} {leg_ratio:g}"
    if anchor_error_std:
        name += f" anchors {anchor_error_std:g} m"
    return dataclasses.replace(case, params=params, gains=gains, params_name=name)


def plant_parameters(sm: StewartModel):
    """The parameters the plant ``sm`` is made of, which a stability map's mass ratios
    multiply; a plant without known parameters (a URDF from elsewhere) is a one-line
    :class:`StewartPinError`."""
    if sm.parameters is None:
        raise StewartPinError(f"{sm.urdf_path}: the stability map scales the plant's masses, and "
                              "this URDF's parameters are not known (give the plant as [plant] parameters)")
    return sm.parameters


def stability_map(case: Case, sm: StewartModel, platform_ratios, leg_ratios, gp_times_fd,
                  gi_times_fd, progress=None, anchor_error_std=(0.0,), anchor_seed: int = 0):
    """The stability map of an Eq. 13 case over anchor errors, estimate ratios and gains.

    Each grid point is the case with the controller's platform mass ``= ratio x actual``
    and both leg masses ``= leg ratio x actual`` (the rest of its parameter set as in the
    case), ``Gp = gp_times_fd / |Fd|``, ``GI = gi_times_fd / |Fd|``, and its anchors off by
    each ``anchor_error_std`` (m) times one fixed seeded draw (:func:`map_point_case`).
    Returns a DataFrame, one row per point: the anchor-error size, the ratios and gains,
    the verdict of the loop as simulated (discrete if sampled) and of the continuous loop,
    and ``reason`` when a point has no verdict: ``no equilibrium within reach: ...`` where
    its equilibrium leaves a leg's stroke or a universal joint's limits (such a point is
    never stable), or the solver's failure. A reading with an integral on every
    axis is swept with one equilibrium per estimate (:class:`GainSweep`), any other
    point by point. ``progress(n)`` is called after each estimate with its number of points.
    """
    import pandas as pd

    if not needs_gains(case.law):
        raise StewartPinError(f"case {case.name}: the stability map sweeps Eq. 13's gains")
    plant_parameters(sm)
    gains = [(gp, gi) for gp in gp_times_fd for gi in gi_times_fd]
    rows = []
    for std in anchor_error_std:
        for pr in platform_ratios:
            for lr in leg_ratios:
                point = {"anchor_error_std": std, "platform_mass_ratio": pr, "leg_mass_ratio": lr}
                rows += _estimate_rows(case, sm, point, gains, anchor_seed)
                if progress is not None:
                    progress(len(gains))
    return pd.DataFrame(rows)


def _estimate_rows(case: Case, sm: StewartModel, point: dict, gains, anchor_seed: int) -> list[dict]:
    """The map's rows of one estimate (anchor size and mass ratios) for every gain pair."""
    Fd_norm = float(np.linalg.norm(case.Fd[:3]))
    at = (point["platform_mass_ratio"], point["leg_mass_ratio"])
    std = point["anchor_error_std"]

    def point_case(gp, gi):
        return map_point_case(case, *at, gp, gi, std, anchor_seed, plant_parameters(sm))

    nonzero = [g for g in gains if g[1] != 0.0]
    sweep, reason, every_axis = None, "", True
    try:
        loop = ClosedLoop(point_case(*(nonzero or gains)[0]), sm)
        every_axis = (isinstance(loop.law, Eq13VaryingStiffnessLaw)
                      and len(loop.law.integrated_axes) == 6)
        sweep = GainSweep(loop) if every_axis else None
    except StewartPinError as err:
        reason = str(err)
    rows = []
    for gp, gi in gains:
        row = {**point, "gp_times_fd": gp, "gi_times_fd": gi, "Gp": gp / Fd_norm, "GI": gi / Fd_norm}
        try:
            if sweep is None and every_axis and gi != 0.0:
                raise StewartPinError(reason)
            if sweep is None or gi == 0.0:
                cont, disc = ClosedLoop(point_case(gp, gi), sm).linearize().verdicts()
            else:
                cont, disc = sweep.verdicts(gp / Fd_norm, gi / Fd_norm)
            r = stability_row(case, cont, disc)
            row.update({k: r[k] for k in ("model", "max_real_pole_per_s", "min_damping_ratio",
                                          "stable", "max_real_pole_continuous_per_s",
                                          "stable_continuous")}, reason="")
        except StewartPinError as err:
            row.update(model="none", max_real_pole_per_s=np.nan, min_damping_ratio=np.nan,
                       stable=False, max_real_pole_continuous_per_s=np.nan,
                       stable_continuous=False, reason=str(err))
        rows.append(row)
    return rows


SETTLED_MOTION = 1e-4
"""A run has settled when its tip pose stays within this (m, and rad for the rotation) of
its final value by the metrics' one rule (:func:`stewart_pin.analysis.metrics.settling`)."""


def simulated_outcome(case: Case, sm: StewartModel) -> tuple[bool, str]:
    """Run the case (the nonlinear closed loop from its start) and say whether it settled:
    ended ok and the tip pose held within :data:`SETTLED_MOTION` of its final value over
    the last 20 % of the run (and 0.1 s)."""
    from stewart_pin.analysis.metrics import settle_hold, settling
    from stewart_pin.simulation.dispatch import run_case

    r = run_case(case, sm)
    if r.status != "ok":
        return False, r.reason
    t = r.data[col.TIME].to_numpy()
    settled, _ = settling(t, r.data[col.POSE].to_numpy(), SETTLED_MOTION)
    if not settled:
        return False, (f"still moving: the tip pose left a {SETTLED_MOTION:g} band of its final "
                       f"value during the last {settle_hold(t):g} s")
    return True, ""


def map_agreement(case: Case, sm: StewartModel, grid, n: int, seed: int = 0,
                  duration: float | None = None, progress=None, anchor_seed: int = 0):
    """Simulate ``n`` points of a stability map (drawn without replacement, seeded) and
    compare: linear verdict ``stable`` against the simulation ``settled``. ``anchor_seed``:
    the map's draw of anchor errors (:func:`map_point_case`)."""
    import dataclasses

    rng = np.random.default_rng(seed)
    picks = np.sort(rng.choice(len(grid), size=min(n, len(grid)), replace=False))
    out = grid.iloc[picks].copy()
    settled, why = [], []
    for _, row in out.iterrows():
        c = map_point_case(case, row.platform_mass_ratio, row.leg_mass_ratio, row.gp_times_fd,
                           row.gi_times_fd, float(row.get("anchor_error_std", 0.0)), anchor_seed,
                           plant_parameters(sm))
        c = dataclasses.replace(c, duration=case.duration if duration is None else duration)
        ok, reason = simulated_outcome(c, sm)
        settled.append(ok)
        why.append(reason)
        if progress is not None:
            progress(1)
    out["simulation_settled"] = settled
    out["simulation_reason"] = why
    out["agree"] = out["stable"].astype(bool) == out["simulation_settled"]
    return out
