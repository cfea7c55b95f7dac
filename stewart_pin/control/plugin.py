r"""Your own controller: the protocol a law of one's own implements, and how it is found.

This docstring is the reference of the protocol (``docs/own-controller.md`` walks through it).

The protocol
------------
A law is a class, built once per run and stepped once per control sample::

    class MyLaw:
        label = "My PD"                   # optional: tables and figures (default: the class name)
        needs_pose = False                # optional: True -> step gets a PoseMeasurement
        tunable = {"gain": (0.5, 4.0)}    # optional: options `stewart-pin tune` may vary

        def __init__(self, context, gain=1.0):   # options of the study file, as keywords
            ...
        def step(self, m):                # once per control sample
            return tau                     # six leg forces (N), positive extends the leg

``context`` (:class:`LawContext`) is what a real controller may know, all of it the
controller's own (believed) model, never the plant's: ``context.dynamics`` (the believed
:class:`~stewart_pin.model.dynamics.TaskSpaceDynamics`: ``.kin.forward(l, x_guess)``,
``.kin.jacobian(x)``, ``.kin.leg_lengths(x)``, ``.holding_forces(x)``, ``.terms(x, xd)``,
``.D(x)``: leg forces to tip wrench),
``context.linearization`` (Eq. 3 at ``x0``: ``Mbar``, ``Cbar``, ``Gbar``, ``Dbar``, ``tau0``,
``J``), ``context.impedance`` (Eq. 4's diagonals ``Mx``, ``Bx``, ``Kx``), ``context.Fd`` (the
desired wrench), ``context.x0`` (the nominal pose), ``context.l0`` (the leg lengths there),
``context.period`` (the control period, s) and ``context.environment`` (the environment the
controller believes: ``.xe``, ``.wrench(x, xd)``, ``.linearize(x, xd)``).

``m`` is a :class:`~stewart_pin.control.sensing.LegMeasurement` (``t`` s, ``l`` m, ``ld`` m/s,
``Fe`` N and N m), the sensors' readings with their noise; a law with ``needs_pose = True``
gets a :class:`~stewart_pin.control.sensing.PoseMeasurement` instead (also ``x``, ``xd``): a
sensor of the tip pose, an extra the output names (``stewart-pin simulate``'s report).

Optional members
----------------
``label``
    The name in tables and figures (default: the class name).
``state``
    A law with memory keeps ALL of it in one attribute ``state``, a 1-D float array, and
    reads and writes it in ``step`` (e.g. ``self.state = self.state + self.period * e``).
    The tool reads it after ``__init__`` (the initial state), assigns it before each
    ``step`` and reads it back after: so a run can be resumed from any state, and the
    closed loop linearized about its equilibrium. Memory kept anywhere else is invisible to
    the stability analysis and breaks resuming.
``stiffness``
    Six values logged in the ``Kx_*`` columns (default: ``context.impedance.Kx``).
``linear_form(m)``
    The exact linear form of the sampled law about the measurement ``m`` (with ``self.state``
    at its equilibrium value): the 6 x 30 matrix ``D`` of a law without state, or
    ``(A, B, C, D)`` with ``s_k+1 = A s_k + B y_k``, ``tau_k = C s_k + D y_k``; ``y`` are the
    30 signals :data:`~stewart_pin.control.laws.MEASUREMENT_SIGNALS` (pose, twist, leg
    lengths, leg rates, wrench). Without it the stability analysis differentiates ``step``.
``tunable``
    ``{option: (low, high)}``: the options ``stewart-pin tune`` may vary, and their ranges.

How a law is named
------------------
From a study file (``[[case]] law``, ``[montecarlo] laws``) or the API (:func:`law_entry`):

* a registered name (``"eq10"``): the built-in entry of
  :data:`~stewart_pin.control.registry.LAW_REGISTRY`;
* ``"FILE.py:CLASS"``: the class ``CLASS`` of the Python file ``FILE``, relative to the
  study file's folder (to the working directory from the API);
* ``"package.module:CLASS"``: imported with :mod:`importlib`;
* another bare name: the entry point of that name in the group ``stewart_pin.laws`` of an
  installed package (``[project.entry-points."stewart_pin.laws"] mylab_pd = "mylab.pd:PD"``);
* from Python, the class itself (``Case.make(MyLaw, ...)``).

A file is executed as a module named after its sha256 (so the same text is one module,
whatever its path, and its objects pickle); the class, its file and sha256 are cached per
name, so a study naming a law loads it once. :func:`law_entry` makes a
:class:`~stewart_pin.control.registry.LawEntry` for it on the fly, like a built-in one: the
registry is the one table of laws, plug-ins enter it when first named.

Monte Carlo workers (spawned processes, Dask workers on other machines) do not share the
user's folder: the source text of each plug-in is shipped with the task
(:func:`plugin_sources`) and installed there (:func:`install_sources`) before the law is
named.

Running a study that names a plug-in runs its code (as ``make`` runs a Makefile's
commands). Whoever runs study files they did not write refuses plug-ins with
``--no-plugins`` (every command) or the environment variable ``STEWART_PIN_NO_PLUGINS=1``
(:func:`refuse_plugins`).

Stability
---------
The adapter (:class:`PluginLaw`) gives the analysis what it needs: the sampled map
``(s_k+1, tau_k) = F(s_k, y_k)``; its linear form is the law's own (``linear_form``) or
central differences of ``step`` about the equilibrium (:data:`FD_STEPS`); the equilibrium is
found as for the built-in laws, with the continuous-time reading of the map
``s' = (F_s(s, y) - s) / T`` (zero exactly at a fixed point of the sampled law), whose
linear form ``((A - I) / T, B / T, C, D)`` is also what the continuous verdict uses.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import math
import os
import sys
import types
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from stewart_pin.control.laws import (
    MEASUREMENT_SIGNALS,
    CompiledConstants,
    ImpedanceModel,
    LinearForm,
    OperatingPoint,
)
from stewart_pin.control.sensing import LegMeasurement, PoseMeasurement
from stewart_pin.errors import PluginError
from stewart_pin.model.dynamics import Linearization, TaskSpaceDynamics

LAW_GROUP = "stewart_pin.laws"
"""The entry-point group of installed laws."""
NO_PLUGINS_ENV = "STEWART_PIN_NO_PLUGINS"
"""Set to ``1`` to refuse every plug-in (as ``--no-plugins``)."""
FD_STEPS = np.array([1e-6] * 24 + [1e-3] * 6)
"""Central-difference steps of the 30 measured signals (m, rad, m/s, rad/s; N, N m)."""
STATE_STEP = 1e-6
"""Central-difference step of a law's state (relative to ``max(|s_i|, 1)``)."""

