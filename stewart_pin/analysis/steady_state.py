r"""Steady state beside the final sample: each case's equilibrium and its linear verdict.

A run's last sample is not its steady state: a loop with a slow unstable pole can look
settled at 1 s and diverge later (Eq. 13 on an asymmetric wrench reports "ok" at
1 s and diverges at about 3.9 s). :func:`steady_state_table` puts beside each case's final
sample the closed loop's equilibrium in contact and the stability of its linearization
there (:class:`~stewart_pin.analysis.stability.ClosedLoop`: the same equilibrium and poles as
``stewart-pin stability``), and says whether the case reached that steady state:

``settled`` is true when, and only when, the run ended ok, its linearized loop is stable
(:data:`~stewart_pin.analysis.stability.STABLE_MARGIN`), and its final contact force is within
:data:`SETTLED_TOLERANCE` of the equilibrium force,

.. math:: \lVert F_e(t_{end}) - F_e^* \rVert \le 0.01\, \max(\lVert F_e^* \rVert, 1\ \mathrm N)

(the six components, N and N m, in one norm). A case with an unstable linear loop is
never settled, whatever its last sample says; a case without a linear model
(``acceleration = "true"``) or without an equilibrium gets ``linear_stable = NaN`` and
``settled = False`` with the reason.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np
import pandas as pd

from stewart_pin.analysis.stability import ClosedLoop
from stewart_pin.columns import WRENCH
from stewart_pin.control.laws import Law
from stewart_pin.errors import StewartPinError
from stewart_pin.model.loading import StewartModel
from stewart_pin.simulation.case import CaseResult

LOCAL_VERDICT = "the linear verdict is local"
"""What the reason of a case adds when its linear loop is stable but its run failed: the
verdict holds near the equilibrium only, the run went elsewhere."""
SETTLED_TOLERANCE = 0.01
"""Relative distance of the final force to the equilibrium force accepted as settled."""

FORCE_COLUMNS = WRENCH


def equilibrium_row(result: CaseResult, sm: StewartModel, controller: Law | None = None) -> dict:
    """One case's row: final force, equilibrium force, linear verdict, settled or not
    (``controller``: the case's law if already built, as its run used it)."""
    case = result.case
    final = (result.data[FORCE_COLUMNS].values[-1] if len(result.data)
             else np.full(6, np.nan))
    row = {"case": case.name, "law": case.law, "status": result.status,
           **{f"final_{c}": float(v) for c, v in zip(FORCE_COLUMNS, final)}}
    try:  # overflow (a diverged case's model) ends in "no linear verdict", not in warnings
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            loop = ClosedLoop(case, sm, controller)
            lin = loop.linearize(loop.equilibrium_within_reach(), continuous=False)  # as simulated
            X = lin.equilibrium
            Fe_eq = loop.env.wrench(X[:6], X[6:12])
            v = lin.verdict()
    except (StewartPinError, np.linalg.LinAlgError, ValueError, FloatingPointError) as err:
        row.update({f"equilibrium_{c}": np.nan for c in FORCE_COLUMNS})
        row.update(equilibrium_z_m=np.nan, linear_stable=np.nan, max_real_pole_per_s=np.nan,
                   final_to_equilibrium_N=np.nan, settled=False,
                   reason=f"no linear verdict: {err}")
        return row
    gap = float(np.linalg.norm(final - Fe_eq))
    within = gap <= SETTLED_TOLERANCE * max(float(np.linalg.norm(Fe_eq)), 1.0)
    settled = bool(result.status == "ok" and v.stable and within)
    reason = ("" if settled else
              f"the run did not end ok ({LOCAL_VERDICT})" if result.status != "ok" and v.stable else
              "the run did not end ok" if result.status != "ok" else
              f"linear loop unstable (pole {v.max_real_pole:+.3g} 1/s)" if not v.stable else
              f"final force {gap:.3g} N from the equilibrium's")
    row.update({f"equilibrium_{c}": float(f) for c, f in zip(FORCE_COLUMNS, Fe_eq)})
    row.update(equilibrium_z_m=float(X[2]), linear_stable=bool(v.stable),
               max_real_pole_per_s=float(v.max_real_pole), final_to_equilibrium_N=gap,
               settled=settled, reason=reason)
    return row


def steady_state_table(results: Iterable[CaseResult], sm: StewartModel) -> pd.DataFrame:
    """The steady state of every case beside its final sample, one row per case.

    Parameters
    ----------
    results : iterable of CaseResult
        Simulated cases (their ``case`` is linearized; the run's last sample is compared).
    sm : StewartModel
        The actual model (the plant).

    Returns
    -------
    pandas.DataFrame
        ``case``, ``law``, ``status``, ``final_Fe_x_N`` .. ``final_Fe_rz_Nm`` and ``equilibrium_Fe_x_N`` ..
        ``equilibrium_Fe_rz_Nm``,
        ``equilibrium_z_m``, ``linear_stable``, ``max_real_pole_per_s`` (1/s, of the loop as
        simulated), ``final_to_equilibrium_N``, ``settled``, ``reason`` (module docstring).
    """
    return pd.DataFrame([equilibrium_row(r, sm) for r in results])
