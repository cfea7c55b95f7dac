"""metrics, plots and claims on synthetic CaseResults (hand-made time series, no simulation)."""

import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from stewart_pin import columns as col
from stewart_pin.analysis.metrics import (
    METRIC_COLUMNS,
    case_metrics,
    metrics_table,
    settle_hold,
)
from stewart_pin.control.laws import ImpedanceModel, diag6
from stewart_pin.control.varying_stiffness import VaryingStiffnessGains
from stewart_pin.outputs import claims as C
from stewart_pin.outputs.claims import Claim, claims_markdown, evaluate_claims
from stewart_pin.outputs.plots import (
    fig3_motion,
    fig4_force,
    fig5_leg_force,
    fig6_stiffness,
    fig_claim_f,
    save_figure,
    steady_contact_force,
)
from stewart_pin.simulation.case import COLUMNS, Case, CaseResult
from stewart_pin.simulation.environment import SpringDamper, UnilateralSurface

IMP = ImpedanceModel.make()
ENV = SpringDamper.make()
FD = np.array([0, 0, -500.0, 0, 0, 0])
GAINS = VaryingStiffnessGains(diag6(0.2), diag6(2.0))
PNG = b"\x89PNG\r\n\x1a\n"


PAPER = (Path(__file__).resolve().parents[1] / "docs" / "paper.md").read_text()
FD_PAPER = float(re.search(r"`Fd,z = (\d+) N`", PAPER).group(1))
"""|Fd| of the paper's Section 4 as docs/paper.md states it (500 N)."""
F_PAPER = tuple(int(f) for f in re.search(r"claim_f` group[^)]*?(\d+) N and (\d+) N", PAPER).groups())
"""Claim (f)'s two desired forces as docs/paper.md states them (250 N, 1000 N)."""


def stated(claim, pattern: str) -> list[float]:
    """The numbers of a claim's criterion, the rule as claims.md prints it (``pattern`` with
    one group per number): a test's thresholds are the stated rule's, not the code's constants."""
    found = re.findall(pattern, claim.criterion)
    assert found, claim.criterion
    return [float(v) for v in (found[0] if isinstance(found[0], tuple) else found)]


SHORT = {re.sub(r"_(s|m|rad|m_per_s|rad_per_s|N|Nm|N_per_m|Nm_per_rad)$", "", c): c for c in COLUMNS}
"""The time-series columns by their names without the unit: ``Fe_z`` -> ``Fe_z_N``."""


def make_result(name, law="eq9", params="exact", t=None, status="ok", Fd=FD, wall=0.5, **cols):
    """A CaseResult whose time series is zeros except z = 0.5, Kx_* = 5000 and ``cols``
    (named without their units: ``Fe_z=...``)."""
    t = np.linspace(0.0, 1.0, 1001) if t is None else np.asarray(t, float)
    d = pd.DataFrame(np.zeros((t.size, len(COLUMNS))), columns=COLUMNS)
    d[col.TIME] = t
    d[col.Z] = 0.5
    d[col.STIFFNESS] = 5000.0
    for k, v in cols.items():
        d[SHORT[k]] = v
    case = Case(name, law, IMP, ENV, Fd, max(float(t[-1]), 1e-3) if t.size else 1.0,
                params_name=params, gains=GAINS if law == "eq13" else None)
    return CaseResult(case, d, status, "" if status == "ok" else "t = 0.5 s: test stop", wall)


def closed_form(t, Mx, Bx, Kx, Ke, Be, Fd_z):
    """Underdamped oscillator M dz'' + B dz' + K dz = -Fd_z from rest, and Fe_z."""
    M, B, K = Mx, Bx + Be, Kx + Ke
    wn = math.sqrt(K / M)
    zeta = B / (2.0 * math.sqrt(K * M))
    assert zeta < 1.0
    wd = wn * math.sqrt(1.0 - zeta ** 2)
    zinf = -Fd_z / K
    e = np.exp(-zeta * wn * t)
    dz = zinf * (1.0 - e * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t)))
    dzd = zinf * wn ** 2 / wd * e * np.sin(wd * t)
    return dz, -Ke * dz - Be * dzd



def test_no_infinite_figure_in_an_ok_row():
    """Huge but finite logged residuals: their norm computed without overflow (3-4-5 scaled
    to 1e300, by hand 5e300); one beyond the largest float (sqrt(3) 1.5e308 = 2.6e308):
    the cell empty, the reason naming it, the status still ok (the run was finite)."""
    big = make_result("big", imp_err_x=3e300, imp_err_y=4e300, imp_err_rx=1.5e308, imp_err_ry=1.5e308,
                      imp_err_rz=1.5e308)
    m = case_metrics(big)
    assert m["status"] == "ok"
    assert m["ss_impedance_error_N"] == pytest.approx(5e300, rel=1e-15)
    assert math.isnan(m["ss_impedance_error_Nm"])
    assert "ss_impedance_error_Nm" in m["reason"] and "ss_impedance_error_N," not in m["reason"]
    assert not any(isinstance(v, float) and math.isinf(v) for v in m.values())
    assert case_metrics(make_result("small", imp_err_x=3.0, imp_err_y=4.0))["reason"] == ""


