"""The ``[stability]`` section of a study file: the stability map's settings, validated.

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
``anchor_error_std``    grid of numbers >= 0, m: the size of the controller's base and
                        platform anchor errors, each a fixed draw (``anchor_seed``)
                        scaled by the value (:func:`~stewart_pin.model.parameters.with_anchor_errors`);
                        default ``[0.0]`` (the case's anchors).

``anchor_seed``         integer >= 0: the seed of that one draw; default ``0``.

``simulate``            integer >= 0: how many grid points (drawn without replacement,
                        seeded) are also simulated with the nonlinear plant to check the
                        linear verdict; default ``20`` (at most the grid size).

``seed``                integer >= 0: the seed of that draw; default ``0``.

``sim_duration``        number, s, > 0: the length of those simulations, a whole number of
                        control periods; default the case's duration (the study's, unless
                        the case overrides it).

A *grid* is either an array of distinct numbers (``[0.5, 1.0, 2.0]``, non-empty) or a
table ``{start = A, stop = B, num = N}`` meaning ``numpy.linspace(A, B, N)`` (``N``
integer >= 1; the range applies to ``start`` and ``stop``). The five grids make
``len(anchor) x len(platform) x len(leg) x len(gp) x len(gi)`` points. Anything else -- an unknown key,
a wrong type, a value out of range, a case that is not there or not ``eq13`` -- is one
:class:`~stewart_pin.errors.StudyError` line naming the file and ``[stability] KEY``. So is
a map above the size limits of :mod:`stewart_pin.studies.limits` (``docs/limits.md``): a grid of
more than ``MAX_MAP_POINTS`` values (a grid table's ``num`` is checked before the grid is
made) or five grids whose product is, more than ``MAX_SIMULATED_POINTS`` points to
simulate, a ``sim_duration`` above ``MAX_DURATION_S`` or of more than ``MAX_STEPS_PER_RUN``
integrator steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stewart_pin.control.registry import needs_gains
from stewart_pin.studies.limits import MAX_DURATION_S, MAX_MAP_POINTS, MAX_SIMULATED_POINTS, MAX_STEPS_PER_RUN
from stewart_pin.studies.reader import DEFAULT_GROUP
from stewart_pin.studies.validation import at_most, did_you_mean, fail, integer, is_integer, is_number, show

WHERE = "[stability]"
KEYS = ("case", "anchor_error_std", "platform_mass_ratio", "leg_mass_ratio", "gp_times_fd",
        "gi_times_fd", "anchor_seed", "simulate", "seed", "sim_duration")
GRID_KEYS = ("start", "stop", "num")
DEFAULT_GRIDS = {
    "platform_mass_ratio": (0.1, 3.0, 10),
    "leg_mass_ratio": (0.1, 3.0, 10),
    "gp_times_fd": (-200.0, 400.0, 10),
    "gi_times_fd": (100.0, 2000.0, 10),
}
"""``(start, stop, num)`` of the default grids (``numpy.linspace``)."""
ANCHOR_GRID = "anchor_error_std"
DEFAULT_ANCHOR_GRID = (0.0, 0.0, 1)
"""The default anchor-error grid: ``[0.0]``, the case's own anchors."""
GRID_RANGES = {"platform_mass_ratio": "positive", "leg_mass_ratio": "positive",
               "gp_times_fd": "any", "gi_times_fd": "any", ANCHOR_GRID: "nonnegative"}
DEFAULT_SIMULATE = 20
DEFAULT_SEED = 0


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
    anchor_error_std: tuple[float, ...] = (0.0,)
    anchor_seed: int = 0

    @property
    def grid_shape(self) -> tuple[int, int, int, int]:
        """The four mass and gain grids' lengths (the anchor grid's: ``len(anchor_error_std)``)."""
        return (len(self.platform_mass_ratio), len(self.leg_mass_ratio),
                len(self.gp_times_fd), len(self.gi_times_fd))

    @property
    def anchor_swept(self) -> bool:
        """Whether the map sweeps anchor errors (any grid value but a single 0)."""
        return self.anchor_error_std != (0.0,)

    @property
    def grid_size(self) -> int:
        return len(self.anchor_error_std) * int(np.prod(self.grid_shape))

    @property
    def simulated(self) -> int:
        """The number of points actually simulated (``simulate``, at most the grid)."""
        return min(self.simulate, self.grid_size)

    def resolved(self) -> dict:
        """Every value used, as plain Python (for the report)."""
        return {"case": self.case, **{k: list(getattr(self, k)) for k in DEFAULT_GRIDS},
                ANCHOR_GRID: list(self.anchor_error_std), "anchor_seed": self.anchor_seed,
                "simulate": self.simulate, "seed": self.seed, "sim_duration": self.sim_duration}


def _fail(source: str, key: str | None, text: str):
    fail(source, WHERE if key is None else f"{WHERE} {key}", text)


def _in_range(value: float, rng: str) -> bool:
    if rng == "nonnegative":
        return value >= 0.0
    return value > 0.0 if rng == "positive" else True


RANGE_WORDS = {"positive": ("positive numbers", "a positive number"),
               "nonnegative": ("numbers >= 0", "a number >= 0"), "any": ("numbers", "a number")}


