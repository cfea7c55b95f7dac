r"""The outputs of ``stewart-pin stability``: stability tables, a stability map and a report.

:func:`write_stability_report` linearizes the closed loop of every case of a study
(:func:`stewart_pin.stability.stability_tables`) and writes into the output folder, every
file atomically (:mod:`stewart_pin.export`):

``stability.csv``
    one row per case: ``case, law, params, group, model`` (``"discrete"`` when the
    control is sampled: the loop as simulated; ``"continuous"`` otherwise),
    ``max_real_pole`` (1/s), ``min_damping_ratio``, ``stable``, the same three for the
    continuous-time loop (``*_continuous``) and ``reason`` (why a case has no verdict).
``poles.csv``
    every pole of every case: ``case, model, real, imag`` (1/s), ``wn`` (rad/s),
    ``zeta``; a sampled case has both its continuous and its discrete poles.
``report.md``
    what was analysed and how, the stability table, the slowest modes of each case and,
    with a sweep, the map's numbers and the points where linearization and simulation
    disagree.

With a ``[stability]`` section in the study file it also sweeps one Eq. 13 case over the
controller's mass estimates and the gains of Eq. 12
(:func:`stewart_pin.stability.stability_map`), simulates some of the grid points with
the nonlinear plant to check the linear verdict
(:func:`stewart_pin.stability.map_agreement`) and writes ``stability_map.csv`` (one row
per grid point), ``map_agreement.csv`` (one row per simulated point: the grid row and
``simulation_settled``, ``simulation_reason``, ``agree``) and ``stability_map.png``
(:func:`stability_map_figure`).

Rule. A loop is stable when every pole has a real part below zero (below
``-stewart_pin.stability.STABLE_MARGIN``); the poles of a sampled loop (``z``) are mapped
to continuous time, ``s = log(z) / T`` with ``T`` the control period, so that every number
is in 1/s.

The ``[stability]`` section (optional)
--------------------------------------
``case``                str: the name of the case of the study to sweep; it must exist and
                        be an ``eq13`` case (with ``acceleration = "filtered"`` and a
                        non-zero ``|Fd[0:3]|``); default the first ``eq13`` case of group
                        ``"main"``.
``platform_mass_ratio`` grid of numbers > 0: the ratio of the controller's estimate of the
                        platform mass to the actual one; default
                        ``{start = 0.1, stop = 3.0, num = 10}``.
``leg_mass_ratio``      grid of numbers > 0: the ratio of the estimate to the actual mass
                        of *both* leg parts (upper and lower legs scaled together, one
                        ratio); default ``{start = 0.1, stop = 3.0, num = 10}``.
``gp_times_fd``         grid of numbers, any sign, dimensionless: ``Gp = value / |Fd|``
                        (``Gp`` in 1/N, the same on the six axes); default
                        ``{start = -200, stop = 400, num = 10}``.
``gi_times_fd``         grid of numbers, any sign, 1/s: ``GI = value / |Fd|`` (1/(N s));
                        default ``{start = 100, stop = 2000, num = 10}``.
``simulate``            integer >= 0: how many grid points (drawn without replacement,
                        seeded) are also simulated with the nonlinear plant to check the
                        linear verdict; default ``20`` (at most the grid size).
``seed``                integer >= 0: the seed of that draw; default ``0``.
``sim_duration``        number, s, > 0: the length of those simulations, a whole number of
                        control periods; default the case's duration (the study's, unless
                        the case overrides it).

A *grid* is either an array of distinct numbers (``[0.5, 1.0, 2.0]``, non-empty) or a
table ``{start = A, stop = B, num = N}`` meaning ``numpy.linspace(A, B, N)`` (``N``
integer >= 1; the range applies to ``start`` and ``stop``). The four grids make
``len(platform) x len(leg) x len(gp) x len(gi)`` points. Anything else -- an unknown key,
a wrong type, a value out of range, a case that is not there or not ``eq13`` -- is one
:class:`~stewart_pin.errors.StudyError` line naming the file and ``[stability] KEY``.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import StudyError
from .export import atomic_write, write_csv, write_text
from .studies import DEFAULT_GROUP, _is_number, _one_line, _show

WHERE = "[stability]"
KEYS = ("case", "platform_mass_ratio", "leg_mass_ratio", "gp_times_fd", "gi_times_fd",
        "simulate", "seed", "sim_duration")
GRID_KEYS = ("start", "stop", "num")
DEFAULT_GRIDS = {
    "platform_mass_ratio": (0.1, 3.0, 10),
    "leg_mass_ratio": (0.1, 3.0, 10),
    "gp_times_fd": (-200.0, 400.0, 10),
    "gi_times_fd": (100.0, 2000.0, 10),
}
"""``(start, stop, num)`` of the default grids (``numpy.linspace``)."""
GRID_RANGES = {"platform_mass_ratio": "positive", "leg_mass_ratio": "positive",
               "gp_times_fd": "any", "gi_times_fd": "any"}
DEFAULT_SIMULATE = 20
DEFAULT_SEED = 0

STABILITY_COLUMNS = ["case", "law", "params", "max_real_pole", "min_damping_ratio", "stable"]
"""The columns of the terminal summary (``stability.csv`` has more)."""
SLOWEST_MODES = 3
"""How many of the slowest distinct modes of each case the report lists."""
DPI = 150


# --- settings -------------------------------------------------------------------------

@dataclass(frozen=True)
class StabilitySettings:
    """The resolved ``[stability]`` section of a study file."""

    case: str
    platform_mass_ratio: tuple[float, ...]
    leg_mass_ratio: tuple[float, ...]
    gp_times_fd: tuple[float, ...]
    gi_times_fd: tuple[float, ...]
    simulate: int
    seed: int
    sim_duration: float

    @property
    def grid_shape(self) -> tuple[int, int, int, int]:
        return (len(self.platform_mass_ratio), len(self.leg_mass_ratio),
                len(self.gp_times_fd), len(self.gi_times_fd))

    @property
    def grid_size(self) -> int:
        return int(np.prod(self.grid_shape))

    @property
    def simulated(self) -> int:
        """The number of points actually simulated (``simulate``, at most the grid)."""
        return min(self.simulate, self.grid_size)

    def resolved(self) -> dict:
        """Every value used, as plain Python (for the report)."""
        return {"case": self.case, **{k: list(getattr(self, k)) for k in DEFAULT_GRIDS},
                "simulate": self.simulate, "seed": self.seed, "sim_duration": self.sim_duration}


def _fail(source: str, key: str | None, text: str):
    where = WHERE if key is None else f"{WHERE} {key}"
    raise StudyError(_one_line(f"{source}: {where} {text}"))


def _in_range(value: float, rng: str) -> bool:
    return value > 0.0 if rng == "positive" else True


def _grid(source: str, table: dict, key: str) -> tuple[float, ...]:
    rng = GRID_RANGES[key]
    what = "positive numbers" if rng == "positive" else "numbers"
    form = (f"must be a non-empty array of distinct {what} or a table "
            "{start = A, stop = B, num = N} (numpy.linspace)")
    if key not in table:
        start, stop, num = DEFAULT_GRIDS[key]
        return tuple(float(v) for v in np.linspace(start, stop, num))
    value = table[key]
    if isinstance(value, dict):
        for k in value:
            if k not in GRID_KEYS:
                hint = difflib.get_close_matches(k, list(GRID_KEYS), n=1)
                hint = f" (did you mean {hint[0]!r}?)" if hint else ""
                _fail(source, key, f"has an unknown key {k!r}{hint}; a grid table has "
                                   f"{', '.join(GRID_KEYS)}")
        for k in GRID_KEYS:
            if k not in value:
                _fail(source, key, f"needs {k}: a grid table is {{start = A, stop = B, num = N}}")
        for k in ("start", "stop"):
            v = value[k]
            if not _is_number(v) or not _in_range(float(v), rng):
                _fail(source, key, f"{k} must be {'a positive number' if rng == 'positive' else 'a number'}, "
                                   f"got {_show(v)}")
        num = value["num"]
        if not (isinstance(num, int) and not isinstance(num, bool) and num >= 1):
            _fail(source, key, f"num must be an integer >= 1, got {_show(num)}")
        if num > 1 and float(value["start"]) == float(value["stop"]):
            _fail(source, key, f"start = stop = {float(value['start']):g} with num = {num} "
                               "repeats one value")
        values = np.linspace(float(value["start"]), float(value["stop"]), num)
    elif isinstance(value, list):
        if not value or not all(_is_number(v) and _in_range(float(v), rng) for v in value):
            _fail(source, key, f"{form}, got {_show(value)}")
        values = np.array(value, float)
        if len(np.unique(values)) != len(values):
            _fail(source, key, f"repeats a value: {_show(value)}")
    else:
        _fail(source, key, f"{form}, got {_show(value)}")
    return tuple(float(v) for v in values)


def _integer(source: str, table: dict, key: str, default: int) -> int:
    value = table.get(key, default)
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
        _fail(source, key, f"must be an integer >= 0, got {_show(value)}")
    return int(value)


def _case(source: str, table: dict, study):
    eq13 = [c.name for c in study.cases if c.law == "eq13"]
    if "case" in table:
        name = table["case"]
        if not isinstance(name, str) or not name.strip():
            _fail(source, "case", f"must be the name of a case (a string), got {_show(name)}")
        names = [c.name for c in study.cases]
        if name not in names:
            hint = difflib.get_close_matches(name, names, n=1)
            hint = f" (did you mean {hint[0]!r}?)" if hint else ""
            _fail(source, "case", f"{name!r} names no case of the study{hint}; its eq13 cases: "
                                  f"{', '.join(eq13) or 'none'}")
        case = study.case(name)
        if case.law != "eq13":
            _fail(source, "case", f"{name!r} is an {case.law} case; the stability map sweeps "
                                  f"Eq. 13's gains, so the case must have law = \"eq13\" "
                                  f"(eq13 cases: {', '.join(eq13) or 'none'})")
    else:
        main = [c for c in study.cases if c.law == "eq13"
                and study.groups.get(c.name, DEFAULT_GROUP) == DEFAULT_GROUP]
        if not main:
            _fail(source, "case", f"is not given and the study has no eq13 case in group "
                                  f"{DEFAULT_GROUP!r}; name one with case = \"NAME\" "
                                  f"(eq13 cases: {', '.join(eq13) or 'none'})")
        case = main[0]
    if case.gains.acceleration != "filtered":
        _fail(source, "case", f"{case.name!r} uses acceleration = {case.gains.acceleration!r}, "
                              "which has no linear model; the map needs \"filtered\"")
    if float(np.linalg.norm(case.Fd[:3])) == 0.0:
        _fail(source, "case", f"{case.name!r} has |Fd[0:3]| = 0; the map's gains are "
                              "gp_times_fd / |Fd| and gi_times_fd / |Fd|")
    return case


def parse_stability_settings(raw: dict | None, study, source) -> StabilitySettings | None:
    """Validate the ``[stability]`` section ``raw`` of ``study`` (None when absent).

    ``source`` names the file in messages. Every problem is one
    :class:`~stewart_pin.errors.StudyError` line ``SOURCE: [stability] KEY ...``; the
    keys, types, ranges and defaults are in the module docstring.
    """
    from .simulation import samples_per_period

    source = str(source)
    if raw is None:
        return None
    if not isinstance(raw, dict):
        _fail(source, None, f"must be a table (a [stability] section), got {_show(raw)}")
    for key in raw:
        if key not in KEYS:
            hint = difflib.get_close_matches(key, list(KEYS), n=1)
            hint = f" (did you mean {hint[0]!r}?)" if hint else ""
            _fail(source, None, f"unknown key {key!r}{hint}; known keys: {', '.join(KEYS)}")
    case = _case(source, raw, study)
    grids = {key: _grid(source, raw, key) for key in DEFAULT_GRIDS}
    simulate = _integer(source, raw, "simulate", DEFAULT_SIMULATE)
    seed = _integer(source, raw, "seed", DEFAULT_SEED)
    duration = raw.get("sim_duration", case.duration)
    if not _is_number(duration) or not float(duration) > 0.0:
        _fail(source, "sim_duration", f"must be a positive number (s), got {_show(duration)}")
    duration = float(duration)
    period = case.dt * samples_per_period(case)
    ratio = duration / period
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * max(ratio, 1.0):
        _fail(source, "sim_duration", f"{duration:g} s is not a whole number of control "
                                      f"periods of {period:g} s")
    return StabilitySettings(case.name, simulate=simulate, seed=seed, sim_duration=duration,
                             **grids)


# --- tables ---------------------------------------------------------------------------

def _fmt(value, digits: int = 4) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "**no**"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if math.isnan(value):
            return "-"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.{digits}g}"
    text = str(value)
    return text.replace("|", "\\|").replace("\n", " ") if text else "-"


def markdown_table(df, columns=None, headers=None) -> str:
    """A DataFrame as a GitHub Markdown table (numbers to 4 significant digits)."""
    columns = list(df.columns) if columns is None else list(columns)
    headers = columns if headers is None else list(headers)
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    for _, row in df.iterrows():
        lines.append("| " + " | ".join(_fmt(row[c]) for c in columns) + " |")
    return "\n".join(lines)


def slowest_modes(poles, case: str, model: str, k: int = SLOWEST_MODES):
    """The ``k`` slowest distinct modes (largest real part) of one case and model: a
    DataFrame with ``case, model, s`` (text: ``a +/- bj``), ``real, imag, wn, zeta`` and
    ``count`` (how many poles, or conjugate pairs, share it: poles within 0.1 % of each
    other are one mode)."""
    import pandas as pd

    sub = poles[(poles["case"] == case) & (poles["model"] == model)]
    modes: list[dict] = []
    for re, im, wn, zeta in sub[["real", "imag", "wn", "zeta"]].itertuples(index=False):
        size = max(1.0, math.hypot(re, im))
        if abs(im) <= 1e-7 * size:
            im = 0.0
        elif im < 0:
            continue  # the conjugate of a pole kept with im > 0
        for m in modes:
            if math.hypot(re - m["real"], im - m["imag"]) <= 1e-3 * size:
                m["count"] += 1
                break
        else:
            modes.append({"case": case, "model": model, "real": re, "imag": im, "wn": wn,
                          "zeta": zeta, "count": 1})
    columns = ["case", "model", "s", "real", "imag", "wn", "zeta", "count"]
    if not modes:
        return pd.DataFrame(columns=columns)
    for m in modes:
        m["s"] = f"{m['real']:.4g} +/- {m['imag']:.4g}j" if m["imag"] > 0 else f"{m['real']:.4g}"
    out = pd.DataFrame(modes)[columns].sort_values("real", ascending=False, kind="stable")
    return out.head(k).reset_index(drop=True)


# --- the map figure -------------------------------------------------------------------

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
    2 no equilibrium, 3 not on the grid)."""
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
        category[iy, ix] = 0 if ok else (2 if why else 1)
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
                     2: dict(facecolor="white", hatch="xx", edgecolor="tab:red"),
                     3: dict(facecolor="white", hatch="", edgecolor="white")}[c]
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
    """Draw ``stability_map.png`` from a :func:`~stewart_pin.stability.stability_map` grid.

    Left: over (platform mass ratio, leg mass ratio) at the grid gains nearest to the
    case's ``gains = (Gp |Fd|, GI |Fd|)``, with ``estimate`` (the case's own ratios)
    starred. Right: over (``gp_times_fd``, ``gi_times_fd``) at the grid ratios nearest to
    ``estimate``, with the case's gains starred. Colour: the smallest damping ratio of a
    stable point; grey hatched: unstable; red crosses: no equilibrium found. The file is
    written atomically; returns its path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    gp0 = _nearest(grid["gp_times_fd"], gains[0])
    gi0 = _nearest(grid["gi_times_fd"], gains[1])
    pr0 = _nearest(grid["platform_mass_ratio"], estimate[0])
    lr0 = _nearest(grid["leg_mass_ratio"], estimate[1])
    stable = grid["stable"].astype(bool).to_numpy()
    zetas = grid["min_damping_ratio"].to_numpy(float)[stable]
    zetas = zetas[np.isfinite(zetas)]
    vmax = float(zetas.max()) if len(zetas) and zetas.max() > 0 else 1.0
    norm, cmap = Normalize(0.0, vmax), plt.get_cmap("viridis")

    fig, (left, right) = plt.subplots(1, 2, figsize=(14.0, 7.6))
    fig.subplots_adjust(left=0.075, right=0.895, top=0.835, bottom=0.2, wspace=0.26)
    panels = []
    for ax, (xcol, ycol, fixed) in ((left, ("platform_mass_ratio", "leg_mass_ratio",
                                            {"gp_times_fd": gp0, "gi_times_fd": gi0})),
                                    (right, ("gp_times_fd", "gi_times_fd",
                                             {"platform_mass_ratio": pr0, "leg_mass_ratio": lr0}))):
        xs, ys, damping, category = _slice(grid, xcol, ycol, fixed)
        mesh = _draw_panel(ax, xs, ys, damping, category, norm, cmap)
        panels.append((ax, xs, ys, category))
    share = lambda cat: 100.0 * np.mean(cat[cat != 3] == 0) if np.any(cat != 3) else float("nan")  # noqa: E731

    ax, xs, ys, cat = panels[0]
    _mark(ax, estimate[0], estimate[1], f"{estimate_label} ({_tick(estimate[0])}, {_tick(estimate[1])})",
          _edges(xs), _edges(ys))
    ax.set_title(f"Mass estimates, at Gp|Fd| = {_tick(gp0)}, GI|Fd| = {_tick(gi0)} 1/s\n"
                 f"(grid gains nearest the case's {_tick(gains[0])}, {_tick(gains[1])}; "
                 f"{share(cat):.0f} % stable)", fontsize="medium")
    ax.set_xlabel("platform mass ratio, estimate / actual [-]")
    ax.set_ylabel("leg mass ratio, estimate / actual [-]\n(one ratio for the upper and the lower legs)")
    ax, xs, ys, cat = panels[1]
    _mark(ax, gains[0], gains[1], f"case {case_name}'s gains ({_tick(gains[0])}, {_tick(gains[1])})",
          _edges(xs), _edges(ys))
    ax.set_title(f"Gains, at platform ratio {_tick(pr0)}, leg ratio {_tick(lr0)}\n"
                 f"(grid ratios nearest the case's estimate; {share(cat):.0f} % stable)",
                 fontsize="medium")
    ax.set_xlabel("Gp |Fd| [-]  (Gp of Eq. 12 in 1/N)")
    ax.set_ylabel("GI |Fd| [1/s]  (GI of Eq. 12 in 1/(N s))")

    handles = [Patch(facecolor="0.80", hatch="///", edgecolor="0.45",
                     label="unstable: a pole with Re s >= 0"),
               Line2D([], [], color="black", lw=2.2, label="edge of the stable region")]
    if any(np.any(c == 2) for _, _, _, c in panels):
        handles.insert(1, Patch(facecolor="white", hatch="xx", edgecolor="tab:red",
                                label="no equilibrium found"))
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

    def save(tmp: Path):
        fig.savefig(tmp, dpi=DPI, format="png")

    try:
        return atomic_write(path, save)
    finally:
        plt.close(fig)


# --- the report -----------------------------------------------------------------------

EXPLANATION = (
    "Why the two can disagree. The linear verdict is about the loop's equilibrium in contact: "
    "it says whether a small enough disturbance of that equilibrium dies out. The simulation "
    "starts elsewhere: at rest at the start pose, with the full desired force asked at once (a "
    "step in Fd), far from the equilibrium the linearization describes. On the way the "
    "nonlinear terms matter -- the varying stiffness of Eq. 12 multiplies the impedance error "
    "with the deflection, the leg forces are large at the start, a leg can reach the end of "
    "its stroke -- so a locally stable loop can be thrown out of its region of attraction "
    "(the run stops or wanders), while a locally unstable one can look quiet within a short "
    "run when its unstable mode is slow or barely excited. And a stable loop whose slowest "
    "pole has a time constant (1/|Re s|) that is not short against the simulated time is "
    "still moving at the end of the run and is counted as not settled (the run settles when "
    "the tip moves less than 0.1 mm over its last 10 %).")


def _estimate_ratios(case) -> tuple[float, float]:
    from .parameters import ACTUAL

    p = case.params if case.params is not None else ACTUAL
    legs = (p.upper_leg_mass + p.lower_leg_mass) / (ACTUAL.upper_leg_mass + ACTUAL.lower_leg_mass)
    return float(p.platform_mass / ACTUAL.platform_mass), float(legs)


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


def write_stability_report(study, out, sm, progress=None) -> str:
    """Linearize every case of ``study`` (and sweep its ``[stability]`` section, if any)
    and write the tables, the map and ``report.md`` into ``out``; return a short summary
    for the terminal.

    ``sm`` is the actual model (the plant). ``progress``: None, a callable ``progress(n)``
    called after every ``n`` grid or simulated points, or an object with ``update(n)`` and,
    optionally, ``stage(name, total)`` (called before each stage: ``"cases"``, ``"map"``
    with the grid size, ``"simulate"`` with the number of simulated points).
    """
    import pandas as pd

    from .model import default_urdf_path
    from .stability import STABLE_MARGIN, map_agreement, stability_map, stability_tables
    from .simulation import samples_per_period

    out = Path(out)
    source = _study_source(study)
    settings = parse_stability_settings(study.extensions.get("stability"), study, source)
    update = _update(progress)

    _stage(progress, "cases", len(study.cases))
    table, poles = stability_tables(study.cases, sm)
    if update is not None:
        update(len(study.cases))
    table.insert(3, "group", [study.groups.get(n, DEFAULT_GROUP) for n in table["case"]])
    if "reason" in table:
        table["reason"] = table["reason"].fillna("")
    write_csv(out / "stability.csv", table)
    write_csv(out / "poles.csv", poles)

    grid = agreement = None
    if settings is not None:
        case = study.case(settings.case)
        _stage(progress, "map", settings.grid_size)
        grid = stability_map(case, sm, settings.platform_mass_ratio, settings.leg_mass_ratio,
                             settings.gp_times_fd, settings.gi_times_fd, progress=update)
        write_csv(out / "stability_map.csv", grid)
        _stage(progress, "simulate", settings.simulated)
        agreement = map_agreement(case, sm, grid, settings.simulated, settings.seed,
                                  settings.sim_duration, progress=update)
        write_csv(out / "map_agreement.csv", agreement)
        estimate = _estimate_ratios(case)
        label = "Table 1 estimate" if case.params_name.lower() == "table1" else \
            f"estimate {case.params_name!r}"
        period = None if case.control_rate is None else case.dt * samples_per_period(case)
        stability_map_figure(grid, out / "stability_map.png", case_name=case.name,
                             gains=_case_gains(case), estimate=estimate, estimate_label=label,
                             period=period)

    # --- report.md ---
    model_path = getattr(sm, "urdf_path", None) or default_urdf_path()
    lines = [f"# Stability of the linearized closed loop: study {study.name}", "",
             f"- study file: `{source}`",
             f"- model (the plant, actual parameters): `{model_path}`",
             f"- cases: {len(study.cases)}, by group: " + "; ".join(
                 f"{g} ({', '.join(c.name for c in study.cases if study.groups.get(c.name, DEFAULT_GROUP) == g)})"
                 for g in dict.fromkeys(study.groups.get(c.name, DEFAULT_GROUP) for c in study.cases)),
             "",
             "## What was analysed",
             "",
             "Each case's closed loop -- the plant with the actual parameters, the environment, and "
             "the controller computed with the case's parameter set, with every state the "
             "controller adds (for Eq. 13 the integral of the impedance error and the derivative "
             "filter of the leg rates) -- is linearized about its own equilibrium in contact "
             "(python-control: `find_operating_point`, `interconnect`). When the control is "
             "sampled, the plant is discretized with a zero-order hold and the controller is the "
             "law as the simulator runs it; that discrete loop (`model = discrete`) is the one "
             "judged, and its poles z are mapped to continuous time, s = log(z) / T (T the "
             "control period), so that every number is in 1/s. The continuous-time loop is given "
             "beside it (`*_continuous`).",
             "",
             f"Rule: a loop is **stable** when every pole has a real part below zero "
             f"(below -{STABLE_MARGIN:g} 1/s). `max_real_pole` is the largest real part (1/s), "
             "`min_damping_ratio` the smallest damping ratio of the poles (-1 for a real "
             "unstable pole).",
             "",
             "## Stability of each case",
             "",
             markdown_table(table, ["case", "law", "params", "group", "model", "max_real_pole",
                                    "min_damping_ratio", "stable", "max_real_pole_continuous",
                                    "stable_continuous"],
                            ["case", "law", "params", "group", "model", "max Re s [1/s]",
                             "min damping", "stable", "max Re s, continuous [1/s]",
                             "stable, continuous"]),
             ""]
    failed = table[table["reason"].astype(str) != ""] if "reason" in table else table.iloc[:0]
    for _, row in failed.iterrows():
        lines += [f"- {row['case']}: no verdict: {row['reason']}"]
    if len(failed):
        lines.append("")
    lines += ["## Slowest modes", "",
              f"The {SLOWEST_MODES} slowest distinct modes of each case's loop as judged (largest "
              "real part first); a complex mode is a conjugate pair s = a +/- bj, `count` the "
              "number of poles (or pairs) that share it. Every pole is in `poles.csv`.", ""]
    modes = []
    for _, row in table.iterrows():
        if row["model"] in ("continuous", "discrete"):
            modes.append(slowest_modes(poles, row["case"], row["model"]))
    if modes:
        modes = pd.concat(modes, ignore_index=True)
        lines += [markdown_table(modes, ["case", "model", "s", "wn", "zeta", "count"],
                                 ["case", "model", "pole s [1/s]", "natural frequency wn [rad/s]",
                                  "damping ratio", "count"]), ""]

    summary = [table[STABILITY_COLUMNS].to_string(index=False, float_format=lambda v: f"{v:.4g}")]
    if settings is not None:
        n_stable = int(grid["stable"].astype(bool).sum())
        n_none = int((grid["reason"].fillna("").astype(str) != "").sum())
        n_sim = len(agreement)
        n_agree = int(agreement["agree"].astype(bool).sum())
        shape = " x ".join(str(n) for n in settings.grid_shape)
        gains = _case_gains(study.case(settings.case))
        est = _estimate_ratios(study.case(settings.case))
        lines += ["## Stability map", "",
                  f"Case **{settings.case}** (Eq. 13) swept over the controller's mass estimates "
                  "and the gains of Eq. 12: each grid point is the case with the platform mass "
                  "estimate = platform ratio x actual, both leg masses (upper and lower) = leg "
                  "ratio x actual (one ratio for both; the Table 1 legs, 1.5 of 2 kg and 5 of "
                  "6 kg, are at their total-mass ratio (1.5 + 5) / (2 + 6) = 0.8125), and "
                  "Gp = gp_times_fd / |Fd|, GI = gi_times_fd / |Fd| on every axis.", "",
                  f"- grid: {shape} = {settings.grid_size} points "
                  "(platform ratio x leg ratio x Gp|Fd| x GI|Fd|)",
                  f"  - platform mass ratio: {', '.join(f'{v:.4g}' for v in settings.platform_mass_ratio)}",
                  f"  - leg mass ratio: {', '.join(f'{v:.4g}' for v in settings.leg_mass_ratio)}",
                  f"  - Gp |Fd| [-]: {', '.join(f'{v:.4g}' for v in settings.gp_times_fd)}",
                  f"  - GI |Fd| [1/s]: {', '.join(f'{v:.4g}' for v in settings.gi_times_fd)}",
                  f"- the case itself: platform ratio {est[0]:.4g}, leg ratio {est[1]:.4g}, "
                  f"Gp |Fd| = {gains[0]:.4g}, GI |Fd| = {gains[1]:.4g} 1/s",
                  f"- stable points: {n_stable} of {settings.grid_size} "
                  f"({100.0 * n_stable / settings.grid_size:.1f} %)"
                  + (f"; {n_none} points without an equilibrium (counted unstable)" if n_none else ""),
                  "- figure: `stability_map.png` (left: the mass estimates at the case's gains; "
                  "right: the gains at the case's estimate); every point: `stability_map.csv`",
                  "", "### Linearization against simulation", "",
                  f"{n_sim} grid points (drawn at random, seed {settings.seed}) were simulated "
                  f"with the nonlinear plant for {settings.sim_duration:g} s from the study's start "
                  "and judged *settled* when the run ended normally and the tip moved less than "
                  "0.1 mm over its last 10 %. **" + f"{n_agree} of {n_sim} points agree**"
                  + (f" ({100.0 * n_agree / n_sim:.0f} %)" if n_sim else "")
                  + " with the linear verdict (stable = settled). Every simulated point: "
                  "`map_agreement.csv`.", ""]
        if settings.simulate > settings.grid_size:
            lines += [f"(`simulate = {settings.simulate}` is more than the grid has: every point "
                      "was simulated.)", ""]
        bad = agreement[~agreement["agree"].astype(bool)]
        if len(bad):
            bad = bad.assign(
                linear=np.where(bad["stable"].astype(bool), "stable", "unstable"),
                simulation=np.where(bad["simulation_settled"].astype(bool), "settled", "not settled"),
                time_constant=np.where(bad["max_real_pole"].to_numpy(float) < 0,
                                       -1.0 / np.minimum(bad["max_real_pole"].to_numpy(float), -1e-300),
                                       np.nan))
            lines += ["Points where they disagree:", "",
                      markdown_table(bad, ["platform_mass_ratio", "leg_mass_ratio", "gp_times_fd",
                                           "gi_times_fd", "max_real_pole", "time_constant",
                                           "linear", "simulation", "simulation_reason"],
                                     ["platform ratio", "leg ratio", "Gp \\|Fd\\|", "GI \\|Fd\\| [1/s]",
                                      "max Re s [1/s]", "slowest time constant [s]", "linear",
                                      "simulation", "why (simulation)"]), ""]
        else:
            lines += ["No simulated point disagrees with its linear verdict.", ""]
        lines += [EXPLANATION, ""]
        summary += ["", f"stability map of case {settings.case}: {shape} = {settings.grid_size} "
                        f"points, {100.0 * n_stable / settings.grid_size:.1f} % stable; "
                        f"simulation: {n_agree} of {n_sim} points agree with the linear verdict"]
    else:
        lines += ["No `[stability]` section in the study file: no stability map (see "
                  "`stewart_pin/stability_report.py` for its keys).", ""]
    write_text(out / "report.md", "\n".join(lines))
    return "\n".join(summary)
