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
import json
import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np

from stewart_pin.control.integral import IntegralGains
from stewart_pin.control.laws import ImpedanceModel
from stewart_pin.control.registry import LAW_REGISTRY, REFERENCE_LAW
from stewart_pin.control.sensing import SensingSettings, SensorNoise
from stewart_pin.control.varying_stiffness import ERROR_SPACES, VaryingStiffnessGains
from stewart_pin.defaults import DEFAULTS as CASE_DEFAULTS
from stewart_pin.errors import ParameterError, StewartPinError, StudyError
from stewart_pin.model.groups import Estimates, plant_values
from stewart_pin.model.loading import shipped_path
from stewart_pin.model.parameters import ACTUAL, LAYOUT_KEYS, StewartParameters, layout_changes
from stewart_pin.model.source import PAPER, PlantSource, home_pose
from stewart_pin.simulation.actuation import ActuationSettings
from stewart_pin.simulation.case import KERNELS, Case, samples_per_period
from stewart_pin.simulation.environment import (
    MAX_CONTACT_STEP,
    NOMINAL_POSE,
    Environment,
    Plane,
    SpringDamper,
    UnilateralSurface,
    with_believed,
)
from stewart_pin.studies.limits import MAX_DURATION_S, MAX_STEPS_PER_RUN, MIN_DT_S
from stewart_pin.studies.overrides import parse_overridden
from stewart_pin.studies.plugins import law_options, plugin_record, resolve_law
from stewart_pin.studies.sweep import point_record, refuse_sweep, select_point
from stewart_pin.studies.validation import (
    TableReader,
    at_most,
    did_you_mean,
    integer,
    is_number,
    one_line,
    show,
)

X0 = NOMINAL_POSE
"""The nominal tip pose of the actual parameters (m, rad): the default location (and the
recorded default start: a case without ``start`` starts at the loaded model's own
nominal pose, this one for the shipped model)."""

DEFAULT_GROUP: str = CASE_DEFAULTS["case"]["group"]
EXACT = "exact"
CONTINUOUS = "continuous"

STUDY_KEYS = ("name", "description", "duration", "dt", "control_rate", "reference", "kernel", "claims")
CLAIMS = ("paper", "none")
"""``[study] claims``: ``"paper"``, the study reproduces the paper's Section 4 and its
``claims.md`` rates claims (a)-(f); ``"none"`` (the default), no claims are rated."""
IMPEDANCE_DEFAULTS = CASE_DEFAULTS["impedance"]
ENVIRONMENT_KEYS = ("kind", "Ke", "Be", "location", "side", "believed")
PLANE_KEYS = ("kind", "Ke", "Be", "normal", "point", "friction", "Kt", "Bt", "believed")
BELIEVED_KEYS = ("Ke", "Be")
ENVIRONMENT_KINDS = ("spring_damper", "unilateral", "plane")
SIDES = ("above", "below")
TASK_KEYS = ("Fd", "start", "press")
BOUND_KEYS = ("max_gain_ratio", "kx_min", "kx_max", "smooth_eps")
GAIN_KEYS = ("gp_times_fd", "gi_times_fd", "Gp", "GI", "acceleration", "cutoff_hz", "error_space") + BOUND_KEYS
ACCELERATIONS = ("filtered", "true")
NOISE_KEYS = {"noise_l": "l", "noise_ld": "ld", "noise_Fe": "Fe", "noise_x": "x", "noise_xd": "xd"}
SIGNAL_KEYS = ("force_bias", "force_cutoff_hz", "encoder_resolution", "delay_samples")
SENSING_KEYS = tuple(NOISE_KEYS) + ("seed",) + SIGNAL_KEYS
ACTUATION_KEYS = ("saturate", "lag_s")
CASE_KEYS = ("name", "law", "params", "group", "reference", "may_fail", "Fd", "duration", "control_rate",
             "options") + GAIN_KEYS
INTEGRAL_KEYS = ("rho",)
SECTIONS = ("study", "plant", "impedance", "environment", "task", "varying_stiffness", "integral",
            "sensing", "actuation", "estimates", "case", "stability", "montecarlo")
