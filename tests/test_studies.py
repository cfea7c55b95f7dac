"""Study files: the shipped studies resolve to the paper's cases, and every bad file is a
one-line :class:`StudyError` naming the file and the offending key or section.

No simulation runs here: these tests only load and resolve studies.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from stewart_pin.control.laws import ImpedanceModel
from stewart_pin.control.sensing import SensorNoise
from stewart_pin.control.varying_stiffness import VaryingStiffnessGains
from stewart_pin.errors import StewartPinError, StudyError
from stewart_pin.model.parameters import ACTUAL, StewartParameters
from stewart_pin.simulation.case import Case
from stewart_pin.simulation.environment import SpringDamper, UnilateralSurface
from stewart_pin.studies.reader import Study, load_study, parse_study, study_path

REPO = Path(__file__).resolve().parents[1]
X0 = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]


# --- the shipped studies -----------------------------------------------------------------

@pytest.fixture(scope="module")
def paper() -> Study:
    return load_study(study_path("paper"))


@pytest.fixture(scope="module")
def press_down() -> Study:
    return load_study(study_path("paper_press_down"))


def test_study_path_finds_the_shipped_files():
    for name in ("paper", "paper_press_down"):
        path = study_path(name)
        assert path.is_file() and path.name == f"{name}.toml"
        # installed: a copy inside the package; editable: the checkout's file itself
        assert path.read_bytes() == (REPO / "studies" / f"{name}.toml").read_bytes()


def test_paper_cases_groups_and_reference(paper):
    assert paper.name == "paper" and paper.description
    assert paper.path == study_path("paper")
    names = [c.name for c in paper.cases]
    assert names == ["reference", "eq9", "eq10", "eq13",
                     "reference_250", "eq13_250_scaled", "eq13_250_fixed",
                     "reference_1000", "eq13_1000_scaled", "eq13_1000_fixed"]
    assert paper.reference == "reference"
    assert [c.name for c in paper.in_group("main")] == ["reference", "eq9", "eq10", "eq13"]
    assert paper.groups == {**{n: "main" for n in names[:4]}, **{n: "claim_f" for n in names[4:]}}
    laws = {c.name: (c.law, c.params_name) for c in paper.cases}
    assert laws["reference"] == ("eq9", "exact")
    assert laws["eq9"] == ("eq9", "table1")
    assert laws["eq10"] == ("eq10", "table1")
    assert laws["eq13"] == ("eq13", "table1")
    assert all(laws[n] == ("eq9", "exact") for n in ("reference_250", "reference_1000"))
    assert all(laws[n] == ("eq13", "table1") for n in names if n.startswith("eq13_"))


def test_paper_values(paper):
    for case in paper.cases:
        assert isinstance(case, Case)
        assert isinstance(case.impedance, ImpedanceModel)
        np.testing.assert_array_equal(case.impedance.Mx, np.full(6, 50.0))
        np.testing.assert_array_equal(case.impedance.Bx, np.full(6, 1000.0))
        np.testing.assert_array_equal(case.impedance.Kx, np.full(6, 5000.0))
        assert isinstance(case.environment, SpringDamper)
        np.testing.assert_array_equal(case.environment.Ke, np.full(6, 1e5))
        np.testing.assert_array_equal(case.environment.Be, np.full(6, 50.0))
        np.testing.assert_array_equal(case.environment.xe, X0)
        np.testing.assert_array_equal(case.x_start, X0)
        assert case.duration == 1.0 and case.dt == 0.001 and case.control_rate == 1000.0
        assert case.noise == SensorNoise() and case.seed == 0
    ref, eq13 = paper.case("reference"), paper.case("eq13")
    np.testing.assert_array_equal(ref.Fd, [0, 0, -500, 0, 0, 0])
    assert ref.params is None and ref.gains is None and paper.case("eq10").gains is None
    table1 = paper.case("eq9").params
    assert isinstance(table1, StewartParameters)
    assert (table1.platform_mass, table1.upper_leg_mass, table1.lower_leg_mass) == (10.0, 1.5, 5.0)
    assert table1.base_radius == ACTUAL.base_radius and table1.tip_height == ACTUAL.tip_height
    # Gp = gp_times_fd / |Fd| = 200 / 500, GI = 2000 / 500
    assert isinstance(eq13.gains, VaryingStiffnessGains)
    np.testing.assert_allclose(eq13.gains.Gp, np.full(6, 0.4), rtol=1e-15)
    np.testing.assert_allclose(eq13.gains.GI, np.full(6, 4.0), rtol=1e-15)
    assert eq13.gains.acceleration == "filtered" and eq13.gains.cutoff_hz == 100.0


def test_paper_claim_f_gains(paper):
    expected = {"eq13_250_scaled": (-250, 0.8, 8.0), "eq13_1000_scaled": (-1000, 0.2, 2.0),
                "eq13_250_fixed": (-250, 0.4, 4.0), "eq13_1000_fixed": (-1000, 0.4, 4.0)}
    for name, (fz, gp, gi) in expected.items():
        case = paper.case(name)
        np.testing.assert_array_equal(case.Fd, [0, 0, fz, 0, 0, 0])
        np.testing.assert_allclose(case.gains.Gp, np.full(6, gp), rtol=1e-15)
        np.testing.assert_allclose(case.gains.GI, np.full(6, gi), rtol=1e-15)
    np.testing.assert_array_equal(paper.case("reference_1000").Fd, [0, 0, -1000, 0, 0, 0])


def test_paper_resolved_is_json_and_complete(paper):
    r = json.loads(json.dumps(paper.resolved))
    assert r["study"] == {"name": "paper", "description": paper.description, "duration": 1.0,
                          "dt": 0.001, "control_rate": 1000.0, "reference": "reference",
                          "kernel": "pinocchio", "claims": "paper"}
    assert r["impedance"]["Kx"] == [5000.0] * 6
    assert r["environment"]["kind"] == "spring_damper" and r["environment"]["Ke"] == [1e5] * 6
    assert r["task"] == {"Fd": [0, 0, -500, 0, 0, 0], "start": X0}
    assert r["varying_stiffness"]["gp_times_fd"] == [200.0] * 6
    assert r["estimates"] == {"table1": {"platform_mass": 10.0, "upper_leg_mass": 1.5,
                                         "lower_leg_mass": 5.0}}
    assert [c["name"] for c in r["cases"]] == [c.name for c in paper.cases]
    eq13 = r["cases"][3]
    assert eq13["gains"]["Gp"] == [0.4] * 6 and eq13["gains"]["Fd_norm"] == 500.0
    assert r["cases"][0]["gains"] is None and r["cases"][0]["params"] == "exact"


def test_press_down(press_down):
    assert [c.name for c in press_down.cases] == ["reference", "eq9", "eq10", "eq13"]
    assert set(press_down.groups.values()) == {"main"} and press_down.reference == "reference"
    for case in press_down.cases:
        np.testing.assert_array_equal(case.Fd, [0, 0, 500, 0, 0, 0])
    eq13 = press_down.case("eq13")
    np.testing.assert_allclose(eq13.gains.Gp, np.full(6, -0.4), rtol=1e-15)
    np.testing.assert_allclose(eq13.gains.GI, np.full(6, -4.0), rtol=1e-15)
    assert press_down.case("eq9").params.platform_mass == 10.0


# --- defaults and parse_study --------------------------------------------------------------

MINIMAL = """
[study]
name = "mini"

