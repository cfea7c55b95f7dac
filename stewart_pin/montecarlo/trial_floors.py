r"""The floor of leg sensing per trial of a study of random tasks, and its figure.

Each trial of a study with ``[montecarlo.vary]`` tables draws its estimates
(:func:`~stewart_pin.montecarlo.streams.sample_trial`) and its task
(:func:`~stewart_pin.montecarlo.tasks.sample_tasks`); :func:`trial_floors` draws them again
and computes the trial's ``floor_pct``
(:func:`~stewart_pin.analysis.sensing_floor.floor_pct`): how far from the trial's own reference an
ideal law that senses only leg lengths settles with the trial's kinematic estimates (its
anchors and leg-length offsets),

.. math:: \mathrm{floor\_pct} = 100\, \frac{|F_e^{floor} - F_e^{ref}|}{|F_e^{ref}|},
          \qquad F_e^{floor} - F_e^{ref} \approx K_e K_x (K_x + K_e)^{-1} J_b^{-1}(l(x) + b - l_b(x)).

Where it exceeds :data:`~stewart_pin.robustness.findings.FORCE_TOLERANCE` (1 %), no
leg-sensing law can hold; the findings report the share of trials there and, per law, the
share that holds among the others (the trials a law is responsible for).
:func:`floor_figure` draws each law's distance to its reference against the floor.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from stewart_pin.analysis.sensing_floor import floor_pct
from stewart_pin.errors import StewartPinError
from stewart_pin.model.groups import apply_estimates

from .parsing import MonteCarloStudy, trial_cases
from .streams import sample_trial
from .tasks import sample_tasks

FLOOR = "floor_pct"
"""The column of a trial's floor (%)."""


def trial_floor(study: MonteCarloStudy, trial: int, sm) -> float:
    """Trial ``trial``'s ``floor_pct`` on the study's model ``sm`` (NaN where its estimates or
    its task cannot be drawn, or its environment is not the spring-damper)."""
    try:
        draw = sample_trial(study, trial)
        templates = trial_cases(study, sample_tasks(study.varies, study.seed, trial))
        case = dataclasses.replace(next(iter(templates.values())), params=draw.params)
        return floor_pct(case, sm, apply_estimates(sm, draw.params))
    except (StewartPinError, ValueError, np.linalg.LinAlgError):
        return float("nan")


def trial_floors(study: MonteCarloStudy, trials, sm=None) -> pd.DataFrame:
    """``trial`` and :data:`FLOOR` for each of ``trials``; ``sm``: the study's model
    (default: its ``[plant]``, loaded)."""
    sm = study.plant.load() if sm is None else sm
    trials = [int(t) for t in trials]
    return pd.DataFrame({"trial": trials, FLOOR: [trial_floor(study, t, sm) for t in trials]})


def floor_figure(trials: pd.DataFrame, path, tolerance_pct: float = 1.0, columns: int = 3) -> None:
    """``floor.png``: per law, each trial's ``final_to_reference_pct`` against its
    ``floor_pct`` (log axes; the trials that hold in green, the others red; the lines at
    ``tolerance_pct`` and the diagonal, where a law is as close as the floor allows; each
    panel's range reaches down to its law's closest trial, below the floors for a law that
    measures the pose)."""
    from matplotlib.figure import Figure

    from .plots import _save

    laws = list(dict.fromkeys(trials["law"]))
    rows = -(-len(laws) // columns)
    fig = Figure(figsize=(4.2 * columns, 3.8 * rows))
    axes = fig.subplots(rows, columns, squeeze=False).ravel()
    for ax in axes[len(laws):]:
        ax.set_visible(False)
    floor = trials[FLOOR].to_numpy(float)
    lo = max(np.nanmin(floor[floor > 0]) if np.any(floor > 0) else 1e-3, 1e-6) / 2.0
    for ax, law in zip(axes, laws):
        g = trials[trials["law"] == law]
        x, y = g[FLOOR].to_numpy(float), g["final_to_reference_pct"].to_numpy(float)
        shown = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
        ok = g["holds"].to_numpy(bool)
        ax.scatter(x[shown & ok], y[shown & ok], s=6, c="tab:green", label="holds")
        ax.scatter(x[shown & ~ok], y[shown & ~ok], s=10, c="tab:red", marker="x", label="fails")
        if not shown.any():
            ax.text(0.5, 0.5, "no run ended ok", ha="center", va="center", transform=ax.transAxes)
        top = max(np.nanmax(y[shown]) if shown.any() else 10.0, 10.0) * 2.0
        low = min(lo, np.min(y[shown]) / 2.0) if shown.any() else lo
        ax.plot([low, top], [low, top], color="0.5", lw=0.7, ls="--", label="= floor")
        ax.axvline(tolerance_pct, color="0.3", lw=0.7, ls=":")
        ax.axhline(tolerance_pct, color="0.3", lw=0.7, ls=":")
        ax.set(xscale="log", yscale="log", xlim=(low, top), ylim=(low, top),
               xlabel="floor of leg sensing [%]", ylabel="final wrench to reference [%]",
               title=f"{law}: {100.0 * ok.mean():.1f} % of {len(g)} hold")
        ax.legend(fontsize=6, loc="upper left")
    _save(fig, path)
