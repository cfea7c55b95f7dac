"""A 3-D line drawing of the manipulator at a tip pose, from the Pinocchio model's frames.

:func:`draw_manipulator` solves the closed-form inverse kinematics for the pose, runs
``pin.framesForwardKinematics`` on that configuration and draws, in metres and world
axes:

* the base polygon through the base anchors (the universal-joint centres, ``legK_u1``);
* each leg as two segments: the lower leg from its universal-joint centre along the lower
  link's z axis, and the upper leg ending at the spherical-joint centre (the origin of
  ``legK_upper``), marked where it meets the platform anchor ``legK_sphere_platform``;
  the segment lengths are those of the URDF's visual cylinders (when the model came from
  a URDF file that has them), else twice the centre-of-mass offset of each link (uniform
  rods starting at the joint centre);
* the platform polygon through the platform anchors;
* the tip frame's axes (x red, y green, z blue).

Axes are scaled equally. Matplotlib is used without pyplot, so no display is needed; give
an ``ax`` made with ``projection="3d"`` to draw into an existing figure.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.loading import StewartModel

TIP_AXIS_LENGTH = 0.15
"""Length (m) of the tip frame's drawn axes."""


def _visual_segment_ends(sm: StewartModel) -> dict[int, np.ndarray] | None:
    """Far end (in its joint's frame) of each leg link's visual cylinder, by joint id."""
    if sm.urdf_path is None:
        return None
    try:
        geom = pin.buildGeomFromUrdf(sm.model, str(sm.urdf_path), pin.GeometryType.VISUAL)
    except Exception:  # no visuals, no collision library: fall back to the inertias
        return None
    ends = {}
    for obj in geom.geometryObjects:
        half = getattr(obj.geometry, "halfLength", None)
        if half is None:
            continue
        axis = obj.placement.rotation[:, 2]
        centre = obj.placement.translation
        # the end farther from the joint origin (the lower leg's top, the upper leg's bottom)
        candidates = (centre + half * axis, centre - half * axis)
        ends[obj.parentJoint] = max(candidates, key=np.linalg.norm)
    return ends


def _segment_end(sm: StewartModel, joint: int, visual: dict | None) -> np.ndarray:
    if visual is not None and joint in visual:
        return visual[joint]
    return 2.0 * np.asarray(sm.model.inertias[joint].lever)


def _polygon(points: np.ndarray) -> np.ndarray:
    """Points (n x 3) ordered by angle about their centroid, closed (first point repeated)."""
    centre = points.mean(axis=0)
    angles = np.arctan2(points[:, 1] - centre[1], points[:, 0] - centre[0])
    ordered = points[np.argsort(angles)]
    return np.vstack([ordered, ordered[:1]])


def manipulator_points(sm: StewartModel, x: np.ndarray) -> dict[str, np.ndarray]:
    """World points of the drawing at tip pose ``x`` (raises ``KinematicsError`` if out of reach).

    Keys: ``base`` (6 x 3 universal centres), ``lower_end`` and ``upper_start`` (6 x 3 ends of
    the leg segments), ``sphere`` (6 x 3 spherical centres on the legs), ``platform``
    (6 x 3 platform anchors), ``tip`` (3,) and ``tip_rotation`` (3 x 3).
    """
    model = sm.model
    data = model.createData()
    q = Kinematics(sm).inverse(np.asarray(x, float), check=True).q
    pin.framesForwardKinematics(model, data, q)
    visual = _visual_segment_ends(sm)
    out: dict[str, list] = {key: [] for key in ("base", "lower_end", "upper_start", "sphere", "platform")}
    for leg in sm.legs:
        lower = data.oMi[leg.u2]  # the lower link's frame: universal centre, z along the leg
        upper_joint = data.oMi[leg.prismatic]
        out["base"].append(data.oMi[leg.u1].translation.copy())
        out["lower_end"].append(lower.act(_segment_end(sm, leg.u2, visual)))
        out["upper_start"].append(upper_joint.act(_segment_end(sm, leg.prismatic, visual)))
        out["sphere"].append(data.oMf[leg.frame_leg].translation.copy())
        out["platform"].append(data.oMf[leg.frame_platform].translation.copy())
    points = {key: np.array(value) for key, value in out.items()}
    points["tip"] = data.oMf[sm.tip_frame].translation.copy()
    points["tip_rotation"] = data.oMf[sm.tip_frame].rotation.copy()
    return points


def _set_equal_axes(ax, points: np.ndarray) -> None:
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    half = 0.5 * float(np.max(hi - lo)) * 1.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))


def pose_title(x: np.ndarray) -> str:
    """``tip pose p = [..] m, theta = [..] rad``."""
    x = np.asarray(x, float)
    p = " ".join(f"{v:.3f}" for v in x[:3])
    th = " ".join(f"{v:.3f}" for v in x[3:6])
    return f"tip pose p = [{p}] m, theta = [{th}] rad"


def draw_manipulator(sm: StewartModel, x: np.ndarray, ax=None):
    """Draw the manipulator at tip pose ``x = [p; theta]`` and return the 3-D Axes.

    ``ax``: a Matplotlib 3-D Axes to draw into; default: a new figure (no pyplot, so it
    works without a display; save it with ``ax.figure.savefig``). Raises
    :class:`~stewart_pin.errors.KinematicsError` if the pose is out of reach.
    """
    pts = manipulator_points(sm, x)
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=(7.0, 6.5)).add_subplot(projection="3d")

    base = _polygon(pts["base"])
    ax.plot(base[:, 0], base[:, 1], base[:, 2], color="0.3", lw=2.0, label="base")
    plat = _polygon(pts["platform"])
    ax.plot(plat[:, 0], plat[:, 1], plat[:, 2], color="tab:purple", lw=2.0, label="platform")
    for k in range(len(sm.legs)):
        a, e = pts["base"][k], pts["lower_end"][k]
        ax.plot(*np.c_[a, e], color="tab:blue", lw=5.0, solid_capstyle="round",
                label="lower legs" if k == 0 else None)
        s, c = pts["upper_start"][k], pts["sphere"][k]
        ax.plot(*np.c_[s, c], color="tab:orange", lw=2.5,
                label="upper legs" if k == 0 else None)
    ax.scatter(*pts["base"].T, color="k", s=12, label="universal joints")
    ax.scatter(*pts["platform"].T, color="tab:red", s=12, label="spherical joints")
    tip, rot = pts["tip"], pts["tip_rotation"]
    for i, colour in enumerate(("r", "g", "b")):
        end = tip + TIP_AXIS_LENGTH * rot[:, i]
        ax.plot(*np.c_[tip, end], color=colour, lw=2.0, label="tip frame" if i == 0 else None)

    everything = np.vstack([pts["base"], pts["lower_end"], pts["upper_start"],
                            pts["sphere"], pts["platform"], tip[None],
                            tip + TIP_AXIS_LENGTH * rot.T, np.zeros((1, 3))])
    _set_equal_axes(ax, everything)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(pose_title(x), fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    return ax
