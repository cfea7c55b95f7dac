r"""Recognising a 6-UPS leg in a URDF of any convention, and its universal-joint frame.

A leg of a 6-UPS platform is a chain from the fixed base: a **universal joint** (two
revolute joints whose axes intersect at right angles, at the universal centre ``o``), then
a **prismatic joint** along the leg, ending in the closure frame whose origin ``P`` meets the
platform. The file may write it in any convention: joint frames aligned with the world or
not, revolute axes in any direction, the prismatic axis pointing up or down the leg, any
names. Only the geometry at the zero configuration counts, read from Pinocchio's model
(:func:`recognise_leg`):

* ``e1``, ``e2``: the world directions of the two revolute axes (the first from the base),
  each through its joint's origin; they must be orthogonal and intersect, at ``o``;
* ``n = (P - o) / |P - o|``: the leg direction; the prismatic axis must be ``+n`` or ``-n``
  (``sigma3``) and ``n`` orthogonal to ``e2``.

The closed-form kinematics (:mod:`stewart_pin.model.kinematics`) and both compiled kernels
work in the leg's **universal frame** ``U = [e1, e2', e1 x e2']`` (``e2' = sigma2 e2``, the sign
that puts the leg on the ``+z`` side of ``U``), where the leg vector is

.. math:: U^T (P - o) = R_x(q_1) R_y(q_2) [0, 0, l]^T, \qquad l = |P - o|.

:func:`express_in_universal_frames` gives each leg of a loaded Pinocchio model those
joint frames: the first revolute joint an ``RX`` joint at ``o`` with rotation ``U``, the
second an ``RY`` joint at the same origin, the prismatic joint a ``PZ`` joint whose origin is
the closure point at the zero configuration. It is a change of joint coordinates only,

.. math:: q_1 = q_1^{file}, \quad q_2 = \sigma_2 q_2^{file} + \beta, \quad
    q_3 = \sigma_3 q_3^{file},

with ``beta`` the leg's angle from ``e1 x e2'`` towards ``e1`` at the zero configuration
(0 when the leg is orthogonal to both axes there); every body keeps its place, mass and
inertia (each link's inertia and each frame are re-expressed in its joint's new frame), so
the dynamics are the file's. A leg already in these frames (what
:func:`stewart_pin.model.geometry.write_description` writes) is left untouched, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from stewart_pin.errors import ModelError

AXIS_TOLERANCE = 1e-9
"""Largest cosine (orthogonality) or sine (parallelism) accepted between leg axes."""
CENTRE_TOLERANCE = 1e-9
"""Largest distance (m) accepted between the two universal axes (they must intersect)."""


def leg_labels(names) -> list[str]:
    """Short labels that tell the legs apart, from their closures' names: the fewest
    leading ``_``-separated words that are distinct for every leg (``leg1_spherical`` ..
    ``leg6_spherical``: ``leg1`` .. ``leg6``; ``ball_1`` .. ``ball_6``: the whole names), the
    same number of words for every leg; the whole names if no prefix tells them apart."""
    words = [str(n).split("_") for n in names]
    for count in range(1, max((len(w) for w in words), default=1) + 1):
        labels = ["_".join(w[:count]) for w in words]
        if len(set(labels)) == len(labels):
            return labels
    return [str(n) for n in names]


@dataclass(frozen=True)
class LegGeometry:
    """A leg's geometry at the zero configuration (world axes), from :func:`recognise_leg`."""

    u1: int  # joint ids: first revolute (from the base), second revolute, prismatic
    u2: int
    prismatic: int
    centre: np.ndarray  # o, the universal centre
    frame: np.ndarray  # U = [e1, sigma2 e2, e1 x sigma2 e2]
    length: float  # |P - o|, the leg length at the zero configuration
    sigma2: float  # +1 or -1: e2' = sigma2 e2
    sigma3: float  # +1 or -1: the prismatic axis is sigma3 n
    beta: float  # rad: q2 = sigma2 q2_file + beta

    @property
    def canonical(self) -> bool:
        """Whether the file's joint coordinates are already those of the universal frame."""
        return self.sigma2 == 1.0 and self.sigma3 == 1.0 and self.beta == 0.0


