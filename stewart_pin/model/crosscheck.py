"""Cross-check of two independent URDF parsers: Pinocchio and yourdfpy.

:func:`compare_parsers` reads one URDF file with ``pin.buildModelFromUrdf`` and with
``yourdfpy.URDF.load`` and checks that both see the same robot:

* the same links and joints, with the same joint types and parent/child links
  (Pinocchio turns fixed joints into frames and merges their child links into the body
  of the supporting joint; the frames keep the names, so every link is compared);
* the same mass for every link;
* the same world pose of every link at random configurations.

How a configuration is mapped into the two parsers:

* a revolute or prismatic joint is drawn within its limits, a continuous joint (or a
  joint without limits) in [-pi, pi]; Pinocchio stores a continuous joint as
  ``[cos, sin]``;
* a floating joint gets a random position in [-1, 1]^3 and a uniformly random
  orientation. Pinocchio's free flyer takes ``q = [x y z qx qy qz qw]``. yourdfpy 0.0.60
  counts six DoF for a floating joint but gives it only three configuration indices
  and ignores its value in forward kinematics (the child stays at the joint origin),
  so the child pose ``origin @ [R p]`` is written into yourdfpy's scene graph directly,
  with the rotation computed from the quaternion by ``trimesh.transformations``, not by
  Pinocchio;
* a mimic joint is not drawn: both parsers derive it from the joint it mimics. The
  Pinocchio model must therefore be built with ``mimic=True`` (as :func:`compare_parsers`
  does); a mimic joint that Pinocchio models as an independent joint is reported as a
  structural difference. A robot with both a floating and a mimic joint is rejected,
  because yourdfpy reads the mimicked value at the joint's index instead of its
  configuration index, which is wrong once a floating joint precedes it;
* a planar joint is held at its zero configuration (yourdfpy ignores its value too).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import trimesh.transformations as tra
import yourdfpy

from stewart_pin.errors import ModelError

EXAMPLE_ROBOTS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
}
"""Robots of ``example-robot-data`` (written by others) that the cross-check is run on."""


def example_robot_urdf(name: str) -> Path:
    """The URDF of an ``example-robot-data`` robot (:data:`EXAMPLE_ROBOTS`, or a path
    relative to its ``robots/`` folder).

    Since example-robot-data 4.4 its Python loaders live in another distribution, so the
    file is found in this distribution's file list.
    """
    from importlib.metadata import PackageNotFoundError, distribution

    relative = EXAMPLE_ROBOTS.get(name, name)
    try:
        dist = distribution("example-robot-data")
    except PackageNotFoundError:
        raise ModelError("example-robot-data is not installed") from None
    matches = [f for f in dist.files or () if str(f).endswith(f"robots/{relative}")]
    if len(matches) != 1:
        raise ModelError(f"example-robot-data has no robot {name!r} "
                         f"(known: {', '.join(sorted(EXAMPLE_ROBOTS))})")
    return Path(str(dist.locate_file(matches[0])))


MASS_TOLERANCE = 1e-9
"""Largest difference (kg) between the two parsers' mass of a link."""

_PIN_TYPES = {
    **dict.fromkeys(["RX", "RY", "RZ", "RevoluteUnaligned"], "revolute"),
    **dict.fromkeys(["RUBX", "RUBY", "RUBZ", "RevoluteUnboundedUnaligned"], "continuous"),
    **dict.fromkeys(["PX", "PY", "PZ", "PrismaticUnaligned"], "prismatic"),
    "FreeFlyer": "floating",
    "Planar": "planar",
}
"""URDF joint type of each Pinocchio joint model (short name without ``JointModel``)."""


@dataclass
class CrossCheckReport:
    """Largest disagreement between Pinocchio and yourdfpy on one URDF file.

    Attributes
    ----------
    urdf : str
        Path of the URDF file (empty when the models were given directly).
    n_links : int
        Number of links compared (all of them, including links on fixed joints).
    n_joints : int
        Number of non-fixed joints (mimic joints included).
    n_configurations : int
        Number of random configurations at which the link poses were compared.
    max_position_error : float
        Largest distance (m) between the two world positions of a link.
    max_rotation_error : float
        Largest angle (rad) of ``R_pin^T R_yourdfpy`` for a link.
    max_mass_error : float
        Largest difference (kg) between the two masses of a link.
    worst_link : str
        Link with the largest pose error (position in m and angle in rad weighted
        alike).
    """

    urdf: str
    n_links: int
    n_joints: int
    n_configurations: int
    max_position_error: float
    max_rotation_error: float
    max_mass_error: float
    worst_link: str

    def ok(self, tol: float = 1e-9) -> bool:
        """Whether every error is at most `tol` (m, rad and kg)."""
        return max(self.max_position_error, self.max_rotation_error,
                   self.max_mass_error) <= tol


