r"""Global sensitivity: Sobol indices of the model errors, with SALib.

With ``[montecarlo] method = "sobol"`` a study's trials are not drawn at random from their
streams: they are the rows of Saltelli's sampling scheme (SALib's
:func:`SALib.sample.sobol.sample`, a scrambled Sobol sequence seeded with the study's
``seed``, first-order and total indices only) over the error sources the
``[montecarlo.errors.NAME]`` tables declare. Each table that is not ``fixed`` is one
*source*, a group of its components (one for a mass, three for a centre of mass, eighteen
for an anchor set): ``G`` sources and ``base_samples = N`` give ``N (G + 2)`` trials. A
row's component ``u`` in ``[0, 1)`` becomes the error through its table's inverse
distribution function (:meth:`~stewart_pin.montecarlo.error_parameters.Distribution.quantile`), so
every source keeps the distribution its table states.

After the trials, per law and per output, the first-order index ``S1`` (the share of the
output's variance that the source explains alone) and the total index ``ST`` (with all its
interactions), each with its 95 % confidence interval (SALib's
:func:`SALib.analyze.sobol.analyze`, bootstrap with 100 resamples), of two outputs:

``final_force_error_N``
    ``|Fe_z(end) - Fe_z,ref(end)|``: the run's final contact force against the exact-model
    reference's;
``max_real_pole_per_s``
    the largest real part of the poles of the loop as simulated (the stability margin).

The estimator needs every trial: where a law has a trial without the output (a run that did
not end ok, a loop without verdict), its indices are left empty and ``status`` says how many
trials lacked it. The table is ``sobol.csv`` (:data:`SOBOL_COLUMNS`), the figure
``sobol.png`` (:func:`stewart_pin.montecarlo.plots.sobol_figure`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .error_parameters import ERROR_PARAMETERS

OUTPUTS = ("final_force_error_N", "max_real_pole_per_s")
"""The outputs whose variance is apportioned."""
SOBOL_COLUMNS = ("law", "output", "source", "S1", "S1_conf", "ST", "ST_conf", "trials", "status")
"""``sobol.csv``: per law, output and source, the indices and the half-widths of their 95 %
confidence intervals (unitless shares of the output's variance), the trials used, and
``status`` (``ok``, or why the cells are empty)."""
CONF_LEVEL = 0.95
RESAMPLES = 100


def sources(errors: dict) -> list[str]:
    """The error tables that vary (every kind but ``fixed``), in registry order."""
    return [name for name in ERROR_PARAMETERS if name in errors and errors[name].kind != "fixed"]


def problem(errors: dict) -> dict:
    """SALib's problem: one variable per component of every source, grouped by source."""
    names, groups = [], []
    for name in sources(errors):
        p = ERROR_PARAMETERS[name]
        size = int(np.prod(p.shape)) if p.shape else 1
        names += [f"{name}[{k}]" for k in range(size)]
        groups += [name] * size
    return {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names),
            "groups": groups}


def trial_count(errors: dict, base_samples: int) -> int:
    """``N (G + 2)``: the trials Saltelli's scheme needs for first-order and total indices."""
    return base_samples * (len(sources(errors)) + 2)


def sample_matrix(errors: dict, base_samples: int, seed: int) -> np.ndarray:
    """The unit-cube rows of every trial (``trials x components``), in trial order."""
    from SALib.sample import sobol as saltelli  # SALib loads only for a Sobol study

    return saltelli.sample(problem(errors), base_samples, calc_second_order=False, scramble=True,
                           seed=seed)


def row_values(errors: dict, row: np.ndarray) -> dict[str, np.ndarray]:
    """One trial's draw of every source from its unit-cube row."""
    out, k = {}, 0
    for name in sources(errors):
        p = ERROR_PARAMETERS[name]
        size = int(np.prod(p.shape)) if p.shape else 1
        lognormal_offset = 0.0 if p.kind == "noise" else 1.0
        out[name] = errors[name].quantile(row[k:k + size], lognormal_offset)
        k += size
    return out


def outputs_table(trials: pd.DataFrame, reference_final_force: float) -> pd.DataFrame:
    """The outputs of every row of the trials table (NaN where the run did not give them)."""
    ok = trials["status"].isin(("ok",))
    error = (trials["final_force_z_N"] - reference_final_force).abs().where(ok)
    return pd.DataFrame({"trial": trials["trial"], "law": trials["law"],
                         "final_force_error_N": error,
                         "max_real_pole_per_s": trials["max_real_pole_per_s"]})


def indices_table(trials: pd.DataFrame, errors: dict, base_samples: int, laws, seed: int,
                  reference_final_force: float) -> pd.DataFrame:
    """``sobol.csv`` (:data:`SOBOL_COLUMNS`) from the trials table."""
    from SALib.analyze import sobol as sobol_analysis

    prob = problem(errors)
    names = sources(errors)
    needed = trial_count(errors, base_samples)
    values = outputs_table(trials, reference_final_force)
    rows = []
    for law in laws:
        mine = values[values["law"] == law].sort_values("trial")
        for output in OUTPUTS:
            y = mine[output].to_numpy(float)
            status = "ok"
            if len(mine) < needed or not np.array_equal(mine["trial"].to_numpy(), np.arange(needed)):
                status = f"{needed - mine['trial'].nunique()} of {needed} trials not stored"
            elif not np.all(np.isfinite(y)):
                status = f"{int((~np.isfinite(y)).sum())} of {needed} trials without {output}"
            elif np.var(y) == 0.0:
                status = f"{output} is the same in every trial (no variance to apportion)"
            if status != "ok":
                rows += [{"law": law, "output": output, "source": s, "trials": len(mine),
                          "status": status} for s in names]
                continue
            result = sobol_analysis.analyze(prob, y, calc_second_order=False, num_resamples=RESAMPLES,
                                            conf_level=CONF_LEVEL, seed=seed)
            for j, s in enumerate(names):
                rows.append({"law": law, "output": output, "source": s, "S1": float(result["S1"][j]),
                             "S1_conf": float(result["S1_conf"][j]), "ST": float(result["ST"][j]),
                             "ST_conf": float(result["ST_conf"][j]), "trials": len(mine), "status": "ok"})
    return pd.DataFrame(rows, columns=list(SOBOL_COLUMNS))
