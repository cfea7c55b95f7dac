r"""Your own environment: the protocol an environment of one's own implements, and its adapter.

This docstring is the reference of the protocol (``docs/own-environment.md`` walks through it).

The protocol
------------
An environment is a class, built once per run from the keys of ``[environment]`` (all but
``kind`` and ``believed``, as keyword options), the same protocol as the built-in ones
(:mod:`stewart_pin.simulation.environment`)::

    class MyPlane:
        def __init__(self, Ke=1e5, Be=50.0, height=0.5):  # [environment]'s other keys
            self.xe = np.array([0, 0, height, 0, 0, 0])    # its rest pose (m, rad)
        def wrench(self, x, xd):          # at every Runge-Kutta stage
            return Fe                       # six values: its wrench on the tip, world axes

``x`` is the tip pose (position, rotation vector), ``xd`` the tip twist, both world axes;
``wrench`` returns the force (N) and moment (N m) the environment exerts on the tip, in
world axes. ``xe`` (six values) is its rest pose: where the design rules (the integral
laws' gain rule, ``tune``) linearize it.

Optional members
----------------
``initial_state()`` and ``advance(state, x, xd)``
    An environment with state (a friction anchor, a wear depth) returns its initial state
    (a 1-D float array) from ``initial_state()``; ``wrench`` is then called
    ``wrench(x, xd, state)``, and ``advance(state, x, xd)`` returns the state after each
    integrator step ending at ``(x, xd)`` (once per step: the state is held over the four
    Runge-Kutta stages), as :class:`~stewart_pin.simulation.environment.Plane` does. Where
    no run carries a state (the stability analysis' equilibrium), ``wrench`` gets
    ``initial_state()``.
``linearize(x, xd)``
    ``(K, B)``, two 6 x 6 matrices with ``dFe = -K dx - B dxd`` about ``(x, xd)``, for the
    stability analysis and the design rules. Without it: central differences of ``wrench``
    (steps :data:`FD_STEP`, with the state ``initial_state()``).
``normal``, ``in_contact(x, xd)``
    An environment with a notion of contact: ``normal`` (three values, the direction of its
    force on the tip, world axes) gives the contact figures and table (``contact.csv``,
    ``fig_contact.png``, the Monte Carlo contact columns) as a plane does;
    ``in_contact`` whether it touches the tip at ``(x, xd)`` (the stability analysis gives
    no verdict where it does not, at the equilibrium).
``believed``
    What the controller believes: ``[environment.believed]``'s keys (``Ke``, ``Be``) are
    constructor options; the environment the design rules read is the class built with
    them in place of the true ones (:func:`~stewart_pin.simulation.environment.believed_environment`),
    the plant feels the one built with ``[environment]``'s.

How it is named
---------------
``[environment] kind`` is a built-in kind (``spring_damper``, ``unilateral``, ``plane``), or,
through the same door as a law of one's own (:func:`~stewart_pin.control.plugin.load_plugin_class`,
the same errors and the same ``--no-plugins``): ``"FILE.py:CLASS"`` (``FILE`` relative to
the study file's folder), ``"package.module:CLASS"``, or the name of an entry point of the
group :data:`ENVIRONMENT_GROUP` of an installed package.

Kernels
-------
An environment of one's own runs on every kernel, through the same door as the built-in
ones. On the compiled kernels (``"pinocchio"``, ``"taskspace"``: ``EnvironmentKind.python``
of ``cpp/python_environment.hpp``) the C++ integrator calls back into Python for it, the GIL
taken for each call only: :meth:`PluginEnvironment.wrench` at every Runge-Kutta stage (four
calls per integrator step, and one per control sample for the measured wrench) and
:meth:`PluginEnvironment.advance` once per step (an environment with state; the state is
held in C++ between the calls, each run its own copy). Each call costs a few microseconds
of interpreter on top of what the user's code costs (``benchmarks/bench_environment.py``).
The answers are checked, and the errors worded, by the same code as on kernel
``"python"``: a study gives the same results and the same one-line errors on every kernel.

Monte Carlo workers
-------------------
The adapter pickles as its provenance (:class:`~stewart_pin.control.plugin.PluginSource`,
with the file's text) and its options: a worker (a spawned process, a Dask worker on
another machine) rebuilds the class from that text, without the user's file, and a trial
that re-reads the study (``[montecarlo.vary]`` over its keys) reads the shipped text too
(:func:`~stewart_pin.control.plugin.install_files`); the manifest records its file and
sha256 (:func:`environment_record`).

Errors
------
A bad environment (a missing file or class, a constructor that raises, a ``wrench`` that
raises, returns another shape than six values or a non-finite value, a bad ``xe``,
``initial_state`` or ``advance``) is a one-line :class:`~stewart_pin.errors.PluginError`
naming the file, the class and, in a run, the time.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from stewart_pin.control.plugin import LoadedPlugin, PluginSource, exec_source, load_plugin_class
from stewart_pin.errors import PluginError

ENVIRONMENT_GROUP = "stewart_pin.environments"
"""The entry-point group of installed environments."""
FD_STEP = np.array([1e-7] * 6 + [1e-6] * 6)
"""Central-difference steps of the pose (m, rad) and twist (m/s, rad/s) for ``linearize``."""


class EnvironmentPluginError(PluginError):
    """An environment of one's own failed in a run (the loop adds the time: :meth:`at`)."""

    def __init__(self, where: str, what: str):
        super().__init__(f"{where}: {what}")
        self.where, self.what = where, what

    def at(self, t: float) -> PluginError:
        """The one-line error naming the time ``t`` (s) of the integrator step."""
        return PluginError(f"{self.where}: {self.what} at t = {t:.6g} s")


