"""The paper's figures 3-6 and the figure of claim (f), from simulated cases.

Each function draws into ``ax`` (a Matplotlib Axes, or a sequence of them where it draws
several panels) or, by default, into a new :class:`matplotlib.figure.Figure`, and returns
the Figure: in a notebook it shows inline, and :func:`save_figure` writes it (PNG at 150
dpi, atomically). The module never selects a Matplotlib backend and never uses pyplot's
global state, so importing it changes nothing in a notebook.

* :func:`fig3_motion`: tip ``z - z0`` (mm) against time, every case given;
* :func:`fig4_force`: the contact force ``Fe_z`` of every case, the desired ``Fd_z``, the
  steady force Eq. 4 predicts, ``Ke (Kx + Ke)^-1 Fd``, and the ideal impedance model's
  response (:func:`stewart_pin.analysis.metrics.impedance_model_prediction`);
* :func:`fig5_leg_force`: the six leg forces under Eq. 13 (one leg if asked);
* :func:`fig6_stiffness`: the varying stiffness diagonal ``Kx_hat`` of Eq. 12, on two
  linear panels (the whole range, and a band about ``Kx0``), its sign changes marked;
* :func:`fig_claim_f`: claim (f), the RMS force difference to the reference against
  ``|Fd|`` for ``Gp`` scaled as ``1/|Fd|`` and for fixed gains;
* :func:`fig_contact`: the normal and tangential contact force, and contact, against time,
  every case whose environment has a notion of contact (a plane, a unilateral surface).

Titles: each function takes ``name``, the title's first words: by default the paper's
figure number (``"Fig. 3"``: ``stewart-pin paper``); a study's own figures are titled by
its name (:func:`stewart_pin.outputs.report.write_figures`).

Forces are the environment's wrench on the tip (the simulator's sign convention): with the
tip pushing up (``Fd_z = -500`` N) the curves are negative, where the paper plots +500 N.
Curves that coincide are drawn with distinct line styles and markers, and the legend says
which coincide.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from stewart_pin import columns as col
from stewart_pin.analysis.metrics import contact_forces, contact_normal, impedance_model_steady_force
from stewart_pin.columns import AXES
from stewart_pin.control.registry import law_label
from stewart_pin.outputs.export import atomic_write

DPI = 150
FIGSIZE = (8.0, 5.0)
STYLES = (("-", None, 2.6), ("--", None, 2.0), ("-.", "o", 1.6), (":", "s", 1.8),
          ("-", "^", 1.0), ("--", "v", 1.0), ("-.", "D", 1.0), (":", "x", 1.2))
"""Line style, marker and width per curve, in order: coinciding curves stay visible."""
COINCIDE = 0.01
"""Two curves coincide (to the eye) when they differ by less than this fraction of their range."""
FIG4_SIZE = (10.0, 6.5)
"""Fig. 4's size (in): room for its legend below the axes."""
FIG6_ZOOM = 0.1
"""Fig. 6's lower panel shows the first ``FIG6_ZOOM`` of the run, where the transient is."""


def _as_list(results) -> list:
    if isinstance(results, Mapping):
        return list(results.values())
    if hasattr(results, "case") and hasattr(results, "data"):
        return [results]
    return list(results)


def _label(result) -> str:
    c = result.case
    text = f"{c.name} ({law_label(c.law)}, {c.params_name} params)"
    if result.status != "ok":
        text += f" [{result.status}]"
    return text


def _axes(ax, n: int = 1, sharex: bool = True):
    """``(fig, [axes])``: the given axes, or a new Figure with ``n`` stacked panels."""
    if ax is None:
        fig = Figure(figsize=(FIGSIZE[0], FIGSIZE[1] * (1.0 if n == 1 else 0.75 * n)))
        return fig, list(fig.subplots(n, 1, sharex=sharex, squeeze=False)[:, 0])
    axes = list(ax) if isinstance(ax, Sequence) or isinstance(ax, np.ndarray) else [ax]
    return axes[0].figure, axes


def save_figure(fig: Figure, path) -> Path:
    """Save ``fig`` at the project's resolution (PNG, atomically); return the path.

    The figure is laid out once (``tight_layout``) and left without a layout engine, so
    that ``savefig`` draws it once: with one, even the placeholder ``tight_layout`` leaves,
    it first draws the whole figure without rendering it.
    """
    with warnings.catch_warnings():  # extreme values: the layout is kept as it is
        warnings.filterwarnings("ignore", "Tight layout not applied", UserWarning)
        fig.tight_layout()
    fig.set_layout_engine(None)
    return atomic_write(Path(path), lambda tmp: fig.savefig(tmp, dpi=DPI, format="png"))


