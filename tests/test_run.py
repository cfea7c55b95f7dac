"""Running a study in the library: tables beside the linear verdict of each loop."""

import dataclasses

import numpy as np
import pandas as pd

import stewart_pin as sp
from stewart_pin.analysis.metrics import case_metrics
from stewart_pin.studies.run import linear_verdicts


def test_an_unstable_loop_is_never_reported_settled(sm):
    """Issue 9's asymmetric wrench: Eq. 13 (literal Eq. 12) with the Table 1 estimates has a
    pole at about +0.9 1/s, slow enough that a 1 s run looks settled by its time series."""
    case = sp.Case.make("eq13", Fd=[40, -25, -500, 10, -6, 4], duration=1.0,
                        params=sp.table1_estimates(), gains=(0.4, 4.0), name="asym")
    study = dataclasses.make_dataclass("S", [("cases", tuple), ("reference", object)])((case,), None)
    run = sp.run_study(study, sm)
    row = run.metrics.iloc[0]
    assert row["status"] == "ok"
    assert case_metrics(run.results[0])["settled"]  # the time series alone says settled ...
    assert row["linear_stable"] == False and 0.5 < row["max_real_pole_per_s"] < 2.0  # noqa: E712
    assert not row["settled"] and np.isnan(row["settling_time_s"])  # ... the table does not


def test_a_loop_without_linear_model_has_an_empty_verdict(sm):
    true_acc = sp.Case.make("eq13", Fd=[0, 0, -500, 0, 0, 0], duration=0.05,
                            params=sp.table1_estimates(),
                            gains=sp.VaryingStiffnessGains(0.4, 4.0, "true"), name="true_acc")
    exact = sp.Case.make("eq9", Fd=[0, 0, -500, 0, 0, 0], duration=0.05, name="ref")
    results = [sp.run_case(c, sm) for c in (true_acc, exact)]
    table = linear_verdicts(results, sm).set_index("case")
    assert pd.isna(table.loc["true_acc", "linear_stable"])
    assert "filtered" in table.loc["true_acc", "steady_state_reason"]
    assert table.loc["ref", "linear_stable"] == True  # noqa: E712
    assert table.loc["ref", "max_real_pole_per_s"] < 0


def test_an_interrupt_after_the_last_case_keeps_every_case(sm, monkeypatch):
    """Ctrl-C while the equilibria are being found (after every case ran): the run raised
    carries every finished case, marked interrupted, and its metrics table is complete
    without the linear columns."""
    import pytest

    from stewart_pin.analysis import steady_state
    from stewart_pin.studies import run as run_mod

    def interrupted(result, sm, controller=None):  # a case's verdict, found beside the runs
        raise KeyboardInterrupt

    monkeypatch.setattr(steady_state, "equilibrium_row", interrupted)
    cases = tuple(sp.Case.make(law, Fd=[0, 0, -500, 0, 0, 0], duration=0.02, name=law,
                               params=None if law == "eq9" else sp.table1_estimates())
                  for law in ("eq9", "eq10"))
    study = dataclasses.make_dataclass("S", [("cases", tuple), ("reference", object)])(cases, "eq9")
    with pytest.raises(run_mod.StudyInterrupted) as stop:
        run_mod.run_study(study, sm)
    run = stop.value.run
    assert run.interrupted and [r.case.name for r in run.results] == ["eq9", "eq10"]
    assert list(run.metrics.case) == ["eq9", "eq10"] and "linear_stable" not in run.metrics


def test_meanwhile_runs_beside_the_reruns_and_the_run_is_the_same(sm):
    """``meanwhile`` is called once every case ran and the linear verdicts are in, before
    the reruns' columns; the run it belongs to ends with the same tables as without it."""
    cases = tuple(sp.Case.make(law, Fd=[0, 0, -500, 0, 0, 0], duration=0.05, name=law,
                               params=None if law == "eq9" else sp.table1_estimates())
                  for law in ("eq9", "eq10"))
    study = dataclasses.make_dataclass("S", [("cases", tuple), ("reference", object)])(cases, "eq9")
    seen = []

    def meanwhile(run):
        seen.append(([r.case.name for r in run.results], run.linear is not None, run.sensitivity))

    run = sp.run_study(study, sm, meanwhile=meanwhile)
    assert seen == [(["eq9", "eq10"], True, None)]
    alone = sp.run_study(study, sm)
    drop = ["wall_time_s"]
    assert run.metrics.drop(columns=drop).equals(alone.metrics.drop(columns=drop))
    assert "final_force_spread_N" in run.metrics and "linear_stable" in run.metrics