[task]
Fd = [0, 0, -500, 0, 0, 0]

[[case]]
name = "ref"
law = "eq9"
params = "exact"
"""


def test_defaults_filled_in():
    study = parse_study(tomllib.loads(MINIMAL), "mini.toml")
    assert study.path is None and study.reference == "ref" and study.groups == {"ref": "main"}
    (case,) = study.cases
    assert case.duration == 1.0 and case.dt == 0.001 and case.control_rate == 1000.0
    np.testing.assert_array_equal(case.impedance.Mx, np.full(6, 50.0))
    np.testing.assert_array_equal(case.environment.Ke, np.full(6, 1e5))
    np.testing.assert_array_equal(case.environment.Be, np.full(6, 50.0))
    assert case.x_start is None  # at rest at the loaded model's nominal pose, as Case.make
    r = study.resolved
    assert r["task"]["start"] == list(X0) == r["cases"][0]["x_start"]  # recorded: the nominal pose
    assert r["sensing"] == {"noise_l": 0.0, "noise_ld": 0.0, "noise_Fe": 0.0, "noise_x": 0.0,
                            "noise_xd": 0.0, "seed": 0}
    assert r["varying_stiffness"] == {"acceleration": "filtered", "cutoff_hz": 100.0,
                                      "error_space": "leg", "max_gain_ratio": None,
                                      "kx_min": None, "kx_max": None, "smooth_eps": 0.1}
    json.dumps(r)


def test_options_resolved():
    text = MINIMAL.replace('name = "mini"', 'name = "mini"\ncontrol_rate = "continuous"\n'
                           'reference = "lin"') + """
