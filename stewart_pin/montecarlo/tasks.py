r"""Random tasks: ``[montecarlo.vary."KEY"]`` draws a study setting per trial.

A Monte Carlo study draws the controller's model errors per trial
(``[montecarlo.errors.NAME]``); a ``vary`` table draws the *task* too: any key that
``--set`` accepts in ``[impedance]``, ``[environment]``, ``[task]``, ``[varying_stiffness]``
or ``[integral]`` (``"task.Fd"``, ``"environment.Ke"``, ``"task.start"``, ...), the sensor and
actuator models of ``[sensing]`` and ``[actuation]`` (``"sensing.force_cutoff_hz"``,
``"sensing.delay_samples"``, ``"sensing.force_bias"``, ...; :data:`SIGNAL_DOMAINS`), one
value per trial, from the trial's own stream. The trial's cases are then the study's with
those settings (:func:`trial_overrides`, applied exactly as ``--set`` would), and so is its
reference: Eq. 9 with the exact model on the trial's own task.

Distributions (``distribution = ...``), for a number, a diagonal or a six-vector key:

``"uniform"`` (``low``, ``high``), ``"loguniform"`` (``low``, ``high`` > 0)
    absolute values. With scalar ``low`` / ``high`` one draw applies to every component;
    with six of each, each component is drawn on its own.
``"normal"`` (``std``: a number or six; optional ``truncate``, in std)
    the file's value (the key's default where the file does not give it) plus the draw,
    each component drawn on its own; a draw beyond ``truncate`` std is drawn again.
``"choice"`` (``values``: a list of values the key takes)
    one of the values, each equally likely.
``"cone"`` (``task.Fd``: ``axis`` (3), ``cone_deg``, ``magnitude_low``, ``magnitude_high``, ``torque_std``)
    the force's direction uniform over the spherical cap within ``cone_deg`` of ``axis``,
    its size uniform in ``[magnitude_low, magnitude_high]`` N, each torque component
    ``N(0, torque_std)`` N m. For ``environment.normal`` (a plane's, three numbers) only
    ``axis`` and ``cone_deg``: a unit direction uniform over that cap.

A plane's ``environment.point`` (three numbers) draws like a six-vector key, per component
with three ``low`` / ``high`` (or one draw for all with scalars). What the controller
believes (``[environment.believed]``) is not drawn: it stays the file's in every trial.

Streams. The vary table at position ``j`` (file order) draws from the trial's child
``SeedSequence(seed, spawn_key=(trial, VARY_STREAMS + j))``: apart from every child the
model errors and the noise seed use (:mod:`stewart_pin.montecarlo.streams`), so a study
without ``vary`` draws exactly what it drew before, and adding error kinds later changes no
task draw.

Columns. Each drawn value is a column of the trials table, ``vary_<section>_<key>`` with its
components and unit (:func:`vary_columns`); a study with ``vary`` also gets the final wrench
of the run, the final wrench of its own reference, and ``final_to_reference_pct``
(:data:`TASK_COLUMNS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np

from stewart_pin.columns import AXES, WRENCH
from stewart_pin.defaults import DEFAULTS
from stewart_pin.studies.validation import fail, is_number, show

VARY_SECTIONS = ("impedance", "environment", "task", "varying_stiffness", "integral", "sensing", "actuation")
"""The sections whose keys a trial may draw."""
VARY_STREAMS = 1000
"""The first child index of a trial's stream that the vary tables take (module docstring)."""
VARY_KINDS = {"uniform": ("low", "high"), "loguniform": ("low", "high"),
              "normal": ("std", "truncate"), "choice": ("values",),
              "cone": ("axis", "cone_deg", "magnitude_low", "magnitude_high", "torque_std")}
