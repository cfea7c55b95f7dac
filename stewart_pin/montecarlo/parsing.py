"""Reading a Monte Carlo study file: ``[montecarlo]``, its error tables, and the shared
closed-loop sections (through :func:`stewart_pin.studies.reader.parse_settings`).

Every problem is one :class:`~stewart_pin.errors.StudyError` line naming the file and the
key (the format, every key with its default and range: ``docs/study-files.md``); a study whose size is
above a limit of :mod:`stewart_pin.studies.limits` is refused here, before anything starts.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from stewart_pin.control.registry import LAW_REGISTRY
from stewart_pin.control.sensing import SensorNoise
from stewart_pin.errors import StudyError
from stewart_pin.model.groups import Estimates
from stewart_pin.model.parameters import ACTUAL
from stewart_pin.model.source import PAPER, PlantSource
from stewart_pin.simulation.case import LAWS, samples_per_period
from stewart_pin.studies.limits import MAX_CHUNK_SIZE, MAX_TRIALS
from stewart_pin.studies.overrides import apply_overrides, parse_overridden
from stewart_pin.studies.plugins import montecarlo_law_options, resolve_law
from stewart_pin.studies.reader import (
    NOISE_KEYS,
    STUDY_KEYS,
    parse_settings,
    parse_study,
    read_toml,
    settings_case,
)
from stewart_pin.studies.sweep import point_record, refuse_sweep, select_point
from stewart_pin.studies.validation import (
    at_most,
    check_keys,
    did_you_mean,
    fail,
    integer,
    is_integer,
    is_number,
    show,
    table,
)

from .error_parameters import DISTRIBUTIONS, ERROR_NAMES, ERROR_PARAMETERS, Distribution, ErrorParameter
from .tasks import Vary, parse_vary, sample_tasks, trial_overrides

SECTIONS = ("study", "plant", "impedance", "environment", "task", "varying_stiffness", "integral",
            "sensing", "actuation", "montecarlo")
MC_STUDY_KEYS = tuple(k for k in STUDY_KEYS if k not in ("reference", "claims"))
MONTECARLO_KEYS = ("trials", "seed", "laws", "chunk_size", "check_every", "errors", "vary", "method",
                   "base_samples", "options")
METHODS = ("random", "sobol")
"""``[montecarlo] method``: trials drawn from their streams, or the rows of Saltelli's scheme
for Sobol indices (:mod:`.sobol`)."""
DEFAULT_CHUNK_SIZE = 10
DEFAULT_CHECK_EVERY = 50
"""Every ``check_every``-th trial (by trial number) also gets python-control's verdict."""
SERIES_STEP_S = 0.005
"""Sampling step of the stored ``Fe_z`` series (the control period if that is longer)."""


