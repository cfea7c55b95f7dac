"""The figure of ``stewart-pin stability``: the stability map, two slices of the grid.

:func:`stability_map_figure` draws ``stability_map.png`` from a
:func:`~stewart_pin.analysis.stability_map.stability_map` grid: the controller's mass estimates at the
case's gains (left) and the gains of Eq. 12 at the case's estimate (right), coloured by
the smallest damping ratio of the stable points, the edge of the stable region drawn.
It uses Matplotlib's object interface (no pyplot, no backend switched), so importing
or calling it leaves a notebook's backend alone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stewart_pin.analysis.stability import NO_EQUILIBRIUM_IN_REACH
from stewart_pin.outputs.export import atomic_write

DPI = 150
NO_VERDICT_STYLES = {2: ("xx", "tab:red"), 4: ("..", "tab:orange")}
"""Hatch and colour of the cells without a verdict: no equilibrium within reach (2), no
equilibrium found (4)."""
NO_VERDICT_LABELS = {2: NO_EQUILIBRIUM_IN_REACH, 4: "no equilibrium found"}


def _nearest(values, target: float) -> float:
    values = np.asarray(values, float)
    return float(values[int(np.argmin(np.abs(values - target)))])


def _edges(centers: np.ndarray) -> np.ndarray:
    c = np.asarray(centers, float)
    if len(c) == 1:
        half = 0.5 * abs(c[0]) if c[0] != 0 else 0.5
        return np.array([c[0] - half, c[0] + half])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def _slice(grid, xcol: str, ycol: str, fixed: dict):
    """The 2-D slice of the grid over ``(xcol, ycol)`` at the ``fixed`` values: the axes
    values and, per cell ``[iy, ix]``, the damping and a category (0 stable, 1 unstable,
    2 no equilibrium within reach, 3 not on the grid, 4 no equilibrium found)."""
    sel = np.ones(len(grid), bool)
    for col, v in fixed.items():
        sel &= np.isclose(grid[col].to_numpy(float), v, rtol=1e-12, atol=1e-12)
    part = grid[sel]
    xs = np.unique(grid[xcol].to_numpy(float))
    ys = np.unique(grid[ycol].to_numpy(float))
    damping = np.full((len(ys), len(xs)), np.nan)
    category = np.full((len(ys), len(xs)), 3, int)
    stable = part["stable"].astype(bool).to_numpy()
    reason = part["reason"].fillna("").astype(str).to_numpy() if "reason" in part else np.full(len(part), "")
    for (x, y, zeta, ok, why) in zip(part[xcol].to_numpy(float), part[ycol].to_numpy(float),
                                     part["min_damping_ratio"].to_numpy(float), stable, reason):
        ix, iy = int(np.searchsorted(xs, x)), int(np.searchsorted(ys, y))
        damping[iy, ix] = zeta
        category[iy, ix] = (0 if ok else 1 if not why else
                            2 if why.startswith(NO_EQUILIBRIUM_IN_REACH) else 4)
    return xs, ys, damping, category


def _draw_panel(ax, xs, ys, damping, category, norm, cmap):
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Rectangle

    xe, ye = _edges(xs), _edges(ys)
    shown = np.ma.masked_where(category != 0, damping)
    mesh = ax.pcolormesh(xe, ye, shown, cmap=cmap, norm=norm, shading="flat")
    for iy in range(len(ys)):
        for ix in range(len(xs)):
            c = category[iy, ix]
            if c == 0:
                continue
            style = {1: dict(facecolor="0.80", hatch="///", edgecolor="0.45"),
                     3: dict(facecolor="white", hatch="", edgecolor="white"),
                     **{k: dict(facecolor="white", hatch=h, edgecolor=e)
                        for k, (h, e) in NO_VERDICT_STYLES.items()}}[c]
            ax.add_patch(Rectangle((xe[ix], ye[iy]), xe[ix + 1] - xe[ix], ye[iy + 1] - ye[iy],
                                   linewidth=0.0, **style))
    stable = category == 0
    segments = []
    for iy in range(len(ys)):  # vertical edges between horizontal neighbours
        for ix in range(len(xs) - 1):
            if stable[iy, ix] != stable[iy, ix + 1]:
                segments.append([(xe[ix + 1], ye[iy]), (xe[ix + 1], ye[iy + 1])])
    for iy in range(len(ys) - 1):  # horizontal edges between vertical neighbours
        for ix in range(len(xs)):
            if stable[iy, ix] != stable[iy + 1, ix]:
                segments.append([(xe[ix], ye[iy + 1]), (xe[ix + 1], ye[iy + 1])])
    if segments:
        ax.add_collection(LineCollection(segments, colors="black", linewidths=2.2, zorder=3))
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    for axis, values in ((ax.xaxis, xs), (ax.yaxis, ys)):
        if len(values) <= 12:
            axis.set_ticks(values)
            axis.set_ticklabels([_tick(v) for v in values])
    ax.tick_params(axis="x", labelrotation=45)
    return mesh


def _tick(v: float) -> str:
    return np.format_float_positional(float(v), precision=4, unique=True, fractional=False,
                                      trim="-")


def _mark(ax, x, y, label, xe, ye):
    ax.plot([x], [y], marker="*", markersize=20, markerfacecolor="red", markeredgecolor="black",
            markeredgewidth=1.2, linestyle="none", zorder=5, clip_on=False)
    right = x < 0.5 * (xe[0] + xe[-1])
    ax.annotate(label, (x, y), xytext=(12 if right else -12, 10), textcoords="offset points",
                ha="left" if right else "right", va="bottom", fontsize="small", zorder=6,
                bbox=dict(boxstyle="round,pad=0.25", facecolor="white", alpha=0.85, lw=0.5))


def stability_map_figure(grid, path, *, case_name: str, gains: tuple[float, float],
                         estimate: tuple[float, float], estimate_label: str = "Table 1 estimate",
                         period: float | None = None):
    """Draw ``stability_map.png`` from a :func:`~stewart_pin.analysis.stability_map.stability_map` grid.

    Left: over (platform mass ratio, leg mass ratio) at the grid gains nearest to the
    case's ``gains = (Gp |Fd|, GI |Fd|)``, with ``estimate`` (the case's own ratios)
    starred. Right: over (``gp_times_fd``, ``gi_times_fd``) at the grid ratios nearest to
    ``estimate``, with the case's gains starred. A map over anchor errors is drawn at its
    smallest one (:func:`anchor_map_figure` draws that axis). Colour: the smallest damping ratio of a
    stable point; grey hatched: unstable; red crosses: no equilibrium within reach (out of a
    leg's stroke or a universal joint's limits: no verdict); orange dots: no equilibrium
    found. The file is written atomically; returns its path.
    """
    import matplotlib
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    if "anchor_error_std" in grid:  # the smallest anchor error swept (0: the case's anchors)
        grid = grid[grid["anchor_error_std"] == grid["anchor_error_std"].min()]
    gp0 = _nearest(grid["gp_times_fd"], gains[0])
    gi0 = _nearest(grid["gi_times_fd"], gains[1])
    pr0 = _nearest(grid["platform_mass_ratio"], estimate[0])
    lr0 = _nearest(grid["leg_mass_ratio"], estimate[1])
    stable = grid["stable"].astype(bool).to_numpy()
    zetas = grid["min_damping_ratio"].to_numpy(float)[stable]
    zetas = zetas[np.isfinite(zetas)]
    vmax = float(zetas.max()) if len(zetas) and zetas.max() > 0 else 1.0
    norm, cmap = Normalize(0.0, vmax), matplotlib.colormaps["viridis"]

    fig = Figure(figsize=(14.0, 7.6))
    left, right = fig.subplots(1, 2)
    fig.subplots_adjust(left=0.075, right=0.895, top=0.835, bottom=0.2, wspace=0.26)
    panels = []
    for ax, (xcol, ycol, fixed) in ((left, ("platform_mass_ratio", "leg_mass_ratio",
                                            {"gp_times_fd": gp0, "gi_times_fd": gi0})),
                                    (right, ("gp_times_fd", "gi_times_fd",
                                             {"platform_mass_ratio": pr0, "leg_mass_ratio": lr0}))):
        xs, ys, damping, category = _slice(grid, xcol, ycol, fixed)
        mesh = _draw_panel(ax, xs, ys, damping, category, norm, cmap)
        panels.append((ax, xs, ys, category))

    _label_panels(panels, case_name, gains, estimate, estimate_label, (gp0, gi0, pr0, lr0))
    _legend_and_notes(fig, panels, mesh, case_name, period)

    def save(tmp: Path):
        fig.savefig(tmp, dpi=DPI, format="png")

    return atomic_write(path, save)


def _share(category: np.ndarray) -> float:
    """Percent of the slice's grid points that are stable."""
    on = category != 3
    return 100.0 * float(np.mean(category[on] == 0)) if np.any(on) else float("nan")