"""The distributions of a vary table and their keys (besides ``distribution``)."""
UNITS = {
    "impedance.Mx": ("kg", "kg_m2"), "impedance.Bx": ("N_s_per_m", "Nm_s_per_rad"),
    "impedance.Kx": ("N_per_m", "Nm_per_rad"),
    "environment.Ke": ("N_per_m", "Nm_per_rad"), "environment.Be": ("N_s_per_m", "Nm_s_per_rad"),
    "environment.location": ("m", "rad"), "environment.kind": "", "environment.side": "",
    "environment.point": ("m", "m"), "environment.normal": ("", ""), "environment.friction": "",
    "environment.Kt": "N_per_m", "environment.Bt": "N_s_per_m",
    "task.Fd": ("N", "Nm"), "task.start": ("m", "rad"), "task.press": "N",
    "varying_stiffness.gp_times_fd": "", "varying_stiffness.gi_times_fd": "per_s",
    "varying_stiffness.Gp": "per_N", "varying_stiffness.GI": "per_N_s",
    "varying_stiffness.cutoff_hz": "Hz", "varying_stiffness.acceleration": "",
    "varying_stiffness.error_space": "", "integral.rho": "",
    "sensing.force_bias": ("N", "Nm"), "sensing.force_cutoff_hz": "Hz", "sensing.encoder_resolution": "m",
    "sensing.delay_samples": "", "actuation.lag_s": "s",
}
"""Every key a trial may draw, and the unit of its column(s): one unit for a scalar, a pair
(translations, rotations) for a six-component key; ``""`` for a label or a ratio."""
DOMAINS = {"impedance.Mx": "positive", "impedance.Bx": "positive", "impedance.Kx": "positive",
           "environment.Ke": "positive", "environment.Be": "non-negative",
           "varying_stiffness.cutoff_hz": "positive", "integral.rho": "positive",
           "environment.Kt": "positive", "environment.Bt": "non-negative",
           "environment.friction": "non-negative", "task.press": "positive"}
"""The keys a trial may draw whose values are bounded, as their sections read them
(:mod:`stewart_pin.studies.reader`); every other key takes any number (or one of its labels).
A vary table whose distribution can draw outside the key's domain is refused when the file is
read (:func:`check_domain`), not when a trial happens to draw there."""
BOUNDS = {"positive": "> 0", "non-negative": ">= 0"}
SIGNAL_DOMAINS = {"sensing.force_bias": ([0.0] * 6, None), "sensing.force_cutoff_hz": (0.0, "nyquist"),
                  "sensing.encoder_resolution": (0.0, "non-negative"),
                  "sensing.delay_samples": (0, "whole"), "actuation.lag_s": (0.0, "non-negative")}
"""The sensing and actuation keys a trial may draw: their value when the file gives none (off)
and their domain, checked when the file is read: every value a distribution can give lies
in it (``"nyquist"``: from 0 to half the study's control rate; ``"whole"``: whole numbers
>= 0, drawn by ``"choice"`` only; ``None``: any number)."""
FINAL = [f"final_{c}" for c in WRENCH]
REFERENCE_FINAL = [f"reference_final_{c}" for c in WRENCH]
TASK_COLUMNS = tuple(FINAL + REFERENCE_FINAL + ["final_to_reference_pct"])
CONTACT_TASK_COLUMNS = ("final_normal_force_N", "reference_final_normal_force_N",
                        "final_normal_to_reference_pct", "first_contact_s", "contact_losses")
"""The columns a study with ``vary`` against a plane adds besides: the run's final normal
force ``n^T f`` (the trial's own normal), its reference's, ``100 |Fn - Fn_ref| / Fn_ref``,
and the run's first contact and contact losses
(:func:`~stewart_pin.analysis.metrics.contact_metrics`). With friction the tangential force
at rest depends on where the tip stuck, so the normal force is the figure to compare."""
"""The columns a study with ``vary`` adds: the run's final wrench (``final_Fe_x_N`` ..),
its reference's (``reference_final_Fe_x_N`` ..), and ``100 |Fe(end) - Fe_ref(end)| /
|Fe_ref(end)|`` over the six components."""


