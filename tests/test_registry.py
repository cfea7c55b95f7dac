"""The registry of laws (stewart_pin.control.registry): one entry per law, how it is built.

Each entry builds an instance of its class for a case, the laws' compiled twins are
distinct kinds, and Eq. 13 (built by composition over Eq. 10) with zero gains is Eq. 10
itself: its stiffness stays ``Kx``, so Eq. 14's gain is Eq. 10's ``Kp`` and the leg forces
are Eq. 10's, bit for bit, whatever the measurement.
"""

import dataclasses

import numpy as np
import pytest

from stewart_pin.control.laws import Eq10LinearLaw
from stewart_pin.control.registry import LAW_REGISTRY, law_entry
from stewart_pin.control.sensing import LegMeasurement
from stewart_pin.control.varying_stiffness import Eq13VaryingStiffnessLaw, VaryingStiffnessGains
from stewart_pin.errors import StewartPinError
from stewart_pin.simulation.case import LAW_LABELS, LAWS, Case, build_controller
from stewart_pin.studies.reader import load_study, study_path


def test_every_entry_builds_its_class(sm):
    template = load_study(study_path("paper")).case("eq13")
    kinds = set()
    for name, entry in LAW_REGISTRY.items():
        law = build_controller(dataclasses.replace(template, name=name, law=name), sm)
        assert type(law) is entry.law_class and LAW_LABELS[name] == entry.label
        kinds.add(law.compiled_constants().kind)
    assert len(kinds) == len(LAW_REGISTRY) and LAWS == tuple(LAW_REGISTRY)


def test_unknown_law_and_missing_gains_are_one_line_errors():
    with pytest.raises(StewartPinError,
                       match=r"unknown law 'eq99' \(one of eq9, eq10, eq13, eq9_fk, eq10_integral, eq9_integral\)"):
        law_entry("eq99")
    with pytest.raises(StewartPinError, match="case c: Eq. 13 needs Gp and GI"):
        Case.make("eq13", Fd=[0, 0, -500, 0, 0, 0], name="c")


def test_eq13_with_zero_gains_is_eq10(sm):
    template = load_study(study_path("paper")).case("eq13")
    zero = dataclasses.replace(template, gains=VaryingStiffnessGains(0.0, 0.0))
    eq13 = build_controller(zero, sm)
    eq10 = build_controller(dataclasses.replace(zero, law="eq10", gains=None), sm)
    assert isinstance(eq13, Eq13VaryingStiffnessLaw) and isinstance(eq10, Eq10LinearLaw)
    assert not isinstance(eq13, Eq10LinearLaw)  # composition, not inheritance
    rng = np.random.default_rng(3)
    s13, l0 = eq13.initial_state(), eq10.l0
    for _ in range(5):
        m = LegMeasurement(0.0, l0 + rng.normal(0, 1e-3, 6), rng.normal(0, 1e-2, 6), rng.normal(0, 50, 6))
        s13, tau13 = eq13.step(s13, m)
        _, tau10 = eq10.step(eq10.initial_state(), m)
        assert np.array_equal(tau13, tau10)
        assert np.array_equal(eq13.stiffness(s13), template.impedance.Kx)
