"""The readers of a study file's physical sections: the environment (and what the controller
believes of it), the sensors and actuators, and the parameter sets of ``[estimates]``.

:class:`SectionReader` is the part of :mod:`stewart_pin.studies.reader`'s parser that turns
these sections into the objects of the simulation (:mod:`stewart_pin.simulation.environment`,
:class:`~stewart_pin.control.sensing.SensingSettings`,
:class:`~stewart_pin.simulation.actuation.ActuationSettings`,
:class:`~stewart_pin.model.parameters.StewartParameters`), every mistake a one-line
:class:`~stewart_pin.errors.StudyError` naming the file, the section and the key. The keys
and defaults are :mod:`stewart_pin.studies.keys`.
"""

from __future__ import annotations

import json
import math
from typing import cast

import numpy as np

from stewart_pin.control.sensing import SensingSettings, SensorNoise
from stewart_pin.errors import ParameterError, StewartPinError
from stewart_pin.model.groups import Estimates
from stewart_pin.model.parameters import ACTUAL, LAYOUT_KEYS, StewartParameters, layout_changes
from stewart_pin.simulation.actuation import ActuationSettings
from stewart_pin.simulation.environment import (
    MAX_CONTACT_STEP,
    Plane,
    SpringDamper,
    UnilateralSurface,
    with_believed,
)
from stewart_pin.simulation.environment_plugin import (
    ENVIRONMENT_GROUP,
    PluginEnvironment,
    environment_record,
    load_environment,
)
from stewart_pin.studies.keys import (
    ACTUATION_KEYS,
    BELIEVED_KEYS,
    DEFAULTS,
    ENVIRONMENT_KEYS,
    ENVIRONMENT_KINDS,
    EXACT,
    NOISE_KEYS,
    PARAM_DEFAULTS,
    PLANE_KEYS,
    SENSING_KEYS,
    SIDES,
    SIGNAL_KEYS,
    X0,
    as_list,
)
from stewart_pin.studies.plugins import study_folder
from stewart_pin.studies.validation import TableReader, integer, is_number, show


class SectionReader(TableReader):
    """The physical sections of a study file, validated (one-line errors)."""

    def environment(self, t: dict, home=X0):
        env, resolved = self.true_environment(t, home)
        if "believed" not in t:
            return env, resolved
        where = "[environment.believed]"
        b = t["believed"]
        if not isinstance(b, dict):
            self.fail("[environment]", f"believed must be a table, got {show(b)}")
        self.check_keys(b, BELIEVED_KEYS, where)
        if isinstance(env, PluginEnvironment):  # its constructor's options, as given
            try:
                believed_env = env.with_values(**b)
                believed_env.linearize(believed_env.xe, np.zeros(6))
            except StewartPinError as err:
                self.fail(where, str(err))
            return with_believed(env, b), {**resolved, "believed": dict(b)}
        plane = isinstance(env, Plane)
        read = (lambda k, rng: self.number(b, k, where, rng=rng)) if plane else (
            lambda k, rng: self.diagonal(b, k, where, rng=rng))
        believed = {k: read(k, rng) for k, rng in (("Ke", "positive"), ("Be", "non-negative")) if k in b}
        env = with_believed(env, believed)
        return env, {**resolved, "believed": {k: (v if plane else as_list(v)) for k, v in believed.items()}}

    def press(self, task: dict, env) -> np.ndarray:
        """``[task] press`` (N, > 0): the desired wrench ``press n`` along a plane's normal
        (its force on the tip), instead of ``Fd``: so a drawn normal carries the task's force."""
        if "Fd" in task:
            self.fail("[task]", "press and Fd are exclusive: give the force along the plane's normal "
                                "(press) or the wrench (Fd), not both")
        if not isinstance(env, Plane):
            self.fail("[task]", "press applies only to [environment] kind = \"plane\" (a force along its normal)")
        return np.r_[self.number(task, "press", "[task]", unit="N") * env.normal, np.zeros(3)]

    def auto_step(self, env, control_rate, parameters) -> float:
        """``dt = "auto"``: the control period divided by the smallest whole number ``k`` that
        keeps a plane's ``sqrt(K / m) dt`` within
        :data:`~stewart_pin.simulation.environment.MAX_CONTACT_STEP` (``m`` the platform's
        mass, as :meth:`contact_step`); one-line errors where there is no plane, no control
        rate or no known platform mass."""
        mass = getattr(parameters, "platform_mass", None)
        if not isinstance(env, Plane):
            self.fail("[study]", 'dt = "auto" sets the step from a plane\'s stiffness: it needs '
                                 '[environment] kind = "plane"')
        if control_rate is None:
            self.fail("[study]", 'dt = "auto" divides the control period: it needs a control_rate')
        if mass is None:
            self.fail("[study]", 'dt = "auto" needs the platform\'s mass, not known for this plant; '
                                 "give dt in seconds")
        period = 1.0 / float(control_rate)
        k = max(1, math.ceil(env.contact_frequency(float(mass)) * period / MAX_CONTACT_STEP - 1e-12))
        return period / k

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
        return env, {"kind": "plane", "Ke": Ke, "Be": Be, "normal": as_list(env.normal),
                     "point": vectors["point"], "friction": friction, "Kt": Kt, "Bt": Bt}

    def own_environment(self, t: dict) -> tuple[PluginEnvironment, dict]:
        """``kind = "FILE.py:CLASS"``, ``"package.module:CLASS"`` or an entry point of
        ``stewart_pin.environments``: the class built with the other keys as keyword options
        (:mod:`stewart_pin.simulation.environment_plugin`)."""
        kind = t["kind"]
        options = {k: v for k, v in t.items() if k not in ("kind", "believed")}
        try:
            env = load_environment(kind, options, study_folder(self.source))
        except StewartPinError as err:
            if ":" not in kind and "neither a registered name" in str(err):
                self.fail("[environment]", f"kind must be one of {' | '.join(map(repr, ENVIRONMENT_KINDS))}, "
                                           f"FILE.py:CLASS, package.module:CLASS or an installed "
                                           f"environment's name (entry-point group {ENVIRONMENT_GROUP}), "
                                           f"got {show(kind)}")
            self.fail("[environment]", str(err))
        return env, {"kind": kind, **options, "plugin": environment_record(env)}

    def true_environment(self, t: dict, home=X0):
        where = "[environment]"
        d = DEFAULTS["environment"]
        if isinstance(t.get("kind"), str) and t["kind"] not in ENVIRONMENT_KINDS:
            return self.own_environment(t)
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
            return env, {"kind": kind, "Ke": as_list(Ke), "Be": as_list(Be), "location": as_list(xe)}
        side = self.string(t, "side", where, d["side"], SIDES)
        env = UnilateralSurface.make(Ke, Be, xe, side)
        return env, {"kind": kind, "Ke": env.Ke, "Be": env.Be, "location": as_list(xe), "side": side}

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
            resolved["sensing"] = {"force_bias": as_list(bias), "force_cutoff_hz": cutoff,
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
            self.check_keys(fields, tuple(PARAM_DEFAULTS) + LAYOUT_KEYS, where)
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
        default = PARAM_DEFAULTS.get(key, 0.0)  # LAYOUT_KEYS: numbers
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
