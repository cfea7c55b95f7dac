"""The gain tuner (stewart_pin.studies.tuning, ``stewart-pin tune``) against independent checks:
the chosen gains' run against the impedance model's steady force, their margin against
python-control's own linearization, the grid scale against its stated meaning."""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest
from helpers import assert_one_line_error, run, run_in_process

from stewart_pin.analysis.stability import ClosedLoop, GainSweep, linear_verdict
from stewart_pin.columns import FORCE_Z
from stewart_pin.model.loading import load_model
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, study_path
from stewart_pin.studies.tuning import GI_GRID, GP_GRID, grid_scale, tune, with_gains

TIE = 0.01
"""The documented tie band of step 4, written here from the documentation, not read from the
code: "those within 1 % of the smallest RMS force difference to the reference are ties"
(docs/closed-loop.md, ``stewart-pin tune --help``)."""


def _chosen_as_step_4_says(best: dict, table) -> None:
    """The choice is, of the candidates that hold, one within 1 % (:data:`TIE`) of the
    smallest RMS difference, and of those the one whose slowest mode decays fastest."""
    held = table[table.holds.fillna(False).astype(bool)]
    assert sorted(held["rank"]) == list(range(1, len(held) + 1)) and table["rank"].notna().sum() == len(held)
    rms = held.rms_force_diff_to_reference_N
    ties = held[rms <= rms.min() * (1.0 + TIE)]
    assert best["rms_force_diff_to_reference_N"] in set(ties.rms_force_diff_to_reference_N)
    assert best["linear_max_real_pole_per_s"] == ties.linear_max_real_pole_per_s.min()


def _candidate(name: str, rms: float, pole: float, gp: float = 100.0, gi: float = 1000.0) -> dict:
    return {"name": name, "rms_force_diff_to_reference_N": rms, "linear_max_real_pole_per_s": pole,
            "gp_times_fd": gp, "gi_times_fd": gi}


def _order(rows: list[dict]) -> list[str]:
    from stewart_pin.studies.tuning import _in_order_of_choice

    ordered = _in_order_of_choice(rows, ("gp_times_fd", "gi_times_fd"))
    assert [r["rank"] for r in ordered] == list(range(1, len(rows) + 1))
    return [r["name"] for r in ordered]


def test_step_4_on_a_hand_made_table():
    """Smallest RMS 10.0 N, so the ties are RMS <= 10.1 N: ``a`` (10.0) and ``b`` (10.09, the
    faster slowest mode: first); ``c`` (10.2) decays fastest of all but is no tie, so it
    comes after them, then ``d`` (12.0), the non-ties by RMS; ``e`` ties ``a``'s RMS and pole
    with smaller gains, so it comes before ``a``."""
    rows = [_candidate("d", 12.0, -30.0), _candidate("a", 10.0, -5.0), _candidate("c", 10.2, -50.0),
            _candidate("b", 10.09, -8.0), _candidate("e", 10.0, -5.0, gp=50.0)]
    assert _order(rows) == ["b", "e", "a", "c", "d"]


@pytest.mark.parametrize("factor, first", [(1.0 + 0.9 * TIE, "fast"), (1.0 + 1.1 * TIE, "best_rms"),
                                           (1.0 + 0.1 * TIE, "fast"), (1.0 + 5 * TIE, "best_rms")])
def test_moving_a_candidate_across_the_tie_band_changes_the_pick(factor, first):
    """A candidate whose loop decays much faster than the best-following one is picked while its
    RMS difference is within 1 % of the smallest, and not once it is beyond."""
    rows = [_candidate("best_rms", 80.0, -2.0), _candidate("fast", 80.0 * factor, -9.0),
            _candidate("far", 100.0, -20.0)]
    assert _order(rows)[0] == first and _order(rows)[-1] == "far"


def _diagonal(m) -> np.ndarray:
    m = np.asarray(m, float)
    return np.diag(m) if m.ndim == 2 else m


@pytest.fixture(scope="module")
def sm():
    return load_model()


@pytest.fixture(scope="module")
def paper_tuning(sm):
    return tune(load_study(study_path("paper")), "eq13", sm)


@pytest.mark.slow
def test_the_chosen_gains_reach_the_impedance_models_force_and_keep_their_margin(sm, paper_tuning):
    study = load_study(study_path("paper"))
    case = study.case("eq13")
    best = paper_tuning.best
    assert best is not None
    tuned = with_gains(case, best["gp_times_fd"], best["gi_times_fd"])
    # Eq. 4 followed exactly settles at Ke (Kx + Ke)^-1 Fd along the push
    Ke, Kx = (_diagonal(m)[2] for m in (case.environment.Ke, case.impedance.Kx))
    expected = Ke / (Kx + Ke) * case.Fd[2]
    final = run_case(tuned, sm).data[FORCE_Z].iloc[-1]
    assert abs(final - expected) <= 0.01 * abs(expected)
    # the margin, by python-control's interconnection of the loop (not the sweep the screen used)
    for p, i in ((1, 1), (2, 1), (1, 2)):
        v = linear_verdict(with_gains(case, p * best["gp_times_fd"], i * best["gi_times_fd"]), sm)
        assert v.stable and v.max_real_pole < 0


@pytest.mark.slow
def test_every_candidate_is_tried_once_and_only_admissible_ones_are_simulated(paper_tuning):
    table = paper_tuning.table
    assert len(table) == (2 * len(GP_GRID)) * (2 * len(GI_GRID))
    assert not table.duplicated(["gp_times_fd", "gi_times_fd"]).any()
    admissible = table.admissible.astype(bool)
    assert (admissible == (table.linear_stable & table.stable_with_twice_gp & table.stable_with_twice_gi)).all()
    assert table.loc[~admissible, "status"].isna().all()
    assert table.loc[admissible, "status"].notna().all()
    held = table[table.holds.fillna(False).astype(bool)]
    assert (held.final_to_reference_pct <= 1.0).all() and held.settled.astype(bool).all()
    _chosen_as_step_4_says(paper_tuning.best, table)