def test_an_impedance_mass_of_1e308_leaves_no_infinite_figure(sm):
    """Mx = 1e308 with the exact model: the tip does not move, the run ends ok, and the
    residual of Eq. 4 (1e308 times an acceleration of rounding size) is finite: the norm
    of the logged components (math.hypot, an overflow-free second method)."""
    from stewart_pin.simulation.dispatch import run_case
    from stewart_pin.studies.reader import load_study, study_path

    case = load_study(study_path("paper"), ["study.duration=0.02", "impedance.Mx=1e308"]).case("reference")
    r = run_case(case, sm)
    m = case_metrics(r)
    assert r.status == "ok" and m["status"] == "ok"
    last = r.data.iloc[-1]
    expected = math.hypot(*(float(last[c]) for c in col.IMPEDANCE_ERROR[:3]))
    assert expected > 1e280 and m["ss_impedance_error_N"] == pytest.approx(expected, rel=1e-15)
    assert not any(isinstance(v, float) and math.isinf(v) for v in m.values())


# ---------------------------------------------------------------- impedance model


def test_impedance_model_response_z_matches_closed_form():
    t = np.linspace(0.0, 1.0, 1001)
    p = IMP.response_z(ENV.Ke, ENV.Be, FD, t)
    assert list(p.columns) == ["t_s", "dz_m", "Fe_z_N"]
    dz, fe = closed_form(t, 50.0, 1000.0, 5000.0, 1e5, 50.0, -500.0)
    np.testing.assert_allclose(p[col.DZ], dz, rtol=0, atol=1e-9)
    np.testing.assert_allclose(p[col.FORCE_Z], fe, rtol=0, atol=1e-5)
    assert p[col.FORCE_Z].iloc[0] == pytest.approx(0.0, abs=1e-12)


def test_impedance_model_response_z_final_value_and_other_inputs():
    t = np.linspace(0.0, 3.0, 3001)
    p = IMP.response_z(ENV.Ke, ENV.Be, FD, t)
    expected = 1e5 / (5000.0 + 1e5) * -500.0  # Ke / (Kx + Ke) Fd_z
    assert abs(expected) == pytest.approx(476.19, abs=0.005)
    assert p[col.FORCE_Z].iloc[-1] == pytest.approx(expected, abs=1e-3)
    assert p[col.DZ].iloc[-1] == pytest.approx(500.0 / 105000.0, rel=1e-6)
    # a scalar Fd_z, a unilateral surface and a time vector not starting at 0
    t2 = np.linspace(0.25, 0.75, 51)
    p2 = IMP.response_z(UnilateralSurface.make().Ke, UnilateralSurface.make().Be, -500.0, t2)
    _, fe2 = closed_form(t2, 50.0, 1000.0, 5000.0, 1e5, 50.0, -500.0)
    np.testing.assert_allclose(p2[col.FORCE_Z], fe2, atol=1e-5)
    # unequal steps
    t3 = np.array([0.0, 0.01, 0.013, 0.05, 0.2, 0.21, 0.6])
    _, fe3 = closed_form(t3, 50.0, 1000.0, 5000.0, 1e5, 50.0, -500.0)
    np.testing.assert_allclose(IMP.response_z(ENV.Ke, ENV.Be, FD, t3)[col.FORCE_Z], fe3, atol=1e-5)
    with pytest.raises(ValueError):
        IMP.response_z(ENV.Ke, ENV.Be, FD, [0.2, 0.1])


# ---------------------------------------------------------------- metrics


