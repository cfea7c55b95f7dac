r"""Monte Carlo parameter-error studies: many trials of wrong estimates, every law, stored safely.

The paper shows one set of wrong estimates (Table 1); a Monte Carlo study draws thousands
of plausible ones and runs every law of the study with each, so that one sees how each law
behaves over the distribution of modelling errors. :func:`load_montecarlo` reads a study
file, :func:`run_montecarlo` runs it (local worker processes or a Dask cluster) into an
output folder, chunk by chunk, and (re)builds the tables and figures from the chunks.

Study file
----------
A TOML file with the closed-loop sections of a normal study, read, validated and
defaulted by :mod:`stewart_pin.studies` exactly as there -- ``[study]`` (``name``,
``description``, ``duration``, ``dt``, ``control_rate``; no ``reference``: the reference
is fixed, see below), ``[impedance]``, ``[environment]``, ``[task]``,
``[varying_stiffness]`` (its gains are required when ``eq13`` is one of the laws),
``[sensing]`` (the noise levels every trial uses unless ``[montecarlo.errors]`` draws
them; no ``seed``: each trial's noise seed comes from its own stream) -- and no
``[estimates]`` nor ``[[case]]`` (the estimates are drawn, the cases are the laws), plus:

``[montecarlo]`` (required)
    ``trials``      integer > 0, required: the number of trials (``--trials`` overrides it).
    ``seed``        integer >= 0; default ``0``: the master seed.
    ``laws``        array of ``"eq9"``, ``"eq10"``, ``"eq13"``, non-empty, no repeats;
                    default all three. Every trial runs every law with the same estimates.
    ``chunk_size``  integer > 0; default ``10``: trials per stored chunk.

``[montecarlo.errors.NAME]`` -- one table per uncertain parameter; a parameter not listed
is exact (the estimate is the actual value). NAME and what the drawn value ``e`` means:

    ``platform_mass``, ``upper_leg_mass``, ``lower_leg_mass``
        relative error: estimate = actual x (1 + e) (each leg mass is one value shared by
        the six legs).
    ``platform_inertia``, ``upper_leg_inertia``, ``lower_leg_inertia``
        relative error of the inertia: the ``*_inertia_scale`` of
        :class:`~stewart_pin.parameters.StewartParameters` becomes ``1 + e``, on top of
        the scaling with the (estimated) mass.
    ``platform_com``
        absolute offset of the platform's centre of mass, m, one draw per coordinate
        ``x, y, z`` (platform axes).
    ``upper_leg_com``, ``lower_leg_com``
        absolute offset of the leg's centre of mass along the leg, m (one value shared by
        the six legs).
    ``base_anchors``, ``platform_anchors``
        absolute offsets of the anchor points (universal / spherical joint centres), m,
        one independent draw per leg and coordinate (6 x 3 values).
    ``noise_l``, ``noise_ld``, ``noise_Fe``
        the standard deviation of the sensor noise (m, m/s, N and N m) that every law of
        the trial uses; ``fixed`` is the common case. A noise level given here must not
        also be given in ``[sensing]``.

Each table has ``distribution`` and its keys:

    ``"uniform"``    ``low``, ``high`` (numbers, ``low < high``).
    ``"normal"``     ``std`` (> 0), ``mean`` (default 0), ``truncate`` (> 0, in std units:
                     draws outside ``mean +/- truncate std`` are redrawn). ``truncate`` is
                     required for a mass or an inertia, with ``1 + mean - truncate std >
                     0``, and for a noise level, with ``mean - truncate std >= 0``.
    ``"lognormal"``  ``sigma`` (> 0), ``mu`` (default 0): a factor ``f = exp(N(mu,
                     sigma))``; a relative error is ``e = f - 1``, a noise level is ``f``
                     itself. Not for the offsets (they are signed lengths).
    ``"fixed"``      ``value``: every trial the same.

A distribution that can make a mass or an inertia non-positive (uniform ``low <= -1``,
fixed ``value <= -1``, normal without ``truncate`` or with too wide a one) or a noise
level negative is an error, like an unknown key, a wrong type or a non-positive trial
count: one :class:`~stewart_pin.errors.StudyError` line naming the file and the key,
before any trial runs, e.g. ``studies/x.toml: [montecarlo.errors.platform_mass] low must
be > -1 (a mass cannot be non-positive), got -1.5``.

Trials and their streams
------------------------
Trial ``i`` (``0 <= i < trials``) draws everything from its own stream
``numpy.random.SeedSequence(seed, spawn_key=(i,))`` -- identical to the ``i``-th child of
``SeedSequence(seed).spawn(trials)`` -- so a trial's draws depend only on the master seed
and ``i``: not on the number of workers, the order of completion, nor on how many trials
the study has. That stream is split again (``spawn``) into one child per entry of
:data:`ERROR_NAMES` (in that order, whether the parameter is drawn or not: adding an
error to a file leaves the draws of the others unchanged) and one last child whose first
32-bit word is the trial's noise seed (column ``seed``, the ``[sensing]`` seed of every
law of the trial). The estimates are :data:`~stewart_pin.parameters.ACTUAL` with the
drawn errors applied; the plant always has the actual parameters.

Every law of ``laws`` then runs with those estimates (a :class:`~stewart_pin.simulation.Case`
per law, ``params_name = f"trial{i}"``), is reduced to the metrics of
:func:`~stewart_pin.metrics.case_metrics` and gets the linear stability verdict of
``stewart_pin.stability.linear_verdict``. The RMS force difference is taken against the
*reference*: Eq. 9 with the exact parameters and no noise, under the study's settings,
simulated once per run by the main process. A law that diverges, raises, or whose verdict
fails is a row with its status and reason; the study goes on. ``status`` is that of
:func:`~stewart_pin.simulation.run_case` (``ok``, ``diverged``, ``out_of_reach``, ...),
``error`` when the run raised (the reason names the exception), or ``verdict_failed``
when the run ended ok but the linear verdict raised (the metrics are kept, the verdict
columns are empty); the runs that *ended ok* are those with ``ok`` or
``verdict_failed`` (:data:`RUN_OK`).

Output folder
-------------
``manifest.json``
    what made the folder: the sha256 of the study file's bytes, the trial count asked for
    (``trials``; ``trials_override`` is the ``--trials`` value, if any), the master seed,
    the laws, the resolved settings.
``chunks/chunk-NNNNN.parquet``
    finished trials, every row of a trial in one chunk, written atomically (temporary
    file + ``os.replace``) when ``chunk_size`` trials are done or :data:`FLUSH_SECONDS`
    after the last chunk, so a killed run loses only the trials in flight. Each row also
    holds ``Fe_z_series``: the contact force ``Fe_z`` every :data:`SERIES_STEP_S` (at least
    every control sample) from ``t = 0``, for the force envelope.
``trials.parquet``, ``trials.csv``
    one row per trial and law, sorted by trial then law (in the order eq9, eq10, eq13):
    :data:`TRIAL_COLUMNS` then the sampled values :func:`error_columns` (``err_<NAME>``
    for scalars; ``err_platform_com_x|y|z``; the anchors flattened as
    ``err_base_anchor<k>_x|y|z`` and ``err_platform_anchor<k>_x|y|z``, leg ``k = 1..6``;
    zero when exact) and the noise levels used ``noise_l``, ``noise_ld``, ``noise_Fe``.
``summary.csv``
    per law and metric of :data:`SUMMARY_METRICS`: ``n`` (finite values), ``mean``,
    ``std``, ``p5``, ``p50``, ``p95`` over the trials whose run ended ok
    (``max_real_pole``: over every trial with a verdict), with per law ``trials``,
    ``share_ok`` (status ``ok``), ``share_settled`` (both over all trials) and
    ``share_linear_stable`` (over the trials with a verdict).
``envelope.csv``
    per law and time ``t`` of the force series: ``n`` (trials whose run ended ok and
    reached ``t``), ``p5``, ``p50``, ``p95`` of ``Fe_z`` over them.
``boxplots.png``, ``force_envelope.png``
    the main metrics per law as box plots; the contact-force envelope (p5-p95 band and
    median over time) per law, with the reference.

A trial has *settled* (column ``settled``) when its run ended ok and the contact force
stayed within the 2 % band of the metrics' settling time over at least the last
``1 - SETTLED_FRACTION`` of the run (``settling_time_s <= SETTLED_FRACTION t_end_s``).
``wall_time_s`` is the only column that differs between two runs of the same study.

``run_montecarlo(..., resume=True)`` reads the chunks, skips the finished trials and runs
the others; it refuses a folder whose manifest has another study hash (the hash is of the
file's bytes; a ``--trials`` override is recorded apart, so it can change on resume: without
one, a resumed study keeps the trial count it was started with). Trials beyond the count
asked for stay in the chunks but not in the tables. Without ``resume``, a folder that
already holds a study is an error that suggests ``--resume``.

Execution
---------
Local workers are ``spawn``-ed processes (``concurrent.futures.ProcessPoolExecutor``), so a
script that calls :func:`run_montecarlo` with more than one worker needs the usual
``if __name__ == "__main__":`` guard; each worker loads the model once, ignores Ctrl-C (the
main process stops them and saves what finished) and exits when the main process is
killed. With ``scheduler``, the study is scattered once to a Dask cluster and the trials
are submitted as tasks (``stewart_pin`` must be importable on its workers; the trials are
CPU-bound Python, so give the Dask workers one thread each, e.g. ``dask worker ADDRESS
--nworkers N --nthreads 1``). At most two trials per worker thread are in flight at a
time.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
import math
import os
import re
import signal
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import numpy as np
import pandas as pd

from . import __version__
from .errors import StewartPinError, StudyError
from .export import atomic_write, write_csv, write_json
from .metrics import METRIC_COLUMNS, case_metrics
from .parameters import ACTUAL, N_LEGS, StewartParameters
from .sensing import SensorNoise
from .simulation import LAWS, Case, CaseResult, samples_per_period
from .studies import NOISE_KEYS, STUDY_KEYS, _is_number, _one_line, _show, parse_study, read_toml

FORMAT = "stewart-pin-montecarlo/1"
"""Format tag of ``manifest.json``."""

SECTIONS = ("study", "impedance", "environment", "task", "varying_stiffness", "sensing",
            "montecarlo")
MC_STUDY_KEYS = tuple(k for k in STUDY_KEYS if k != "reference")
MONTECARLO_KEYS = ("trials", "seed", "laws", "chunk_size", "errors")
DEFAULT_CHUNK_SIZE = 10
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std", "truncate"),
                 "lognormal": ("sigma", "mu"), "fixed": ("value",)}
"""Distribution kinds and their keys (besides ``distribution``)."""

FLUSH_SECONDS = 5.0
"""A chunk is written at the latest this long after the previous one (when a trial ends)."""
SERIES_STEP_S = 0.005
"""Sampling step of the stored ``Fe_z`` series (the control period if that is longer)."""
SETTLED_FRACTION = 0.9
"""``settled``: the run ended ok and ``settling_time_s <= SETTLED_FRACTION * t_end_s``."""
RUN_OK = ("ok", "verdict_failed")
"""Statuses of a simulation that ended ok (``verdict_failed``: only the linear verdict failed)."""

DASK_CONNECT_TIMEOUT_S = 10
"""How long ``--scheduler`` waits for the scheduler to answer."""

COORDS = ("x", "y", "z")


@dataclass(frozen=True)
class ErrorParameter:
    """An uncertain parameter: its kind (``mass``, ``inertia``, ``offset``, ``noise``),
    the shape of one draw, and the field it changes."""

    name: str
    kind: str
    shape: tuple
    field: str

    @property
    def columns(self) -> list[str]:
        """Its columns in the trials table."""
        if self.kind == "noise":
            return [self.name]
        if self.shape == ():
            return [f"err_{self.name}"]
        if self.shape == (3,):
            return [f"err_{self.name}_{c}" for c in COORDS]
        stem = self.name[:-1]  # base_anchors -> base_anchor
        return [f"err_{stem}{k}_{c}" for k in range(1, N_LEGS + 1) for c in COORDS]


ERROR_PARAMETERS = {p.name: p for p in (
    ErrorParameter("platform_mass", "mass", (), "platform_mass"),
    ErrorParameter("upper_leg_mass", "mass", (), "upper_leg_mass"),
    ErrorParameter("lower_leg_mass", "mass", (), "lower_leg_mass"),
    ErrorParameter("platform_inertia", "inertia", (), "platform_inertia_scale"),
    ErrorParameter("upper_leg_inertia", "inertia", (), "upper_leg_inertia_scale"),
    ErrorParameter("lower_leg_inertia", "inertia", (), "lower_leg_inertia_scale"),
    ErrorParameter("platform_com", "offset", (3,), "platform_com_offset"),
    ErrorParameter("upper_leg_com", "offset", (), "upper_leg_com_offset"),
    ErrorParameter("lower_leg_com", "offset", (), "lower_leg_com_offset"),
    ErrorParameter("base_anchors", "offset", (N_LEGS, 3), "base_anchor_offsets"),
    ErrorParameter("platform_anchors", "offset", (N_LEGS, 3), "platform_anchor_offsets"),
    ErrorParameter("noise_l", "noise", (), "l"),
    ErrorParameter("noise_ld", "noise", (), "ld"),
    ErrorParameter("noise_Fe", "noise", (), "Fe"),
)}
ERROR_NAMES = tuple(ERROR_PARAMETERS)
"""The names of ``[montecarlo.errors.NAME]``, in the order of the trial's child streams."""

