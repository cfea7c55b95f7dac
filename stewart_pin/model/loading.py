"""Loading the closed-chain model: URDF + closure sidecar -> Pinocchio model and loop constraints.

:func:`load_model` reads the URDF with Pinocchio (the floating joint becomes a free flyer)
and the YAML sidecar that lists the spherical loop closures, builds one
``pin.RigidConstraintModel`` (``CONTACT_3D``, ``LOCAL``) per closure, and checks that the
tree has the 6-UPS structure the closed-form kinematics relies on: for every closure, the
leg-side frame ends a leg base -> revolute -> revolute -> prismatic whose universal axes
intersect at right angles and whose prismatic axis runs along the leg, in any convention
(:mod:`stewart_pin.model.legs`), and the platform-side frame hangs on the free flyer.

:func:`apply_parameters` gives the model a controller believes in: it copies a loaded
model and replaces the mass properties and the anchor geometry with those of a
:class:`~stewart_pin.model.parameters.StewartParameters` (for example the Table 1 estimates),
without writing any file.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import cast

import numpy as np
import pinocchio as pin
import yaml

from stewart_pin.data_files import shipped_path
from stewart_pin.errors import ModelError
from stewart_pin.model.geometry import (
    TIP_FRAME,
    anchors,
    lower_leg_inertia,
    nominal_legs,
    platform_inertia,
    sidecar_path_for,
    universal_frame,
    upper_leg_inertia,
    written_from,
)
from stewart_pin.model.legs import (
    LegGeometry,
    express_in_universal_frames,
    is_written_in_universal_frames,
    recognise_leg,
)
from stewart_pin.model.parameters import N_LEGS, StewartParameters

CLOSURE_TOLERANCE = 1e-9
"""Largest closure residual (m) accepted at the zero (nominal) configuration."""


@dataclass(frozen=True)
class Leg:
    """Indices of one leg's joints in the Pinocchio model."""

    name: str
    u1: int  # joint id of the first universal revolute (x)
    u2: int  # joint id of the second universal revolute (y)
    prismatic: int  # joint id of the actuated prismatic joint (z)
    frame_leg: int  # frame id of the closure frame on the upper leg
    frame_platform: int  # frame id of the closure frame on the platform


@dataclass
class StewartModel:
    """A loaded closed-chain manipulator: Pinocchio model, closures and leg structure.

    ``parameters`` is the :class:`~stewart_pin.model.parameters.StewartParameters` the model
    is made of, where that is known: those given to :func:`apply_parameters` (or to
    :func:`load_model`), or those a URDF written by this tool carries in its header
    (:func:`stewart_pin.model.geometry.written_from`: the file is exactly what the writer
    makes from them). It is None for a URDF from elsewhere or one edited by hand: the
    model is then only what the file says, and its gravity 9.81 m/s^2 along -z (a URDF
    holds no gravity; with known parameters, theirs).

    ``home`` is the tip pose ``[x, y, z, rx, ry, rz]`` (m, rad; rotation relative to the
    tip's orientation at the zero configuration) a study puts the desired pose ``x0`` of
    Eq. 4 at (``[plant] home``); None: the tip pose at the zero configuration, where the
    project's URDFs close (:attr:`stewart_pin.model.kinematics.Kinematics.x0`).
    """

    model: pin.Model
    constraints: list  # of pin.RigidConstraintModel, one per closure
    closure_names: list[str]
    legs: list[Leg]
    platform_joint: int
    tip_frame: int
    urdf_path: Path | None = None
    sidecar_path: Path | None = None
    parameters: StewartParameters | None = field(default=None, compare=False)
    home: np.ndarray | None = field(default=None, compare=False)

    @property
    def actuated_v(self) -> np.ndarray:
        """Velocity indices of the six prismatic joints (where leg forces enter)."""
        return np.array([self.model.idx_vs[leg.prismatic] for leg in self.legs])

    def total_mass(self) -> float:
        """Sum of all body masses (kg)."""
        return float(sum(i.mass for i in self.model.inertias))

    def __repr__(self) -> str:
        """One line: the file, the dimensions, the mass and whether the parameters are known."""
        known = "known" if self.parameters is not None else "None"
        return (f"StewartModel(urdf_path={str(self.urdf_path)!r}, nq={self.model.nq}, nv={self.model.nv}, "
                f"closures={len(self.constraints)}, total_mass={self.total_mass():.6g} kg, "
                f"parameters={known}" + ("" if self.home is None else
                                         f", home=[{', '.join(f'{v:.6g}' for v in self.home)}]") + ")")