EXTENSION_SECTIONS = ("stability", "montecarlo")
"""Sections kept raw in :attr:`Study.extensions` for the command that reads them
(``stewart-pin stability``, ``stewart-pin montecarlo``), which validates them; the
other commands ignore them."""

DEFAULTS: dict[str, dict[str, Any]] = {
    **CASE_DEFAULTS,
    "environment": {**CASE_DEFAULTS["environment"], "location": list(X0)},
    "task": {"start": list(X0)},
}
"""Every default of the study format: :data:`stewart_pin.defaults.DEFAULTS` and the default
poses (``docs/study-files.md`` is the reference)."""

_PARAM_DEFAULTS = {f.name: getattr(ACTUAL, f.name) for f in dataclasses.fields(StewartParameters)}
PLANT_FILE_KEYS = ("urdf", "sidecar", "home")
PLANT_PARAMETER_KEYS = tuple(k for k in _PARAM_DEFAULTS if k != "leg_length_offsets")
"""The ``[plant]`` keys: a URDF (and sidecar) or the parameters of the manipulator (every
:class:`~stewart_pin.model.parameters.StewartParameters` field but ``leg_length_offsets``, an
error of the controller's sensors, not of the manipulator), and its ``home``."""
PLANT_KEYS = PLANT_FILE_KEYS + PLANT_PARAMETER_KEYS + LAYOUT_KEYS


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

def _list(arr) -> list[float]:
    return [float(v) for v in np.asarray(arr, float).ravel()]


def _start(x_start, home=X0) -> list[float]:
    """A start as recorded: the plant's home when the file gives none."""
    return _list(home if x_start is None else x_start)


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


