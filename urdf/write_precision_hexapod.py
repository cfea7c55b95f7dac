"""Write ``precision_hexapod.urdf`` and its closure sidecar, the way a CAD exporter writes one.

A small precision hexapod (an illustrative design, not a product's data sheet): base anchors
on a 0.10 m circle, top anchors on a 0.06 m circle, 0.11 m apart at home; a 1.5 kg top
plate, 0.12 kg cylinders and 0.06 kg rods, a +/- 15 mm stroke. Its geometry and masses are
:data:`PARAMETERS` (a :class:`stewart_pin.model.parameters.StewartParameters`), so the same
platform can also be given as ``[plant]`` parameters; the file is written in another
convention than :func:`stewart_pin.model.geometry.write_description`'s:

* every link frame is aligned with the world at the zero configuration (the assembled
  pose), at its joint's origin; inertias are full tensors in those axes;
* the first universal axis of leg k is orthogonal to the leg but turned by 20 + 25 k deg
  about it from the horizontal; the second axis is ``n x e1`` on legs 1, 3, 5 and
  ``e1 x n`` on legs 2, 4, 6 (``n`` the leg's direction);
* the prismatic axis points up the leg on legs 1, 3, 5 and down it on legs 2, 4, 6; the
  rod's frame sits 40 % of the way up the leg, the ball at the rod's end;
* the top plate's floating joint sits at the plate's underside, turned 30 deg about z; the
  tool centre point is the plate's centre, turned 0.5 rad about z;
* its own names: ``base_plate``, ``strutK_pivot_a`` ...

Run ``python urdf/write_precision_hexapod.py`` from the repository's top to write the two
files beside this script (a test checks that the committed ones are what it writes).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from stewart_pin.model.geometry import (
    anchors,
    lower_leg_inertia,
    nominal_legs,
    platform_inertia,
    universal_frame,
    upper_leg_inertia,
)
from stewart_pin.model.parameters import StewartParameters

HOME_LENGTH = 0.1237  # m, about the legs' length at home, 0.123724 m (the stroke is +/- 15 mm about it)
PARAMETERS = StewartParameters(
    base_radius=0.10, platform_radius=0.06, tip_height=0.11,
    base_anchor_angles_deg=(-15.0, 15.0, 105.0, 135.0, 225.0, 255.0),
    platform_anchor_angles_deg=(-45.0, 45.0, 75.0, 165.0, 195.0, 285.0),
    lower_leg_length=0.08, lower_leg_radius=0.008, lower_leg_mass=0.12,
    upper_leg_length=0.08, upper_leg_radius=0.004, upper_leg_mass=0.06,
    platform_mass=1.5, platform_thickness=0.012,
    stroke_min=HOME_LENGTH - 0.015, stroke_max=HOME_LENGTH + 0.015,
    universal_limit_rad=0.6, actuator_effort_limit=100.0, actuator_velocity_limit=0.05)
ROD_FRAME = 0.4  # the rod's frame at this fraction of the home leg length from the centre
PLATE_TURN = np.radians(30.0)  # the floating joint's rotation about z
TCP_TURN = 0.5  # rad, the tool centre point's rotation about z


def _rz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _about(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def _v(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _inertial(mass: float, com: np.ndarray, inertia: np.ndarray) -> str:
    i = np.asarray(inertia, float).tolist()  # floats: repr gives the shortest exact text
    return (f'    <inertial>\n      <origin xyz="{_v(com)}" rpy="0 0 0"/>\n'
            f'      <mass value="{float(mass)!r}"/>\n'
            f'      <inertia ixx="{i[0][0]!r}" ixy="{i[0][1]!r}" ixz="{i[0][2]!r}" '
            f'iyy="{i[1][1]!r}" iyz="{i[1][2]!r}" izz="{i[2][2]!r}"/>\n    </inertial>\n')


def _link(name: str, inertial: str = "") -> str:
    return f'  <link name="{name}">\n{inertial}  </link>\n' if inertial else f'  <link name="{name}"/>\n'


def _joint(name, kind, parent, child, xyz, rpy=(0.0, 0.0, 0.0), axis=None, limit=None) -> str:
    out = (f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n'
           f'    <child link="{child}"/>\n    <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>\n')
    if axis is not None:
        out += f'    <axis xyz="{_v(axis)}"/>\n'
    if limit is not None:
        lo, hi, effort, velocity = (float(v) for v in limit)
        out += f'    <limit lower="{lo!r}" upper="{hi!r}" effort="{effort!r}" velocity="{velocity!r}"/>\n'
    return out + "  </joint>\n"


def urdf_text(p: StewartParameters = PARAMETERS) -> str:
    """The CAD-style URDF of ``p`` (module docstring)."""
    a = anchors(p)
    directions, lengths = nominal_legs(p)
    plate = platform_inertia(p)
    lower, upper = lower_leg_inertia(p), upper_leg_inertia(p)
    underside = np.array([0.0, 0.0, p.tip_height - 0.5 * p.platform_thickness])
    R_plate = _rz(PLATE_TURN)
    # the plate's centre of mass and inertia in the floating joint's frame
    plate_com = R_plate.T @ (np.array([0.0, 0.0, p.tip_height]) + plate.com - underside)
    text = ['<?xml version="1.0"?>\n<!-- A small precision hexapod in CAD-exporter style: written by '
            'urdf/write_precision_hexapod.py -->\n<robot name="precision_hexapod">\n',
            _link("base_plate"),
            _link("top_plate", _inertial(plate.mass, plate_com, R_plate.T @ plate.inertia @ R_plate)),
            _joint("top_plate_float", "floating", "base_plate", "top_plate", underside, (0, 0, PLATE_TURN)),
            _link("tool_center_point"),
            _joint("tcp_mount", "fixed", "top_plate", "tool_center_point",
                   R_plate.T @ (np.array([0.0, 0.0, p.tip_height]) - underside), (0, 0, TCP_TURN - PLATE_TURN))]
    for k in range(6):
        n, length = directions[k], lengths[k]
        Ru = universal_frame(n)
        e1 = _about(n, np.radians(20.0 + 25.0 * k)) @ Ru[:, 0]
        up = k % 2 == 0
        e2 = np.cross(n, e1) if up else np.cross(e1, n)
        rod = ROD_FRAME * length
        s = f"strut{k + 1}"
        ulim = (-p.universal_limit_rad, p.universal_limit_rad, 5.0, 2.0)
        travel = sorted([p.stroke_min - length, p.stroke_max - length])
        if not up:
            travel = [-travel[1], -travel[0]]
        # the housing (lower leg) and the rod (upper leg) in world axes at their frames
        housing_com = Ru @ lower.com
        rod_com = Ru @ upper.com + (length - rod) * n
        text += [
            _link(f"{s}_cross"),
            _joint(f"{s}_pivot_a", "revolute", "base_plate", f"{s}_cross", a.base[k], axis=e1, limit=ulim),
            _link(f"{s}_housing", _inertial(lower.mass, housing_com, Ru @ lower.inertia @ Ru.T)),
            _joint(f"{s}_pivot_b", "revolute", f"{s}_cross", f"{s}_housing", (0, 0, 0), axis=e2, limit=ulim),
            _link(f"{s}_rod", _inertial(upper.mass, rod_com, Ru @ upper.inertia @ Ru.T)),
            _joint(f"{s}_drive", "prismatic", f"{s}_housing", f"{s}_rod", rod * n,
                   axis=n if up else -n,
                   limit=(travel[0], travel[1], p.actuator_effort_limit, p.actuator_velocity_limit)),
            _link(f"{s}_ball"),
            _joint(f"{s}_ball_mount", "fixed", f"{s}_rod", f"{s}_ball", (length - rod) * n),
            _link(f"top_plate_socket{k + 1}"),
            _joint(f"top_plate_socket{k + 1}_mount", "fixed", "top_plate", f"top_plate_socket{k + 1}",
                   R_plate.T @ (a.platform[k] + np.array([0.0, 0.0, p.tip_height]) - underside)),
        ]
    return "".join(text) + "</robot>\n"


def sidecar_text() -> str:
    """The closure sidecar: ball k of strut k meets socket k of the top plate."""
    lines = ["# Loop closures of precision_hexapod.urdf: written by urdf/write_precision_hexapod.py.",
             "urdf: precision_hexapod.urdf", "tip_frame: tool_center_point", "closures:"]
    for k in range(1, 7):
        lines += [f"  - name: strut{k}_ball_joint", "    type: point3d",
                  f"    frame1: strut{k}_ball", f"    frame2: top_plate_socket{k}"]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    here = Path(__file__).resolve().parent
    (here / "precision_hexapod.urdf").write_text(urdf_text())
    (here / "precision_hexapod.closures.yaml").write_text(sidecar_text())