def test_metrics_first_order_step_known_values():
    tau_c, F, dt = 0.1, -480.0, 1e-3
    t = np.arange(0.0, 2.0 + dt / 2, dt)
    fz = F * (1.0 - np.exp(-t / tau_c))
    tau3 = 100.0 + 50.0 * np.sin(2 * np.pi * t)  # peak 150 at t = 0.25
    tau5 = np.where(np.isclose(t, 0.7), -170.0, 0.0)  # the largest magnitude, negative
    kz = np.where((t >= 0.2 - 1e-9) & (t < 0.5 - 1e-9), -95000.0, 5000.0)
    imp_x = np.zeros_like(t)
    imp_x[-1] = 3.0
    imp_rz = np.zeros_like(t)
    imp_rz[-1] = 4.0
    r = make_result("eq13", "eq13", "table1", t=t, Fe_z=fz, z=0.5 + 0.004 * (1 - np.exp(-t)),
                    tau3=tau3, tau5=tau5, Kx_z=kz, imp_err_x=imp_x, imp_err_rz=imp_rz, wall=1.25)
    ref = make_result("reference", t=t, Fe_z=fz - 7.5)  # constant offset: rms = 7.5
    m = case_metrics(r, ref)
    assert list(m) == list(METRIC_COLUMNS)
    assert (m["case"], m["law"], m["params"], m["status"]) == ("eq13", "eq13", "table1", "ok")
    assert m["final_force_z_N"] == pytest.approx(F * (1 - math.exp(-20.0)))
    assert m["force_overshoot_pct"] == 0.0  # monotone
    ts = tau_c * math.log(1.0 / 0.02)  # exp(-t/tau) = 2 %
    assert ts < m["settling_time_s"] <= ts + dt + 1e-12
    assert m["final_z_m"] == pytest.approx(0.5 + 0.004 * (1 - math.exp(-2.0)))
    assert m["ss_impedance_error_N"] == pytest.approx(3.0)  # the force components
    assert m["ss_impedance_error_Nm"] == pytest.approx(4.0)  # the torque components
    assert m["peak_leg_force_N"] == pytest.approx(170.0)
    assert m["rms_force_diff_to_reference_N"] == pytest.approx(7.5)
    assert m["min_stiffness_z_N_per_m"] == -95000.0
    assert m["time_stiffness_negative_s"] == pytest.approx(0.3)
    assert m["wall_time_s"] == 1.25
    assert m["t_end_s"] == pytest.approx(2.0)
    # no reference, or the reference itself: NaN
    assert math.isnan(case_metrics(r)["rms_force_diff_to_reference_N"])
    assert math.isnan(case_metrics(ref, ref)["rms_force_diff_to_reference_N"])


def test_metrics_second_order_overshoot_and_settling():
    a, wd, F, dt = 8.0, 40.0, -476.0, 1e-4
    t = np.arange(0.0, 3.0 + dt / 2, dt)
    fz = F * (1.0 - np.exp(-a * t) * (np.cos(wd * t) + a / wd * np.sin(wd * t)))
    m = case_metrics(make_result("r", t=t, Fe_z=fz))
    assert m["force_overshoot_pct"] == pytest.approx(100 * math.exp(-a * math.pi / wd), rel=1e-4)
    # settling: the envelope sqrt(1 + (a/wd)^2) e^{-a t} bounds the error; the last exit
    # from the 2 % band happens before the envelope reaches 2 %
    t_env = math.log(math.sqrt(1 + (a / wd) ** 2) / 0.02) / a
    assert t_env - math.pi / wd < m["settling_time_s"] <= t_env + dt


def test_rms_over_common_samples_only():
    t = np.linspace(0.0, 1.0, 1001)
    case_f = np.where(t < 0.5, 10.0, 0.0)
    ref = make_result("reference", t=t[:400], Fe_z=np.zeros(400))  # shares t <= 0.399
    r = make_result("eq9", params="table1", t=t, Fe_z=case_f)
    assert case_metrics(r, ref)["rms_force_diff_to_reference_N"] == pytest.approx(10.0)
    # half the common samples differ by 10: rms = 10 / sqrt(2)
    ref2 = make_result("reference", t=t, Fe_z=np.zeros_like(t))
    r2 = make_result("eq9", params="table1", t=t[:-1], Fe_z=np.where(t[:-1] < 0.5, 10.0, 0.0))
    assert case_metrics(r2, ref2)["rms_force_diff_to_reference_N"] == pytest.approx(10 / math.sqrt(2))
    # no shared samples: NaN
    r3 = make_result("eq9", params="table1", t=t + 0.0005)
    assert math.isnan(case_metrics(r3, ref2)["rms_force_diff_to_reference_N"])


def test_a_failed_run_has_empty_normal_columns_and_its_failure_figures():
    t = np.linspace(0.0, 0.5, 501)
    r = make_result("eq10", "eq10", "table1", t=t, status="diverged", Fe_z=-100.0 * t,
                    tau2=np.linspace(0, 1e4, 501))
    ref = make_result("reference", Fe_z=-100.0 * np.linspace(0, 1, 1001))
    empty = CaseResult(r.case, pd.DataFrame(columns=COLUMNS), "singular", "t = 0 s: x", 0.1)
    tab = metrics_table([ref, r, empty], "reference")
    assert list(tab.columns) == list(METRIC_COLUMNS)
    assert len(tab) == 3
    row = tab.iloc[1]
    assert row["status"] == "diverged" and "test stop" in row["reason"]
    for column in ("final_force_z_N", "force_overshoot_pct", "settling_time_s", "final_z_m",
                   "ss_impedance_error_N", "peak_leg_force_N", "rms_force_diff_to_reference_N",
                   "min_stiffness_z_N_per_m", "time_stiffness_negative_s"):
        assert math.isnan(row[column]), column  # a failed run's figures mean nothing there
    assert not row["settled"]
    assert row["failed_at_s"] == pytest.approx(0.5)
    assert row["force_z_at_failure_N"] == pytest.approx(-50.0)
    assert row["peak_leg_force_before_failure_N"] == pytest.approx(1e4)
    assert row["reference_case"] == "reference"
    ok = tab.iloc[0]
    assert math.isnan(ok["failed_at_s"]) and ok["reference_case"] == ""  # the reference itself
    assert math.isnan(ok["rms_force_diff_to_reference_N"])
    assert tab.iloc[2]["status"] == "singular" and math.isnan(tab.iloc[2]["final_force_z_N"])
    # by mapping, and with no reference at all
    tab2 = metrics_table({"reference": ref, "eq10": r}, None)
    assert tab2["rms_force_diff_to_reference_N"].isna().all()


