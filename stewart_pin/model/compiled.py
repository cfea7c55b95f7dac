r"""The compiled twin of a loaded model: the model as it crosses to C++ and Eq. 1-3 there.

The extension ``stewart_pin._kernel`` (``cpp/``) holds the task-space dynamics of
:mod:`stewart_pin.model.dynamics` in C++ (``cpp/dynamics.cpp``: CRBA and RNEA projected
through the closed-form kinematics), which :mod:`stewart_pin.simulation.kernel` runs whole
cases on, and which this module exposes for the two uses that need no simulation:

* :func:`compiled_nominal_linearization`: Eq. 3 at a model's nominal pose under its holding
  forces, what every linear law is built from (:mod:`stewart_pin.control.believed`);
* :func:`static_linearization`: Eq. 3 at any pose at rest under given leg forces (the
  Monte Carlo fast verdict's plant, :mod:`stewart_pin.analysis.linear_fast`).

Both are the central differences of
:meth:`~stewart_pin.model.dynamics.TaskSpaceDynamics.linearize` (``velocity=False``), which
stays their oracle in the tests: the same step, the same left pose perturbations, so the
two agree to the rounding the differences carry (``100 eps max|terms| / h``), not to the bit.

What crosses is constant (:func:`robot_spec`): the Pinocchio model as the bytes of
``pin.Model.saveToBinary`` (every double's bits; some 30 us each way, where the text
archive costs some 0.5 ms), the closures as (joint, placement) pairs, the leg frames, and
the arrays of :class:`~stewart_pin.model.kinematics.Kinematics`. The C++ reads each model
once for the last few it was given.

The extension is linked against the ``pin`` wheel's ``libpinocchio_default.so`` without an
RPATH: importing :mod:`pinocchio` first (below) loads that library, and the extension's
dependency then resolves to it by its soname.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin  # loads libpinocchio_default.so before the extension (see above)
from pinocchio.pinocchio_pywrap_default import serialization as pin_serialization

from stewart_pin.errors import StewartPinError
from stewart_pin.memo import Kept
from stewart_pin.model.dynamics import FD_STEP, Linearization, TaskSpaceDynamics
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.loading import StewartModel

PIN_VERSION = "4.1.0"
"""The ``pin`` version the extension is built against (its library name has no version)."""


class CompiledUnavailable(StewartPinError):
    """The compiled extension cannot be loaded here (not built, or built for another ``pin``)."""


def extension():
    """The compiled module ``stewart_pin._kernel``, or :class:`CompiledUnavailable` (one line
    saying how to get it)."""
    if pin.__version__ != PIN_VERSION:
        raise CompiledUnavailable(f"the compiled kernel needs pin=={PIN_VERSION}, found {pin.__version__}")
    try:
        from stewart_pin import _kernel
    except ImportError as err:
        raise CompiledUnavailable(f"the compiled kernel is not available ({err}); reinstall "
                                  "stewart-pin with a C++ compiler (pip install .)") from None
    return _kernel


def model_bytes(model: pin.Model) -> bytes:
    """``model`` serialized by Pinocchio's binary archive (``saveToBinary``)."""
    buffer = pin_serialization.StreamBuffer()
    model.saveToBinary(buffer)
    return buffer.tobytes()


def robot_spec(sm: StewartModel, kin: Kinematics | None = None):
    """The constant data of a loaded model as the C++ takes it (``_kernel.RobotSpec``);
    ``kin``: ``sm``'s kinematics if already made."""
    ext = extension()
    kin = Kinematics(sm) if kin is None else kin
    ks = ext.KinematicsSpec()
    ks.nq, ks.nv = kin.nq, kin.nv
    ks.aT, ks.bT, ks.s = kin.aT, kin.bT, kin.s
    ks.Ru = [np.ascontiguousarray(kin.Ru3[:, :, k]) for k in range(6)]
    ks.iq = [[int(i) for i in row] for row in kin.iq]
    ks.iv = [[int(i) for i in row] for row in kin.iv]
    ks.iq_ff, ks.iv_ff = int(kin.iq_ff), int(kin.iv_ff)
    ks.R_ff0, ks.t_ff0, ks.r_tip, ks.x0 = kin.R_ff0, kin.t_ff0, kin.r_tip, kin.x0
    ks.stroke = kin.stroke
    ks.ulim = kin.universal_limits.reshape(6, 4)  # q1 lo, q1 hi, q2 lo, q2 hi
    closures = []
    for cm in sm.constraints:
        c = ext.ClosureSpec()
        c.joint1, c.joint2 = int(cm.joint1_id), int(cm.joint2_id)
        c.placement1, c.placement2 = cm.joint1_placement.homogeneous, cm.joint2_placement.homogeneous
        closures.append(c)
    spec = ext.RobotSpec()
    spec.model_binary = model_bytes(sm.model)
    spec.closures = closures
    spec.frame_leg = [int(g.frame_leg) for g in sm.legs]
    spec.frame_platform = [int(g.frame_platform) for g in sm.legs]
    spec.kin = ks
    return spec


_DYNAMICS = Kept()
_SPECS = Kept()


