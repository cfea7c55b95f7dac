"""What a run or a linearized loop says: metrics, stability, steady state, sensitivity.

:mod:`~stewart_pin.analysis.metrics` (one row of numbers per case),
:mod:`~stewart_pin.analysis.stability` (the loop linearized with python-control, its poles),
:mod:`~stewart_pin.analysis.linear_fast` (the same verdict in numpy, for Monte Carlo trials),
:mod:`~stewart_pin.analysis.steady_state` (each case's equilibrium),
:mod:`~stewart_pin.analysis.sensitivity` (reruns under a small change of the start),
:mod:`~stewart_pin.analysis.sensing_floor` (where an ideal law that senses only leg lengths settles).
"""