TRIAL_COLUMNS = (("trial", "law", "seed", "status", "reason", "settled")
                 + tuple(c for c in METRIC_COLUMNS
                         if c not in ("case", "law", "params", "group", "status", "reason",
                                      "settled", "reference_case"))
                 + ("linear_stable", "max_real_pole"))
"""The first columns of the trials table (then :func:`error_columns`)."""

SUMMARY_METRICS = ("final_force_z_N", "force_overshoot_pct", "settling_time_s", "final_z_m",
                   "ss_impedance_error", "peak_leg_force_N", "rms_force_diff_to_reference_N",
                   "min_stiffness_z", "time_stiffness_negative_s", "max_real_pole",
                   "wall_time_s")
"""The metrics summarised per law in ``summary.csv``."""

SERIES_COLUMN = "Fe_z_series"


def error_columns() -> list[str]:
    """The columns of the sampled values, in :data:`ERROR_NAMES` order."""
    return [c for p in ERROR_PARAMETERS.values() for c in p.columns]


def trial_columns() -> list[str]:
    """Every column of ``trials.parquet``, in order."""
    return list(TRIAL_COLUMNS) + error_columns()


# --- distributions ------------------------------------------------------------------------

@dataclass(frozen=True)
class Distribution:
    """One ``[montecarlo.errors.NAME]`` table: its kind and parameters (NaN when unused)."""

    kind: str
    low: float = math.nan
    high: float = math.nan
    mean: float = 0.0
    std: float = math.nan
    truncate: float | None = None
    sigma: float = math.nan
    mu: float = 0.0
    value: float = math.nan

    def sample(self, rng: np.random.Generator, size: int, lognormal_offset: float = 1.0) -> np.ndarray:
        """``size`` draws; ``lognormal`` gives ``exp(N(mu, sigma)) - lognormal_offset``."""
        if self.kind == "fixed":
            return np.full(size, self.value)
        if self.kind == "uniform":
            return rng.uniform(self.low, self.high, size)
        if self.kind == "lognormal":
            return np.exp(rng.normal(self.mu, self.sigma, size)) - lognormal_offset
        out = rng.normal(self.mean, self.std, size)
        if self.truncate is not None:
            bound = self.truncate * self.std
            bad = np.abs(out - self.mean) > bound
            while bad.any():
                out[bad] = rng.normal(self.mean, self.std, int(bad.sum()))
                bad = np.abs(out - self.mean) > bound
        return out

    def record(self) -> dict:
        """The table as the manifest records it (only its own keys)."""
        keys = DISTRIBUTIONS[self.kind]
        out = {"distribution": self.kind}
        for k in keys:
            v = getattr(self, k)
            if v is not None:
                out[k] = v
        return out


