"""How far Eq. 13's proportional gain can go: the linear verdict over Gp |Fd|.

Run: ``python examples/03_gain_sweep.py``.
"""

import numpy as np

import stewart_pin as sp
from stewart_pin.analysis.stability import ClosedLoop, GainSweep

sm = sp.load_model()
case = sp.Case.make("eq13", Fd=[0, 0, -500, 0, 0, 0], params=sp.table1_estimates(),
                    gains=(0.4, 4.0))
sweep = GainSweep(ClosedLoop(case, sm))  # the equilibrium is found once
for gp_times_fd in (50.0, 200.0, 400.0, 800.0, 1600.0):
    cont, disc = sweep.verdicts(gp_times_fd / 500.0, 4.0)
    print(f"Gp |Fd| = {gp_times_fd:6.0f}: sampled loop stable {disc.stable!s:5}, "
          f"largest real part {disc.max_real_pole:8.2f} 1/s; continuous {cont.stable}")
assert np.isfinite(disc.max_real_pole)
