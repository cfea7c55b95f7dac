"""The registry of control laws: each law registered once, with how it is built.

A case names its law (``Case.law``); :data:`LAW_REGISTRY` maps that name to a
:class:`LawEntry`: the label of tables and figures, the Python class (the oracle), whether
the law needs Eq. 12's gains, and how it is built from the controller's believed dynamics
and the case's settings (:class:`LawSettings`). Everything else reads the registry:
:class:`~stewart_pin.simulation.case.Case` checks a law's name and options against it,
:func:`~stewart_pin.simulation.case.build_controller` builds it, the study files and the
Monte Carlo studies list its names, the figures its labels. The linear laws' builders take
Eq. 3's linearization from :func:`~stewart_pin.control.believed.nominal_linearization`, made
once per believed model (:mod:`~stewart_pin.control.believed`).

The compiled twin of a law (``cpp/laws.cpp``) is reached through the law itself: its
``compiled_constants()`` returns a ``CompiledConstants`` (the name of its
``_kernel.LawKind`` and its constant arrays by the field names of ``_kernel.LawConstants``),
its ``compiled_state(state)`` a state as ``_kernel.LawState`` fields
(:class:`~stewart_pin.control.laws.CompiledConstants`, re-exported here); the kernel
(:mod:`stewart_pin.simulation.kernel`) copies them over without knowing the law.

How to add a law
----------------
A law of one's own needs none of the steps below: one class in one file, named by a study
(:mod:`stewart_pin.control.plugin`), enters :data:`PLUGIN_ENTRIES` when first named and is
read through :func:`law_entry` like the built-in entries. A built-in law:

1. Its class (in :mod:`stewart_pin.control`), implementing
   :class:`~stewart_pin.control.laws.Law`, with ``compiled_constants()`` and
   ``compiled_state(state)``.
2. Its C++ twin: a value of ``LawKind`` (``cpp/laws.hpp``, bound in ``cpp/module.cpp``), any
   new constant as a field of ``LawConstants`` (and its ``def_rw`` binding), a member function
   of ``Law`` for its per-sample arithmetic and its ``case`` in ``Law::operator()``
   (``cpp/laws.cpp``), and the check of its constants in ``validate_law``
   (``cpp/simulation.cpp``).
3. One entry in :data:`LAW_REGISTRY` below: name, label, class, builder, options (its
   builder gets only what its options ask for).
4. Its tests: the law against an independent result (``tests/test_laws.py``), its rows in
   ``tests/test_kernel.py``'s agreement test (compiled against the Python law).
5. Its documentation (``docs/``: the equation and the study keys).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from stewart_pin.control.believed import nominal_linearization
from stewart_pin.control.integral import (
    Eq9IntegralLaw,
    Eq10IntegralLaw,
    IntegralGains,
    integral_gain,
    slowest_decay_rate,
)
from stewart_pin.control.laws import CompiledConstants, Eq9NonlinearLaw, Eq10LinearLaw, ImpedanceModel, Law
from stewart_pin.control.pose_estimation import Eq9ForwardKinematicsLaw
from stewart_pin.control.varying_stiffness import Eq13VaryingStiffnessLaw, VaryingStiffnessGains
from stewart_pin.errors import StewartPinError
from stewart_pin.model.dynamics import Linearization, TaskSpaceDynamics


@dataclass(frozen=True)
class LawSettings:
    """What a law is built with besides the believed dynamics: Eq. 4's impedance, the
    desired wrench ``Fd``, Eq. 12's gains and the control period (s), the last two ``None``
    for a law without them; for the integral baseline its settings (``integral``) and the
    environment's stiffness and damping diagonals at rest in contact (``contact``, its
    tuning rule's ``Ke``, ``Be``), else ``None``."""

    impedance: ImpedanceModel
    Fd: np.ndarray
    gains: VaryingStiffnessGains | None = None
    period: float | None = None
    integral: IntegralGains | None = None
    contact: tuple[np.ndarray, np.ndarray] | None = None
    options: dict | None = None
    environment: Any = None


