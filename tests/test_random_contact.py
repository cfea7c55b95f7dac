"""Random contact tasks: the step that follows each trial's plane (``dt = "auto"``), the trials
whose own reference cannot do the task (``no_reference``), and the shipped studies on the three
plants (their ranges the paper platform's scaled as their headers say, one trial of each run)."""

import math
import tomllib

import numpy as np
import pytest

from stewart_pin.errors import StudyError
from stewart_pin.simulation.environment import MAX_CONTACT_STEP
from stewart_pin.studies.reader import load_study, study_path

AUTO = """
[study]
name = "auto"
duration = 0.01
dt = "auto"
control_rate = {rate}
[environment]
kind = "{kind}"
Ke = {Ke}
{extra}
[task]
{task}
[[case]]
name = "eq9"
law = "eq9"
params = "exact"
"""


def auto_study(tmp_path, Ke, rate=1000.0, kind="plane", extra="normal = [0.0, 0.0, -1.0]\npoint = [0.0, 0.0, 0.51]",
               task="press = 100.0"):
    path = tmp_path / "auto.toml"
    path.write_text(AUTO.format(rate=rate, kind=kind, Ke=Ke, extra=extra, task=task))
    return load_study(path)


@pytest.mark.parametrize("Ke", [5e3, 4.9e6, 5.1e6, 1e7, 8e7])
def test_auto_step_is_the_largest_divisor_of_the_period_within_the_rule(tmp_path, Ke):
    """``dt = "auto"``: ``T / k`` with the smallest whole ``k`` keeping ``sqrt(Ke / m) dt`` within
    the rule, ``m`` the paper platform's 20 kg (computed here from the rule's statement)."""
    study = auto_study(tmp_path, Ke)
    dt = study.cases[0].dt
    w, T = math.sqrt(Ke / 20.0), 1e-3
    k = round(T / dt)
    assert math.isclose(dt * k, T, rel_tol=1e-12)
    assert w * dt <= MAX_CONTACT_STEP * (1 + 1e-12)
    assert k == 1 or w * T / (k - 1) > MAX_CONTACT_STEP
    assert study.resolved["study"]["dt"] == dt and study.resolved["study"]["dt_rule"] == "auto"


def test_a_step_that_is_neither_a_number_nor_auto(tmp_path):
    path = tmp_path / "auto.toml"
    path.write_text(AUTO.format(rate=1000.0, kind="plane", Ke=1e5, extra="", task="press = 100.0")
                    .replace('dt = "auto"', 'dt = "fast"'))
    with pytest.raises(StudyError, match=r'\[study\] dt must be a positive number \(s\) or "auto", got .fast.'):
        load_study(path)


@pytest.mark.parametrize("kind, extra, rate, task, pattern", [
    ("spring_damper", "", 1000.0, 'Fd = [0.0, 0.0, -100.0, 0.0, 0.0, 0.0]', r'dt = "auto".*kind = "plane"'),
    ("plane", "normal = [0.0, 0.0, -1.0]\npoint = [0.0, 0.0, 0.51]", '"continuous"', "press = 100.0",
     r'dt = "auto".*control_rate'),
])
def test_auto_step_errors(tmp_path, kind, extra, rate, task, pattern):
    with pytest.raises(StudyError, match=pattern) as err:
        auto_study(tmp_path, 1e5, rate=rate, kind=kind, extra=extra, task=task)
    assert "\n" not in str(err.value)


NO_REFERENCE_STUDY = """
[study]
name = "beyond"
duration = 0.4
dt = 0.001
control_rate = 1000.0
kernel = "taskspace"
[environment]
kind = "plane"
normal = [0.0, 0.0, -1.0]
point = [0.0, 0.0, 0.502]
Ke = 5e3
Be = 50.0
[task]
press = 300.0
start = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]
[montecarlo]
trials = 2
seed = 1
laws = ["eq9", "eq9_integral"]
[montecarlo.vary."task.press"]
distribution = "choice"
values = [300.0, 4000.0, 5.0]
[montecarlo.errors.platform_mass]
distribution = "uniform"
low = -0.1
high = 0.1
"""


