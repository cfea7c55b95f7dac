"""A small Monte Carlo study of mass errors (6 trials, 0.2 s each) into a folder.

Run: ``python examples/04_small_montecarlo.py [OUT_DIR]``.
"""

import sys
from pathlib import Path

import pandas as pd

import stewart_pin as sp

out = Path(sys.argv[1] if len(sys.argv) > 1 else "stewart-pin-out/examples") / "montecarlo"
text = """
[study]
name = "small"
duration = 0.2

[task]
Fd = [0, 0, -500, 0, 0, 0]

[varying_stiffness]
gp_times_fd = 200.0
gi_times_fd = 2000.0

[montecarlo]
trials = 6
seed = 3
laws = ["eq10", "eq13"]

[montecarlo.errors.platform_mass]
distribution = "uniform"
low = -0.5
high = 0.5
"""
out.parent.mkdir(parents=True, exist_ok=True)
path = out.parent / "small_montecarlo.toml"
path.write_text(text)
sp.run_montecarlo(sp.load_montecarlo(path), out, workers=1)
summary = pd.read_csv(out / "summary.csv")  # one row per law and metric
print(summary.head(8).to_string(index=False))
print("wrote", sorted(p.name for p in out.iterdir() if not p.name.startswith(".")))
