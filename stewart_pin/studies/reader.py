"""Study files: a set of closed-loop cases described in TOML.

A study file (read with the standard library's :mod:`tomllib`) holds every number the runs
of a study use; whatever it leaves out takes the default listed below, and nothing else.
:func:`load_study` reads a file, :func:`parse_study` an already parsed ``dict``, and
:func:`study_path` finds a study shipped with the package (``study_path("paper")``).
The result is a :class:`Study`: fully resolved :class:`~stewart_pin.simulation.case.Case`
objects plus, in :attr:`Study.resolved`, every value used (defaults filled in,
JSON-serialisable) for provenance.

Any mistake -- an unknown section or key, a wrong type, a value out of range, a
reference to something that is not there -- raises :class:`~stewart_pin.errors.StudyError`
with one line naming the file and the key, e.g.
``studies/x.toml: [impedance] Mx must be a positive number or 6 positive numbers, got -1``.

Every section and key -- type, unit, default, range -- is in ``docs/study-files.md``, the
format's reference, which ``tests/test_docs.py`` holds to this parser in both directions
(every key the parser accepts is on the page and every key on the page is accepted, the
defaults the page quotes are those a minimal study resolves to). The defaults themselves
are one table, :data:`stewart_pin.defaults.DEFAULTS`, which the dataclasses of a case take
theirs from too (:data:`DEFAULTS` below adds the default poses); the key sets are the
``*_KEYS`` below; the size limits are :mod:`stewart_pin.studies.limits`.

:attr:`Study.resolved` has one entry per section (``study``, ``impedance``,
``environment``, ``task``, ``varying_stiffness``, ``sensing``, ``estimates``) with the
values after defaults, diagonals as 6 lists, and ``cases``: one self-contained record per
case (law, params, group, Fd, duration, dt, control_rate, x_start, impedance,
environment, gains, noise, seed). ``estimates`` records, per set, the fields the file
changes (every other field is that of ``ACTUAL``, or of the plant's parameters), and,
when the file has ``[plant]``, ``plant`` (:meth:`~stewart_pin.model.source.PlantSource.record`).
:attr:`Study.plant` is the manipulator (:mod:`stewart_pin.model.source`): the paper's without
``[plant]``; the default poses are its home.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stewart_pin.control.integral import IntegralGains
from stewart_pin.control.laws import ImpedanceModel
from stewart_pin.control.registry import LAW_REGISTRY, REFERENCE_LAW
from stewart_pin.control.sensing import SensingSettings, SensorNoise
from stewart_pin.control.varying_stiffness import ERROR_SPACES, VaryingStiffnessGains
from stewart_pin.errors import ParameterError, StewartPinError, StudyError
from stewart_pin.model.groups import Estimates, plant_values
from stewart_pin.model.loading import shipped_path
from stewart_pin.model.parameters import ACTUAL, LAYOUT_KEYS, layout_changes
from stewart_pin.model.source import PAPER, PlantSource, home_pose
from stewart_pin.simulation.actuation import ActuationSettings
from stewart_pin.simulation.case import KERNELS, Case, samples_per_period
from stewart_pin.simulation.environment import (
    Environment,
)
from stewart_pin.studies.keys import (
    ACCELERATIONS,
    ACTUATION_KEYS,
    AUTO_DT,
    BOUND_KEYS,
    CASE_KEYS,
    CLAIMS,
    CONTINUOUS,
    DEFAULT_GROUP,
    DEFAULTS,
    EXACT,
    EXTENSION_SECTIONS,
    GAIN_KEYS,
    IMPEDANCE_DEFAULTS,
    INTEGRAL_KEYS,
    NOISE_KEYS,
    PLANT_KEYS,
    PLANT_PARAMETER_KEYS,
    SECTIONS,
    SIGNAL_KEYS,
    STUDY_KEYS,
    TASK_KEYS,
    X0,
    as_list,
    start_record,
)
from stewart_pin.studies.limits import MAX_DURATION_S, MAX_STEPS_PER_RUN, MIN_DT_S
from stewart_pin.studies.overrides import parse_overridden
from stewart_pin.studies.plugins import law_options, plugin_record, resolve_law
from stewart_pin.studies.section_readers import SectionReader
from stewart_pin.studies.sweep import point_record, refuse_sweep, select_point
from stewart_pin.studies.validation import (
    at_most,
    did_you_mean,
    is_number,
    one_line,
    show,
)


@dataclass(frozen=True)
class Study:
    """A loaded study: its resolved cases, their groups, the reference, and provenance."""

    name: str
    description: str
    path: Path | None
    cases: tuple[Case, ...]
    groups: dict[str, str]
    reference: str | None
    resolved: dict
    extensions: dict = dataclasses.field(default_factory=dict)
    plant: PlantSource = PAPER
    claims: str = "none"

    def case(self, name: str) -> Case:
        """The case called ``name`` (``KeyError`` if there is none)."""
        for case in self.cases:
            if case.name == name:
                return case
        raise KeyError(name)

    def in_group(self, group: str = DEFAULT_GROUP) -> tuple[Case, ...]:
        """The cases of one group, in file order."""
        return tuple(c for c in self.cases if self.groups[c.name] == group)


@dataclass(frozen=True)
class Settings:
    """The file-level closed-loop sections of a study, resolved: what every case starts from
    (``[study]``, ``[impedance]``, ``[environment]``, ``[task]``, ``[varying_stiffness]``,
    ``[sensing]``). ``resolved``: their values after defaults, as :attr:`Study.resolved`."""

    source: str
    name: str
    description: str
    duration: float
    dt: float
    control_rate: float | None
    reference: str | None
    kernel: str
    impedance: ImpedanceModel
    environment: Environment
    env_resolved: dict
    Fd: np.ndarray
    x_start: np.ndarray | None
    vs: dict
    noise: SensorNoise
    seed: int
    resolved: dict
    plant: PlantSource = PAPER
    plant_parameters: Estimates | None = ACTUAL
    home: tuple = X0
    rho: float = DEFAULTS["integral"]["rho"]
    sensing: SensingSettings = SensingSettings()
    actuation: ActuationSettings = ActuationSettings()


def study_path(name: str) -> Path:
    """The study file shipped with the package, by name: ``study_path("paper")``."""
    return shipped_path("studies", f"{name}.toml")


def read_toml(path) -> tuple[dict, bytes]:
    """A study file's table and its bytes; a missing, unreadable or malformed file is a
    one-line :class:`StudyError` naming it."""
    path = Path(path)
    source = str(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise StudyError(f"{source}: study file not found") from None
    except OSError as err:
        raise StudyError(f"{source}: cannot read the study file ({err.strerror or err})") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as err:
        raise StudyError(f"{source}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    except tomllib.TOMLDecodeError as err:
        raise StudyError(one_line(f"{source}: malformed TOML: {err}")) from None
    return data, raw


def load_study(path, overrides: Sequence[str] = (), point: int | None = None) -> Study:
    """Read and resolve a study file; every problem is a one-line :class:`StudyError`.

    ``overrides``: ``SECTION.KEY=VALUE`` settings applied to the file's table before it is
    validated (:mod:`stewart_pin.studies.overrides`, the command line's ``--set``); they are
    recorded in :attr:`Study.resolved` under ``overrides``. A file with a ``[sweep]`` table
    is refused unless ``point`` selects one of its points: the file without ``[sweep]``,
    ``overrides`` then the point's settings (:mod:`stewart_pin.studies.sweep`), all recorded
    under ``overrides`` and the point under ``sweep_point``.
    """
    data, _ = read_toml(path)
    data, settings, labels, chosen = select_point(data, str(path), overrides, point)
    study = parse_overridden(data, settings, str(path), lambda d: _Parser(str(path)).study(d, Path(path)),
                             labels)
    if settings:
        study.resolved["overrides"] = settings
    if chosen is not None:
        study.resolved["sweep_point"] = point_record(chosen)
    return study


def load_plant_section(path) -> PlantSource:
    """The manipulator of any study file (simulate, stability, Monte Carlo): its ``[plant]``
    section alone, validated as :func:`load_study` validates it (the other sections are not
    read); :data:`~stewart_pin.model.source.PAPER` without one. ``--plant`` of the ``model``
    commands."""
    data, _ = read_toml(path)
    parser = _Parser(str(path))
    return parser.plant(parser.table(data, "plant"))[0]


def parse_study(data: dict, source: str = "<study>") -> Study:
    """Resolve an already parsed study (the ``dict`` ``tomllib`` gives); ``path`` is None.
    A ``[sweep]`` table is refused (:func:`~stewart_pin.studies.sweep.refuse_sweep`)."""
    refuse_sweep(data, source)
    return _Parser(source).study(data, None)


def parse_settings(data: dict, source: str = "<study>", study_keys=STUDY_KEYS) -> Settings:
    """Validate the file-level closed-loop sections of a parsed study file (no
    ``[estimates]``, no ``[[case]]``): for a reader with sections of its own, such as a
    Monte Carlo study. ``study_keys``: the keys ``[study]`` may have."""
    if not isinstance(data, dict):
        raise StudyError(f"{source}: a study must be a table, got {show(data)}")
    return _Parser(source).settings(data, study_keys)


def settings_case(settings: Settings, name: str, law: str, label: str,
                  params_name: str = EXACT, params: Estimates | None = None, options: dict | None = None):
    """The case of law ``law`` with the file-level settings only; returns ``(case,
    resolved record)``. A problem of the case itself is one :class:`StudyError` line
    naming ``label`` (e.g. ``"[montecarlo] laws (eq13):"``), of its timing ``[study]``."""
    return _Parser(settings.source).make_case(settings, label, name, law, params_name, params,
                                              control_rate=settings.control_rate, options=options)


# --- helpers -----------------------------------------------------------------------------

_PLANT_FACTS: dict = {}


def _plant_facts(source: PlantSource) -> tuple[Estimates, np.ndarray]:
    """The parameters and the home of a plant, loading it once per process and file
    content (a Monte Carlo study with ``vary`` tables reads its sections once per trial)."""
    urdf, sidecar = source.files()
    key = (source,) + tuple(Path(f).read_bytes() if f is not None and Path(f).is_file() else None
                            for f in (urdf, sidecar))
    if key not in _PLANT_FACTS:
        sm = source.load()
        _PLANT_FACTS[key] = (sm.parameters if sm.parameters is not None else plant_values(sm),
                             home_pose(sm))
    parameters, home = _PLANT_FACTS[key]
    return parameters, home.copy()


class _Parser(SectionReader):
    """Validation with messages that name the source file, the section and the key."""

    def rate(self, table: dict, key: str, where: str, default) -> float | None:
        value = table.get(key, default)
        if value == CONTINUOUS and isinstance(value, str):
            return None
        if not is_number(value) or not value > 0:
            self.fail(where, f"{key} must be a positive number (Hz) or \"{CONTINUOUS}\", "
                             f"got {show(value)}")
        return float(value)

    # --- sections ---

    def study(self, data: dict, path: Path | None) -> Study:
        if not isinstance(data, dict):
            raise StudyError(f"{self.source}: a study must be a table, got {show(data)}")
        for key, value in data.items():
            if key not in SECTIONS:
                hint = did_you_mean(key, SECTIONS, "[{}]")
                what = f"unknown section [{key}]" if isinstance(value, dict) else \
                    f"unknown top-level key {key!r}"
                raise StudyError(f"{self.source}: {what}{hint}; known sections: "
                                 f"{', '.join('[[case]]' if s == 'case' else f'[{s}]' for s in SECTIONS)}")
        settings = self.settings(data, STUDY_KEYS)
        estimates, est_resolved = self.estimates(self.table(data, "estimates"),
                                                 settings.plant_parameters)
        cases_raw = data.get("case")
        if cases_raw is None or cases_raw == []:
            raise StudyError(f"{self.source}: no [[case]] given (a study needs at least one case)")
        if not isinstance(cases_raw, list) or not all(isinstance(c, dict) for c in cases_raw):
            raise StudyError(f"{self.source}: [[case]] must be an array of tables "
                             f"(write each case under [[case]]), got {show(cases_raw)}")
        cases, groups, case_resolved = [], {}, []
        for i, table in enumerate(cases_raw, start=1):
            case, group, res = self.case(i, table, settings, estimates)
            if case.name in groups:
                self.fail(f"[[case]] {i} ({case.name}):", f"name {case.name!r} is used by an "
                          "earlier case; case names must be unique")
            cases.append(case)
            groups[case.name] = group
            case_resolved.append(res)

        for case in cases:
            if case.reference is not None and case.reference not in groups:
                self.fail(f"[[case]] ({case.name}):", f"reference {case.reference!r} names no "
                                                      f"case{did_you_mean(case.reference, groups)}")
        reference = settings.reference
        if reference is not None and reference not in groups:
            self.fail("[study]", f"reference {reference!r} names no case"
                                 f"{did_you_mean(reference, groups)}")
        if reference is None:
            reference = next((c.name for c in cases if c.law == REFERENCE_LAW and c.params_name == EXACT),
                             None)
        resolved = {"source": self.source, **settings.resolved,
                    "estimates": est_resolved, "cases": case_resolved}
        resolved["study"] = {**resolved["study"], "reference": reference}
        extensions = {k: data[k] for k in EXTENSION_SECTIONS if k in data}
        for key, value in extensions.items():
            if not isinstance(value, dict):
                raise StudyError(f"{self.source}: [{key}] must be a table, got {show(value)}")
        return Study(settings.name, settings.description, path, tuple(cases), groups, reference,
                     resolved, extensions, settings.plant,
                     str(settings.resolved["study"].get("claims", "none")))

    def settings(self, data: dict, study_keys) -> Settings:
        """The file-level sections ``[study]``, ``[impedance]``, ``[environment]``,
        ``[task]``, ``[varying_stiffness]`` and ``[sensing]``."""
        st = self.table(data, "study", required=True)
        self.check_keys(st, study_keys, "[study]")
        d = DEFAULTS["study"]
        name = self.string(st, "name", "[study]")
        description = st.get("description", d["description"])
        if not isinstance(description, str):
            self.fail("[study]", f"description must be a string, got {show(description)}")
        duration = self.number(st, "duration", "[study]", d["duration"], unit="s")
        auto_dt = st.get("dt") == AUTO_DT
        if isinstance(st.get("dt"), str) and not auto_dt:
            self.fail("[study]", f'dt must be a positive number (s) or "{AUTO_DT}", got {show(st["dt"])}')
        dt = None if auto_dt else self.number(st, "dt", "[study]", d["dt"], unit="s")
        if dt is not None:
            self.within_limits("[study]", duration, dt)
        control_rate = self.rate(st, "control_rate", "[study]", d["control_rate"])
        reference = self.string(st, "reference", "[study]") if "reference" in st else None
        kernel = self.string(st, "kernel", "[study]", d["kernel"], choices=KERNELS)
        claims = self.string(st, "claims", "[study]", "none", choices=CLAIMS)

        plant, plant_parameters, home = self.plant(self.table(data, "plant"))
        imp_t = self.table(data, "impedance")
        self.check_keys(imp_t, tuple(IMPEDANCE_DEFAULTS), "[impedance]")
        if not plant.is_paper and not imp_t:
            self.fail("[impedance]", "a study of another manipulator than the paper's must give "
                                     "Mx, Bx and Kx (the paper's 50, 1000, 5000 suit its 68 kg platform)")
        imp = {k: self.diagonal(imp_t, k, "[impedance]", v) for k, v in IMPEDANCE_DEFAULTS.items()}
        environment, env_resolved = self.environment(self.table(data, "environment"), home)
        if dt is None:  # dt = "auto": from the plane
            dt = self.auto_step(environment, control_rate, plant_parameters)
            self.within_limits("[study]", duration, dt)
        self.contact_step(environment, dt, plant_parameters)
        task = self.table(data, "task", required=True)
        self.check_keys(task, TASK_KEYS, "[task]")
        Fd = self.press(task, environment) if "press" in task else self.vector6(task, "Fd", "[task]")
        # no start: at rest at the loaded model's nominal pose, as a Case without x_start
        x_start = self.vector6(task, "start", "[task]") if "start" in task else None
        vs_t = self.table(data, "varying_stiffness")
        self.check_keys(vs_t, GAIN_KEYS, "[varying_stiffness]")
        vs = self.gain_table(vs_t, "[varying_stiffness]")
        vs.setdefault("acceleration", DEFAULTS["varying_stiffness"]["acceleration"])
        vs.setdefault("cutoff_hz", DEFAULTS["varying_stiffness"]["cutoff_hz"])
        vs.setdefault("error_space", DEFAULTS["varying_stiffness"]["error_space"])
        integral_t = self.table(data, "integral")
        self.check_keys(integral_t, INTEGRAL_KEYS, "[integral]")
        rho = self.number(integral_t, "rho", "[integral]", DEFAULTS["integral"]["rho"])
        for key in BOUND_KEYS:
            vs.setdefault(key, DEFAULTS["varying_stiffness"][key])
        noise, seed = self.sensing(self.table(data, "sensing"))
        sensing, actuation, signal_resolved = self.signals(self.table(data, "sensing"),
                                                           self.table(data, "actuation"),
                                                           dt if control_rate is None else 1.0 / control_rate,
                                                           "actuation" in data)
        resolved = {
            "study": {"name": name, "description": description, "duration": duration, "dt": dt,
                      **({"dt_rule": AUTO_DT} if auto_dt else {}),
                      "control_rate": CONTINUOUS if control_rate is None else control_rate,
                      "reference": reference, "kernel": kernel,
                      **({"claims": claims} if "claims" in study_keys else {})},
            "impedance": {k: as_list(v) for k, v in imp.items()},
            "environment": env_resolved,
            "task": {"Fd": as_list(Fd), "start": start_record(x_start, home),
                     **({"press": float(task["press"])} if "press" in task else {})},
            "varying_stiffness": {k: (as_list(v) if isinstance(v, np.ndarray) else v)
                                  for k, v in vs.items()},
            "sensing": {**{k: getattr(noise, NOISE_KEYS[k]) for k in NOISE_KEYS}, "seed": seed},
        }
        if "plant" in data:  # recorded only when given: a study of the paper's records none
            resolved = {"plant": plant.record(), **resolved}
        if "integral" in data:  # recorded when given (the studies without it resolve as before)
            resolved["integral"] = {"rho": rho}
        for section, values in signal_resolved.items():  # recorded when given, as [integral]
            resolved.setdefault(section, {}).update(values)
        return Settings(self.source, name, description, duration, dt, control_rate, reference, kernel,
                        ImpedanceModel.make(**imp), environment, env_resolved, Fd, x_start, vs,
                        noise, seed, resolved, plant, plant_parameters, tuple(float(v) for v in home), rho,
                        sensing, actuation)

    def plant(self, t: dict) -> tuple[PlantSource, Estimates | None, np.ndarray]:
        """``[plant]``: the manipulator, the parameters it is made of (None: not known) and its
        home; a URDF is loaded here (its home and parameters are in the file)."""
        where = "[plant]"
        self.check_keys(t, PLANT_KEYS, where)
        home = tuple(float(v) for v in self.vector6(t, "home", where)) if "home" in t else None
        given = [k for k in PLANT_PARAMETER_KEYS + LAYOUT_KEYS if k in t]
        if "urdf" in t and given:
            self.fail(where, f"urdf and the parameter {given[0]} are exclusive: give a URDF "
                             "or the manipulator's parameters, not both")
        if "sidecar" in t and "urdf" not in t:
            self.fail(where, "sidecar needs urdf (the sidecar of the URDF it names)")
        if given:
            changes = {k: self.parameter(t[k], k, where) for k in given}
            try:
                params = ACTUAL.replace(**layout_changes(changes))
            except ParameterError as err:
                self.fail(where, str(err))
            source = PlantSource(parameters=params, changes=changes, home=home)
        elif "urdf" in t:
            base = Path(self.source).parent if Path(self.source).is_file() else Path.cwd()
            urdf = base / self.string(t, "urdf", where)
            sidecar = base / self.string(t, "sidecar", where) if "sidecar" in t else None
            source = PlantSource(urdf=urdf, sidecar=sidecar, home=home)
        else:
            source = PlantSource(home=home)
        if source.is_paper:
            return PAPER, ACTUAL, np.array(X0)
        try:
            parameters, home_found = _plant_facts(source)
        except StewartPinError as err:
            self.fail(where, str(err))
        return source, parameters, home_found

    def within_limits(self, where: str, duration: float, dt: float | None) -> None:
        """The size limits of :mod:`stewart_pin.studies.limits` on a run's duration and step."""
        at_most(self.source, where, "duration", duration, MAX_DURATION_S, "MAX_DURATION_S", "s")
        if dt is not None:
            if dt < MIN_DT_S:
                self.fail(where, f"dt = {dt:.6g} s is below the limit of {MIN_DT_S:g} s "
                                 "(stewart_pin.studies.limits.MIN_DT_S, see docs/limits.md)")
            at_most(self.source, where, "duration / dt", duration / dt, MAX_STEPS_PER_RUN,
                    "MAX_STEPS_PER_RUN", "integrator steps")

    def gain_table(self, t: dict, where: str) -> dict:
        """The gain keys of a table (the section or a case), validated; only those given."""
        out: dict[str, Any] = {}
        for direct, scaled in (("Gp", "gp_times_fd"), ("GI", "gi_times_fd")):
            if direct in t and scaled in t:
                self.fail(where, f"{direct} and {scaled} are exclusive: give {direct} directly "
                                 f"or {scaled} (divided by |Fd|), not both")
            for key in (direct, scaled):
                if key in t:
                    out[key] = self.diagonal(t, key, where, rng="any")
        if "acceleration" in t:
            out["acceleration"] = self.string(t, "acceleration", where, choices=ACCELERATIONS)
        if "cutoff_hz" in t:
            out["cutoff_hz"] = self.number(t, "cutoff_hz", where, unit="Hz")
        if "error_space" in t:
            out["error_space"] = self.string(t, "error_space", where, choices=ERROR_SPACES)
        for key in ("max_gain_ratio", "smooth_eps"):
            if key in t:
                out[key] = self.number(t, key, where)
        for key in ("kx_min", "kx_max"):
            if key in t:
                out[key] = self.number(t, key, where, rng="any")
        low, high = out.get("kx_min"), out.get("kx_max")
        if low is not None and high is not None and not low < high:
            self.fail(where, f"kx_min must be below kx_max, got {show(low)} and {show(high)}")
        return out

    # --- cases ---

    def case(self, i: int, t: dict, settings: Settings, estimates: dict):
        label = f"[[case]] {i}"
        if isinstance(t.get("name"), str) and t["name"].strip():
            label = f"[[case]] {i} ({t['name']})"
        self.check_keys(t, CASE_KEYS, f"{label}")
        name = self.string(t, "name", label)
        law = resolve_law(self.source, t.get("law"), label) if "law" in t else self.string(t, "law", label)
        options = law_options(self.source, t, law, label)
        params_name = self.string(t, "params", label)
        if params_name not in estimates:
            known = ", ".join(estimates)
            self.fail(label, f"params {params_name!r} names no [estimates.{params_name}] "
                             f"(known: {known})")
        group = self.string(t, "group", label, DEFAULTS["case"]["group"])
        own_reference = self.string(t, "reference", label) if "reference" in t else None
        may_fail = t.get("may_fail", DEFAULTS["case"]["may_fail"])
        if not isinstance(may_fail, bool):
            self.fail(label, f"may_fail must be true or false, got {show(may_fail)}")
        Fd = self.vector6(t, "Fd", label, settings.Fd)
        duration = self.number(t, "duration", label, settings.duration, unit="s")
        if "duration" in t:
            self.within_limits(label, duration, settings.dt)
        control_rate = self.rate(t, "control_rate", label, settings.control_rate) \
            if "control_rate" in t else settings.control_rate
        own = self.gain_table(t, label)
        if own and not (law in LAW_REGISTRY and LAW_REGISTRY[law].needs_gains):
            self.fail(label, f"{next(iter(own))} applies only to eq13 cases (law is {law!r})")
        rate_where = label if "control_rate" in t else "[study]"
        duration_where = label if ("duration" in t or "control_rate" in t) else "[study]"
        case, resolved = self.make_case(settings, label, name, law, params_name,
                                        estimates[params_name], Fd=Fd, duration=duration,
                                        control_rate=control_rate, own_gains=own,
                                        group=group, may_fail=may_fail,
                                        reference=own_reference, rate_where=rate_where,
                                        duration_where=duration_where, options=options)
        return case, group, resolved

    def make_case(self, settings: Settings, label: str, name: str, law: str, params_name: str,
                  params, *, Fd=None, duration=None, control_rate=None, own_gains=None,
                  group: str = DEFAULT_GROUP, may_fail: bool = False,
                  reference: str | None = None, rate_where: str = "[study]", duration_where: str = "[study]",
                  options: dict | None = None):
        """A :class:`Case` from the settings (and a case's own overrides); messages about
        the case itself name ``label``, about its timing ``rate_where`` / ``duration_where``."""
        Fd = settings.Fd if Fd is None else Fd
        duration = settings.duration if duration is None else duration
        dt = settings.dt
        gains, gains_resolved = None, None
        entry = LAW_REGISTRY.get(law)
        if entry is not None and entry.needs_gains:
            gains, gains_resolved = self.gains(label, own_gains or {}, settings.vs, Fd)
        integral = None
        if entry is not None and entry.needs_integral:  # Eq. 11's acceleration estimate as Eq. 13's
            integral = IntegralGains(settings.rho, settings.vs["acceleration"], settings.vs["cutoff_hz"])
        try:
            case = Case(name=name, law=law, impedance=settings.impedance,
                        environment=settings.environment, Fd=Fd, duration=duration,
                        params_name=params_name, params=params, dt=dt,
                        control_rate=control_rate, gains=gains, noise=settings.noise,
                        seed=settings.seed, x_start=settings.x_start, group=group,
                        may_fail=may_fail, reference=reference, kernel=settings.kernel,
                        integral=integral, law_options=options or {}, sensing=settings.sensing,
                        actuation=settings.actuation)
        except StewartPinError as err:
            self.fail(label, str(err))
        try:
            per = samples_per_period(case)
        except StewartPinError:
            self.fail(rate_where, f"control_rate: the control period 1/{control_rate:g} s is "
                                  f"not a whole number of integrator steps dt = {dt:g} s")
        period = per * dt
        ratio = duration / period
        if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            self.fail(duration_where, f"duration {duration:g} s is not a whole number of "
                                      f"control periods of {period:g} s")
        imp = settings.impedance
        resolved = {
            "name": name, "law": law, "params": params_name, "group": group, "may_fail": may_fail,
            "reference": reference,
            "Fd": as_list(Fd), "duration": duration, "dt": dt,
            "control_rate": CONTINUOUS if control_rate is None else control_rate,
            "x_start": start_record(settings.x_start, settings.home),
            "impedance": {"Mx": as_list(imp.Mx), "Bx": as_list(imp.Bx), "Kx": as_list(imp.Kx)},
            "environment": settings.env_resolved,
            "gains": gains_resolved,
            "noise": {k: getattr(settings.noise, f) for k, f in NOISE_KEYS.items()},
            "seed": settings.seed,
        }
        if law not in LAW_REGISTRY:  # a law of one's own: its file, sha256 and options
            resolved["plugin"] = {**(plugin_record(law) or {}), "options": dict(options or {})}
        if integral is not None:
            resolved["integral"] = {"rho": integral.rho, "acceleration": integral.acceleration,
                                    "cutoff_hz": integral.cutoff_hz}
        for section, keys in (("sensing", SIGNAL_KEYS), ("actuation", ACTUATION_KEYS)):
            given = {k: v for k, v in settings.resolved.get(section, {}).items() if k in keys}
            if given:  # recorded when the file gives them (the studies without resolve as before)
                resolved[section] = given
        return case, resolved

    def gains(self, label: str, own: dict, vs: dict, Fd: np.ndarray):
        force = math.hypot(*map(float, Fd[:3]))  # no overflow for forces near the float limit
        out: dict[str, Any] = {}
        record: dict[str, Any] = {}
        for direct, scaled in (("Gp", "gp_times_fd"), ("GI", "gi_times_fd")):
            source = own if (direct in own or scaled in own) else vs
            if direct in source:
                out[direct] = source[direct]
                record[scaled] = None
            elif scaled in source:
                if force == 0.0:
                    self.fail(label, f"{scaled} needs a non-zero desired force |Fd[0:3]| "
                                     f"(Fd = {show(as_list(Fd))})")
                out[direct] = source[scaled] / force
                record[scaled] = as_list(source[scaled])
            else:
                self.fail(label, f"eq13 needs {direct}: give {direct} or {scaled} in "
                                 f"[varying_stiffness] or in the case")
        acceleration = own.get("acceleration", vs["acceleration"])
        cutoff = own.get("cutoff_hz", vs["cutoff_hz"])
        space = own.get("error_space", vs["error_space"])
        bounds = {key: own.get(key, vs[key]) for key in BOUND_KEYS}
        try:
            gains = VaryingStiffnessGains(out["Gp"], out["GI"], acceleration, cutoff, space, **bounds)
        except StewartPinError as exc:  # kx_min >= kx_max across the section and the case
            self.fail(label, str(exc))
        record = {"Gp": as_list(out["Gp"]), "GI": as_list(out["GI"]), **record,
                  "Fd_norm": force, "acceleration": acceleration, "cutoff_hz": cutoff,
                  "error_space": space, **bounds}
        return gains, record