def _coincidences(curves: list[tuple[str, np.ndarray, np.ndarray]]) -> dict[int, str]:
    """For each curve that coincides with an earlier one, the earlier one's name."""
    found: dict[int, str] = {}
    for i, (_, ti, yi) in enumerate(curves):
        for j in range(i):
            _, tj, yj = curves[j]
            if len(ti) != len(tj) or len(ti) == 0 or not np.array_equal(ti, tj):
                continue
            span = max(np.ptp(yi), np.ptp(yj), 1e-300)
            if np.nanmax(np.abs(yi - yj)) <= COINCIDE * span:
                found[i] = curves[j][0]
                break
    return found


def _plot_curves(ax, curves) -> None:
    """Draw ``(label, t, y)`` curves with distinct styles; mark coinciding ones."""
    same = _coincidences(curves)
    for i, (label, t, y) in enumerate(curves):
        ls, marker, lw = STYLES[i % len(STYLES)]
        every = max(1, len(t) // 12)
        if i in same:
            label = f"{label} -- coincides with {same[i].split(' (')[0]}"
        ax.plot(t, y, ls=ls, marker=marker, markevery=every, lw=lw, ms=5, label=label, zorder=3 + i)


def _start_height(result) -> float:
    """``z0``: the first sample's z when the run starts at x0, else the environment's height."""
    if getattr(result.case, "x_start", None) is None and len(result.data):
        return float(result.data[col.Z].iloc[0])
    return float(np.atleast_1d(result.case.environment.xe)[2])


def _finish(ax, title: str, xlabel: str, ylabel: str, ncol: int = 1) -> None:
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.4)
    ax.legend(loc="best", fontsize="small", ncol=ncol)


def fig3_motion(results: Iterable | Mapping, z0: float | None = None, ax=None,
                name: str = "Fig. 3") -> Figure:
    """Fig. 3: tip ``z - z0`` in mm against time for every case of ``results``.

    ``z0``: the operating point's height (m); by default each case's first sample (every run
    starts at rest at x0 unless the case gives ``x_start``).
    """
    fig, (ax,) = _axes(ax)
    curves = []
    for r in _as_list(results):
        ref = _start_height(r) if z0 is None else z0
        curves.append((_label(r), r.data[col.TIME].to_numpy(), (r.data[col.Z].to_numpy() - ref) * 1e3))
    _plot_curves(ax, curves)
    _finish(ax, f"{name} -- tip motion in contact", "time t [s]", "tip z - z0 [mm]")
    return fig


def steady_contact_force(case) -> float:
    """The steady contact force Eq. 4 predicts along z, ``Ke (Kx + Ke)^-1 Fd_z``:
    :func:`stewart_pin.analysis.metrics.impedance_model_steady_force`."""
    return impedance_model_steady_force(case)


