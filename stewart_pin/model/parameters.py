"""Parameters of the manipulator: Table 1 of the paper and the choices it leaves open.

One dataclass, :class:`StewartParameters`, holds every number the URDF generator and the
model loader use. Its defaults are the *actual* manipulator of the paper's Section 4;
:func:`table1_estimates` gives the controller's wrong belief of Table 1.

Choices the paper leaves open (documented here, used everywhere):

* **Anchor layout.** Base anchors in pairs at ``120 j -/+ 10`` deg, platform anchors in
  pairs at ``60 + 120 j -/+ 10`` deg (``j = 0, 1, 2``), both on a 0.6 m circle; leg ``k``
  joins base anchor ``k`` to platform anchor ``k`` of the angle lists
  ``(-10, 10, 110, 130, 230, 250)`` and ``(-50, 50, 70, 170, 190, 290)``. At the nominal pose
  (tip 0.5 m above the base centre,
  level) every leg is 0.6469 m long and ``cond(J) = 2.64``, within 0.2 % of the best
  condition number over this family of symmetric 6-6 layouts (a 5-degree grid search of
  both half-separations); no leg pair is collinear and the Jacobian is far from singular.
* **Legs.** Lower leg: a solid cylinder 0.45 m long, radius 0.04 m, starting at the
  universal joint centre; upper leg: a solid rod 0.45 m long, radius 0.015 m, ending at
  the spherical joint centre. Uniform density, so the centres of mass are at mid-length.
  The cross link of each universal joint is massless.
* **Platform.** A solid disc, radius 0.6 m, thickness 0.04 m, centred on the tip frame
  (so the platform's centre of mass is the tip).
* **Stroke.** Leg length (universal centre to spherical centre) in ``[0.50, 0.80]`` m,
  i.e. about +/- 0.15 m about the nominal 0.647 m; the rod stays 0.10 m inside the
  cylinder at full extension.
* **Joint limits.** Universal joint angles within +/- 0.6 rad of the nominal leg direction
  (the dynamics ignore limits; the kinematics checks them). Actuator effort limit
  5000 N, speed limit 1 m/s (written to the URDF only).
* **Gravity** 9.81 m/s^2 along -z of the base frame.

Model errors beyond Table 1 (for Monte Carlo studies): relative inertia scales, centre of
mass offsets and anchor offsets. With only a mass changed, a body's inertia about its
centre of mass scales with the mass (same shape, uniform density).

Leg-length offsets (``leg_length_offsets``, ``b``, 6 values in m) are a kinematic error of
the controller's model of its sensors rather than of the manipulator: leg ``i``'s length
sensor (or the controller's leg-length zero) is off by the constant ``b_i``, so the
controller reads ``l_i + b_i`` where the leg is ``l_i`` long. They do not change the
model built from the parameter set (:func:`stewart_pin.model.loading.apply_parameters` ignores
them); the simulation and the stability analysis add them to what the law receives
(:func:`stewart_pin.simulation.case.reading_offsets`). Zero for the actual manipulator.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from stewart_pin.errors import ParameterError

N_LEGS = 6


def _zeros63() -> tuple:
    return tuple((0.0, 0.0, 0.0) for _ in range(N_LEGS))


def _zeros6() -> tuple:
    return (0.0,) * N_LEGS


@dataclass(frozen=True)
class StewartParameters:
    """Geometry and mass properties of the 6-UPS manipulator.

    Lengths in metres, masses in kilograms, angles in degrees unless named ``_rad``.
    The defaults are the actual manipulator of the paper (Table 1) plus the documented
    choices of the module docstring.
    """

    # Table 1
    base_radius: float = 0.6
    platform_radius: float = 0.6
    platform_mass: float = 20.0
    upper_leg_mass: float = 2.0
    lower_leg_mass: float = 6.0
    # Section 4: the tip at [0, 0, 0.5], level, at the nominal pose
    tip_height: float = 0.5
    # anchor layout (see module docstring)
    base_anchor_angles_deg: tuple = (-10.0, 10.0, 110.0, 130.0, 230.0, 250.0)
    platform_anchor_angles_deg: tuple = (-50.0, 50.0, 70.0, 170.0, 190.0, 290.0)
    # shapes
    lower_leg_length: float = 0.45
    lower_leg_radius: float = 0.04
    upper_leg_length: float = 0.45
    upper_leg_radius: float = 0.015
    platform_thickness: float = 0.04
    # stroke and limits
    stroke_min: float = 0.50
    stroke_max: float = 0.80
    universal_limit_rad: float = 0.6
    actuator_effort_limit: float = 5000.0
    actuator_velocity_limit: float = 1.0
    gravity: float = 9.81
    # errors beyond Table 1 (estimates only; zero/one for the actual manipulator)
    platform_inertia_scale: float = 1.0
    upper_leg_inertia_scale: float = 1.0
    lower_leg_inertia_scale: float = 1.0
    platform_com_offset: tuple = (0.0, 0.0, 0.0)
    upper_leg_com_offset: float = 0.0
    lower_leg_com_offset: float = 0.0
    base_anchor_offsets: tuple = field(default_factory=_zeros63)
    platform_anchor_offsets: tuple = field(default_factory=_zeros63)
    # the controller's leg-length readings: l_i + b_i (module docstring)
    leg_length_offsets: tuple = field(default_factory=_zeros6)

    def __post_init__(self) -> None:
        positive = (
            "base_radius platform_radius platform_mass upper_leg_mass lower_leg_mass "
            "tip_height lower_leg_length lower_leg_radius upper_leg_length "
            "upper_leg_radius platform_thickness stroke_min stroke_max "
            "universal_limit_rad actuator_effort_limit actuator_velocity_limit "
            "platform_inertia_scale upper_leg_inertia_scale lower_leg_inertia_scale"
        ).split()
        for name in positive:
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0.0:
                raise ParameterError(f"parameter {name} must be positive, got {value!r}")
        if self.stroke_min >= self.stroke_max:
            raise ParameterError(
                f"stroke_min ({self.stroke_min}) must be below stroke_max ({self.stroke_max})"
            )
        for name in ("base_anchor_offsets", "platform_anchor_offsets"):
            if np.shape(getattr(self, name)) != (N_LEGS, 3):
                raise ParameterError(f"parameter {name} must be 6 x 3 offsets in metres")
        offsets = np.asarray(self.leg_length_offsets, dtype=object)
        if offsets.shape != (N_LEGS,) or not all(
                isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
                and np.isfinite(v) for v in offsets):
            raise ParameterError("parameter leg_length_offsets must be 6 finite offsets in metres")
        for name in ("base_anchor_angles_deg", "platform_anchor_angles_deg"):
            if np.shape(getattr(self, name)) != (N_LEGS,):
                raise ParameterError(f"parameter {name} must be 6 angles in degrees")
        if np.shape(self.platform_com_offset) != (3,):
            raise ParameterError("parameter platform_com_offset must be 3 values in metres")

    def replace(self, **changes) -> "StewartParameters":
        """A copy with some fields changed (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)

    @property
    def x0(self) -> np.ndarray:
        """Nominal tip pose ``[0, 0, tip_height, 0, 0, 0]`` (m, rad)."""
        return np.array([0.0, 0.0, self.tip_height, 0.0, 0.0, 0.0])


