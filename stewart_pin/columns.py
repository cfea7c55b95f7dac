"""The names of the time-series columns, each with its unit in its name.

A case's time series (:attr:`~stewart_pin.simulation.case.CaseResult.data`, ``timeseries.csv``)
has one row per control sample and the columns :data:`COLUMNS`. Every quantity is SI; a
name ends with its unit: ``_s``, ``_m``, ``_rad`` (rotation vectors), ``_m_per_s``,
``_rad_per_s``, ``_N``, ``_Nm`` (newton metres), ``_N_per_m``, ``_Nm_per_rad``. The six
task-space components follow :data:`AXES` (world axes: three translations, then the three
components of a rotation vector); a wrench's last three components are torques, a
stiffness's last three rotational.

The names are built here once; every module reads them from here instead of spelling them.
"""

from __future__ import annotations

AXES = ("x", "y", "z", "rx", "ry", "rz")
"""The task-space components: tip position (m) then rotation vector (rad), world axes."""
LEGS = range(1, 7)


def _six(stem: str, linear: str, angular: str) -> list[str]:
    """``stem_x_<linear>`` .. ``stem_rz_<angular>``: one name per task-space component."""
    return [f"{stem}{a}_{linear if k < 3 else angular}" for k, a in enumerate(AXES)]


TIME = "t_s"
"""Time (s)."""
POSE = _six("", "m", "rad")
"""``x_m``, ``y_m``, ``z_m``, ``rx_rad``, ``ry_rad``, ``rz_rad``: the tip pose."""
TWIST = ([f"v{a}_m_per_s" for a in AXES[:3]] + [f"w{a}_rad_per_s" for a in AXES[:3]])
"""``vx_m_per_s`` .. ``wz_rad_per_s``: the tip's linear and angular velocity, world axes."""
LEG_LENGTHS = [f"l{k}_m" for k in LEGS]
"""``l1_m`` .. ``l6_m``: the measured leg lengths (with noise, if any)."""
LEG_RATES = [f"ld{k}_m_per_s" for k in LEGS]
"""``ld1_m_per_s`` .. ``ld6_m_per_s``: the measured leg rates."""
LEG_FORCES = [f"tau{k}_N" for k in LEGS]
"""``tau1_N`` .. ``tau6_N``: the actuator forces the law commands."""
WRENCH = _six("Fe_", "N", "Nm")
"""``Fe_x_N`` .. ``Fe_rz_Nm``: the environment's wrench on the tip."""
STIFFNESS = _six("Kx_", "N_per_m", "Nm_per_rad")
"""``Kx_x_N_per_m`` .. ``Kx_rz_Nm_per_rad``: the diagonal task stiffness the law used."""
IMPEDANCE_ERROR = _six("imp_err_", "N", "Nm")
"""``imp_err_x_N`` .. ``imp_err_rz_Nm``: the residual of Eq. 4 the law saw."""

COLUMNS = ([TIME] + POSE + TWIST + LEG_LENGTHS + LEG_RATES + LEG_FORCES + WRENCH + STIFFNESS
           + IMPEDANCE_ERROR)
"""Every column of a case's time series, in order."""

MEASURED_WRENCH = _six("Fm_", "N", "Nm")
"""``Fm_x_N`` .. ``Fm_rz_Nm``: the wrench the law received from the force sensor (with its
noise, bias and low-pass), beside the true ``Fe_*``."""
APPLIED_FORCES = [f"tau_applied{k}_N" for k in LEGS]
"""``tau_applied1_N`` .. ``tau_applied6_N``: the leg forces the legs applied (the commanded
``tau*`` delayed, saturated and lagged)."""
SIGNAL_COLUMNS = MEASURED_WRENCH + APPLIED_FORCES
"""The columns after :data:`COLUMNS` of a case with a sensing or actuation model on
(``Case.signals_on``); a case without has none (its table is unchanged)."""

Z = POSE[2]
"""``z_m``: the tip's height."""
FORCE_Z = WRENCH[2]
"""``Fe_z_N``: the contact force along z, the quantity of the paper's figures."""
STIFFNESS_Z = STIFFNESS[2]
"""``Kx_z_N_per_m``: the task stiffness along z (Eq. 12)."""
DZ = "dz_m"
"""The impedance model's displacement from its start along z (Eq. 4's exact response)."""