@dataclass(frozen=True)
class _Joint:
    """One URDF joint as a parser sees it."""

    type: str
    parent: str
    child: str
    mimic: tuple[str, float, float] | None  # (mimicked joint, multiplier, offset)


@dataclass(frozen=True)
class _Tree:
    """The structure and masses of a robot as a parser sees it."""

    root: str
    joints: dict[str, _Joint]
    masses: dict[str, float]  # by link name


def compare_parsers(urdf_path: str | Path, n_configurations: int = 20, seed: int = 0,
                    mesh_dir: str | Path | None = None) -> CrossCheckReport:
    """Read a URDF file with Pinocchio and with yourdfpy and compare the two models.

    Parameters
    ----------
    urdf_path : str or Path
        The URDF file.
    n_configurations : int, optional
        Number of random configurations at which the link poses are compared.
    seed : int, optional
        Seed of the random configurations.
    mesh_dir : str or Path, optional
        Root directory of relative mesh paths, passed to yourdfpy. No mesh is loaded,
        so the meshes need not exist.

    Returns
    -------
    CrossCheckReport
        The largest disagreements; see :meth:`CrossCheckReport.ok`.

    Raises
    ------
    ModelError
        If a parser cannot read the file, or the parsers disagree on the structure
        (links, joints, types, parent/child, mimic relations) or on a link mass.
    """
    path = Path(urdf_path)
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    try:
        pin_model = pin.buildModelFromUrdf(str(path), mimic=True)
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"Pinocchio cannot read {path}: {exc}") from exc
    kwargs = {} if mesh_dir is None else {"mesh_dir": str(mesh_dir)}
    try:
        robot = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False,
                                   load_collision_meshes=False, **kwargs)
    except Exception as exc:  # yourdfpy raises anything from lxml to KeyError
        raise ModelError(f"yourdfpy cannot read {path}: {exc}") from exc
    return compare_models(pin_model, robot, n_configurations, seed, urdf=str(path))


def compare_models(pin_model: pin.Model, robot: yourdfpy.URDF, n_configurations: int = 20,
                   seed: int = 0, urdf: str = "") -> CrossCheckReport:
    """Compare a Pinocchio model with a yourdfpy model of (supposedly) the same URDF.

    Parameters
    ----------
    pin_model : pinocchio.Model
        Model from ``pin.buildModelFromUrdf(..., mimic=True)``, without a root joint.
    robot : yourdfpy.URDF
        Model loaded with ``build_scene_graph=True``. Its configuration is changed.
    n_configurations : int, optional
        Number of random configurations at which the link poses are compared.
    seed : int, optional
        Seed of the random configurations.
    urdf : str, optional
        Name of the file, copied into the report.

    Returns
    -------
    CrossCheckReport
        The largest disagreements.

    Raises
    ------
    ModelError
        If the two models differ in structure or in a link mass.
    """
    pin_tree, ydf_tree = _pin_tree(pin_model), _yourdfpy_tree(robot)
    _check_structure(pin_tree, ydf_tree)
    mass_error = max(abs(pin_tree.masses[name] - mass) for name, mass in ydf_tree.masses.items())
    joints = ydf_tree.joints.values()
    mimics = [name for name, j in ydf_tree.joints.items() if j.mimic]
    if mimics and any(j.type == "floating" for j in joints):
        raise ModelError(f"joint '{mimics[0]}' is a mimic joint in a robot with a floating "
                         "joint, which yourdfpy evaluates wrongly")

    frame_ids = {f.name: i for i, f in enumerate(pin_model.frames) if f.type == pin.FrameType.BODY}
    data = pin_model.createData()
    rng = np.random.default_rng(seed)
    errors = dict.fromkeys(frame_ids, (0.0, 0.0))  # link -> (position, rotation) error
    for _ in range(n_configurations):
        values = _random_configuration(robot, rng)
        pin.framesForwardKinematics(pin_model, data, _pin_configuration(pin_model, values))
        _set_yourdfpy_configuration(robot, values)
        for name, fid in frame_ids.items():
            pose = robot.get_transform(frame_to=name)
            error = _pose_error(data.oMf[fid], pose)
            errors[name] = tuple(np.maximum(errors[name], error))

    worst = max(errors, key=lambda name: max(errors[name]))
    return CrossCheckReport(
        urdf=urdf,
        n_links=len(frame_ids),
        n_joints=sum(j.type != "fixed" for j in joints),
        n_configurations=n_configurations,
        max_position_error=float(max(e[0] for e in errors.values())),
        max_rotation_error=float(max(e[1] for e in errors.values())),
        max_mass_error=float(mass_error),
        worst_link=worst,
    )


