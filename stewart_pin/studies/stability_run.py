r"""The stability analysis of a study: every case's linearized loop, and a stability map.

:func:`analyse_stability` linearizes the closed loop of every case of a study
(:func:`~stewart_pin.analysis.stability.stability_tables`) and, with a ``[stability]``
section, sweeps one case over the controller's mass estimates and the gains of Eq. 12
(:func:`~stewart_pin.analysis.stability_map.stability_map`) and simulates some grid points to
check the linear verdict (:func:`~stewart_pin.analysis.stability_map.map_agreement`). It returns a
:class:`StabilityResult` and writes nothing: :mod:`stewart_pin.outputs.stability_report` writes
it (the tables, ``report.md``, the figure). The twin of :mod:`stewart_pin.studies.run` (a
study's simulations), in the studies stage because it reads a study's cases and groups.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from stewart_pin.studies.plugins import plugin_lines
from stewart_pin.studies.reader import DEFAULT_GROUP
from stewart_pin.studies.stability_settings import StabilitySettings, parse_stability_settings

SLOWEST_MODES = 3
"""How many of the slowest distinct modes of each case the report lists."""


def slowest_modes(poles, case: str, model: str, k: int = SLOWEST_MODES):
    """The ``k`` slowest distinct modes (largest real part) of one case and model: a
    DataFrame with ``case, model, s`` (text: ``a +/- bj``), ``real_per_s, imag_rad_per_s, wn_rad_per_s, zeta`` and
    ``count`` (how many poles, or conjugate pairs, share it: poles within 0.1 % of each
    other are one mode)."""
    sub = poles[(poles["case"] == case) & (poles["model"] == model)]
    modes: list[dict] = []
    for re, im, wn, zeta in sub[["real_per_s", "imag_rad_per_s", "wn_rad_per_s", "zeta"]].itertuples(index=False):
        size = max(1.0, math.hypot(re, im))
        if abs(im) <= 1e-7 * size:
            im = 0.0
        elif im < 0:
            continue  # the conjugate of a pole kept with im > 0
        for m in modes:
            if math.hypot(re - m["real_per_s"], im - m["imag_rad_per_s"]) <= 1e-3 * size:
                m["count"] += 1
                break
        else:
            modes.append({"case": case, "model": model, "real_per_s": re, "imag_rad_per_s": im, "wn_rad_per_s": wn,
                          "zeta": zeta, "count": 1})
    columns = ["case", "model", "s", "real_per_s", "imag_rad_per_s", "wn_rad_per_s", "zeta", "count"]
    if not modes:
        return pd.DataFrame(columns=columns)
    for m in modes:
        m["s"] = (f"{m['real_per_s']:.4g} +/- {m['imag_rad_per_s']:.4g}j" if m["imag_rad_per_s"] > 0
                  else f"{m['real_per_s']:.4g}")
    out = pd.DataFrame(modes)[columns].sort_values("real_per_s", ascending=False, kind="stable")
    return out.head(k).reset_index(drop=True)


def _estimate_ratios(case, actual) -> tuple[float, float]:
    """The case's mass estimates as the map's ratios to the plant's ``actual`` parameters."""
    p = case.params if case.params is not None else actual
    legs = (p.upper_leg_mass + p.lower_leg_mass) / (actual.upper_leg_mass + actual.lower_leg_mass)
    return float(p.platform_mass / actual.platform_mass), float(legs)


def _case_gains(case) -> tuple[float, float]:
    Fd = float(np.linalg.norm(case.Fd[:3]))
    return float(np.mean(case.gains.Gp) * Fd), float(np.mean(case.gains.GI) * Fd)


def _study_source(study) -> str:
    return str(study.path) if study.path is not None else str(study.resolved.get("source", "<study>"))


def _stage(progress, name: str, total: int) -> None:
    if progress is not None and hasattr(progress, "stage"):
        progress.stage(name, total)


def _update(progress):
    if progress is None:
        return None
    return progress.update if hasattr(progress, "update") else progress



