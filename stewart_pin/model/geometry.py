"""Geometry of the 6-UPS manipulator and the writer of its URDF and closure sidecar.

The URDF holds a tree: the base, six legs (universal joint as two revolute joints through
a massless cross link, a lower leg, a prismatic joint, an upper leg), and the platform on
a ``floating`` joint. The six spherical joints between upper legs and platform are loop
closures; each has a frame at both ends (``legK_sphere_leg`` on the upper leg and
``legK_sphere_platform`` on the platform) and is listed in a YAML sidecar beside the URDF,
in the spirit of the "extended URDF" proposed by Pinocchio's authors::

    closures:
      - {name: leg1_spherical, type: point3d, frame1: leg1_sphere_leg,
         frame2: leg1_sphere_platform}

Every joint origin is placed so that the **zero configuration is the nominal pose**: the
floating joint sits at the nominal tip ``[0, 0, tip_height]``; each universal joint frame
has its z axis along the nominal leg direction (first revolute axis x, second y); each
prismatic joint origin sits at the nominal leg length along z, so its coordinate is the
leg's extension from nominal. A URDF viewer therefore shows the assembled manipulator.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from stewart_pin.model.parameters import N_LEGS, StewartParameters

URDF_NAME = "stewart.urdf"
SIDECAR_NAME = "stewart.closures.yaml"
TIP_FRAME = "tip"


def leg_name(k: int) -> str:
    """Name of leg ``k`` (0-based index): ``leg1`` ... ``leg6``."""
    return f"leg{k + 1}"


@dataclass(frozen=True)
class Anchors:
    """Anchor points: ``base`` (6 x 3, world) and ``platform`` (6 x 3, platform frame)."""

    base: np.ndarray
    platform: np.ndarray


def anchors(p: StewartParameters) -> Anchors:
    """Base and platform anchor positions, including the parameter set's anchor offsets."""
    tb = np.radians(p.base_anchor_angles_deg)
    tp = np.radians(p.platform_anchor_angles_deg)
    base = np.c_[p.base_radius * np.cos(tb), p.base_radius * np.sin(tb), np.zeros(N_LEGS)]
    plat = np.c_[p.platform_radius * np.cos(tp), p.platform_radius * np.sin(tp), np.zeros(N_LEGS)]
    return Anchors(base + np.asarray(p.base_anchor_offsets), plat + np.asarray(p.platform_anchor_offsets))


def nominal_legs(p: StewartParameters) -> tuple[np.ndarray, np.ndarray]:
    """Nominal leg vectors' unit directions (6 x 3) and lengths (6,) at the level nominal pose."""
    a = anchors(p)
    d = a.platform + np.array([0.0, 0.0, p.tip_height]) - a.base
    lengths = np.linalg.norm(d, axis=1)
    return d / lengths[:, None], lengths


def universal_frame(direction: np.ndarray) -> np.ndarray:
    """Rotation of a universal-joint frame whose z axis is ``direction``.

    Its x axis (first revolute axis) is horizontal, ``e_z x direction`` normalised; its
    y axis completes the right-handed frame.
    """
    z = direction / np.linalg.norm(direction)
    x = np.cross([0.0, 0.0, 1.0], z)
    if np.linalg.norm(x) < 1e-9:  # vertical leg: any horizontal axis will do
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def cylinder_inertia(mass: float, radius: float, length: float) -> np.ndarray:
    """Inertia about the centre of mass of a solid cylinder with its axis along z."""
    ixx = mass * (3.0 * radius**2 + length**2) / 12.0
    return np.diag([ixx, ixx, 0.5 * mass * radius**2])


