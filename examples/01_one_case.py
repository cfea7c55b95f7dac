"""One case in code: Eq. 13 with the paper's wrong mass estimates, its poles, its figure.

Run: ``python examples/01_one_case.py [OUT_DIR]`` (default ``./stewart-pin-out/examples``).
"""

import sys
from pathlib import Path

import stewart_pin as sp

out = Path(sys.argv[1] if len(sys.argv) > 1 else "stewart-pin-out/examples")
sm = sp.load_model()
case = sp.Case.make("eq13", Fd=[0, 0, -500, 0, 0, 0], duration=0.5,
                    params=sp.table1_estimates(), gains=(0.4, 4.0))  # Gp, GI: one number per axis
result = sp.run_case(case, sm)
print(result.status, "final Fe_z = %.1f N" % result.data["Fe_z_N"].iloc[-1])

loop = sp.linearize(case, sm)  # control.StateSpace: loop.continuous, loop.discrete
v = loop.verdict()
print(f"linear loop ({v.model}): largest real part of a pole {v.max_real_pole:.2f} 1/s, "
      f"stable: {v.stable}")

from stewart_pin.outputs import plots  # noqa: E402  (figures return a Figure; save or show it)

print("wrote", sp.save_figure(plots.fig4_force([result], None, -500.0,
                                                plots.steady_contact_force(case)),
                              out / "one_case_force.png"))