@dataclass(frozen=True)
class MonteCarloStudy:
    """A loaded Monte Carlo study: the law templates, the error distributions, provenance.

    ``cases``: one template :class:`~stewart_pin.simulation.case.Case` per law (exact
    parameters, the ``[sensing]`` noise); a trial replaces its name, parameters, noise and
    seed (and, with ``varies``, its drawn settings: :func:`trial_cases`). ``trials`` is the
    count to run (the file's, or the ``--trials`` override in ``trials_override``).
    ``sha256``: of the study file's bytes. ``check_every``: the trials ``i`` with
    ``i % check_every == 0`` also get python-control's verdict (0: none).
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
    varies: tuple[Vary, ...] = ()
    """The ``[montecarlo.vary]`` tables (:mod:`.tasks`), in file order."""
    data: dict | None = None
    """The study's table (``--set`` applied): each trial with ``vary`` is read from it
    again with its drawn settings (:func:`trial_cases`)."""
    method: str = "random"
    """``"random"`` or ``"sobol"`` (:data:`METHODS`)."""
    base_samples: int = 0
    """Sobol: ``N`` of Saltelli's scheme (the study has ``N (G + 2)`` trials)."""
    sobol_rows: np.ndarray | None = None
    """Sobol: every trial's row of the unit cube (:func:`.sobol.sample_matrix`)."""
    check_every: int = DEFAULT_CHECK_EVERY
    plant: PlantSource = PAPER
    """The manipulator (``[plant]``)."""
    plant_parameters: Estimates | None = ACTUAL
    """The parameters it is made of, which the drawn errors apply to (None: not known)."""
    law_options: dict = dataclasses.field(default_factory=dict)
    """The keyword options of each law of one's own (``[montecarlo.options.CLASS]``), by law."""

    def checks(self, trial: int) -> bool:
        """Whether trial ``trial`` also gets python-control's verdict (by its number only,
        so not by the workers or the chunks)."""
        return self.check_every > 0 and trial % self.check_every == 0

    def with_reference(self, reference: pd.DataFrame | None) -> "MonteCarloStudy":
        """The study with the reference run's ``t, Fe_z`` (see :mod:`.trial`)."""
        return dataclasses.replace(self, reference=reference)

    @property
    def duration(self) -> float:
        """Simulated time of every run, s."""
        return next(iter(self.cases.values())).duration

    @property
    def series_every(self) -> int:
        """Keep every ``series_every``-th control sample in the stored force series."""
        case = next(iter(self.cases.values()))
        period = case.dt * samples_per_period(case)
        return max(1, int(round(SERIES_STEP_S / period)))

    @property
    def series_step(self) -> float:
        """Time step of the stored force series, s."""
        case = next(iter(self.cases.values()))
        return case.dt * samples_per_period(case) * self.series_every


def load_montecarlo(path, trials: int | None = None, overrides=(), point: int | None = None,
                    laws=None) -> MonteCarloStudy:
    """Read and validate a Monte Carlo study file; ``trials`` overrides ``[montecarlo] trials``.

    ``laws``: the laws to compare instead of ``[montecarlo] laws``, each a registered name, a
    ``FILE.py:CLASS`` or ``package.module:CLASS`` name, or a law class of one's own given
    from Python (its module's text is shipped to the workers, as a law file's; keep the
    module's own commands under ``if __name__ == "__main__":``). They enter the study's hash
    like ``overrides``.

    ``overrides``: ``SECTION.KEY=VALUE`` settings (the command line's ``--set``) applied to
    the file's table before validation; they enter the study's hash, so ``--resume``
    refuses a folder made with other settings. ``point``: one point of the file's
    ``[sweep]`` (required with one: :func:`stewart_pin.studies.sweep.select_point`), its
    settings after ``overrides``. Every problem is one
    :class:`~stewart_pin.errors.StudyError` line naming the file and the key.
    """
    path = Path(path)
    data, raw = read_toml(path)
    data, settings, labels, chosen = select_point(data, str(path), overrides, point)
    digest = hashlib.sha256(raw + (json.dumps(settings).encode() if settings else b""))
    if laws is not None:
        names = [law if isinstance(law, str) else _class_law_name(law) for law in laws]
        data = {**data, "montecarlo": {**data.get("montecarlo", {}), "laws": names}}
        digest.update(json.dumps({"laws": names}).encode())
    study = parse_overridden(data, settings, str(path),
                             lambda d: _parse(d, str(path), path, digest.hexdigest(), trials), labels)
    if settings:
        study.resolved["overrides"] = settings
    if chosen is not None:
        study.resolved["sweep_point"] = point_record(chosen)
    return study


def _class_law_name(cls) -> str:
    """The name a law class given from Python runs under (``module:qualified name``), its
    entry made (:func:`~stewart_pin.control.plugin.law_entry`)."""
    from stewart_pin.control.plugin import law_entry

    if not isinstance(cls, type):
        raise StudyError(f"laws: a law is a name or a class, got {cls!r}")
    return law_entry(cls).name


def parse_montecarlo(data: dict, source: str = "<study>", trials: int | None = None) -> MonteCarloStudy:
    """Validate an already parsed study (the ``dict`` of ``tomllib``); its hash is that of
    its canonical JSON."""
    refuse_sweep(data, source)
    digest = hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()
    return _parse(data, source, None, digest, trials)


