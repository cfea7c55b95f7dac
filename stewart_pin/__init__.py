"""stewart-pin: impedance control of a Gough-Stewart platform, on a Pinocchio closed-chain model.

Data flows one way: :mod:`parameters` -> :mod:`geometry` (URDF writer) -> :mod:`model`
(loading) -> :mod:`kinematics`, :mod:`plant`, :mod:`dynamics` -> control, simulation,
stability, studies, export.
"""

__version__ = "0.1.0"