[impedance]
Mx = [50, 50, 50, 5, 5, 5]
[environment]
kind = "unilateral"
side = "below"
Ke = 2e5
[varying_stiffness]
Gp = 0.1
gi_times_fd = 500
acceleration = "true"
[sensing]
noise_Fe = 0.5
seed = 3
[estimates.heavy]
platform_mass = 25
platform_com_offset = [0, 0, 0.01]
[[case]]
name = "lin"
law = "eq10"
params = "heavy"
group = "extra"
duration = 0.5
[[case]]
name = "vs"
law = "eq13"
params = "heavy"
cutoff_hz = 50
"""
    study = parse_study(tomllib.loads(text))
    assert study.reference == "lin" and study.groups["lin"] == "extra"
    ref, lin, vs = study.cases
    assert ref.control_rate is None and lin.duration == 0.5
    np.testing.assert_array_equal(ref.impedance.Mx, [50, 50, 50, 5, 5, 5])
    assert isinstance(ref.environment, UnilateralSurface)
    assert ref.environment.side == "below" and ref.environment.Ke == 2e5
    assert lin.params.platform_mass == 25.0 and lin.params.platform_com_offset == (0.0, 0.0, 0.01)
    assert vs.noise.Fe == 0.5 and vs.seed == 3
    np.testing.assert_allclose(vs.gains.Gp, np.full(6, 0.1))
    np.testing.assert_allclose(vs.gains.GI, np.full(6, 1.0))
    assert vs.gains.acceleration == "true" and vs.gains.cutoff_hz == 50.0
    assert study.resolved["study"]["control_rate"] == "continuous"
    json.dumps(study.resolved)


def test_no_default_reference():
    text = MINIMAL.replace('law = "eq9"', 'law = "eq10"')
    assert parse_study(tomllib.loads(text)).reference is None


# --- bad files ---------------------------------------------------------------------------

BASE = """
[study]
name = "bad"
duration = 1.0

[impedance]
Mx = 50.0

[task]
Fd = [0, 0, -500, 0, 0, 0]

[varying_stiffness]
gp_times_fd = 100.0
gi_times_fd = 1000.0

[estimates.table1]
platform_mass = 10.0

[[case]]
name = "reference"
law = "eq9"
params = "exact"