_refused = False


def refuse_plugins(refuse: bool = True) -> None:
    """Refuse (or allow again) every plug-in named after this call (``--no-plugins``)."""
    global _refused
    _refused = refuse


def plugins_refused() -> bool:
    """Whether plug-ins are refused (``--no-plugins`` or ``STEWART_PIN_NO_PLUGINS=1``)."""
    return _refused or os.environ.get(NO_PLUGINS_ENV, "") not in ("", "0")


@dataclass(frozen=True)
class PluginSource:
    """Where a plug-in class comes from: the name it was given (``spec``), the class name,
    its file (``None`` if it has none) with its sha256 and text (``""`` when not known)."""

    spec: str
    class_name: str
    path: str | None
    sha256: str
    text: str = field(default="", repr=False)

    @property
    def where(self) -> str:
        """``FILE:CLASS`` (or the spec) for messages."""
        return f"{self.path}:{self.class_name}" if self.path else f"{self.spec}"


@dataclass(frozen=True)
class LoadedPlugin:
    """A plug-in class and its provenance."""

    cls: type
    source: PluginSource


def is_plugin_spec(name: str) -> bool:
    """Whether ``name`` names a class (``FILE.py:CLASS`` or ``module:CLASS``)."""
    return ":" in name


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def module_name(sha256: str) -> str:
    """The module name of a plug-in file's text: one per text, whatever its path."""
    return f"stewart_pin_plugin_{sha256[:20]}"


