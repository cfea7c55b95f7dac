"""The manipulator: its parameters, its URDF description, the loaded Pinocchio model.

:mod:`~stewart_pin.model.parameters` (the numbers, Table 1) -> :mod:`~stewart_pin.model.geometry`
(the URDF and closure sidecar written from them) -> :mod:`~stewart_pin.model.loading` (a URDF
and its closures loaded into Pinocchio) -> :mod:`~stewart_pin.model.kinematics` (closed-form
inverse kinematics, J), :mod:`~stewart_pin.model.dynamics` (the task-space dynamics, Eq. 1-3),
:mod:`~stewart_pin.model.plant` (the constrained dynamics as the simulated plant). Checks of a
description: :mod:`~stewart_pin.model.check`, :mod:`~stewart_pin.model.crosscheck` (a second
parser, yourdfpy); a drawing of a pose: :mod:`~stewart_pin.model.drawing`.
"""
