"""Building a law from kept values (stewart_pin.control.believed) is building it from scratch.

A case's law is built from its believed model and Eq. 3's linearization there, both made
once per parameter set and kept, and from the Tustin filter of Eq. 11, kept per
``(wc, T)``. The oracle is the law built from scratch: a new believed model
(``apply_parameters``), its own linearization (the compiled one,
``compiled_nominal_linearization``, nothing kept) and ``scipy.signal.bilinear``. For every
registered law and every reading of Eq. 13 (and its bounds, its true acceleration), on the
paper's plant and on the shipped motion platform, the law built after other cases of the
same parameter set have filled the kept values is the oracle's bit for bit: its compiled
constants, its believed model and its leg forces for a measurement.

The compiled linearization is itself held against its Python oracle
(``TaskSpaceDynamics.linearize(velocity=False)``): the same central differences, equal to
the rounding they carry.
"""

import dataclasses
from unittest import mock

import numpy as np
import pytest
import scipy.signal

from stewart_pin.control import believed, registry, varying_stiffness
from stewart_pin.control.believed import believed_model, nominal_linearization
from stewart_pin.control.registry import LAW_REGISTRY
from stewart_pin.control.sensing import PoseMeasurement
from stewart_pin.control.varying_stiffness import ERROR_SPACES, derivative_filter
from stewart_pin.model.compiled import CompiledUnavailable, compiled_nominal_linearization
from stewart_pin.model.dynamics import FD_STEP, TaskSpaceDynamics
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
    with mock.patch.object(registry, "nominal_linearization", compiled_nominal_linearization), \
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
    fresh = compiled_nominal_linearization(TaskSpaceDynamics(apply_parameters(sm, case.params)))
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


EPS = np.finfo(float).eps


@pytest.mark.parametrize("plant", ["paper", "motion_platform", "precision_hexapod"])
def test_the_compiled_nominal_linearization_is_the_python_one(plants, plant):
    """Eq. 3 at the nominal pose as the laws get it (C++) against
    ``TaskSpaceDynamics.nominal_linearization`` (Python, ``velocity=False``), on the actual
    model and on the study's estimates: ``Mbar``, ``J``, ``Dbar`` and the holding forces
    to rounding, ``Cbar = 0`` on both, ``Gbar`` within the rounding two evaluations of
    ``f = C(x, 0) - D(x) tau0`` carry over the step, ``100 eps max|terms| / h``, a bound
    a thousand times below the largest entry."""
    template, sm = plants[plant]
    for model in (sm, believed_model(sm, template.params)):
        dyn = TaskSpaceDynamics(model)
        got, want = compiled_nominal_linearization(dyn), dyn.nominal_linearization()
        assert got.x0.tobytes() == want.x0.tobytes()
        for name in ("Mbar", "J", "Dbar", "tau0"):
            a, b = getattr(got, name), getattr(want, name)
            assert np.abs(a - b).max() <= 100 * EPS * np.abs(b).max(), name
        assert not got.Cbar.any() and not want.Cbar.any()
        x0, zero = dyn.kin.x0, np.zeros(6)
        terms = max(np.abs(dyn.bias(x0, zero)).max(), np.abs(dyn.D(x0) @ want.tau0).max())
        bound = 100 * EPS * terms / FD_STEP
        assert np.abs(got.Gbar - want.Gbar).max() <= bound
        assert np.abs(want.Gbar).max() > 1e3 * bound


def test_without_the_extension_the_laws_are_built_on_the_python_linearization(plants):
    """Where the compiled module cannot be loaded, :func:`nominal_linearization` computes
    Eq. 3 in Python (the oracle above): every linear law is then the law of the compiled
    terms to the rounding of ``Gbar``, its leg forces within 1e-9 of their size."""
    template, sm = plants["paper"]
    m = measurement(sm)

    asked = []

    def unavailable(dyn, h=FD_STEP):
        asked.append(dyn)
        raise CompiledUnavailable("no extension here")

    for name in ("eq10", "eq13", "eq10_integral"):
        case = dataclasses.replace(template, name=name, law=name)
        compiled = from_scratch(case, sm)
        with mock.patch.object(believed, "compiled_nominal_linearization", unavailable):
            python = build_controller(case, sm, TaskSpaceDynamics(apply_parameters(sm, case.params)))
        _, tau_c = compiled.step(compiled.initial_state(), m, np.zeros(6))
        _, tau_p = python.step(python.initial_state(), m, np.zeros(6))
        assert np.abs(tau_c - tau_p).max() <= 1e-9 * np.abs(tau_p).max(), name
    assert len(asked) == 3  # each law's new believed model went the Python way
