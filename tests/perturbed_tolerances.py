"""Print the ``PERTURBED`` block of tests/test_kernel.py, measured again.

For every scenario of test_kernel.py (:data:`test_kernel.SCENARIOS`) the Python kernel is
run twice: from the scenario's own start at rest, and from that start moved by
:data:`NUDGE_M` (1e-15 m) along z. The two runs differ by rounding alone; their
:func:`test_kernel.disagreement` (the worst over the column groups of max difference over
max magnitude) is that scenario's entry. test_kernel.py allows a compiled kernel
``FACTOR`` times it.

Run from the repository's root, with the project importable::

    PYTHONPATH=. python tests/perturbed_tolerances.py

and paste what it prints over the block ``PERTURBED = {...}`` of tests/test_kernel.py
(its docstring included). It takes about as long as the Python half of the agreement test
(two Python runs of each scenario, 0.1-0.3 s simulated each). The file is not collected by
pytest (its name does not start with ``test_``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # test_kernel and its helpers

import test_kernel  # noqa: E402

from stewart_pin.model.loading import load_model  # noqa: E402
from stewart_pin.model.plant import Plant, rest_state  # noqa: E402
from stewart_pin.simulation.dispatch import run_case  # noqa: E402

NUDGE_M = 1e-15
"""How far the second run's start is moved along z (m)."""
WIDTH = 100
"""Longest line of the printed block (the project's line length is 120)."""


def perturbed(sm) -> dict[str, float]:
    """``{label: disagreement of the Python kernel with itself, start moved NUDGE_M along z}``."""
    x0 = Plant(sm).kin.x0
    out = {}
    for label, case in test_kernel.SCENARIOS.items():
        start = np.array(x0 if case.x_start is None else case.x_start, float)
        moved = start.copy()
        moved[2] += NUDGE_M
        a = run_case(case, sm, y0=rest_state(start), kernel="python")
        b = run_case(case, sm, y0=rest_state(moved), kernel="python")
        if (a.status, len(a.data)) != (b.status, len(b.data)):
            raise SystemExit(f"{label}: the nudged run ended otherwise ({b.status}, {len(b.data)} rows "
                             f"against {a.status}, {len(a.data)})")
        out[label] = test_kernel.disagreement(a, b)
    return out


def block(values: dict[str, float]) -> str:
    """The ``PERTURBED`` assignment and its docstring, as test_kernel.py holds them (items
    packed into lines of at most :data:`WIDTH` characters)."""
    lines, line = [], "   "
    for item in (f'"{k}": {v:.3g},' for k, v in values.items()):
        if len(line) + 1 + len(item) > WIDTH:
            lines.append(line)
            line = "   "
        line += " " + item
    lines.append(line)
    return ("PERTURBED = {\n" + "\n".join(lines) + "\n}\n"
            '"""Disagreement of the Python kernel with itself, start moved by 1e-15 m along z (printed by\n'
            'tests/perturbed_tolerances.py; a compiled kernel is allowed FACTOR times it)."""')


if __name__ == "__main__":
    print(block(perturbed(load_model())))
