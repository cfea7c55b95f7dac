"""Where a case runs: the Python loop or a compiled kernel, chosen by its ``kernel``.

:func:`run_case` runs one case on the kernel it names (:attr:`~stewart_pin.simulation.case.Case.kernel`,
or the ``kernel`` argument): ``"python"`` on :func:`~stewart_pin.simulation.case.simulate`
(the reference), the others on :func:`~stewart_pin.simulation.kernel.run_case_compiled` (the
same result to ~1e-12, many times faster). :func:`run_cases` runs many, those of a compiled
kernel in one batch on threads. The one module that knows both:
:mod:`~stewart_pin.simulation.case` and :mod:`~stewart_pin.simulation.kernel` do not import it.
"""

from __future__ import annotations

import numpy as np

from stewart_pin.control.laws import Law
from stewart_pin.model.loading import StewartModel
from stewart_pin.model.plant import Plant
from stewart_pin.simulation.case import Case, CaseResult, simulate
from stewart_pin.simulation.kernel import run_case_compiled, run_cases_compiled


def run_case(case: Case, sm: StewartModel, plant: Plant | None = None, progress=None,
             y0: np.ndarray | None = None, state0=None, kernel: str | None = None,
             controller: Law | None = None, signals0=None, env_state0: np.ndarray | None = None) -> CaseResult:
    """Simulate one case on the actual model ``sm``; never raises for a diverging run.

    ``progress``, if given, is called with the number of samples done (since its last
    call; once at the end on a compiled kernel). ``y0`` (``[x; x_dot]``) and ``state0`` (a
    state of the case's law, e.g. Eq. 13's with an integral of the impedance error) start
    the run elsewhere than at rest at ``x_start`` with the law's initial state (used to start
    near an equilibrium in the stability checks). ``kernel`` (default: the case's own,
    :attr:`Case.kernel`): ``"python"`` runs :func:`~stewart_pin.simulation.case.simulate`
    (``plant``: a :class:`~stewart_pin.model.plant.Plant` of ``sm`` it may reuse), another
    a compiled kernel. ``controller``: the case's law already built by
    :func:`~stewart_pin.simulation.case.build_controller` (a Monte Carlo trial builds it once
    for the simulation and the linear verdict); laws keep no state between calls, so it can
    be shared. ``signals0``: the sensing and actuation state to start from
    (:class:`~stewart_pin.simulation.actuation.SignalState`, e.g. a ``CaseResult.signals``).
    be shared. ``env_state0``: the environment's state to start from (a plane's friction
    anchor; default its initial state).
    """
    kernel = case.kernel if kernel is None else kernel
    # overflow is detected (non-finite values end the run as diverged), not warned about
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        if kernel == "python":
            return simulate(case, sm, plant, progress, y0, state0, controller, signals0=signals0,
                            env_state0=env_state0)
        return run_case_compiled(case, sm, kernel, progress=progress, y0=y0, state0=state0,
                                 controller=controller, signals0=signals0, env_state0=env_state0)


def run_cases(cases: list[Case], sm: StewartModel, threads: int = 2,
              controllers: list | None = None) -> list[CaseResult]:
    """:func:`run_case` of every case, in order, each on its own kernel; the cases of a
    compiled kernel in one batch on ``threads`` threads
    (:func:`~stewart_pin.simulation.kernel.run_cases_compiled`: each case its own Pinocchio
    data, the same result as alone). ``controllers``: each case's law already built, else
    built here."""
    laws = [None] * len(cases) if controllers is None else list(controllers)
    out: list[CaseResult | None] = [None] * len(cases)
    for kernel in sorted({c.kernel for c in cases}):
        index = [i for i, c in enumerate(cases) if c.kernel == kernel]
        if kernel == "python":
            batch = [run_case(cases[i], sm, controller=laws[i]) for i in index]
        else:  # overflow ends a run as diverged, not in warnings (as run_case)
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                batch = run_cases_compiled([cases[i] for i in index], sm, kernel, threads,
                                           controllers=[laws[i] for i in index])
        for i, r in zip(index, batch):
            out[i] = r
    return [r for r in out if r is not None]