# --- the study ----------------------------------------------------------------------------

@dataclass(frozen=True)
class MonteCarloStudy:
    """A loaded Monte Carlo study: the law templates, the error distributions, provenance.

    ``cases``: one template :class:`~stewart_pin.simulation.Case` per law (exact
    parameters, the ``[sensing]`` noise); a trial replaces its name, parameters, noise and
    seed. ``trials`` is the count to run (the file's, or the ``--trials`` override in
    ``trials_override``). ``sha256``: of the study file's bytes.
    """

    name: str
    description: str
    path: Path | None
    source: str
    sha256: str
    trials: int
    trials_in_file: int
    trials_override: int | None
    seed: int
    laws: tuple[str, ...]
    chunk_size: int
    errors: dict
    cases: dict
    noise: SensorNoise
    resolved: dict
    reference: pd.DataFrame | None = None

    def with_reference(self, reference: pd.DataFrame | None) -> "MonteCarloStudy":
        return dataclasses.replace(self, reference=reference)

    @property
    def duration(self) -> float:
        return next(iter(self.cases.values())).duration

    @property
    def series_every(self) -> int:
        """Keep every ``series_every``-th control sample in the stored force series."""
        case = next(iter(self.cases.values()))
        period = case.dt * samples_per_period(case)
        return max(1, int(round(SERIES_STEP_S / period)))

    @property
    def series_step(self) -> float:
        case = next(iter(self.cases.values()))
        return case.dt * samples_per_period(case) * self.series_every


def load_montecarlo(path, trials: int | None = None) -> MonteCarloStudy:
    """Read and validate a Monte Carlo study file; ``trials`` overrides ``[montecarlo] trials``.

    Every problem is one :class:`~stewart_pin.errors.StudyError` line naming the file and
    the key.
    """
    path = Path(path)
    source = str(path)
    data, raw = read_toml(path)
    return _parse(data, source, path, hashlib.sha256(raw).hexdigest(), trials)


def parse_montecarlo(data: dict, source: str = "<study>", trials: int | None = None) -> MonteCarloStudy:
    """Validate an already parsed study (the ``dict`` of ``tomllib``); its hash is that of
    its canonical JSON."""
    digest = hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()
    return _parse(data, source, None, digest, trials)


def _fail(source: str, where: str, text: str):
    raise StudyError(_one_line(f"{source}: {where} {text}"))


def _integer(source, table, key, where, default=None, minimum=0, required=False) -> int:
    if key not in table:
        if required or default is None:
            _fail(source, where, f"{key} is required")
        return default
    value = table[key]
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= minimum):
        what = "an integer > 0" if minimum == 1 else f"an integer >= {minimum}"
        _fail(source, where, f"{key} must be {what}, got {_show(value)}")
    return int(value)


def _check_keys(source, table: dict, known, where: str) -> None:
    for key in table:
        if key not in known:
            hint = difflib.get_close_matches(key, list(known), n=1)
            hint = f" (did you mean {hint[0]!r}?)" if hint else ""
            _fail(source, f"{where}:", f"unknown key {key!r}{hint}; known keys: {', '.join(known)}")