def test_each_case_is_compared_with_its_own_reference():
    t = np.linspace(0.0, 1.0, 1001)
    main_ref = make_result("reference", Fe_z=np.full(1001, -476.0))
    ref_250 = make_result("reference_250", Fe_z=np.full(1001, -238.0))
    own = make_result("eq13_250", "eq13", "table1", t=t, Fe_z=np.full(1001, -240.0))
    own = CaseResult(replace(own.case, reference="reference_250"), own.data, "ok", "", 0.1)
    tab = metrics_table([main_ref, ref_250, own], "reference").set_index("case")
    assert tab.loc["eq13_250", "reference_case"] == "reference_250"
    assert tab.loc["eq13_250", "rms_force_diff_to_reference_N"] == pytest.approx(2.0)
    assert tab.loc["reference_250", "reference_case"] == "reference"


def test_settled_needs_the_band_held_for_a_fifth_of_the_run_and_a_tenth_of_a_second():
    dt = 1e-3
    t = np.arange(0.0, 1.0 + dt / 2, dt)
    step = -500.0 * (1.0 - np.exp(-t / 0.02))  # in the 2 % band from t = 0.02 ln 50 = 0.078 s
    m = case_metrics(make_result("fast", t=t, Fe_z=step))
    assert m["settled"] and m["settling_time_s"] == pytest.approx(0.02 * math.log(50), abs=dt)
    slow = -500.0 * (1.0 - np.exp(-t / 0.25))  # in the band of its last value from ~0.82 s
    m = case_metrics(make_result("slow", t=t, Fe_z=slow))
    assert not m["settled"] and math.isnan(m["settling_time_s"])  # held < 20 % of the run
    short = np.arange(0.0, 0.05 + dt / 2, dt)  # 50 ms: shorter than the 0.1 s minimum hold
    m = case_metrics(make_result("short", t=short, Fe_z=np.full(short.size, -476.0)))
    assert not m["settled"] and math.isnan(m["settling_time_s"])
    assert settle_hold(t) == pytest.approx(0.2) and settle_hold(short) == pytest.approx(0.1)


# ---------------------------------------------------------------- claims


def base_metrics():
    """A metrics table where claims (a), (b), (c), (e) are all supported."""
    rows = [
        dict(case="reference", law="eq9", params="exact", final_force_z_N=-476.19,
             force_overshoot_pct=46.0, settling_time_s=0.36, ss_impedance_error_N=0.0,
             rms_force_diff_to_reference_N=float("nan"), min_stiffness_z_N_per_m=5000.0),
        dict(case="eq9", law="eq9", params="table1", final_force_z_N=-147.0,
             force_overshoot_pct=50.0, settling_time_s=0.6, ss_impedance_error_N=300.0,
             rms_force_diff_to_reference_N=300.0, min_stiffness_z_N_per_m=5000.0),
        dict(case="eq10", law="eq10", params="table1", final_force_z_N=-148.0,
             force_overshoot_pct=52.0, settling_time_s=0.6, ss_impedance_error_N=310.0,
             rms_force_diff_to_reference_N=310.0, min_stiffness_z_N_per_m=5000.0),
        dict(case="eq13", law="eq13", params="table1", final_force_z_N=-476.0,
             force_overshoot_pct=5.0, settling_time_s=0.3, ss_impedance_error_N=1.0,
             rms_force_diff_to_reference_N=40.0, min_stiffness_z_N_per_m=-20000.0),
    ]
    m = pd.DataFrame(rows)
    m["status"], m["reason"] = "ok", ""
    return m


def eq13_series(early_peak=300.0, t_peak=0.05, kmin=-20000.0):
    """eq13's time series for (d): leg force 100 N except a peak, Kx_z negative on [0, 0.4)."""
    t = np.linspace(0.0, 1.0, 1001)
    tau1 = np.full_like(t, 100.0)
    tau1[np.argmin(np.abs(t - t_peak))] = early_peak
    kz = np.where(t < 0.4 - 1e-9, kmin, 5000.0)
    return make_result("eq13", "eq13", "table1", t=t, tau1=tau1, Kx_z=kz)


