"""Helpers shared by the tests."""

import numpy as np


def random_poses(n, seed=0, pos=0.04, rot=0.1):
    """Poses in the workspace: within +/- pos m and +/- rot rad of the nominal pose."""
    rng = np.random.default_rng(seed)
    x0 = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    return x0 + np.c_[rng.uniform(-pos, pos, (n, 3)), rng.uniform(-rot, rot, (n, 3))]
