"""Exceptions of stewart-pin.

Every error a user can cause by bad input derives from :class:`StewartPinError`;
the command line prints its message on one line of stderr and exits non-zero.
"""


class StewartPinError(Exception):
    """Base class of the errors that name a bad input."""


class ParameterError(StewartPinError, ValueError):
    """A parameter set holds a value that makes no physical sense."""


class ModelError(StewartPinError):
    """A URDF or closure sidecar file cannot be turned into a closed-chain model."""


class KinematicsError(StewartPinError):
    """A pose or leg-length vector is out of reach, or a solver did not converge."""


class SimulationError(StewartPinError):
    """A simulation left the valid state space (stroke, closure, finite values)."""


class StudyError(StewartPinError):
    """A study file has an unknown key, a wrong type or a value out of range."""


class PluginError(StewartPinError):
    """A user's law or environment failed: its file, class and the sample time named."""
