r"""What a law is built from, made once per parameter set: the believed model and Eq. 3.

Every law is built from the dynamics its controller believes in: the actual model ``sm``
with the case's parameter set (:func:`~stewart_pin.model.loading.apply_parameters`), and,
for the linear laws (Eq. 10, Eq. 13, the integral baseline), the terms of Eq. 3 at that
model's nominal pose,

.. math:: \bar M\, d\ddot x + \bar C\, d\dot x + \bar G\, dx = \bar D\, d\tau + F_e

(:func:`~stewart_pin.model.compiled.compiled_nominal_linearization`: central differences
in C++, ~0.3 ms; the believed model ~0.3 ms; the gains of Eq. 8-10 and 14 that follow are
~0.05 ms). Both are functions of the actual model and the parameter set alone, and the cases
of a study share few parameter sets (the paper's seven Table 1 cases, the laws of one Monte
Carlo trial, a benchmark's repeated case). So :func:`believed_model` makes the believed model
once per ``(sm, params)`` and :func:`nominal_linearization` Eq. 3 once per believed model,
both kept for the last :data:`KEPT`: a law built from kept values is the law built from
scratch, bit for bit (the same computation on the same inputs, done once), in well under a
millisecond.

Only values are shared: each case still gets its own
:class:`~stewart_pin.model.dynamics.TaskSpaceDynamics` (its own Pinocchio ``Data`` and
kinematics, which two threads must not share), and the kept linearization's arrays are
read-only. A model is never changed in place once loaded (``apply_parameters`` makes a new
one), so an object's identity names its content; the parameter set is matched by its
exact value (its pickle: every float to the bit).
"""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np

from stewart_pin.memo import KEPT, Kept  # noqa: F401 -- KEPT: how many are kept, documented here
from stewart_pin.model.compiled import CompiledUnavailable, compiled_nominal_linearization
from stewart_pin.model.dynamics import Linearization, TaskSpaceDynamics
from stewart_pin.model.groups import Estimates, apply_estimates
from stewart_pin.model.loading import StewartModel

_MODELS = Kept()
_LINEARIZATIONS = Kept()


def believed_model(sm: StewartModel, params: Estimates | None) -> StewartModel:
    """The model a controller believes in: ``sm`` itself for ``params = None`` (the exact
    model), else ``sm`` with the estimates (a parameter set or a URDF plant's group estimates,
    :func:`~stewart_pin.model.groups.apply_estimates`), made once per ``sm`` and exact ``params``."""
    if params is None:
        return sm
    return _MODELS.get(sm, pickle.dumps(params), lambda: apply_estimates(sm, params))


def nominal_linearization(dyn: TaskSpaceDynamics) -> Linearization:
    """Eq. 3 at the nominal pose of ``dyn``'s model, at rest, under the holding forces
    (:func:`~stewart_pin.model.compiled.compiled_nominal_linearization`, in C++; where the
    extension cannot be loaded, the same central differences in Python,
    :meth:`~stewart_pin.model.dynamics.TaskSpaceDynamics.nominal_linearization`), computed
    once per model object and shared, read-only, by every ``TaskSpaceDynamics`` of it."""
    return _LINEARIZATIONS.get(dyn.sm, None, lambda: _read_only(_linearization(dyn)))


def _linearization(dyn: TaskSpaceDynamics) -> Linearization:
    try:
        return compiled_nominal_linearization(dyn)
    except CompiledUnavailable:
        return dyn.nominal_linearization()


def _read_only(lin: Linearization) -> Linearization:
    """A copy of ``lin`` whose arrays cannot be written (it is shared)."""
    def frozen(a: np.ndarray) -> np.ndarray:
        out = np.array(a, float)
        out.setflags(write=False)
        return out

    return Linearization(**{f.name: frozen(getattr(lin, f.name)) for f in dataclasses.fields(lin)})