ACTUAL = StewartParameters()
"""The actual manipulator of Table 1 (the plant's parameters)."""


def table1_estimates(actual: StewartParameters = ACTUAL) -> StewartParameters:
    """The controller's estimates of Table 1: masses 10, 1.5 and 5 kg, geometry exact."""
    return actual.replace(platform_mass=10.0, upper_leg_mass=1.5, lower_leg_mass=5.0)


def with_anchor_errors(params: StewartParameters, std: float, seed: int = 0) -> StewartParameters:
    """``params`` with base and platform anchor errors of size ``std`` (m), deterministic.

    One fixed draw ``n ~ N(0, 1)`` of shape ``(2, 6, 3)`` from
    ``numpy.random.default_rng(seed)`` (base anchors first, then platform anchors; leg by
    leg, x y z) is scaled by ``std`` and added to the anchor offsets already in ``params``:
    ``base_anchor_offsets += std n[0]``, ``platform_anchor_offsets += std n[1]``. Every
    ``std`` of one ``seed`` moves the anchors along the same directions, so that a sweep
    over ``std`` changes the size of the error only (a stability map's axis). ``std = 0``
    returns ``params`` itself.
    """
    if not np.isfinite(std) or std < 0.0:
        raise ParameterError(f"anchor error std must be a number >= 0 (m), got {std!r}")
    if std == 0.0:
        return params
    unit = np.random.default_rng(seed).standard_normal((2, N_LEGS, 3))
    offsets = [np.asarray(params.base_anchor_offsets, float) + std * unit[0],
               np.asarray(params.platform_anchor_offsets, float) + std * unit[1]]
    base, platform = (tuple(tuple(float(v) for v in row) for row in o) for o in offsets)
    return params.replace(base_anchor_offsets=base, platform_anchor_offsets=platform)


