"""An MJCF description written from a loaded Pinocchio model, for the MuJoCo benchmark.

The tree is walked joint by joint: each Pinocchio joint becomes a MuJoCo body placed at the
joint's placement in its parent, carrying the joint (``hinge`` for a revolute joint,
``slide`` for a prismatic one, ``freejoint`` for the free flyer, the axis read from the
joint model) and the joint's inertia (mass, centre of mass, rotational inertia about it).
A massless body whose only child sits at its origin with the same orientation (the cross
link of a universal joint) is merged into that child: MuJoCo refuses a moving body without
mass, and two joints in one body compose in order, as the chain does. Each loop closure
becomes a ``connect`` equality between two sites placed at the closure's placements in its
two joints' bodies; each actuated joint a ``motor`` of gear 1; a site ``tip`` marks the
tip frame. Joint limits are left out (the project's dynamics ignore them as well).

Only what the benchmark needs: not part of the package, no run-time dependency on MuJoCo.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

REVOLUTE = {"JointModelRX": (1, 0, 0), "JointModelRY": (0, 1, 0), "JointModelRZ": (0, 0, 1)}
PRISMATIC = {"JointModelPX": (1, 0, 0), "JointModelPY": (0, 1, 0), "JointModelPZ": (0, 0, 1)}


def _vec(v) -> str:
    return " ".join(f"{float(a):.17g}" for a in np.asarray(v).ravel())


def _quat(R: np.ndarray) -> str:
    q = pin.Quaternion(R)  # x y z w
    return _vec([q.w, q.x, q.y, q.z])


def _axis(joint) -> tuple[str, tuple]:
    """MuJoCo joint type and axis of a Pinocchio joint model."""
    name = joint.shortname()
    if name in REVOLUTE:
        return "hinge", REVOLUTE[name]
    if name in PRISMATIC:
        return "slide", PRISMATIC[name]
    if name == "JointModelRevoluteUnaligned":
        return "hinge", tuple(joint.extract().axis)
    if name == "JointModelPrismaticUnaligned":
        return "slide", tuple(joint.extract().axis)
    if name == "JointModelFreeFlyer":
        return "free", ()
    raise ValueError(f"joint type {name} has no MJCF counterpart here")


def mjcf_text(sm, integrator: str = "RK4", timestep: float = 1e-3, solref=None, solimp=None,
              refsafe: bool = True) -> str:
    """The MJCF text of the loaded model ``sm`` (a :class:`stewart_pin.StewartModel`).

    ``solref`` / ``solimp`` (sequences) set the closures' constraint softness (MuJoCo's
    defaults when None); ``refsafe=False`` lets ``solref`` go below two time steps.
    """
    m = sm.model
    children: dict[int, list[int]] = {j: [] for j in range(m.njoints)}
    for j in range(1, m.njoints):
        children[m.parents[j]].append(j)
    merged: dict[int, list[int]] = {}  # body joint -> joints folded into it (in chain order)
    skip = set()
    for j in range(1, m.njoints):
        kids = children[j]
        if m.inertias[j].mass == 0.0 and len(kids) == 1:
            c = kids[0]
            pl = m.jointPlacements[c]
            if np.allclose(pl.translation, 0.0) and np.allclose(pl.rotation, np.eye(3)):
                skip.add(j)
                merged[c] = merged.pop(j, [j]) + [c]
    sites: dict[int, list[str]] = {j: [] for j in range(m.njoints)}
    equalities = []
    for k, cm in enumerate(sm.constraints):
        for side, (jid, pl) in enumerate(((cm.joint1_id, cm.joint1_placement),
                                          (cm.joint2_id, cm.joint2_placement))):
            sites[jid].append(f'<site name="c{k}_{side}" pos="{_vec(pl.translation)}"/>')
        equalities.append(f'<connect site1="c{k}_0" site2="c{k}_1"'
                          + (f' solref="{_vec(solref)}"' if solref is not None else "")
                          + (f' solimp="{_vec(solimp)}"' if solimp is not None else "") + "/>")
    tip = m.frames[sm.tip_frame]
    sites[tip.parentJoint].append(f'<site name="tip" pos="{_vec(tip.placement.translation)}"/>')
    actuated = {m.joints[j].idx_v: j for j in range(1, m.njoints)}
    motors = [f'<motor name="a{k}" joint="j{actuated[int(i)]}" gear="1"/>'
              for k, i in enumerate(sm.actuated_v)]

    def body(j: int, indent: str) -> list[str]:
        chain = merged.get(j, [j])
        first = chain[0]
        pl = m.jointPlacements[first]
        lines = [f'{indent}<body name="b{j}" pos="{_vec(pl.translation)}" quat="{_quat(pl.rotation)}">']
        for jj in chain:
            kind, axis = _axis(m.joints[jj])
            if kind == "free":
                lines.append(f'{indent}  <freejoint name="j{jj}"/>')
            else:
                lines.append(f'{indent}  <joint name="j{jj}" type="{kind}" axis="{_vec(axis)}" limited="false"/>')
        inertia = m.inertias[j]
        if inertia.mass > 0.0:
            inertia_matrix = inertia.inertia
            full = [inertia_matrix[0, 0], inertia_matrix[1, 1], inertia_matrix[2, 2],
                    inertia_matrix[0, 1], inertia_matrix[0, 2], inertia_matrix[1, 2]]
            lines.append(f'{indent}  <inertial pos="{_vec(inertia.lever)}" mass="{inertia.mass:.17g}" '
                         f'fullinertia="{_vec(full)}"/>')
        for jj in chain:
            lines += [f"{indent}  {s}" for s in sites[jj]]
        for c in children[j]:
            lines += top(c, indent + "  ")
        lines.append(f"{indent}</body>")
        return lines

    def top(j: int, indent: str) -> list[str]:
        return body(j, indent) if j not in skip else [x for c in children[j] for x in top(c, indent)]

    world = [x for j in children[0] for x in top(j, "    ")]
    flag = '\n    <flag refsafe="disable"/>' if not refsafe else ""
    g = m.gravity.linear
    return "\n".join([
        '<mujoco model="stewart-pin">',
        f'  <option timestep="{timestep:.17g}" integrator="{integrator}" gravity="{_vec(g)}">{flag}',
        "  </option>",
        "  <worldbody>", *world, "  </worldbody>",
        "  <equality>", *[f"    {e}" for e in equalities], "  </equality>",
        "  <actuator>", *[f"    {a}" for a in motors], "  </actuator>",
        "</mujoco>", ""])


def qpos_from_pinocchio(sm, mj_model, q: np.ndarray) -> np.ndarray:
    """MuJoCo ``qpos`` of the Pinocchio configuration ``q`` (free flyer: world pose, w x y z)."""
    import mujoco

    m = sm.model
    qpos = np.zeros(mj_model.nq)
    for j in range(1, m.njoints):
        jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, f"j{j}")
        adr = mj_model.jnt_qposadr[jid]
        iq = m.idx_qs[j]
        if m.joints[j].shortname() == "JointModelFreeFlyer":
            pose = m.jointPlacements[j] * pin.XYZQUATToSE3(q[iq:iq + 7])
            quat = pin.Quaternion(pose.rotation)
            qpos[adr:adr + 7] = np.r_[pose.translation, quat.w, quat.x, quat.y, quat.z]
        else:
            qpos[adr] = q[iq]
    return qpos
