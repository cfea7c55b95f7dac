"""A shipped study run to DataFrames: the paper's four cases of Section 4 (0.3 s each).

Run: ``python examples/02_study_tables.py [OUT_DIR]``.
"""

import dataclasses
import sys
from pathlib import Path

import stewart_pin as sp

out = Path(sys.argv[1] if len(sys.argv) > 1 else "stewart-pin-out/examples")
study = sp.load_study(sp.study_path("paper"))
main = [dataclasses.replace(c, duration=0.3) for c in study.in_group("main")]
study = dataclasses.replace(study, cases=tuple(main))
run = sp.run_study(study, sp.load_model())
print(run.metrics[["case", "law", "status", "final_force_z_N"]].to_string(index=False))
print(run.timeseries.groupby("case")["Fe_z_N"].min())  # one table, every case
out.mkdir(parents=True, exist_ok=True)
run.metrics.to_csv(out / "study_metrics.csv", index=False)
print("wrote", out / "study_metrics.csv")
