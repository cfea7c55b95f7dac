"""The paper's figures 3-6 from simulated cases (matplotlib, Agg backend, PNG at 150 dpi).

* :func:`fig3_motion`: tip ``z - z0`` (mm) against time, every case given;
* :func:`fig4_force`: the contact force ``Fe_z`` of every case, the desired ``Fd_z`` and
  the ideal impedance model's prediction (:func:`stewart_pin.metrics.impedance_model_prediction`);
* :func:`fig5_leg_force`: one leg's force under Eq. 13;
* :func:`fig6_stiffness`: the varying stiffness diagonal ``Kx_hat`` of Eq. 12.

Forces are the environment's wrench on the tip (the sign convention of the simulator), so
with the tip pushing up (``Fd_z = -500`` N) the curves are negative. Each function writes
the file (creating its folder) and returns its path.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

from pathlib import Path  # noqa: E402
from typing import Iterable, Mapping  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 150
FIGSIZE = (8.0, 5.0)
SYMLOG_SPAN = 10.0
"""Fig. 6 uses a symlog y scale when the values change sign and reach this many times Kx0."""

AXES = ("x", "y", "z", "rx", "ry", "rz")
_LAW_LABEL = {"eq9": "Eq. 9", "eq10": "Eq. 10", "eq13": "Eq. 13"}


def _as_list(results) -> list:
    if isinstance(results, Mapping):
        return list(results.values())
    if hasattr(results, "case") and hasattr(results, "data"):
        return [results]
    return list(results)


def _label(result) -> str:
    c = result.case
    text = f"{c.name} ({_LAW_LABEL.get(c.law, c.law)}, {c.params_name} params)"
    if result.status != "ok":
        text += f" [{result.status}]"
    return text


def save_figure(fig, path) -> Path:
    """Save a figure at the project's resolution, close it, return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _start_height(result) -> float:
    """``z0``: the first sample's z when the run starts at x0, else the environment's height."""
    if getattr(result.case, "x_start", None) is None and len(result.data):
        return float(result.data["z"].iloc[0])
    return float(np.atleast_1d(result.case.environment.xe)[2])


def fig3_motion(results: Iterable | Mapping, path, z0: float | None = None) -> Path:
    """Fig. 3: tip ``z - z0`` in mm against time for every case of ``results``.

    ``z0``: the operating point's height (m); by default each case's first sample (every run
    starts at rest at x0 unless the case gives ``x_start``).
    """
    fig, ax = plt.subplots(figsize=FIGSIZE)
    for r in _as_list(results):
        d = r.data
        ref = _start_height(r) if z0 is None else z0
        ax.plot(d["t"], (d["z"] - ref) * 1e3, label=_label(r))
    ax.set_title("Fig. 3 -- tip motion in contact")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("tip z - z0 [mm]")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="best", fontsize="small")
    return save_figure(fig, path)


def fig4_force(results: Iterable | Mapping, prediction_df, Fd_z: float, path) -> Path:
    """Fig. 4: ``Fe_z`` of every case, ``Fd_z`` as a horizontal line and the impedance-model
    prediction (a DataFrame with ``t`` and ``Fe_z``, or None) dashed."""
    fig, ax = plt.subplots(figsize=FIGSIZE)
    for r in _as_list(results):
        ax.plot(r.data["t"], r.data["Fe_z"], label=_label(r))
    if prediction_df is not None and len(prediction_df):
        ax.plot(prediction_df["t"], prediction_df["Fe_z"], "k--", lw=1.5,
                label="impedance-model prediction (Eq. 4)")
    ax.axhline(Fd_z, color="tab:gray", ls=":", lw=1.5, label=f"desired Fd_z = {Fd_z:g} N")
    ax.set_title(f"Fig. 4 -- contact force (Fd_z = {Fd_z:g} N)")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("contact force Fe_z [N]")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="best", fontsize="small")
    return save_figure(fig, path)


def fig5_leg_force(result, path, leg: int = 1, holding: float | None = None,
                   reference=None) -> Path:
    """Fig. 5: the force ``tau_leg`` (N) of one leg (1..6) under Eq. 13 against time.

    ``holding``: the force that holds the platform still at x0 (``tau0`` of that leg), drawn
    dotted when given; ``reference``: another CaseResult whose same leg is drawn thin, for
    comparison.
    """
    if not 1 <= int(leg) <= 6:
        raise ValueError("leg must be 1..6")
    col = f"tau{int(leg)}"
    fig, ax = plt.subplots(figsize=FIGSIZE)
    if reference is not None:
        ax.plot(reference.data["t"], reference.data[col], color="tab:gray", lw=1.0,
                label=_label(reference))
    ax.plot(result.data["t"], result.data[col], color="tab:red", lw=1.8, label=_label(result))
    if holding is not None:
        ax.axhline(float(holding), color="k", ls=":", lw=1.2,
                   label=f"holding force tau0 = {float(holding):.1f} N")
    law = _LAW_LABEL.get(result.case.law, result.case.law)
    ax.set_title(f"Fig. 5 -- force of leg {int(leg)} under {law}")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(f"leg force tau{int(leg)} [N]")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="best", fontsize="small")
    return save_figure(fig, path)


def fig6_stiffness(result, path) -> Path:
    """Fig. 6: the stiffness diagonal the law used (``Kx_hat`` of Eq. 12 under Eq. 13).

    ``Kx_z`` thick, the six components thin, the nominal ``Kx0`` (z) as a horizontal line.
    The y scale is symlog (linear within +/- Kx0) when the values and Kx0 change sign and
    reach :data:`SYMLOG_SPAN` times Kx0 in magnitude.
    """
    d = result.data
    kx0 = float(np.atleast_1d(result.case.impedance.Kx)[2])
    fig, ax = plt.subplots(figsize=FIGSIZE)
    for a in AXES:
        if a != "z":
            ax.plot(d["t"], d[f"Kx_{a}"], lw=0.9, alpha=0.8, label=f"Kx_{a}")
    ax.plot(d["t"], d["Kx_z"], color="k", lw=2.2, label="Kx_z")
    ax.axhline(kx0, color="tab:red", ls="--", lw=1.2, label=f"Kx0 = {kx0:g}")
    values = np.concatenate([d[[f"Kx_{a}" for a in AXES]].to_numpy(float).ravel(), [kx0]])
    values = values[np.isfinite(values)]
    if (values.size and kx0 != 0.0 and values.min() < 0.0 < values.max()
            and np.max(np.abs(values)) >= SYMLOG_SPAN * abs(kx0)):
        ax.set_yscale("symlog", linthresh=abs(kx0))
    comps = d[[f"Kx_{a}" for a in AXES]].to_numpy(float)
    if len(comps) and np.allclose(comps, comps[:, 2:3], rtol=1e-6, atol=1e-9 * max(abs(kx0), 1.0)):
        ax.text(0.02, 0.6, "all six components coincide", transform=ax.transAxes, fontsize="small")
    law = _LAW_LABEL.get(result.case.law, result.case.law)
    ax.set_title(f"Fig. 6 -- varying stiffness Kx_hat (Eq. 12) under {law}")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("stiffness [N/m; N m/rad]")
    ax.grid(True, alpha=0.4, which="both")
    ax.legend(loc="best", fontsize="small", ncol=2)
    return save_figure(fig, path)