def _label_panels(panels, case_name, gains, estimate, estimate_label, nearest) -> None:
    """Stars, titles and axis labels of the two panels."""
    gp0, gi0, pr0, lr0 = nearest
    ax, xs, ys, cat = panels[0]
    _mark(ax, estimate[0], estimate[1], f"{estimate_label} ({_tick(estimate[0])}, {_tick(estimate[1])})",
          _edges(xs), _edges(ys))
    ax.set_title(f"Mass estimates, at Gp|Fd| = {_tick(gp0)}, GI|Fd| = {_tick(gi0)} 1/s\n"
                 f"(grid gains nearest the case's {_tick(gains[0])}, {_tick(gains[1])}; "
                 f"{_share(cat):.0f} % stable)", fontsize="medium")
    ax.set_xlabel("platform mass ratio, estimate / actual [-]")
    ax.set_ylabel("leg mass ratio, estimate / actual [-]\n(one ratio for the upper and the lower legs)")
    ax, xs, ys, cat = panels[1]
    _mark(ax, gains[0], gains[1], f"case {case_name}'s gains ({_tick(gains[0])}, {_tick(gains[1])})",
          _edges(xs), _edges(ys))
    ax.set_title(f"Gains, at platform ratio {_tick(pr0)}, leg ratio {_tick(lr0)}\n"
                 f"(grid ratios nearest the case's estimate; {_share(cat):.0f} % stable)",
                 fontsize="medium")
    ax.set_xlabel("Gp |Fd| [-]  (Gp of Eq. 12 in 1/N)")
    ax.set_ylabel("GI |Fd| [1/s]  (GI of Eq. 12 in 1/(N s))")