[[case]]
name = "vs"
law = "eq13"
params = "table1"
"""


def _replace(old: str, new: str):
    def edit(text: str) -> str:
        assert old in text, old
        return text.replace(old, new, 1)
    return edit


def _append(extra: str):
    return lambda text: text + extra


BAD = {
    "unknown section": (_append("\n[enviroment]\nKe = 1e5\n"), r"unknown section \[enviroment\]"),
    "unknown key in a section": (_replace("Mx = 50.0", "Mx = 50.0\nMz = 3"),
                                 r"\[impedance\]: unknown key 'Mz'"),
    "unknown key in a case": (_append('\n[[case]]\nname = "lin"\nlwa = "eq10"\n'),
                              r"\[\[case\]\] 3 \(lin\): unknown key 'lwa'"),
    "string for duration": (_replace("duration = 1.0", 'duration = "1 s"'),
                            r"\[study\] duration must be a positive number .*got '1 s'"),
    "bool for Mx": (_replace("Mx = 50.0", "Mx = true"),
                    r"\[impedance\] Mx must be a positive number or 6 positive numbers, got true"),
    "Fd of the wrong length": (_replace("Fd = [0, 0, -500, 0, 0, 0]", "Fd = [0, 0, -500]"),
                               r"\[task\] Fd must be 6 numbers, got \[0, 0, -500\]"),
    "case Fd of the wrong length": (_replace('law = "eq9"', 'law = "eq9"\nFd = [1, 2, 3, 4, 5, 6, 7]'),
                                    r"\[\[case\]\] 1 \(reference\) Fd must be 6 numbers"),
    "negative duration": (_replace("duration = 1.0", "duration = -1.0"),
                          r"\[study\] duration must be a positive number"),
    "zero Mx": (_replace("Mx = 50.0", "Mx = 0"), r"\[impedance\] Mx must be a positive number"),
    "negative Mx component": (_replace("Mx = 50.0", "Mx = [50, 50, 50, 50, 50, -1]"),
                              r"\[impedance\] Mx must be .*got \[50, 50, 50, 50, 50, -1\]"),
    "unknown law": (_replace('law = "eq9"', 'law = "eq11"'),
                    r"\[\[case\]\] 1 \(reference\) law must be one of .*got 'eq11'"),
    "missing estimates set": (_replace('params = "table1"', 'params = "tabel1"'),
                              r"\[\[case\]\] 2 \(vs\) params 'tabel1' names no \[estimates\.tabel1\]"),
    "duplicate case names": (_replace('name = "vs"', 'name = "reference"'),
                             r"\[\[case\]\] 2 \(reference\):.*name 'reference' is used"),
    "both Gp and gp_times_fd": (_replace("gp_times_fd = 100.0", "gp_times_fd = 100.0\nGp = 0.2"),
                                r"\[varying_stiffness\] Gp and gp_times_fd are exclusive"),
    "both GI and gi_times_fd in a case": (_replace('params = "table1"', 'params = "table1"\nGI = 1\n'
                                                   'gi_times_fd = 5'),
                                          r"\[\[case\]\] 2 \(vs\) GI and gi_times_fd are exclusive"),
    "negative mass": (_replace("platform_mass = 10.0", "platform_mass = -10.0"),
                      r"\[estimates\.table1\] parameter platform_mass must be positive"),
    "unknown parameter": (_replace("platform_mass = 10.0", "platform_mas = 10.0"),
                          r"\[estimates\.table1\]: unknown key 'platform_mas'"),
    "parameter array shape": (_replace("platform_mass = 10.0", "platform_com_offset = [0, 0]"),
                              r"\[estimates\.table1\] platform_com_offset must be an array of 3"),
    "reserved estimates name": (_append("\n[estimates.exact]\nplatform_mass = 1.0\n"),
                                r"\[estimates\.exact\] the name 'exact' is reserved"),
    "malformed TOML": (_replace("Mx = 50.0", "Mx = = 50.0"), r"malformed TOML: "),
    "control_rate not dividing": (_replace("duration = 1.0", "duration = 1.0\ncontrol_rate = 300.0"),
                                  r"\[study\] control_rate: the control period .* whole number"),
    "case control_rate not dividing": (_replace('params = "exact"', 'params = "exact"\n'
                                                'control_rate = 700'),
                                       r"\[\[case\]\] 1 \(reference\) control_rate"),
    "bad control_rate string": (_replace("duration = 1.0", 'duration = 1.0\ncontrol_rate = "fast"'),
                                r"\[study\] control_rate must be a positive number \(Hz\) or \"continuous\""),
    "absurd duration": (_replace("duration = 1.0", "duration = 1e9"),
                        r"\[study\] duration = 1e\+09 s is above the limit of 1000 s "
                        r"\(stewart_pin.studies.limits.MAX_DURATION_S"),
    "absurd dt": (_replace("duration = 1.0", "duration = 1.0\ndt = 1e-300"),
                  r"\[study\] dt = 1e-300 s is below the limit of 1e-06 s"),
    "too many steps": (_replace("duration = 1.0", "duration = 100.0\ndt = 1e-5"),
                       r"\[study\] duration / dt = 1e\+07 integrator steps is above the limit"
                       r" of 1000000 integrator steps \(stewart_pin.studies.limits.MAX_STEPS_PER_RUN"),
    "absurd case duration": (_replace('params = "exact"', 'params = "exact"\nduration = 5000.0'),
                             r"\[\[case\]\] 1 \(reference\) duration = 5000 s is above the "
                             r"limit"),
    "duration not whole periods": (_replace("duration = 1.0", "duration = 1.0005"),
                                   r"\[study\] duration 1.0005 s is not a whole number of control"),
    "reference naming no case": (_replace('name = "bad"', 'name = "bad"\nreference = "ref"'),
                                 r"\[study\] reference 'ref' names no case"),
    "eq13 without gains": (_replace("gp_times_fd = 100.0\n", ""),
                           r"\[\[case\]\] 2 \(vs\) eq13 needs Gp"),
    "zero force with times_fd": (_replace('params = "table1"', 'params = "table1"\n'
                                          'Fd = [0, 0, 0, 0, 0, 1]'),
                                 r"\[\[case\]\] 2 \(vs\) gp_times_fd needs a non-zero desired force"),
    "gain on a non-eq13 case": (_replace('params = "exact"', 'params = "exact"\nGp = 1'),
                                r"\[\[case\]\] 1 \(reference\) Gp applies only to eq13 cases"),
    "no cases": (lambda text: text.split("[[case]]")[0], r"no \[\[case\]\]"),
    "case as a table": (lambda text: text.split("[[case]]")[0] + '[case]\nname = "x"\n',
                        r"\[\[case\]\] must be an array of tables"),
    "missing name": (_replace('name = "bad"', 'description = "x"'), r"\[study\] name is required"),
    "missing task": (_replace("[task]\nFd = [0, 0, -500, 0, 0, 0]", ""), r"\[task\] section is required"),
    "case without law": (_replace('law = "eq9"\n', ""), r"\[\[case\]\] 1 \(reference\) law is required"),
    "negative noise": (_append("\n[sensing]\nnoise_l = -1e-6\n"),
                       r"\[sensing\] noise_l must be a non-negative number"),
    "bool seed": (_append("\n[sensing]\nseed = true\n"), r"\[sensing\] seed must be an integer"),
    "side on a spring damper": (_append('\n[environment]\nside = "below"\n'),
                                r"\[environment\] side applies only to kind"),
    "unknown environment kind": (_append('\n[environment]\nkind = "wall"\n'),
                                 r"\[environment\] kind must be one of"),
    "negative Be": (_append("\n[environment]\nBe = -1\n"), r"\[environment\] Be must be a non-negative"),
    "bad acceleration": (_replace("gi_times_fd = 1000.0", 'gi_times_fd = 1000.0\nacceleration = "exact"'),
                         r"\[varying_stiffness\] acceleration must be one of 'filtered' \| 'true'"),
}


@pytest.mark.parametrize("edit, pattern", list(BAD.values()), ids=list(BAD))
def test_bad_study_file(tmp_path, edit, pattern):
    path = tmp_path / "x.toml"
    path.write_text(edit(BASE))
    with pytest.raises(StudyError, match=pattern) as info:
        load_study(path)
    message = str(info.value)
    assert "\n" not in message and "\r" not in message, message
    assert message.startswith(f"{path}: "), message
    assert isinstance(info.value, StewartPinError)


def test_base_of_the_bad_files_is_good(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(BASE)
    study = load_study(path)
    assert study.path == path and [c.name for c in study.cases] == ["reference", "vs"]
    np.testing.assert_allclose(study.case("vs").gains.Gp, np.full(6, 0.2))


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.toml"
    with pytest.raises(StudyError, match=r"nowhere\.toml: study file not found") as info:
        load_study(path)
    assert "\n" not in str(info.value)


def test_parse_study_names_its_source():
    data = tomllib.loads(MINIMAL)
    data["impedance"] = {"Kx": "stiff"}
    with pytest.raises(StudyError, match=r"^given\.toml: \[impedance\] Kx must be"):
        parse_study(data, "given.toml")