def kept_robot_spec(sm: StewartModel, kin: Kinematics | None = None):
    """:func:`robot_spec` of ``sm``, made once per model object and kept for the last
    :data:`~stewart_pin.memo.KEPT` (the actual model, and the believed models the laws are
    built from, made once per parameter set by
    :func:`~stewart_pin.control.believed.believed_model`). A model is not changed in place
    once loaded (:func:`~stewart_pin.model.loading.apply_parameters` makes a new one)."""
    return _SPECS.get(sm, None, lambda: robot_spec(sm, kin))


def compiled_dynamics(sm: StewartModel, kin: Kinematics | None = None):
    """The compiled task-space dynamics of ``sm`` (``_kernel.TaskSpaceDynamics``, the twin of
    :class:`~stewart_pin.model.dynamics.TaskSpaceDynamics`), made once per model and kept: a
    Monte Carlo worker simulates and linearizes the same actual model in every trial. Its
    methods hold the GIL, so threads may share it."""
    return _DYNAMICS.get(sm, None, lambda: extension().TaskSpaceDynamics(kept_robot_spec(sm, kin)))


def static_linearization(sm: StewartModel, x, tau, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``(M, Gbar)`` of Eq. 3 at rest at pose ``x`` under leg forces ``tau``, compiled: what
    :meth:`~stewart_pin.model.dynamics.TaskSpaceDynamics.linearize` gives with ``velocity=False``
    (the same central differences of step ``h``, to rounding)."""
    M, G = compiled_dynamics(sm).static_linearization(np.asarray(x, float), np.asarray(tau, float),
                                                       float(h))
    return np.asarray(M), np.asarray(G)


def compiled_nominal_linearization(dyn: TaskSpaceDynamics, h: float = FD_STEP) -> Linearization:
    r"""Eq. 3 of ``dyn``'s model at its nominal pose ``x0``, at rest, under the holding forces
    ``tau0 = D(x0)^{-1} C(x0, 0)``, in C++:

    .. math:: \bar M = M(x_0), \quad \bar C = 0, \quad
              \bar G_{:,k} = \frac{f(x_0 \oplus h e_k) - f(x_0 \ominus h e_k)}{2h}, \quad
              \bar D = J(x_0)^T

    with ``f(x) = C(x, 0) - D(x) tau0`` and ``x ⊕ d = (p + d_p, exp(d_theta) R)``. ``Cbar = 0``
    is its exact value at rest (``C`` is gravity plus a quadratic form of the twist; a central
    difference of it is rounding only). What
    :meth:`~stewart_pin.model.dynamics.TaskSpaceDynamics.linearize` computes with
    ``velocity=False`` (its oracle in ``tests/test_law_build.py``): some 0.3 ms with the
    model's crossing, against 2.8 ms.
    A singular ``D(x0)`` raises ``numpy.linalg.LinAlgError`` as the Python path does;
    :class:`CompiledUnavailable` if the extension cannot be loaded.
    """
    spec = kept_robot_spec(dyn.sm, dyn.kin)  # kept: Eq. 9's twin of a believed model reads it too
    try:
        M, Gbar, J, tau0 = extension().nominal_linearization(spec, float(h))
    except ValueError as err:
        raise np.linalg.LinAlgError("Singular matrix") from err
    J = np.asarray(J)
    return Linearization(np.array(dyn.kin.x0, float), np.asarray(M), np.zeros((6, 6)), np.asarray(Gbar),
                         J.T.copy(), np.asarray(tau0), J)


class CompiledTaskSpaceDynamics(TaskSpaceDynamics):
    """:class:`~stewart_pin.model.dynamics.TaskSpaceDynamics` whose inverse dynamics and
    mass matrix are evaluated by the compiled twin of its model (:func:`compiled_dynamics`):
    ``mass_matrix``, ``leg_forces`` and ``holding_forces`` the same maths to rounding, 40-100
    times faster a call (4.3 against 159 us, 2.8 against 270 us on a 2-core Intel Xeon at
    load about 1); every other method (``D``, ``bias``, ``linearize``, the
    kinematics ``kin``) is the Python one. What the Monte Carlo fast verdict evaluates Eq. 9's
    family on (:mod:`stewart_pin.analysis.linear_fast`: the law at every step of its
    equilibrium's solve and of its linear form); the Python class stays its oracle
    (``tests/test_linear_fast.py``)."""

    def __init__(self, sm: StewartModel):
        super().__init__(sm)
        self.twin = compiled_dynamics(sm, self.kin)

    def mass_matrix(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(self.twin.mass_matrix(np.asarray(x, float)))

    def leg_forces(self, x, xd, xdd, wrench=None) -> np.ndarray:
        Fe = np.zeros(6) if wrench is None else np.asarray(wrench, float)
        try:
            return np.asarray(self.twin.leg_forces(np.asarray(x, float), np.asarray(xd, float),
                                                   np.asarray(xdd, float), Fe))
        except ValueError as err:  # D(x) singular: numpy's error, as the Python method raises
            raise np.linalg.LinAlgError("Singular matrix") from err

    def holding_forces(self, x: np.ndarray) -> np.ndarray:
        zero = np.zeros(6)
        return self.leg_forces(x, zero, zero)
