"""One table of defaults: a case from a minimal study file is the case ``Case.make`` builds.

The study-file reader and the dataclasses of a case (``ImpedanceModel.make``, the
environments, ``VaryingStiffnessGains``, ``SensorNoise``, ``Case`` and ``Case.make``, the
plant's step) take their defaults from :data:`stewart_pin.defaults.DEFAULTS`. Each test
builds the same case both ways, with the same few keys, and compares every field of the
two, recursively (dataclasses field by field, arrays by shape, dtype and value).
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from stewart_pin.model.plant import Plant
from stewart_pin.simulation.case import Case
from stewart_pin.simulation.environment import UnilateralSurface
from stewart_pin.studies.reader import parse_study

FD = [0.0, 0.0, -500.0, 0.0, 0.0, 0.0]

MINIMAL = """
[study]
name = "defaults"

[task]
Fd = [0.0, 0.0, -500.0, 0.0, 0.0, 0.0]

[varying_stiffness]
Gp = 0.4
GI = 4.0

{environment}

[[case]]
name = "eq9"
law = "eq9"
params = "exact"

[[case]]
name = "eq13"
law = "eq13"
params = "exact"
"""


def differences(a, b, path: str = "case") -> list[str]:
    """Where ``a`` and ``b`` differ: type, dataclass field, array shape, dtype or value."""
    if type(a) is not type(b):
        return [f"{path}: {type(a).__name__} != {type(b).__name__}"]
    if dataclasses.is_dataclass(a):
        return [d for f in dataclasses.fields(a)
                for d in differences(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")]
    if isinstance(a, np.ndarray):
        same = a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)
        return [] if same else [f"{path}: {a!r} != {b!r}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def study(environment: str = ""):
    return parse_study(tomllib.loads(MINIMAL.format(environment=environment)))


def test_the_comparison_sees_a_changed_default():
    made = Case.make("eq9", FD)
    assert differences(made, made) == []
    other = dataclasses.replace(made, dt=made.dt / 2, impedance=dataclasses.replace(
        made.impedance, Kx=made.impedance.Kx * 2))
    assert [d.split(":")[0] for d in differences(made, other)] == ["case.impedance.Kx", "case.dt"]


@pytest.mark.parametrize("law, gains", [("eq9", None), ("eq13", (0.4, 4.0))])
def test_a_minimal_study_case_is_case_make_with_the_same_keys(law, gains):
    assert differences(study().case(law), Case.make(law, FD, gains=gains)) == []


def test_a_unilateral_surface_has_the_same_defaults_both_ways():
    read = study('[environment]\nkind = "unilateral"').case("eq9")
    assert differences(read, Case.make("eq9", FD, environment=UnilateralSurface.make())) == []


def test_the_plant_steps_at_the_default_dt_of_a_study(sm):
    assert Plant(sm).dt == study().case("eq9").dt
