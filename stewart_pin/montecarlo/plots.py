"""Figures of a Monte Carlo study (matplotlib, PNG at 150 dpi).

* :func:`boxplots`: the main metrics (:data:`BOX_METRICS`) per law, one panel per metric,
  one box per law over the trials that ended ok (whiskers at p5 and p95, the points beyond
  drawn), the number of trials under each law's name; a law with fewer than
  :data:`FEW_TRIALS` values also has every value drawn as a point over its box (a box of
  five values hides that there are five);
* :func:`force_envelope`: per law, the p5-p95 band and the median of the contact force
  ``Fe_z`` over time (over the ok trials, from ``envelope.csv``), with the reference (Eq. 9,
  exact parameters) and the desired ``Fd_z``.

Forces are the environment's wrench on the tip (the simulator's sign convention). Each
function writes the file atomically (creating its folder) and returns its path. The
figures are made with Matplotlib's object interface (no pyplot, no backend switched), so
importing this module leaves a notebook's backend alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from stewart_pin.columns import FORCE_Z, TIME
from stewart_pin.control.registry import law_color, law_label
from stewart_pin.outputs.plots import DPI, save_figure  # noqa: F401 -- DPI: the resolution of these figures too

from .summaries import ENVELOPE
from .trial import RUN_OK

FEW_TRIALS = 20
"""Below this many values of a law, a box plot also draws every value as a point."""
BOX_METRICS = (
    ("final_force_z_N", "final contact force Fe_z [N]"),
    ("force_overshoot_pct", "force overshoot [%]"),
    ("settling_time_s", "settling time (2 %) [s]"),
    ("ss_impedance_error_N", "final impedance error, force part [N]"),
    ("peak_leg_force_N", "peak leg force [N]"),
    ("rms_force_diff_to_reference_N", "RMS force difference to reference [N]"),
)


def boxplots(table: pd.DataFrame, laws: Iterable[str], path, title: str = "") -> Path:
    """Box plots of :data:`BOX_METRICS` per law (ok trials only) into ``path``."""
    return _save(boxplot_figure(table, laws, title), path)


def boxplot_figure(table: pd.DataFrame, laws: Iterable[str], title: str = "") -> Figure:
    """The figure of :func:`boxplots`; the points of a law with few values are the line
    with ``gid = "trial-points"`` of its panel."""
    laws = list(laws)
    fig = Figure(figsize=(13.0, 7.5))
    axes = fig.subplots(2, 3)
    for ax, (metric, label) in zip(axes.ravel(), BOX_METRICS):
        data, names = [], []
        for law in laws:
            d = table[(table["law"] == law) & table["status"].isin(RUN_OK)]
            v = d[metric].to_numpy(float)
            v = v[np.isfinite(v)]
            data.append(v if v.size else np.array([np.nan]))
            names.append(f"{law_label(law)}\n(n={v.size})")
        box = ax.boxplot(data, whis=(5, 95), patch_artist=True, showfliers=True,
                         medianprops={"color": "black"},
                         flierprops={"markersize": 2, "alpha": 0.5})
        for patch, law in zip(box["boxes"], laws):
            patch.set_facecolor(law_color(law))
            patch.set_alpha(0.5)
        _few_points(ax, data, laws, box)
        ax.set_xticks(range(1, len(laws) + 1), names)
        ax.set_title(label, fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
    n = int(table["trial"].nunique()) if len(table) else 0
    counts = [int(((table["law"] == law) & table["status"].isin(RUN_OK)).sum()) for law in laws]
    few = (f"; points: every trial of a law with fewer than {FEW_TRIALS}"
           if any(0 < c < FEW_TRIALS for c in counts) else "")
    fig.suptitle(f"Monte Carlo {title}: {n} trials (boxes p25-p75, whiskers p5-p95{few})".strip())
    return fig


def _few_points(ax, data: list[np.ndarray], laws, box: dict) -> None:
    """Every value of a law with fewer than :data:`FEW_TRIALS`, spread a little sideways
    (its fliers hidden: they are among the points)."""
    for k, (values, law) in enumerate(zip(data, laws), start=1):
        values = values[np.isfinite(values)]
        if 0 < values.size < FEW_TRIALS:
            box["fliers"][k - 1].set_visible(False)
            spread = np.linspace(-0.12, 0.12, values.size) if values.size > 1 else np.zeros(1)
            ax.plot(k + spread, values, "o", color=law_color(law),
                    markeredgecolor="black", markersize=4, zorder=3, linestyle="none",
                    gid="trial-points")


def _save(fig: Figure, path) -> Path:
    """:func:`~stewart_pin.outputs.plots.save_figure`: laid out once, drawn once."""
    return save_figure(fig, path)


def force_envelope(envelope: pd.DataFrame, laws: Iterable[str], path, reference=None,
                   Fd_z: float | None = None, title: str = "") -> Path:
    """The Fe_z envelope (p5-p95 band, median) per law, one panel per law, shared axes."""
    laws = list(laws)
    fig = Figure(figsize=(4.8 * len(laws), 4.5))
    axes = fig.subplots(1, len(laws), sharey=True, squeeze=False)
    for ax, law in zip(axes[0], laws):
        e = envelope[envelope["law"] == law]
        color = law_color(law)
        n = int(e["n"].max()) if len(e) else 0
        if n:
            ax.fill_between(e[TIME], e[ENVELOPE[0]], e[ENVELOPE[2]], color=color, alpha=0.3,
                            linewidth=0, label="p5-p95")
            ax.plot(e[TIME], e[ENVELOPE[1]], color=color, label="median")
        if reference is not None and len(reference):
            ax.plot(reference[TIME], reference[FORCE_Z], "k--", linewidth=0.9,
                    label="reference (Eq. 9, exact)")
        if Fd_z is not None:
            ax.axhline(Fd_z, color="gray", linestyle=":", linewidth=0.9, label="Fd_z")
        ax.set_title(f"{law_label(law)} (n = {n} ok trials)")
        ax.set_xlabel("time t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[0][0].set_ylabel("contact force Fe_z [N]")
    fig.suptitle(f"Monte Carlo {title}: contact-force envelope".strip())
    return _save(fig, path)


def sobol_figure(table: pd.DataFrame, laws, path, title: str = ""):
    """``sobol.png``: per output (rows) and law (columns), bars of ``S1`` and ``ST`` per source
    with their confidence intervals; a panel whose indices could not be computed says why."""
    from .sobol import OUTPUTS

    names = list(dict.fromkeys(table["source"]))
    fig = Figure(figsize=(4.0 * len(laws) + 1.0, 3.2 * len(OUTPUTS) + 1.0))
    axes = fig.subplots(len(OUTPUTS), len(laws), squeeze=False, sharey="row")
    x = np.arange(len(names))
    for i, output in enumerate(OUTPUTS):
        for j, law in enumerate(laws):
            ax = axes[i][j]
            part = table[(table["law"] == law) & (table["output"] == output)].set_index("source").reindex(names)
            if part.empty or (part["status"] != "ok").any():
                why = part["status"].dropna().iloc[0] if not part.empty else "no trials"
                ax.text(0.5, 0.5, f"no indices:\n{why}", ha="center", va="center", transform=ax.transAxes,
                        wrap=True)
            else:
                ax.bar(x - 0.2, part["S1"], 0.4, yerr=part["S1_conf"], capsize=2, label="first order S1")
                ax.bar(x + 0.2, part["ST"], 0.4, yerr=part["ST_conf"], capsize=2, label="total ST")
                ax.axhline(0.0, color="0.5", lw=0.6)
            ax.set_xticks(x, names, rotation=60, ha="right", fontsize=7)
            ax.set_title(f"{law}: {output}", fontsize=9)
            if j == 0:
                ax.set_ylabel("share of the variance")
    axes[0][0].legend(fontsize=7, loc="upper left")
    if title:
        fig.suptitle(f"{title}: Sobol indices of the error sources (95 % intervals)", fontsize=10)
    return _save(fig, path)