STUDY_FILE_ONLY = ("case", "estimates", "stability")
"""The sections of a closed-loop study file that its Monte Carlo does not read
(:func:`montecarlo_part`)."""


def montecarlo_part(data):
    """The Monte Carlo study in a study file: a file with ``[[case]]`` or ``[estimates]``
    that also has ``[montecarlo]`` is one study, simulated by ``stewart-pin simulate`` (which
    leaves ``[montecarlo]`` alone) and Monte-Carlo'd by ``stewart-pin montecarlo``, which
    reads its shared sections (``[study]``, ``[plant]``, ``[impedance]``, ``[environment]``,
    ``[task]``, ``[varying_stiffness]``, ``[integral]``, ``[sensing]``) and ``[montecarlo]``
    and leaves out :data:`STUDY_FILE_ONLY` and ``[study]``'s ``reference`` and ``claims``
    (checked as ``simulate`` checks them, one line for a bad one)
    (its laws' reference is Eq. 9 on the exact model, its estimates drawn around the plant's
    own parameters, not the ``[estimates]`` sets). Any other table is returned as it is."""
    if (not isinstance(data, dict) or "montecarlo" not in data
            or not any(k in data for k in ("case", "estimates"))):
        return data
    out = {k: v for k, v in data.items() if k not in STUDY_FILE_ONLY}
    if isinstance(out.get("study"), dict):
        out["study"] = {k: v for k, v in out["study"].items() if k not in ("reference", "claims")}
    return out


def _check_sections(data, source: str) -> None:
    if not isinstance(data, dict):
        raise StudyError(f"{source}: a study must be a table, got {show(data)}")
    for key, value in data.items():
        if key in SECTIONS:
            continue
        if key in ("estimates", "case"):
            raise StudyError(f"{source}: a Monte Carlo study has no [estimates] or [[case]] "
                             f"(found {'[[case]]' if key == 'case' else '[estimates]'}): the "
                             "estimates are drawn from [montecarlo.errors.NAME], the cases "
                             "are the [montecarlo] laws")
        what = f"unknown section [{key}]" if isinstance(value, dict) else \
            f"unknown top-level key {key!r}"
        raise StudyError(f"{source}: {what}{did_you_mean(key, SECTIONS, '[{}]')}; known "
                         f"sections: {', '.join(f'[{s}]' for s in SECTIONS)}")


def _laws(source: str, mc: dict) -> tuple[str, ...]:
    laws = mc.get("laws", list(LAWS))
    plugins_named = isinstance(laws, list) and all(isinstance(v, str) for v in laws)
    try:  # a law of one's own: FILE.py:CLASS (relative to the study file), module:CLASS, a plug-in
        laws = [v if v in LAWS else resolve_law(source, v, "[montecarlo]", "laws") for v in laws] \
            if plugins_named else laws
    except StudyError:
        if any(":" in v for v in laws if v not in LAWS):
            raise
        plugins_named = False
    if not plugins_named or not laws:
        fail(source, "[montecarlo]", f"laws must be a non-empty array of "
             f"{', '.join(repr(v) for v in LAWS)}, got {show(laws)}")
    if len(set(laws)) != len(laws):
        fail(source, "[montecarlo]", f"laws must not repeat a law, got {show(laws)}")
    return tuple(laws)


def check_trials_override(trials) -> None:
    """``--trials``: an integer > 0, at most :data:`~stewart_pin.studies.limits.MAX_TRIALS`."""
    if trials is None:
        return
    if not (is_integer(trials) and trials > 0):
        raise StudyError(f"--trials must be an integer > 0, got {trials!r}")
    if trials > MAX_TRIALS:
        raise StudyError(f"--trials {trials} is above the limit of {MAX_TRIALS} "
                         "(stewart_pin.studies.limits.MAX_TRIALS, see docs/limits.md)")


