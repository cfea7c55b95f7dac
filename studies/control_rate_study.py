"""How much the control rate matters: the paper's four cases at 1 kHz, 2 kHz and continuous.

Runs the main cases of ``studies/paper.toml`` with the law sampled at 1 kHz (the default,
1 ms integrator step), at 2 kHz (0.5 ms step) and in the continuous mode (the law at every
integrator step of 0.25 ms), and prints, per case, the largest difference of the contact
force Fe_z to the 1 kHz run over the whole run and at its end, and the overshoot.

Run: ``python studies/control_rate_study.py``.
"""

import dataclasses

import numpy as np

from stewart_pin.analysis.metrics import force_overshoot_pct
from stewart_pin.model.loading import load_model
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, study_path

RATES = (("1 kHz", 1e-3, 1000.0), ("2 kHz", 5e-4, 2000.0), ("continuous", 2.5e-4, None))


def main() -> None:
    sm = load_model()
    study = load_study(study_path("paper"))
    for case in study.in_group("main"):
        runs = {label: run_case(dataclasses.replace(case, dt=dt, control_rate=rate), sm)
                for label, dt, rate in RATES}
        base = runs["1 kHz"].data.set_index(np.round(runs["1 kHz"].data.t_s.values, 9))
        for label, r in runs.items():
            d = r.data.set_index(np.round(r.data.t_s.values, 9))
            common = base.index.intersection(d.index)
            diff = np.abs(d.loc[common, "Fe_z_N"].values - base.loc[common, "Fe_z_N"].values)
            print(f"{case.name:10s} {label:10s} {r.status:4s} final Fe_z {d.Fe_z_N.iloc[-1]:9.3f} N  "
                  f"overshoot {force_overshoot_pct(d.Fe_z_N.values):6.2f} %  "
                  f"max |dFe_z| to 1 kHz {diff.max():7.3f} N  at the end {diff[-1]:7.4f} N")


if __name__ == "__main__":
    main()