BASE_PAIR_CENTRES_DEG = (0.0, 120.0, 240.0)
"""The centres of the base's anchor pairs (deg): the layout of the module docstring."""
PLATFORM_PAIR_CENTRES_DEG = (60.0, 180.0, 300.0)
"""The centres of the platform's anchor pairs (deg)."""
LAYOUT_KEYS = ("base_height", "base_anchor_spacing", "platform_anchor_spacing")
"""Keys of a layout given as a user measures it, turned into :class:`StewartParameters`
fields by :func:`layout_changes`: ``base_height`` (m, the height of the base's universal
centres in the world frame, where the tip is at ``tip_height``), ``base_anchor_spacing`` and
``platform_anchor_spacing`` (m, the distance between the two anchors of a pair, on the
anchor circle)."""


def pair_half_angle_deg(spacing: float, radius: float, key: str) -> float:
    r"""The half-angle (deg) between the two anchors of a pair ``spacing`` apart on a circle
    of ``radius``: the chord ``s = 2 r sin(delta)``, so ``delta = asin(s / (2 r))``; the
    pairs of the layout do not overlap when ``delta < 60`` deg (``s < sqrt(3) r``)."""
    if not (np.isfinite(spacing) and 0.0 < spacing < np.sqrt(3.0) * radius):
        raise ParameterError(f"parameter {key} must be a distance in (0, sqrt(3) x radius = "
                             f"{np.sqrt(3.0) * radius:.6g}) m (two anchors of a pair on the "
                             f"circle of radius {radius:g} m, the pairs apart), got {spacing!r}")
    return float(np.degrees(np.arcsin(spacing / (2.0 * radius))))


def base_anchor_angles(half_angle_deg: float) -> tuple:
    """The base anchors' angles (deg) of pairs ``+/- half_angle_deg`` about
    :data:`BASE_PAIR_CENTRES_DEG`, in leg order: ``(-d, d, 120 - d, 120 + d, 240 - d, 240 + d)``."""
    d = float(half_angle_deg)
    return tuple(c + sign * d for c in BASE_PAIR_CENTRES_DEG for sign in (-1.0, 1.0))


def platform_anchor_angles(half_angle_deg: float) -> tuple:
    """The platform anchors' angles (deg) of pairs ``+/- half_angle_deg`` about
    :data:`PLATFORM_PAIR_CENTRES_DEG`, in leg order (leg ``k`` of the base's pair ``j`` meets
    the neighbouring platform pair: ``(-60 + d, 60 - d, 60 + d, 180 - d, 180 + d, 300 - d)``)."""
    d = float(half_angle_deg)
    c = PLATFORM_PAIR_CENTRES_DEG
    return (c[2] - 360.0 + d, c[0] - d, c[0] + d, c[1] - d, c[1] + d, c[2] - d)


def layout_changes(changes: dict, base: StewartParameters | None = None) -> dict:
    """``changes`` (:class:`StewartParameters` fields and :data:`LAYOUT_KEYS`) to be applied
    to ``base`` (default :data:`ACTUAL`), as fields only: an anchor spacing becomes the
    anchor angles of its pairs (:func:`pair_half_angle_deg`, on the radius of ``changes``,
    else of ``base``); ``base_height`` (absolute, whatever ``base`` has) is added to the z of
    every ``base_anchor_offsets`` of ``changes`` (else zero offsets): the universal centres
    at that height. A spacing and the angles it sets are exclusive (a
    :class:`ParameterError` naming both)."""
    base = ACTUAL if base is None else base
    out = {k: v for k, v in changes.items() if k not in LAYOUT_KEYS}
    for side, make in (("base", base_anchor_angles), ("platform", platform_anchor_angles)):
        key = f"{side}_anchor_spacing"
        if key not in changes:
            continue
        angles = f"{side}_anchor_angles_deg"
        if angles in changes:
            raise ParameterError(f"parameters {key} and {angles} are exclusive: give the "
                                 "anchors' spacing or their angles")
        radius = float(changes.get(f"{side}_radius", getattr(base, f"{side}_radius")))
        out[angles] = make(pair_half_angle_deg(float(changes[key]), radius, key))
    if "base_height" in changes:
        h = float(changes["base_height"])
        if not np.isfinite(h):
            raise ParameterError(f"parameter base_height must be a finite height in m, got {h!r}")
        offsets = changes.get("base_anchor_offsets", ACTUAL.base_anchor_offsets)
        out["base_anchor_offsets"] = tuple((float(o[0]), float(o[1]), float(o[2]) + h) for o in offsets)
    return out
