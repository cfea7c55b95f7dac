"""Estimates on a URDF plant: the body groups of a 6-UPS model and a controller's belief of them.

A URDF from elsewhere carries no :class:`~stewart_pin.model.parameters.StewartParameters`;
its bodies fall into groups by the structure (:mod:`stewart_pin.model.legs`): the
**platform** (the free flyer's body, with every link fixed to it), the **lower legs** (the
bodies between the universal joint and the prismatic joint: the cross link and the
housing) and the **upper legs** (the body after the prismatic joint). :class:`GroupEstimates`
holds the values a study's ``[estimates.NAME]`` and a Monte Carlo study's errors act on, with
the meaning they have for a parameter plant:

* ``platform_mass``, ``lower_leg_mass``, ``upper_leg_mass`` (kg): the group's mass, one
  leg's for the legs (the plant's own is the mean over its six legs); each link of the
  group is scaled to it, its rotational inertia with it;
* ``*_inertia_scale``: each link's rotational inertia about its centre of mass times it;
* ``platform_com_offset`` (m, world axes at the zero configuration) moves the platform's
  centre of mass; ``lower_leg_com_offset`` and ``upper_leg_com_offset`` (m) move the
  housing's and the upper leg's along the leg (the cross link's stays);
* ``base_anchor_offsets`` (6 x 3, m, world) move the universal centres,
  ``platform_anchor_offsets`` (6 x 3, m, world axes at the zero configuration) the
  platform's closure points;
* ``leg_length_offsets`` (6, m): the leg-length readings' offsets (a sensor error, not a
  change of the model).

:func:`plant_values` gives a model's own values; :func:`apply_estimates` makes the model a
controller believes in from either kind of estimate.
"""

from __future__ import annotations

import dataclasses
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from stewart_pin.errors import ParameterError
from stewart_pin.model.loading import StewartModel, apply_parameters, closure_constraints
from stewart_pin.model.parameters import StewartParameters

GROUP_KEYS = ("platform_mass", "lower_leg_mass", "upper_leg_mass",
              "platform_inertia_scale", "lower_leg_inertia_scale", "upper_leg_inertia_scale",
              "platform_com_offset", "lower_leg_com_offset", "upper_leg_com_offset",
              "base_anchor_offsets", "platform_anchor_offsets", "leg_length_offsets")
"""The :class:`~stewart_pin.model.parameters.StewartParameters` fields that apply to a URDF
plant (module docstring); :class:`GroupEstimates` takes their types and defaults from there."""


class _GroupValues:
    """The behaviour of :class:`GroupEstimates` (its fields are made from ``GROUP_KEYS``)."""

    if TYPE_CHECKING:  # the fields, made at import, are StewartParameters' (floats and tuples)
        def __init__(self, *values: Any, **named: Any) -> None: ...
        def __getattr__(self, name: str) -> Any: ...

    def replace(self, **changes) -> "GroupEstimates":
        """These values with ``changes``; a key that cannot apply to a URDF plant (its geometry
        is the file's) is a :class:`ParameterError` naming it."""
        known = {f.name for f in dataclasses.fields(self)}  # type: ignore[arg-type]
        for key, value in changes.items():
            if key not in known:
                raise ParameterError(f"{key} cannot apply to a URDF plant (its geometry and "
                                     f"sizes are the file's); the keys that do: {', '.join(sorted(known))}")
            if key.endswith("_mass") and not (np.isfinite(value) and value > 0.0):
                raise ParameterError(f"{key} must be positive, got {value!r}")
            if key.endswith("_inertia_scale") and not (np.isfinite(value) and value > 0.0):
                raise ParameterError(f"{key} must be positive, got {value!r}")
        return replace(self, **changes)  # type: ignore[type-var]


def _group_fields() -> list[tuple]:
    """``GROUP_KEYS`` as ``StewartParameters`` declares them (type, default), but the three
    masses, which have no default: a URDF plant's own come from :func:`plant_values`."""
    declared = {f.name: f for f in dataclasses.fields(StewartParameters)}
    out: list[tuple] = []
    for name in GROUP_KEYS:
        f = declared[name]
        if name.endswith("_mass"):
            out.append((name, f.type))
        elif f.default_factory is not dataclasses.MISSING:
            out.append((name, f.type, dataclasses.field(default_factory=f.default_factory)))
        else:
            out.append((name, f.type, dataclasses.field(default=f.default)))
    return out