def _pin_joint_type(jmodel) -> str:
    """URDF type of a Pinocchio joint model (that of the mimicking joint for a mimic)."""
    name = jmodel.shortname()
    if name == "JointModelMimic":  # the wrapped type is only shown by the printout
        match = re.search(r"Mimicking joint type: JointModel(\w+)", str(jmodel.extract()))
        name = "JointModel" + match.group(1) if match else name
    short = name.removeprefix("JointModel")
    return _PIN_TYPES.get(short, short)


def _pin_tree(model: pin.Model) -> _Tree:
    """Links, joints and link masses of a Pinocchio model, rebuilt from its frames.

    A joint frame (``JOINT`` or ``FIXED_JOINT``) has the body frame of its parent link
    as parent frame and is the parent frame of the body frame of its child link.
    Pinocchio keeps the inertia of a link on a fixed joint (and of the root link) on
    its body or fixed-joint frame and adds it to the body of the supporting joint; the
    child link of a movable joint has what is left of that body.
    """
    frames = model.frames
    children = {f.parentFrame: f.name for f in frames if f.type == pin.FrameType.BODY}
    mimics = {int(b): int(a) for a, b in zip(model.mimicked_joints, model.mimicking_joints)}
    merged = np.zeros(model.njoints)
    for frame in frames:
        merged[frame.parentJoint] += frame.inertia.mass

    joints, masses, root = {}, {}, ""
    for i, frame in enumerate(frames):
        parent = frames[frame.parentFrame]
        if frame.type == pin.FrameType.BODY:
            if frame.parentFrame == 0:
                root = frame.name
            if parent.type == pin.FrameType.JOINT:
                joint = frame.parentJoint
                masses[frame.name] = model.inertias[joint].mass - merged[joint]
            else:
                masses[frame.name] = frame.inertia.mass + parent.inertia.mass
        elif i > 0 and frame.type in (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT):
            mimic = None
            if frame.type == pin.FrameType.FIXED_JOINT:
                jtype = "fixed"
            else:
                jmodel = model.joints[frame.parentJoint]
                jtype = _pin_joint_type(jmodel)
                if frame.parentJoint in mimics:
                    m = jmodel.extract()
                    mimic = (model.names[mimics[frame.parentJoint]], m.scaling, m.offset)
            joints[frame.name] = _Joint(jtype, parent.name, children.get(i, ""), mimic)
    return _Tree(root, joints, masses)


def _yourdfpy_tree(robot: yourdfpy.URDF) -> _Tree:
    """Links, joints and link masses of a yourdfpy model."""
    joints = {
        j.name: _Joint(j.type, j.parent, j.child,
                       None if j.mimic is None
                       else (j.mimic.joint, j.mimic.multiplier, j.mimic.offset))
        for j in robot.robot.joints
    }
    masses = {link.name: 0.0 if link.inertial is None or link.inertial.mass is None
              else float(link.inertial.mass) for link in robot.robot.links}
    return _Tree(robot.base_link, joints, masses)