def _legend_and_notes(fig, panels, mesh, case_name: str, period: float | None) -> None:
    """The legend, the colour bar, the title and the note under the panels."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Patch(facecolor="0.80", hatch="///", edgecolor="0.45",
                     label="unstable: a pole with Re s >= 0"),
               Line2D([], [], color="black", lw=2.2, label="edge of the stable region")]
    for c in (4, 2):
        if any(np.any(cat == c) for _, _, _, cat in panels):
            hatch, edge = NO_VERDICT_STYLES[c]
            handles.insert(1, Patch(facecolor="white", hatch=hatch, edgecolor=edge,
                                    label=NO_VERDICT_LABELS[c]))
    handles.append(Line2D([], [], marker="*", markersize=14, markerfacecolor="red",
                          markeredgecolor="black", linestyle="none",
                          label="the case: its estimate (left), its gains (right)"))
    fig.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.485, 0.955),
               ncol=len(handles), fontsize="small", frameon=False)
    bar = fig.colorbar(mesh, cax=fig.add_axes((0.915, 0.2, 0.014, 0.635)))
    bar.set_label("smallest damping ratio of the poles (stable points) [-]")
    sampled = f", control sampled at {1.0 / period:g} Hz" if period else ""
    fig.suptitle(f"Stability of the linearized closed loop: case {case_name} (Eq. 13{sampled})",
                 fontsize="large", fontweight="bold", y=0.985)
    fig.text(0.485, 0.012, "Stable: every pole of the linear loop (discrete poles mapped s = log(z)/T) has "
                  "Re s < 0. One leg mass ratio scales the upper and the lower legs together; the "
                  "Table 1 legs (1.5 of 2 kg, 5 of 6 kg)\nare marked at their total-mass ratio "
                  "(1.5 + 5) / (2 + 6) = 0.8125. Gp = Gp|Fd| / |Fd|, GI = GI|Fd| / |Fd| on all six "
                  "axes.", fontsize="small", color="0.25", ha="center", va="bottom")


def _annotate_poles(ax, grid, xcol: str, ycol: str, fixed: dict) -> None:
    """Write each point's largest real pole (1/s) in its cell."""
    sel = np.ones(len(grid), bool)
    for col, v in fixed.items():
        sel &= np.isclose(grid[col].to_numpy(float), v, rtol=1e-12, atol=1e-12)
    for x, y, pole in zip(grid[xcol][sel], grid[ycol][sel], grid["max_real_pole_per_s"][sel]):
        if np.isfinite(pole):
            ax.text(x, y, f"{pole:+.2g}", ha="center", va="center", fontsize="x-small", zorder=4,
                    bbox=dict(boxstyle="round,pad=0.15", facecolor="white", alpha=0.7, lw=0))


