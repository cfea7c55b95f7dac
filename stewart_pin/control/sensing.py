"""What a controller receives: sampled, optionally noisy measurements.

A real parallel manipulator measures its six leg lengths ``l``, leg rates ``l_dot`` and the
contact wrench ``Fe`` (a 6-axis force sensor at the tip); it does not measure the tip
pose. :class:`LegMeasurement` holds exactly those three signals and nothing else (it has
``__slots__``: no pose can be attached to it), and it is all the two linear laws (Eq. 10,
Eq. 13) are given. The nonlinear law (Eq. 9) alone receives a :class:`PoseMeasurement`,
which adds the tip pose and twist (the paper's assumption for Eq. 9).

Noise, when asked for, is zero-mean Gaussian with a standard deviation per signal, drawn
from a ``numpy`` generator seeded by the study, so a run is the same for the same seed.
:func:`noise_draws` alone fixes the order of the draws (sample after sample; in a sample
the signals of :data:`NOISE_SIGNALS` in that order, each only if its deviation is
positive): :class:`Sensors` draws one sample at a time with it, the compiled kernel every
sample at once (:func:`stewart_pin.simulation.kernel.noise_array`), the same numbers.

Leg-length offsets ``b`` (the controller's kinematic error of its length sensors,
``StewartParameters.leg_length_offsets``), when given, are constant: leg ``i`` reads
``l_i + (n_i + b_i)`` with ``n_i`` its noise (zero if noiseless), the same sum the compiled
kernel adds. Without offsets the readings are ``l + n`` (or ``l`` itself, noiseless).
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


NOISE_SIGNALS = ("l", "ld", "Fe", "x", "xd")
"""The measured signals with noise, in the order of the draws (6 values each; ``x``,
``xd`` only for a law given the pose)."""


def noise_draws(rng: np.random.Generator, noise: SensorNoise, with_pose: bool,
                samples: int) -> dict[str, np.ndarray]:
    """The noise of ``samples`` consecutive samples: ``{signal: samples x 6}`` for the
    signals of :data:`NOISE_SIGNALS` with a positive deviation (``x``, ``xd`` only
    ``with_pose``), drawn from ``rng`` in one call, sample after sample and, in a sample,
    signal after signal: one sample at a time or all at once, the same numbers."""
    stds = {"l": noise.l, "ld": noise.ld, "Fe": noise.Fe,
            "x": noise.x if with_pose else 0.0, "xd": noise.xd if with_pose else 0.0}
    active = [name for name in NOISE_SIGNALS if stds[name] > 0.0]
    if not active:
        return {}
    scale = np.repeat([stds[name] for name in active], 6)
    draws = rng.normal(0.0, np.broadcast_to(scale, (samples, scale.size)))
    return {name: draws[:, 6 * j:6 * j + 6] for j, name in enumerate(active)}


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

    def measure(self, t: float, l, ld, Fe, x, xd) -> LegMeasurement | PoseMeasurement:
        """One sample of the measured signals from the true ones (:func:`noise_draws`)."""
        n = {k: v[0] for k, v in noise_draws(self.rng, self.noise, self.with_pose, 1).items()}

        def read(name: str, value: np.ndarray) -> np.ndarray:
            return value + n[name] if name in n else value.copy()

        if self.offsets is None:  # l + n
            lengths = read("l", l)
        else:  # l + (n + b)
            lengths = l + (n.get("l", np.zeros(l.shape)) + self.offsets)
        legs = (float(t), lengths, read("ld", ld), read("Fe", Fe))
        if self.with_pose:
            return PoseMeasurement(*legs, read("x", x), read("xd", xd))
        return LegMeasurement(*legs)
