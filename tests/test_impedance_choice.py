"""Choosing Eq. 4's impedance from its contact mode (:mod:`stewart_pin.control.impedance_choice`),
checked against python-control's eigenvalues of the resulting mode and the analytic poles."""

import tomllib

import numpy as np
import pytest
from helpers import assert_one_line_error, run_in_process, two_case_study

from stewart_pin.control.impedance_choice import choose_impedance, contact_mode_poles
from stewart_pin.control.laws import ImpedanceModel

PLANT = np.array([31.5, 31.5, 31.8, 3.9, 3.9, 7.8])  # kg, kg m^2: of the order of the paper's platform


def analytic_poles(f, zeta):
    wn = 2 * np.pi * f
    if zeta < 1:
        d = wn * np.sqrt(1 - zeta**2)
        return np.array([-zeta * wn - 1j * d, -zeta * wn + 1j * d])
    r = wn * np.sqrt(zeta**2 - 1)
    return np.array([-zeta * wn - r, -zeta * wn + r], complex)


@pytest.mark.parametrize("f, zeta", [(7.0, 0.3), (2.0, 0.7), (15.0, 1.5)])
def test_the_contact_mode_has_the_poles_asked_for(f, zeta):
    Ke, Be = np.array([1e5, 1e5, 2e5, 1e4, 1e4, 1e4]), np.full(6, 50.0)
    choice = choose_impedance(f, zeta, Ke, Be, PLANT, Kx=5000.0)
    got = contact_mode_poles(choice.impedance, Ke, Be)  # python-control's eigenvalues
    want = np.array(sorted(analytic_poles(f, zeta), key=lambda c: (c.imag, c.real)))
    for axis in range(6):
        assert np.allclose(got[axis], want, rtol=1e-9, atol=1e-9 * 2 * np.pi * f), axis
    assert np.allclose(np.sort_complex(choice.contact_poles()[2]), np.sort_complex(want))
    # Kx is kept where Mx is above the plant's inertia, Mx never below it
    assert np.all(choice.impedance.Mx >= PLANT)
    kept = ~choice.floored
    assert np.allclose(choice.impedance.Kx[kept], 5000.0)


def test_the_plant_inertia_is_the_floor_of_mx_and_kx_keeps_the_bandwidth():
    """At 100 Hz against the paper's environment, (Kx + Ke) / w_n^2 is below the platform's
    mass: Mx is the plant's, Kx is raised, the mode keeps its frequency and damping."""
    Ke, Be, f, zeta = 1e5, 50.0, 100.0, 0.8
    choice = choose_impedance(f, zeta, Ke, Be, PLANT, Kx=5000.0)
    assert choice.floored.all()
    assert np.array_equal(choice.impedance.Mx, PLANT)
    assert np.all(choice.impedance.Kx > 5000.0)
    wn = np.sqrt((choice.impedance.Kx + Ke) / choice.impedance.Mx)
    assert np.allclose(wn, 2 * np.pi * f, rtol=1e-12)
    assert np.allclose((choice.impedance.Bx + Be) / (2 * np.sqrt((choice.impedance.Kx + Ke) * PLANT)), zeta)


def test_the_paper_impedance_is_found_back_from_its_own_mode():
    """The paper's Mx = 50, Bx = 1000, Kx = 5000 against Ke = 1e5, Be = 50: its mode's
    frequency and damping ratio give it back."""
    Ke, Be = 1e5, 50.0
    wn = np.sqrt((5000.0 + Ke) / 50.0)
    zeta = (1000.0 + Be) / (2 * np.sqrt((5000.0 + Ke) * 50.0))
    choice = choose_impedance(wn / (2 * np.pi), zeta, Ke, Be, PLANT, Kx=5000.0)
    paper = ImpedanceModel.make()
    for got, want in zip((choice.impedance.Mx, choice.impedance.Bx, choice.impedance.Kx),
                         (paper.Mx, paper.Bx, paper.Kx)):
        assert np.allclose(got, want, rtol=1e-12)


def test_an_impossible_damping_names_the_axis():
    with pytest.raises(ValueError, match="axis x: the environment's damping"):
        choose_impedance(100.0, 1e-4, 1e5, 50.0, PLANT, Kx=5000.0)
    with pytest.raises(ValueError, match="damping ratio"):
        choose_impedance(10.0, -1.0, 1e5, 50.0, PLANT, Kx=5000.0)


def test_the_command_prints_a_snippet_a_study_reads(tmp_path, capsys):
    """``stewart-pin impedance``: the printed [impedance] lines parse as TOML and load as a
    study whose contact mode has the bandwidth asked for (within the snippet's 6 digits)."""
    from stewart_pin.studies.reader import load_study

    study = tmp_path / "mine.toml"
    study.write_text(two_case_study("mine", 0.05))
    proc = run_in_process(capsys, "impedance", study, "--bandwidth-hz", "5", "--damping-ratio", "0.7")
    assert proc.returncode == 0, proc.stderr
    snippet = proc.stdout[proc.stdout.index("[impedance]"):]
    imp = tomllib.loads(snippet)["impedance"]
    study.write_text(study.read_text() + "\n" + snippet)
    case = load_study(study).cases[0]
    assert np.allclose(case.impedance.Mx, imp["Mx"]) and np.allclose(case.impedance.Kx, 5000.0)
    K, B = case.environment.linearize(case.environment.xe, np.zeros(6))
    poles = contact_mode_poles(case.impedance, np.diag(K), np.diag(B))
    assert np.allclose(np.abs(poles), 2 * np.pi * 5.0, rtol=1e-5)
    assert np.allclose(-poles.real / np.abs(poles), 0.7, rtol=1e-5)
    bad = run_in_process(capsys, "impedance", "paper", "--bandwidth-hz", "100", "--damping-ratio", "1e-4")
    assert_one_line_error(bad, "axis x", "damping")