def _table(source, data: dict, key: str, where: str, required: bool = False) -> dict:
    value = data.get(key)
    if value is None:
        if required:
            _fail(source, where, "section is required")
        return {}
    if not isinstance(value, dict):
        _fail(source, where, f"must be a table, got {_show(value)}")
    return value


def _parse(data, source: str, path: Path | None, sha256: str, trials_override) -> MonteCarloStudy:
    if not isinstance(data, dict):
        raise StudyError(f"{source}: a study must be a table, got {_show(data)}")
    for key, value in data.items():
        if key not in SECTIONS:
            if key in ("estimates", "case"):
                raise StudyError(f"{source}: a Monte Carlo study has no [estimates] or [[case]] "
                                 f"(found {'[[case]]' if key == 'case' else '[estimates]'}): the "
                                 "estimates are drawn from [montecarlo.errors.NAME], the cases "
                                 "are the [montecarlo] laws")
            hint = difflib.get_close_matches(key, list(SECTIONS), n=1)
            hint = f" (did you mean [{hint[0]}]?)" if hint else ""
            what = f"unknown section [{key}]" if isinstance(value, dict) else \
                f"unknown top-level key {key!r}"
            raise StudyError(f"{source}: {what}{hint}; known sections: "
                             f"{', '.join(f'[{s}]' for s in SECTIONS)}")

    mc = _table(source, data, "montecarlo", "[montecarlo]", required=True)
    _check_keys(source, mc, MONTECARLO_KEYS, "[montecarlo]")
    trials_in_file = _integer(source, mc, "trials", "[montecarlo]", minimum=1, required=True)
    seed = _integer(source, mc, "seed", "[montecarlo]", default=0, minimum=0)
    chunk_size = _integer(source, mc, "chunk_size", "[montecarlo]", default=DEFAULT_CHUNK_SIZE,
                          minimum=1)
    laws = mc.get("laws", list(LAWS))
    if (not isinstance(laws, list) or not laws or not all(isinstance(v, str) for v in laws)
            or any(v not in LAWS for v in laws)):
        _fail(source, "[montecarlo]", f"laws must be a non-empty array of "
              f"{', '.join(repr(v) for v in LAWS)}, got {_show(laws)}")
    if len(set(laws)) != len(laws):
        _fail(source, "[montecarlo]", f"laws must not repeat a law, got {_show(laws)}")
    laws = tuple(laws)
    if trials_override is not None:
        if not (isinstance(trials_override, int) and not isinstance(trials_override, bool)
                and trials_override > 0):
            raise StudyError(f"--trials must be an integer > 0, got {trials_override!r}")
    errors_t = _table(source, mc, "errors", "[montecarlo.errors]")
    errors = {}
    for name, table in errors_t.items():
        where = f"[montecarlo.errors.{name}]"
        if name not in ERROR_PARAMETERS:
            hint = difflib.get_close_matches(name, list(ERROR_NAMES), n=1)
            hint = f" (did you mean {hint[0]!r}?)" if hint else ""
            _fail(source, "[montecarlo.errors]:", f"unknown parameter {name!r}{hint}; known: "
                  f"{', '.join(ERROR_NAMES)}")
        if not isinstance(table, dict):
            _fail(source, "[montecarlo.errors]", f"{name} must be a table {where} with a "
                  f"distribution, got {_show(table)}")
        errors[name] = _distribution(source, where, table, ERROR_PARAMETERS[name])

    # the shared closed-loop sections, through the normal study loader
    st = _table(source, data, "study", "[study]", required=True)
    _check_keys(source, st, MC_STUDY_KEYS, "[study]")
    sensing = _table(source, data, "sensing", "[sensing]")
    if "seed" in sensing:
        _fail(source, "[sensing]", "seed is not used by a Monte Carlo study (each trial's "
              "noise seed comes from its own stream of [montecarlo] seed)")
    for key in NOISE_KEYS:
        if key in sensing and key in errors:
            _fail(source, f"[montecarlo.errors.{key}]", f"{key} is also given in [sensing]; "
                  "give it in one place")
    vs = data.get("varying_stiffness")
    if "eq13" in laws and vs is None:
        _fail(source, "[varying_stiffness]", "section is required: eq13 (one of the "
              "[montecarlo] laws) needs Gp (or gp_times_fd) and GI (or gi_times_fd)")
    if "eq13" in laws and isinstance(vs, dict):
        for direct, scaled in (("Gp", "gp_times_fd"), ("GI", "gi_times_fd")):
            if direct not in vs and scaled not in vs:
                _fail(source, "[varying_stiffness]", f"eq13 (one of the [montecarlo] laws) "
                      f"needs {direct}: give {direct} or {scaled}")
    shared = {k: v for k, v in data.items() if k != "montecarlo"}
    shared["case"] = [{"name": law, "law": law, "params": "exact"} for law in laws]
    try:
        study = parse_study(shared, source)
    except StudyError as err:
        text = re.sub(r"\[\[case\]\] \d+ \((eq9|eq10|eq13)\):?", r"[montecarlo] laws (\1):",
                      str(err))
        raise StudyError(text) from None
    cases = {c.law: c for c in study.cases}
    noise = next(iter(cases.values())).noise

    resolved = {k: v for k, v in study.resolved.items()
                if k not in ("cases", "estimates", "source")}
    resolved["study"] = {k: v for k, v in resolved["study"].items() if k != "reference"}
    resolved["sensing"] = {k: v for k, v in resolved["sensing"].items() if k != "seed"}
    resolved["laws"] = {c.law: {k: v for k, v in r.items()
                                if k not in ("name", "params", "group", "noise", "seed")}
                        for c, r in zip(study.cases, study.resolved["cases"])}
    resolved["montecarlo"] = {"trials": trials_in_file, "seed": seed, "laws": list(laws),
                              "chunk_size": chunk_size,
                              "errors": {k: d.record() for k, d in errors.items()}}
    trials = trials_override if trials_override is not None else trials_in_file
    return MonteCarloStudy(
        name=study.name, description=study.description, path=path, source=source,
        sha256=sha256, trials=trials, trials_in_file=trials_in_file,
        trials_override=trials_override, seed=seed, laws=laws, chunk_size=chunk_size,
        errors=errors, cases=cases, noise=noise, resolved=resolved)