def default_urdf_path() -> Path:
    """The committed description shipped with the package (``urdf/stewart.urdf``)."""
    return shipped_path("urdf", "stewart.urdf")


def _check_urdf_file(path: Path) -> None:
    """Reject a missing, malformed or physically invalid URDF with a message naming it."""
    if not path.is_file():
        raise ModelError(f"{path}: URDF file not found")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ModelError(f"{path}: malformed URDF (XML error: {err})") from None
    if root.tag != "robot":
        raise ModelError(f"{path}: not a URDF (root element is <{root.tag}>, not <robot>)")
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = link.get("name")
        mass = inertial.find("mass")
        try:
            value = float(cast(str, mass.get("value"))) if mass is not None else None
        except (TypeError, ValueError):
            raise ModelError(f"{path}: link {name}: mass value is not a number") from None
        if value is None or not np.isfinite(value) or value <= 0.0:
            raise ModelError(f"{path}: link {name}: mass must be positive, got {value}")
        inertia = inertial.find("inertia")
        if inertia is None:
            raise ModelError(f"{path}: link {name}: <inertial> has no <inertia>")
        values = {}
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            try:
                values[key] = float(cast(str, inertia.get(key)))
            except (TypeError, ValueError):
                raise ModelError(f"{path}: link {name}: inertia {key} is not a number") from None
        _check_inertia(path, cast(str, name), values)


@contextlib.contextmanager
def _native_stderr():
    """Collect what native libraries write to file descriptor 2 meanwhile (a list of one str).

    Pinocchio's URDF parser (urdfdom) prints its diagnostics there, several lines each,
    before Pinocchio raises; :func:`load_model` folds them into its one error line.
    """
    captured: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    passing = False  # an exception goes through: show what was collected
    try:
        with tempfile.TemporaryFile() as tmp:
            os.dup2(tmp.fileno(), 2)
            try:
                yield captured
            except BaseException:
                passing = True
                raise
            finally:
                sys.stderr.flush()
                os.dup2(saved, 2)
                tmp.seek(0)
                captured.append(tmp.read().decode(errors="replace"))
                if passing:
                    sys.stderr.write(captured[0])
    finally:
        os.close(saved)


def _parser_diagnostics(text: str) -> str:
    """urdfdom's ``Error: ...`` lines, first sentence of each, joined on one line."""
    found = []
    for line in text.splitlines():
        match = re.match(r"\s*Error:\s*(.*\S)", line)
        if match:
            sentence = re.split(r"(?<=\.)\s", match.group(1), maxsplit=1)[0]
            if sentence not in found:
                found.append(sentence)
    return "; ".join(found)


def _build_tree(urdf_path: Path) -> pin.Model:
    """``pin.buildModelFromUrdf``, its parser's diagnostics folded into the error."""
    failure = None
    with _native_stderr() as captured:
        try:
            model = pin.buildModelFromUrdf(str(urdf_path))
        except (RuntimeError, ValueError) as err:
            failure = str(err).strip().splitlines()[0] if str(err).strip() else "parse error"
    if failure is None:
        sys.stderr.write(captured[0])  # warnings of a model that loaded: not ours to hide
        return model
    detail = _parser_diagnostics(captured[0])
    raise ModelError(f"{urdf_path}: Pinocchio cannot read it ({failure})"
                     + (f": {detail}" if detail else ""))


