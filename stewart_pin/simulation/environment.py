"""The environment the tip touches: the paper's 6-axis spring-damper, a unilateral surface,
and a plane of any orientation with friction.

Each gives the wrench ``Fe`` the environment exerts on the tip, in world axes at the tip
(the spring-damper's ``Fe = -Ke (x - xe) - Be x_dot``), with ``x`` the tip pose (rotation
vector for the angular part) and ``x_dot`` the tip twist, and its linear form
``dFe = -K dx - B dx_dot`` (:meth:`linearize`, 6 x 6 matrices), which the stability analysis
uses. An environment with state (:class:`Plane`: its friction anchor) also has
``initial_state()``, ``wrench(x, xd, state)`` and ``advance(state, x, xd)``, the state after
an integrator step; the loops carry it (:func:`initial_environment_state`,
:func:`environment_wrench`, :func:`advance_environment`, which treat one without state
alike). What the controller believes of ``Ke`` and ``Be`` rides along
(:func:`believed_environment`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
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
    believed: dict | None = field(default=None, compare=False)
    """What the controller believes of ``Ke`` and ``Be`` (:func:`believed_environment`)."""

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
    believed: dict | None = field(default=None, compare=False)
    """What the controller believes of ``Ke`` and ``Be`` (:func:`believed_environment`)."""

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


MAX_CONTACT_STEP = 0.5
"""The largest ``sqrt(Ke / m) dt`` a study may run a plane with (``m`` the platform's mass):
about 12 integrator steps per period of the contact's oscillation, where RK4's error per
period stays below 1e-3 of the amplitude (its stability limit is 2.8)."""

ENVIRONMENT_STATE_SIZE = 4
"""The size of a plane's state ``[stuck, a_x, a_y, a_z]`` (:class:`Plane`)."""


def _unit3(value, name: str) -> np.ndarray:
    v = np.asarray(value, float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be 3 finite numbers")
    size = float(np.linalg.norm(v))
    if not size > 1e-12:
        raise ValueError(f"{name} must not be zero")
    return v / size


def _scalar(value, name: str, positive: bool = False) -> float:
    v = float(value)
    if not np.isfinite(v) or v < 0.0 or (positive and v == 0.0):
        raise ValueError(f"{name} must be finite and {'positive' if positive else 'non-negative'}")
    return v


@dataclass(frozen=True)
class Plane:
    r"""A unilateral plane of any orientation acting at the tip point, with Coulomb friction.

    ``normal`` :math:`n` (unit, world axes) is the direction of its force on the tip and
    ``point`` :math:`p_0` a point of the plane; the tip point :math:`p` (the first three
    pose components) penetrates by :math:`\delta = n^T (p_0 - p)`. The normal force is a
    clipped Kelvin-Voigt spring-damper (it only pushes):

    .. math:: F_n = \max(0,\; K_e \delta + B_e \dot\delta), \qquad \dot\delta = -n^T \dot p,

    and the tip is in contact where :math:`F_n > 0`. Friction is a stick-point spring with
    slip (an elasto-plastic, bristle-like model): the state holds an anchor :math:`a` on the
    surface, set where the tip is when contact begins; the tangential force is

    .. math:: f_t = -\mathrm{sat}_{\mu F_n}\big(K_t P (p - a) + B_t P \dot p\big),
              \qquad P = I - n n^T,

    its size clipped at :math:`\mu F_n` (sliding: Coulomb's law). After each integrator
    step (:meth:`advance`, once per step, the anchor held over the four Runge-Kutta stages)
    the anchor is dragged along where the spring exceeds the cone,
    :math:`a \leftarrow p - e\,\mu F_n / (K_t |e|)` with :math:`e = P(p - a)`, and released
    when contact ends. Why this model: a tip at rest under a tangential load below
    :math:`\mu F_n` holds still (the anchor does not move, the tip deflects by
    :math:`|f_t| / K_t` and no more: no creep), it needs no velocity threshold (a Karnopp
    model's), and its state is a point, cheap to carry and resume from. The wrench on the
    tip is :math:`[F_n n + f_t;\ 0]` (no moment: it acts at the tip point).

    ``Kt``, ``Bt`` (default ``Ke``, ``Be``) are the stick spring's stiffness and damping.
    The damping term of :math:`F_n` can push shortly before touching when the tip
    approaches fast (:math:`-B_e n^T\dot p > K_e |\delta|`), exactly as
    :class:`UnilateralSurface`, which is the plane ``normal = -z`` (``side = "above"``) or
    ``+z`` through ``xe`` without friction.
    """

    normal: np.ndarray
    point: np.ndarray
    Ke: float
    Be: float
    friction: float = 0.0
    Kt: float = 0.0
    Bt: float = 0.0
    believed: dict | None = field(default=None, compare=False)
    """What the controller believes of ``Ke`` and ``Be`` (:func:`believed_environment`)."""

    @classmethod
    def make(cls, normal=(0.0, 0.0, -1.0), point=None, Ke=_ENV["Ke"], Be=_ENV["Be"], friction=0.0,
             Kt=None, Bt=None, model=None) -> "Plane":
        """From plain numbers (one-line ``ValueError`` for a zero normal, a negative
        friction, ...); ``point`` default: the tip position at the home of ``model``
        (:func:`_rest_pose`)."""
        p0 = _rest_pose(None, model)[:3] if point is None else np.asarray(point, float)
        if p0.shape != (3,) or not np.all(np.isfinite(p0)):
            raise ValueError("point must be 3 finite numbers")
        Ke_ = _scalar(np.asarray(Ke, float).flat[0] if np.ndim(Ke) else Ke, "Ke", positive=True)
        Be_ = _scalar(np.asarray(Be, float).flat[0] if np.ndim(Be) else Be, "Be")
        return cls(_unit3(normal, "normal"), p0, Ke_, Be_, _scalar(friction, "friction"),
                   Ke_ if Kt is None else _scalar(Kt, "Kt", positive=True),
                   Be_ if Bt is None else _scalar(Bt, "Bt"))

    @property
    def xe(self) -> np.ndarray:
        """Its rest pose: the plane's point, no rotation."""
        return np.r_[self.point, np.zeros(3)]

    def initial_state(self) -> np.ndarray:
        """No contact, no anchor."""
        return np.zeros(ENVIRONMENT_STATE_SIZE)

    def normal_force(self, x: np.ndarray, xd: np.ndarray) -> float:
        """:math:`F_n` (N, >= 0) at tip pose ``x`` and twist ``xd``."""
        n = self.normal
        return max(0.0, self.Ke * float(n @ (self.point - x[:3])) - self.Be * float(n @ xd[:3]))

    def wrench(self, x: np.ndarray, xd: np.ndarray, state: np.ndarray | None = None) -> np.ndarray:
        """``Fe`` on the tip, world axes; ``state`` (:meth:`initial_state`, :meth:`advance`)
        gives the friction anchor (``None``: no anchor, no friction)."""
        n = self.normal
        fn = self.normal_force(x, xd)
        f = fn * n
        if fn > 0.0 and self.friction > 0.0 and state is not None and state[0] > 0.0:
            e = x[:3] - state[1:4]
            spring = self.Kt * (e - n * (n @ e)) + self.Bt * (xd[:3] - n * (n @ xd[:3]))
            size, limit = float(np.linalg.norm(spring)), self.friction * fn
            f = f - (spring if size <= limit else spring * (limit / size))
        return np.r_[f, np.zeros(3)]

    def advance(self, state: np.ndarray, x: np.ndarray, xd: np.ndarray) -> np.ndarray:
        """The state after an integrator step ending at ``(x, xd)``: released out of
        contact, the anchor set at the tip when contact begins, dragged to the cone's edge
        where the stick spring exceeds :math:`\\mu F_n`."""
        fn = self.normal_force(x, xd)
        if fn <= 0.0:
            return np.zeros(ENVIRONMENT_STATE_SIZE)
        p = np.asarray(x[:3], float)
        if state[0] <= 0.0:
            return np.r_[1.0, p]
        n = self.normal
        e = p - state[1:4]
        e = e - n * (n @ e)
        size, limit = self.Kt * float(np.linalg.norm(e)), self.friction * fn
        if size <= limit:
            return np.array(state, float)
        return np.r_[1.0, p - e * (limit / size)]

    def in_contact(self, x: np.ndarray, xd: np.ndarray) -> bool:
        """Whether the plane pushes on the tip at ``(x, xd)`` (:math:`F_n > 0`)."""
        return self.normal_force(x, xd) > 0.0

    def linearize(self, x: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(K, B)`` in contact (the plane taken to stay in contact, as
        :class:`UnilateralSurface`), the tip stuck if there is friction: ``K = Ke n n^T +
        Kt P`` and ``B = Be n n^T + Bt P`` in the translations (``P = I - n n^T``, the
        tangential terms only with ``friction > 0``)."""
        n = self.normal
        nn = np.outer(n, n)
        tangential = np.eye(3) - nn if self.friction > 0.0 else np.zeros((3, 3))
        K, B = np.zeros((6, 6)), np.zeros((6, 6))
        K[:3, :3] = self.Ke * nn + self.Kt * tangential
        B[:3, :3] = self.Be * nn + self.Bt * tangential
        return K, B

    def contact_frequency(self, mass: float) -> float:
        """:math:`\\sqrt{K_e / m}` (rad/s): the contact's natural frequency against a
        ``mass`` (kg)."""
        return float(np.sqrt(max(self.Ke, self.Kt if self.friction > 0 else 0.0) / mass))

    def compiled_constants(self) -> tuple[str, dict]:
        """Its ``_kernel.EnvironmentKind`` name and ``_kernel.Environment`` fields."""
        return "plane", {"normal": self.normal, "point": self.point, "kn": self.Ke, "bn": self.Be,
                         "mu": self.friction, "kt": self.Kt, "bt": self.Bt}


def initial_environment_state(env) -> np.ndarray:
    """The state an environment starts a run with (empty for one without state)."""
    start = getattr(env, "initial_state", None)
    return np.zeros(0) if start is None else np.asarray(start(), float)


def environment_wrench(env, x: np.ndarray, xd: np.ndarray, state: np.ndarray) -> np.ndarray:
    """``env.wrench`` at ``(x, xd)``, with its state if it has one."""
    return env.wrench(x, xd, state) if state.size else env.wrench(x, xd)


def advance_environment(env, state: np.ndarray, x: np.ndarray, xd: np.ndarray) -> np.ndarray:
    """The state of ``env`` after an integrator step ending at ``(x, xd)``."""
    return np.asarray(env.advance(state, x, xd), float) if state.size else state


def with_believed(env, believed: dict):
    """``env`` with what the controller believes of its ``Ke`` and ``Be`` (``believed``:
    either or both; the others the true values)."""
    return dataclasses.replace(env, believed=dict(believed)) if believed else env


def believed_environment(env):
    """The environment the controller's design rules read (the integral laws' gain rule,
    ``tune``, a law's context): ``env`` with its believed ``Ke`` and ``Be``
    (``[environment.believed]``), itself without them; the plant always feels ``env``."""
    values = getattr(env, "believed", None)
    if not values:
        return env
    rebuild = getattr(env, "with_values", None)  # an environment of one's own: its options
    return rebuild(**values) if rebuild is not None else dataclasses.replace(env, believed=None, **values)
