r"""Choosing the desired impedance of Eq. 4 (``Mx``, ``Bx``, ``Kx``) from its contact mode.

In contact with a spring-damper environment ``Fe = -Ke dx - Be dx_dot`` (diagonal, the
environment's linearization at its rest pose), Eq. 4, ``Mx dx_dd + Bx dx_d + Kx dx = dFe``,
is on each axis ``i`` the second-order mode

.. math:: M_{x,i} s^2 + (B_{x,i} + B_{e,i}) s + (K_{x,i} + K_{e,i}) = 0,

of natural frequency ``w_n = sqrt((Kx_i + Ke_i) / Mx_i)`` and damping ratio
``zeta = (Bx_i + Be_i) / (2 sqrt((Kx_i + Ke_i) Mx_i))``. Given the mode's bandwidth
``f`` (Hz, ``w_n = 2 pi f``) and damping ratio ``zeta``, and a stiffness ``Kx`` (the rule's
free choice: ``Kx`` sets the steady contact force ``Ke (Kx + Ke)^-1 Fd`` of
:meth:`~stewart_pin.control.laws.ImpedanceModel.steady_force`, so it is kept as the user
gives it, by default the study's own), :func:`choose_impedance` takes per axis

.. math::
    M_{x,i} = \max\big(m_i,\ (K_{x,i} + K_{e,i}) / w_n^2\big), \qquad
    K_{x,i} = M_{x,i} w_n^2 - K_{e,i}, \qquad
    B_{x,i} = 2 \zeta w_n M_{x,i} - B_{e,i},

with ``m_i`` the plant's own inertia along the axis (the diagonal of ``Mbar = M(x0)`` of
Eq. 3 at the home: an impedance lighter than the platform asks the law to cancel its own
inertia). Where the floor holds, ``Kx_i`` is raised above the given value so that the mode
keeps its frequency (the steady force share then drops). A ``Bx_i`` that would not be
positive (the environment's damping alone damps the mode more than ``zeta``) is an error
naming the axis. The mode's poles are then ``-zeta w_n +- j w_n sqrt(1 - zeta^2)``
(``zeta < 1``), ``-w_n (zeta +- sqrt(zeta^2 - 1))`` otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stewart_pin.columns import AXES
from stewart_pin.control.laws import ImpedanceModel, diag6


@dataclass(frozen=True)
class ImpedanceChoice:
    """An impedance chosen by :func:`choose_impedance`, with what it was chosen from."""

    impedance: ImpedanceModel
    bandwidth_hz: float
    damping_ratio: float
    Ke: np.ndarray
    Be: np.ndarray
    plant_inertia: np.ndarray
    floored: np.ndarray
    """Per axis: ``Mx`` is the plant's own inertia (and ``Kx`` raised to keep the frequency)."""

    def contact_poles(self) -> np.ndarray:
        """The two poles of each axis's contact mode (6 x 2, complex, 1/s), from ``w_n``
        and ``zeta`` (the analytic form of the module docstring)."""
        wn, z = 2.0 * np.pi * self.bandwidth_hz, self.damping_ratio
        root = np.sqrt(complex(z * z - 1.0))
        return np.tile([-wn * (z - root), -wn * (z + root)], (6, 1))

    def snippet(self) -> str:
        """The study-file lines of this impedance (``[impedance]``, six values per key)."""
        imp = self.impedance

        def values(v) -> str:
            return "[" + ", ".join(f"{float(x):.6g}" for x in v) + "]"

        return (f"[impedance]   # contact mode {self.bandwidth_hz:g} Hz, damping ratio "
                f"{self.damping_ratio:g}\nMx = {values(imp.Mx)}\nBx = {values(imp.Bx)}\n"
                f"Kx = {values(imp.Kx)}\n")


def choose_impedance(bandwidth_hz: float, damping_ratio: float, Ke, Be, plant_inertia, Kx) -> ImpedanceChoice:
    """``Mx``, ``Bx``, ``Kx`` whose contact mode against ``(Ke, Be)`` has the bandwidth
    ``bandwidth_hz`` and damping ratio ``damping_ratio`` on every axis (the rule: the
    module docstring).

    Parameters
    ----------
    bandwidth_hz, damping_ratio : float
        The contact mode's natural frequency (Hz, > 0) and damping ratio (> 0).
    Ke, Be : number or 6 numbers
        The environment's stiffness (> = 0) and damping (>= 0) per axis.
    plant_inertia : 6 numbers
        The plant's own inertia per axis (kg; kg m^2): the floor of ``Mx``.
    Kx : number or 6 numbers
        The stiffness to keep (> 0) where the floor does not hold.

    Raises
    ------
    ValueError
        A value out of its range, or an axis whose ``Bx`` would not be positive (named).
    """
    f, zeta = float(bandwidth_hz), float(damping_ratio)
    if not (np.isfinite(f) and f > 0.0):
        raise ValueError(f"the bandwidth must be a positive number of Hz, got {bandwidth_hz}")
    if not (np.isfinite(zeta) and zeta > 0.0):
        raise ValueError(f"the damping ratio must be a positive number, got {damping_ratio}")
    Ke, Be, Kx = diag6(Ke, "Ke"), diag6(Be, "Be"), diag6(Kx, "Kx")
    m = np.asarray(plant_inertia, float).reshape(6)
    if not (np.all(Kx > 0.0) and np.all(np.isfinite(Kx))):
        raise ValueError(f"Kx must be positive, got {Kx.tolist()}")
    if np.any(Ke < 0.0) or np.any(Be < 0.0) or not np.all(m > 0.0):
        raise ValueError("Ke and Be must be >= 0 and the plant's inertia > 0 on every axis")
    wn = 2.0 * np.pi * f
    Mx = np.maximum(m, (Kx + Ke) / wn**2)
    floored = m >= (Kx + Ke) / wn**2
    Kx = Mx * wn**2 - Ke
    Bx = 2.0 * zeta * wn * Mx - Be
    for i in np.flatnonzero(Bx <= 0.0):
        raise ValueError(f"axis {AXES[i]}: the environment's damping Be = {Be[i]:g} alone damps "
                         f"the contact mode more than a damping ratio of {zeta:g} "
                         f"(Bx = 2 zeta w_n Mx - Be = {Bx[i]:.4g} is not positive); ask for a "
                         "larger damping ratio or bandwidth")
    return ImpedanceChoice(ImpedanceModel(Mx, Bx, Kx), f, zeta, Ke, Be, m, floored)


def contact_mode_poles(imp: ImpedanceModel, Ke, Be) -> np.ndarray:
    """The poles of each axis's contact mode ``Mx s^2 + (Bx + Be) s + (Kx + Ke)`` (6 x 2,
    complex, 1/s, sorted by imaginary part), by python-control (the eigenvalues of the
    mode's state-space form): the check of :func:`choose_impedance`."""
    import control as ct

    Ke, Be = diag6(Ke, "Ke"), diag6(Be, "Be")
    poles = []
    for i in range(6):
        A = [[0.0, 1.0], [-(imp.Kx[i] + Ke[i]) / imp.Mx[i], -(imp.Bx[i] + Be[i]) / imp.Mx[i]]]
        p = np.asarray(ct.ss(A, [[0.0], [1.0 / imp.Mx[i]]], [[1.0, 0.0]], [[0.0]]).poles(), complex)
        poles.append(sorted(p, key=lambda c: (c.imag, c.real)))
    return np.array(poles)
