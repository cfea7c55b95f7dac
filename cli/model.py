"""``stewart-pin model``: check, write and draw the manipulator's description.

* ``model check``: degrees of freedom, masses, closure residual, holding forces and the
  conditioning of the leg Jacobian at the nominal pose.
* ``model urdf``: write the URDF and its closure sidecar from the default parameters.
* ``model plot``: draw the manipulator at a pose into an image file.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

EXPECTED_MOBILITY = 6


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _add_model_files(parser: argparse.ArgumentParser, sidecar: bool = True) -> None:
    parser.add_argument("--urdf", type=Path, metavar="PATH",
                        help="URDF of the manipulator (default: the shipped urdf/stewart.urdf)")
    if sidecar:
        parser.add_argument("--sidecar", type=Path, metavar="PATH",
                            help="closure sidecar (default: NAME.closures.yaml beside NAME.urdf)")


def register(subparsers) -> None:
    """Add the ``model`` group and its commands to the top-level subparsers."""
    group = subparsers.add_parser(
        "model", help="check, write or draw the manipulator description",
        description="Check, write or draw the manipulator description (URDF + closure sidecar).")
    sub = group.add_subparsers(title="model commands", dest="model_command", metavar="COMMAND",
                               required=True)

    check = sub.add_parser(
        "check", help="load the model and print its degrees of freedom, masses and statics",
        description="Load the URDF and its closure sidecar and print: the degrees of freedom "
                    "(tree velocity dimension, closure rows, mobility), the body masses, the "
                    "worst closure residual, the holding leg forces tau0 and the condition "
                    "number of the leg Jacobian, all at the nominal pose. Exit 1 if the "
                    "model cannot be loaded or its mobility is not 6.")
    _add_model_files(check)
    check.set_defaults(func=cmd_check)

    cross = sub.add_parser(
        "crosscheck", help="compare Pinocchio's and yourdfpy's reading of a URDF",
        description="Read a URDF with Pinocchio and with yourdfpy and compare their links, "
                    "joints, masses and the forward kinematics of every link at random "
                    "configurations. --robot takes a robot of example-robot-data (written "
                    "by others). Exit 1 if they disagree.")
    which = cross.add_mutually_exclusive_group()
    which.add_argument("--urdf", type=Path, help="URDF file (default: the committed stewart.urdf)")
    which.add_argument("--robot", help="a robot of example-robot-data: ur5 or panda")
    cross.add_argument("--configurations", type=int, default=20, metavar="N",
                       help="random configurations to compare (default 20)")
    cross.set_defaults(func=cmd_crosscheck)

    urdf = sub.add_parser(
        "urdf", help="write the URDF and its closure sidecar from the default parameters",
        description="Write the URDF of the default parameters (the paper's actual "
                    "manipulator) to FILE and its closure sidecar NAME.closures.yaml beside "
                    "it; print both paths.")
    urdf.add_argument("--out", type=Path, required=True, metavar="FILE",
                      help="URDF file to write (its folder must exist)")
    urdf.set_defaults(func=cmd_urdf)

    plot = sub.add_parser(
        "plot", help="draw the manipulator at a pose into an image",
        description="Draw the manipulator at a tip pose as a 3-D line drawing (base, legs, "
                    "platform, tip frame) and save it; the format follows the file "
                    "extension (PNG recommended). Exit 1 if the pose is out of reach.")
    plot.add_argument("--out", type=Path, required=True, metavar="FILE.png",
                      help="image file to write")
    plot.add_argument("--pose", type=_finite_float, nargs=6, metavar=("X", "Y", "Z", "RX", "RY", "RZ"),
                      help="tip pose: position (m) and rotation vector (rad) from the nominal "
                           "orientation, world axes (default: the nominal pose 0 0 0.5 0 0 0)")
    _add_model_files(plot)
    plot.set_defaults(func=cmd_plot)


# --- loading ---------------------------------------------------------------------------
def load(urdf: Path | None, sidecar: Path | None):
    """:func:`stewart_pin.model.load_model` (which folds the URDF parser's diagnostics into
    its one-line :class:`ModelError`)."""
    from stewart_pin.model import load_model

    return load_model(urdf, sidecar)


# --- model check -----------------------------------------------------------------------
@dataclass
class CheckReport:
    """The figures printed by ``model check``."""

    urdf_path: Path
    sidecar_path: Path
    nv: int
    closure_rows: int
    rank: int
    bodies: list  # (body name, joint name, mass kg)
    total_mass: float
    worst_residual: float
    worst_closure: str
    x0: object  # numpy array (6,)
    leg_names: list
    tau0: object  # numpy array (6,)
    condition: float
    crosscheck: object = None  # stewart_pin.crosscheck.CrossCheckReport

    @property
    def mobility(self) -> int:
        return self.nv - self.rank


def _body_name(model, joint: int) -> str:
    """The link a joint carries: the first body frame attached to that joint."""
    import pinocchio as pin

    for frame in model.frames:
        if frame.parentJoint == joint and frame.type == pin.FrameType.BODY:
            return frame.name
    return model.names[joint]


def check_report(sm) -> CheckReport:
    """Compute the figures of ``model check`` for a loaded :class:`StewartModel`."""
    import numpy as np
    import pinocchio as pin

    from stewart_pin.crosscheck import compare_parsers
    from stewart_pin.dynamics import TaskSpaceDynamics
    from stewart_pin.kinematics import Kinematics, condition_number
    from stewart_pin.model import closure_residuals

    model = sm.model
    data = model.createData()
    q0 = pin.neutral(model)  # the nominal pose, by construction of the URDF
    cdatas = [c.createData() for c in sm.constraints]
    pin.initConstraintDynamics(model, data, sm.constraints, cdatas)
    pin.constraintDynamics(model, data, q0, np.zeros(model.nv), np.zeros(model.nv),
                           sm.constraints, cdatas)
    Jc = pin.getConstraintsJacobian(model, data, sm.constraints, cdatas)
    rank = int(np.linalg.matrix_rank(Jc))

    bodies = [(_body_name(model, j), model.names[j], float(model.inertias[j].mass))
              for j in range(1, model.njoints)]
    residuals = closure_residuals(sm, q0)
    worst = int(np.argmax(residuals))
    kin = Kinematics(sm)
    tau0 = TaskSpaceDynamics(sm).holding_forces(kin.x0)
    return CheckReport(
        urdf_path=sm.urdf_path, sidecar_path=sm.sidecar_path, nv=model.nv,
        closure_rows=Jc.shape[0], rank=rank, bodies=bodies, total_mass=sm.total_mass(),
        worst_residual=float(residuals[worst]), worst_closure=sm.closure_names[worst],
        x0=kin.x0, leg_names=[leg.name.split("_")[0] for leg in sm.legs], tau0=tau0,
        condition=condition_number(kin.jacobian(kin.x0)),
        crosscheck=compare_parsers(sm.urdf_path, n_configurations=10))


def _g(value: float) -> str:
    return f"{value:g}"


def format_report(r: CheckReport) -> str:
    """Plain aligned text of a :class:`CheckReport`, units named."""
    w = 30
    width_body = max(len("body"), *(len(b) for b, _, _ in r.bodies))
    width_joint = max(len("joint"), *(len(j) for _, j, _ in r.bodies))
    pose = " ".join(_g(v) for v in r.x0)
    lines = [
        "Model",
        f"  {'URDF':<{w}}{r.urdf_path}",
        f"  {'closure sidecar':<{w}}{r.sidecar_path}",
        "",
        "Degrees of freedom (nominal configuration)",
        f"  {'tree velocity dimension nv':<{w}}{r.nv:>6d}",
        f"  {'closure constraint rows':<{w}}{r.closure_rows:>6d}",
        f"  {'constraint Jacobian rank':<{w}}{r.rank:>6d}",
        f"  {'mobility nv - rank':<{w}}{r.mobility:>6d}   (expected {EXPECTED_MOBILITY})",
        "",
        "Masses",
        f"  {'body':<{width_body}}  {'joint':<{width_joint}}  {'mass':>10}",
    ]
    lines += [f"  {b:<{width_body}}  {j:<{width_joint}}  {m:10.3f} kg" for b, j, m in r.bodies]
    lines += [
        f"  {'total':<{width_body}}  {'':<{width_joint}}  {r.total_mass:10.3f} kg",
        "",
        "Closure residual at the nominal pose",
        f"  {'worst':<{w}}{r.worst_residual:.3e} m   ({r.worst_closure})",
        "",
        f"Holding leg forces tau0 at the nominal pose x0 = [{pose}] (m, rad)",
    ]
    lines += [f"  {name:<{w}}{f:14.6f} N" for name, f in zip(r.leg_names, r.tau0)]
    lines += [
        "",
        "Leg Jacobian J at the nominal pose",
        f"  {'condition number':<{w}}{r.condition:.4f}",
    ]
    if r.crosscheck is not None:
        lines += ["", *crosscheck_lines(r.crosscheck, "Second parser (yourdfpy) against Pinocchio")]
    return "\n".join(lines)


def crosscheck_lines(c, title: str) -> list[str]:
    """Aligned text of a :class:`~stewart_pin.crosscheck.CrossCheckReport`."""
    w = 30
    return [f"{title}, {c.n_configurations} random configurations",
            f"  {'links, moving joints':<{w}}{c.n_links}, {c.n_joints}",
            f"  {'max link position difference':<{w}}{c.max_position_error:.3e} m",
            f"  {'max link rotation difference':<{w}}{c.max_rotation_error:.3e} rad",
            f"  {'max mass difference':<{w}}{c.max_mass_error:.3e} kg",
            f"  {'agree (1e-9)':<{w}}{'yes' if c.ok() else 'NO'} (worst link {c.worst_link})"]


def cmd_check(args: argparse.Namespace) -> int:
    from stewart_pin.errors import ModelError

    sm = load(args.urdf, args.sidecar)
    report = check_report(sm)
    print(format_report(report))
    if report.crosscheck is not None and not report.crosscheck.ok():
        raise ModelError(f"{sm.urdf_path}: Pinocchio and yourdfpy disagree on the tree "
                         f"(link {report.crosscheck.worst_link})")
    if report.mobility != EXPECTED_MOBILITY:
        raise ModelError(f"{sm.urdf_path}: mobility is {report.mobility}, expected "
                         f"{EXPECTED_MOBILITY} (constraint Jacobian rank {report.rank} "
                         f"of {report.closure_rows} rows, nv {report.nv})")
    return 0


# --- model crosscheck ------------------------------------------------------------------
def cmd_crosscheck(args: argparse.Namespace) -> int:
    from stewart_pin.crosscheck import compare_parsers, example_robot_urdf
    from stewart_pin.errors import ModelError
    from stewart_pin.model import default_urdf_path

    if args.configurations < 1:
        raise ModelError(f"--configurations must be at least 1, got {args.configurations}")
    path = (example_robot_urdf(args.robot) if args.robot else
            args.urdf if args.urdf is not None else default_urdf_path())
    c = compare_parsers(path, n_configurations=args.configurations)
    print("\n".join(crosscheck_lines(c, f"Pinocchio and yourdfpy on {path}")))
    if not c.ok():
        raise ModelError(f"{path}: Pinocchio and yourdfpy disagree (link {c.worst_link})")
    return 0


# --- model urdf ------------------------------------------------------------------------
def cmd_urdf(args: argparse.Namespace) -> int:
    from stewart_pin.geometry import write_description
    from stewart_pin.parameters import ACTUAL

    urdf_path, sidecar_path = write_description(ACTUAL, args.out)
    print(f"URDF     {urdf_path}")
    print(f"sidecar  {sidecar_path}")
    return 0


# --- model plot ------------------------------------------------------------------------
def cmd_plot(args: argparse.Namespace) -> int:
    import numpy as np

    from stewart_pin.errors import StewartPinError
    from stewart_pin.kinematics import Kinematics

    sm = load(args.urdf, args.sidecar)
    kin = Kinematics(sm)
    x = kin.x0 if args.pose is None else np.array(args.pose, float)
    kin.inverse(x, check=True)  # out of reach: KinematicsError, before any plotting

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from stewart_pin.drawing import draw_manipulator

    fig = Figure(figsize=(7.0, 6.5), layout="tight")
    ax = fig.add_subplot(projection="3d")
    draw_manipulator(sm, x, ax=ax)
    try:
        fig.savefig(args.out, dpi=120)
    except ValueError as err:  # unknown image format (file extension)
        raise StewartPinError(f"{args.out}: {err}") from None
    print(f"plot  {args.out}")
    return 0
