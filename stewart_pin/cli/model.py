"""``stewart-pin model``: check, write and draw the manipulator's description.

* ``model check``: degrees of freedom, masses, closure residual, holding forces and the
  conditioning of the leg Jacobian at the plant's home; a warning (stderr) when a holding
  force exceeds the URDF's effort limit.
* ``model crosscheck``: Pinocchio's and yourdfpy's reading of a URDF.
* ``model urdf``: write the URDF and its closure sidecar from the default parameters, or
  from a study's ``[plant]`` parameters.
* ``model plot``: draw the manipulator at a pose into an image file.

Every command takes the manipulator as ``--urdf`` / ``--sidecar`` or as ``--plant STUDY``:
the ``[plant]`` section of a study file (:func:`stewart_pin.studies.reader.load_plant_section`),
its home included; giving both is a one-line error.

The computations are the library's (:mod:`stewart_pin.model.check`,
:mod:`stewart_pin.outputs.model_files`); this module parses, calls and prints.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


PLANT_HELP = ("the manipulator of a study file's [plant] section (a path or a shipped study's "
              "name, e.g. hexapods/motion_platform): its URDF and sidecar or its parameters, and "
              "its home; not with --urdf / --sidecar")


def _add_model_files(parser: argparse.ArgumentParser, sidecar: bool = True, urdf: bool = True) -> None:
    if urdf:
        parser.add_argument("--urdf", type=Path, metavar="PATH",
                            help="URDF of the manipulator (default: the shipped urdf/stewart.urdf)")
    if sidecar:
        parser.add_argument("--sidecar", type=Path, metavar="PATH",
                            help="closure sidecar (default: NAME.closures.yaml beside NAME.urdf)")
    parser.add_argument("--plant", metavar="STUDY", help=PLANT_HELP)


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
                    "worst closure residual, the holding leg forces tau0, each leg's length, "
                    "stroke and margins to both ends of it, and the condition "
                    "number of the leg Jacobian, all at the plant's home (its [plant] home with "
                    "--plant, else the URDF's zero configuration). A holding force above the "
                    "effort limit of its prismatic joint in the URDF is a warning on stderr (the "
                    "exit code stays 0). Exit 1 if the model cannot be loaded or its mobility is "
                    "not 6.")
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
    _add_model_files(cross, sidecar=False, urdf=False)
    cross.add_argument("--configurations", type=int, default=20, metavar="N",
                       help="random configurations to compare (default 20)")
    cross.set_defaults(func=cmd_crosscheck)

    urdf = sub.add_parser(
        "urdf", help="write the URDF and its closure sidecar from the default parameters or a "
                     "study's [plant]",
        description="Write the URDF of the default parameters (the paper's actual "
                    "manipulator), or of the [plant] parameters of a study file (--plant), to "
                    "FILE and its closure sidecar NAME.closures.yaml beside it; print both "
                    "paths. A [plant] that names a URDF has nothing to write (exit 1: copy its "
                    "files instead); a [plant] home is not written (the URDF's zero "
                    "configuration is the parameters' assembled pose). An existing file is "
                    "replaced only if it is a "
                    "previous output of this command (its header comment says \"Generated by "
                    "stewart_pin.model.geometry.urdf_text\", or \"...sidecar_text\" for the sidecar; "
                    "files of earlier versions say stewart_pin.geometry) written from the same "
                    "parameters, or with --force; otherwise exit 1 and write nothing.")
    urdf.add_argument("--out", type=Path, required=True, metavar="FILE",
                      help="URDF file to write (its folder must exist)")
    urdf.add_argument("--force", action="store_true",
                      help="replace FILE and its sidecar even if they are not previous outputs "
                           "from the same parameters")
    _add_model_files(urdf, sidecar=False, urdf=False)
    urdf.set_defaults(func=cmd_urdf)

    plot = sub.add_parser(
        "plot", help="draw the manipulator at a pose into an image",
        description="Draw the manipulator at a tip pose as a 3-D line drawing (base, legs, "
                    "platform, tip frame) and save it; the format follows the file "
                    "extension (PNG recommended; a name without an extension gets .png) and "
                    "the path written is printed. An existing file is replaced only if it is "
                    "a previous output of this command (PNG, PDF, SVG, EPS and PS drawings "
                    "carry \"stewart-pin model plot\" in their metadata; other formats carry "
                    "no mark) or with --force. Exit 1 if the pose is out of reach.")
    plot.add_argument("--out", type=Path, required=True, metavar="FILE.png",
                      help="image file to write (its folder must exist)")
    plot.add_argument("--force", action="store_true",
                      help="replace FILE even if it is not a previous output")
    plot.add_argument("--pose", type=_finite_float, nargs=6, metavar=("X", "Y", "Z", "RX", "RY", "RZ"),
                      help="tip pose: position (m) and rotation vector (rad) from the home "
                           "orientation, world axes (default: the plant's home; 0 0 0.5 0 0 0 for "
                           "the shipped URDF)")
    _add_model_files(plot)
    plot.set_defaults(func=cmd_plot)


# --- loading ---------------------------------------------------------------------------
def plant_source(args: argparse.Namespace):
    """The :class:`~stewart_pin.model.source.PlantSource` of ``--plant`` (None without it);
    ``--plant`` with ``--urdf`` or ``--sidecar`` is a one-line :class:`StewartPinError`."""
    from stewart_pin.errors import StewartPinError
    from stewart_pin.studies.catalogue import find_study
    from stewart_pin.studies.reader import load_plant_section

    if args.plant is None:
        return None
    given = [f"--{k}" for k in ("urdf", "sidecar") if getattr(args, k, None) is not None]
    if given:
        raise StewartPinError(f"--plant and {' / '.join(given)} are exclusive: give the manipulator "
                              "as a study's [plant] or as files, not both")
    return load_plant_section(find_study(args.plant))


def load(args: argparse.Namespace):
    """The model of ``--plant`` (:meth:`PlantSource.load`, its home included), else of
    ``--urdf`` / ``--sidecar`` (:func:`stewart_pin.model.loading.load_model`, which folds
    the URDF parser's diagnostics into its one-line :class:`ModelError`)."""
    from stewart_pin.model.loading import load_model

    source = plant_source(args)
    if source is not None:
        return source.load()
    return load_model(args.urdf, args.sidecar)


# --- model check -----------------------------------------------------------------------
def cmd_check(args: argparse.Namespace) -> int:
    from stewart_pin.model.check import check_report, effort_warning, format_check_report

    from .main import PROG

    report = check_report(load(args))
    print(format_check_report(report))
    warning = effort_warning(report)
    if warning is not None:
        sys.stdout.flush()
        print(f"{PROG}: warning: {warning}", file=sys.stderr)
    report.check()
    return 0


# --- model crosscheck ------------------------------------------------------------------
def cmd_crosscheck(args: argparse.Namespace) -> int:
    from stewart_pin.errors import ModelError
    from stewart_pin.model.check import crosscheck_lines
    from stewart_pin.model.crosscheck import compare_parsers, example_robot_urdf
    from stewart_pin.model.loading import default_urdf_path

    if args.configurations < 1:
        raise ModelError(f"--configurations must be at least 1, got {args.configurations}")
    if args.plant is not None and args.robot is not None:
        raise ModelError("--plant and --robot are exclusive: give one manipulator")
    source = plant_source(args)
    if source is not None:
        path = source.files()[0] or default_urdf_path()
    else:
        path = (example_robot_urdf(args.robot) if args.robot else
                args.urdf if args.urdf is not None else default_urdf_path())
    c = compare_parsers(path, n_configurations=args.configurations)
    print("\n".join(crosscheck_lines(c, f"Pinocchio and yourdfpy on {path}")))
    if not c.ok():
        raise ModelError(f"{path}: Pinocchio and yourdfpy disagree (link {c.worst_link})")
    return 0


# --- model urdf ------------------------------------------------------------------------
def cmd_urdf(args: argparse.Namespace) -> int:
    from stewart_pin.errors import ModelError
    from stewart_pin.outputs.model_files import write_urdf

    source = plant_source(args)
    if source is not None and source.urdf is not None:
        raise ModelError(f"{args.plant}: [plant] names the URDF {source.urdf}: there is nothing to "
                         "write (copy it and its sidecar instead)")
    params = source.parameters if source is not None else None
    urdf_path, sidecar_path = write_urdf(args.out, force=args.force, params=params)
    print(f"URDF     {urdf_path}")
    print(f"sidecar  {sidecar_path}")
    return 0


# --- model plot ------------------------------------------------------------------------
def cmd_plot(args: argparse.Namespace) -> int:
    import numpy as np

    from stewart_pin.model.kinematics import Kinematics
    from stewart_pin.outputs.model_files import write_plot

    sm = load(args)
    x = Kinematics(sm).x0 if args.pose is None else np.array(args.pose, float)
    print(f"plot  {write_plot(sm, x, args.out, force=args.force)}")
    return 0