def _distribution(source: str, where: str, t: dict, param: ErrorParameter) -> Distribution:
    kind = t.get("distribution")
    if kind is None:
        _fail(source, where, f"distribution is required (one of {', '.join(DISTRIBUTIONS)})")
    if kind not in DISTRIBUTIONS:
        _fail(source, where, f"distribution must be one of "
              f"{' | '.join(repr(k) for k in DISTRIBUTIONS)}, got {_show(kind)}")
    keys = DISTRIBUTIONS[kind]
    _check_keys(source, t, ("distribution",) + keys, where)

    def number(key, default=None, rng="any"):
        if key not in t:
            if default is None:
                _fail(source, where, f"{key} is required for a {kind} distribution")
            return default
        v = t[key]
        ok = _is_number(v) and {"any": True, "positive": _is_number(v) and v > 0}[rng]
        if not ok:
            what = "a positive number" if rng == "positive" else "a number"
            _fail(source, where, f"{key} must be {what}, got {_show(v)}")
        return float(v)

    what = {"mass": "a mass cannot be non-positive", "inertia": "an inertia cannot be "
            "non-positive", "noise": "a noise level cannot be negative"}.get(param.kind)
    if kind == "lognormal" and param.kind == "offset":
        _fail(source, where, "distribution \"lognormal\" applies to relative errors (masses, "
              "inertias) and noise levels, not to offsets (m); use uniform, normal or fixed")
    if kind == "fixed":
        d = Distribution(kind, value=number("value"))
        lo = d.value
    elif kind == "uniform":
        d = Distribution(kind, low=number("low"), high=number("high"))
        if not d.low < d.high:
            _fail(source, where, f"low must be below high, got low = {d.low:g}, "
                  f"high = {d.high:g} (use distribution = \"fixed\" for a constant)")
        lo = d.low
    elif kind == "lognormal":
        d = Distribution(kind, sigma=number("sigma", rng="positive"), mu=number("mu", 0.0))
        lo = None
    else:
        mean, std = number("mean", 0.0), number("std", rng="positive")
        truncate = number("truncate", rng="positive") if "truncate" in t else None
        d = Distribution(kind, mean=mean, std=std, truncate=truncate)
        if what is not None and truncate is None:
            cond = ("1 + mean - truncate*std > 0" if param.kind != "noise"
                    else "mean - truncate*std >= 0")
            _fail(source, where, f"truncate is required ({what}): draws beyond mean +/- "
                  f"truncate*std are redrawn, with {cond}")
        lo = None if truncate is None else mean - truncate * std
    if what is not None and lo is not None:
        key = {"fixed": "value", "uniform": "low", "normal": "truncate"}[kind]
        if param.kind == "noise":
            bad = lo < 0.0
            bound = ">= 0"
        else:
            bad = not (1.0 + lo > 0.0)
            bound = "> -1"
        if bad:
            if kind == "normal":
                _fail(source, where, f"truncate = {d.truncate:g} is too wide ({what}): "
                      f"mean - truncate*std = {lo:g} must be {bound}")
            _fail(source, where, f"{key} must be {bound} ({what}), got {_show(t[key])}")
    return d


# --- one trial ----------------------------------------------------------------------------

def trial_seed_sequence(master_seed: int, trial: int) -> np.random.SeedSequence:
    """The stream of trial ``trial``: ``SeedSequence(master_seed, spawn_key=(trial,))``,
    the same as ``SeedSequence(master_seed).spawn(n)[trial]`` for any ``n > trial``."""
    return np.random.SeedSequence(master_seed, spawn_key=(int(trial),))


@dataclass(frozen=True)
class TrialDraw:
    """What trial ``trial`` draws: the estimates, the noise levels and seed, the columns."""

    trial: int
    params: StewartParameters
    noise: SensorNoise
    seed: int
    values: dict

    def columns(self) -> dict:
        """The sampled values by trials-table column."""
        out = {}
        for name, p in ERROR_PARAMETERS.items():
            flat = np.atleast_1d(self.values[name]).ravel()
            out.update({c: float(v) for c, v in zip(p.columns, flat)})
        return out


def sample_trial(study: MonteCarloStudy, trial: int) -> TrialDraw:
    """Draw trial ``trial``'s estimates and noise (see the module docstring)."""
    children = trial_seed_sequence(study.seed, trial).spawn(len(ERROR_NAMES) + 1)
    values, changes = {}, {}
    noise = {f: getattr(study.noise, f) for f in ("l", "ld", "Fe", "x", "xd")}
    for child, (name, p) in zip(children, ERROR_PARAMETERS.items()):
        dist = study.errors.get(name)
        size = int(np.prod(p.shape)) if p.shape else 1
        if dist is None:
            drawn = np.full(size, noise[p.field] if p.kind == "noise" else 0.0)
        else:
            drawn = dist.sample(np.random.default_rng(child), size,
                                lognormal_offset=0.0 if p.kind == "noise" else 1.0)
        value = drawn.reshape(p.shape) if p.shape else float(drawn[0])
        values[name] = value
        if p.kind == "noise":
            noise[p.field] = float(value)
        elif dist is not None:
            actual = getattr(ACTUAL, p.field)
            if p.kind in ("mass", "inertia"):
                changes[p.field] = float(actual * (1.0 + value))
            elif p.shape == ():
                changes[p.field] = float(actual + value)
            else:
                new = np.asarray(actual, float) + value
                changes[p.field] = (tuple(float(v) for v in new) if new.ndim == 1
                                    else tuple(tuple(float(v) for v in row) for row in new))
    seed = int(children[-1].generate_state(1)[0])
    return TrialDraw(trial, ACTUAL.replace(**changes), SensorNoise(**noise), seed, values)


_WORKER: dict = {}
_WORKER_LOCK = threading.Lock()


def worker_model():
    """The actual model, loaded once per process."""
    with _WORKER_LOCK:
        if "model" not in _WORKER:
            from .model import load_model

            _WORKER["model"] = load_model()
        return _WORKER["model"]


def reference_case(study: MonteCarloStudy) -> Case:
    """Eq. 9 with the exact parameters, no noise, the study's settings."""
    template = study.cases.get("eq9") or next(iter(study.cases.values()))
    return dataclasses.replace(template, name="reference", law="eq9", params_name="exact",
                               params=None, gains=None, noise=SensorNoise(), seed=0)


def compute_reference(study: MonteCarloStudy, sm=None) -> pd.DataFrame:
    """The reference's ``t`` and ``Fe_z`` (the RMS force difference is taken against it)."""
    from .simulation import run_case

    result = run_case(reference_case(study), sm if sm is not None else worker_model())
    return result.data[["t", "Fe_z"]].reset_index(drop=True)


def _error_text(err: BaseException) -> str:
    return _one_line(f"{type(err).__name__}: {err}")[:500]