@dataclass
class StabilityResult:
    """What :func:`analyse_stability` found; nothing of it is written yet.

    ``table``: one row per case (``stability.csv``); ``poles``: every pole
    (``poles.csv``); ``modes``: the slowest modes of each case; with a ``[stability]``
    section, ``settings``, ``grid`` (``stability_map.csv``), ``agreement``
    (``map_agreement.csv``) and the swept case's ``estimate`` (mass ratios), ``gains``
    (``Gp |Fd|``, ``GI |Fd|``) and control ``period`` (None when continuous).
    """

    study_name: str
    source: str
    model_path: str
    groups: dict
    table: pd.DataFrame
    poles: pd.DataFrame
    modes: pd.DataFrame
    settings: StabilitySettings | None = None
    grid: pd.DataFrame | None = None
    agreement: pd.DataFrame | None = None
    estimate: tuple[float, float] | None = None
    estimate_label: str = ""
    gains: tuple[float, float] | None = None
    period: float | None = None
    equilibria: list = field(default_factory=list)
    """Per case: its equilibrium pose and wrench (:func:`~stewart_pin.analysis.stability.stability_tables`)."""
    overrides: list = field(default_factory=list)
    """The settings applied over the file's (``--set``, then a sweep point's), as ``KEY=VALUE``."""
    sweep_point: dict | None = None
    """The sweep point read (``index``, ``folder``, ``settings``), None for an ordinary study."""
    plugins: list = field(default_factory=list)
    """One line per case whose law is one's own (:func:`~stewart_pin.studies.plugins.plugin_lines`)."""
    signals: str = ""
    """What the linear loops include of the study's sensing and actuation and what they leave
    out (:func:`~stewart_pin.analysis.stability.signal_states_text`); empty when none is on."""


def _groups(study) -> dict:
    groups: dict = {}
    for c in study.cases:
        groups.setdefault(study.groups.get(c.name, DEFAULT_GROUP), []).append(c.name)
    return groups


def _modes(table: pd.DataFrame, poles: pd.DataFrame) -> pd.DataFrame:
    modes = [slowest_modes(poles, row["case"], row["model"]) for _, row in table.iterrows()
             if row["model"] in ("continuous", "discrete")]
    return pd.concat(modes, ignore_index=True) if modes else pd.DataFrame()


def analyse_stability(study, sm, settings: StabilitySettings | None = None,
                      progress=None) -> StabilityResult:
    """Linearize every case of ``study`` on the actual model ``sm`` and, with ``settings``
    (default: the study's ``[stability]`` section), sweep the map and simulate some of its
    points (:func:`analyse_cases` then :func:`analyse_map`). ``progress``: as in
    :func:`write_stability_report`."""
    result = analyse_cases(study, sm, progress)
    if settings is None:
        settings = parse_stability_settings(study.extensions.get("stability"), study,
                                            result.source)
    if settings is not None:
        analyse_map(result, study, sm, settings, progress)
    return result


def analyse_cases(study, sm, progress=None) -> StabilityResult:
    """The stability table, the poles and the slowest modes of every case."""
    from stewart_pin.analysis.stability import signal_states_text, stability_tables
    from stewart_pin.model.loading import default_urdf_path

    update = _update(progress)
    _stage(progress, "cases", len(study.cases))
    equilibria: list = []
    table, poles = stability_tables(study.cases, sm, equilibria)
    if update is not None:
        update(len(study.cases))
    table.insert(3, "group", [study.groups.get(n, DEFAULT_GROUP) for n in table["case"]])
    if "reason" in table:
        table["reason"] = table["reason"].fillna("")
    model_path = getattr(sm, "urdf_path", None) or default_urdf_path()
    resolved = getattr(study, "resolved", {}) or {}
    return StabilityResult(study.name, _study_source(study), str(model_path), _groups(study),
                           table, poles, _modes(table, poles), equilibria=equilibria,
                           overrides=list(resolved.get("overrides", [])),
                           sweep_point=resolved.get("sweep_point"),
                           plugins=plugin_lines(study.cases, stability=True),
                           signals=next((t for t in map(signal_states_text, study.cases) if t), ""))


def analyse_map(result: StabilityResult, study, sm, settings: StabilitySettings,
                progress=None) -> StabilityResult:
    """Sweep the map of ``settings`` and check some points by simulation, into ``result``."""
    from stewart_pin.analysis.stability_map import map_agreement, plant_parameters, stability_map
    from stewart_pin.simulation.case import samples_per_period

    update = _update(progress)
    case = study.case(settings.case)
    _stage(progress, "map", settings.grid_size)
    grid = stability_map(case, sm, settings.platform_mass_ratio, settings.leg_mass_ratio,
                         settings.gp_times_fd, settings.gi_times_fd, progress=update,
                         anchor_error_std=settings.anchor_error_std, anchor_seed=settings.anchor_seed)
    _stage(progress, "simulate", settings.simulated)
    agreement = map_agreement(case, sm, grid, settings.simulated, settings.seed,
                              settings.sim_duration, progress=update, anchor_seed=settings.anchor_seed)
    result.settings, result.grid, result.agreement = settings, grid, agreement
    result.estimate, result.gains = _estimate_ratios(case, plant_parameters(sm)), _case_gains(case)
    result.estimate_label = ("Table 1 estimate" if case.params_name.lower() == "table1"
                             else f"estimate {case.params_name!r}")
    result.period = None if case.control_rate is None else case.dt * samples_per_period(case)
    return result
