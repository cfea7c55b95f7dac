"""Seed streams: each trial draws everything from its own stream.

Trial ``i`` draws from ``numpy.random.SeedSequence(seed, spawn_key=(i,))`` -- the ``i``-th
child of ``SeedSequence(seed).spawn(n)`` for any ``n > i`` -- split again into one child
per entry of :data:`~stewart_pin.montecarlo.error_parameters.ERROR_NAMES` and one child whose
first 32-bit word is the trial's noise seed. The first
:data:`~stewart_pin.montecarlo.error_parameters.FIRST_NAMES` (14) parameters take children ``0 ..
13``, the noise seed child 14 (the layout before any parameter was added), and the
parameters added since (``leg_length_offsets``) children 15 on: a child of a
``SeedSequence`` depends on its index only, so adding a parameter changes no draw of an
existing study. A trial's draws depend on the master seed and ``i`` only: not on the
number of workers, the order of completion, nor on how many trials the study has.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stewart_pin.control.sensing import SensorNoise
from stewart_pin.model.groups import Estimates
from stewart_pin.model.parameters import ACTUAL

from .error_parameters import ERROR_NAMES, ERROR_PARAMETERS, FIRST_NAMES
from .parsing import MonteCarloStudy


def trial_seed_sequence(master_seed: int, trial: int) -> np.random.SeedSequence:
    """The stream of trial ``trial``: ``SeedSequence(master_seed, spawn_key=(trial,))``,
    the same as ``SeedSequence(master_seed).spawn(n)[trial]`` for any ``n > trial``."""
    return np.random.SeedSequence(master_seed, spawn_key=(int(trial),))


@dataclass(frozen=True)
class TrialDraw:
    """What trial ``trial`` draws: the estimates, the noise levels and seed, the columns."""

    trial: int
    params: Estimates | None  # None: the plant's exact model (no model errors drawn)
    noise: SensorNoise
    seed: int
    values: dict

    def columns(self) -> dict:
        """The sampled values by trials-table column."""
        out = {}
        for name, p in ERROR_PARAMETERS.items():
            flat = np.atleast_1d(self.values[name]).ravel()
            out.update({c: float(v) for c, v in zip(p.columns, flat)})
        return out


def stream_index(position: int) -> int:
    """The child of a trial's stream that the parameter at ``position`` of
    :data:`ERROR_NAMES` draws from (the noise seed's is :data:`FIRST_NAMES`)."""
    return position if position < FIRST_NAMES else position + 1


def sample_trial(study: MonteCarloStudy, trial: int) -> TrialDraw:
    """Draw trial ``trial``'s estimates and noise (see the module docstring)."""
    children = trial_seed_sequence(study.seed, trial).spawn(len(ERROR_NAMES) + 1)
    values: dict[str, object] = {}
    changes: dict[str, object] = {}
    known = study.plant_parameters  # the errors apply to the plant's values
    plant = known if known is not None else ACTUAL  # not known: noise errors only (parsing)
    noise = {f: getattr(study.noise, f) for f in ("l", "ld", "Fe", "x", "xd")}
    rows = None
    if study.sobol_rows is not None:  # a Sobol study: the trial's row of Saltelli's scheme
        from .sobol import row_values

        rows = row_values(study.errors, study.sobol_rows[trial])
    for j, (name, p) in enumerate(ERROR_PARAMETERS.items()):
        child = children[stream_index(j)]
        dist = study.errors.get(name)
        size = int(np.prod(p.shape)) if p.shape else 1
        if dist is None:
            drawn = np.full(size, noise[p.field] if p.kind == "noise" else 0.0)
        elif rows is not None:
            drawn = rows[name] if name in rows else np.full(size, dist.value)
        else:
            drawn = dist.sample(np.random.default_rng(child), size,
                                lognormal_offset=0.0 if p.kind == "noise" else 1.0)
        value = drawn.reshape(p.shape) if p.shape else float(drawn[0])
        values[name] = value
        if p.kind == "noise":
            noise[p.field] = float(value)
        elif dist is not None:
            actual = getattr(plant, p.field)
            if p.kind in ("mass", "inertia"):
                changes[p.field] = float(actual * (1.0 + value))
            elif p.shape == ():
                changes[p.field] = float(actual + value)
            else:
                new = np.asarray(actual, float) + value
                changes[p.field] = (tuple(float(v) for v in new) if new.ndim == 1
                                    else tuple(tuple(float(v) for v in row) for row in new))
    seed = int(children[FIRST_NAMES].generate_state(1)[0])
    params = plant.replace(**changes) if known is not None else None
    return TrialDraw(trial, params, SensorNoise(**noise), seed, values)
