"""The registry of laws (stewart_pin.control.registry): each entry's declared properties
against what its law does.

* ``needs_gains``, ``needs_period``, ``needs_integral``: the entry builds with only the
  settings it declares, and building it without any one of them is refused; a case of a law
  that does not need the gains is made without them.
* ``evaluates_dynamics``: the law's per-sample output calls the believed dynamics it was
  built with (counted on a real ``TaskSpaceDynamics``), and a law that does not declare it
  makes no such call.
* ``label``: the figures of a run of the law carry it.
* Eq. 13 (built by composition over Eq. 10) with zero gains is Eq. 10 itself: its stiffness
  stays ``Kx``, so Eq. 14's gain is Eq. 10's ``Kp`` and the leg forces are Eq. 10's, bit for
  bit, whatever the measurement.
"""

from __future__ import annotations

import dataclasses

import matplotlib
import numpy as np
import pytest

from stewart_pin.control.integral import IntegralGains
from stewart_pin.control.laws import Eq10LinearLaw
from stewart_pin.control.registry import LAW_REGISTRY, LawSettings, law_entry
from stewart_pin.control.sensing import LegMeasurement, Sensors
from stewart_pin.control.varying_stiffness import Eq13VaryingStiffnessLaw, VaryingStiffnessGains
from stewart_pin.errors import StewartPinError
from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.simulation.case import Case, build_controller
from stewart_pin.studies.reader import load_study, study_path

matplotlib.use("Agg")

NAMES = list(LAW_REGISTRY)
NEEDS = {"needs_gains": ("gains",), "needs_period": ("period",), "needs_integral": ("integral", "contact")}
"""Each declared need and the :class:`LawSettings` fields it stands for."""


@pytest.fixture(scope="module")
def template():
    """The paper's Eq. 13 case: it has gains, a control period and an environment."""
    return load_study(study_path("paper")).case("eq13")


def _every_setting(case) -> LawSettings:
    K, B = case.environment.linearize(case.environment.xe, np.zeros(6))
    return LawSettings(case.impedance, case.Fd, case.gains, case.period, IntegralGains(),
                       (np.diag(K), np.diag(B)))


def _declared_only(entry, every: LawSettings) -> LawSettings:
    return dataclasses.replace(every, **{f: None for flag, fields in NEEDS.items()
                                         if not getattr(entry, flag) for f in fields})


@pytest.mark.parametrize("name", NAMES)
def test_an_entry_builds_with_what_it_declares_and_not_without_it(sm, template, name):
    entry = law_entry(name)
    dyn = TaskSpaceDynamics(sm)
    only = _declared_only(entry, _every_setting(template))
    assert isinstance(entry.build(dyn, only), entry.law_class)
    for flag, fields in NEEDS.items():
        for f in fields if getattr(entry, flag) else ():
            with pytest.raises(StewartPinError):
                entry.build(dyn, dataclasses.replace(only, **{f: None}))
    if entry.needs_gains:
        with pytest.raises(StewartPinError, match="needs Gp and GI"):
            Case.make(name, Fd=template.Fd, name="c")
    else:
        assert Case.make(name, Fd=template.Fd, name="c").gains is None


def test_each_entrys_compiled_twin_is_its_own_kind(sm, template):
    kinds = {build_controller(dataclasses.replace(template, law=name, integral=IntegralGains()), sm)
             .compiled_constants().kind for name in NAMES}
    assert len(kinds) == len(NAMES)


class _Counted(TaskSpaceDynamics):
    """A real ``TaskSpaceDynamics`` that counts the calls of its own public methods (not its
    kinematics')."""

    def __init__(self, sm):
        super().__init__(sm)
        self.calls = 0
        for attr in [a for a in dir(TaskSpaceDynamics) if not a.startswith("_")]:
            method = getattr(self, attr)
            if callable(method):
                setattr(self, attr, self._counting(method))

    def _counting(self, method):
        def counted(*args, **kwargs):
            self.calls += 1
            return method(*args, **kwargs)
        return counted


@pytest.mark.parametrize("name", NAMES)
def test_evaluates_dynamics_is_whether_a_sample_calls_the_dynamics(sm, template, name):
    entry = law_entry(name)
    dyn = _Counted(sm)
    law = entry.build(dyn, _declared_only(entry, _every_setting(template)))
    x = dyn.kin.x0 + np.array([1e-4, -2e-4, -3e-3, 1e-3, 0.0, -1e-3])
    xd = np.array([1e-3, 0.0, -1e-2, 0.0, 2e-3, 0.0])
    sensors = Sensors(with_pose=True)
    state = law.initial_state()
    dyn.calls = 0
    for k in range(3):
        m = sensors.measure(k * template.period, dyn.kin.leg_lengths(x), dyn.kin.jacobian(x) @ xd,
                            np.array([0.0, 0.0, -400.0, 0.0, 0.0, 0.0]), x, xd)
        state, tau = law.step(state, m)
        assert np.shape(tau) == (6,) and np.isfinite(tau).all()
    assert (dyn.calls >= 3) == entry.evaluates_dynamics and (dyn.calls == 0) == (not entry.evaluates_dynamics)


@pytest.mark.parametrize("name", NAMES)
def test_the_figures_of_a_run_carry_the_entrys_label(sm, template, name):
    from stewart_pin.outputs.plots import fig3_motion, fig5_leg_force
    from stewart_pin.simulation.dispatch import run_case

    case = dataclasses.replace(template, name=f"c_{name}", law=name, duration=0.01,
                               integral=IntegralGains() if law_entry(name).needs_integral else None)
    result = run_case(case, sm)
    label = law_entry(name).label
    assert label in fig5_leg_force(result).axes[0].get_title()
    legend = fig3_motion([result]).axes[0].get_legend()
    assert any(f"({label}," in t.get_text() for t in legend.get_texts())


def test_unknown_law_is_a_one_line_error_naming_the_registered_ones():
    with pytest.raises(StewartPinError) as err:
        law_entry("eq99")
    text = str(err.value)
    assert "\n" not in text and text.startswith("unknown law 'eq99'")
    assert all(name in text for name in LAW_REGISTRY)


def test_eq13_with_zero_gains_is_eq10(sm, template):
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