@dataclass(frozen=True)
class LawEntry:
    """One registered law: its ``name`` (``Case.law``), ``label`` (tables, figures), Python
    class, its ``build``, and its options: whether it ``needs_gains`` (Eq. 12's ``Gp``,
    ``GI``) and ``needs_period`` (the control period, in its discrete-time arithmetic) and
    ``needs_integral`` (:class:`~stewart_pin.control.integral.IntegralGains` and the
    environment's ``contact``); and whether it ``evaluates_dynamics``: its output calls
    the believed dynamics it is built with (Eq. 9's inverse dynamics, at every sample), so
    that a law built on other dynamics of the same model
    (:class:`~stewart_pin.model.compiled.CompiledTaskSpaceDynamics`) evaluates faster;
    whether it is a study's ``default_reference`` (its exact-model case is the reference of
    the RMS differences when the study names none: Eq. 9, the paper's reference). A
    law of one's own (:mod:`~stewart_pin.control.plugin`) has its ``source`` (a
    :class:`~stewart_pin.control.plugin.PluginSource`: file, sha256, text; ``None`` for a
    built-in law) and the options ``tune`` may vary with their ranges (``tunable``); ``color``
    is its colour in the Monte Carlo figures."""

    name: str
    label: str
    law_class: type
    build: Callable[[TaskSpaceDynamics, LawSettings], Law] = field(repr=False)
    needs_gains: bool = False
    needs_period: bool = False
    needs_integral: bool = False
    evaluates_dynamics: bool = False
    default_reference: bool = False
    source: Any = None
    tunable: dict = field(default_factory=dict)
    color: str = "tab:gray"


def _linear_terms(dyn: TaskSpaceDynamics, s: LawSettings) -> tuple[Linearization, ImpedanceModel,
                                                                    np.ndarray, np.ndarray]:
    """``(lin, impedance, Fd, l0)``: the linear laws' arguments, Eq. 3 at the believed
    ``x0`` (computed once per believed model, :func:`~stewart_pin.control.believed.nominal_linearization`)
    and the leg lengths there."""
    x0 = dyn.kin.x0
    return nominal_linearization(dyn), s.impedance, s.Fd, dyn.kin.leg_lengths(x0)


def _eq13(dyn: TaskSpaceDynamics, s: LawSettings) -> Eq13VaryingStiffnessLaw:
    if s.gains is None or s.period is None:
        raise StewartPinError("Eq. 13 needs Gp and GI and the control period")
    return Eq13VaryingStiffnessLaw(*_linear_terms(dyn, s), s.gains, s.period)


def _integral_terms(dyn: TaskSpaceDynamics, s: LawSettings, law: str):
    """``(lin, impedance, Fd, l0, KI)`` of an integral law: the linear terms and the gain of the
    stated rule (:func:`~stewart_pin.control.integral.integral_gain`, ``[integral] rho``)."""
    if s.integral is None or s.contact is None or s.period is None:
        raise StewartPinError(f"{law} needs its settings, the environment and the control period")
    lin, imp, Fd, l0 = _linear_terms(dyn, s)
    return lin, imp, Fd, l0, integral_gain(lin, imp, slowest_decay_rate(imp, *s.contact), s.integral.rho)


def _eq10_integral(dyn: TaskSpaceDynamics, s: LawSettings) -> Eq10IntegralLaw:
    lin, imp, Fd, l0, KI = _integral_terms(dyn, s, "Eq. 10 + integral")
    assert s.integral is not None and s.period is not None
    return Eq10IntegralLaw(lin, imp, Fd, l0, KI, s.period, s.integral.acceleration, s.integral.cutoff_hz)


def _eq9_integral(dyn: TaskSpaceDynamics, s: LawSettings) -> Eq9IntegralLaw:
    lin, imp, Fd, _, KI = _integral_terms(dyn, s, "Eq. 9 + integral")
    assert s.integral is not None and s.period is not None
    return Eq9IntegralLaw(dyn, lin, imp, Fd, KI, s.period, s.integral.acceleration, s.integral.cutoff_hz)