class _Parser(TableReader):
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
        dt = self.number(st, "dt", "[study]", d["dt"], unit="s")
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
                      "control_rate": CONTINUOUS if control_rate is None else control_rate,
                      "reference": reference, "kernel": kernel,
                      **({"claims": claims} if "claims" in study_keys else {})},
            "impedance": {k: _list(v) for k, v in imp.items()},
            "environment": env_resolved,
            "task": {"Fd": _list(Fd), "start": _start(x_start, home),
                     **({"press": float(task["press"])} if "press" in task else {})},
            "varying_stiffness": {k: (_list(v) if isinstance(v, np.ndarray) else v)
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

    def environment(self, t: dict, home=X0):
        env, resolved = self.true_environment(t, home)
        if "believed" not in t:
            return env, resolved
        where = "[environment.believed]"
        b = t["believed"]
        if not isinstance(b, dict):
            self.fail("[environment]", f"believed must be a table, got {show(b)}")
        self.check_keys(b, BELIEVED_KEYS, where)
        plane = isinstance(env, Plane)
        read = (lambda k, rng: self.number(b, k, where, rng=rng)) if plane else (
            lambda k, rng: self.diagonal(b, k, where, rng=rng))
        believed = {k: read(k, rng) for k, rng in (("Ke", "positive"), ("Be", "non-negative")) if k in b}
        env = with_believed(env, believed)
        return env, {**resolved, "believed": {k: (v if plane else _list(v)) for k, v in believed.items()}}

    def press(self, task: dict, env) -> np.ndarray:
        """``[task] press`` (N, > 0): the desired wrench ``press n`` along a plane's normal
        (its force on the tip), instead of ``Fd``: so a drawn normal carries the task's force."""
        if "Fd" in task:
            self.fail("[task]", "press and Fd are exclusive: give the force along the plane's normal "
                                "(press) or the wrench (Fd), not both")
        if not isinstance(env, Plane):
            self.fail("[task]", "press applies only to [environment] kind = \"plane\" (a force along its normal)")
        return np.r_[self.number(task, "press", "[task]", unit="N") * env.normal, np.zeros(3)]

    def contact_step(self, env, dt: float, parameters) -> None:
        """A one-line error where the step ``dt`` is too coarse for a plane's stiffness:
        ``sqrt(K / m) dt`` above :data:`~stewart_pin.simulation.environment.MAX_CONTACT_STEP`
        with ``m`` the platform's mass (the lightest mass the contact can move; skipped when
        the plant's parameters are not known)."""
        mass = getattr(parameters, "platform_mass", None)
        if not isinstance(env, Plane) or mass is None:
            return
        w = env.contact_frequency(float(mass))
        if w * dt > MAX_CONTACT_STEP:
            self.fail("[study]", f"dt = {dt:.6g} s is too coarse for the plane's stiffness: "
                                 f"sqrt(Ke / m) dt = {w * dt:.3g} with m = {float(mass):g} kg "
                                 f"(the platform), above {MAX_CONTACT_STEP:g}; use dt <= "
                                 f"{MAX_CONTACT_STEP / w:.3g} s")

    def plane(self, t: dict, home) -> tuple[Plane, dict]:
        """``kind = "plane"``: its keys, validated (one-line errors)."""
        where = "[environment]"
        self.check_keys(t, PLANE_KEYS, where)
        d = DEFAULTS["environment"]
        Ke = self.number(t, "Ke", where, d["Ke"], "positive", "N/m")
        Be = self.number(t, "Be", where, d["Be"], "non-negative", "N s/m")
        friction = self.number(t, "friction", where, 0.0, "non-negative")
        Kt = self.number(t, "Kt", where, Ke, "positive", "N/m")
        Bt = self.number(t, "Bt", where, Be, "non-negative", "N s/m")
        vectors = {}
        for key, default in (("normal", [0.0, 0.0, -1.0]), ("point", list(home)[:3])):
            value = t.get(key, default)
            if not (isinstance(value, list) and len(value) == 3 and all(is_number(v) for v in value)):
                self.fail(where, f"{key} must be 3 numbers, got {show(value)}")
            vectors[key] = [float(v) for v in value]
        if not np.linalg.norm(vectors["normal"]) > 1e-12:
            self.fail(where, "normal must not be zero (the direction of the plane's force on the tip)")
        env = Plane.make(vectors["normal"], vectors["point"], Ke, Be, friction, Kt, Bt)
        return env, {"kind": "plane", "Ke": Ke, "Be": Be, "normal": _list(env.normal),
                     "point": vectors["point"], "friction": friction, "Kt": Kt, "Bt": Bt}

    def true_environment(self, t: dict, home=X0):
        where = "[environment]"
        d = DEFAULTS["environment"]
        kind = self.string(t, "kind", where, d["kind"], ENVIRONMENT_KINDS)
        if kind == "plane":
            return self.plane(t, home)
        self.check_keys(t, ENVIRONMENT_KEYS, where)
        Ke = self.diagonal(t, "Ke", where, d["Ke"], "positive")
        Be = self.diagonal(t, "Be", where, d["Be"], "non-negative")
        xe = self.vector6(t, "location", where, list(home))
        if kind == "spring_damper":
            if "side" in t:
                self.fail(where, "side applies only to kind = \"unilateral\"")
            env = SpringDamper.make(Ke, Be, xe)
            return env, {"kind": kind, "Ke": _list(Ke), "Be": _list(Be), "location": _list(xe)}
        side = self.string(t, "side", where, d["side"], SIDES)
        env = UnilateralSurface.make(Ke, Be, xe, side)
        return env, {"kind": kind, "Ke": env.Ke, "Be": env.Be, "location": _list(xe), "side": side}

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

    def sensing(self, t: dict):
        where = "[sensing]"
        self.check_keys(t, SENSING_KEYS, where)
        levels = {field: self.number(t, key, where, DEFAULTS["sensing"][key], "non-negative")
                  for key, field in NOISE_KEYS.items()}
        seed = t.get("seed", DEFAULTS["sensing"]["seed"])
        if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
            self.fail(where, f"seed must be an integer >= 0, got {show(seed)}")
        return SensorNoise(**levels), int(seed)

    def signals(self, sens: dict, act: dict, period: float,
                act_given: bool = False) -> tuple[SensingSettings, ActuationSettings, dict]:
        """``[sensing]``'s sensor models and ``[actuation]`` (each off by default), and what
        to record of them: the given keys' resolved values (``[actuation]`` whole when the
        file has the section, ``act_given``), ``{}`` when none is given (a study without them
        resolves as before). The cut-off is bounded by the Nyquist rate of the
        study's control ``period`` (a case's own control rate: by :class:`~stewart_pin.simulation.case.Case`)."""
        self.check_keys(act, ACTUATION_KEYS, "[actuation]")
        where = "[sensing]"
        d = SensingSettings()
        bias = self.vector6(sens, "force_bias", where, d.force_bias)
        cutoff = self.number(sens, "force_cutoff_hz", where, d.force_cutoff_hz, "non-negative", "Hz")
        resolution = self.number(sens, "encoder_resolution", where, d.encoder_resolution, "non-negative", "m")
        delay = integer(self.source, sens, "delay_samples", where, d.delay_samples)
        saturate = act.get("saturate", False)
        if not isinstance(saturate, bool):
            self.fail("[actuation]", f"saturate must be true or false, got {show(saturate)}")
        lag = self.number(act, "lag_s", "[actuation]", 0.0, "non-negative", "s")
        sensing = SensingSettings(tuple(bias), cutoff, resolution, delay)
        actuation = ActuationSettings(saturate, lag)
        problem = sensing.problem(period)
        if problem:
            self.fail(where, problem)
        resolved: dict = {}
        if any(k in sens for k in SIGNAL_KEYS):
            resolved["sensing"] = {"force_bias": _list(bias), "force_cutoff_hz": cutoff,
                                   "encoder_resolution": resolution, "delay_samples": delay}
        if act_given:
            resolved["actuation"] = {"saturate": saturate, "lag_s": lag}
        return sensing, actuation, resolved

    def estimates(self, t: dict, plant: Estimates | None = ACTUAL):
        """``[estimates.NAME]``: each set is the plant's parameters with the set's fields
        changed; a plant whose parameters are not known takes none."""
        sets: dict[str, Estimates | None] = {EXACT: None}
        resolved = {}
        for name, fields in t.items():
            where = f"[estimates.{name}]"
            if name == EXACT:
                self.fail(where, f"the name {EXACT!r} is reserved for the actual parameters")
            if not isinstance(fields, dict):
                self.fail("[estimates]", f"{name} must be a table [estimates.{name}] of "
                          f"parameter fields, got {show(fields)}")
            self.check_keys(fields, tuple(_PARAM_DEFAULTS) + LAYOUT_KEYS, where)
            changes = {key: self.parameter(value, key, where) for key, value in fields.items()}
            try:
                layout = layout_changes(changes, plant if isinstance(plant, StewartParameters) else None)
                params = cast(StewartParameters, plant).replace(**layout)
            except ParameterError as err:
                self.fail(where, str(err))
            sets[name] = params
            resolved[name] = {key: (json.loads(json.dumps(v)) if isinstance(v, tuple) else v)
                              for key, v in changes.items()}
        return sets, resolved

    def parameter(self, value, key: str, where: str):
        default = _PARAM_DEFAULTS.get(key, 0.0)  # LAYOUT_KEYS: numbers
        if not isinstance(default, tuple):
            if not is_number(value):
                self.fail(where, f"{key} must be a number, got {show(value)}")
            return float(value)
        shape = np.shape(default)

        def nested(v, shp):
            if not shp:
                if not is_number(v):
                    raise ValueError
                return float(v)
            if not isinstance(v, list) or len(v) != shp[0]:
                raise ValueError
            return tuple(nested(e, shp[1:]) for e in v)

        try:
            return nested(value, shape)
        except ValueError:
            dims = " x ".join(str(n) for n in shape)
            self.fail(where, f"{key} must be an array of {dims} numbers, got {show(value)}")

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
            "Fd": _list(Fd), "duration": duration, "dt": dt,
            "control_rate": CONTINUOUS if control_rate is None else control_rate,
            "x_start": _start(settings.x_start, settings.home),
            "impedance": {"Mx": _list(imp.Mx), "Bx": _list(imp.Bx), "Kx": _list(imp.Kx)},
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
                                     f"(Fd = {show(_list(Fd))})")
                out[direct] = source[scaled] / force
                record[scaled] = _list(source[scaled])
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
        record = {"Gp": _list(out["Gp"]), "GI": _list(out["GI"]), **record,
                  "Fd_norm": force, "acceleration": acceleration, "cutoff_hz": cutoff,
                  "error_space": space, **bounds}
        return gains, record
