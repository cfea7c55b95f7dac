"""Building a law from kept values (stewart_pin.control.believed) is building it from scratch.

A case's law is built from its believed model and Eq. 3's linearization there, both made
once per parameter set and kept, and from the Tustin filter of Eq. 11, kept per
``(wc, T)``. The oracle is the law built from scratch: a new believed model
(``apply_parameters``), its own linearization (``TaskSpaceDynamics.linearize``) and
``scipy.signal.bilinear``, as every law was built before the kept values. For every
registered law and every reading of Eq. 13 (and its bounds, its true acceleration), on the
paper's plant and on the shipped motion platform, the law built after other cases of the
same parameter set have filled the kept values is the oracle's bit for bit: its compiled
constants, its believed model and its leg forces for a measurement.
"""

import dataclasses
from unittest import mock

import numpy as np
import pytest
import scipy.signal

from stewart_pin.control import registry, varying_stiffness
from stewart_pin.control.believed import believed_model, nominal_linearization
from stewart_pin.control.registry import LAW_REGISTRY
from stewart_pin.control.sensing import PoseMeasurement
from stewart_pin.control.varying_stiffness import ERROR_SPACES, derivative_filter
from stewart_pin.model.dynamics import TaskSpaceDynamics
from stewart_pin.model.groups import apply_estimates
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.loading import apply_parameters
from stewart_pin.model.source import load_plant
from stewart_pin.simulation.case import believed_dynamics, build_controller
from stewart_pin.studies.reader import load_study, study_path

BOUNDED = {"kx_min": 0.5, "kx_max": 1.5, "max_gain_ratio": 3.0}
"""Eq. 13's bounds (``max_gain_ratio`` read by ``"normalized"`` and ``"smooth"`` only)."""


def variants(template):
    """Every registered law on the template's parameter set; Eq. 13 in every reading,
    unbounded and bounded, and with the simulator's accelerations."""
    for name in LAW_REGISTRY:
        yield dataclasses.replace(template, name=name, law=name, gains=template.gains)
    for space in ERROR_SPACES:
        for extra in ({}, BOUNDED, {"acceleration": "true"}):
            gains = dataclasses.replace(template.gains, error_space=space, **extra)
            yield dataclasses.replace(template, name=f"eq13-{space}", law="eq13", gains=gains)


def scipy_filter(wc, T):
    """Eq. 11's Tustin filter as it was computed for every law, nothing kept."""
    b, a = scipy.signal.bilinear([wc, 0.0], [1.0, wc], fs=1.0 / T)
    return b / a[0], a / a[0]


def from_scratch(case, sm):
    """The oracle: the law built by its registry entry from a new believed model, its own
    Eq. 3 linearization and Tustin filter, nothing kept."""
    with mock.patch.object(registry, "nominal_linearization", lambda dyn: dyn.linearize()), \
            mock.patch.object(varying_stiffness, "derivative_filter", scipy_filter):
        return build_controller(case, sm, TaskSpaceDynamics(apply_estimates(sm, case.params)))


def value_bytes(value) -> bytes:
    arr = np.asarray(value)
    return arr.dtype.str.encode() + str(arr.shape).encode() + arr.tobytes()


def assert_same_law(law, oracle, m):
    got, want = law.compiled_constants(), oracle.compiled_constants()
    assert got.kind == want.kind and got.values.keys() == want.values.keys()
    for key, value in want.values.items():
        assert value_bytes(got.values[key]) == value_bytes(value), key
    assert (got.believed is None) == (want.believed is None)
    if want.believed is not None:  # Eq. 9: the model whose dynamics it evaluates
        assert got.believed.model.saveToString() == want.believed.model.saveToString()
    ldd = np.linspace(-0.1, 0.1, 6)  # read only by the "true" acceleration
    for _ in range(2):  # two samples: Eq. 13's filter and integral have memory
        s_got, tau_got = law.step(law.initial_state(), m, ldd)
        s_want, tau_want = oracle.step(oracle.initial_state(), m, ldd)
        assert tau_got.tobytes() == tau_want.tobytes()