def exec_source(text: str, sha256: str, path: str) -> types.ModuleType:
    """The module of a plug-in file's ``text`` (executed once per text, kept in
    ``sys.modules`` under :func:`module_name` so its objects pickle)."""
    name = module_name(sha256)
    if name in sys.modules:
        return sys.modules[name]
    module = types.ModuleType(name)
    module.__file__ = path
    sys.modules[name] = module
    try:
        exec(compile(text, path, "exec"), module.__dict__)
    except BaseException as err:
        del sys.modules[name]
        raise PluginError(f"{path}: executing the file raised {type(err).__name__}: {err}") from None
    return module


def _class_of(module, class_name: str, where: str) -> type:
    cls = getattr(module, class_name, None)
    if cls is None:
        raise PluginError(f"{where}: no class {class_name!r} in it")
    if not isinstance(cls, type):
        raise PluginError(f"{where}:{class_name} is not a class")
    return cls


def _source_of(cls: type, spec: str) -> PluginSource:
    """The provenance of a class given from Python or imported: its module's file."""
    try:
        path = inspect.getsourcefile(cls)
    except TypeError:
        path = None
    if path and Path(path).is_file():
        raw = Path(path).read_bytes()
        return PluginSource(spec, cls.__qualname__, str(Path(path).resolve()), _sha(raw),
                            raw.decode("utf-8", "replace"))
    return PluginSource(spec, cls.__qualname__, None, "")


def load_plugin_class(spec: str, base: Path | str | None = None, group: str = LAW_GROUP) -> LoadedPlugin:
    """The class named by ``spec`` and its provenance (see the module docstring).

    ``spec``: ``FILE.py:CLASS`` (``FILE`` relative to ``base``, default the working
    directory), ``package.module:CLASS``, or a bare entry-point name of ``group``
    (``stewart_pin.laws``, ``stewart_pin.environments``). Every failure is a one-line
    :class:`~stewart_pin.errors.PluginError` naming the file and the class.
    """
    if plugins_refused():
        raise PluginError(f"{spec}: plug-ins are refused here (--no-plugins or {NO_PLUGINS_ENV}=1); "
                          "a plug-in is code, run only those you trust")
    if not is_plugin_spec(spec):
        from importlib.metadata import entry_points

        found = [ep for ep in entry_points(group=group) if ep.name == spec]
        if not found:
            raise PluginError(f"{spec!r} is neither a registered name nor an installed plug-in "
                              f"(entry-point group {group}); a file is named FILE.py:CLASS")
        try:
            cls = found[0].load()
        except Exception as err:
            raise PluginError(f"{spec} ({found[0].value}): loading raised {type(err).__name__}: {err}") from None
        if not isinstance(cls, type):
            raise PluginError(f"{spec} ({found[0].value}) is not a class")
        return LoadedPlugin(cls, _source_of(cls, spec))
    left, _, class_name = spec.rpartition(":")
    if not left or not class_name:
        raise PluginError(f"{spec!r}: a plug-in is named FILE.py:CLASS or package.module:CLASS")
    if left.endswith(".py") or "/" in left or os.sep in left:
        path = Path(left)
        if not path.is_absolute():
            path = Path(base if base is not None else Path.cwd()) / path
        path = path.resolve()
        shipped = SHIPPED_FILES.get(str(path))
        try:
            raw = path.read_bytes()
        except OSError as err:
            if shipped is None:
                what = "law" if group == LAW_GROUP else "environment"
                raise PluginError(f"{path}: cannot read the {what} file ({err.strerror or err}) "
                                  f"(named {spec!r})") from None
            raw = None
        sha = shipped.sha256 if raw is None and shipped is not None else _sha(raw or b"")
        text = shipped.text if raw is None and shipped is not None else (raw or b"").decode("utf-8", "replace")
        module = exec_source(text, sha, str(path))
        return LoadedPlugin(_class_of(module, class_name, str(path)),
                            PluginSource(spec, class_name, str(path), sha, text))
    try:
        module = importlib.import_module(left)
    except Exception as err:
        raise PluginError(f"{spec}: importing {left} raised {type(err).__name__}: {err}") from None
    cls = _class_of(module, class_name, left)
    return LoadedPlugin(cls, _source_of(cls, spec))