if TYPE_CHECKING:  # the type checker sees the fields' behaviour; the fields are made below
    GroupEstimates = _GroupValues
else:
    GroupEstimates = dataclasses.make_dataclass("GroupEstimates", _group_fields(), bases=(_GroupValues,),
                                                frozen=True, namespace={"__module__": __name__})
GroupEstimates.__doc__ = """A URDF plant's values that estimates change (module docstring), the
fields ``GROUP_KEYS`` of :class:`~stewart_pin.model.parameters.StewartParameters` with their
types and defaults there (the masses required); the plant's own from :func:`plant_values`."""


def plant_values(sm: StewartModel) -> GroupEstimates:
    """The model's own group masses (no offsets, unit inertia scales)."""
    m = sm.model.inertias
    lower = float(np.mean([m[g.u1].mass + m[g.u2].mass for g in sm.legs]))
    upper = float(np.mean([m[g.prismatic].mass for g in sm.legs]))
    platform = float(m[sm.platform_joint].mass)
    return GroupEstimates(platform, lower, upper)


def _scaled(inertia: pin.Inertia, ratio: float, scale: float, shift: np.ndarray | None = None) -> pin.Inertia:
    """``inertia`` with its mass times ``ratio``, its rotational inertia times ``ratio scale``,
    its centre of mass moved by ``shift`` (joint frame)."""
    lever = inertia.lever if shift is None else inertia.lever + shift
    return pin.Inertia(inertia.mass * ratio, lever, inertia.inertia * ratio * scale)


def apply_group_estimates(sm: StewartModel, e: GroupEstimates) -> StewartModel:
    """A copy of ``sm`` with the groups' masses, inertias, centres of mass and anchors of ``e``
    (module docstring); its constraints rebuilt on the new model."""
    plant = plant_values(sm)  # the ratios are to the plant's own masses
    own = (plant.platform_mass, plant.lower_leg_mass, plant.upper_leg_mass)
    model = pin.Model(sm.model)
    ff = sm.platform_joint
    R_ff0 = model.jointPlacements[ff].rotation  # the platform's axes at the zero configuration
    model.inertias[ff] = _scaled(model.inertias[ff], e.platform_mass / own[0], e.platform_inertia_scale,
                                 R_ff0.T @ np.asarray(e.platform_com_offset, float))
    along = np.array([0.0, 0.0, 1.0])  # the leg's axis in the housing's and upper leg's frames
    for k, leg in enumerate(sm.legs):
        model.inertias[leg.u1] = _scaled(model.inertias[leg.u1], e.lower_leg_mass / own[1],
                                         e.lower_leg_inertia_scale)
        model.inertias[leg.u2] = _scaled(model.inertias[leg.u2], e.lower_leg_mass / own[1],
                                         e.lower_leg_inertia_scale, e.lower_leg_com_offset * along)
        model.inertias[leg.prismatic] = _scaled(model.inertias[leg.prismatic], e.upper_leg_mass / own[2],
                                                e.upper_leg_inertia_scale, e.upper_leg_com_offset * along)
        placement = model.jointPlacements[leg.u1]
        model.jointPlacements[leg.u1] = pin.SE3(placement.rotation, placement.translation
                                                + np.asarray(e.base_anchor_offsets[k], float))
        frame = model.frames[leg.frame_platform]
        frame.placement = pin.SE3(frame.placement.rotation, frame.placement.translation
                                  + R_ff0.T @ np.asarray(e.platform_anchor_offsets[k], float))
        model.frames[leg.frame_platform] = frame
    return replace(sm, model=model, constraints=closure_constraints(model, sm.legs, ff))


Estimates = StewartParameters | GroupEstimates
"""What a case's ``params`` may be: a parameter set, or a URDF plant's group estimates."""


def apply_estimates(sm: StewartModel, estimates: Estimates | None) -> StewartModel:
    """The model a controller believes in: ``sm`` itself (None, the exact model), ``sm`` made of
    a parameter set (:func:`~stewart_pin.model.loading.apply_parameters`), or ``sm`` with the
    group estimates of a URDF plant (:func:`apply_group_estimates`)."""
    if estimates is None:
        return sm
    if isinstance(estimates, GroupEstimates):
        return apply_group_estimates(sm, estimates)
    return apply_parameters(sm, estimates)