def _values(value, shape: tuple, where: str, what: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise EnvironmentPluginError(where, f"{what} returned {type(value).__name__}, not numbers ({err})") from None
    if arr.shape != shape:
        raise EnvironmentPluginError(where, f"{what} returned shape {arr.shape}, not {shape}")
    if not all(map(math.isfinite, arr.ravel().tolist())):  # (a few times faster than np.isfinite on 6 values)
        raise EnvironmentPluginError(where, f"{what} returned a non-finite value {arr.tolist()}")
    return arr


@dataclass(frozen=True, eq=False)
class PluginEnvironment:
    """An environment of one's own as the simulation and the analysis take every environment
    (:class:`~stewart_pin.simulation.environment.Environment`): the user's object, built
    from ``options``, its answers checked (see the module docstring)."""

    source: PluginSource
    cls: type = field(repr=False)
    options: dict = field(default_factory=dict)
    believed: dict | None = None
    """What the controller believes (constructor options replacing the true ones)."""
    obj: Any = field(init=False, repr=False)

    def __post_init__(self):
        where = self.source.where
        try:
            obj = self.cls(**self.options)
        except Exception as err:
            args = ", ".join(f"{k}={v!r}" for k, v in self.options.items())
            raise PluginError(f"{where}: {self.cls.__name__}({args}) raised {type(err).__name__}: {err}") from None
        if not callable(getattr(obj, "wrench", None)):
            raise PluginError(f"{where}: the class has no method wrench(x, xd)")
        object.__setattr__(self, "obj", obj)
        self.xe  # checked once, here  # noqa: B018

    def __reduce__(self):
        return (_rebuild, (self.source, dict(self.options), self.believed))

    @property
    def where(self) -> str:
        """``FILE:CLASS`` for messages."""
        return self.source.where

    @property
    def normal(self) -> np.ndarray | None:
        """Its ``normal`` (three values, made unit: the direction of its force on the tip),
        ``None`` without one: an environment with a notion of contact gets the contact
        figures (:func:`~stewart_pin.analysis.metrics.contact_metrics`) as a plane does."""
        value = getattr(self.obj, "normal", None)
        if value is None:
            return None
        try:
            n = _values(value, (3,), self.where, "normal")
        except EnvironmentPluginError as err:
            raise PluginError(str(err)) from None
        size = float(np.linalg.norm(n))
        if not size > 1e-12:
            raise PluginError(f"{self.where}: normal must not be zero")
        return n / size

    @property
    def has_contact(self) -> bool:
        """Whether it has a ``normal`` (its runs get the contact table and figure)."""
        return self.normal is not None

    def __getattr__(self, name: str):
        """``in_contact(x, xd)`` where the user's object has it (the stability analysis
        then says "no contact at the equilibrium" where it does not touch)."""
        obj = self.__dict__.get("obj")
        if name == "in_contact" and obj is not None and callable(getattr(obj, "in_contact", None)):
            def in_contact(x, xd) -> bool:
                try:
                    return bool(obj.in_contact(x, xd))
                except Exception as err:
                    raise PluginError(f"{self.where}: in_contact raised {type(err).__name__}: {err}") from None
            return in_contact
        raise AttributeError(name)

    @property
    def has_state(self) -> bool:
        """Whether it has ``initial_state()`` (then ``wrench`` takes the state)."""
        return callable(getattr(self.obj, "initial_state", None))

    @property
    def xe(self) -> np.ndarray:
        """Its rest pose (six values)."""
        if not hasattr(self.obj, "xe"):
            raise PluginError(f"{self.where}: the object has no attribute xe (its rest pose, six values)")
        try:
            return _values(self.obj.xe, (6,), self.where, "xe")
        except EnvironmentPluginError as err:
            raise PluginError(str(err)) from None

    def initial_state(self) -> np.ndarray:
        """Its ``initial_state()`` as a 1-D array (empty without one)."""
        if not self.has_state:
            return np.zeros(0)
        try:
            s = np.array(self.obj.initial_state(), dtype=float).ravel()
        except Exception as err:
            raise PluginError(f"{self.where}: initial_state raised {type(err).__name__}: {err}") from None
        if not np.all(np.isfinite(s)):
            raise PluginError(f"{self.where}: initial_state returned a non-finite value")
        return s

    def wrench(self, x: np.ndarray, xd: np.ndarray, state: np.ndarray | None = None) -> np.ndarray:
        """The user's ``wrench`` (with ``state`` if it has one; ``None``: its
        ``initial_state()``, as the stability analysis asks), checked: six finite values."""
        if self.has_state and state is None:
            state = self.initial_state()
        try:
            out = self.obj.wrench(x, xd, state) if self.has_state else self.obj.wrench(x, xd)
        except PluginError:
            raise
        except Exception as err:
            raise EnvironmentPluginError(self.where, f"wrench raised {type(err).__name__}: {err}") from None
        return _values(out, (6,), self.where, "wrench")

    def advance(self, state: np.ndarray, x: np.ndarray, xd: np.ndarray) -> np.ndarray:
        """The user's ``advance`` (the state after an integrator step), checked."""
        step = getattr(self.obj, "advance", None)
        if not callable(step):
            return np.array(state, float)
        try:
            out = step(np.array(state, float), x, xd)
        except Exception as err:
            raise EnvironmentPluginError(self.where, f"advance raised {type(err).__name__}: {err}") from None
        return _values(np.ravel(out), (np.size(state),), self.where, "advance")

    def linearize(self, x: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(K, B)`` with ``dFe = -K dx - B dxd``: the user's ``linearize``, else central
        differences of :meth:`wrench` (steps :data:`FD_STEP`, the state ``initial_state()``)."""
        own = getattr(self.obj, "linearize", None)
        if callable(own):
            try:
                K, B = own(x, xd)
            except Exception as err:
                raise PluginError(f"{self.where}: linearize raised {type(err).__name__}: {err}") from None
            return (_values(K, (6, 6), self.where, "linearize (K)"),
                    _values(B, (6, 6), self.where, "linearize (B)"))
        state = self.initial_state() if self.has_state else None
        x, xd = np.asarray(x, float), np.asarray(xd, float)
        cols = []
        for j in range(12):
            e = np.zeros(12)
            e[j] = FD_STEP[j]
            plus = self.wrench(x + e[:6], xd + e[6:], state)
            minus = self.wrench(x - e[:6], xd - e[6:], state)
            cols.append(-(plus - minus) / (2 * FD_STEP[j]))
        J = np.column_stack(cols)
        return J[:, :6], J[:, 6:]

    def with_values(self, **values) -> "PluginEnvironment":
        """The same class built with ``values`` in place of its options (the believed one)."""
        return dataclasses.replace(self, options={**self.options, **values}, believed=None)

    def compiled_constants(self) -> tuple[str, dict]:
        """``("python", {"python": (wrench, advance)})``: the kind and the fields of the
        compiled kernel's environment (``_kernel.Environment``), its two callables those of
        :meth:`compiled_callables`."""
        return "python", {"python": self.compiled_callables()}

    def compiled_callables(self) -> tuple[Callable, Callable | None]:
        """``(wrench, advance)`` as the compiled kernel calls them: ``wrench(t, x, xd, state)``
        (:meth:`wrench`, the state ignored without one) at every Runge-Kutta stage and
        ``advance(t, state, x, xd)`` (:meth:`advance`; ``None`` for an environment without
        state) once per integrator step; ``t`` the time of the step (of the sample), which a
        failure names, as on kernel ``"python"``."""
        stateful = self.has_state

        def wrench(t: float, x: np.ndarray, xd: np.ndarray, state: np.ndarray) -> np.ndarray:
            try:
                return self.wrench(x, xd, state if stateful else None)
            except EnvironmentPluginError as err:
                raise err.at(t) from None

        def advance(t: float, state: np.ndarray, x: np.ndarray, xd: np.ndarray) -> np.ndarray:
            try:
                return self.advance(state, x, xd)
            except EnvironmentPluginError as err:
                raise err.at(t) from None

        return wrench, advance if stateful else None


def _rebuild(source: PluginSource, options: dict, believed: dict | None) -> PluginEnvironment:
    """A pickled :class:`PluginEnvironment` rebuilt (in a worker: from the shipped text)."""
    if source.text and source.path:
        cls = getattr(exec_source(source.text, source.sha256, source.path), source.class_name)
    else:  # an importable module or an entry point: the worker's own installation
        cls = load_plugin_class(source.spec, None, ENVIRONMENT_GROUP).cls
    return PluginEnvironment(source, cls, options, believed)


def load_environment(spec: str, options: dict | None = None, base: Path | str | None = None) -> PluginEnvironment:
    """The environment of one's own named ``spec`` (see the module docstring), built with
    ``options``; ``base``: the folder ``FILE`` is relative to (default the working
    directory). Every failure is a one-line :class:`~stewart_pin.errors.PluginError`."""
    loaded: LoadedPlugin = load_plugin_class(spec, base, ENVIRONMENT_GROUP)
    return PluginEnvironment(loaded.source, loaded.cls, dict(options or {}))


def environment_record(env) -> dict | None:
    """The provenance of an environment of one's own (``file``, ``class``, ``sha256``) for the
    resolved record and the Monte Carlo manifest; ``None`` for a built-in one."""
    if not isinstance(env, PluginEnvironment):
        return None
    src = env.source
    return {"file": src.path, "class": src.class_name, "sha256": src.sha256}


__all__ = ["ENVIRONMENT_GROUP", "EnvironmentPluginError", "FD_STEP", "PluginEnvironment",
           "environment_record", "load_environment"]
