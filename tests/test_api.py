"""The public API a notebook uses: ``import stewart_pin as sp``."""

import subprocess
import sys

import numpy as np

import stewart_pin as sp


def test_every_public_name_resolves():
    for name in sp.__all__:
        assert getattr(sp, name) is not None, name
    assert set(sp.__all__) <= set(dir(sp))


def test_import_is_light():
    """``import stewart_pin`` loads neither Pinocchio nor python-control (fast --help)."""
    code = "import sys, stewart_pin; print('pinocchio' in sys.modules, 'control' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout
    assert out.split() == ["False", "False"]


def test_scalar_gains_simulate_and_linearize_like_six_vectors(sm):
    """A number wherever a diagonal goes: the same run and the same poles as six numbers."""
    est = sp.table1_estimates()
    scalar = sp.Case.make("eq13", Fd=[0, 0, -500, 0, 0, 0], duration=0.05, params=est,
                          gains=(0.4, 4.0))
    vector = sp.Case.make("eq13", Fd=np.array([0, 0, -500.0, 0, 0, 0]), duration=0.05, params=est,
                          gains=sp.VaryingStiffnessGains(np.full(6, 0.4), np.full(6, 4.0)))
    a, b = sp.run_case(scalar, sm), sp.run_case(vector, sm)
    assert a.status == "ok" and a.data.equals(b.data)
    pa, pb = (np.sort_complex(np.linalg.eigvals(sp.linearize(c, sm).discrete.A)) for c in (scalar, vector))
    assert np.array_equal(pa, pb)
    assert sp.linear_verdict(scalar, sm).stable