def _grid(source: str, table: dict, key: str) -> tuple[float, ...]:
    rng = GRID_RANGES[key]
    what, one = RANGE_WORDS[rng]
    form = (f"must be a non-empty array of distinct {what} or a table "
            "{start = A, stop = B, num = N} (numpy.linspace)")
    if key not in table:
        start, stop, num = DEFAULT_ANCHOR_GRID if key == ANCHOR_GRID else DEFAULT_GRIDS[key]
        return tuple(float(v) for v in np.linspace(start, stop, num))
    value = table[key]
    if isinstance(value, dict):
        for k in value:
            if k not in GRID_KEYS:
                _fail(source, key, f"has an unknown key {k!r}{did_you_mean(k, GRID_KEYS)}; a grid table has "
                                   f"{', '.join(GRID_KEYS)}")
        for k in GRID_KEYS:
            if k not in value:
                _fail(source, key, f"needs {k}: a grid table is {{start = A, stop = B, num = N}}")
        for k in ("start", "stop"):
            v = value[k]
            if not is_number(v) or not _in_range(float(v), rng):
                _fail(source, key, f"{k} must be {one}, got {show(v)}")
        num = value["num"]
        if not (is_integer(num) and num >= 1):
            _fail(source, key, f"num must be an integer >= 1, got {show(num)}")
        at_most(source, f"{WHERE} {key}", "num", num, MAX_MAP_POINTS, "MAX_MAP_POINTS")
        if num > 1 and float(value["start"]) == float(value["stop"]):
            _fail(source, key, f"start = stop = {float(value['start']):g} with num = {num} "
                               "repeats one value")
        values = np.linspace(float(value["start"]), float(value["stop"]), num)
    elif isinstance(value, list):
        if not value or not all(is_number(v) and _in_range(float(v), rng) for v in value):
            _fail(source, key, f"{form}, got {show(value)}")
        values = np.array(value, float)
        if len(np.unique(values)) != len(values):
            _fail(source, key, f"repeats a value: {show(value)}")
    else:
        _fail(source, key, f"{form}, got {show(value)}")
    return tuple(float(v) for v in values)


def _case(source: str, table: dict, study):
    eq13 = [c.name for c in study.cases if needs_gains(c.law)]
    if "case" in table:
        name = table["case"]
        if not isinstance(name, str) or not name.strip():
            _fail(source, "case", f"must be the name of a case (a string), got {show(name)}")
        names = [c.name for c in study.cases]
        if name not in names:
            hint = did_you_mean(name, names)
            _fail(source, "case", f"{name!r} names no case of the study{hint}; its eq13 cases: "
                                  f"{', '.join(eq13) or 'none'}")
        case = study.case(name)
        if not needs_gains(case.law):
            _fail(source, "case", f"{name!r} is an {case.law} case; the stability map sweeps "
                                  f"Eq. 13's gains, so the case must have law = \"eq13\" "
                                  f"(eq13 cases: {', '.join(eq13) or 'none'})")
    else:
        main = [c for c in study.cases if needs_gains(c.law)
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
    from stewart_pin.simulation.case import samples_per_period

    source = str(source)
    if raw is None:
        return None
    if not isinstance(raw, dict):
        _fail(source, None, f"must be a table (a [stability] section), got {show(raw)}")
    for key in raw:
        if key not in KEYS:
            _fail(source, None, f"unknown key {key!r}{did_you_mean(key, KEYS)}; known keys: "
                                f"{', '.join(KEYS)}")
    case = _case(source, raw, study)
    grids = {key: _grid(source, raw, key) for key in (*DEFAULT_GRIDS, ANCHOR_GRID)}
    size = int(np.prod([len(g) for g in grids.values()]))
    at_most(source, WHERE, "the map's points (anchor_error_std x platform_mass_ratio x "
            "leg_mass_ratio x gp_times_fd x gi_times_fd)", size, MAX_MAP_POINTS, "MAX_MAP_POINTS")
    anchor_seed = integer(source, raw, "anchor_seed", WHERE, DEFAULT_SEED)
    simulate = integer(source, raw, "simulate", WHERE, DEFAULT_SIMULATE)
    at_most(source, WHERE, "simulate", simulate, MAX_SIMULATED_POINTS, "MAX_SIMULATED_POINTS")
    seed = integer(source, raw, "seed", WHERE, DEFAULT_SEED)
    duration = raw.get("sim_duration", case.duration)
    if not is_number(duration) or not float(duration) > 0.0:
        _fail(source, "sim_duration", f"must be a positive number (s), got {show(duration)}")
    duration = float(duration)
    at_most(source, WHERE, "sim_duration", duration, MAX_DURATION_S, "MAX_DURATION_S", "s")
    at_most(source, WHERE, "sim_duration / dt", duration / case.dt,
            MAX_STEPS_PER_RUN, "MAX_STEPS_PER_RUN", "integrator steps")
    period = case.dt * samples_per_period(case)
    ratio = duration / period
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * max(ratio, 1.0):
        _fail(source, "sim_duration", f"{duration:g} s is not a whole number of control "
                                      f"periods of {period:g} s")
    return StabilitySettings(case.name, simulate=simulate, seed=seed, sim_duration=duration,
                             anchor_seed=anchor_seed, **grids)