def set_(m, case, **vals):
    m = m.copy()
    for k, v in vals.items():
        m.loc[m["case"] == case, k] = v
    return m


def verdicts(m, results=None, groups=None):
    results = {"eq13": eq13_series()} if results is None else results
    return {c.label: c.verdict for c in evaluate_claims(m, results, groups or {}, -FD_PAPER)}


def test_claims_all_supported_on_base_and_f_not_tested():
    cl = evaluate_claims(base_metrics(), {"eq13": eq13_series()}, {}, -500.0)
    assert [c.label for c in cl] == list("abcdef")
    assert [c.verdict for c in cl] == ["supported"] * 5 + ["not tested"]
    for c in cl:
        assert c.text == C.CLAIM_TEXTS[c.label] and c.criterion
    d = cl[3].figures
    assert d["ratio early peak / final"] == pytest.approx(3.0)
    assert d["ratio min Kx_z / Kx0_z"] == pytest.approx(-4.0)
    assert d["time with Kx_z < 0 [s]"] == pytest.approx(0.4)
    assert "main run: rms diff eq13 to ref / |Fd| [%]" in cl[5].figures


def test_claim_a_thresholds():
    m = base_metrics()
    rule = evaluate_claims(m, {"eq13": eq13_series()}, {}, -FD_PAPER)[0]
    rms_pct, final_pct = stated(rule, r"<= ([\d.]+) % of \|Fd\|")[:1] + stated(rule, r"differ by <= ([\d.]+) %")
    rms, final = rms_pct / 100 * FD_PAPER, final_pct / 100 * FD_PAPER  # of the paper's 500 N
    ref_final = float(m.loc[m["case"] == "reference", "final_force_z_N"].iloc[0])
    assert verdicts(set_(m, "eq13", rms_force_diff_to_reference_N=rms - 0.1))["a"] == "supported"
    assert verdicts(set_(m, "eq13", rms_force_diff_to_reference_N=rms + 0.1))["a"] == "partly supported"
    assert verdicts(set_(m, "eq13", final_force_z_N=ref_final + final - 0.1))["a"] == "supported"
    assert verdicts(set_(m, "eq13", final_force_z_N=ref_final + final + 0.1))["a"] == "not supported"
    assert verdicts(set_(m, "eq13", status="diverged"))["a"] == "not supported"


def test_claim_b_thresholds():
    m = base_metrics()
    assert verdicts(set_(m, "eq13", rms_force_diff_to_reference_N=301.0))["b"] == "partly supported"
    assert verdicts(set_(m, "eq13", ss_impedance_error_N=299.0))["b"] == "supported"
    assert verdicts(set_(m, "eq13", ss_impedance_error_N=301.0))["b"] == "partly supported"
    both = set_(m, "eq13", ss_impedance_error_N=301.0, rms_force_diff_to_reference_N=301.0)
    assert verdicts(both)["b"] == "not supported"
    # eq9 diverging counts as worse
    assert verdicts(set_(both, "eq9", status="diverged"))["b"] == "supported"


def test_claim_c_thresholds():
    m = base_metrics()
    assert verdicts(set_(m, "eq13", force_overshoot_pct=50.0))["c"] == "supported"  # tie
    assert verdicts(set_(m, "eq13", force_overshoot_pct=50.1))["c"] == "partly supported"
    worse = set_(m, "eq13", force_overshoot_pct=60.0, settling_time_s=0.7,
                 rms_force_diff_to_reference_N=305.0)
    assert verdicts(worse)["c"] == "not supported"
    assert verdicts(set_(worse, "eq9", status="diverged", settling_time_s=float("nan")))["c"] \
        == "partly supported"  # eq13 now beats eq10 on rms (305 < 310) and eq9 on all
    assert verdicts(set_(m, "eq13", status="diverged"))["c"] == "not supported"


def test_claim_d_thresholds():
    m = base_metrics()
    rule = evaluate_claims(m, {"eq13": eq13_series()}, {}, -FD_PAPER)[3]
    early_pct, ratio = stated(rule, r"first ([\d.]+) % of the run's time span is >= ([\d.]+) x")
    peak = ratio * 100.0  # eq13_series: 100 N at the last sample
    assert verdicts(m, {"eq13": eq13_series(early_peak=peak + 1.0)})["d"] == "supported"
    assert verdicts(m, {"eq13": eq13_series(early_peak=peak - 1.0)})["d"] == "partly supported"
    # a peak after the start (the first early_pct % of the 1 s run) does not count
    late = early_pct / 100 + 0.1
    assert verdicts(m, {"eq13": eq13_series(t_peak=late)})["d"] == "partly supported"
    assert verdicts(m, {"eq13": eq13_series(kmin=-4999.0)})["d"] == "partly supported"  # Kx0 = 5000
    assert verdicts(m, {"eq13": eq13_series(early_peak=peak - 1.0, kmin=-5001.0)})["d"] == "partly supported"
    assert verdicts(m, {"eq13": eq13_series(early_peak=peak - 1.0, kmin=-4999.0)})["d"] == "not supported"
    assert verdicts(m, {})["d"] == "not tested"


