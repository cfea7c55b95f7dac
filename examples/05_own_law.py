"""Your own law beside the paper's: a law file, its run, its poles, against the built-in Eq. 10.

``studies/own_law/eq10_law.py`` writes Eq. 10 from its equation with only what a law is
given (``docs/own-controller.md``). This script runs it and the built-in Eq. 10 on the same
case, prints how far apart they are (rounding: ~1e-12 relative) and both loops' verdicts,
and writes their metrics side by side.

Run: ``python examples/05_own_law.py [OUT_DIR]`` (default ``./stewart-pin-out/examples``).
"""

import sys
from pathlib import Path

import numpy as np

import stewart_pin as sp
from stewart_pin.analysis.metrics import metrics_table

out = Path(sys.argv[1] if len(sys.argv) > 1 else "stewart-pin-out/examples")
out.mkdir(parents=True, exist_ok=True)
law_file = Path(__file__).resolve().parents[1] / "studies" / "own_law" / "eq10_law.py"
sm = sp.load_model()
Fd = [0, 0, -500, 0, 0, 0]
settings = dict(duration=0.2, params=sp.table1_estimates(), kernel="python")  # any kernel runs it
own = sp.Case.make(f"{law_file}:Eq10", Fd, name="own_eq10", law_options={"stiffness_scale": 1.0}, **settings)
builtin = sp.Case.make("eq10", Fd, name="eq10", **settings)

runs = [sp.run_case(case, sm) for case in (builtin, own)]
a, b = (r.data["Fe_z_N"].to_numpy() for r in runs)
print(f"{own.law} vs the built-in Eq. 10: contact force apart by at most "
      f"{np.abs(a - b).max() / np.abs(a).max():.2e} relative")
for case in (builtin, own):
    v = sp.linearize(case, sm).verdict()
    print(f"{case.name}: largest real part of a pole {v.max_real_pole:.6f} 1/s, stable: {v.stable}")
metrics = metrics_table(runs, None)
path = out / "own_law_metrics.csv"
metrics.to_csv(path, index=False)
print("wrote", path)