def _check_inertia(path: Path, link: str, v: dict) -> None:
    """A rotational inertia must be symmetric positive semi-definite with principal
    moments that satisfy the triangle inequality (``I1 + I2 >= I3``)."""
    inertia = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                        [v["ixz"], v["iyz"], v["izz"]]])
    moments = np.linalg.eigvalsh(inertia) if np.all(np.isfinite(inertia)) else np.array([np.nan] * 3)
    scale = max(1e-12, float(np.abs(moments).max()) if np.all(np.isfinite(moments)) else 1.0)
    if not np.all(np.isfinite(moments)) or moments[0] < -1e-12 * scale:
        raise ModelError(f"{path}: link {link}: inertia is not positive semi-definite "
                         f"(principal moments {np.array2string(moments, precision=4)})")
    if moments[0] + moments[1] < moments[2] - 1e-9 * scale:
        raise ModelError(f"{path}: link {link}: inertia violates the triangle inequality "
                         f"(principal moments {np.array2string(moments, precision=4)})")


def _read_sidecar(path: Path) -> dict:
    if not path.is_file():
        raise ModelError(f"{path}: closure sidecar file not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        first = str(err).splitlines()[0] if str(err) else "YAML error"
        raise ModelError(f"{path}: malformed closure sidecar ({first})") from None
    if not isinstance(data, dict) or not isinstance(data.get("closures"), list):
        raise ModelError(f"{path}: closure sidecar must have a 'closures' list")
    unknown = set(data) - {"urdf", "tip_frame", "closures"}
    if unknown:
        raise ModelError(f"{path}: unknown key {sorted(unknown)[0]!r} in closure sidecar")
    return data


def _frame_id(model: pin.Model, name, where: str) -> int:
    if not isinstance(name, str) or not model.existFrame(name):
        raise ModelError(f"{where}: unknown frame {name!r}")
    return model.getFrameId(name)


def _joint_kind(model: pin.Model, joint: int) -> str:
    return model.joints[joint].shortname()


def _zero_configuration(model: pin.Model) -> pin.Data:
    """Pinocchio's data at the zero configuration: joint and frame placements, joint Jacobians."""
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)
    pin.framesForwardKinematics(model, data, q0)
    return data


def _check_masses(model: pin.Model, where: Path) -> None:
    """Every moving subtree must carry mass (a massless one makes the dynamics singular)."""
    data = model.createData()
    pin.computeSubtreeMasses(model, data)
    for j in range(1, model.njoints):
        if not data.mass[j] > 0.0:
            raise ModelError(f"{where}: joint {model.names[j]}: the moving subtree has no mass")


def closure_constraints(model: pin.Model, legs: list[Leg], platform_joint: int) -> list:
    """One ``pin.RigidConstraintModel`` (``CONTACT_3D``, ``LOCAL``) per leg: its closure frame
    on the upper leg against its closure frame on the platform."""
    return [pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, leg.prismatic,
                                     model.frames[leg.frame_leg].placement, platform_joint,
                                     model.frames[leg.frame_platform].placement,
                                     pin.ReferenceFrame.LOCAL)
            for leg in legs]