def test_claim_e_thresholds():
    m = base_metrics()
    rule = evaluate_claims(m, {"eq13": eq13_series()}, {}, -FD_PAPER)[4]
    supported, partly = (v / 100 for v in stated(rule, r"<= ([\d.]+) % of both"))
    worst = 300.0  # eq9's steady impedance error in base_metrics (eq10's is 310)
    assert verdicts(set_(m, "eq13", ss_impedance_error_N=supported * worst))["e"] == "supported"
    assert verdicts(set_(m, "eq13", ss_impedance_error_N=supported * worst + 0.1))["e"] == "partly supported"
    assert verdicts(set_(m, "eq13", ss_impedance_error_N=partly * worst))["e"] == "partly supported"
    assert verdicts(set_(m, "eq13", ss_impedance_error_N=partly * worst + 0.1))["e"] == "not supported"
    assert verdicts(set_(m, "eq13", status="diverged"))["e"] == "not supported"
    # a missing case makes the claim untested
    assert verdicts(m[m["case"] != "eq13"], {})["e"] == "not tested"


def claim_f_results(d250=(5.0, 10.0), d1000=(20.0, 40.0)):
    """References and eq13 runs at the paper's two forces of claim (f) (250 N and 1000 N)
    offset by known constants (scaled, fixed)."""
    t = np.linspace(0.0, 1.0, 501)
    out = {}
    for F, (ds, dfx) in zip(F_PAPER, (d250, d1000)):
        base = -F * (1 - np.exp(-t / 0.05))
        Fd = np.array([0, 0, -float(F), 0, 0, 0])
        out[f"reference_{F}"] = make_result(f"reference_{F}", t=t, Fd=Fd, Fe_z=base)
        out[f"eq13_{F}_scaled"] = make_result(f"eq13_{F}_scaled", "eq13", "table1", t=t, Fd=Fd,
                                              Fe_z=base + ds)
        out[f"eq13_{F}_fixed"] = make_result(f"eq13_{F}_fixed", "eq13", "table1", t=t, Fd=Fd,
                                             Fe_z=base - dfx)
    return out


def test_claim_f_thresholds():
    m = base_metrics()

    def f_of(res, groups=None):
        res = dict(res, eq13=eq13_series())
        g = groups if groups is not None else {n: "claim_f" for n in res if n != "eq13"}
        cl = evaluate_claims(m, res, g, -FD_PAPER)[5]
        return cl

    assert C.F_FORCES == F_PAPER  # the forces the claim is judged at are the paper's
    cl = f_of(claim_f_results())
    assert cl.verdict == "supported"
    assert cl.figures["Fd 250 N: rms diff / |Fd|, scaled Gp [%]"] == pytest.approx(2.0)
    assert cl.figures["Fd 1000 N: rms diff / |Fd|, fixed Gp [%]"] == pytest.approx(4.0)
    assert f_of(claim_f_results(d250=(10.0, 10.0))).verdict == "supported"  # equal counts
    assert f_of(claim_f_results(d250=(10.1, 10.0))).verdict == "partly supported"
    assert f_of(claim_f_results(d250=(11.0, 10.0), d1000=(41.0, 40.0))).verdict == "not supported"
    res = claim_f_results()
    res["eq13_1000_fixed"] = replace(res["eq13_1000_fixed"], status="diverged")
    res["eq13_250_scaled"] = replace(res["eq13_250_scaled"], status="diverged")
    assert f_of(res).verdict == "partly supported"
    res = claim_f_results()
    del res["eq13_250_fixed"]
    assert f_of(res).verdict == "not tested"
    assert f_of(claim_f_results(), groups={}).verdict == "not tested"


def test_claim_dataclass_and_markdown():
    with pytest.raises(ValueError):
        Claim("a", "x", {}, "rule", "probably")
    cl = evaluate_claims(base_metrics(), {"eq13": eq13_series()}, {}, -500.0)
    md = claims_markdown(cl, "Claims, synthetic run")
    assert md.startswith("# Claims, synthetic run\n")
    assert "metrics.csv" in md and "computed" in md
    for lab in "abcdef":
        assert f"## ({lab}) " in md
    assert md.count("Verdict: **supported**") == 5
    assert "Verdict: **not tested**" in md
    assert "\\|Fd\\|" in md  # pipes escaped in the table cells
    assert "| figure | value |" in md