def _errors(source: str, mc: dict) -> dict:
    errors = {}
    for name, t in table(source, mc, "errors", "[montecarlo.errors]").items():
        where = f"[montecarlo.errors.{name}]"
        if name not in ERROR_PARAMETERS:
            fail(source, "[montecarlo.errors]:", f"unknown parameter {name!r}"
                 f"{did_you_mean(name, ERROR_NAMES)}; known: {', '.join(ERROR_NAMES)}")
        if not isinstance(t, dict):
            fail(source, "[montecarlo.errors]", f"{name} must be a table {where} with a "
                 f"distribution, got {show(t)}")
        errors[name] = _distribution(source, where, t, ERROR_PARAMETERS[name])
    return errors


def _check_shared(source: str, data: dict, laws, errors: dict) -> None:
    """What a Monte Carlo study asks of the shared sections beyond a normal study."""
    st = table(source, data, "study", "[study]", required=True)
    check_keys(source, st, MC_STUDY_KEYS, "[study]")
    sensing = table(source, data, "sensing", "[sensing]")
    if "seed" in sensing:
        fail(source, "[sensing]", "seed is not used by a Monte Carlo study (each trial's "
             "noise seed comes from its own stream of [montecarlo] seed)")
    for key in NOISE_KEYS:
        if key in sensing and key in errors:
            fail(source, f"[montecarlo.errors.{key}]", f"{key} is also given in [sensing]; "
                 "give it in one place")
    vs = data.get("varying_stiffness")
    if any(LAW_REGISTRY[law].needs_gains for law in laws if law in LAW_REGISTRY) and vs is None:
        fail(source, "[varying_stiffness]", "section is required: eq13 (one of the "
             "[montecarlo] laws) needs Gp (or gp_times_fd) and GI (or gi_times_fd)")
    if any(LAW_REGISTRY[law].needs_gains for law in laws if law in LAW_REGISTRY) and isinstance(vs, dict):
        for direct, scaled in (("Gp", "gp_times_fd"), ("GI", "gi_times_fd")):
            if direct not in vs and scaled not in vs:
                fail(source, "[varying_stiffness]", f"eq13 (one of the [montecarlo] laws) "
                     f"needs {direct}: give {direct} or {scaled}")


def _parse(data, source: str, path: Path | None, sha256: str, trials_override) -> MonteCarloStudy:
    whole, data = data, montecarlo_part(data)
    if data is not whole:  # a study file: its cases and estimates are checked as simulate does
        parse_study(whole, source)
    _check_sections(data, source)
    mc = table(source, data, "montecarlo", "[montecarlo]", required=True)
    check_keys(source, mc, MONTECARLO_KEYS, "[montecarlo]")
    method = mc.get("method", "random")
    if method not in METHODS:
        fail(source, "[montecarlo]", f"method must be one of {' | '.join(repr(m) for m in METHODS)}, "
                                     f"got {show(method)}")
    errors_early = _errors(source, mc)
    base_samples = 0
    if method == "sobol":
        trials_in_file, base_samples = _sobol_trials(source, mc, errors_early, trials_override)
    else:
        if "base_samples" in mc:
            fail(source, "[montecarlo]", "base_samples applies to method = \"sobol\" only")
        trials_in_file = integer(source, mc, "trials", "[montecarlo]", minimum=1)
    at_most(source, "[montecarlo]", "trials", trials_in_file, MAX_TRIALS, "MAX_TRIALS")
    seed = integer(source, mc, "seed", "[montecarlo]", default=0, minimum=0)
    chunk_size = integer(source, mc, "chunk_size", "[montecarlo]", default=DEFAULT_CHUNK_SIZE,
                         minimum=1)
    at_most(source, "[montecarlo]", "chunk_size", chunk_size, MAX_CHUNK_SIZE, "MAX_CHUNK_SIZE")
    check_every = integer(source, mc, "check_every", "[montecarlo]", default=DEFAULT_CHECK_EVERY,
                          minimum=0)
    laws = _laws(source, mc)
    check_trials_override(trials_override)
    errors = errors_early
    _check_shared(source, data, laws, errors)

    settings = parse_settings(data, source, MC_STUDY_KEYS)
    varies = parse_vary(source, mc["vary"], settings.resolved) if "vary" in mc else ()
    if varies and method == "sobol":
        fail(source, "[montecarlo]", "a Sobol study draws the model errors only: vary applies to "
                                     "method = \"random\"")
    options = montecarlo_law_options(source, mc, laws)
    cases, laws_resolved = _law_cases(settings, laws, options)
    if varies:  # a drawn setting the sections refuse is one line now, not a failed trial later
        _law_cases(_settings_with(data, source, sample_tasks(varies, seed, 0), "trial 0"), laws, options)
    resolved = dict(settings.resolved)
    resolved["study"] = {k: v for k, v in resolved["study"].items() if k != "reference"}
    resolved["sensing"] = {k: v for k, v in resolved["sensing"].items() if k != "seed"}
    resolved["laws"] = laws_resolved
    resolved["montecarlo"] = {"trials": trials_in_file, "seed": seed, "laws": list(laws),
                              "chunk_size": chunk_size, "check_every": check_every, "method": method,
                              "errors": {k: d.record() for k, d in errors.items()}}
    if varies:
        resolved["montecarlo"]["vary"] = {v.key: {"distribution": v.kind, **v.params} for v in varies}
    sobol_rows = None
    if method == "sobol":
        from .sobol import sample_matrix

        resolved["montecarlo"]["base_samples"] = base_samples
        sobol_rows = sample_matrix(errors, base_samples, seed)
    trials = trials_override if trials_override is not None else trials_in_file
    return MonteCarloStudy(
        name=settings.name, description=settings.description, path=path, source=source,
        sha256=sha256, trials=trials, trials_in_file=trials_in_file,
        trials_override=trials_override, seed=seed, laws=laws, chunk_size=chunk_size,
        errors=errors, cases=cases, noise=settings.noise, resolved=resolved, varies=varies,
        data=data if varies else None, method=method, base_samples=base_samples, sobol_rows=sobol_rows,
        check_every=check_every, plant=settings.plant, plant_parameters=settings.plant_parameters,
        law_options=options)