def run_trial(study: MonteCarloStudy, trial: int) -> dict:
    """Run trial ``trial``: every law with its estimates; never raises for a failed law.

    Returns ``{"trial": trial, "rows": [one dict per law]}``; each row holds the columns
    of :func:`trial_columns` and the force series (``Fe_z_series``).
    """
    from .simulation import run_case

    nan = float("nan")
    base = {"trial": int(trial)}
    try:
        draw = sample_trial(study, trial)
        base["seed"] = draw.seed
        base.update(draw.columns())
    except Exception as err:  # a draw the parameter set rejects: every law fails
        base.setdefault("seed", -1)
        rows = [{**base, "law": law, "status": "error",
                 "reason": f"sampling the estimates: {_error_text(err)}"} for law in study.laws]
        return {"trial": int(trial), "rows": [_complete(r) for r in rows]}
    reference = None
    if study.reference is not None and len(study.reference):
        reference = CaseResult(reference_case(study), study.reference)
    every = study.series_every
    rows = []
    for law in study.laws:
        row = {**base, "law": law}
        case = None
        try:
            sm = worker_model()
            case = dataclasses.replace(study.cases[law], name=f"trial{trial}-{law}",
                                       params_name=f"trial{trial}", params=draw.params,
                                       noise=draw.noise, seed=draw.seed)
            result = run_case(case, sm)
            metrics = case_metrics(result, reference)
            row.update({k: v for k, v in metrics.items() if k not in ("case", "law", "params")})
            row[SERIES_COLUMN] = result.data["Fe_z"].to_numpy(float)[::every].copy()
        except Exception as err:
            row.update({"status": "error", "reason": _error_text(err)})
        if case is not None:
            try:
                from .stability import linear_verdict

                verdict = linear_verdict(case, worker_model())
                row["linear_stable"] = bool(verdict.stable)
                row["max_real_pole"] = float(verdict.max_real_pole)
            except Exception as err:
                text = f"linear verdict: {_error_text(err)}"
                if row.get("status", "ok") == "ok":
                    row["status"], row["reason"] = "verdict_failed", text
                else:
                    row["reason"] = f"{row.get('reason', '')}; {text}".lstrip("; ")
        row.setdefault("max_real_pole", nan)
        rows.append(_complete(row))
    return {"trial": int(trial), "rows": rows}


def _complete(row: dict) -> dict:
    """A row with every column (NaN / None where nothing was computed) and ``settled``."""
    nan = float("nan")
    out = {c: row.get(c, nan) for c in trial_columns()}
    out["seed"] = int(row.get("seed", -1))
    out["status"] = str(row.get("status", "error"))
    out["reason"] = str(row.get("reason", ""))
    out["linear_stable"] = row.get("linear_stable")
    t_end, ts = out["t_end_s"], out["settling_time_s"]
    out["settled"] = bool(out["status"] in RUN_OK and np.isfinite(ts) and np.isfinite(t_end)
                          and ts <= SETTLED_FRACTION * t_end)
    series = row.get(SERIES_COLUMN)
    out[SERIES_COLUMN] = np.asarray(series if series is not None else [], float)
    return out


def rows_frame(rows: Iterable[dict]) -> pd.DataFrame:
    """Trial rows as a typed table, sorted by trial then law (in :data:`LAWS` order)."""
    columns = trial_columns() + [SERIES_COLUMN]
    df = pd.DataFrame(list(rows), columns=columns)
    return _typed(df)


def _typed(df: pd.DataFrame) -> pd.DataFrame:
    df = df.copy()
    df["trial"] = df["trial"].astype("int64")
    df["seed"] = df["seed"].astype("int64")
    df["law"] = df["law"].astype(str)
    df["status"] = df["status"].astype(str)
    df["reason"] = df["reason"].fillna("").astype(str)
    df["settled"] = df["settled"].astype(bool)
    df["linear_stable"] = df["linear_stable"].astype("boolean")
    for c in trial_columns():
        if c not in ("trial", "seed", "law", "status", "reason", "settled", "linear_stable"):
            df[c] = df[c].astype("float64")
    order = {law: k for k, law in enumerate(LAWS)}
    df = df.assign(_law=df["law"].map(order)).sort_values(["trial", "_law"], kind="stable")
    return df.drop(columns="_law").reset_index(drop=True)


# --- storage ------------------------------------------------------------------------------

CHUNK_RE = re.compile(r"^chunk-(\d+)\.parquet$")


class Store:
    """The output folder: manifest, chunks, and the tables built from them."""

    def __init__(self, out):
        self.out = Path(out)
        self.chunks = self.out / "chunks"
        self.manifest_path = self.out / "manifest.json"

    def chunk_files(self) -> list[Path]:
        if not self.chunks.is_dir():
            return []
        files = [p for p in self.chunks.iterdir() if CHUNK_RE.match(p.name)]
        return sorted(files, key=lambda p: int(CHUNK_RE.match(p.name).group(1)))

    def holds_study(self) -> bool:
        return self.manifest_path.exists() or bool(self.chunk_files())

    def read_manifest(self) -> dict:
        try:
            return json.loads(self.manifest_path.read_text())
        except FileNotFoundError:
            raise StudyError(f"{self.out}: no manifest.json, nothing to resume (run without "
                             "--resume to start the study)") from None
        except (OSError, ValueError) as err:
            raise StudyError(f"{self.manifest_path}: unreadable manifest ({err})") from None

    def write_manifest(self, manifest: dict) -> None:
        write_json(self.manifest_path, manifest)

    def clean_temporaries(self) -> None:
        """Remove the temporary files a killed run left (never a finished chunk)."""
        if self.chunks.is_dir():
            for p in self.chunks.iterdir():
                if p.name.startswith(".") and p.name.endswith(".tmp"):
                    p.unlink(missing_ok=True)

    def read_chunks(self) -> pd.DataFrame:
        """Every stored row (duplicates of a (trial, law) dropped, the first kept)."""
        frames = []
        for f in self.chunk_files():
            try:
                frames.append(pd.read_parquet(f))
            except Exception as err:  # noqa: BLE001 -- a damaged file is named
                raise StudyError(f"{f}: unreadable chunk ({_error_text(err)})") from None
        if not frames:
            return rows_frame([])
        df = pd.concat(frames, ignore_index=True)
        df = df.drop_duplicates(["trial", "law"], keep="first")
        return _typed(df)

    def write_chunk(self, rows: list[dict]) -> Path:
        files = self.chunk_files()
        index = int(CHUNK_RE.match(files[-1].name).group(1)) + 1 if files else 1
        path = self.chunks / f"chunk-{index:05d}.parquet"
        df = rows_frame(rows)
        atomic_write(path, lambda p: df.to_parquet(p, index=False))
        return path


