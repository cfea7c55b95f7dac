"""[plant]: a study of another manipulator, its defaults, estimates and records."""

import copy
import hashlib
import json

import numpy as np
import pytest

from stewart_pin.analysis.stability import NO_EQUILIBRIUM_IN_REACH, stability_tables
from stewart_pin.errors import StudyError
from stewart_pin.model.geometry import PARAMETERS_TAG, write_description
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.parameters import ACTUAL
from stewart_pin.montecarlo.parsing import parse_montecarlo
from stewart_pin.montecarlo.streams import sample_trial
from stewart_pin.simulation.case import simulate
from stewart_pin.studies.reader import load_study, parse_study

# the paper's manipulator scaled by 2: lengths x 2, masses x 8 (nothing of the paper's sizes)
BIG = {"base_radius": 1.2, "platform_radius": 1.2, "tip_height": 1.0, "platform_mass": 160.0,
       "upper_leg_mass": 16.0, "lower_leg_mass": 48.0, "lower_leg_length": 0.9,
       "lower_leg_radius": 0.08, "upper_leg_length": 0.9, "upper_leg_radius": 0.03,
       "platform_thickness": 0.08, "stroke_min": 1.0, "stroke_max": 1.6}
IMPEDANCE = {"Mx": 400.0, "Bx": 8000.0, "Kx": 40000.0}
STUDY = {
    "study": {"name": "big", "duration": 0.05},
    "plant": BIG,
    "impedance": IMPEDANCE,
    "environment": {"Ke": 8e5, "Be": 400.0},
    "task": {"Fd": [0.0, 0.0, -4000.0, 0.0, 0.0, 0.0]},
    "estimates": {"light": {"platform_mass": 80.0}},
    "case": [{"name": "reference", "law": "eq9", "params": "exact"},
             {"name": "eq10", "law": "eq10", "params": "light"}],
}


def study(**changes):
    data = copy.deepcopy(STUDY)
    data.update(changes)
    return data