def _check_structure(pin_tree: _Tree, ydf_tree: _Tree) -> None:
    """Raise :class:`ModelError` naming the first link or joint the trees differ on."""
    for what, a, b in (("links", pin_tree.masses, ydf_tree.masses),
                       ("joints", pin_tree.joints, ydf_tree.joints)):
        only_pin, only_ydf = sorted(a.keys() - b.keys()), sorted(b.keys() - a.keys())
        if only_pin or only_ydf:
            raise ModelError(f"{what} differ: only in Pinocchio {only_pin}, "
                             f"only in yourdfpy {only_ydf}")
    if pin_tree.root != ydf_tree.root:
        raise ModelError(f"root link differs: '{pin_tree.root}' (Pinocchio) "
                         f"vs '{ydf_tree.root}' (yourdfpy)")
    for name, pj in pin_tree.joints.items():
        yj = ydf_tree.joints[name]
        for field in ("type", "parent", "child"):
            if getattr(pj, field) != getattr(yj, field):
                raise ModelError(f"joint '{name}' {field} differs: '{getattr(pj, field)}' "
                                 f"(Pinocchio) vs '{getattr(yj, field)}' (yourdfpy)")
        pm, ym = pj.mimic, yj.mimic
        if (pm is None) != (ym is None) or (
                pm is not None and ym is not None
                and (pm[0] != ym[0] or not np.allclose(pm[1:], ym[1:], rtol=0, atol=1e-12))):
            raise ModelError(f"joint '{name}' mimic differs: {pj.mimic} (Pinocchio) "
                             f"vs {yj.mimic} (yourdfpy); build Pinocchio with mimic=True")
    for name, mass in pin_tree.masses.items():
        if abs(mass - ydf_tree.masses[name]) > MASS_TOLERANCE:
            raise ModelError(f"link '{name}' mass differs: {mass} kg (Pinocchio) "
                             f"vs {ydf_tree.masses[name]} kg (yourdfpy)")


def _random_configuration(robot: yourdfpy.URDF, rng: np.random.Generator) -> dict:
    """Random value of every independent joint, by name.

    A 1-DoF joint gets a float; a floating joint gets ``(p, quat_xyzw)``.
    """
    values: dict[str, object] = {}
    for joint in robot.robot.joints:
        if joint.mimic is not None or joint.type in ("fixed", "planar"):
            continue
        if joint.type == "floating":
            quat = rng.normal(size=4)
            values[joint.name] = (rng.uniform(-1.0, 1.0, 3), quat / np.linalg.norm(quat))
            continue
        lower, upper = -np.pi, np.pi
        limit = joint.limit
        if (joint.type in ("revolute", "prismatic") and limit is not None
                and limit.lower is not None and limit.upper is not None):
            lower, upper = limit.lower, limit.upper
        values[joint.name] = float(rng.uniform(lower, upper))
    return values


def _pin_configuration(model: pin.Model, values: dict) -> np.ndarray:
    """Pinocchio configuration vector of the joint values of :func:`_random_configuration`."""
    q = pin.neutral(model)
    for name, value in values.items():
        jmodel = model.joints[model.getJointId(name)]
        i = jmodel.idx_q
        if isinstance(value, tuple):  # free flyer: [x y z qx qy qz qw]
            q[i:i + 7] = np.concatenate(value)
        elif jmodel.nq == 2:  # unbounded revolute: [cos, sin]
            q[i:i + 2] = np.cos(value), np.sin(value)
        else:
            q[i] = value
    return q


def _set_yourdfpy_configuration(robot: yourdfpy.URDF, values: dict) -> None:
    """Give yourdfpy the joint values; floating joints go straight into its scene graph."""
    robot.update_cfg({name: v for name, v in values.items() if not isinstance(v, tuple)})
    for name, value in values.items():
        if isinstance(value, tuple):
            joint = robot.joint_map[name]
            position, (x, y, z, w) = value
            motion = tra.quaternion_matrix([w, x, y, z])
            motion[:3, 3] = position
            origin = np.eye(4) if joint.origin is None else joint.origin
            robot.scene.graph.update(frame_from=joint.parent, frame_to=joint.child,
                                     matrix=origin @ motion)


def _pose_error(pin_pose: pin.SE3, pose: np.ndarray) -> tuple[float, float]:
    """Distance (m) and angle (rad) between a Pinocchio pose and a 4x4 matrix."""
    position = float(np.linalg.norm(pin_pose.translation - pose[:3, 3]))
    r = pin_pose.rotation.T @ pose[:3, :3]
    sin = 0.5 * np.linalg.norm([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    cos = 0.5 * (np.trace(r) - 1.0)
    return position, float(np.arctan2(sin, cos))