def law_entry(name, base: Path | str | None = None):
    """The :class:`~stewart_pin.control.registry.LawEntry` of law ``name``, loading a law of
    one's own the first time it is named (see the module docstring): a registered name, a
    class, ``FILE.py:CLASS`` (relative to ``base``, default the working directory),
    ``package.module:CLASS`` or an installed entry point of ``stewart_pin.laws``. The entry is
    kept in :data:`~stewart_pin.control.registry.PLUGIN_ENTRIES` under the name given (a
    class: ``module:class``); the same name for another file's text is an error."""
    from stewart_pin.control.registry import LAW_REGISTRY, PLUGIN_ENTRIES, class_key

    if isinstance(name, type):
        key = class_key(name)
        if key not in PLUGIN_ENTRIES:
            PLUGIN_ENTRIES[key] = plugin_law_entry(LoadedPlugin(name, _source_of(name, key)))
        return PLUGIN_ENTRIES[key]
    if not isinstance(name, str) or not name:
        raise PluginError(f"a law is a name or a class, got {name!r}")
    if name in LAW_REGISTRY:
        return LAW_REGISTRY[name]
    entry = PLUGIN_ENTRIES.get(name)
    if entry is not None and (base is None or not _is_file_spec(name)):  # base: for a file only
        return entry
    if not is_plugin_spec(name) and entry is None:
        from importlib.metadata import entry_points

        if not any(ep.name == name for ep in entry_points(group=LAW_GROUP)):
            from stewart_pin.control.registry import law_entry as registered

            registered(name)  # the one-line error listing the registered laws
    loaded = load_plugin_class(name, base, LAW_GROUP)
    if entry is not None and entry.source is not None and entry.source.sha256 != loaded.source.sha256:
        raise PluginError(f"law {name!r} names two different files in one run "
                          f"({entry.source.path}, {loaded.source.path})")
    if entry is None or entry.source is None or entry.source.path != loaded.source.path:
        entry = PLUGIN_ENTRIES[name] = plugin_law_entry(loaded)  # (the same text elsewhere: its path)
    return entry


def _is_file_spec(name: str) -> bool:
    """Whether ``name`` is ``FILE.py:CLASS`` (a file, relative to a study's folder), not an
    importable module's class or an entry point (the same whatever the folder)."""
    left = name.rpartition(":")[0]
    return left.endswith(".py") or "/" in left or os.sep in left


SHIPPED_FILES: dict[str, PluginSource] = {}
"""Plug-in files shipped to this process (a Monte Carlo worker) by their path: read in place
of a file the worker does not have (:func:`install_files`)."""


def install_files(sources) -> None:
    """Make the files of ``sources`` readable by :func:`load_plugin_class` in this process
    from their shipped text (a Monte Carlo worker re-reading a study whose trials draw an
    environment's keys names its environment file again)."""
    for src in sources:
        if src.text and src.path:
            SHIPPED_FILES.setdefault(src.path, src)


def install_sources(sources) -> None:
    """Make the plug-ins ``sources`` (:func:`plugin_sources` of the main process) known in
    this process (a Monte Carlo worker) from their shipped text, without their files."""
    from stewart_pin.control import registry

    for src in sources:
        if src.spec in registry.PLUGIN_ENTRIES:
            continue
        if src.text and src.path:
            module = exec_source(src.text, src.sha256, src.path)
            cls = _class_of(module, src.class_name, src.path)
            registry.PLUGIN_ENTRIES[src.spec] = plugin_law_entry(LoadedPlugin(cls, src))
        else:  # an importable module or an entry point: the worker's own installation
            law_entry(src.spec)


def plugin_sources(names) -> list[PluginSource]:
    """The provenance (with the text) of every plug-in among the law names ``names``."""
    from stewart_pin.control.registry import LAW_REGISTRY

    out = []
    for name in dict.fromkeys(names):
        if name not in LAW_REGISTRY:
            src = law_entry(name).source
            if src is not None:
                out.append(src)
    return out