# ---------------------------------------------------------------- plots


def synthetic_cases():
    t = np.linspace(0.0, 1.0, 1001)
    out = []
    for k, (name, law, params) in enumerate([("reference", "eq9", "exact"), ("eq9", "eq9", "table1"),
                                             ("eq10", "eq10", "table1"), ("eq13", "eq13", "table1")]):
        fz = -476.0 * (1 - np.exp(-t / (0.05 + 0.02 * k)) * np.cos(20 * t))
        kz = -1e5 * np.exp(-t / 0.3) + 2000.0 if law == "eq13" else np.full_like(t, 5000.0)
        cols = dict(Fe_z=fz, z=0.5 - fz / 1e5, tau1=150 + 50 * np.exp(-t / 0.1) * np.sin(30 * t),
                    Kx_z=kz)
        if law == "eq13":
            cols.update({f"Kx_{a}": kz * (1 + 0.1 * j) for j, a in enumerate(("x", "y", "rx", "ry", "rz"))})
        out.append(make_result(name, law, params, t=t, **cols))
    return out


def check_png(path):
    data = open(path, "rb").read()
    assert data[:8] == PNG
    assert len(data) > 10_000


@pytest.mark.slow
def test_plots_write_pngs(tmp_path):
    rs = synthetic_cases()
    pred = IMP.response_z(ENV.Ke, ENV.Be, FD, rs[0].data[col.TIME])
    figs = [fig3_motion(rs), fig4_force(rs, pred, -500.0, -476.19), fig5_leg_force(rs[3], holding=140.0,
            reference=rs[0]), fig6_stiffness(rs[3]), fig6_stiffness(rs[0]),
            fig_claim_f([{"Fd_abs": 250.0, "variant": "scaled", "rms_pct": 3.0},
                         {"Fd_abs": 250.0, "variant": "fixed", "rms_pct": float("nan")}])]
    names = ["fig3.png", "fig4.png", "fig5.png", "fig6.png", "sub/fig6_linear.png", "figf.png"]
    out = [save_figure(f, tmp_path / n) for f, n in zip(figs, names)]
    for p in out:
        check_png(p)
    assert not list(tmp_path.rglob("*.tmp"))  # saved atomically, no temporary left
    with pytest.raises(ValueError):
        fig5_leg_force(rs[3], legs=[7])


def _legend(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_coinciding_curves_are_told_apart_and_drawn_into_a_given_axes():
    from matplotlib.figure import Figure

    rs = synthetic_cases()
    twin = make_result("twin", "eq10", "table1", t=rs[1].data[col.TIME], Fe_z=rs[1].data[col.FORCE_Z],
                       z=rs[1].data[col.Z])
    fig = Figure()
    ax = fig.add_subplot()
    assert fig4_force([rs[1], twin, rs[2]], None, -500.0, ax=ax) is fig
    labels = _legend(ax)
    assert any("twin" in t and "coincides with eq9" in t for t in labels)
    assert not any("eq10 (" in t and "coincides" in t for t in labels)  # rs[2] differs
    styles = {(ln.get_linestyle(), ln.get_marker()) for ln in ax.get_lines()[:3]}
    assert len(styles) == 3  # each case its own line style or marker


def test_fig4_draws_the_steady_force_of_eq4_and_fig5_all_six_legs():
    rs = synthetic_cases()
    case = rs[0].case
    expected = 1e5 / (5000.0 + 1e5) * -500.0  # Ke (Kx + Ke)^-1 Fd_z, by hand
    assert steady_contact_force(case) == pytest.approx(expected, rel=1e-12)
    ax = fig4_force(rs, None, -500.0, steady_contact_force(case)).axes[0]
    assert any(np.allclose(ln.get_ydata(), expected) for ln in ax.get_lines())
    legs = make_result("six", "eq13", "table1", **{f"tau{k}": np.full(1001, 100.0 + k) for k in range(1, 7)})
    ax5 = fig5_leg_force(legs).axes[0]
    assert sum(t.startswith("leg ") for t in _legend(ax5)) == 6
    assert ax5.get_ylim()[0] == 0.0  # leg forces positive: the axis starts at 0


def test_fig6_has_two_linear_panels_and_marks_the_sign_change():
    t = np.linspace(0.0, 1.0, 1001)
    kz = 5000.0 - 1e5 * np.exp(-t / 0.1)  # negative, then positive from t = 0.1 ln(20)
    fig = fig6_stiffness(make_result("eq13", "eq13", "table1", t=t, Kx_z=kz))
    top, zoom = fig.axes[:2]
    assert top.get_yscale() == "linear" and zoom.get_yscale() == "linear"
    marks = [ln.get_xdata()[0] for ln in top.get_lines() if ln.get_linestyle() == ":"]
    assert len(marks) == 1 and marks[0] == pytest.approx(0.1 * np.log(20.0), abs=1e-4)
    assert top.get_ylim()[0] <= kz.min()  # the whole negative excursion is on the top panel


@pytest.mark.slow
def test_importing_the_library_leaves_the_users_backend_alone():
    """A notebook's backend (here ``svg``, set as a user would) survives importing the
    library; forcing Agg at import used to break inline plots."""
    import os
    import subprocess
    import sys

    code = ("import matplotlib, stewart_pin, stewart_pin.outputs.plots, stewart_pin.outputs.report; "
            "import matplotlib.pyplot as plt; b = matplotlib.get_backend(); "
            "assert b == 'svg', b")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "MPLBACKEND": "svg"})
    assert proc.returncode == 0, proc.stderr


