"""The closed loop in time: the environment, a case and its run on a kernel.

:mod:`~stewart_pin.simulation.environment` (the contact models) ->
:mod:`~stewart_pin.simulation.case` (:class:`~stewart_pin.simulation.case.Case`, its result, the
Python loop) -> :mod:`~stewart_pin.simulation.kernel` (the same loop compiled, ``cpp/``) ->
:mod:`~stewart_pin.simulation.dispatch` (``run_case``, ``run_cases``: the Python loop or a
compiled kernel, as a case says).
"""