@dataclass(frozen=True)
class BodyInertia:
    """Mass, centre of mass (in the body's frame) and inertia about the centre of mass."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def platform_inertia(p: StewartParameters) -> BodyInertia:
    """Platform: solid disc of radius ``platform_radius``, thickness ``platform_thickness``."""
    inertia = cylinder_inertia(p.platform_mass, p.platform_radius, p.platform_thickness)
    return BodyInertia(p.platform_mass, np.asarray(p.platform_com_offset, float),
                       p.platform_inertia_scale * inertia)


def lower_leg_inertia(p: StewartParameters) -> BodyInertia:
    """Lower leg: solid cylinder from the universal-joint centre along the leg (+z)."""
    inertia = cylinder_inertia(p.lower_leg_mass, p.lower_leg_radius, p.lower_leg_length)
    com = np.array([0.0, 0.0, 0.5 * p.lower_leg_length + p.lower_leg_com_offset])
    return BodyInertia(p.lower_leg_mass, com, p.lower_leg_inertia_scale * inertia)


def upper_leg_inertia(p: StewartParameters) -> BodyInertia:
    """Upper leg: solid rod ending at the spherical-joint centre (its frame origin), along -z."""
    inertia = cylinder_inertia(p.upper_leg_mass, p.upper_leg_radius, p.upper_leg_length)
    com = np.array([0.0, 0.0, -0.5 * p.upper_leg_length + p.upper_leg_com_offset])
    return BodyInertia(p.upper_leg_mass, com, p.upper_leg_inertia_scale * inertia)


def rotation_to_rpy(rot: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed X, then Y, then Z) of a rotation matrix."""
    pitch = np.arctan2(-rot[2, 0], np.hypot(rot[0, 0], rot[1, 0]))
    roll = np.arctan2(rot[2, 1], rot[2, 2])
    yaw = np.arctan2(rot[1, 0], rot[0, 0])
    return np.array([roll, pitch, yaw])