@dataclass(frozen=True)
class Vary:
    """One ``[montecarlo.vary."KEY"]`` table, validated against the file's value."""

    key: str
    kind: str
    value: object
    """The file's value of the key (defaults filled): a number, a string or six numbers."""
    params: dict

    @property
    def six(self) -> bool:
        """Whether the key is a vector (six numbers, or three for a plane's point and normal)."""
        return isinstance(self.value, list)

    @property
    def size(self) -> int:
        """Its number of components."""
        return len(self.value) if isinstance(self.value, list) else 1

    def columns(self) -> list[str]:
        stem = "vary_" + self.key.replace(".", "_")
        unit = UNITS[self.key]
        if not self.six:
            unit = unit[0] if isinstance(unit, tuple) else unit  # a plane's Ke: one number
            return [stem + (f"_{unit}" if unit else "")]
        return [f"{stem}_{a}" + (f"_{unit[0] if k < 3 else unit[1]}" if unit[0] else "")
                for k, a in enumerate(AXES[:self.size])]

    def sample(self, rng: np.random.Generator):
        """One draw: a number, a string, or a list of six numbers."""
        p, kind = self.params, self.kind
        if kind == "choice":
            return p["values"][int(rng.integers(len(p["values"])))]
        if kind == "cone":
            return _cone(rng, p)[:self.size]
        size = self.size
        if kind in ("uniform", "loguniform"):
            lo, hi = np.broadcast_to(p["low"], (size,)), np.broadcast_to(p["high"], (size,))
            per_component = np.ndim(p["low"]) > 0
            u = rng.uniform(size=size if per_component else 1)
            u = np.broadcast_to(u, (size,))
            drawn = (lo + u * (hi - lo) if kind == "uniform"
                     else np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo))))
        else:  # normal: the file's value plus the draw
            std = np.broadcast_to(np.asarray(p["std"], float), (size,))
            z = rng.standard_normal(size)
            if p.get("truncate") is not None:
                for k in range(size):
                    while abs(z[k]) > p["truncate"]:
                        z[k] = rng.standard_normal()
            drawn = np.asarray(self.value if self.six else [self.value], float) + std * z
        return [float(v) for v in drawn] if self.six else float(drawn[0])


def _cone(rng: np.random.Generator, p: dict) -> list[float]:
    """A wrench whose force is uniform over the cap within ``cone_deg`` of ``axis``."""
    axis = np.asarray(p["axis"], float) / np.linalg.norm(p["axis"])
    cos_max = math.cos(math.radians(p["cone_deg"]))
    cos_t = 1.0 - rng.uniform() * (1.0 - cos_max)  # uniform in [cos_max, 1]: uniform on the cap
    phi = 2.0 * math.pi * rng.uniform()
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    sin_t = math.sqrt(max(0.0, 1.0 - cos_t * cos_t))
    direction = cos_t * axis + sin_t * (math.cos(phi) * e1 + math.sin(phi) * e2)
    size = p["magnitude_low"] + rng.uniform() * (p["magnitude_high"] - p["magnitude_low"])
    torques = rng.normal(0.0, p["torque_std"], 3) if p["torque_std"] > 0 else np.zeros(3)
    return [float(v) for v in np.r_[size * direction, torques]]


def vary_streams(master_seed: int, trial: int, count: int) -> list[np.random.Generator]:
    """The generators of a trial's ``count`` vary tables (module docstring)."""
    return [np.random.default_rng(np.random.SeedSequence(master_seed, spawn_key=(int(trial), VARY_STREAMS + j)))
            for j in range(count)]


def sample_tasks(varies: tuple[Vary, ...], master_seed: int, trial: int) -> dict[str, object]:
    """Trial ``trial``'s value of every vary key, in file order."""
    streams = vary_streams(master_seed, trial, len(varies))
    return {v.key: v.sample(rng) for v, rng in zip(varies, streams)}


def trial_overrides(values: dict[str, object]) -> list[str]:
    """The drawn values as ``--set`` settings (``KEY=VALUE``, the value in TOML)."""
    def toml(v) -> str:
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, list):
            return "[" + ", ".join(toml(x) for x in v) + "]"
        return repr(float(v))
    # a whole-number key (sensing.delay_samples) stays whole
    return [f"{key}={int(cast(int, value)) if SIGNAL_DOMAINS.get(key, (0, None))[1] == 'whole' else toml(value)}"
            for key, value in values.items()]


def vary_row(varies: tuple[Vary, ...], values: dict[str, object]) -> dict:
    """The drawn values by trials-table column."""
    out: dict = {}
    for v in varies:
        drawn = values[v.key]
        out.update(zip(v.columns(), drawn if isinstance(drawn, list) else [drawn]))
    return out


def vary_columns(varies: tuple[Vary, ...]) -> list[str]:
    """The trials-table columns of the drawn values, in file order."""
    return [c for v in varies for c in v.columns()]


# --- reading the tables ----------------------------------------------------------------