def anchor_map_figure(grid, path, *, case_name: str, gains: tuple[float, float],
                      estimate: tuple[float, float], period: float | None = None):
    """Draw ``stability_map_anchor.png``: the map over (anchor-error std, ``Gp |Fd|``).

    The x axis is ``log10`` of the anchor-error standard deviation (the map's points with
    an error above 0), the y axis ``gp_times_fd``, at the grid's mass ratios nearest to
    ``estimate`` and its ``gi_times_fd`` nearest to the case's ``gains[1]``; the case's
    ``Gp |Fd|`` is a dashed line; each cell shows its largest real pole (1/s). Colours and
    hatches as :func:`stability_map_figure`. The file is written atomically; returns its path.
    """
    import matplotlib
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    part = grid[grid["anchor_error_std"] > 0.0]
    part = part.assign(log10_anchor=np.log10(part["anchor_error_std"].to_numpy(float)))
    fixed = {"gi_times_fd": _nearest(part["gi_times_fd"], gains[1]),
             "platform_mass_ratio": _nearest(part["platform_mass_ratio"], estimate[0]),
             "leg_mass_ratio": _nearest(part["leg_mass_ratio"], estimate[1])}
    xs, ys, damping, category = _slice(part, "log10_anchor", "gp_times_fd", fixed)
    shown = damping[(category == 0) & np.isfinite(damping)]
    vmax = float(shown.max()) if len(shown) and shown.max() > 0 else 1.0
    fig = Figure(figsize=(9.0, 7.0))
    ax = fig.subplots()
    fig.subplots_adjust(left=0.12, right=0.86, top=0.86, bottom=0.16)
    mesh = _draw_panel(ax, xs, ys, damping, category, Normalize(0.0, vmax), matplotlib.colormaps["viridis"])
    ax.set_xticks(xs)
    ax.set_xticklabels([f"{10.0 ** v:.3g}" for v in xs])
    _annotate_poles(ax, part, "log10_anchor", "gp_times_fd", fixed)
    ax.axhline(gains[0], color="red", linestyle="--", linewidth=1.5,
               label=f"case {case_name}'s Gp |Fd| = {_tick(gains[0])}")
    ax.legend(loc="upper right", fontsize="small")
    ax.set_xlabel("anchor-error standard deviation [m] (log axis; one fixed draw scaled)")
    ax.set_ylabel("Gp |Fd| [-]  (Gp of Eq. 12 in 1/N)")
    sampled = f", sampled at {1.0 / period:g} Hz" if period else ""
    ax.set_title(f"Stability of the linearized loop, case {case_name} (Eq. 13{sampled})\n"
                 f"GI |Fd| = {_tick(fixed['gi_times_fd'])} 1/s, platform ratio "
                 f"{_tick(fixed['platform_mass_ratio'])}, leg ratio {_tick(fixed['leg_mass_ratio'])}; "
                 f"{_share(category):.0f} % stable; grey hatched: unstable", fontsize="medium")
    bar = fig.colorbar(mesh, cax=fig.add_axes((0.88, 0.16, 0.02, 0.70)))
    bar.set_label("smallest damping ratio (stable points) [-]")

    def save(tmp: Path):
        fig.savefig(tmp, dpi=DPI, format="png")

    return atomic_write(path, save)
