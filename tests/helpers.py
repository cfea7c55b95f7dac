"""Helpers shared by the tests."""

import subprocess
import sys
from pathlib import Path

import numpy as np


def random_poses(n, seed=0, pos=0.04, rot=0.1):
    """Poses in the workspace: within +/- pos m and +/- rot rad of the nominal pose."""
    rng = np.random.default_rng(seed)
    x0 = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    return x0 + np.c_[rng.uniform(-pos, pos, (n, 3)), rng.uniform(-rot, rot, (n, 3))]


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """``python -m stewart_pin.cli.main ARGS`` in ``cwd`` (outside the checkout, so the
    installed package is the one imported), text output captured."""
    return subprocess.run([sys.executable, "-m", "stewart_pin.cli.main", *map(str, args)],
                          cwd=cwd, capture_output=True, text=True, timeout=300)


def run_in_process(capsys, *args: str) -> subprocess.CompletedProcess:
    """The command line called in this process (``main(ARGS)``), as a CompletedProcess:
    for error paths where a subprocess adds nothing but its start-up time."""
    from stewart_pin.cli.main import main

    capsys.readouterr()
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return subprocess.CompletedProcess(list(args), code, out, err)


def assert_one_line_error(proc: subprocess.CompletedProcess, *names: str) -> str:
    """Exit 1, one stderr line ``stewart-pin: error: ...`` naming every ``names``, no traceback."""
    assert proc.returncode == 1, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    line = lines[0]
    assert line.startswith("stewart-pin: error: "), line
    for name in names:
        assert name in line, (name, line)
    return line


def two_case_study(name: str, duration: float) -> str:
    """A small study file: the exact-model reference and Eq. 13 with the Table 1 estimates."""
    return f"""
[study]
name = "{name}"
duration = {duration}

[task]
Fd = [0, 0, -500, 0, 0, 0]

[varying_stiffness]
gp_times_fd = 100.0
gi_times_fd = 1000.0

[estimates.table1]
platform_mass = 10.0
upper_leg_mass = 1.5
lower_leg_mass = 5.0

[[case]]
name = "reference"
law = "eq9"
params = "exact"

[[case]]
name = "eq13"
law = "eq13"
params = "table1"
"""


def mc_study_head(name: str, duration: float) -> str:
    """The closed-loop sections of a small Monte Carlo study on the paper's platform (task-space
    kernel, the paper's push from the nominal pose); the tests add their own ``[montecarlo]``."""
    return f"""
[study]
name = "{name}"
duration = {duration}
kernel = "taskspace"

[environment]
location = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]

[task]
Fd = [0.0, 0.0, -500.0, 0.0, 0.0, 0.0]
start = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]
"""


def static_leg_forces(p, pose=None) -> np.ndarray:
    """Leg forces holding a plant at rest at ``pose`` (default: home), from its anchors and
    masses alone: ``p`` maps the StewartParameters keys of the plant (a study's ``[plant]``
    table, or ``vars()`` of a parameter set) to their values.

    Anchors ``a_k`` (base) and ``R p_k`` about the tip (at ``t``; home: ``h`` above the base
    centre, ``R = exp(theta)``); leg ``k`` along ``n_k = (t + R p_k - a_k) / l_k``. The leg
    (lower body with centre of mass ``L_l / 2``
    from the universal joint, upper body ending at the sphere, centre of mass ``l - L_u / 2``)
    turns about the universal joint freely but about its own axis: the moments about it give
    the sphere's force on the leg across the leg, ``f_perp = -(M / l) (g - (g . n) n)``,
    ``M = m_l L_l / 2 + m_u (l - L_u / 2)``. With ``f_k = a_k n_k + f_perp_k``, the top plate
    (weight at the tip) balances ``sum f_k = m_p g`` and ``sum r_k x f_k = 0``: six equations
    for the six ``a_k``; the upper body along the leg, ``tau_k + f_k . n_k + m_u g . n_k = 0``.
    """
    from scipy.spatial.transform import Rotation

    pose = np.r_[0.0, 0.0, p["tip_height"], 0.0, 0.0, 0.0] if pose is None else np.asarray(pose, float)
    g = np.array([0.0, 0.0, -9.81])
    tb, tp = np.radians(p["base_anchor_angles_deg"]), np.radians(p["platform_anchor_angles_deg"])
    a = np.c_[p["base_radius"] * np.cos(tb), p["base_radius"] * np.sin(tb), np.zeros(6)]
    r = np.c_[p["platform_radius"] * np.cos(tp), p["platform_radius"] * np.sin(tp), np.zeros(6)]
    r = r @ Rotation.from_rotvec(pose[3:]).as_matrix().T  # the top anchors about the tip, world axes
    d = r + pose[:3] - a
    length = np.linalg.norm(d, axis=1)
    n = d / length[:, None]
    moment = p["lower_leg_mass"] * p["lower_leg_length"] / 2 + p["upper_leg_mass"] * (
        length - p["upper_leg_length"] / 2)
    f_perp = -(moment / length)[:, None] * (g - (n @ g)[:, None] * n)
    A = np.vstack([n.T, np.cross(r, n).T])
    rhs = np.r_[p["platform_mass"] * g - f_perp.sum(axis=0), -np.cross(r, f_perp).sum(axis=0)]
    along = np.linalg.solve(A, rhs)
    return -along - p["upper_leg_mass"] * (n @ g)


NUMBER = r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?"
DESCRIPTION_RTOL = 1e-12
"""How far apart two writers' numbers may be in a generated description (URDF, sidecar):
the float library's last digit differs between CPUs (about 2e-16 relative), a real change
of the model is many orders of magnitude larger."""
DESCRIPTION_ATOL = 1e-15
"""The absolute floor of that comparison, for numbers at rounding level about zero (m, kg)."""


def description_difference(a: str, b: str, rtol: float = DESCRIPTION_RTOL) -> str | None:
    """Where two generated description texts differ, or ``None`` when they are the same text
    but for numbers within ``rtol`` of each other (relative to the larger magnitude, plus
    :data:`DESCRIPTION_ATOL` for numbers at rounding level about zero). The texts are cut into their numbers and
    the text between them; the text between must be equal, token for token."""
    import re

    pattern = re.compile(NUMBER)
    text_a, text_b = pattern.split(a), pattern.split(b)
    nums_a, nums_b = pattern.findall(a), pattern.findall(b)
    if len(nums_a) != len(nums_b) or len(text_a) != len(text_b):
        return f"{len(nums_a)} numbers against {len(nums_b)}"
    for i, (ta, tb) in enumerate(zip(text_a, text_b)):
        if ta != tb:
            return f"text {ta[:60]!r} against {tb[:60]!r} (after number {i})"
    for i, (na, nb) in enumerate(zip(nums_a, nums_b)):
        va, vb = float(na), float(nb)
        if abs(va - vb) > rtol * max(abs(va), abs(vb)) + DESCRIPTION_ATOL:
            return f"number {i}: {na} against {nb}"
    return None


def assert_same_description(a: str, b: str, what: str = "") -> None:
    """``a`` and ``b`` are the same description (:func:`description_difference`)."""
    diff = description_difference(a, b)
    assert diff is None, f"{what}: {diff}"