def _sobol_trials(source: str, mc: dict, errors: dict, trials_override) -> tuple[int, int]:
    """``(trials, base_samples)`` of a Sobol study: ``N (G + 2)`` for ``G`` sources."""
    from .sobol import sources, trial_count

    if "trials" in mc:
        fail(source, "[montecarlo]", "trials follows from base_samples with method = \"sobol\" "
                                     "(N (G + 2) for G error sources): give base_samples only")
    n = integer(source, mc, "base_samples", "[montecarlo]", minimum=2)
    if n & (n - 1):
        fail(source, "[montecarlo]", f"base_samples must be a power of 2 (the Sobol sequence's "
                                     f"balance), got {n}")
    if not sources(errors):
        fail(source, "[montecarlo.errors]", "a Sobol study needs at least one error table that is "
                                            "not fixed (a source)")
    trials = trial_count(errors, n)
    if trials_override is not None and trials_override != trials:
        raise StudyError(f"--trials {trials_override}: a Sobol study runs exactly its {trials} "
                         f"trials (base_samples {n} x ({len(sources(errors))} sources + 2))")
    return trials, n


def _law_cases(settings, laws, options: dict | None = None) -> tuple[dict, dict]:
    """One template case per law, and its resolved record (``options``: of the laws of
    one's own, by law)."""
    cases, resolved = {}, {}
    for law in laws:
        case, record = settings_case(settings, law, law, f"[montecarlo] laws ({law}):",
                                     options=(options or {}).get(law))
        cases[law] = case
        resolved[law] = {k: v for k, v in record.items()
                         if k not in ("name", "params", "group", "may_fail", "reference", "noise", "seed")}
    return cases, resolved


def _settings_with(data: dict, source: str, values: dict, what: str):
    """The study's settings with drawn values applied as ``--set`` would apply them."""
    try:
        return parse_settings(apply_overrides(data, trial_overrides(values)), source, MC_STUDY_KEYS)
    except StudyError as err:
        raise StudyError(f"{source}: [montecarlo.vary] ({what} draws {values}): {err}") from None