def parse_vary(source: str, tables: dict, resolved: dict) -> tuple[Vary, ...]:
    """The ``[montecarlo.vary]`` tables, validated; ``resolved``: the study's settings with
    their defaults (the file's value of each key)."""
    if not isinstance(tables, dict):
        fail(source, "[montecarlo]", f"vary must be a table of tables [montecarlo.vary.\"KEY\"], got {show(tables)}")
    out = []
    for key, t in tables.items():
        where = f'[montecarlo.vary."{key}"]'
        if key not in UNITS:
            known = ", ".join(f'"{k}"' for k in UNITS)
            fail(source, where, f"{key!r} cannot be drawn per trial; one of {known}")
        if not isinstance(t, dict):
            fail(source, where, f"must be a table with a distribution, got {show(t)}")
        section, name = key.split(".")
        value = resolved.get(section, {}).get(name)
        if value is None and key in SIGNAL_DOMAINS:
            value = SIGNAL_DOMAINS[key][0]
        if value is None:  # a section the file does not give (``[integral]``): the key's default
            value = DEFAULTS.get(section, {}).get(name)
        vary = _vary(source, where, key, t, value)
        if key in SIGNAL_DOMAINS:
            _check_signal_domain(source, where, vary, resolved)
        out.append(vary)
    return tuple(out)


def _check_signal_domain(source: str, where: str, vary: Vary, resolved: dict) -> None:
    """Refuse a distribution of a sensing or actuation key that can draw outside its domain
    (:data:`SIGNAL_DOMAINS`): one line now, not a failed trial later."""
    domain = SIGNAL_DOMAINS[vary.key][1]
    if domain is None:
        return
    name = vary.key.split(".")[1]
    if domain == "whole":
        values = vary.params.get("values") or []
        if vary.kind != "choice" or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                                            for v in values):
            fail(source, where, f"{name} takes whole numbers >= 0: distribution = \"choice\" with "
                                f"values such as [0, 1, 2]")
        return
    if vary.kind == "normal":
        fail(source, where, f"{name} must stay >= 0: use uniform, loguniform or choice")
    p = vary.params
    values = p["values"] if vary.kind == "choice" else [p["low"], p["high"]]
    if not all(is_number(v) for v in values):
        fail(source, where, f"{name} takes numbers, got {show(values)}")
    lo, hi = min(values), max(values)
    if lo < 0:
        fail(source, where, f"{name} must be >= 0, got {show(lo)}")
    if domain == "nyquist":
        rate = resolved.get("study", {}).get("control_rate")
        bound = 0.5 * (rate if is_number(rate) else 1.0 / resolved["study"]["dt"])
        if hi > bound:
            fail(source, where, f"{name} must be at most the Nyquist rate {bound:g} Hz of the "
                                f"control rate, got {show(hi)}")


def _numbers(source, where, t, name, value_is_six: bool, positive=False, size: int = 6) -> object:
    v = t.get(name)
    ok = (is_number(v) or (value_is_six and isinstance(v, list) and len(v) == size
                           and all(is_number(x) for x in v)))
    if ok and positive:
        ok = all(x > 0 for x in np.atleast_1d(v))
    if not ok:
        what = "a positive number" if positive else "a number"
        many = {3: " or three", 6: " or six"}.get(size, f" or {size}")
        fail(source, where, f"{name} must be {what}" + (many if value_is_six else "") + f", got {show(v)}")
    return [float(x) for x in v] if isinstance(v, list) else float(v)