def _manifest(study: MonteCarloStudy, created: str | None = None) -> dict:
    now = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    return {
        "format": FORMAT,
        "study_file": study.source,
        "study_sha256": study.sha256,
        "study_name": study.name,
        "trials": study.trials,
        "trials_in_file": study.trials_in_file,
        "trials_override": study.trials_override,
        "seed": study.seed,
        "laws": list(study.laws),
        "chunk_size": study.chunk_size,
        "series_step_s": study.series_step,
        "resolved": study.resolved,
        "stewart_pin_version": __version__,
        "numpy_version": np.__version__,
        "created": created or now,
        "updated": now,
    }


# --- running a study ----------------------------------------------------------------------

@dataclass
class MonteCarloRun:
    """What :func:`run_montecarlo` did: counts, timing, the tables, the files written."""

    out: Path
    trials: int
    resumed: int
    ran: int
    wall_time_s: float
    table: pd.DataFrame
    summary: pd.DataFrame
    files: dict


class _Collector:
    """Buffers finished trials and writes them as chunks."""

    def __init__(self, store: Store, chunk_size: int, progress):
        self.store, self.chunk_size, self.progress = store, chunk_size, progress
        self.buffer: list[dict] = []
        self.trials_in_buffer = 0
        self.last_flush = time.monotonic()
        self.done = 0

    def add(self, outcome: dict) -> None:
        self.buffer.extend(outcome["rows"])
        self.trials_in_buffer += 1
        self.done += 1
        if (self.trials_in_buffer >= self.chunk_size
                or time.monotonic() - self.last_flush >= FLUSH_SECONDS):
            self.flush()
        if self.progress is not None:
            self.progress.update(1)

    def flush(self) -> None:
        if self.buffer:
            self.store.write_chunk(self.buffer)
        self.buffer, self.trials_in_buffer = [], 0
        self.last_flush = time.monotonic()


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def run_montecarlo(study: MonteCarloStudy, out, *, workers: int | None = None,
                   scheduler: str | None = None, resume: bool = False,
                   progress=None) -> MonteCarloRun:
    """Run ``study`` into the folder ``out``; return what was done.

    ``workers``: local worker processes (default :func:`default_workers`; 1 runs in this
    process); ``scheduler``: the address of a Dask distributed scheduler to run on
    instead. ``resume``: continue the study already in ``out``. ``progress``: an object
    with ``stage(name, total, unit, initial)``, ``update(n)`` and ``close()`` (the
    command line's ``Progress``), or None.
    """
    started = time.perf_counter()
    store = Store(out)
    created = None
    if resume:
        manifest = store.read_manifest()
        if manifest.get("format") != FORMAT:
            raise StudyError(f"{store.manifest_path}: not a Monte Carlo study manifest "
                             f"(format {manifest.get('format')!r})")
        if manifest.get("study_sha256") != study.sha256:
            raise StudyError(
                f"{store.out}: made by a different study file (sha256 "
                f"{str(manifest.get('study_sha256'))[:12]}... of {manifest.get('study_file')}, "
                f"{study.source} has {study.sha256[:12]}...); refusing to resume")
        created = manifest.get("created")
        if study.trials_override is None and isinstance(manifest.get("trials"), int):
            # resuming without --trials: the count the study was started with
            study = dataclasses.replace(study, trials=manifest["trials"],
                                        trials_override=manifest.get("trials_override"))
        store.clean_temporaries()
    elif store.holds_study():
        raise StudyError(f"{store.out}: already holds a Monte Carlo study (manifest.json, "
                         "chunks/); pass --resume to continue it, or choose another --out")
    if workers is not None and workers < 1:
        raise StewartPinError(f"--workers must be at least 1, got {workers}")
    client = _dask_client(scheduler) if scheduler is not None else None  # before any write
    try:
        return _run(study, store, created, resume, workers, client, progress, started)
    finally:
        if client is not None:
            client.close()


def _run(study, store, created, resume, workers, client, progress, started) -> MonteCarloRun:
    store.out.mkdir(parents=True, exist_ok=True)
    store.write_manifest(_manifest(study, created))

    finished = set(store.read_chunks()["trial"].tolist()) if resume else set()
    todo = [i for i in range(study.trials) if i not in finished]
    resumed = study.trials - len(todo)

    study = study.with_reference(compute_reference(study, worker_model()))

    collector = _Collector(store, study.chunk_size, progress)
    if progress is not None:
        progress.stage("montecarlo", study.trials, "trial", initial=resumed)
    try:
        if todo:
            if client is not None:
                _run_dask(study, todo, client, collector.add)
            else:
                _run_local(study, todo, workers or default_workers(), collector.add)
    finally:
        collector.flush()
        if progress is not None:
            progress.close()
    files, table, summary = build_outputs(store, study)
    return MonteCarloRun(store.out, study.trials, resumed, collector.done,
                         time.perf_counter() - started, table, summary, files)


_POOL_STUDY: MonteCarloStudy | None = None


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:  # the main process is gone (killed): stop too
            os._exit(1)


def _pool_init(study: MonteCarloStudy, parent: int) -> None:
    global _POOL_STUDY
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the main process handles Ctrl-C
    _POOL_STUDY = study
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    worker_model()


def _pool_trial(trial: int) -> dict:
    return run_trial(_POOL_STUDY, trial)


def _run_local(study: MonteCarloStudy, todo: list[int], workers: int,
               on_result: Callable[[dict], None]) -> None:
    if workers == 1 or len(todo) == 1:
        for i in todo:
            on_result(run_trial(study, i))
        return
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    workers = min(workers, len(todo))
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_pool_init, initargs=(study, os.getpid()))
    window = 2 * workers
    queue = iter(todo)
    pending = set()
    try:
        while True:
            while len(pending) < window:
                i = next(queue, None)
                if i is None:
                    break
                pending.add(pool.submit(_pool_trial, i))
            if not pending:
                break
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                on_result(future.result())
    except BrokenProcessPool as err:
        raise StewartPinError(f"a worker process died ({err}); the finished trials are "
                              "saved: rerun with --resume") from None
    finally:
        for future in pending:
            future.cancel()
        pool.shutdown(wait=True, cancel_futures=True)