def closure_residuals(sm: StewartModel, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
    """Distance (m) between the two frames of each closure at configuration ``q``."""
    data = data if data is not None else sm.model.createData()
    pin.framesForwardKinematics(sm.model, data, q)
    gap = np.array([data.oMf[leg.frame_leg].translation - data.oMf[leg.frame_platform].translation
                    for leg in sm.legs])
    return np.sqrt((gap * gap).sum(axis=1))


def load_model(urdf_path: str | Path | None = None, sidecar_path: str | Path | None = None,
               parameters: StewartParameters | None = None,
               home: np.ndarray | list | tuple | None = None) -> StewartModel:
    """Load the closed-chain manipulator from a URDF and its closure sidecar.

    The URDF may be written in any convention (:mod:`stewart_pin.model.legs`): each closure's
    first frame must end a 6-UPS leg, its second be on the floating platform. The legs are
    given the joint frames of their universal frames (a change of joint coordinates, the
    bodies unchanged); a leg already written that way (the project's own URDFs) is kept bit
    for bit.

    Parameters
    ----------
    urdf_path : path, optional
        The URDF; default: the committed ``urdf/stewart.urdf`` shipped with the package.
    sidecar_path : path, optional
        The closure list; default: ``NAME.closures.yaml`` beside ``NAME.urdf``.
    parameters : StewartParameters, optional
        If given, applied to the loaded model (see :func:`apply_parameters`).
    home : six numbers, optional
        The tip pose ``[x, y, z, rx, ry, rz]`` the study's defaults follow (``[plant] home``).
        Without it, the closures must close at the zero configuration, the home. With it,
        they need not: :func:`stewart_pin.model.source.check_home` checks them at the home.

    Raises
    ------
    ModelError
        One line: a missing or malformed file, a non-positive mass, a moving subtree without
        mass, an unknown frame, a closure that is not a 6-UPS leg (naming the joint and what
        was expected), not six closures, or (without ``home``) a closure that does not close
        at the zero configuration.
    """
    urdf_path = Path(urdf_path) if urdf_path is not None else default_urdf_path()
    sidecar_path = Path(sidecar_path) if sidecar_path is not None else sidecar_path_for(urdf_path)
    _check_urdf_file(urdf_path)
    side = _read_sidecar(sidecar_path)
    model = _build_tree(urdf_path)
    _check_masses(model, urdf_path)
    written = written_from(urdf_path.read_text(errors="replace"))  # None: not this tool's file
    gravity = written.gravity if written is not None else 9.81  # the URDF has no gravity
    model.gravity = pin.Motion(np.array([0.0, 0.0, -gravity, 0.0, 0.0, 0.0]))
    tip = _frame_id(model, side.get("tip_frame", TIP_FRAME), f"{sidecar_path}: tip_frame")
    zero = _zero_configuration(model)
    geometry: list[LegGeometry] = []
    frames: list[tuple[int, int]] = []
    names: list[str] = []
    platform_joint = None
    for i, entry in enumerate(side["closures"]):
        where = f"{sidecar_path}: closure {i + 1}"
        if not isinstance(entry, dict) or set(entry) != {"name", "type", "frame1", "frame2"}:
            raise ModelError(f"{where}: needs exactly the keys name, type, frame1, frame2")
        name = str(entry["name"])
        where = f"{sidecar_path}: closure {name}"
        if entry["type"] != "point3d":
            raise ModelError(f"{where}: unknown closure type {entry['type']!r} (only point3d)")
        f1 = _frame_id(model, entry["frame1"], f"{where}: frame1")
        f2 = _frame_id(model, entry["frame2"], f"{where}: frame2")
        leg = recognise_leg(model, zero, f1, f"{where}: frame1")
        for other, g in zip(names, geometry):
            if g.u1 == leg.u1:
                raise ModelError(f"{where}: frame1 is on the leg of closure {other} "
                                 f"(joint {model.names[leg.u1]})")
        pj = model.frames[f2].parentJoint
        if _joint_kind(model, pj) != "JointModelFreeFlyer":
            raise ModelError(f"{where}: frame2 must be on the floating platform")
        if platform_joint not in (None, pj):
            raise ModelError(f"{where}: frame2 is on a different body than the other closures")
        platform_joint = pj
        geometry.append(leg)
        frames.append((f1, f2))
        names.append(name)
    if len(geometry) != N_LEGS:
        raise ModelError(f"{sidecar_path}: expected {N_LEGS} closures (one per leg), "
                         f"found {len(geometry)}")
    if model.frames[tip].parentJoint != platform_joint:
        raise ModelError(f"{sidecar_path}: tip_frame must be on the platform")
    structural = {0, platform_joint} | {j for g in geometry for j in (g.u1, g.u2, g.prismatic)}
    extra = [j for j in range(1, model.njoints) if j not in structural]
    if extra:
        raise ModelError(f"{urdf_path}: joint {model.names[extra[0]]}: a moving joint outside the "
                         "six legs and the platform (a 6-UPS model has no other)")
    if home is None:
        gaps = [float(np.linalg.norm(zero.oMf[f1].translation - zero.oMf[f2].translation))
                for f1, f2 in frames]
        worst = int(np.argmax(gaps))
        if gaps[worst] > CLOSURE_TOLERANCE:
            raise ModelError(f"{urdf_path}: closure {names[worst]} does not close at the zero "
                             f"configuration (gap {gaps[worst]:.3e} m): give the home pose "
                             "([plant] home)")
    reexpress = [g for g, (f1, _) in zip(geometry, frames)
                 if not is_written_in_universal_frames(model, g, f1)]
    if reexpress:
        model = express_in_universal_frames(model, zero, reexpress)
    legs = [Leg(name, g.u1, g.u2, g.prismatic, f1, f2)
            for name, g, (f1, f2) in zip(names, geometry, frames)]
    constraints = closure_constraints(model, legs, cast(int, platform_joint))
    sm = StewartModel(model, constraints, names, legs, cast(int, platform_joint), tip,
                      urdf_path, sidecar_path, written,
                      home=None if home is None else np.array(home, float))
    return apply_parameters(sm, parameters) if parameters is not None else sm


def _pin_inertia(body) -> pin.Inertia:
    return pin.Inertia(float(body.mass), np.asarray(body.com, float), np.asarray(body.inertia))


def apply_parameters(sm: StewartModel, p: StewartParameters) -> StewartModel:
    """A copy of ``sm`` whose masses, inertias, centres of mass and anchors are those of ``p``.

    This is how a controller's belief (the estimates) is made from the one loaded model.
    Each body's inertia about its centre of mass is computed from its shape and mass
    (:mod:`stewart_pin.model.geometry`), so it scales with a changed mass, times the parameter
    set's inertia scale. The anchors move the universal joints, the prismatic offsets (the
    nominal leg lengths) and the platform's closure frames, so that the zero configuration
    stays the nominal pose of the estimated geometry. The constraints are rebuilt on the
    new model.
    """
    model = pin.Model(sm.model)
    a = anchors(p)
    directions, lengths = nominal_legs(p, a)
    model.jointPlacements[sm.platform_joint] = pin.SE3(np.eye(3), np.array([0.0, 0.0, p.tip_height]))
    model.inertias[sm.platform_joint] = _pin_inertia(platform_inertia(p))
    for k, leg in enumerate(sm.legs):
        model.jointPlacements[leg.u1] = pin.SE3(universal_frame(directions[k]), a.base[k])
        model.inertias[leg.u1] = pin.Inertia.Zero()
        model.inertias[leg.u2] = _pin_inertia(lower_leg_inertia(p))
        model.inertias[leg.prismatic] = _pin_inertia(upper_leg_inertia(p))
        model.jointPlacements[leg.prismatic] = pin.SE3(np.eye(3), np.array([0.0, 0.0, lengths[k]]))
        iq = model.idx_qs[leg.prismatic]
        model.lowerPositionLimit[iq] = p.stroke_min - lengths[k]
        model.upperPositionLimit[iq] = p.stroke_max - lengths[k]
        frame = model.frames[leg.frame_platform]
        frame.placement = pin.SE3(np.eye(3), a.platform[k])
        model.frames[leg.frame_platform] = frame
    model.gravity = pin.Motion(np.array([0.0, 0.0, -p.gravity, 0.0, 0.0, 0.0]))
    return replace(sm, model=model, constraints=closure_constraints(model, sm.legs, sm.platform_joint),
                   parameters=p)