def _motion_axis(model: pin.Model, data: pin.Data, joint: int) -> tuple[str, np.ndarray]:
    """``("revolute" | "prismatic" | "other", world direction)`` of a joint at the configuration
    ``data`` holds (its motion subspace from :func:`pin.getJointJacobian`, ``LOCAL``)."""
    if model.joints[joint].nq != 1 or model.joints[joint].nv != 1:
        return "other", np.zeros(3)
    column = pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL)[:, model.idx_vs[joint]]
    linear, angular = column[:3], column[3:]
    rotation = data.oMi[joint].rotation
    if np.linalg.norm(linear) < 1e-12 and np.linalg.norm(angular) > 0.0:
        return "revolute", rotation @ angular / np.linalg.norm(angular)
    if np.linalg.norm(angular) < 1e-12 and np.linalg.norm(linear) > 0.0:
        return "prismatic", rotation @ linear / np.linalg.norm(linear)
    return "other", np.zeros(3)


def _kind_text(model: pin.Model, joint: int, kind: str) -> str:
    return f"{model.names[joint]} ({kind if kind != 'other' else model.joints[joint].shortname()})"


def recognise_leg(model: pin.Model, data: pin.Data, frame_leg: int, where: str) -> LegGeometry:
    """The geometry of the leg ending in frame ``frame_leg``; ``data`` holds the zero
    configuration's joint Jacobians and frame placements.

    Raises
    ------
    ModelError
        One line naming the joint and what a 6-UPS leg needs: the chain base -> revolute ->
        revolute -> prismatic -> frame, orthogonal and intersecting universal axes, a
        prismatic axis along the leg.
    """
    pris = model.frames[frame_leg].parentJoint
    u2 = model.parents[pris] if pris > 0 else 0
    u1 = model.parents[u2] if u2 > 0 else 0
    chain = [j for j in (u1, u2, pris) if j > 0]
    kinds = [_motion_axis(model, data, j) for j in chain]
    if len(chain) != 3 or [k for k, _ in kinds] != ["revolute", "revolute", "prismatic"] \
            or model.parents[u1] != 0:
        found = " -> ".join(_kind_text(model, j, k) for j, (k, _) in zip(chain, kinds))
        start = "base" if len(chain) == 3 and model.parents[u1] == 0 else "..."
        raise ModelError(f"{where}: a 6-UPS leg is base -> revolute -> revolute -> prismatic -> "
                         f"{model.frames[frame_leg].name}, found {start} -> {found or 'nothing'}")
    (_, e1), (_, e2), (_, axis3) = kinds
    names = f"joints {model.names[u1]} and {model.names[u2]}"
    cosine = float(e1 @ e2)
    if abs(cosine) > AXIS_TOLERANCE:
        raise ModelError(f"{where}: {names}: the universal axes are not orthogonal "
                         f"({np.degrees(np.arccos(np.clip(cosine, -1, 1))):.6g} deg apart)")
    p1, p2 = data.oMi[u1].translation, data.oMi[u2].translation
    normal = np.cross(e1, e2)
    gap = float(abs((p2 - p1) @ normal) / np.linalg.norm(normal))
    if gap > CENTRE_TOLERANCE:
        raise ModelError(f"{where}: {names}: the universal axes do not intersect "
                         f"({gap:.3e} m apart)")
    # the closest points of the two lines (orthogonal: t1 = (p2 - p1) . e1 - cos t2, ...)
    w = p2 - p1
    t1 = (w @ e1 - cosine * (w @ e2)) / (1.0 - cosine**2)
    centre = p1 + t1 * e1
    tip = data.oMf[frame_leg].translation
    length = float(np.linalg.norm(tip - centre))
    frame_name = model.frames[frame_leg].name
    if length < CENTRE_TOLERANCE:
        raise ModelError(f"{where}: frame {frame_name} is at the universal centre of "
                         f"{names} (a leg of zero length)")
    n = (tip - centre) / length
    sine = float(np.linalg.norm(np.cross(axis3, n)))
    if sine > AXIS_TOLERANCE:
        raise ModelError(f"{where}: joint {model.names[pris]}: the prismatic axis is not along "
                         f"the leg ({np.degrees(np.arcsin(min(sine, 1.0))):.6g} deg off the line "
                         f"from the universal centre to {frame_name})")
    if abs(n @ e2) > AXIS_TOLERANCE:
        raise ModelError(f"{where}: joint {model.names[pris]}: the leg is not orthogonal to the "
                         f"second universal axis ({model.names[u2]}) at the zero configuration")
    along = float(n @ normal)
    if abs(along) < AXIS_TOLERANCE:
        raise ModelError(f"{where}: joint {model.names[pris]}: the leg lies along the first "
                         f"universal axis ({model.names[u1]}) at the zero configuration (singular)")
    sigma2 = 1.0 if along > 0.0 else -1.0
    e2s = sigma2 * e2
    e3 = np.cross(e1, e2s)
    frame = np.column_stack([e1, e2s, e3])
    beta = float(np.arctan2(n @ e1, n @ e3))
    sigma3 = 1.0 if axis3 @ n > 0.0 else -1.0
    return LegGeometry(u1, u2, pris, centre, frame, length, sigma2, sigma3, beta)


