"""Steady state beside the final sample, and the sensitivity of a run to its start."""

import dataclasses

import numpy as np

from stewart_pin.analysis.sensitivity import sensitivity_table
from stewart_pin.analysis.steady_state import steady_state_table
from stewart_pin.columns import WRENCH
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.studies.reader import load_study, study_path


def test_unstable_loop_is_never_settled_and_stable_one_reaches_its_equilibrium(sm):
    """The literal reading on the asymmetric wrench has an unstable linear loop (a slow
    pole): at 0.3 s its run still ends ok, but it is not settled. Eq. 9 with the exact
    model is Eq. 4 exactly: its equilibrium force is Ke (Kx + Ke)^-1 Fd per axis."""
    study = load_study(study_path("asymmetric_wrench"))
    cases = [dataclasses.replace(study.case(n), duration=d) for n, d in
             (("eq13_leg", 0.3), ("reference", 1.0))]
    table = steady_state_table([run_case(c, sm) for c in cases], sm).set_index("case")
    leg, ref = table.loc["eq13_leg"], table.loc["reference"]
    assert leg.status == "ok" and leg.linear_stable == False and leg.max_real_pole_per_s > 0  # noqa: E712
    assert not leg.settled
    Fd = cases[1].Fd
    expected = 1e5 / (5000 + 1e5) * Fd  # spring-damper Ke = 1e5, Kx = 5000 on every axis
    got = np.array([ref[f"equilibrium_{c}"] for c in WRENCH])
    np.testing.assert_allclose(got, expected, rtol=1e-6)
    assert ref.linear_stable == True and ref.settled  # noqa: E712


def test_stable_case_is_reproducible_and_a_chaotic_one_is_not(sm):
    """Eq. 10 forgets its start; Eq. 13 with the simulator's accelerations at 1 kHz (the
    paper's gains) is chaotic here: a 1e-12 m change of the start changes its final force
    by far more than a millinewton."""
    study = load_study(study_path("paper"))
    eq10 = dataclasses.replace(study.case("eq10"), duration=0.5)
    chaotic = dataclasses.replace(study.case("eq13"), duration=1.0,
                                  gains=dataclasses.replace(study.case("eq13").gains,
                                                            acceleration="true"))
    table = sensitivity_table([run_case(eq10, sm), run_case(chaotic, sm)], sm).set_index("case")
    assert table.loc["eq10"].reproducible and table.loc["eq10"].final_force_spread_N < 1e-6
    assert not table.loc["eq13"].reproducible
    assert "not reproducible" in table.loc["eq13"].note


def test_batched_reruns_are_the_runs_one_by_one(sm):
    """The reruns of compiled cases in one batch on two threads (``run_all``) are each the
    run of that case alone, bit for bit, in order; a Python-kernel case among them too."""
    from stewart_pin.analysis.sensitivity import perturbed_cases, run_all

    study = load_study(study_path("paper"))
    results = [run_case(dataclasses.replace(study.case(n), duration=0.2), sm)
               for n in ("eq9", "eq13")]
    cases = [c for r in results for c in perturbed_cases(r, sm)]
    cases.append(dataclasses.replace(cases[0], kernel="python", duration=0.02))
    batch = run_all(cases, sm)
    assert all(r.case is c for r, c in zip(batch, cases)) and len(batch) == len(cases)
    for case, got in zip(cases, batch):
        alone = run_case(case, sm)
        assert got.status == alone.status and got.data.equals(alone.data)


def test_reruns_and_verdicts_with_the_runs_laws_are_those_with_laws_built_again(sm):
    """A law does not depend on the start: the reruns and the linear verdicts given each
    run's law (as ``run_study`` does) are bit for bit those that build it again, compiled
    and on the Python kernel."""
    from stewart_pin.analysis.steady_state import equilibrium_row
    from stewart_pin.simulation.case import build_controller

    study = load_study(study_path("paper"))
    cases = [dataclasses.replace(study.case("eq13"), duration=0.2),
             dataclasses.replace(study.case("eq9"), duration=0.02, kernel="python")]
    results = [run_case(c, sm) for c in cases]
    laws = [build_controller(c, sm) for c in cases]
    given = sensitivity_table(results, sm, controllers=laws, threads=1)
    built = sensitivity_table(results, sm)
    assert given.equals(built) and list(given.case) == ["eq13", "eq9"]
    for result, law in zip(results, laws):
        with_law, alone = equilibrium_row(result, sm, law), equilibrium_row(result, sm)
        assert with_law.keys() == alone.keys() and np.isfinite(with_law["max_real_pole_per_s"])
        for key, value in alone.items():
            assert with_law[key] == value or (value != value and with_law[key] != with_law[key]), key
