r"""The linear verdict of a closed loop with numpy alone: one Monte Carlo trial's fast path.

:mod:`stewart_pin.analysis.stability` builds the linear closed loop with python-control
(``control.interconnect``, ``sample_system``, ``damp``): named signals, reports, and the
oracle of this module. Here the same loop is a few matrix products, for the many trials of
a Monte Carlo study.

Plant. At the equilibrium ``(x*, tau*)``, from :meth:`ClosedLoop.plant_matrices` (Eq. 3 of
the actual model with the environment ``dFe = -Ke dx - Be dv`` inside it):

.. math::
    A = \begin{bmatrix} 0 & I \\ -\bar M^{-1}(\bar G + K_e) & -\bar M^{-1}(\bar C + B_e)
        \end{bmatrix}, \quad
    B = \begin{bmatrix} 0 \\ \bar M^{-1} \bar D \end{bmatrix}, \quad
    C = \begin{bmatrix} I & 0 \\ 0 & I \\ J & 0 \\ 0 & J \\ -K_e & -B_e \end{bmatrix},
    \quad D = 0

(outputs: pose, twist, leg lengths, leg rates, wrench: the law's 30 measured signals).
``Cbar = 0`` here, its exact value at rest (``C(x, x_d)`` is gravity plus a quadratic
form of the twist), where the report path keeps its central difference (rounding, ~1e-8).
``Mbar`` and ``Gbar`` come from the compiled twin of the task-space dynamics
(:func:`stewart_pin.model.compiled.static_linearization`: the same central differences as
:meth:`~stewart_pin.model.dynamics.TaskSpaceDynamics.linearize`, in C++, ~30x faster; the Python
method is its oracle in the tests).

Controller. The law's own linear form ``law.linear_form(op, T)`` (continuous, or sampled at
``T`` exactly as ``step`` runs it; the matrices of what ``law.linearize`` gives the report
path as a python-control system), plain arrays ``(Ac, Bc, Cc, Dc)``:
``xc' = Ac xc + Bc y``, ``tau = Cc xc + Dc y``.

Sampled loop (``T`` = control period). The plant under a zero-order hold,

.. math:: \exp\!\Big(T \begin{bmatrix} A & B \\ 0 & 0 \end{bmatrix}\Big)
          = \begin{bmatrix} A_d & B_d \\ 0 & I \end{bmatrix}

(``scipy.linalg.expm`` of the augmented matrix, as ``control.sample_system`` and
``scipy.signal.cont2discrete`` compute it); ``C`` is unchanged.

Closure. The measured signals feed the law and its forces the plant with a plus sign
(``control.interconnect`` by signal names), and ``D = 0`` leaves no algebraic loop:

.. math:: A_{cl} = \begin{bmatrix} A + B D_c C & B C_c \\ B_c C & A_c \end{bmatrix}

(with ``A_d``, ``B_d`` for a sampled loop). Its eigenvalues (``numpy.linalg.eigvals``, as
``control.poles``) are the loop's poles; a discrete pole ``z`` is reported as ``s =
log(z) / T`` and judged by the one stability rule of both paths,
:func:`stewart_pin.analysis.stability.poles_verdict`.

Equilibrium. :meth:`ClosedLoop.equilibrium_within_reach` with ``reduced=True``, the plant's tip
acceleration from the compiled task-space dynamics (the report path's is ``pin.constraintDynamics``:
the same to rounding, the equilibrium the same to the solver's tolerance): a law without
states is solved for the pose alone (6 unknowns instead of the 12 of the whole state, the same
root to the solver's tolerance); an equilibrium out of a leg's stroke or a universal joint's
limits has no verdict (``no equilibrium within reach``). Every other step is the report path's, so both give the same
verdicts and the same poles to rounding (``tests/test_linear_fast.py``).
"""

from __future__ import annotations

import numpy as np

from stewart_pin.analysis.stability import (
    ClosedLoop,
    StabilityVerdict,
    poles_verdict,
    sampled_period,
    signal_states,
)
from stewart_pin.model.dynamics import FD_STEP, Linearization
from stewart_pin.model.loading import StewartModel
from stewart_pin.simulation.case import Case


def zero_order_hold(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Ad, Bd)`` of ``x' = A x + B u`` with ``u`` held over ``T``: the blocks of
    ``expm(T [[A, B], [0, 0]])``."""
    n, m = B.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n], aug[:n, n:] = A, B
    from scipy.linalg import expm  # imported where used: importing this module stays cheap

    E = expm(T * aug)
    return E[:n, :n], E[:n, n:]


def closed_loop_matrix(A, B, C, Ac, Bc, Cc, Dc) -> np.ndarray:
    """The state matrix of plant ``(A, B, C, 0)`` closed by the controller ``(Ac, Bc, Cc,
    Dc)`` with positive feedback: ``[[A + B Dc C, B Cc], [Bc C, Ac]]``."""
    return np.block([[A + B @ Dc @ C, B @ Cc], [Bc @ C, Ac]])


def plant_matrices(loop: ClosedLoop, X: np.ndarray, tau: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of :meth:`ClosedLoop.plant_matrices` (``velocity=False``) with ``Mbar``
    and ``Gbar`` from the compiled task-space dynamics of the actual model."""
    from stewart_pin.model.compiled import static_linearization

    x = np.asarray(X[:6], float)
    Mbar, Gbar = static_linearization(loop.dyn.sm, x, tau, FD_STEP)
    J = loop.kin.jacobian(x)
    return loop.plant_from(Linearization(x, Mbar, np.zeros((6, 6)), Gbar, J.T, np.asarray(tau, float), J))