def _dask_client(address: str):
    try:
        from distributed import Client
    except ImportError as err:  # pragma: no cover - a declared dependency
        raise StewartPinError(f"--scheduler needs dask.distributed ({err})") from None
    try:
        return Client(address, timeout=DASK_CONNECT_TIMEOUT_S, set_as_default=False)
    except Exception as err:  # noqa: BLE001 -- an unreachable or wrong address
        raise StewartPinError(f"cannot connect to the Dask scheduler at {address} "
                              f"({_error_text(err)})") from None


def _run_dask(study: MonteCarloStudy, todo: list[int], client,
              on_result: Callable[[dict], None]) -> None:
    from distributed import as_completed

    futures = []
    try:
        threads = max(1, sum(client.nthreads().values()))
        spec = client.scatter(study, broadcast=True, hash=False)
        queue = iter(todo)
        completed = as_completed(loop=client.loop)

        def submit():
            i = next(queue, None)
            if i is not None:
                f = client.submit(run_trial, spec, i, pure=False,
                                  key=f"stewart-pin-trial-{i}-{os.getpid()}-{time.time_ns()}")
                futures.append(f)
                completed.add(f)

        for _ in range(2 * threads):
            submit()
        for future in completed:
            outcome = future.result()
            future.release()
            on_result(outcome)
            submit()
    finally:
        for f in futures:
            if not f.done():
                f.cancel()


# --- outputs ------------------------------------------------------------------------------

def summary_table(table: pd.DataFrame, laws: Iterable[str]) -> pd.DataFrame:
    """``summary.csv``: per law and metric, the statistics (see the module docstring)."""
    records = []
    for law in laws:
        d = table[table["law"] == law]
        ok = d[d["status"].isin(RUN_OK)]
        verdicts = d["linear_stable"].dropna()
        n = len(d)
        shares = {"trials": n,
                  "share_ok": float((d["status"] == "ok").mean()) if n else math.nan,
                  "share_settled": float(d["settled"].mean()) if n else math.nan,
                  "share_linear_stable": float(verdicts.astype(bool).mean())
                  if len(verdicts) else math.nan}
        for metric in SUMMARY_METRICS:
            source = d if metric == "max_real_pole" else ok
            v = source[metric].to_numpy(float)
            v = v[np.isfinite(v)]
            if v.size:
                p5, p50, p95 = np.percentile(v, [5, 50, 95])
                stats = {"n": int(v.size), "mean": float(v.mean()),
                         "std": float(v.std(ddof=1)) if v.size > 1 else math.nan,
                         "p5": float(p5), "p50": float(p50), "p95": float(p95)}
            else:
                stats = {"n": 0, **{k: math.nan for k in ("mean", "std", "p5", "p50", "p95")}}
            records.append({"law": law, "metric": metric, **stats, **shares})
    return pd.DataFrame(records, columns=["law", "metric", "n", "mean", "std", "p5", "p50",
                                          "p95", "trials", "share_ok", "share_settled",
                                          "share_linear_stable"])


def envelope_table(table: pd.DataFrame, laws: Iterable[str], step: float,
                   duration: float) -> pd.DataFrame:
    """``envelope.csv``: per law and time, p5 / p50 / p95 of ``Fe_z`` over the ok trials."""
    n_t = int(round(duration / step)) + 1
    t = np.round(np.arange(n_t) * step, 9)
    frames = []
    for law in laws:
        d = table[(table["law"] == law) & table["status"].isin(RUN_OK)]
        block = np.full((len(d), n_t), np.nan)
        for row, series in enumerate(d[SERIES_COLUMN]):
            s = np.asarray(series, float)[:n_t]
            block[row, :s.size] = s
        counts = np.isfinite(block).sum(axis=0)
        with warnings.catch_warnings():  # a time no trial reached: NaN, without a warning
            warnings.simplefilter("ignore", RuntimeWarning)
            p5, p50, p95 = (np.nanpercentile(block, [5, 50, 95], axis=0) if len(d)
                            else np.full((3, n_t), np.nan))
        frames.append(pd.DataFrame({"law": law, "t": t, "n": counts, "p5": p5, "p50": p50,
                                    "p95": p95}))
    return pd.concat(frames, ignore_index=True)


def build_outputs(store: Store | str | Path, study: MonteCarloStudy):
    """(Re)build the tables and figures from the chunks; return (files, table, summary)."""
    from .montecarlo_plots import boxplots, force_envelope

    store = store if isinstance(store, Store) else Store(store)
    out = store.out
    rows = store.read_chunks()
    rows = rows[rows["trial"] < study.trials].reset_index(drop=True)
    table = rows[trial_columns()]
    files = {}

    def parquet(p):
        table.to_parquet(p, index=False)

    files["trials.parquet"] = atomic_write(out / "trials.parquet", parquet)
    files["trials.csv"] = write_csv(out / "trials.csv", table)
    summary = summary_table(table, study.laws)
    files["summary.csv"] = write_csv(out / "summary.csv", summary)
    envelope = envelope_table(rows, study.laws, study.series_step, study.duration)
    files["envelope.csv"] = write_csv(out / "envelope.csv", envelope)
    fd_z = float(next(iter(study.cases.values())).Fd[2])
    files["boxplots.png"] = boxplots(table, study.laws, out / "boxplots.png", study.name)
    files["force_envelope.png"] = force_envelope(envelope, study.laws, out / "force_envelope.png",
                                                 reference=study.reference, Fd_z=fd_z,
                                                 title=study.name)
    return files, table, summary


def summary_text(run: MonteCarloRun, laws: Iterable[str]) -> str:
    """A short per-law summary for the terminal."""
    s = run.summary.set_index(["law", "metric"])
    lines = [f"{'law':<6} {'trials':>6} {'ok':>6} {'settled':>8} {'stable':>7}  "
             f"{'final Fe_z [N] p50 (p5..p95)':<32} {'overshoot % p50':>15} "
             f"{'settling s p50':>14}"]
    for law in laws:
        if (law, "final_force_z_N") not in s.index:
            continue
        f = s.loc[(law, "final_force_z_N")]
        o = s.loc[(law, "force_overshoot_pct")]
        st = s.loc[(law, "settling_time_s")]
        stable = "" if not np.isfinite(f.share_linear_stable) else f"{100 * f.share_linear_stable:.0f}%"
        lines.append(f"{law:<6} {int(f.trials):>6} {100 * f.share_ok:>5.0f}% "
                     f"{100 * f.share_settled:>7.0f}% {stable:>7}  "
                     f"{f.p50:>9.1f} ({f.p5:.1f}..{f.p95:.1f}){'':<4} {o.p50:>15.1f} "
                     f"{st.p50:>14.3f}")
    return "\n".join(lines)
