"""The error-parameter registry: what ``[montecarlo.errors.NAME]`` may name, and the
distributions a drawn error follows.

:data:`ERROR_PARAMETERS` lists every uncertain parameter, in the order of a trial's child
streams (:mod:`stewart_pin.montecarlo.streams`): its kind (``mass``, ``inertia``,
``offset``, ``noise``), the shape of one draw, the field of
:class:`~stewart_pin.model.parameters.StewartParameters` (or of
:class:`~stewart_pin.control.sensing.SensorNoise`) it changes, and its columns in the trials table.
Parameters added after the first :data:`FIRST_NAMES` follow them (their streams come after
the noise seed's, so that adding one changes no existing study's draws).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from stewart_pin.model.parameters import N_LEGS

DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std", "truncate"),
                 "lognormal": ("sigma", "mu"), "fixed": ("value",)}
"""Distribution kinds and their keys (besides ``distribution``)."""

COORDS = ("x", "y", "z")


@dataclass(frozen=True)
class ErrorParameter:
    """An uncertain parameter: its kind (``mass``, ``inertia``, ``offset``, ``noise``),
    the shape of one draw, and the field it changes."""

    name: str
    kind: str
    shape: tuple
    field: str
    unit: str = ""
    stem: str = ""

    @property
    def columns(self) -> list[str]:
        """Its columns in the trials table, each ending with its unit where it has one
        (``_m``: offsets, leg-length noise; ``_m_per_s``; ``_N``); masses and inertias are
        relative errors, without a unit."""
        u = f"_{self.unit}" if self.unit else ""
        if self.kind == "noise":
            return [f"{self.name}{u}"]
        if self.shape == ():
            return [f"err_{self.name}{u}"]
        if self.shape == (3,):
            return [f"err_{self.name}_{c}{u}" for c in COORDS]
        if self.shape == (N_LEGS,):  # leg_length_offsets -> err_leg_offset1_m ..
            return [f"err_{self.stem}{k}{u}" for k in range(1, N_LEGS + 1)]
        stem = self.name[:-1]  # base_anchors -> base_anchor
        return [f"err_{stem}{k}_{c}{u}" for k in range(1, N_LEGS + 1) for c in COORDS]


ERROR_PARAMETERS = {p.name: p for p in (
    ErrorParameter("platform_mass", "mass", (), "platform_mass"),
    ErrorParameter("upper_leg_mass", "mass", (), "upper_leg_mass"),
    ErrorParameter("lower_leg_mass", "mass", (), "lower_leg_mass"),
    ErrorParameter("platform_inertia", "inertia", (), "platform_inertia_scale"),
    ErrorParameter("upper_leg_inertia", "inertia", (), "upper_leg_inertia_scale"),
    ErrorParameter("lower_leg_inertia", "inertia", (), "lower_leg_inertia_scale"),
    ErrorParameter("platform_com", "offset", (3,), "platform_com_offset", "m"),
    ErrorParameter("upper_leg_com", "offset", (), "upper_leg_com_offset", "m"),
    ErrorParameter("lower_leg_com", "offset", (), "lower_leg_com_offset", "m"),
    ErrorParameter("base_anchors", "offset", (N_LEGS, 3), "base_anchor_offsets", "m"),
    ErrorParameter("platform_anchors", "offset", (N_LEGS, 3), "platform_anchor_offsets", "m"),
    ErrorParameter("noise_l", "noise", (), "l", "m"),
    ErrorParameter("noise_ld", "noise", (), "ld", "m_per_s"),
    ErrorParameter("noise_Fe", "noise", (), "Fe", "N"),
    # added later: streams after the noise seed's (module docstring)
    ErrorParameter("leg_length_offsets", "offset", (N_LEGS,), "leg_length_offsets", "m",
                   stem="leg_offset"),
)}
ERROR_NAMES = tuple(ERROR_PARAMETERS)
"""The names of ``[montecarlo.errors.NAME]``, in the order of the trial's child streams."""
FIRST_NAMES = 14
"""How many parameters the registry had when the stream layout was fixed: they take a
trial's children ``0 .. 13``, the noise seed child ``14``, later ones ``15, 16, ..``."""


def error_columns() -> list[str]:
    """The columns of the sampled values, in :data:`ERROR_NAMES` order."""
    return [c for p in ERROR_PARAMETERS.values() for c in p.columns]


@dataclass(frozen=True)
class Distribution:
    """One ``[montecarlo.errors.NAME]`` table: its kind and parameters (NaN when unused)."""

    kind: str
    low: float = math.nan
    high: float = math.nan
    mean: float = 0.0
    std: float = math.nan
    truncate: float | None = None
    sigma: float = math.nan
    mu: float = 0.0
    value: float = math.nan

    def sample(self, rng: np.random.Generator, size: int, lognormal_offset: float = 1.0) -> np.ndarray:
        """``size`` draws; ``lognormal`` gives ``exp(N(mu, sigma)) - lognormal_offset``."""
        if self.kind == "fixed":
            return np.full(size, self.value)
        if self.kind == "uniform":
            return rng.uniform(self.low, self.high, size)
        if self.kind == "lognormal":
            return np.exp(rng.normal(self.mu, self.sigma, size)) - lognormal_offset
        out = rng.normal(self.mean, self.std, size)
        if self.truncate is not None:
            bound = self.truncate * self.std
            bad = np.abs(out - self.mean) > bound
            while bad.any():
                out[bad] = rng.normal(self.mean, self.std, int(bad.sum()))
                bad = np.abs(out - self.mean) > bound
        return out

    def quantile(self, u: np.ndarray, lognormal_offset: float = 1.0) -> np.ndarray:
        """The draws whose cumulative probabilities are ``u`` (in ``[0, 1)``): the inverse
        distribution function, which maps a uniform ``u`` to this distribution (the Sobol
        study's rows, :mod:`stewart_pin.montecarlo.sobol`); ``lognormal`` as in :meth:`sample`,
        ``normal`` with ``truncate`` the truncated normal's."""
        from scipy import stats

        u = np.clip(np.asarray(u, float), 1e-15, 1.0 - 1e-15)  # ppf(0) would be -inf
        if self.kind == "fixed":
            return np.full(u.shape, self.value)
        if self.kind == "uniform":
            return self.low + u * (self.high - self.low)
        if self.kind == "lognormal":
            return np.exp(self.mu + self.sigma * stats.norm.ppf(u)) - lognormal_offset
        if self.truncate is None:
            return self.mean + self.std * stats.norm.ppf(u)
        return self.mean + self.std * stats.truncnorm.ppf(u, -self.truncate, self.truncate)

    def record(self) -> dict:
        """The table as the manifest records it (only its own keys)."""
        keys = DISTRIBUTIONS[self.kind]
        out = {"distribution": self.kind}
        for k in keys:
            v = getattr(self, k)
            if v is not None:
                out[k] = v
        return out
