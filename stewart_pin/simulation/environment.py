"""The environment the tip touches: the paper's 6-axis spring-damper, and a unilateral surface.

Both give the wrench ``Fe`` the environment exerts on the tip, in world axes at the tip,
``Fe = -Ke (x - xe) - Be x_dot``, with ``x`` the tip pose (rotation vector for the angular
part) and ``x_dot`` the tip twist, and its linear form ``dFe = -K dx - B dx_dot``
(:meth:`linearize`, 6 x 6 matrices), which the stability analysis uses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from stewart_pin.defaults import DEFAULTS
from stewart_pin.model.parameters import ACTUAL
from stewart_pin.model.source import home_pose

NOMINAL_POSE = tuple(float(v) for v in ACTUAL.x0)
"""The nominal tip pose of the actual parameters (m, rad): an environment's default rest
pose (``[environment] location``); ``[0, 0, 0.5, 0, 0, 0]`` for the shipped model."""
_ENV = DEFAULTS["environment"]


class Environment(Protocol):
    """What the simulation and the stability analysis ask of an environment."""

    @property
    def xe(self) -> np.ndarray:
        """Its rest pose (the contact point, for the paper's spring)."""
        ...

    def wrench(self, x: np.ndarray, xd: np.ndarray) -> np.ndarray:
        """The wrench on the tip (world axes) at tip pose ``x`` and twist ``xd``."""
        ...

    def linearize(self, x: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(K, B)``, 6 x 6, with ``dFe = -K dx - B dx_dot`` about ``(x, xd)``."""
        ...

    def compiled_constants(self) -> tuple[str, dict]:
        """Its compiled twin (``cpp/environment.hpp``): the name of its
        ``_kernel.EnvironmentKind`` and its ``_kernel.Environment`` fields."""
        ...


def _rest_pose(xe, model) -> np.ndarray:
    """``xe`` as given, else the home of ``model``, else :data:`NOMINAL_POSE`."""
    if xe is not None:
        return np.asarray(xe, float)
    return home_pose(model) if model is not None else np.asarray(NOMINAL_POSE, float)


def _diag6(value, name: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, float), (6,)).copy()
    if not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
        raise ValueError(f"{name} must be finite and non-negative")
    return arr


@dataclass(frozen=True)
class SpringDamper:
    """Six-axis spring-damper at ``xe`` (the paper's environment, Section 4).

    ``Fe = -Ke (x - xe) - Be x_dot`` with diagonal ``Ke`` [N/m; N m/rad] and ``Be``
    [N s/m; N m s/rad]; the paper's values are ``Ke = 1e5``, ``Be = 50`` per axis (the
    defaults, :data:`stewart_pin.defaults.DEFAULTS`, at :data:`NOMINAL_POSE`). It acts in
    all six axes and in both directions (it pulls as well as pushes).
    """

    Ke: np.ndarray
    Be: np.ndarray
    xe: np.ndarray

    @classmethod
    def make(cls, Ke=_ENV["Ke"], Be=_ENV["Be"], xe=None, model=None) -> "SpringDamper":
        """From plain numbers; ``xe`` default: the home of ``model`` (a loaded
        :class:`~stewart_pin.model.loading.StewartModel`, :func:`~stewart_pin.model.source.home_pose`),
        without a model :data:`NOMINAL_POSE`."""
        return cls(_diag6(Ke, "Ke"), _diag6(Be, "Be"), _rest_pose(xe, model))

    def wrench(self, x: np.ndarray, xd: np.ndarray) -> np.ndarray:
        """``Fe`` on the tip, world axes."""
        return -self.Ke * (x - self.xe) - self.Be * xd

    def linearize(self, x: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(K, B)`` with ``dFe = -K dx - B dx_dot`` (exact: the spring is linear)."""
        return np.diag(self.Ke), np.diag(self.Be)

    def compiled_constants(self) -> tuple[str, dict]:
        """Its ``_kernel.EnvironmentKind`` name and ``_kernel.Environment`` fields."""
        return "spring_damper", {"Ke": self.Ke, "Be": self.Be, "xe": self.xe}


@dataclass(frozen=True)
class UnilateralSurface:
    """A flat surface normal to z at height ``xe[2]``, acting only along z and only in contact.

    ``Ke`` and ``Be`` may be given per axis (as for :class:`SpringDamper`); only the z
    values are used.

    ``side = "above"``: the surface is above the tip and can only push it down
    (``Fe_z = min(0, -Ke (z - z_e) - Be z_dot)``); ``side = "below"``: it can only push it up
    (``Fe_z = max(0, ...)``). The other five components are zero. The damping term cannot
    make the surface pull (the force is clipped, so contact ends when it would).
    """

    Ke: float
    Be: float
    xe: np.ndarray
    side: str = _ENV["side"]

    @classmethod
    def make(cls, Ke=_ENV["Ke"], Be=_ENV["Be"], xe=None, side=_ENV["side"], model=None):
        """From plain numbers; ``xe`` default as :meth:`SpringDamper.make`."""
        if side not in ("above", "below"):
            raise ValueError("side must be 'above' or 'below'")
        return cls(float(_diag6(Ke, "Ke")[2]), float(_diag6(Be, "Be")[2]), _rest_pose(xe, model), side)

    def wrench(self, x: np.ndarray, xd: np.ndarray) -> np.ndarray:
        fz = -self.Ke * (x[2] - self.xe[2]) - self.Be * xd[2]
        fz = min(0.0, fz) if self.side == "above" else max(0.0, fz)
        return np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0])

    def linearize(self, x: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(K, B)`` with ``dFe = -K dx - B dx_dot`` in contact: the z spring-damper alone
        (the surface is taken to stay in contact, as at an equilibrium pressing on it)."""
        K, B = np.zeros((6, 6)), np.zeros((6, 6))
        K[2, 2], B[2, 2] = self.Ke, self.Be
        return K, B

    def compiled_constants(self) -> tuple[str, dict]:
        """Its ``_kernel.EnvironmentKind`` name and ``_kernel.Environment`` fields (the
        twin reads ``Ke[2]``, ``Be[2]``)."""
        return "unilateral", {"xe": self.xe, "above": self.side == "above",
                              "Ke": np.full(6, self.Ke), "Be": np.full(6, self.Be)}