def toml_of(data) -> str:
    """A study table as TOML (the few value types these tests use)."""
    def value(v):
        return json.dumps(v) if not isinstance(v, bool) else str(v).lower()
    lines = []
    for section, table in data.items():
        if section == "case":
            for case in table:
                lines += ["[[case]]"] + [f"{k} = {value(v)}" for k, v in case.items()]
        elif section == "estimates":
            for name, fields in table.items():
                lines += [f"[estimates.{name}]"] + [f"{k} = {value(v)}" for k, v in fields.items()]
        else:
            lines += [f"[{section}]"] + [f"{k} = {value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def test_defaults_follow_the_plant_home():
    s = parse_study(study())
    home = [0.0, 0.0, BIG["tip_height"], 0.0, 0.0, 0.0]
    assert s.resolved["environment"]["location"] == home
    assert s.resolved["task"]["start"] == home
    assert s.resolved["cases"][0]["x_start"] == home
    np.testing.assert_array_equal(s.cases[0].environment.xe, home)
    sm = s.plant.load()
    assert sm.parameters == ACTUAL.replace(**BIG)
    np.testing.assert_allclose(Kinematics(sm).x0, home, atol=1e-15)


def test_the_record_names_the_parameters_and_the_files():
    record = parse_study(study()).resolved["plant"]
    assert record["parameters"] == BIG and record["home"] is None
    for key in ("urdf", "sidecar"):
        with open(record[key], "rb") as f:
            assert hashlib.sha256(f.read()).hexdigest() == record[f"{key}_sha256"]
    assert "plant" not in parse_study({k: v for k, v in study().items() if k != "plant"}).resolved


def test_another_plant_needs_an_impedance():
    data = study()
    del data["impedance"]
    with pytest.raises(StudyError, match=r"^<study>: \[impedance\] a study of another manipulator"):
        parse_study(data)


@pytest.mark.parametrize("plant, message", [
    ({"tip_hight": 1.0}, r"\[plant\].*tip_hight"),
    ({"base_radius": -1.0}, r"\[plant\] parameter base_radius must be positive"),
    ({"urdf": "x.urdf", "base_radius": 1.0}, r"\[plant\] urdf and the parameter base_radius are exclusive"),
    ({"sidecar": "x.yaml"}, r"\[plant\] sidecar needs urdf"),
    ({"urdf": "missing.urdf"}, r"\[plant\] .*missing.urdf: URDF file not found"),
    ({"home": [0.0, 1.0]}, r"\[plant\] home must be 6 numbers"),
    ({"leg_length_offsets": [0.0] * 6}, r"\[plant\].*leg_length_offsets"),
])
def test_bad_plant_keys_are_one_line(plant, message):
    with pytest.raises(StudyError, match=message) as err:
        parse_study(study(plant=plant))
    assert "\n" not in str(err.value)


def test_estimates_apply_to_the_plant():
    s = parse_study(study())
    light = s.case("eq10").params
    assert light == ACTUAL.replace(**{**BIG, "platform_mass": 80.0})
    assert light.base_radius == 1.2  # the plant's, not the paper's 0.6


def test_urdf_route_is_the_parameter_route(tmp_path):
    write_description(ACTUAL.replace(**BIG), tmp_path / "big.urdf")
    (tmp_path / "params.toml").write_text(toml_of(study()))
    (tmp_path / "urdf.toml").write_text(toml_of(study(plant={"urdf": "big.urdf"})))
    by_params = load_study(tmp_path / "params.toml")
    by_urdf = load_study(tmp_path / "urdf.toml")
    assert by_urdf.resolved["plant"]["urdf"] == str(tmp_path / "big.urdf")
    strip = lambda r: {k: v for k, v in r.items() if k not in ("plant", "source")}  # noqa: E731
    assert strip(by_params.resolved) == strip(by_urdf.resolved)
    assert [c.params for c in by_params.cases] == [c.params for c in by_urdf.cases]
    sm_p, sm_u = by_params.plant.load(), by_urdf.plant.load()
    for case in by_params.cases:
        a, b = simulate(case, sm_p), simulate(case, sm_u)
        assert a.status == b.status == "ok"
        assert a.data.equals(b.data)


def test_a_urdf_without_parameters_takes_estimates_of_its_body_groups(tmp_path):
    """A URDF from elsewhere (no parameter header): [estimates.light] platform_mass applies
    to its platform group and the run is the parameter plant's with the same estimate (to
    rounding: the group route scales the inertia, the parameter route recomputes it)."""
    urdf, _ = write_description(ACTUAL.replace(**BIG), tmp_path / "big.urdf")
    text = urdf.read_text()
    urdf.write_text(text.replace(PARAMETERS_TAG, "no parameters "))  # a URDF from elsewhere
    (tmp_path / "s.toml").write_text(toml_of(study(plant={"urdf": "big.urdf"})))
    by_groups, by_params = load_study(tmp_path / "s.toml"), parse_study(study())
    assert by_groups.case("eq10").params.platform_mass == 80.0
    sm_g, sm_p = by_groups.plant.load(), by_params.plant.load()
    assert sm_g.parameters is None
    a, b = simulate(by_groups.case("eq10"), sm_g), simulate(by_params.case("eq10"), sm_p)
    assert a.status == b.status == "ok"
    np.testing.assert_allclose(a.data["Fe_z_N"], b.data["Fe_z_N"], rtol=0, atol=1e-9 * 4000)
    bad = study(plant={"urdf": "big.urdf"}, estimates={"wide": {"base_radius": 1.3}},
                case=[{"name": "reference", "law": "eq9", "params": "exact"},
                      {"name": "eq10", "law": "eq10", "params": "wide"}])
    (tmp_path / "s.toml").write_text(toml_of(bad))
    with pytest.raises(StudyError, match=r"\[estimates.wide\] base_radius cannot apply to a URDF plant"):
        load_study(tmp_path / "s.toml")
    data = study(plant={"urdf": "big.urdf"}, estimates={},
                 case=[{"name": "reference", "law": "eq9", "params": "exact"}])
    (tmp_path / "s.toml").write_text(toml_of(data))
    s = load_study(tmp_path / "s.toml")
    assert s.plant.load().parameters is None
    assert s.resolved["environment"]["location"] == [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]


def test_set_plant_and_home(tmp_path):
    (tmp_path / "s.toml").write_text(toml_of(study()))
    s = load_study(tmp_path / "s.toml", ["plant.tip_height=1.05"])
    assert s.resolved["task"]["start"] == [0.0, 0.0, 1.05, 0.0, 0.0, 0.0]
    home = [0.0, 0.0, 1.02, 0.0, 0.0, 0.1]
    s = load_study(tmp_path / "s.toml", [f"plant.home={json.dumps(home)}"])
    assert s.resolved["environment"]["location"] == home
    np.testing.assert_array_equal(Kinematics(s.plant.load()).x0, home)  # Eq. 4's x0


def test_montecarlo_errors_apply_to_the_plant():
    data = {k: v for k, v in study().items() if k not in ("estimates", "case")}
    data["study"] = {"name": "big_mc", "duration": 0.05}
    data["montecarlo"] = {"trials": 2, "laws": ["eq9"],
                          "errors": {"platform_mass": {"distribution": "fixed", "value": -0.25}}}
    mc = parse_montecarlo(data)
    draw = sample_trial(mc, 0)
    assert draw.params == ACTUAL.replace(**{**BIG, "platform_mass": 120.0})
    assert mc.resolved["plant"]["parameters"] == BIG


def test_an_equilibrium_out_of_reach_has_no_verdict(sm):
    """Against the paper's spring, (Kx + Ke) dz = -Fd_z puts the tip 0.38 m above x0 for
    Fd_z = -40 kN, beyond the legs' 0.80 m: no verdict, empty pole columns."""
    data = {"study": {"name": "far"}, "task": {"Fd": [0.0, 0.0, -40000.0, 0.0, 0.0, 0.0]},
            "case": [{"name": "far", "law": "eq9", "params": "exact"}]}
    equilibria: list = []
    table, poles = stability_tables(parse_study(data).cases, sm, equilibria)
    row = table.iloc[0]
    assert row["reason"].startswith(f"{NO_EQUILIBRIUM_IN_REACH}: leg")
    assert "outside its stroke" in row["reason"]
    assert not row["stable"] and np.isnan(row["max_real_pole_per_s"]) and len(poles) == 0
    assert equilibria[0]["x"] is None


def test_a_plant_whose_home_is_out_of_its_stroke_is_one_line():
    """Twice the anchor radii at the paper's height: every leg sqrt(d^2 + 0.5^2) is longer than 0.80 m."""
    with pytest.raises(StudyError, match=r"\[plant\] .*plant.urdf: the home pose is out of reach \(leg1: length"):
        parse_study(study(plant={"base_radius": 1.2, "platform_radius": 1.2}))


def test_load_plant_and_case_make_follow_the_model():
    import stewart_pin as sp

    s = parse_study(study())
    sm = sp.load_plant(s)
    assert sm.parameters == sp.load_plant(ACTUAL.replace(**BIG)).parameters == ACTUAL.replace(**BIG)
    assert "\n" not in repr(sm)
    with pytest.raises(sp.StewartPinError, match="needs an impedance"):
        sp.Case.make("eq9", Fd=[0, 0, -4000, 0, 0, 0], model=sm)
    case = sp.Case.make("eq9", Fd=[0, 0, -4000, 0, 0, 0], model=sm,
                        impedance=sp.ImpedanceModel.make(**IMPEDANCE))
    np.testing.assert_array_equal(case.environment.xe, [0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    paper = sp.Case.make("eq9", Fd=[0, 0, -500, 0, 0, 0], model=sp.load_plant())
    np.testing.assert_array_equal(paper.environment.xe, [0.0, 0.0, 0.5, 0.0, 0.0, 0.0])


def test_the_papers_urdf_given_as_plant_reproduces_the_paper(tmp_path):
    """studies/paper.toml with `[plant] urdf` naming the committed urdf/stewart.urdf: every
    case's run is the paper study's, row for row (only the record of the plant differs)."""
    from stewart_pin.model.loading import default_urdf_path
    from stewart_pin.simulation.dispatch import run_case
    from stewart_pin.studies.reader import read_toml, study_path

    data = read_toml(study_path("paper"))[0]
    data["plant"] = {"urdf": str(default_urdf_path())}
    by_file, paper = parse_study(data), load_study(study_path("paper"))
    assert not by_file.plant.is_paper and by_file.plant.load().parameters == ACTUAL
    sm_file, sm_paper = by_file.plant.load(), paper.plant.load()
    for a_case, b_case in zip(by_file.cases, paper.cases):
        a, b = run_case(a_case, sm_file), run_case(b_case, sm_paper)
        assert (a.status, a.reason) == (b.status, b.reason)
        assert a.data.equals(b.data), a_case.name