@pytest.mark.slow
def test_the_paper_studys_gains_are_the_ones_tune_picks(paper_tuning):
    """``studies/paper.toml`` sets Eq. 13's gains to what the command finds for it."""
    case = load_study(study_path("paper")).case("eq13")
    best = paper_tuning.best
    assert _diagonal(case.gains.Gp) == pytest.approx(np.full(6, best["gp_times_fd"] / 500.0), rel=1e-12)
    assert _diagonal(case.gains.GI) == pytest.approx(np.full(6, best["gi_times_fd"] / 500.0), rel=1e-12)


@pytest.mark.slow
def test_the_grid_scale_gives_a_world_axis_reading_the_literal_readings_loop(sm):
    """On a push along one axis the six leg errors are equal, so ``task`` at the gains
    ``s g`` must have the poles of ``leg`` at ``g``."""
    case = load_study(study_path("paper")).case("eq13")
    task = dataclasses.replace(case, gains=dataclasses.replace(case.gains, error_space="task"))
    s = grid_scale(task, sm)
    assert grid_scale(case, sm) == 1.0 and 0 < s < 1
    for g_p, g_i in ((200.0, 2000.0), (50.0, 500.0)):
        leg = with_gains(case, g_p, g_i)
        world = with_gains(task, s * g_p, s * g_i)
        verdicts = [GainSweep(ClosedLoop(c, sm)).verdicts(c.gains.Gp, c.gains.GI)[1] for c in (leg, world)]
        assert verdicts[0].max_real_pole == pytest.approx(verdicts[1].max_real_pole, rel=1e-9)
        # the loop's own poles; those far left (|Re s| > 500 1/s, the sampled loop's fast
        # filter and hold) differ between readings and are not the loop gain's
        slow = [np.sort_complex(v.poles[v.poles.real > -500.0]) for v in verdicts]
        assert len(slow[0]) == len(slow[1]) >= 8
        assert np.allclose(slow[0], slow[1], atol=1e-6)


@pytest.mark.slow
def test_the_command_writes_the_table_and_a_snippet_that_the_study_file_takes(tmp_path, sm):
    out = tmp_path / "tuned"
    proc = run("tune", study_path("paper"), "--case", "eq13", "--out", out, "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    snippet = (out / "snippet.toml").read_text()
    gains = tomllib.loads(snippet)
    assert set(gains) == {"gp_times_fd", "gi_times_fd"}
    assert "gp_times_fd = " in proc.stdout and (out / "tuning.csv").exists()
    sets = [f"case.eq13.{k}={v!r}" for k, v in gains.items()]
    case = load_study(study_path("paper"), sets).case("eq13")
    assert _diagonal(case.gains.Gp) == pytest.approx(np.full(6, gains["gp_times_fd"] / 500.0))
    assert _diagonal(case.gains.GI) == pytest.approx(np.full(6, gains["gi_times_fd"] / 500.0))


@pytest.mark.parametrize("args, message", [
    (["--case", "nope"], "no case 'nope' (cases: reference, eq9"),
    (["--case", "eq10"], "case 'eq10' runs eq10: tune finds gains for eq13, eq10_integral, eq9_integral only"),
])
def test_a_case_it_cannot_tune_is_one_line(capsys, args, message):
    assert_one_line_error(run_in_process(capsys, "tune", str(study_path("paper")), *args), message)


INTEGRAL_STUDY = """
[study]
name = "integral_tune"
duration = 1.0

[task]
Fd = [0, 0, -500, 0, 0, 0]

[estimates.table1]
platform_mass = 10.0
upper_leg_mass = 1.5
lower_leg_mass = 5.0

[[case]]
name = "integral"
law = "eq10_integral"
params = "table1"
"""


@pytest.mark.parametrize("law", ["eq10_integral", "eq9_integral"])
def test_rho_of_an_integral_law_is_tuned_by_the_same_rule(tmp_path, sm, law):
    """Every ``rho`` of the grid tried once, only the admissible simulated; the choice holds,
    its final force is within 1 % of Eq. 4's ``Ke (Kx + Ke)^-1 Fd`` (476.19 N), python-control
    confirms it stable at ``rho`` and ``2 rho``, and the snippet's ``--set`` reaches the case."""
    from stewart_pin.studies.tuning import RHO_GRID, with_rho

    path = tmp_path / "integral.toml"
    path.write_text(INTEGRAL_STUDY.replace('law = "eq10_integral"', f'law = "{law}"'))
    study = load_study(path)
    result = tune(study, "integral", sm)
    assert list(result.table.rho) == list(RHO_GRID)
    assert (result.table.status.notna() == result.table.admissible).all()
    best = result.best
    assert best is not None and best["holds"]
    _chosen_as_step_4_says(best, result.table)
    case = with_rho(study.case("integral"), best["rho"])
    final = run_case(case, sm).data[FORCE_Z].iloc[-1]
    assert abs(final - 1e5 / (5000.0 + 1e5) * -500.0) < 0.01 * 476.19
    for factor in (1.0, 2.0):
        assert linear_verdict(with_rho(case, factor * best["rho"]), sm).stable
    setting = next(line for line in result.snippet().splitlines() if "--set" in line).split("--set ")[1]
    assert load_study(path, [setting]).case("integral").integral.rho == best["rho"]