@dataclass(frozen=True)
class LawContext:
    """What a law of one's own is built with (the module docstring lists it): the
    controller's believed model and the case's settings."""

    dynamics: TaskSpaceDynamics
    linearization: Linearization
    impedance: ImpedanceModel
    Fd: np.ndarray
    x0: np.ndarray
    l0: np.ndarray
    period: float
    environment: Any


def _check_class(cls: type, where: str) -> None:
    if not callable(getattr(cls, "step", None)):
        raise PluginError(f"{where}: the class has no method step(m)")


def _tau(value, where: str, t: float, what: str = "step") -> np.ndarray:
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (6,):
        tau = value.copy()  # the common case, once per control sample: no conversion
    else:
        try:
            tau = np.array(value, dtype=float)
        except (TypeError, ValueError) as err:
            raise PluginError(f"{where}: {what} at t = {t:.6g} s returned {type(value).__name__}, "
                              f"not six numbers ({err})") from None
    if tau.shape != (6,):
        raise PluginError(f"{where}: {what} at t = {t:.6g} s returned shape {tau.shape}, not (6,)")
    if not np.isfinite(tau).all():
        raise PluginError(f"{where}: {what} at t = {t:.6g} s returned a non-finite value {tau.tolist()}")
    return tau


_NO_STATE = np.zeros(0)
_NO_STATE.flags.writeable = False
"""The state of a law without memory (shared: it is never written)."""


