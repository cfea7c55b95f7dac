"""A study's own figures: titled by the study's name (the paper's figure numbers only for
``stewart-pin paper``), the cases' labels in the legend, and Eq. 4's exact response drawn
only where it is the exact response of the run (checked against the exact-model reference
run, Eq. 9 with the actual parameters, which follows Eq. 4)."""

import numpy as np
import pytest

from stewart_pin import columns as col
from stewart_pin.analysis.metrics import exact_response_gap, impedance_model_prediction
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.outputs import report
from stewart_pin.studies.reader import load_study
from stewart_pin.studies.run import run_study

STUDY = """
[study]
name = "my_bench"
duration = 0.3
kernel = "taskspace"

[environment]
{environment}

[task]
Fd = [0, 0, -500, 0, 0, 0]

[[case]]
name = "reference"
law = "eq9"
params = "exact"

[[case]]
name = "linear"
law = "eq10"
params = "exact"
"""
TWO_SIDED = 'kind = "spring_damper"'
ONE_SIDED_AWAY = 'kind = "unilateral"\nlocation = [0, 0, 0.502, 0, 0, 0]'


def _run(tmp_path, environment):
    path = tmp_path / "study.toml"
    path.write_text(STUDY.format(environment=environment))
    study = load_study(path)
    sm = study.plant.load()
    return run_study(study, sm, linear=False, sensitivity=False)


def _figures(run, tmp_path, monkeypatch, paper=False):
    from stewart_pin.outputs import plots

    drawn = {}
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: drawn.setdefault(path.name, fig))
    notes = report.write_figures(run, tmp_path, paper=paper)
    return drawn, notes


@pytest.mark.parametrize("environment, exact", [(ONE_SIDED_AWAY, False), (TWO_SIDED, True)],
                         ids=["one_sided_away", "two_sided_at_x0"])
def test_the_exact_response_is_drawn_only_where_it_is_the_runs(tmp_path, monkeypatch, environment, exact):
    run = _run(tmp_path, environment)
    ref = run.result("reference")
    x0 = Kinematics(run.model).x0
    assert (exact_response_gap(ref.case, x0) is None) == exact
    # the independent check: the exact-model reference follows Eq. 4, so the prediction is
    # its force where exact and far from it where not
    t = ref.data[col.TIME].to_numpy()
    prediction = impedance_model_prediction(ref.case, t)[col.FORCE_Z].to_numpy()
    force = ref.data[col.FORCE_Z].to_numpy()
    difference = np.max(np.abs(prediction - force)) / np.max(np.abs(force))
    # (where exact, within the 1 kHz sampling's 1 %; where not, a different curve)
    assert difference < 0.02 if exact else difference > 0.2, difference
    drawn, notes = _figures(run, tmp_path, monkeypatch)
    labels = [line.get_label() for line in drawn["fig4_force.png"].axes[0].get_lines()]
    assert any("exact response" in label for label in labels) == exact
    texts = " ".join(t.get_text() for t in drawn["fig4_force.png"].axes[0].texts)
    if exact:
        assert not any("fig4" in n for n in notes) and "not drawn" not in texts
    else:
        assert any("fig4" in n and "one-sided" in n for n in notes)
        assert "not drawn" in texts and "one-sided" in texts


def test_a_studys_figures_carry_its_name_and_the_paper_figures_their_numbers(tmp_path, monkeypatch):
    run = _run(tmp_path, TWO_SIDED)
    drawn, _ = _figures(run, tmp_path, monkeypatch)
    for name in ("fig3_motion.png", "fig4_force.png"):
        title = drawn[name].axes[0].get_title()
        assert title.startswith("my_bench -- ") and "Fig." not in title
        labels = " ".join(line.get_label() for line in drawn[name].axes[0].get_lines())
        assert "reference (" in labels and "linear (" in labels  # the cases' labels
    paper, _ = _figures(run, tmp_path, monkeypatch, paper=True)
    assert paper["fig3_motion.png"].axes[0].get_title().startswith("Fig. 3 -- ")
    assert paper["fig4_force.png"].axes[0].get_title().startswith("Fig. 4 -- ")