def measurement(sm) -> PoseMeasurement:
    """A measurement off the model's home: pose, twist, leg lengths and rates, a wrench."""
    kin = Kinematics(sm)
    x = kin.x0 + np.array([1e-3, -2e-3, -3e-3, 1e-3, 2e-3, -1e-3])
    xd = np.array([0.01, -0.02, 0.03, 0.01, 0.0, -0.02])
    return PoseMeasurement(0.0, kin.leg_lengths(x), kin.jacobian(x) @ xd, np.array([5.0, -3.0, 400.0, 1.0, -2.0, 0.5]),
                           x, xd)


@pytest.fixture(scope="module")
def plants(sm):
    """(template Eq. 13 case, model) of the paper's study, of the motion platform's and of the
    precision hexapod's (a URDF plant: group estimates)."""
    paper = load_study(study_path("paper"))
    platform = load_study(study_path("hexapods/motion_platform"))
    cad = load_study(study_path("hexapods/precision_hexapod"))
    return {"paper": (paper.case("eq13"), sm), "motion_platform": (platform.case("eq13"), load_plant(platform)),
            "precision_hexapod": (cad.case("eq13_light"), load_plant(cad))}


@pytest.mark.parametrize("plant", ["paper", "motion_platform", "precision_hexapod"])
def test_every_law_from_kept_values_is_the_law_from_scratch(plants, plant):
    template, sm = plants[plant]
    assert template.params is not None
    cases = list(variants(template))
    for case in cases:  # fill the kept values with every case of the parameter set
        build_controller(case, sm)
    m = measurement(sm)
    for case in cases:
        assert_same_law(build_controller(case, sm), from_scratch(case, sm), m)


def test_the_kept_values_are_shared_read_only_and_exact(sm):
    case = load_study(study_path("paper")).case("eq13")
    one, two = believed_dynamics(case, sm), believed_dynamics(case, sm)
    assert one is not two and one.data is not two.data  # each case its own Data, kinematics
    assert one.sm is two.sm is believed_model(sm, dataclasses.replace(case.params))  # equal params
    lin = nominal_linearization(one)
    assert nominal_linearization(two) is lin
    with pytest.raises(ValueError, match="read-only"):
        lin.Gbar[0, 0] = 0.0
    fresh = TaskSpaceDynamics(apply_parameters(sm, case.params)).linearize()
    for field in dataclasses.fields(lin):
        assert getattr(lin, field.name).tobytes() == getattr(fresh, field.name).tobytes(), field.name
    # another parameter set, one ulp of the platform's mass apart: its own model and Eq. 3
    other = case.params.replace(platform_mass=float(np.nextafter(case.params.platform_mass, np.inf)))
    assert believed_model(sm, other) is not one.sm
    assert believed_model(sm, None) is sm  # the exact model is the actual one
    assert not np.array_equal(nominal_linearization(TaskSpaceDynamics(believed_model(sm, other))).Mbar,
                              lin.Mbar)


@pytest.mark.parametrize("cutoff_hz, T", [(100.0, 1e-3), (35.0, 4e-3), (100.0, 1e-3)])
def test_the_kept_derivative_filter_is_scipys(cutoff_hz, T):
    wc = 2.0 * np.pi * cutoff_hz
    b, a = scipy_filter(wc, T)
    got_b, got_a = derivative_filter(wc, T)
    assert got_b.tobytes() == b.tobytes() and got_a.tobytes() == a.tobytes()
    assert not got_b.flags.writeable


def test_the_derivative_filter_is_scipys_bilinear_to_the_bit_over_cutoffs_and_periods():
    """``derivative_filter`` computes Tustin's rule without ``scipy.signal``: its coefficients
    must be ``scipy.signal.bilinear``'s, every bit, over five decades of cut-off and four of
    period (random pairs), and the filter must be Tustin's (its DC gain 0, its gain at
    Nyquist ``wc``, as ``H(s)``'s at ``s -> inf``)."""
    rng = np.random.default_rng(11)
    for wc, T in zip(10.0 ** rng.uniform(-1.0, 4.0, 300), 10.0 ** rng.uniform(-5.0, -1.0, 300)):
        b, a = scipy_filter(float(wc), float(T))
        got_b, got_a = derivative_filter(float(wc), float(T))
        assert got_b.tobytes() == b.tobytes() and got_a.tobytes() == a.tobytes(), (wc, T)
        assert abs(got_b.sum()) <= 1e-12 * abs(got_b[0])  # H(z = 1) = 0
        assert (got_b[0] - got_b[1]) / (got_a[0] - got_a[1]) == pytest.approx(wc, rel=1e-9)  # z = -1