class PluginLaw:
    """A law of one's own as the simulator and the analysis take every law
    (:class:`~stewart_pin.control.laws.Law`): the user's object wrapped, its state a 1-D
    array assigned before each ``step`` and read back after it (see the module docstring).
    """

    needs_true_acceleration = False

    def __init__(self, loaded: LoadedPlugin, context: LawContext, options: dict | None = None):
        self.cls, self.source = loaded.cls, loaded.source
        self.where = self.source.where
        _check_class(self.cls, self.where)
        self.context, self.options = context, dict(options or {})
        self.obj = self.new_object()
        self.needs_pose = bool(getattr(self.obj, "needs_pose", False))
        self.equation = str(getattr(self.obj, "label", self.cls.__name__))
        self.has_state = hasattr(self.obj, "state")
        self.state0 = self._read_state(self.obj, 0.0)
        self.Kx = context.impedance.Kx

    def new_object(self):
        """A new user object, built from the context and the options."""
        try:
            return self.cls(self.context, **self.options)
        except Exception as err:
            args = ", ".join(["context"] + [f"{k}={v!r}" for k, v in self.options.items()])
            raise PluginError(f"{self.where}: {self.cls.__name__}({args}) raised "
                              f"{type(err).__name__}: {err}") from None

    def _read_state(self, obj, t: float) -> np.ndarray:
        if not self.has_state:
            return _NO_STATE
        s = np.array(obj.state, dtype=float).ravel()
        if not np.all(np.isfinite(s)):
            raise PluginError(f"{self.where}: its state at t = {t:.6g} s is not finite")
        return s

    # --- the sampled map -----------------------------------------------------------------
    def evaluate(self, obj, state: np.ndarray, m) -> tuple[np.ndarray, np.ndarray]:
        """``(tau, next state)`` of the user's ``step`` on ``obj`` from ``state``."""
        if self.has_state:
            obj.state = np.array(state, float)
        if not self.needs_pose and isinstance(m, PoseMeasurement):
            m = LegMeasurement(m.t, m.l, m.ld, m.Fe)
        try:
            out = obj.step(m)
        except PluginError:
            raise
        except Exception as err:
            raise PluginError(f"{self.where}: step at t = {m.t:.6g} s raised "
                              f"{type(err).__name__}: {err}") from None
        return _tau(out, self.where, m.t), self._read_state(obj, m.t)

    def initial_state(self) -> np.ndarray:
        return self.state0.copy()

    def step(self, state, m, ldd_true=None):
        tau, s = self.evaluate(self.obj, state, m)
        return s, tau

    def stiffness(self, state) -> np.ndarray:
        value = getattr(self.obj, "stiffness", None)
        return self.Kx if value is None else np.asarray(value, float)

    @property
    def continuous_state_names(self) -> tuple[str, ...]:
        return tuple(f"s{i}" for i in range(self.state0.size))

    def continuous(self, s, m):
        """The continuous reading of the sampled law: ``tau``, ``(F_s(s, y) - s) / T``."""
        tau, s_next = self.evaluate(self.obj, s, m)
        return tau, (s_next - np.asarray(s, float)) / self.context.period

    def rest_state(self, m, tau) -> np.ndarray:
        """A state that holds the plant (``g(s, y) = tau``) at a fixed point of the law
        (``F_s(s, y) = s``), in the least-squares sense from the initial state."""
        if self.state0.size == 0:
            return np.zeros(0)
        from scipy.optimize import least_squares

        scale = max(float(np.abs(tau).max()), 1.0)

        def residual(s):
            t, sn = self.evaluate(self.obj, s, m)
            return np.concatenate([(t - tau) / scale, sn - s])

        return np.asarray(least_squares(residual, self.state0, xtol=1e-15, ftol=1e-15, gtol=1e-15).x)

    def equilibrium_error(self, m):
        return None

    def sampled_state(self, s, m):
        return np.asarray(s, float)

    # --- linear form ---------------------------------------------------------------------
    def sampled_matrices(self, op: OperatingPoint) -> tuple[tuple, str]:
        """``((A, B, C, D), route)`` of the sampled map at ``op``: the law's own
        ``linear_form`` (route ``"the law's linear form"``) or central differences of
        ``step`` (route ``"central differences of step"``)."""
        s0 = np.asarray(op.state, float)
        n = s0.size
        m = op.m if self.needs_pose else LegMeasurement(op.m.t, op.m.l, op.m.ld, op.m.Fe)
        own = getattr(self.obj, "linear_form", None)
        if callable(own):
            if self.has_state:
                self.obj.state = s0.copy()
            try:
                got = own(m)
            except Exception as err:
                raise PluginError(f"{self.where}: linear_form raised {type(err).__name__}: {err}") from None
            if isinstance(got, tuple):
                A, B, C, D = (np.asarray(g, float) for g in got)
            else:
                D = np.asarray(got, float)
                A, B, C = np.zeros((n, n)), np.zeros((n, 30)), np.zeros((6, n))
            if A.shape != (n, n) or B.shape != (n, 30) or C.shape != (6, n) or D.shape != (6, 30):
                raise PluginError(f"{self.where}: linear_form gave shapes {A.shape}, {B.shape}, {C.shape}, "
                                  f"{D.shape}; expected ({n}, {n}), ({n}, 30), (6, {n}), (6, 30)")
            return (A, B, C, D), "the law's linear form"
        y0 = np.concatenate([op.m.x, op.m.xd, op.m.l, op.m.ld, op.m.Fe])
        obj = self.new_object()

        def F(s, y):
            meas = PoseMeasurement(op.m.t, y[12:18], y[18:24], y[24:30], y[:6], y[6:12])
            tau, sn = self.evaluate(obj, s, meas)
            return np.concatenate([sn, tau])

        cols_s = []
        for i in range(n):
            h = STATE_STEP * max(abs(s0[i]), 1.0)
            e = np.zeros(n)
            e[i] = h
            cols_s.append((F(s0 + e, y0) - F(s0 - e, y0)) / (2 * h))
        cols_y = []
        used = range(30) if self.needs_pose else range(12, 30)
        for j in range(30):
            if j not in used:
                cols_y.append(np.zeros(n + 6))
                continue
            e = np.zeros(30)
            e[j] = FD_STEPS[j]
            cols_y.append((F(s0, y0 + e) - F(s0, y0 - e)) / (2 * FD_STEPS[j]))
        Js = np.column_stack(cols_s) if n else np.zeros((n + 6, 0))
        Jy = np.column_stack(cols_y)
        return (Js[:n], Jy[:n], Js[n:], Jy[n:]), "central differences of step"

    def linear_route(self) -> str:
        """Which route gives the law's linear form (for the reports)."""
        return ("the law's linear form" if callable(getattr(self.obj, "linear_form", None))
                else "central differences of step")

    def linear_form(self, op: OperatingPoint, T: float | None) -> LinearForm:
        """The sampled map's linear form at ``T``; continuous (``T = None``): ``((A - I) /
        period, B / period, C, D)``, the continuous reading of the module docstring."""
        (A, B, C, D), _ = self.sampled_matrices(op)
        n = A.shape[0]
        if n == 0:
            return LinearForm.static(D, T)
        states = self.continuous_state_names
        if T is None:
            P = self.context.period
            return LinearForm((A - np.eye(n)) / P, B / P, C, D, states, None)
        return LinearForm(A, B, C, D, states, T)

    def linearize(self, op: OperatingPoint, T: float | None):
        return self.linear_form(op, T).statespace()

    # --- the compiled kernels (the contract of docs/PLUGIN_CONTRACT) ---------------------
    def compiled_constants(self) -> CompiledConstants:
        """Kind ``"python"``: the compiled kernel calls :meth:`compiled_step`'s callable."""
        return CompiledConstants("python", {"Kx": self.Kx, "period": float(self.context.period)}, None)

    def compiled_state(self, state) -> dict[str, Any]:
        return {}

    def compiled_step(self, state=None) -> Callable:
        """A new callable ``f(t, l, ld, Fe, x, xd) -> 12 values`` (six leg forces, then the
        stiffness diagonal to log), bound to a fresh user object started at ``state``."""
        obj = self.new_object()
        s = [self.initial_state() if state is None else np.array(state, float)]
        pose = self.needs_pose

        Kx, where, stateful, step = self.Kx, self.where, self.has_state, obj.step

        def f(t, l, ld, Fe, x, xd):  # the kernel passes new float64 arrays: no copies here
            m = PoseMeasurement(t, l, ld, Fe, x, xd) if pose else LegMeasurement(t, l, ld, Fe)
            if stateful:
                tau, s[0] = self.evaluate(obj, s[0], m)
            else:  # a law without memory, once per control sample: the checks of _tau, inline
                try:
                    tau = step(m)
                except PluginError:
                    raise
                except Exception as err:
                    raise PluginError(f"{where}: step at t = {t:.6g} s raised {type(err).__name__}: {err}") from None
                if not (type(tau) is np.ndarray and tau.dtype == np.float64 and tau.shape == (6,)
                        and math.isfinite(tau.sum())):  # (a sum that overflows: checked again)
                    tau = _tau(tau, where, t)
            out = np.empty(12)
            out[:6] = tau
            k = getattr(obj, "stiffness", None)
            out[6:] = Kx if k is None else k
            return out

        return f


