"""Figures of a Monte Carlo study (matplotlib, Agg backend, PNG at 150 dpi).

* :func:`boxplots`: the main metrics (:data:`BOX_METRICS`) per law, one panel per metric,
  one box per law over the trials that ended ok (whiskers at p5 and p95, the points beyond
  drawn), the number of trials under each law's name;
* :func:`force_envelope`: per law, the p5-p95 band and the median of the contact force
  ``Fe_z`` over time (over the ok trials, from ``envelope.csv``), with the reference (Eq. 9,
  exact parameters) and the desired ``Fd_z``.

Forces are the environment's wrench on the tip (the simulator's sign convention). Each
function writes the file (creating its folder) and returns its path.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

from pathlib import Path  # noqa: E402
from typing import Iterable  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .plots import save_figure  # noqa: E402

RUN_OK = ("ok", "verdict_failed")
"""Statuses of a run that ended ok (as :data:`stewart_pin.montecarlo.RUN_OK`)."""

LAW_LABEL = {"eq9": "Eq. 9", "eq10": "Eq. 10", "eq13": "Eq. 13"}
LAW_COLOR = {"eq9": "tab:orange", "eq10": "tab:green", "eq13": "tab:blue"}
BOX_METRICS = (
    ("final_force_z_N", "final contact force Fe_z [N]"),
    ("force_overshoot_pct", "force overshoot [%]"),
    ("settling_time_s", "settling time (2 %) [s]"),
    ("ss_impedance_error", "final impedance error [N, N m]"),
    ("peak_leg_force_N", "peak leg force [N]"),
    ("rms_force_diff_to_reference_N", "RMS force difference to reference [N]"),
)


def boxplots(table: pd.DataFrame, laws: Iterable[str], path, title: str = "") -> Path:
    """Box plots of :data:`BOX_METRICS` per law (ok trials only) into ``path``."""
    laws = list(laws)
    fig, axes = plt.subplots(2, 3, figsize=(13.0, 7.5))
    for ax, (metric, label) in zip(axes.ravel(), BOX_METRICS):
        data, names = [], []
        for law in laws:
            d = table[(table["law"] == law) & table["status"].isin(RUN_OK)]
            v = d[metric].to_numpy(float)
            v = v[np.isfinite(v)]
            data.append(v if v.size else np.array([np.nan]))
            names.append(f"{LAW_LABEL.get(law, law)}\n(n={v.size})")
        box = ax.boxplot(data, whis=(5, 95), patch_artist=True, showfliers=True,
                         medianprops={"color": "black"},
                         flierprops={"markersize": 2, "alpha": 0.5})
        for patch, law in zip(box["boxes"], laws):
            patch.set_facecolor(LAW_COLOR.get(law, "tab:gray"))
            patch.set_alpha(0.5)
        ax.set_xticks(range(1, len(laws) + 1), names)
        ax.set_title(label, fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
    n = int(table["trial"].nunique()) if len(table) else 0
    fig.suptitle(f"Monte Carlo {title}: {n} trials (boxes p25-p75, whiskers p5-p95)".strip())
    return save_figure(fig, path)


def force_envelope(envelope: pd.DataFrame, laws: Iterable[str], path, reference=None,
                   Fd_z: float | None = None, title: str = "") -> Path:
    """The Fe_z envelope (p5-p95 band, median) per law, one panel per law, shared axes."""
    laws = list(laws)
    fig, axes = plt.subplots(1, len(laws), figsize=(4.8 * len(laws), 4.5), sharey=True,
                             squeeze=False)
    for ax, law in zip(axes[0], laws):
        e = envelope[envelope["law"] == law]
        color = LAW_COLOR.get(law, "tab:gray")
        n = int(e["n"].max()) if len(e) else 0
        if n:
            ax.fill_between(e["t"], e["p5"], e["p95"], color=color, alpha=0.3, linewidth=0,
                            label="p5-p95")
            ax.plot(e["t"], e["p50"], color=color, label="median")
        if reference is not None and len(reference):
            ax.plot(reference["t"], reference["Fe_z"], "k--", linewidth=0.9,
                    label="reference (Eq. 9, exact)")
        if Fd_z is not None:
            ax.axhline(Fd_z, color="gray", linestyle=":", linewidth=0.9, label="Fd_z")
        ax.set_title(f"{LAW_LABEL.get(law, law)} (n = {n} ok trials)")
        ax.set_xlabel("time t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[0][0].set_ylabel("contact force Fe_z [N]")
    fig.suptitle(f"Monte Carlo {title}: contact-force envelope".strip())
    return save_figure(fig, path)