def _vary(source: str, where: str, key: str, t: dict, value) -> Vary:
    kind = t.get("distribution")
    if kind not in VARY_KINDS:
        fail(source, where, f"distribution must be one of {' | '.join(repr(k) for k in VARY_KINDS)}, "
                            f"got {show(kind)}")
    allowed = ("distribution",) + VARY_KINDS[kind]
    for k in t:
        if k not in allowed:
            fail(source, where, f"unknown key {k!r} for a {kind} distribution; known: {', '.join(allowed)}")
    six = isinstance(value, list)
    size = len(value) if six else 1
    if isinstance(value, str) and kind != "choice":
        fail(source, where, f"{key} is a label: only distribution = \"choice\" applies")
    params: dict = {}
    if kind in ("uniform", "loguniform"):
        params["low"] = _numbers(source, where, t, "low", six, kind == "loguniform", size)
        params["high"] = _numbers(source, where, t, "high", six, kind == "loguniform", size)
        if np.ndim(params["low"]) != np.ndim(params["high"]):
            fail(source, where, "low and high must both be numbers or both six numbers")
        if not np.all(np.asarray(params["low"]) < np.asarray(params["high"])):
            fail(source, where, f"low must be below high, got low = {show(params['low'])}, "
                                f"high = {show(params['high'])}")
    elif kind == "normal":
        params["std"] = _numbers(source, where, t, "std", six, True, size)
        if "truncate" in t:
            params["truncate"] = _numbers(source, where, t, "truncate", False, positive=True)
    elif kind == "choice":
        values = t.get("values")
        if not isinstance(values, list) or not values:
            fail(source, where, f"values must be a non-empty list, got {show(values)}")
        params["values"] = values
    else:  # cone
        if key not in ("task.Fd", "environment.normal"):
            fail(source, where,
                 "distribution \"cone\" applies to \"task.Fd\" only (and a plane's \"environment.normal\")")
        if key == "environment.normal":  # a unit direction: no size, no torques
            for name in ("magnitude_low", "magnitude_high", "torque_std"):
                if name in t:
                    fail(source, where, f"{name} does not apply to a plane's normal (a unit direction)")
            t = {**t, "magnitude_low": 1.0, "magnitude_high": 1.0, "torque_std": 0.0}
        axis = t.get("axis")
        if not (isinstance(axis, list) and len(axis) == 3 and all(is_number(x) for x in axis)
                and any(x != 0 for x in axis)):
            fail(source, where, f"axis must be three numbers, not all zero, got {show(axis)}")
        params["axis"] = [float(x) for x in axis]
        for name in ("cone_deg", "magnitude_low", "magnitude_high", "torque_std"):
            v = t.get(name, math.nan)
            if not (is_number(v) and v >= 0):
                fail(source, where, f"{name} must be a number >= 0, got {show(t.get(name))}")
            params[name] = float(v)
        if not params["cone_deg"] <= 180.0:
            fail(source, where, f"cone_deg must be at most 180, got {show(t['cone_deg'])}")
        if not 0 < params["magnitude_low"] <= params["magnitude_high"]:
            fail(source, where, "magnitude_low must be > 0 and at most magnitude_high, got "
                                f"{show(t['magnitude_low'])} and {show(t['magnitude_high'])}")
    vary = Vary(key, kind, value, params)
    check_domain(source, where, vary)
    return vary


def _inside(values, domain: str) -> bool:
    v = np.asarray(values, float)
    return bool(np.all(v > 0.0) if domain == "positive" else np.all(v >= 0.0))


def check_domain(source: str, where: str, vary: Vary) -> None:
    """Refuse a distribution whose support leaves the key's domain (:data:`DOMAINS`), one line
    naming the key, the distribution and the domain. The supports: ``uniform`` ``[low, high]``;
    ``loguniform`` within ``(0, inf)`` (``low > 0``); ``normal`` the whole line, or the file's
    value ``+/- truncate std`` (a draw beyond is drawn again); ``choice`` its values."""
    domain = DOMAINS.get(vary.key)
    if domain is None:
        return
    p, kind, bound = vary.params, vary.kind, BOUNDS[domain]
    if kind == "uniform" and not _inside(p["low"], domain):
        fail(source, where, f"distribution \"uniform\" draws {vary.key} down to low = "
                            f"{show(p['low'])}, outside its domain ({vary.key} {bound})")
    if kind == "normal" and vary.value is not None:
        if p.get("truncate") is None:
            fail(source, where, f"distribution \"normal\" without truncate draws {vary.key} from "
                                f"-inf to inf, outside its domain ({vary.key} {bound}); give truncate "
                                f"(in std) with value - truncate*std {bound}")
        lowest = np.asarray(vary.value, float) - p["truncate"] * np.asarray(p["std"], float)
        if not _inside(lowest, domain):
            fail(source, where, f"distribution \"normal\" draws {vary.key} down to value - "
                                f"truncate*std = {show(lowest.tolist())}, "
                                f"outside its domain ({vary.key} {bound})")
    if kind == "choice":
        numbers = [x for v in p["values"] for x in (v if isinstance(v, list) else [v]) if is_number(x)]
        if not _inside(numbers, domain):
            fail(source, where, f"distribution \"choice\" has values {show(p['values'])} outside "
                                f"the domain of {vary.key} ({vary.key} {bound})")