__all__ = ["CompiledConstants", "LAW_REGISTRY", "LawEntry", "LawSettings", "PLUGIN_ENTRIES", "REFERENCE_LAW",
           "law_color", "law_entry", "law_label", "needs_gains"]

LAW_REGISTRY: dict[str, LawEntry] = {entry.name: entry for entry in (
    LawEntry("eq9", "Eq. 9", Eq9NonlinearLaw,
             lambda dyn, s: Eq9NonlinearLaw(dyn, s.impedance, s.Fd, dyn.kin.x0), evaluates_dynamics=True,
             default_reference=True, color="tab:orange"),
    LawEntry("eq10", "Eq. 10", Eq10LinearLaw, lambda dyn, s: Eq10LinearLaw(*_linear_terms(dyn, s)),
             color="tab:green"),
    LawEntry("eq13", "Eq. 13", Eq13VaryingStiffnessLaw, _eq13, needs_gains=True, needs_period=True,
             color="tab:blue"),
    LawEntry("eq9_fk", "Eq. 9 (FK)", Eq9ForwardKinematicsLaw,
             lambda dyn, s: Eq9ForwardKinematicsLaw(dyn, s.impedance, s.Fd, dyn.kin.x0), evaluates_dynamics=True),
    LawEntry("eq10_integral", "Eq. 10 + integral", Eq10IntegralLaw, _eq10_integral, needs_period=True,
             needs_integral=True),
    LawEntry("eq9_integral", "Eq. 9 + integral", Eq9IntegralLaw, _eq9_integral, needs_period=True,
             needs_integral=True, evaluates_dynamics=True),
)}
"""Every law a case may name, in the order of tables and figures."""


PLUGIN_ENTRIES: dict[str, LawEntry] = {}
"""The laws of one's own named so far in this process, by the name they were given
(:mod:`stewart_pin.control.plugin`): entered when first named, like the built-ins after."""


def law_entry(name) -> LawEntry:
    """The law ``name``: a registered one, or a law of one's own already named in this
    process (:data:`PLUGIN_ENTRIES`; :func:`stewart_pin.control.plugin.law_entry` loads one
    the first time); an unknown name is a one-line error listing the registered ones."""
    entry = LAW_REGISTRY.get(name) if isinstance(name, str) else None
    if entry is None and isinstance(name, str):
        entry = PLUGIN_ENTRIES.get(name)
    if entry is None:
        raise StewartPinError(f"unknown law {name!r} (one of {', '.join(LAW_REGISTRY)}); a law of "
                              "one's own is FILE.py:CLASS, package.module:CLASS or an installed plug-in's name")
    return entry


def needs_gains(name) -> bool:
    """Whether law ``name`` is built with Eq. 12's gains (its entry's ``needs_gains``: Eq. 13,
    the varying stiffness); ``False`` for a name that is not registered."""
    entry = LAW_REGISTRY.get(name) if isinstance(name, str) else None
    return entry is not None and entry.needs_gains


REFERENCE_LAW = next(entry.name for entry in LAW_REGISTRY.values() if entry.default_reference)
"""The law of a study's default reference with the exact model (the entry with
``default_reference``: Eq. 9)."""


def class_key(cls: type) -> str:
    """The name of a law class given from Python: ``module:qualified name``."""
    return f"{cls.__module__}:{cls.__qualname__}"


def law_color(name: str) -> str:
    """The colour of law ``name`` in the Monte Carlo figures (its entry's, grey if it is not known)."""
    entry = LAW_REGISTRY.get(name) or PLUGIN_ENTRIES.get(name)
    return "tab:gray" if entry is None else entry.color


def law_label(name: str) -> str:
    """The label of law ``name`` in tables and figures (the name itself if it is not known)."""
    entry = LAW_REGISTRY.get(name) or PLUGIN_ENTRIES.get(name)
    return name if entry is None else entry.label
