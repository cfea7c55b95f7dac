"""What a controller receives: sampled, optionally noisy measurements.

A real parallel manipulator measures its six leg lengths ``l``, leg rates ``l_dot`` and the
contact wrench ``Fe`` (a 6-axis force sensor at the tip); it does not measure the tip
pose. :class:`LegMeasurement` holds exactly those three signals and nothing else (it has
``__slots__``: no pose can be attached to it), and it is all the two linear laws (Eq. 10,
Eq. 13) are given. The nonlinear law (Eq. 9) alone receives a :class:`PoseMeasurement`,
which adds the tip pose and twist (the paper's assumption for Eq. 9).

Noise, when asked for, is zero-mean Gaussian with a standard deviation per signal, drawn
from a ``numpy`` generator seeded by the study, so a run is the same for the same seed.

Leg-length offsets ``b`` (the controller's kinematic error of its length sensors,
``StewartParameters.leg_length_offsets``), when given, are constant: leg ``i`` reads
``l_i + (n_i + b_i)`` with ``n_i`` its noise (zero if noiseless), the same sum the compiled
kernel adds (:func:`stewart_pin.simulation.kernel.noise_array`). Without offsets the readings are
computed exactly as before (bit for bit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stewart_pin.defaults import DEFAULTS

_SENSING = DEFAULTS["sensing"]


@dataclass(frozen=True, slots=True)
class LegMeasurement:
    """Leg lengths (m), leg rates (m/s) and the measured contact wrench (N, N m) at time t."""

    t: float
    l: np.ndarray
    ld: np.ndarray
    Fe: np.ndarray


@dataclass(frozen=True, slots=True)
class PoseMeasurement:
    """A :class:`LegMeasurement` plus the tip pose ``x`` and twist ``xd`` (Eq. 9 only)."""

    t: float
    l: np.ndarray
    ld: np.ndarray
    Fe: np.ndarray
    x: np.ndarray
    xd: np.ndarray


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the measurement noise (zero: exact measurements); the
    defaults are the study format's ``[sensing]`` (:data:`stewart_pin.defaults.DEFAULTS`)."""

    l: float = _SENSING["noise_l"]  # m
    ld: float = _SENSING["noise_ld"]  # m/s
    Fe: float = _SENSING["noise_Fe"]  # N (and N m)
    x: float = _SENSING["noise_x"]  # m and rad (Eq. 9 only)
    xd: float = _SENSING["noise_xd"]  # m/s and rad/s (Eq. 9 only)

    @property
    def any(self) -> bool:
        return any(v > 0.0 for v in (self.l, self.ld, self.Fe, self.x, self.xd))


class Sensors:
    """Turns the plant's true signals into what a controller receives.

    Parameters
    ----------
    noise : SensorNoise
        Noise levels.
    seed : int
        Seed of the noise generator.
    with_pose : bool
        Give :class:`PoseMeasurement` (Eq. 9) instead of :class:`LegMeasurement`.
    leg_length_offsets : array of 6 floats, optional
        Constant offsets ``b`` (m) of the leg-length readings (module docstring); ``None``
        or all zero: none.
    """

    def __init__(self, noise: SensorNoise = SensorNoise(), seed: int = 0, with_pose: bool = False,
                 leg_length_offsets=None):
        self.noise = noise
        self.rng = np.random.default_rng(seed)
        self.with_pose = with_pose
        b = None if leg_length_offsets is None else np.asarray(leg_length_offsets, float)
        self.offsets = b if b is not None and np.any(b) else None

    def _noisy(self, value: np.ndarray, std: float) -> np.ndarray:
        return value + self.rng.normal(0.0, std, value.shape) if std > 0.0 else value.copy()

    def _lengths(self, l: np.ndarray) -> np.ndarray:
        """The leg-length readings: ``l + n`` without offsets, ``l + (n + b)`` with them."""
        if self.offsets is None:
            return self._noisy(l, self.noise.l)
        std = self.noise.l
        n = self.rng.normal(0.0, std, l.shape) if std > 0.0 else np.zeros(l.shape)
        return l + (n + self.offsets)

    def measure(self, t: float, l, ld, Fe, x, xd) -> LegMeasurement | PoseMeasurement:
        """One sample of the measured signals from the true ones."""
        n = self.noise
        legs = (float(t), self._lengths(l), self._noisy(ld, n.ld), self._noisy(Fe, n.Fe))
        if self.with_pose:
            return PoseMeasurement(*legs, self._noisy(x, n.x), self._noisy(xd, n.xd))
        return LegMeasurement(*legs)