def is_written_in_universal_frames(model: pin.Model, leg: LegGeometry, frame_leg: int) -> bool:
    """Whether a leg's joints are already ``RX -> RY (same origin) -> PZ`` with the closure
    frame on the prismatic z axis (the frames :func:`express_in_universal_frames` gives)."""
    kinds = [model.joints[j].shortname() for j in (leg.u1, leg.u2, leg.prismatic)]

    def z_translation(placement: pin.SE3, rotation_free: bool = False) -> bool:
        return ((rotation_free or np.allclose(placement.rotation, np.eye(3), atol=1e-12))
                and abs(placement.translation[0]) < 1e-12 and abs(placement.translation[1]) < 1e-12)

    return (kinds == ["JointModelRX", "JointModelRY", "JointModelPZ"]
            and np.allclose(model.jointPlacements[leg.u2].homogeneous, np.eye(4), atol=1e-12)
            and z_translation(model.jointPlacements[leg.prismatic])
            and z_translation(model.frames[frame_leg].placement, rotation_free=True))


def _ry(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _joint(kind, joint: int, model: pin.Model):
    jm = kind()
    jm.setIndexes(joint, model.idx_qs[joint], model.idx_vs[joint])
    return jm


def express_in_universal_frames(model: pin.Model, data: pin.Data, legs: list[LegGeometry]) -> pin.Model:
    """A copy of ``model`` whose legs have the joint frames of their universal frame (module
    docstring); ``data`` holds the zero configuration of ``model``."""
    out = pin.Model(model)
    for g in legs:
        rot = g.frame @ _ry(g.beta)  # the lower and upper legs' frames at the zero configuration
        new_body = {g.u1: pin.SE3(g.frame, g.centre), g.u2: pin.SE3(rot, g.centre),
                    g.prismatic: pin.SE3(rot, g.centre + g.length * rot[:, 2])}
        change = {j: new_body[j].inverse() * data.oMi[j] for j in new_body}  # old = new * change
        out.joints[g.u1] = _joint(pin.JointModelRX, g.u1, out)
        out.joints[g.u2] = _joint(pin.JointModelRY, g.u2, out)
        out.joints[g.prismatic] = _joint(pin.JointModelPZ, g.prismatic, out)
        out.jointPlacements[g.u1] = data.oMi[model.parents[g.u1]].inverse() * new_body[g.u1]
        out.jointPlacements[g.u2] = pin.SE3.Identity()
        out.jointPlacements[g.prismatic] = pin.SE3(np.eye(3), np.array([0.0, 0.0, g.length]))
        for j, c in change.items():
            out.inertias[j] = c.act(model.inertias[j])
        for f, frame in enumerate(model.frames):
            if frame.parentJoint in change:
                moved = out.frames[f]
                moved.placement = change[frame.parentJoint] * frame.placement
                out.frames[f] = moved
        for j in range(1, model.njoints):
            if model.parents[j] in change and j not in change:
                out.jointPlacements[j] = change[model.parents[j]] * model.jointPlacements[j]
        # the limits in the new coordinates
        for j, scale, shift in ((g.u2, g.sigma2, g.beta), (g.prismatic, g.sigma3, 0.0)):
            i = model.idx_qs[j]
            ends = sorted([scale * model.lowerPositionLimit[i] + shift,
                           scale * model.upperPositionLimit[i] + shift])
            out.lowerPositionLimit[i], out.upperPositionLimit[i] = ends
    return out
