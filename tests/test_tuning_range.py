"""``tune`` over a believed range of the plant's stiffness (stewart_pin.studies.tuning):
the worst case over the range, checked against python-control's verdict at the range's end
(stewart_pin.analysis.stability.linear_verdict, an independent linearization) and against
the single-stiffness tuning the range contains."""

from __future__ import annotations

import dataclasses
import textwrap

import numpy as np
import pytest
from helpers import assert_one_line_error, run_in_process

from stewart_pin.analysis.stability import linear_verdict
from stewart_pin.simulation.case import build_controller
from stewart_pin.simulation.environment import believed_environment
from stewart_pin.studies.reader import load_study
from stewart_pin.studies.tuning import plant_cases, tune, with_plant_stiffness, with_rho

STUDY = textwrap.dedent("""
    [study]
    name = "integral_range"
    duration = 0.3
    dt = 0.001
    control_rate = 1000.0

    [environment]
    kind = "spring_damper"
    Ke = 1e5
    Be = 50.0

    [task]
    Fd = [0.0, 0.0, -300.0, 0.0, 0.0, 0.0]

    [estimates.table1]
    platform_mass = 10.0
    upper_leg_mass = 1.5
    lower_leg_mass = 5.0

    [[case]]
    name = "integral"
    law = "eq10_integral"
    params = "table1"
""")
LOW, HIGH = 1e5, 1e6


@pytest.fixture()
def study(tmp_path):
    (tmp_path / "s.toml").write_text(STUDY)
    return load_study(tmp_path / "s.toml")


def test_the_plant_feels_the_range_the_controller_keeps_its_belief(study, sm):
    case = study.case("integral")
    plants = plant_cases(case, (LOW, HIGH), 3)
    np.testing.assert_allclose([p.environment.Ke[2] for p in plants], [1e5, 10 ** 5.5, 1e6], rtol=1e-12)
    for p in plants:  # every axis scaled alike; the design reads the study's stiffness
        np.testing.assert_allclose(p.environment.Ke / case.environment.Ke, p.environment.Ke[2] / 1e5)
        np.testing.assert_array_equal(believed_environment(p.environment).Ke, case.environment.Ke)
        a, b = build_controller(p, sm), build_controller(case, sm)
        np.testing.assert_array_equal(a.compiled_constants().values["KI"], b.compiled_constants().values["KI"])
    # a plant so soft that the gain rule's sigma (slowest_decay_rate) changes with Ke: the
    # controller that knew it would differ, the one that believes the study's does not
    soft = with_plant_stiffness(case, 100.0)
    knows = dataclasses.replace(soft, environment=dataclasses.replace(soft.environment, believed=None))
    KI = build_controller(case, sm).compiled_constants().values["KI"]
    np.testing.assert_array_equal(build_controller(soft, sm).compiled_constants().values["KI"], KI)
    assert not np.allclose(build_controller(knows, sm).compiled_constants().values["KI"], KI)


@pytest.mark.slow
def test_a_candidate_unstable_at_the_range_end_is_not_admissible(study, sm):
    case = study.case("integral")
    alone = tune(study, "integral", sm).table.set_index("rho")
    ranged = tune(study, "integral", sm, believed_ke=(LOW, HIGH), points=2).table.set_index("rho")
    high = with_plant_stiffness(case, HIGH)
    flipped = [rho for rho in alone.index if alone.admissible[rho] and not ranged.admissible[rho]]
    assert flipped, "some rho admissible at the study's Ke must fail at the range's end"
    for rho in alone.index:
        # python-control's verdict on the plant at the end of the range (at rho and 2 rho)
        at_end = all(linear_verdict(with_rho(high, f * rho), sm).stable for f in (1.0, 2.0))
        assert bool(ranged.admissible[rho]) == (bool(alone.admissible[rho]) and at_end), rho
        if ranged.holds.fillna(False)[rho]:  # the worst case over a range holding the study's Ke
            assert ranged.rms_force_diff_to_reference_N[rho] >= alone.rms_force_diff_to_reference_N[rho]
            assert ranged.linear_max_real_pole_per_s[rho] >= alone.linear_max_real_pole_per_s[rho]


def test_a_bad_range_is_one_line(capsys, tmp_path):
    (tmp_path / "s.toml").write_text(STUDY)
    proc = run_in_process(capsys, "tune", tmp_path / "s.toml", "--case", "integral", "--out", tmp_path / "o",
                          "--believed-ke", "1e6", "1e5")
    assert_one_line_error(proc, "--believed-ke", "LOW < HIGH")