def test_a_task_beyond_the_platform_has_no_reference_and_is_left_out(tmp_path, sm):
    """A trial pressing 4000 N into a 5e3 N/m plane 2 mm ahead: its reference leaves the legs'
    stroke, so its rows say ``no_reference`` with the reference's reason and no figure; one
    pressing 5 N, less than Kx times the gap (10 N): its reference never touches, no_reference
    too; the 300 N trial's rows are judged, and the summaries count only them."""
    import pandas as pd

    from stewart_pin.montecarlo.parsing import load_montecarlo
    from stewart_pin.montecarlo.summaries import summary_table
    from stewart_pin.montecarlo.tasks import sample_tasks
    from stewart_pin.montecarlo.trial import NO_REFERENCE, rows_frame, run_trial
    from stewart_pin.robustness.findings import task_summary

    path = tmp_path / "beyond.toml"
    path.write_text(NO_REFERENCE_STUDY)
    mc = load_montecarlo(path)
    presses = {t: sample_tasks(mc.varies, mc.seed, t)["task.press"] for t in range(40)}
    far = next(t for t, p in presses.items() if p == 4000.0)
    near = next(t for t, p in presses.items() if p == 300.0)
    light = next(t for t, p in presses.items() if p == 5.0)
    rows = run_trial(mc, far, sm)["rows"] + run_trial(mc, near, sm)["rows"] + run_trial(mc, light, sm)["rows"]
    table = rows_frame(rows)
    free = table[table["trial"] == light]
    assert (free["status"] == NO_REFERENCE).all() and free["reason"].str.contains("out of contact").all()
    table = table[table["trial"] != light]
    beyond = table[table["trial"] == far]
    assert (beyond["status"] == NO_REFERENCE).all()
    assert beyond["reason"].str.contains("reference .*out_of_reach.*stroke", regex=True).all()
    assert beyond["final_force_z_N"].isna().all() and beyond["linear_stable"].isna().all()
    judged = table[table["trial"] == near]
    assert (judged["status"] == "ok").all()
    summary = summary_table(table, mc.laws)
    assert (summary["trials"] == 1).all()
    t = table.assign(study="beyond", holds=table["status"] == "ok")
    tasks = task_summary(pd.DataFrame(t))
    assert (tasks["trials"] == 1).all() and (tasks["trials_no_reference"] == 1).all()


PLANTS = {"random_tasks": None, "random_tasks_motion_platform": "hexapods/motion_platform",
          "random_tasks_precision_hexapod": "hexapods/precision_hexapod"}


def _stroke(sm) -> float:
    """The model's mean leg stroke (m), from its prismatic joints' limits."""
    from stewart_pin.model.kinematics import Kinematics

    stroke = Kinematics(sm).stroke
    return float(np.mean(stroke[:, 1] - stroke[:, 0]))


def _vary(data: dict, key: str) -> dict:
    return data["montecarlo"]["vary"][key]


def test_hexapod_tasks_are_the_paper_platforms_made_similar():
    """The hexapods' random contact tasks are the paper platform's made dynamically similar, as
    their headers say: lengths scaled by ``L``, the stroke over the paper's (capped at 1), times
    by ``sqrt(L)``; Mx the paper's multiple of each plant's task-space mass per axis
    (Pinocchio's, at home; to the files' rounding, 3 %), ``Kx / Mx`` the paper's over ``L``,
    ``Bx / Mx`` over ``sqrt(L)``; the stiffnesses scaled by Kx over the paper's, the forces by
    that times ``L``, the dampings by the force over the speed; duration and control rate by
    the time; the other draws the same."""
    from stewart_pin.model.dynamics import TaskSpaceDynamics
    from stewart_pin.montecarlo.parsing import load_montecarlo

    def loaded(name):
        study = load_montecarlo(study_path(f"contact/{name}"))
        sm = study.plant.load()
        dyn = TaskSpaceDynamics(sm)
        return study, sm, np.diag(dyn.mass_matrix(dyn.kin.x0)), study.cases["eq9"].impedance

    files = {name: tomllib.loads(study_path(f"contact/{name}").read_text()) for name in PLANTS}
    paper = files["random_tasks"]
    _, sm0, M0, imp0 = loaded("random_tasks")
    for name in ("random_tasks_motion_platform", "random_tasks_precision_hexapod"):
        data = files[name]
        study, sm, M, imp = loaded(name)
        length = min(1.0, _stroke(sm) / _stroke(sm0))
        time = math.sqrt(length)
        np.testing.assert_allclose(imp.Mx / M, imp0.Mx / M0, rtol=0.03)
        np.testing.assert_allclose(imp.Kx / imp.Mx, imp0.Kx / imp0.Mx / length, rtol=1e-9)
        np.testing.assert_allclose(imp.Bx / imp.Mx, imp0.Bx / imp0.Mx / time, rtol=1e-3)  # 4 digits
        stiffness = float(imp.Kx[0] / imp0.Kx[0])
        for key, factor in (("environment.Ke", stiffness), ("task.press", stiffness * length)):
            for end in ("low", "high"):
                assert math.isclose(_vary(data, key)[end], factor * _vary(paper, key)[end], rel_tol=1e-9), (name, key)
        believed, believed0 = data["environment"]["believed"], paper["environment"]["believed"]
        assert math.isclose(believed["Ke"], stiffness * believed0["Ke"], rel_tol=1e-9)
        assert math.isclose(believed["Be"], stiffness * time * believed0["Be"], rel_tol=1e-3)
        # the same number of control samples, at a period rounded to 0.01 ms (1.2 % off the scaled one)
        assert math.isclose(data["study"]["duration"] * data["study"]["control_rate"],
                            paper["study"]["duration"] * paper["study"]["control_rate"], rel_tol=1e-12)
        assert math.isclose(data["study"]["control_rate"], paper["study"]["control_rate"] / time, rel_tol=0.015)
        for key in ("environment.normal", "environment.friction", "sensing.force_cutoff_hz", "sensing.delay_samples"):
            assert _vary(data, key) == _vary(paper, key), (name, key)
        assert data["montecarlo"]["errors"] == paper["montecarlo"]["errors"]
        assert data["montecarlo"]["laws"] == paper["montecarlo"]["laws"]