__all__ = ["LAW_GROUP", "LawContext", "LoadedPlugin", "MEASUREMENT_SIGNALS", "PluginLaw", "PluginSource",
           "install_files", "install_sources", "is_plugin_spec", "law_entry", "load_plugin_class", "plugin_law_entry",
           "plugin_sources", "refuse_plugins"]


def plugin_law_entry(loaded: LoadedPlugin):
    """The :class:`~stewart_pin.control.registry.LawEntry` of a loaded plug-in: its label, its
    class, and a builder making a :class:`PluginLaw` from the believed dynamics and the
    case's settings (the options, the period and the environment always given)."""
    from stewart_pin.control.believed import nominal_linearization
    from stewart_pin.control.registry import LawEntry

    cls = loaded.cls
    _check_class(cls, loaded.source.where)

    def build(dyn: TaskSpaceDynamics, s) -> PluginLaw:
        x0 = dyn.kin.x0
        ctx = LawContext(dyn, nominal_linearization(dyn), s.impedance, np.array(s.Fd, float), x0.copy(),
                         dyn.kin.leg_lengths(x0), float(s.period), s.environment)
        return PluginLaw(loaded, ctx, s.options)

    return LawEntry(loaded.source.spec, str(getattr(cls, "label", cls.__name__)), cls, build,
                    needs_period=True, source=loaded.source,
                    tunable=dict(getattr(cls, "tunable", {}) or {}))