def fig4_force(results: Iterable | Mapping, prediction_df, Fd_z: float,
               steady: float | None = None, ax=None, name: str = "Fig. 4",
               note: str | None = None) -> Figure:
    """Fig. 4: ``Fe_z`` of every case, ``Fd_z`` and the steady force ``steady`` (Eq. 4,
    :func:`steady_contact_force`) as horizontal lines, and the impedance-model response
    (a DataFrame with ``t_s`` and ``Fe_z_N``, or None) thin dashed on top. The legend sits
    below the axes, off the curves (a new Figure is made :data:`FIG4_SIZE` for it).
    ``note``: a line written in the axes (why the exact response is not drawn)."""
    new = ax is None
    fig, (ax,) = _axes(ax)
    if new:
        fig.set_size_inches(*FIG4_SIZE)
    curves = [(_label(r), r.data[col.TIME].to_numpy(), r.data[col.FORCE_Z].to_numpy())
              for r in _as_list(results)]
    _plot_curves(ax, curves)
    if prediction_df is not None and len(prediction_df):
        model = ("impedance model (Eq. 4), exact response", prediction_df[col.TIME].to_numpy(),
                 prediction_df[col.FORCE_Z].to_numpy())
        same = _coincidences(curves + [model]).get(len(curves))
        ax.plot(model[1], model[2], color="k", ls=(0, (4, 3)), lw=1.0, zorder=20,
                label=model[0] + (f" -- coincides with {same.split(' (')[0]}" if same else ""))
    ax.axhline(Fd_z, color="tab:gray", ls=":", lw=1.5, label=f"desired Fd_z = {Fd_z:g} N")
    if steady is not None:
        ax.axhline(steady, color="tab:green", ls="-.", lw=1.2,
                   label=f"steady force Ke (Kx + Ke)^-1 Fd = {steady:.1f} N")
    if note:
        ax.text(0.01, 0.02, note, transform=ax.transAxes, fontsize="small", va="bottom",
                ha="left", wrap=True)
    _finish(ax, f"{name} -- contact force (Fd_z = {Fd_z:g} N)", "time t [s]",
            "Fe_z [N]: the environment's force on the tip (paper: its magnitude)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize="small")  # off the data
    return fig


def fig5_leg_force(result, legs: Iterable[int] = range(1, 7), holding=None,
                   reference=None, ax=None, name: str = "Fig. 5") -> Figure:
    """Fig. 5: the leg forces ``tau_k`` (N) under Eq. 13 against time, legs ``legs``
    (default all six; by symmetry of the paper's cases they coincide, which the legend
    says). ``holding``: the holding forces at x0 (a number or one per leg), dotted;
    ``reference``: another CaseResult whose same legs are drawn thin grey. The y axis
    starts at 0 (leg forces here are compressive-positive and do not change sign)."""
    legs = [int(k) for k in legs]
    if not legs or any(not 1 <= k <= 6 for k in legs):
        raise ValueError("legs must be among 1..6")
    fig, (ax,) = _axes(ax)
    if reference is not None:
        for k in legs:
            ax.plot(reference.data[col.TIME], reference.data[col.LEG_FORCES[k - 1]], color="tab:gray", lw=0.8,
                    label=f"{_label(reference)}" if k == legs[0] else None)
    _plot_curves(ax, [(f"leg {k}", result.data[col.TIME].to_numpy(),
                       result.data[col.LEG_FORCES[k - 1]].to_numpy())
                      for k in legs])
    if holding is not None:
        for k, h in zip(legs, np.broadcast_to(np.asarray(holding, float), (len(legs),))):
            ax.axhline(float(h), color="k", ls=":", lw=1.0,
                       label=f"holding force tau0 = {float(h):.1f} N" if k == legs[0] else None)
    values = result.data[[col.LEG_FORCES[k - 1] for k in legs]].to_numpy(float)
    if values.size and np.nanmin(values) >= 0.0:
        ax.set_ylim(bottom=0.0)
    elif values.size and np.nanmax(values) <= 0.0:
        ax.set_ylim(top=0.0)
    law = law_label(result.case.law)
    _finish(ax, f"{name} -- leg forces under {law} ({result.case.name})", "time t [s]",
            "leg force tau_k [N]")
    return fig


def _sign_changes(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times where ``y`` changes sign (linear interpolation between samples)."""
    s = np.sign(y)
    idx = np.flatnonzero(s[1:] * s[:-1] < 0)
    return t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])


def _negative_spans(t: np.ndarray, y: np.ndarray, crossings: np.ndarray) -> list[tuple[float, float]]:
    """The time intervals where ``y < 0`` (each sample's value held to the next crossing)."""
    edges = np.concatenate([[t[0]], crossings, [t[-1]]]) if len(t) else np.zeros(0)
    spans = []
    for a, b in zip(edges[:-1], edges[1:]):
        mid = y[min(np.searchsorted(t, 0.5 * (a + b)), len(y) - 1)]
        if mid < 0:
            spans.append((float(a), float(b)))
    return spans


def _negative_words(t: np.ndarray, spans: list[tuple[float, float]]) -> str:
    """Where ``Kx_z < 0``, in words: throughout the run, or during which intervals."""
    if not spans:
        return "Kx_z >= 0 throughout the run"
    if len(spans) == 1 and len(t) and spans[0] == (float(t[0]), float(t[-1])):
        return f"Kx_z < 0 throughout the run ({t[0]:.3f} to {t[-1]:.3f} s)"
    total = sum(hi - lo for lo, hi in spans)
    listed = ", ".join(f"[{lo:.3f}, {hi:.3f}] s" for lo, hi in spans[:3])
    more = f" and {len(spans) - 3} more" if len(spans) > 3 else ""
    return f"Kx_z < 0 during {listed}{more} ({total:.3f} s of {t[-1] - t[0]:.3f} s)"


def fig6_stiffness(result, ax=None, name: str = "Fig. 6") -> Figure:
    """Fig. 6: the stiffness diagonal the law used (``Kx_hat`` of Eq. 12 under Eq. 13).

    Two linear panels (``ax``: two Axes, or a new Figure): the whole run, where a large
    negative excursion reads at its true size, and its first :data:`FIG6_ZOOM`, where the
    transient is. ``Kx_z`` thick, the other components thin (or one curve, said so, when
    all six coincide), ``Kx0`` dashed, zero solid; where ``Kx_z < 0`` is shaded, its sign
    changes are marked with vertical lines, and the top panel's legend, below it, states
    both in words (throughout the run, or during which intervals).
    """
    d = result.data
    kx0 = float(result.case.impedance.Kx[2])
    fig, axes = _axes(ax, n=2, sharex=False)
    t, kz = d[col.TIME].to_numpy(), d[col.STIFFNESS_Z].to_numpy(float)
    comps = d[col.STIFFNESS].to_numpy(float)
    coincide = len(comps) > 0 and np.allclose(comps, comps[:, 2:3], rtol=1e-6,
                                              atol=1e-9 * max(abs(kx0), 1.0))
    crossings = _sign_changes(t, kz)
    spans = _negative_spans(t, kz, crossings)
    for i, a in enumerate(axes[:2]):
        if not coincide:
            for name, column in zip(AXES, col.STIFFNESS):
                if name != "z":
                    a.plot(t, d[column], lw=0.9, alpha=0.8, label=f"Kx_{name}")
        a.plot(t, kz, color="k", lw=2.2,
               label="Kx_z (all six components coincide)" if coincide else "Kx_z")
        a.axhline(kx0, color="tab:red", ls="--", lw=1.2, label=f"Kx0 = {kx0:g}")
        a.axhline(0.0, color="0.3", lw=0.8)
        for j, (lo, hi) in enumerate(spans):
            a.axvspan(lo, hi, color="tab:purple", alpha=0.08,
                      label="Kx_z < 0" if j == 0 and i == 0 else None)
        for j, tc in enumerate(crossings):
            a.axvline(tc, color="tab:purple", ls=":", lw=1.2,
                      label="Kx_z changes sign" if j == 0 and i == 0 else None)
        a.grid(True, alpha=0.4)
        a.set_ylabel("stiffness [N/m; N m/rad]")
    words = _negative_words(t, spans)
    if len(kz):
        words += f"; min Kx_z = {np.nanmin(kz):.3g} = {np.nanmin(kz) / kx0:.3g} Kx0"
    if len(axes) > 1 and len(t) > 1:
        end = t[0] + FIG6_ZOOM * (t[-1] - t[0])
        axes[1].set_xlim(t[0], end)
        window = kz[t <= end]
        lo, hi = min(np.nanmin(window), 0.0, kx0), max(np.nanmax(window), 0.0, kx0)
        pad = 0.05 * (hi - lo if hi > lo else 1.0)
        axes[1].set_ylim(lo - pad, hi + pad)
        axes[1].set_title(f"the first {FIG6_ZOOM:.0%} of the run", fontsize="small")
    law = law_label(result.case.law)
    axes[0].set_title(f"{name} -- varying stiffness Kx_hat (Eq. 12) under {law}, whole run")
    for a in axes[:2]:
        a.set_xlabel("time t [s]")
    # below the top panel, off the curves, the words as its title
    axes[0].legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize="small", ncol=3,
                   title=words, title_fontsize="small")
    return fig


def fig_claim_f(points, ax=None) -> Figure:
    """Claim (f): the RMS ``Fe_z`` difference to the reference of the same force, in % of
    ``|Fd|``, against ``|Fd|`` (N), for Eq. 13 with ``Gp`` scaled as ``1/|Fd|`` and with the
    fixed gains. ``points``: rows with ``Fd_abs``, ``variant`` (``"scaled"``/``"fixed"``),
    ``rms_pct`` (NaN where the run failed) and, for a failed run, ``rms_pct_before_failure``
    and ``failed_at_s`` (:func:`stewart_pin.outputs.claims.claim_f_points`).

    A failed run is drawn as a red cross at its RMS until it stopped, labelled with the
    time it stopped; one without even that value, as a red cross on the top edge labelled
    "no value": never at 0 %, which would read as a perfect score. The y axis is
    logarithmic when every value drawn is positive (the failed runs' figures are
    often a hundred times the others').
    """
    fig, (ax,) = _axes(ax)
    drawn: list[float] = []
    notes: list[tuple[float, float, str]] = []
    for i, variant in enumerate(("scaled", "fixed")):
        rows = sorted((p for p in points if p["variant"] == variant), key=lambda p: p["Fd_abs"])
        xs = np.array([p["Fd_abs"] for p in rows], float)
        ys = np.array([p["rms_pct"] for p in rows], float)
        before = np.array([p.get("rms_pct_before_failure", np.nan) for p in rows], float)
        stopped = np.array([p.get("failed_at_s", np.nan) for p in rows], float)
        ok = np.isfinite(ys)
        ls, marker, _ = STYLES[2 + i]
        ax.plot(xs[ok], ys[ok], ls=ls, marker=marker, lw=1.6, ms=7,
                label=f"Eq. 13, Gp {'scaled as 1/|Fd|' if variant == 'scaled' else 'fixed (500 N gains)'}")
        drawn += list(ys[ok])
        failed = ~ok & np.isfinite(before)
        if failed.any():
            ax.plot(xs[failed], before[failed], ls="none", marker="X", color="tab:red", ms=11,
                    mfc="none" if variant == "fixed" else "tab:red", mew=1.8,
                    label=f"{variant}: run failed, RMS until it stopped")
            notes += [(x, y, f"{variant}: failed at {t:.3g} s, {y:.4g} %")
                      for x, y, t in zip(xs[failed], before[failed], stopped[failed])]
            drawn += list(before[failed])
        empty = ~ok & ~np.isfinite(before)
        if empty.any():
            ax.plot(xs[empty], np.ones(empty.sum()), ls="none", marker="X", color="tab:red", ms=11,
                    transform=ax.get_xaxis_transform(), clip_on=False,
                    label=f"{variant}: run failed (no value)")
    for x, y, text in notes:  # at one |Fd|, the lower value's words below the higher's
        rank = sorted(v for u, v, _ in notes if u == x).index(y)
        ax.annotate(text, xy=(x, y), xytext=(12, -14 + 14 * rank), textcoords="offset points",
                    fontsize="small", color="tab:red", va="center")
    if drawn and min(drawn) > 0.0:
        ax.set_yscale("log")
    _finish(ax, "Claim (f) -- RMS force difference to the reference of the same force",
            "|Fd| [N]", "rms(Fe_z - Fe_z,ref) / |Fd| [%]")
    return fig


def fig_contact(results: Iterable | Mapping, ax=None) -> Figure:
    """The contact of every case of ``results`` whose environment has a normal
    (:func:`~stewart_pin.analysis.metrics.contact_normal`), on three panels: the normal
    force ``Fn = n^T f``, the tangential force ``|f - Fn n|`` (N), and contact (1 where
    ``Fn > 0``) against time (:func:`~stewart_pin.analysis.metrics.contact_forces`)."""
    fig, axes = _axes(ax, 3)
    normal, tangential, touching = [], [], []
    for r in _as_list(results):
        n = contact_normal(r.case.environment)
        if n is None or len(r.data) == 0:
            continue
        t = r.data[col.TIME].to_numpy()
        fn, ft = contact_forces(r.data, n)
        normal.append((_label(r), t, fn))
        tangential.append((_label(r), t, ft))
        touching.append((_label(r), t, (fn > 0.0).astype(float)))
    for a, curves, title, ylabel in (
            (axes[0], normal, "contact: normal force", "Fn = n.f [N]"),
            (axes[1], tangential, "contact: tangential force", "|f - Fn n| [N]"),
            (axes[2], touching, "contact (1: Fn > 0)", "in contact")):
        _plot_curves(a, curves)
        a.set_title(title)
        a.set_ylabel(ylabel)
        a.grid(True, alpha=0.4)
    axes[-1].set_xlabel("time t [s]")
    if normal:
        axes[0].legend(loc="best", fontsize="small")
    return fig