def trial_cases(study: MonteCarloStudy, values: dict) -> dict:
    """The law templates of a trial whose ``vary`` settings drew ``values``."""
    assert study.data is not None
    return _law_cases(_settings_with(study.data, study.source, values, "a trial"), study.laws,
                      study.law_options)[0]


WHY_BOUNDED = {"mass": "a mass cannot be non-positive",
               "inertia": "an inertia cannot be non-positive",
               "noise": "a noise level cannot be negative"}
"""Why the draws of a parameter kind are bounded below (the offsets are not)."""


def _distribution(source: str, where: str, t: dict, param: ErrorParameter) -> Distribution:
    """One ``[montecarlo.errors.NAME]`` table, validated for the parameter it draws."""
    kind = t.get("distribution")
    if kind is None:
        fail(source, where, f"distribution is required (one of {', '.join(DISTRIBUTIONS)})")
    if kind not in DISTRIBUTIONS:
        fail(source, where, f"distribution must be one of "
             f"{' | '.join(repr(k) for k in DISTRIBUTIONS)}, got {show(kind)}")
    check_keys(source, t, ("distribution",) + DISTRIBUTIONS[kind], where)
    if kind == "lognormal" and param.kind == "offset":
        fail(source, where, "distribution \"lognormal\" applies to relative errors (masses, "
             "inertias) and noise levels, not to offsets (m); use uniform, normal or fixed")
    d, lo = _make_distribution(source, where, t, kind, param)
    _check_lowest(source, where, t, d, lo, param)
    return d


def _dist_number(source: str, where: str, t: dict, kind: str, key: str, default=None,
                 positive: bool = False) -> float:
    if key not in t:
        if default is None:
            fail(source, where, f"{key} is required for a {kind} distribution")
        return default
    v = t[key]
    if not (is_number(v) and (v > 0 or not positive)):
        fail(source, where, f"{key} must be {'a positive number' if positive else 'a number'}, "
                            f"got {show(v)}")
    return float(v)


def _make_distribution(source: str, where: str, t: dict, kind: str, param: ErrorParameter):
    """The distribution and its lowest draw (None when unbounded below)."""
    def number(key, default=None, positive=False):
        return _dist_number(source, where, t, kind, key, default, positive)

    if kind == "fixed":
        d = Distribution(kind, value=number("value"))
        return d, d.value
    if kind == "uniform":
        d = Distribution(kind, low=number("low"), high=number("high"))
        if not d.low < d.high:
            fail(source, where, f"low must be below high, got low = {d.low:g}, "
                 f"high = {d.high:g} (use distribution = \"fixed\" for a constant)")
        return d, d.low
    if kind == "lognormal":
        return Distribution(kind, sigma=number("sigma", positive=True), mu=number("mu", 0.0)), None
    mean, std = number("mean", 0.0), number("std", positive=True)
    truncate = number("truncate", positive=True) if "truncate" in t else None
    why = WHY_BOUNDED.get(param.kind)
    if why is not None and truncate is None:
        cond = ("1 + mean - truncate*std > 0" if param.kind != "noise"
                else "mean - truncate*std >= 0")
        fail(source, where, f"truncate is required ({why}): draws beyond mean +/- "
             f"truncate*std are redrawn, with {cond}")
    d = Distribution(kind, mean=mean, std=std, truncate=truncate)
    return d, (None if truncate is None else mean - truncate * std)


def _check_lowest(source: str, where: str, t: dict, d: Distribution, lo, param) -> None:
    """A mass or inertia stays positive (``1 + e > 0``), a noise level non-negative."""
    why = WHY_BOUNDED.get(param.kind)
    if why is None or lo is None:
        return
    bad, bound = (lo < 0.0, ">= 0") if param.kind == "noise" else (not 1.0 + lo > 0.0, "> -1")
    if not bad:
        return
    if d.kind == "normal":
        fail(source, where, f"truncate = {d.truncate:g} is too wide ({why}): "
                            f"mean - truncate*std = {lo:g} must be {bound}")
    key = {"fixed": "value", "uniform": "low"}[d.kind]
    fail(source, where, f"{key} must be {bound} ({why}), got {show(t[key])}")
