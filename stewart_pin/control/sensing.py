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
    sensing : SensingSettings, optional
        The encoder's resolution, the force sensor's bias and low-pass (its delay is the
        actuators', :mod:`stewart_pin.simulation.actuation`). Leg ``i`` then reads
        ``Q(l_i) + (n_i + b_i)`` (:func:`quantize`), the wrench ``f_k = a f_{k-1} + (1 - a)
        ((Fe_k + n_k) + bias)`` (:func:`low_pass_pole` at ``period``).
    period : float
        The sample period (s) of :meth:`measure`'s calls.
    force_filter0 : array of 6 floats, optional
        The filter's output of the sample before the first (a run resumed); ``None``: the
        filter starts at rest at its first reading (``f_{-1} = r_0``).
    """

    def __init__(self, noise: SensorNoise = SensorNoise(), seed: int = 0, with_pose: bool = False,
                 leg_length_offsets=None, sensing: SensingSettings | None = None, period: float = 1.0,
                 force_filter0=None):
        self.noise = noise
        self.rng = np.random.default_rng(seed)
        self.with_pose = with_pose
        b = None if leg_length_offsets is None else np.asarray(leg_length_offsets, float)
        self.offsets = b if b is not None and np.any(b) else None
        self.sensing = SensingSettings() if sensing is None else sensing
        self.bias = np.array(self.sensing.force_bias, float) if any(self.sensing.force_bias) else None
        self.pole = low_pass_pole(self.sensing.force_cutoff_hz, period)
        self.force_filter = None if force_filter0 is None else np.array(force_filter0, float)

    def measure(self, t: float, l, ld, Fe, x, xd) -> LegMeasurement | PoseMeasurement:
        """One sample of the measured signals from the true ones (:func:`noise_draws`)."""
        n = {k: v[0] for k, v in noise_draws(self.rng, self.noise, self.with_pose, 1).items()}

        def read(name: str, value: np.ndarray) -> np.ndarray:
            return value + n[name] if name in n else value.copy()

        l = quantize(l, self.sensing.encoder_resolution)
        if self.offsets is None:  # l + n
            lengths = read("l", l)
        else:  # l + (n + b)
            lengths = l + (n.get("l", np.zeros(l.shape)) + self.offsets)
        legs = (float(t), lengths, read("ld", ld), self.read_force(read("Fe", Fe)))
        if self.with_pose:
            return PoseMeasurement(*legs, read("x", x), read("xd", xd))
        return LegMeasurement(*legs)

    def read_force(self, r: np.ndarray) -> np.ndarray:
        """The wrench the law receives from the sensor's reading ``r`` (true plus noise):
        plus the bias, through the low-pass (:class:`Sensors`); ``r`` itself when both are off."""
        if self.bias is not None:
            r = r + self.bias
        if self.pole == 0.0:
            return r
        prev = r if self.force_filter is None else self.force_filter
        self.force_filter = self.pole * prev + (1.0 - self.pole) * r
        return self.force_filter.copy()


FORCE_BIAS_DEFAULT = (0.0,) * 6


@dataclass(frozen=True)
class SensingSettings:
    """The study format's ``[sensing]`` sensor models other than noise; each is off by default.

    ``force_bias`` (N, N m): six values added to the measured wrench. ``force_cutoff_hz``
    (Hz; 0: no filter): the cut-off of a first-order low-pass of the measured wrench
    (:func:`low_pass_pole`). ``encoder_resolution`` (m; 0: exact): the leg-length readings are
    quantized to whole multiples of it (:func:`quantize`; the leg rates are not).
    ``delay_samples``: the leg forces the law computes at sample ``k`` act from sample ``k +
    N`` (:class:`stewart_pin.simulation.actuation.Actuators` holds the delay line).
    """

    force_bias: tuple = FORCE_BIAS_DEFAULT
    force_cutoff_hz: float = 0.0
    encoder_resolution: float = 0.0
    delay_samples: int = 0

    def __post_init__(self):
        object.__setattr__(self, "force_bias", tuple(float(v) for v in self.force_bias))

    @property
    def any(self) -> bool:
        """True when any model is on (the time series then has the measured columns)."""
        return (any(self.force_bias) or self.force_cutoff_hz > 0.0 or self.encoder_resolution > 0.0
                or self.delay_samples > 0)

    def problem(self, period: float) -> str | None:
        """What is wrong with the settings at the control period ``period`` (s), or ``None``:
        six finite biases, a cut-off from 0 to the Nyquist rate ``1 / (2 period)``, a
        non-negative resolution and a non-negative whole delay."""
        if len(self.force_bias) != 6 or not np.all(np.isfinite(self.force_bias)):
            return f"force_bias must be 6 finite numbers, got {list(self.force_bias)}"
        nyquist = 0.5 / period
        if not 0.0 <= self.force_cutoff_hz <= nyquist:
            return (f"force_cutoff_hz must be from 0 (no filter) to the Nyquist rate {nyquist:g} Hz "
                    f"of the control period, got {self.force_cutoff_hz:g}")
        if not (np.isfinite(self.encoder_resolution) and self.encoder_resolution >= 0.0):
            return f"encoder_resolution must be a length >= 0 (m), got {self.encoder_resolution:g}"
        if isinstance(self.delay_samples, bool) or int(self.delay_samples) != self.delay_samples \
                or self.delay_samples < 0:
            return f"delay_samples must be a whole number >= 0, got {self.delay_samples!r}"
        return None


def low_pass_pole(cutoff_hz: float, T: float) -> float:
    r"""The pole ``a = exp(-2 pi f_c T)`` of the force low-pass sampled at ``T``.

    The first-order low-pass ``f' = 2 pi f_c (r - f)`` discretized exactly under a
    zero-order hold of its input over one sample, its output read after the update:
    ``f_k = a f_{k-1} + (1 - a) r_k`` (unity gain at rest: ``f = r``). 0 for no filter
    (``cutoff_hz = 0``: ``f_k = r_k``).
    """
    return float(np.exp(-2.0 * np.pi * cutoff_hz * T)) if cutoff_hz > 0.0 else 0.0


def quantize(l: np.ndarray, resolution: float) -> np.ndarray:
    """Leg lengths read by an encoder of ``resolution`` (m): the nearest whole multiple
    (``resolution * rint(l / resolution)``, ties to even); ``l`` itself for 0."""
    return resolution * np.rint(l / resolution) if resolution > 0.0 else l


def force_filter_form(cutoff_hz: float, T: float | None):
    r"""``(A, B, C, D)`` of the force low-pass, six channels: sampled at ``T``, the state
    ``s_k = f_{k-1}``, ``s_{k+1} = a s_k + (1 - a) r_k``, ``f_k = a s_k + (1 - a) r_k``
    (:func:`low_pass_pole`); continuous (``T = None``), ``s' = w_c (r - s)``, ``f = s``
    (``w_c = 2 pi f_c``). ``None`` without a filter."""
    if not cutoff_hz > 0.0:
        return None
    I6 = np.eye(6)
    if T is None:
        wc = 2.0 * np.pi * cutoff_hz
        return -wc * I6, wc * I6, I6, np.zeros((6, 6))
    a = low_pass_pole(cutoff_hz, T)
    return a * I6, (1.0 - a) * I6, a * I6, (1.0 - a) * I6