def _v(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _inertial(body: BodyInertia) -> str:
    i = body.inertia
    return (
        "    <inertial>\n"
        f'      <origin xyz="{_v(body.com)}" rpy="0 0 0"/>\n'
        f'      <mass value="{float(body.mass)!r}"/>\n'
        f'      <inertia ixx="{float(i[0, 0])!r}" ixy="{float(i[0, 1])!r}" ixz="{float(i[0, 2])!r}" '
        f'iyy="{float(i[1, 1])!r}" iyz="{float(i[1, 2])!r}" izz="{float(i[2, 2])!r}"/>\n'
        "    </inertial>\n"
    )


def _link(name: str, body: BodyInertia | None = None, visual: str = "") -> str:
    if body is None and not visual:
        return f"  <link name={quoteattr(name)}/>\n"
    return f"  <link name={quoteattr(name)}>\n{_inertial(body) if body else ''}{visual}  </link>\n"


def _cylinder_visual(radius: float, length: float, z_centre: float) -> str:
    return (
        "    <visual>\n"
        f'      <origin xyz="0 0 {float(z_centre)!r}" rpy="0 0 0"/>\n'
        f'      <geometry><cylinder radius="{float(radius)!r}" length="{float(length)!r}"/></geometry>\n'
        "    </visual>\n"
    )


def _joint(name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=None, limit=None) -> str:
    s = f"  <joint name={quoteattr(name)} type={quoteattr(kind)}>\n"
    s += f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    s += f'    <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>\n'
    if axis is not None:
        s += f'    <axis xyz="{_v(axis)}"/>\n'
    if limit is not None:
        lo, hi, effort, velocity = limit
        s += (f'    <limit lower="{float(lo)!r}" upper="{float(hi)!r}" '
              f'effort="{float(effort)!r}" velocity="{float(velocity)!r}"/>\n')
    return s + "  </joint>\n"


def urdf_text(p: StewartParameters) -> str:
    """The URDF of the manipulator described by ``p`` (deterministic text)."""
    a = anchors(p)
    directions, lengths = nominal_legs(p)
    lo, up, pl = lower_leg_inertia(p), upper_leg_inertia(p), platform_inertia(p)
    ulim = p.universal_limit_rad
    out = ['<?xml version="1.0"?>\n',
           "<!-- Generated by stewart_pin.model.geometry.urdf_text from StewartParameters; do not edit.\n"
           "     The paper's 6-UPS manipulator. Spherical joints are loop closures listed in\n"
           f"     {SIDECAR_NAME}. Zero configuration = nominal pose. -->\n",
           '<robot name="stewart">\n',
           _link("base"),
           _link("platform", pl, _cylinder_visual(p.platform_radius, p.platform_thickness, 0.0)),
           _joint("platform_free", "floating", "base", "platform", xyz=(0.0, 0.0, p.tip_height)),
           _link(TIP_FRAME),
           _joint("tip_fixed", "fixed", "platform", TIP_FRAME)]
    for k in range(N_LEGS):
        n = leg_name(k)
        rot = universal_frame(directions[k])
        out += [
            _link(f"{n}_cross"),
            _joint(f"{n}_u1", "revolute", "base", f"{n}_cross", xyz=a.base[k],
                   rpy=rotation_to_rpy(rot), axis=(1, 0, 0),
                   limit=(-ulim, ulim, p.actuator_effort_limit, 10.0)),
            _link(f"{n}_lower", lo, _cylinder_visual(p.lower_leg_radius, p.lower_leg_length,
                                                     0.5 * p.lower_leg_length)),
            _joint(f"{n}_u2", "revolute", f"{n}_cross", f"{n}_lower", axis=(0, 1, 0),
                   limit=(-ulim, ulim, p.actuator_effort_limit, 10.0)),
            _link(f"{n}_upper", up, _cylinder_visual(p.upper_leg_radius, p.upper_leg_length,
                                                     -0.5 * p.upper_leg_length)),
            _joint(f"{n}_prismatic", "prismatic", f"{n}_lower", f"{n}_upper",
                   xyz=(0.0, 0.0, lengths[k]), axis=(0, 0, 1),
                   limit=(p.stroke_min - lengths[k], p.stroke_max - lengths[k],
                          p.actuator_effort_limit, p.actuator_velocity_limit)),
            _link(f"{n}_sphere_leg"),
            _joint(f"{n}_sphere_leg_fixed", "fixed", f"{n}_upper", f"{n}_sphere_leg"),
            _link(f"{n}_sphere_platform"),
            _joint(f"{n}_sphere_platform_fixed", "fixed", "platform", f"{n}_sphere_platform",
                   xyz=a.platform[k]),
        ]
    out.append("</robot>\n")
    return "".join(out)


def sidecar_text(p: StewartParameters, urdf_name: str = URDF_NAME) -> str:
    """The YAML sidecar listing the six spherical loop closures (3-D point constraints)."""
    lines = [
        "# Loop closures of the URDF beside this file (extended-URDF sidecar).",
        "# Generated by stewart_pin.model.geometry.sidecar_text; do not edit.",
        "# Each closure constrains the origins of frame1 and frame2 to coincide (3-D point).",
        f"urdf: {urdf_name}",
        f"tip_frame: {TIP_FRAME}",
        "closures:",
    ]
    for k in range(N_LEGS):
        n = leg_name(k)
        lines += [f"  - name: {n}_spherical", "    type: point3d",
                  f"    frame1: {n}_sphere_leg", f"    frame2: {n}_sphere_platform"]
    return "\n".join(lines) + "\n"


def write_description(p: StewartParameters, urdf_path: str | Path) -> tuple[Path, Path]:
    """Write the URDF to ``urdf_path`` and its sidecar beside it; return both paths."""
    urdf_path = Path(urdf_path)
    sidecar = sidecar_path_for(urdf_path)
    urdf_path.write_text(urdf_text(p))
    sidecar.write_text(sidecar_text(p, urdf_path.name))
    return urdf_path, sidecar


def sidecar_path_for(urdf_path: str | Path) -> Path:
    """The sidecar that belongs to a URDF: ``NAME.closures.yaml`` beside ``NAME.urdf``."""
    urdf_path = Path(urdf_path)
    stem = urdf_path.name[:-5] if urdf_path.name.endswith(".urdf") else urdf_path.name
    return urdf_path.with_name(stem + ".closures.yaml")