def test_one_random_contact_trial_on_each_plant():
    """Trial 0 of each shipped study (the plant's model loaded, its step from the drawn plane):
    every law runs; Eq. 9 + integral ends within 1 % of the trial's own reference's normal
    force with a stable linear loop; the trial's step obeys the rule. The three trials draw
    the same task made similar (the same seed and scaled ranges): their references' final
    normal forces are the paper platform's times each file's force scale, to 1 % (the
    geometries differ; the similarity is in Mx / M, the frequencies and the weights)."""
    from stewart_pin.model.groups import plant_values
    from stewart_pin.montecarlo.parsing import load_montecarlo
    from stewart_pin.montecarlo.trial import rows_frame, run_trial

    finals = {}
    for name in PLANTS:
        mc = load_montecarlo(study_path(f"contact/{name}"))
        sm = mc.plant.load()
        table = rows_frame(run_trial(mc, 0, sm)["rows"]).set_index("law")
        assert set(table.index) == set(mc.laws)
        best = table.loc["eq9_integral"]
        assert best["status"] == "ok" and bool(best["linear_stable"])
        assert best["final_normal_to_reference_pct"] <= 1.0
        mass = plant_values(sm).platform_mass
        dt, T = float(best["dt_s"]), 1.0 / float(mc.cases["eq9"].control_rate)
        k = round(T / dt)
        assert math.isclose(k * dt, T, rel_tol=1e-9)
        w = math.sqrt(best["vary_environment_Ke_N_per_m"] / mass)
        assert w * dt <= MAX_CONTACT_STEP * (1 + 1e-12) and (k == 1 or w * T / (k - 1) > MAX_CONTACT_STEP)
        press = tomllib.loads(study_path(f"contact/{name}").read_text())["montecarlo"]["vary"]["task.press"]
        finals[name] = (best["reference_final_normal_force_N"], press["high"])
    paper, paper_scale = finals["random_tasks"]
    for name, (final, scale) in finals.items():
        assert math.isclose(final / paper, scale / paper_scale, rel_tol=0.01), name


def test_random_contact_tasks_through_montecarlo_and_robustness(tmp_path, capsys):
    """The command line on a folder of random contact tasks: ``montecarlo`` prints how many
    trials have no reference, ``robustness --montecarlo`` judges the others (``tasks.csv``:
    ``trials`` and ``trials_no_reference`` per law, summing to the trials run)."""
    import pandas as pd
    from helpers import run_in_process

    path = tmp_path / "beyond.toml"
    path.write_text(NO_REFERENCE_STUDY.replace("trials = 2", "trials = 6"))
    proc = run_in_process(capsys, "montecarlo", path, "--out", tmp_path / "mc", "--workers", "1", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "trials without a reference" in proc.stdout
    proc = run_in_process(capsys, "robustness", "--montecarlo", tmp_path / "mc", "--out", tmp_path / "rob", "--quiet")
    assert proc.returncode == 0, proc.stderr
    tasks = pd.read_csv(tmp_path / "rob" / "tasks.csv")
    assert ((tasks["trials"] + tasks["trials_no_reference"]) == 6).all()
    assert (tasks["trials_no_reference"] > 0).all() and (tasks["trials"] > 0).all()
