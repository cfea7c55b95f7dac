"""The model check: degrees of freedom, masses, closures, statics and a second parser.

:func:`check_report` computes, for a loaded :class:`~stewart_pin.model.loading.StewartModel` at
its home (the tip pose ``x0`` of :attr:`~stewart_pin.model.kinematics.Kinematics.x0`: the model's
``home`` when it has one, a study's ``[plant] home``, else the URDF's zero configuration) and
the configuration of the tree there (the closed-form inverse kinematics):

* the tree's velocity dimension ``nv``, the number of closure constraint rows and the
  rank of the constraint Jacobian ``Jc`` (Pinocchio's ``getConstraintsJacobian``); the
  mobility of the closed chain is ``nv - rank(Jc)``, 6 for a Gough-Stewart platform
  (24 - 18);
* the mass of every body and their total (68 kg for Table 1's actual manipulator);
* the worst closure residual (distance between the two frames of a spherical closure);
* the holding leg forces ``tau0 = D(x0)^-1 C(x0, 0)`` of Eq. 3 (the forces that hold the
  platform still at ``x0``) and the URDF's effort limits of the prismatic joints
  (``model.effortLimit`` at their velocity indices); :meth:`CheckReport.over_effort` names
  the legs whose holding force exceeds its limit (``stewart-pin model check`` warns);
* each leg's length at home (universal centre to spherical centre), its stroke and the
  margins to both ends of it (``length - stroke_min``, ``stroke_max - length``); each leg
  under a label that tells it apart (:func:`~stewart_pin.model.legs.leg_labels`);
* the condition number of the leg Jacobian ``J(x0)`` of Eq. 5;
* the largest differences between Pinocchio's and yourdfpy's reading of the URDF
  (:func:`stewart_pin.model.crosscheck.compare_parsers`).

:func:`format_check_report` is the plain text ``stewart-pin model check`` prints;
:meth:`CheckReport.check` raises :class:`~stewart_pin.errors.ModelError` when the model
is not sound (the parsers disagree, or the mobility is not 6).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stewart_pin.errors import ModelError
from stewart_pin.model.crosscheck import CrossCheckReport

EXPECTED_MOBILITY = 6
"""Degrees of freedom of the closed chain (the platform's six)."""

LABEL_WIDTH = 30
"""Width of the label column of the report."""


@dataclass
class CheckReport:
    """The figures of the model check (see the module docstring).

    ``bodies`` holds ``(body name, joint name, mass in kg)`` per moving joint; ``x0`` is
    the home pose (m, rad), ``tau0`` the holding leg forces (N) and ``effort_limits`` the
    prismatic joints' effort limits (N, ``inf`` where the URDF gives none) in the order of
    ``leg_names``; ``crosscheck`` the second parser's comparison (None if not made).
    """

    urdf_path: Path
    sidecar_path: Path
    nv: int
    closure_rows: int
    rank: int
    bodies: list[tuple[str, str, float]]
    total_mass: float
    worst_residual: float
    worst_closure: str
    x0: np.ndarray
    leg_names: list[str]
    tau0: np.ndarray
    condition: float
    crosscheck: CrossCheckReport | None = None
    effort_limits: np.ndarray | None = None
    leg_lengths: np.ndarray | None = None
    """Leg lengths at home (m), in the order of ``leg_names``."""
    stroke: np.ndarray | None = None
    """Each leg's stroke ``[min, max]`` (m, 6 x 2)."""

    def over_effort(self) -> list[tuple[str, float, float]]:
        """``(leg, |tau0|, limit)`` of every leg whose holding force exceeds its effort limit."""
        if self.effort_limits is None:
            return []
        return [(name, float(abs(f)), float(lim)) for name, f, lim
                in zip(self.leg_names, self.tau0, self.effort_limits) if abs(f) > lim]

    @property
    def mobility(self) -> int:
        """``nv - rank(Jc)``: the degrees of freedom of the closed chain."""
        return self.nv - self.rank

    def check(self) -> None:
        """Raise :class:`ModelError` (one line, naming the URDF) if the parsers disagree
        or the mobility is not :data:`EXPECTED_MOBILITY`."""
        if self.crosscheck is not None and not self.crosscheck.ok():
            raise ModelError(f"{self.urdf_path}: Pinocchio and yourdfpy disagree on the tree "
                             f"(link {self.crosscheck.worst_link})")
        if self.mobility != EXPECTED_MOBILITY:
            raise ModelError(f"{self.urdf_path}: mobility is {self.mobility}, expected "
                             f"{EXPECTED_MOBILITY} (constraint Jacobian rank {self.rank} "
                             f"of {self.closure_rows} rows, nv {self.nv})")


def _body_name(model, joint: int) -> str:
    """The link a joint carries: the first body frame attached to that joint."""
    import pinocchio as pin

    for frame in model.frames:
        if frame.parentJoint == joint and frame.type == pin.FrameType.BODY:
            return frame.name
    return model.names[joint]


def _constraint_rank(sm, q0: np.ndarray) -> tuple[int, int]:
    """Rows and rank of the closure constraint Jacobian at ``q0``."""
    import pinocchio as pin

    model = sm.model
    data = model.createData()
    cdatas = [c.createData() for c in sm.constraints]
    pin.initConstraintDynamics(model, data, sm.constraints, cdatas)
    pin.constraintDynamics(model, data, q0, np.zeros(model.nv), np.zeros(model.nv),
                           sm.constraints, cdatas)
    Jc = pin.getConstraintsJacobian(model, data, sm.constraints, cdatas)
    return Jc.shape[0], int(np.linalg.matrix_rank(Jc))


def check_report(sm, n_configurations: int = 10) -> CheckReport:
    """Compute the model check of a loaded :class:`~stewart_pin.model.loading.StewartModel`.

    Parameters
    ----------
    sm : StewartModel
        The closed-chain model (URDF and closure sidecar).
    n_configurations : int
        Random configurations of the second-parser comparison.

    Returns
    -------
    CheckReport
        Every figure at the model's home (see the module docstring).
    """

    from stewart_pin.model.crosscheck import compare_parsers
    from stewart_pin.model.dynamics import TaskSpaceDynamics
    from stewart_pin.model.kinematics import Kinematics, condition_number
    from stewart_pin.model.legs import leg_labels
    from stewart_pin.model.loading import closure_residuals

    model = sm.model
    kin = Kinematics(sm)
    # the tree at home from the closed-form inverse kinematics: for a model without a home,
    # the zero configuration of its file (not always the loaded model's, whose legs may be
    # re-expressed with an offset on the second universal angle: stewart_pin.model.legs)
    q0 = kin.inverse(kin.x0, check=True).q
    rows, rank = _constraint_rank(sm, q0)
    bodies = [(_body_name(model, j), model.names[j], float(model.inertias[j].mass))
              for j in range(1, model.njoints)]
    residuals = closure_residuals(sm, q0)
    worst = int(np.argmax(residuals))
    tau0 = TaskSpaceDynamics(sm).holding_forces(kin.x0)
    return CheckReport(
        urdf_path=sm.urdf_path, sidecar_path=sm.sidecar_path, nv=model.nv,
        closure_rows=rows, rank=rank, bodies=bodies, total_mass=sm.total_mass(),
        worst_residual=float(residuals[worst]), worst_closure=sm.closure_names[worst],
        x0=kin.x0, leg_names=leg_labels([leg.name for leg in sm.legs]), tau0=tau0,
        condition=condition_number(kin.jacobian(kin.x0)),
        crosscheck=compare_parsers(sm.urdf_path, n_configurations=n_configurations),
        effort_limits=np.array(model.effortLimit[sm.actuated_v], float),
        leg_lengths=np.array(kin.leg_lengths(kin.x0), float), stroke=np.array(kin.stroke, float))


def _g(value: float) -> str:
    return f"{value:g}"


def _mass_lines(r: CheckReport) -> list[str]:
    width_body = max(len("body"), *(len(b) for b, _, _ in r.bodies))
    width_joint = max(len("joint"), *(len(j) for _, j, _ in r.bodies))
    lines = ["Masses", f"  {'body':<{width_body}}  {'joint':<{width_joint}}  {'mass':>10}"]
    lines += [f"  {b:<{width_body}}  {j:<{width_joint}}  {m:10.3f} kg" for b, j, m in r.bodies]
    lines.append(f"  {'total':<{width_body}}  {'':<{width_joint}}  {r.total_mass:10.3f} kg")
    return lines


def _leg_length_lines(r: CheckReport) -> list[str]:
    """The legs at home: length, stroke and the margins to its two ends (m)."""
    if r.leg_lengths is None or r.stroke is None:
        return []
    width = max(len("leg"), *(len(n) for n in r.leg_names))
    lines = ["Leg lengths at home (m)",
             f"  {'leg':<{width}}  {'length':>10}  {'stroke min':>10}  {'stroke max':>10}  "
             f"{'margin to min':>13}  {'margin to max':>13}"]
    for name, length, (lo, hi) in zip(r.leg_names, r.leg_lengths, r.stroke):
        lines.append(f"  {name:<{width}}  {length:10.6f}  {lo:10.6f}  {hi:10.6f}  "
                     f"{length - lo:13.6f}  {hi - length:13.6f}")
    return lines


def format_check_report(r: CheckReport) -> str:
    """Plain aligned text of a :class:`CheckReport`, units named."""
    w = LABEL_WIDTH
    pose = " ".join(_g(v) for v in r.x0)
    lines = [
        "Model",
        f"  {'URDF':<{w}}{r.urdf_path}",
        f"  {'closure sidecar':<{w}}{r.sidecar_path}",
        "",
        "Degrees of freedom (at home)",
        f"  {'tree velocity dimension nv':<{w}}{r.nv:>6d}",
        f"  {'closure constraint rows':<{w}}{r.closure_rows:>6d}",
        f"  {'constraint Jacobian rank':<{w}}{r.rank:>6d}",
        f"  {'mobility nv - rank':<{w}}{r.mobility:>6d}   (expected {EXPECTED_MOBILITY})",
        "",
        *_mass_lines(r),
        "",
        "Closure residual at home",
        f"  {'worst':<{w}}{r.worst_residual:.3e} m   ({r.worst_closure})",
        "",
        f"Holding leg forces tau0 at the home pose x0 = [{pose}] (m, rad)",
    ]
    lines += [f"  {name:<{w}}{f:14.6f} N" for name, f in zip(r.leg_names, r.tau0)]
    if r.effort_limits is not None:
        lines.append(f"  {'smallest effort limit (URDF)':<{w}}{float(np.min(r.effort_limits)):14.6f} N")
    lines += ["", *_leg_length_lines(r)]
    lines += [
        "",
        "Leg Jacobian J at home",
        f"  {'condition number':<{w}}{r.condition:.4f}",
    ]
    if r.crosscheck is not None:
        lines += ["", *crosscheck_lines(r.crosscheck, "Second parser (yourdfpy) against Pinocchio")]
    return "\n".join(lines)


def effort_warning(r: CheckReport) -> str | None:
    """One line naming the legs whose holding force at home exceeds the URDF's effort limit
    of their prismatic joint (None if none does)."""
    over = r.over_effort()
    if not over:
        return None
    legs = ", ".join(f"{name} {force:.6g} N" for name, force, _ in over)
    limits = sorted({limit for _, _, limit in over})
    return (f"{r.urdf_path}: holding forces at home above the effort limit "
            f"({', '.join(f'{v:.6g}' for v in limits)} N) of the prismatic joint: {legs}")


def crosscheck_lines(c: CrossCheckReport, title: str) -> list[str]:
    """Aligned text of a :class:`~stewart_pin.model.crosscheck.CrossCheckReport`, one list item
    per line, under ``title``."""
    w = LABEL_WIDTH
    return [f"{title}, {c.n_configurations} random configurations",
            f"  {'links, moving joints':<{w}}{c.n_links}, {c.n_joints}",
            f"  {'max link position difference':<{w}}{c.max_position_error:.3e} m",
            f"  {'max link rotation difference':<{w}}{c.max_rotation_error:.3e} rad",
            f"  {'max mass difference':<{w}}{c.max_mass_error:.3e} kg",
            f"  {'agree (1e-9)':<{w}}{'yes' if c.ok() else 'NO'} (worst link {c.worst_link})"]