def with_signal_states(case: Case, A, B, C, T: float | None):
    """``(A, B, C)`` of the plant with the case's sensing and actuation states
    (:func:`~stewart_pin.analysis.stability.signal_states`; the plant itself without any)."""
    aug = signal_states(case, A, B, C, T)
    return (A, B, C) if aug is None else aug[:3]


def loop_matrices(loop: ClosedLoop, X: np.ndarray | None = None, continuous: bool = True
                  ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(A_continuous, A_discrete)``: the state matrices of ``loop`` closed about its
    equilibrium ``X`` (found, reduced, and checked to be within reach if not given:
    :meth:`ClosedLoop.equilibrium_within_reach`), states ``[dx, dv]`` then the law's.
    ``A_discrete`` is ``None`` for a continuous case; ``A_continuous`` is ``None`` when not
    asked for (``continuous=False``) and the case is sampled."""
    X = loop.equilibrium_within_reach(reduced=True) if X is None else X
    tau, _, _ = loop.control(X)
    A, B, C = plant_matrices(loop, X, tau)
    op = loop.operating_point(X)
    T = sampled_period(loop.case)
    cont = disc = None
    if continuous or T is None:
        k = loop.law.linear_form(op, None)
        Ac, Bc, Cc = with_signal_states(loop.case, A, B, C, None)
        cont = closed_loop_matrix(Ac, Bc, Cc, k.A, k.B, k.C, k.D)
    if T is not None:
        Ad, Bd = zero_order_hold(A, B, T)
        k = loop.law.linear_form(op, T)
        Ad, Bd, Cd = with_signal_states(loop.case, Ad, Bd, C, T)
        disc = closed_loop_matrix(Ad, Bd, Cd, k.A, k.B, k.C, k.D)
    return cont, disc


def loop_verdicts(loop: ClosedLoop, X: np.ndarray | None = None, continuous: bool = True
                  ) -> tuple[StabilityVerdict | None, StabilityVerdict | None]:
    """``(continuous, discrete)`` verdicts of :func:`loop_matrices`' loops (``None`` where
    it gives no matrix)."""
    cont, disc = loop_matrices(loop, X, continuous)
    return (None if cont is None else poles_verdict(np.linalg.eigvals(cont), None),
            None if disc is None else poles_verdict(np.linalg.eigvals(disc), sampled_period(loop.case)))


def fast_linear_verdict(case: Case, sm: StewartModel, controller=None) -> StabilityVerdict:
    """The verdict of a case's loop as simulated (discrete if sampled), as
    :func:`stewart_pin.analysis.stability.linear_verdict` gives it, with numpy alone
    (``controller``: the case's law if already built). The equilibrium is solved with the
    compiled task-space dynamics' tip acceleration
    (:func:`~stewart_pin.model.compiled.compiled_dynamics`); a law that evaluates its believed
    dynamics (Eq. 9's family, :attr:`~stewart_pin.control.registry.LawEntry.evaluates_dynamics`)
    is built again on their compiled evaluation
    (:class:`~stewart_pin.model.compiled.CompiledTaskSpaceDynamics`): the same law to
    rounding, its 100-200 evaluations 40-100 times faster."""
    from stewart_pin.control.believed import believed_model
    from stewart_pin.control.registry import law_entry
    from stewart_pin.model.compiled import CompiledTaskSpaceDynamics, compiled_dynamics
    from stewart_pin.simulation.case import build_controller

    if law_entry(case.law).evaluates_dynamics:  # Eq. 9's family: its inverse dynamics compiled
        controller = build_controller(case, sm, CompiledTaskSpaceDynamics(believed_model(sm, case.params)))
    cont, disc = loop_verdicts(ClosedLoop(case, sm, controller, plant=compiled_dynamics(sm)), continuous=False)
    verdict = disc if disc is not None else cont
    assert verdict is not None
    return verdict


AGREE, DISAGREE, FAILED = "agree", "disagree", "failed"
"""The values of a verdict check (:func:`check_verdict`): the two verdicts say the same,
they do not, or the python-control verdict could not be computed."""


def compare_verdicts(fast: StabilityVerdict, oracle: StabilityVerdict) -> str:
    """:data:`AGREE` when the numpy verdict ``fast`` and python-control's ``oracle`` say the
    same (both stable or both not, by :func:`~stewart_pin.analysis.stability.poles_verdict`'s
    rule), else :data:`DISAGREE`. Their poles agree to rounding (``tests/test_linear_fast.py``),
    so a disagreement is a loop at the stability edge or a defect of one path."""
    return AGREE if fast.stable == oracle.stable else DISAGREE


def check_verdict(fast: StabilityVerdict, case: Case, sm: StewartModel, controller=None) -> str:
    """The numpy verdict ``fast`` of ``case`` checked against python-control's
    (:meth:`ClosedLoop.linearize`, ``control.interconnect``, the loop as simulated):
    :func:`compare_verdicts`, or :data:`FAILED` if python-control's verdict raised."""
    try:
        oracle = ClosedLoop(case, sm, controller).linearize().verdict()
    except Exception:  # noqa: BLE001 -- a failed check is reported, not raised
        return FAILED
    return compare_verdicts(fast, oracle)
