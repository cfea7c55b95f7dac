"""Which poles of Eq. 13 go unstable, per reading of Eq. 12, and why.

For each reading (``error_space``) with its study gains and each condition (the paper's
push; the asymmetric wrench ``[40, -25, -500, 10, -6, 4]``; the paper's push with base and
platform anchor errors of 10 um and 0.1 mm std, one seeded draw; Table 1 mass estimates
everywhere), it linearizes the sampled closed loop about its equilibrium
(:class:`stewart_pin.analysis.stability.ClosedLoop`) and prints the largest real pole, the states
that make up that mode (the largest components of its eigenvector, normalized to 1) and, per
axis with an integral, the sign of ``Gp_i dx_i*`` (the deflection at the equilibrium times
the gain: the sign of that axis's loop through Eq. 12, ``+`` compensating, ``0`` a
deflection that is rounding), for the readings that scale each axis by its own error.

Run: ``python studies/reading_poles.py`` (a few seconds). What it printed (2026-12-16) is
quoted in the README ("Beyond the paper").
"""

import dataclasses

import numpy as np

from stewart_pin.analysis.stability import ClosedLoop
from stewart_pin.control.laws import AXES
from stewart_pin.model.loading import load_model
from stewart_pin.model.parameters import with_anchor_errors
from stewart_pin.studies.reader import load_study, study_path

C = 4.637677084571685
"""(J^T 1)_z at x0: the world-axis readings' gains are the literal one's divided by it."""
READINGS = {"leg": (200.0, 2000.0), "task": (200.0 / C, 2000.0 / C),
            "normalized": (200.0 / C, 2000.0 / C), "projected": (200.0 / C, 2000.0 / C)}
"""``(Gp |Fd|, GI |Fd|)`` of each reading as the study files use them."""
CONDITIONS = {"paper push": {}, "asymmetric wrench": {"Fd": [40.0, -25.0, -500.0, 10.0, -6.0, 4.0]},
              "anchors 10 um": {"anchors": 1e-5}, "anchors 0.1 mm": {"anchors": 1e-4}}


def variant(base, space, gains, Fd=None, anchors=0.0):
    """The paper's Eq. 13 case with a reading, its gains, a wrench and anchor errors."""
    c = base if Fd is None else dataclasses.replace(base, Fd=np.array(Fd, float))
    n = float(np.linalg.norm(c.Fd[:3]))
    g = dataclasses.replace(c.gains, error_space=space, Gp=np.full(6, gains[0] / n), GI=np.full(6, gains[1] / n))
    return dataclasses.replace(c, gains=g, params=with_anchor_errors(c.params, anchors, 0))


def describe(case, sm, x0) -> str:
    """The largest real pole of the case's sampled loop, its mode, and the loop signs."""
    loop = ClosedLoop(case, sm)
    lin = loop.linearize()
    w, V = np.linalg.eig(lin.discrete.A)
    s = np.log(w.astype(complex)) / lin.period
    j = int(np.argmax(s.real))
    v = np.abs(V[:, j]) / np.abs(V[:, j]).max()
    labels = [label.split("_", 1)[-1] if label.startswith("controller") else label
              for label in lin.discrete.state_labels]
    top = ", ".join(f"{lab} {x:.2f}" for x, lab in sorted(zip(v, labels), reverse=True)[:3])
    dx = lin.equilibrium[:6] - x0
    tiny = 1e-9 * np.abs(dx).max()  # a deflection that is rounding (the paper's lateral axes)
    signs = ("".join("0" if abs(d) <= tiny else "+" if g * d > 0 else "-" for g, d in zip(case.gains.Gp, dx))
             if case.gains.error_space in ("leg", "task") else "n/a")
    return f"max Re s {s[j].real:+8.3f} 1/s (Im {s[j].imag:+6.2f}); mode: {top}; sign(Gp_i dx_i*) {signs}"


def main() -> None:
    sm = load_model()
    base = load_study(study_path("paper")).case("eq13")
    x0 = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    for cond, kw in CONDITIONS.items():
        for space, gains in READINGS.items():
            case = variant(base, space, gains, **kw)
            print(f"{cond:18s} {space:10s} Gp|Fd| = {gains[0]:7.3f}: {describe(case, sm, x0)}")
    print("axes of sign(...):", " ".join(AXES))


if __name__ == "__main__":
    main()