def _drawn(fig):
    """``fig`` laid out and drawn as save_figure does (its boxes in pixels are then final)."""
    fig.tight_layout()
    fig.draw_without_rendering()
    return fig


def test_fig4_legend_is_off_the_axes():
    rs = synthetic_cases()
    fig = _drawn(fig4_force(rs, None, -500.0, steady_contact_force(rs[0].case)))
    ax = fig.axes[0]
    legend, box = ax.get_legend().get_window_extent(), ax.get_window_extent()
    assert legend.y1 <= box.y0  # wholly below the axes: it covers no curve


def test_fig6_says_where_the_stiffness_is_negative_off_the_curve():
    t = np.linspace(0.0, 1.0, 1001)
    always = fig6_stiffness(make_result("eq13", "eq13", "table1", t=t, Kx_z=-1e5 * np.exp(-t) - 1e4))
    title = always.axes[0].get_legend().get_title().get_text()
    assert title.startswith("Kx_z < 0 throughout the run (0.000 to 1.000 s)"), title
    ax = _drawn(always).axes[0]
    assert ax.get_legend().get_window_extent().y1 <= ax.get_window_extent().y0  # below the panel
    assert not [a for a in ax.texts if "Kx_z" in a.get_text()]  # no words on the curve
    kz = 5000.0 - 1e5 * np.exp(-t / 0.1)  # negative until 0.1 ln(20) = 0.2996 s
    part = fig6_stiffness(make_result("eq13", "eq13", "table1", t=t, Kx_z=kz))
    words = part.axes[0].get_legend().get_title().get_text()
    assert words.startswith("Kx_z < 0 during [0.000, 0.300] s (0.300 s of 1.000 s)"), words


def test_fig_claim_f_draws_a_failed_run_at_its_value_not_at_zero():
    """The paper's two 250 N runs failed; their RMS until they stopped (1153 %, 1356 % in
    claims.md) is what is drawn, labelled with the time they stopped, never 0 %."""
    points = [{"Fd_abs": 250.0, "variant": "scaled", "rms_pct": float("nan"), "status": "out_of_reach",
               "rms_pct_before_failure": 1153.0, "failed_at_s": 0.056},
              {"Fd_abs": 250.0, "variant": "fixed", "rms_pct": float("nan"), "status": "out_of_reach",
               "rms_pct_before_failure": 1356.0, "failed_at_s": 0.077},
              {"Fd_abs": 1000.0, "variant": "scaled", "rms_pct": 11.56, "status": "ok"},
              {"Fd_abs": 1000.0, "variant": "fixed", "rms_pct": 9.868, "status": "ok"}]
    ax = fig_claim_f(points).axes[0]
    ys = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in ax.get_lines()])
    assert 0.0 not in ys and {1153.0, 1356.0, 11.56, 9.868} <= set(ys)
    assert ax.get_yscale() == "log"
    notes = [a.get_text() for a in ax.texts]
    assert any("failed at 0.056 s" in n and "1153 %" in n for n in notes), notes
    no_value = fig_claim_f([{"Fd_abs": 250.0, "variant": "fixed", "rms_pct": float("nan")}]).axes[0]
    assert any("no value" in t for t in _legend(no_value))
    cross = next(ln for ln in no_value.get_lines() if "no value" in ln.get_label())
    assert list(cross.get_ydata()) == [1.0]  # the top edge in axes coordinates, not 0 %
    assert cross.get_transform() != no_value.transData


def test_claim_f_points_give_a_failed_runs_value_until_it_stopped():
    res = claim_f_results()  # scaled at 250 N: 5 N off the reference, 2 % of 250 N
    short = res["eq13_250_scaled"]
    res["eq13_250_scaled"] = replace(short, data=short.data.iloc[:100], status="diverged")
    point = next(p for p in C.claim_f_points(res) if p["Fd_abs"] == 250 and p["variant"] == "scaled")
    assert math.isnan(point["rms_pct"]) and point["status"] == "diverged"
    assert point["rms_pct_before_failure"] == pytest.approx(2.0)
    assert point["failed_at_s"] == pytest.approx(short.data.t_s.iloc[99])
