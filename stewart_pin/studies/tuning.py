r"""Gains of Eq. 12 for one case of a study: screened on the linear loop, checked by simulation.

The paper gives no values for the gains ``Gp`` and ``GI`` of the varying stiffness (Eq. 12),
only that ``Gp`` works well inversely proportional to the desired force. :func:`tune` finds
them for a study's own plant, task, impedance and environment by a stated rule:

1. **Candidates.** ``Gp |Fd| = s g_p`` and ``GI |Fd| = s g_i`` with ``g_p`` in
   :data:`GP_GRID` and ``g_i`` in :data:`GI_GRID`, each of either sign (every pair of signs),
   the same value on every axis; ``|Fd|`` is the norm of the force part of the desired
   wrench. ``s`` is the reading's grid scale (:func:`grid_scale`): 1 for the literal reading
   (``error_space = "leg"``); for the readings in world axes ``1 / |u^T (J^T 1)_f|``, with
   ``u`` the direction of the desired force and ``(J^T 1)_f`` the force part of the leg
   Jacobian's transpose applied to six equal leg errors at the start, so that a grid value
   gives those readings the loop gain the literal reading has on a push along ``u``. A zero
   ``GI`` is not a candidate: without the integral the impedance error is not removed
   (Eq. 13's purpose).
2. **Linear screen with a margin**: a candidate is admissible when the loop as simulated
   (sampled at the case's control rate, zero-order hold) is stable about its equilibrium in
   contact at the gains, at ``2 Gp`` and at ``2 GI``: the loop survives either gain doubled.
   A candidate whose equilibrium leaves a leg's stroke or a universal joint's limits has no
   verdict (``no equilibrium within reach``, in its ``reason``) and is not admissible.
   Where the reading integrates every axis the equilibrium does not depend on the gains and
   python-control's :class:`~stewart_pin.analysis.stability.GainSweep` gives the verdicts;
   otherwise (``projected``) the numpy verdict of :mod:`stewart_pin.analysis.linear_fast`,
   the same verdict at a fraction of the cost.
3. **Simulation.** Every admissible candidate is simulated for the case's duration on the
   study's kernel, beside the exact-model reference (Eq. 9 with the actual parameters on
   the same task). A candidate *holds* when its run ends ``ok``, has settled
   (:func:`stewart_pin.analysis.metrics.settling`) and ends with its wrench within
   :data:`WITHIN_PCT` of the reference's final wrench (the norm of the six-component
   difference over the norm of the reference's).
4. **The choice.** Of the candidates that hold, those whose RMS difference of the contact
   force to the reference's over the run is within :data:`TIE_PCT` of the smallest follow
   the reference equally well (a difference that small is the run's transient, not the
   gains); of them, the one whose sampled loop's slowest mode decays fastest (the most
   negative largest real pole; ties: the smaller gains), whose three verdicts
   python-control's own linearization of the loop
   (:func:`~stewart_pin.analysis.stability.linear_verdict`) confirms (where it does not,
   the next in that order, then the others by RMS difference).

The result is a table of every candidate (:data:`COLUMNS`) and a study-file snippet that
sets the chosen gains for the case.

What the controller believes, what the plant feels. The design rules of the laws (the
integral laws' ``rho`` rule, a law's context) read the believed environment
(``[environment.believed]``, default the true one:
:func:`~stewart_pin.simulation.environment.believed_environment`); the linear screens and the
simulations are of the plant, which feels the true one.

**A believed range** (``believed_ke = (low, high)``, ``--believed-ke LOW HIGH``): a controller
rarely knows the stiffness to a factor of ten, so each candidate can be judged over a range
of the PLANT's stiffness, the controller's design staying at its believed value. The plant's
environment is taken at ``points`` stiffnesses log-spaced over ``[low, high]`` (ends
included; :func:`with_plant_stiffness`: every stiffness of the environment scaled by
``Ke / Ke_0``, ``Ke_0`` a plane's or surface's ``Ke``, a spring-damper's largest
translational one, an environment of one's own's option ``Ke``), and the candidate's verdict
is the worst case over them: admissible when every screen is stable at every point, its
largest real pole the largest over the points, its run ``ok`` and settled at every point,
each against the reference on that point's plant, its distance to the reference and RMS
difference the largest over the points; it holds when it holds at every point, and
python-control confirms its verdicts at every point.

The integral laws (``eq10_integral``, ``eq9_integral``, :mod:`stewart_pin.control.integral`) have one gain,
``rho`` (``K_I = rho sigma A_hat^-1``), tuned by the same rule on a one-dimensional grid:
``rho`` in :data:`RHO_GRID`, admissible when the sampled loop is stable at ``rho`` and at
``2 rho`` (the numpy verdict of :mod:`stewart_pin.analysis.linear_fast`), simulated, held to
the reference as in step 3, and chosen as in step 4 (ties: the smaller ``rho``)
when python-control confirms both verdicts; its table has :data:`RHO_COLUMNS` and its
snippet sets ``[integral] rho`` (a study-level key: every ``eq10_integral`` and
``eq9_integral`` case of the file takes it).

A law of one's own (:mod:`stewart_pin.control.plugin`) that declares ``tunable = {option:
(low, high)}`` is tuned by the same rule on the grid of :data:`OPTION_GRID_POINTS` values per
option over its range (every combination), admissible when the sampled loop is stable at the
candidate and with each option doubled; its table has :func:`option_columns` and its snippet
sets the case's ``[case.options]``.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import pandas as pd

from stewart_pin.analysis.linear_fast import fast_linear_verdict
from stewart_pin.analysis.metrics import metrics_table
from stewart_pin.analysis.stability import NO_EQUILIBRIUM_IN_REACH, ClosedLoop, GainSweep, linear_verdict
from stewart_pin.control.laws import diag6
from stewart_pin.control.registry import LAW_REGISTRY, REFERENCE_LAW, law_entry
from stewart_pin.errors import StewartPinError, StudyError
from stewart_pin.model.groups import apply_estimates
from stewart_pin.model.kinematics import Kinematics
from stewart_pin.model.loading import StewartModel
from stewart_pin.simulation.case import Case, CaseResult
from stewart_pin.simulation.dispatch import run_case
from stewart_pin.simulation.environment import Plane, SpringDamper, UnilateralSurface, believed_environment
from stewart_pin.simulation.environment_plugin import PluginEnvironment
from stewart_pin.studies.reader import Study

GP_GRID = (10.0, 20.0, 50.0, 100.0, 200.0, 400.0, 800.0)
"""Magnitudes of ``Gp |Fd|`` tried (before the grid scale), each with either sign."""
GI_GRID = (100.0, 200.0, 500.0, 1000.0, 2000.0, 4000.0)
"""Magnitudes of ``GI |Fd|`` (1/s) tried (before the grid scale), each with either sign."""
WITHIN_PCT = 1.0
"""A candidate holds when its final wrench is within this share (%) of the reference's."""
TIE_PCT = 1.0
"""RMS force differences to the reference within this share (%) of the smallest are ties,
decided by the sampled loop's slowest mode (step 4)."""
RHO_GRID = (0.25, 0.5, 1.0, 1.5, 2.0, 4.0, 8.0)
"""Values of ``[integral] rho`` tried for the integral laws."""
RANGE_POINTS = 5
"""Plant stiffnesses a believed range is judged at by default (log-spaced, ends included)."""


def tunable_laws() -> list[str]:
    """The registered laws :func:`tune` finds gains for: those that need Eq. 12's gains (its
    grid of ``Gp |Fd|``, ``GI |Fd|``) or the integral baseline's settings (its ``rho``), as their
    entries declare; and any law of one's own that declares ``tunable`` options."""
    return [name for name, e in LAW_REGISTRY.items() if e.needs_gains or e.needs_integral]


OPTION_GRID_POINTS = 5
"""Values tried per tunable option of a law of one's own: equally spaced over its declared
range, ends included."""


@dataclass
class Tuning:
    """What :func:`tune` found: every candidate, the choice, and its study-file snippet."""

    case: str
    table: pd.DataFrame
    """One row per candidate (:data:`COLUMNS`), in the order tried."""
    best: dict | None
    """The chosen candidate's row, None where no candidate holds."""
    scale: float
    """The grid scale ``s`` of the reading (1 for ``rho``)."""
    options: tuple[str, ...] = ()
    """The tuned options of a law of one's own (``()`` for the built-in laws' gains)."""
    plant_ke: tuple[float, ...] = ()
    """The plant's stiffnesses each candidate was judged at (a believed range; ``()``: the
    study's own environment)."""

    def snippet(self) -> str:
        """The study-file lines that set the chosen gains in the case's ``[[case]]`` table (or
        ``[integral] rho``), and the same as ``--set`` options (a comment saying so where no
        candidate holds)."""
        if self.best is None:
            return (f"# stewart-pin tune: no candidate gains hold for case {self.case!r} "
                    "(see the table of candidates)\n")
        if self.options:
            values = {k: f"{self.best[k]:.10g}" for k in self.options}
            return (f"# stewart-pin tune: the options of case {self.case!r}; in its [case.options] table:\n"
                    + "".join(f"{k} = {v}\n" for k, v in values.items())
                    + "# or on the command line: "
                    + " ".join(f"--set case.{self.case}.options.{k}={v}" for k, v in values.items()) + "\n")
        if "rho" in self.best:
            rho = f"{self.best['rho']:.10g}"
            return (f"# stewart-pin tune: the integral gain of case {self.case!r}; in the [integral]\n"
                    f"# section (every eq10_integral and eq9_integral case of the file takes it):\n"
                    f"rho = {rho}\n"
                    f"# or on the command line: --set integral.rho={rho}\n")
        gp, gi = f"{self.best['gp_times_fd']:.10g}", f"{self.best['gi_times_fd']:.10g}"
        return (f"# stewart-pin tune: the gains of case {self.case!r}; in its [[case]] table, in place of\n"
                f"# any Gp / GI / gp_times_fd / gi_times_fd it has:\n"
                f"gp_times_fd = {gp}\n"
                f"gi_times_fd = {gi}\n"
                f"# or on the command line: --set case.{self.case}.gp_times_fd={gp} "
                f"--set case.{self.case}.gi_times_fd={gi}\n")


COLUMNS = ("gp_times_fd", "gi_times_fd", "linear_stable", "linear_max_real_pole_per_s",
           "stable_with_twice_gp", "stable_with_twice_gi", "admissible", "status", "settled",
           "final_to_reference_pct", "rms_force_diff_to_reference_N", "holds", "rank", "reason")
"""The candidates table: the gains (``Gp |Fd|`` and ``GI |Fd|``), the linear loop's verdict and
largest real pole (1/s, the loop as simulated), the verdicts with each gain doubled,
``admissible`` (all three stable), then for simulated candidates only: the run's status,
``settled``, the final wrench's distance to the reference's (%) and the RMS difference of the
contact force to the reference's (N), ``holds`` (the rule of step 3) and ``rank``, the place
in step 4's order of those that hold (1 first; empty for the others); ``reason``: why a
screen has no verdict (``no equilibrium within reach: ...`` where the loop's equilibrium
leaves a leg's stroke or a universal joint's limits: not stable), empty otherwise."""


RHO_COLUMNS = ("rho", "linear_stable", "linear_max_real_pole_per_s", "stable_with_twice_rho",
               "admissible", "status", "settled", "final_to_reference_pct",
               "rms_force_diff_to_reference_N", "holds", "rank", "reason")
"""The candidates table of the integral baseline: as :data:`COLUMNS` with ``rho`` for the
two gains and one margin, the verdict at ``2 rho``."""


def force_norm(Fd: np.ndarray) -> float:
    """``|Fd|``: the norm of the force part of a desired wrench (N)."""
    return float(np.linalg.norm(np.asarray(Fd, float)[:3]))


def grid_scale(case: Case, sm: StewartModel) -> float:
    """The grid scale ``s`` of the case's reading (step 1 of the module's rule)."""
    assert case.gains is not None
    if case.gains.error_space == "leg":
        return 1.0
    believed = apply_estimates(sm, case.params)
    kin = Kinematics(believed)
    x = case.x_start if case.x_start is not None else kin.x0
    u = np.asarray(case.Fd[:3], float) / force_norm(case.Fd)
    c = abs(float(u @ (kin.jacobian(x).T @ np.ones(6))[:3]))
    return 1.0 / c if c > 1e-12 else 1.0


class _Screen:
    """The sampled loop's verdict for many gains: a :class:`GainSweep` where the law
    integrates every axis (one linearization of the plant, one equilibrium for every gain:
    out of reach, no candidate has a verdict), else the numpy verdict per candidate."""

    def __init__(self, case: Case, sm: StewartModel):
        self.case, self.sm = case, sm
        self.sweep: GainSweep | None = None
        self.unreachable = ""
        try:
            loop = ClosedLoop(case, sm)
            self.sweep = GainSweep(loop)
        except StewartPinError as err:
            if str(err).startswith(NO_EQUILIBRIUM_IN_REACH):
                self.unreachable = str(err)

    def __call__(self, cp: float, ci: float) -> tuple[bool, float, str]:
        """``(stable, largest real pole, reason)`` of the loop at the gains (reason: why
        there is no verdict, or empty)."""
        if self.unreachable:
            return False, float("nan"), self.unreachable
        case = with_gains(self.case, cp, ci)
        assert case.gains is not None
        if self.sweep is None:
            return _fast_verdict(case, self.sm)
        cont, disc = self.sweep.verdicts(case.gains.Gp, case.gains.GI)
        v = disc if disc is not None else cont
        return bool(v.stable), float(v.max_real_pole), ""


def with_gains(case: Case, gp_times_fd: float, gi_times_fd: float) -> Case:
    """``case`` with ``Gp = gp_times_fd / |Fd|`` and ``GI = gi_times_fd / |Fd|`` on every axis."""
    assert case.gains is not None
    norm = force_norm(case.Fd)
    gains = dataclasses.replace(case.gains, Gp=diag6(gp_times_fd / norm), GI=diag6(gi_times_fd / norm))
    return dataclasses.replace(case, gains=gains)


def with_rho(case: Case, rho: float) -> Case:
    """The integral law's ``case`` with ``[integral] rho = rho``."""
    assert case.integral is not None
    return dataclasses.replace(case, integral=dataclasses.replace(case.integral, rho=rho))


def reference_case(case: Case) -> Case:
    """Eq. 9 with the exact model on the case's own task: what the tuned law is held to."""
    return dataclasses.replace(case, name=f"{case.name}-reference", law=REFERENCE_LAW, params=None,
                               params_name="exact", gains=None, reference=None, integral=None,
                               law_options={})


def environment_stiffness(env) -> float:
    """``Ke_0``, the stiffness a believed range is of: a plane's or a surface's ``Ke``, a
    spring-damper's largest translational one, an environment of one's own's option ``Ke``."""
    if isinstance(env, PluginEnvironment):
        value = env.options.get("Ke")
        if not (isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0):
            raise StudyError(f"{env.where}: a believed range needs its option Ke (a positive number), "
                             f"got {value!r}")
        return float(value)
    if isinstance(env, SpringDamper):
        return float(np.max(env.Ke[:3]))
    if isinstance(env, (Plane, UnilateralSurface)):
        return float(env.Ke)
    raise StudyError(f"a believed range needs a known environment stiffness, not {type(env).__name__}")


def with_plant_stiffness(case: Case, Ke: float) -> Case:
    """``case`` whose plant feels the stiffness ``Ke`` (every stiffness of its environment
    scaled by ``Ke / Ke_0``, :func:`environment_stiffness`), the controller believing what it
    believed (its believed environment unchanged)."""
    env: Any = case.environment
    was = believed_environment(env)
    factor = Ke / environment_stiffness(env)
    new: Any
    if isinstance(env, PluginEnvironment):
        believed = {**(env.believed or {}), "Ke": (env.believed or {}).get("Ke", env.options["Ke"])}
        new = dataclasses.replace(env, options={**env.options, "Ke": float(Ke)}, believed=believed)
    else:
        stiff = ("Ke", "Kt") if isinstance(env, Plane) else ("Ke",)
        values = {k: getattr(env, k) * factor for k in stiff}
        believed = {k: getattr(was, k) for k in stiff + (("Be", "Bt") if isinstance(env, Plane) else ("Be",))}
        new = dataclasses.replace(env, **values, believed=believed)
    return dataclasses.replace(case, environment=new)


def plant_cases(case: Case, believed_ke: tuple[float, float] | None, points: int) -> list[Case]:
    """The plants a candidate is judged on: the case itself, or over a believed range
    ``points`` log-spaced stiffnesses (:func:`with_plant_stiffness`)."""
    if believed_ke is None:
        return [case]
    low, high = (float(v) for v in believed_ke)
    if not (0.0 < low < high and np.isfinite(high)):
        raise StudyError(f"--believed-ke: LOW and HIGH must be positive with LOW < HIGH, got {low:g} {high:g}")
    if not (isinstance(points, int) and points >= 2):
        raise StudyError(f"--points: at least 2 stiffnesses over the range, got {points!r}")
    return [with_plant_stiffness(case, float(k)) for k in np.geomspace(low, high, points)]


def _worst(verdicts: list[tuple[bool, float, str]]) -> tuple[bool, float, str]:
    """The worst case of verdicts ``(stable, largest real pole, reason)`` over the plants."""
    poles = [p for _, p, _ in verdicts]
    return (all(v for v, _, _ in verdicts), float("nan") if np.isnan(poles).any() else max(poles),
            next((r for _, _, r in verdicts if r), ""))


def _final_to_reference_pct(run: CaseResult, reference: CaseResult) -> float:
    from stewart_pin.columns import WRENCH

    final = run.data[list(WRENCH)].to_numpy()[-1]
    ref = reference.data[list(WRENCH)].to_numpy()[-1]
    return float(100.0 * np.linalg.norm(final - ref) / np.linalg.norm(ref))


def _python_control_stable(case: Case, sm: StewartModel) -> bool:
    try:
        return bool(linear_verdict(case, sm).stable)
    except StewartPinError:
        return False


def _fast_verdict(case: Case, sm: StewartModel) -> tuple[bool, float, str]:
    """``(stable, largest real pole, reason)``: the numpy verdict, or none (no equilibrium
    within reach, or none found) and why."""
    try:
        v = fast_linear_verdict(case, sm)
    except StewartPinError as err:
        return False, float("nan"), str(err)
    return bool(v.stable), float(v.max_real_pole), ""


def _simulate(rows: list[dict], make: Callable[[dict, Case], Case], plants: list[Case], sm: StewartModel,
              progress, done: int) -> None:
    """Step 3 of the rule on the candidate ``rows`` (each run is ``make(row, plant)``), on
    every plant of ``plants`` against its own reference: the worst case."""
    references = [run_case(reference_case(c), sm) for c in plants]
    total = done + len(rows)
    for row in rows:
        row["settled"], pct, rms = True, [], []
        for plant, reference in zip(plants, references):
            run = run_case(make(row, plant), sm)
            m = metrics_table([reference, run], reference.case.name).iloc[1]
            if row.get("status", "ok") == "ok":
                row["status"] = run.status
            row["settled"] = row["settled"] and run.status == "ok" and bool(m["settled"])
            if run.status == "ok":
                pct.append(_final_to_reference_pct(run, reference))
                rms.append(float(m["rms_force_diff_to_reference_N"]))
        if row["status"] == "ok":
            row["final_to_reference_pct"], row["rms_force_diff_to_reference_N"] = max(pct), max(rms)
        row["holds"] = bool(row["settled"] and row.get("final_to_reference_pct", np.inf) <= WITHIN_PCT)
        done += 1
        if progress is not None:
            progress(done, total)


def _table(rows: list[dict], columns: tuple[str, ...]) -> pd.DataFrame:
    table = pd.DataFrame(rows, columns=list(columns))
    table["rank"] = table["rank"].astype("Int64")
    return table


def _in_order_of_choice(held: list[dict], gains: tuple[str, ...]) -> list[dict]:
    """The candidates that hold in the order of step 4, each given its ``rank``: the ties
    (RMS difference within :data:`TIE_PCT` of the smallest) by largest real pole, then the
    smaller gains; then the others by RMS difference."""
    if not held:
        return []
    rms = "rms_force_diff_to_reference_N"
    edge = min(r[rms] for r in held) * (1.0 + TIE_PCT / 100.0)

    def key(r: dict) -> tuple:
        tie = r[rms] <= edge
        return (not tie, r["linear_max_real_pole_per_s"] if tie else r[rms], *(abs(r[g]) for g in gains))

    ordered = sorted(held, key=key)
    for rank, row in enumerate(ordered, 1):
        row["rank"] = rank
    return ordered


def _tune_rho(case: Case, sm: StewartModel, progress, plants: list[Case]) -> Tuning:
    """``[integral] rho`` of an ``eq10_integral`` or ``eq9_integral`` case (the module's rule, one dimension)."""
    rows: list[dict] = []
    for k, rho in enumerate(RHO_GRID):
        (stable, pole, why), (twice, _, why2) = (_worst([_fast_verdict(with_rho(c, rho), sm) for c in plants]),
                                                  _worst([_fast_verdict(with_rho(c, 2 * rho), sm) for c in plants]))
        rows.append({"rho": rho, "linear_stable": stable, "linear_max_real_pole_per_s": pole,
                     "stable_with_twice_rho": twice, "admissible": stable and twice,
                     "reason": why or why2})
        if progress is not None:
            progress(2 * (k + 1), 2 * len(RHO_GRID))
    admissible = [r for r in rows if r["admissible"]]
    _simulate(admissible, lambda r, c: with_rho(c, r["rho"]), plants, sm, progress, 2 * len(RHO_GRID))
    best = None
    for row in _in_order_of_choice([r for r in admissible if r["holds"]], ("rho",)):
        if all(_python_control_stable(with_rho(c, f * row["rho"]), sm) for f in (1.0, 2.0) for c in plants):
            best = row
            break
    return Tuning(case.name, _table(rows, RHO_COLUMNS), best, 1.0)


def option_columns(options) -> tuple[str, ...]:
    """The candidates table of a law of one's own: its options, then as :data:`RHO_COLUMNS`
    with ``stable_with_twice`` (the verdict with each option doubled, the margin)."""
    return (*options, "linear_stable", "linear_max_real_pole_per_s", "stable_with_twice", "admissible",
            "status", "settled", "final_to_reference_pct", "rms_force_diff_to_reference_N", "holds",
            "rank", "reason")


def with_options(case: Case, values: dict) -> Case:
    """A law of one's own's ``case`` with its options ``values`` over its own."""
    return dataclasses.replace(case, law_options={**case.law_options, **values})


def _tune_options(case: Case, sm: StewartModel, progress, tunable: dict, plants: list[Case]) -> Tuning:
    """The ``tunable`` options of a law of one's own (the module's rule on the grid of
    :data:`OPTION_GRID_POINTS` values per option; the margin: stable with each option doubled)."""
    names = tuple(tunable)
    grids = [np.linspace(float(lo), float(hi), OPTION_GRID_POINTS) for lo, hi in tunable.values()]
    candidates = [dict(zip(names, map(float, point))) for point in itertools.product(*grids)]
    rows: list[dict] = []
    total = (1 + len(names)) * len(candidates)
    for k, values in enumerate(candidates):
        stable, pole, why = _worst([_fast_verdict(with_options(c, values), sm) for c in plants])
        doubled = [_worst([_fast_verdict(with_options(c, {**values, n: 2.0 * values[n]}), sm) for c in plants])
                   for n in names]
        twice = all(v[0] for v in doubled)
        rows.append({**values, "linear_stable": stable, "linear_max_real_pole_per_s": pole,
                     "stable_with_twice": twice, "admissible": stable and twice,
                     "reason": why or next((v[2] for v in doubled if v[2]), "")})
        if progress is not None:
            progress((1 + len(names)) * (k + 1), total)
    admissible = [r for r in rows if r["admissible"]]
    _simulate(admissible, lambda r, c: with_options(c, {n: r[n] for n in names}), plants, sm, progress, total)
    best = None
    for row in _in_order_of_choice([r for r in admissible if r["holds"]], names):
        values = {n: row[n] for n in names}
        variants = [values] + [{**values, n: 2.0 * values[n]} for n in names]
        if all(_python_control_stable(with_options(c, v), sm) for v in variants for c in plants):
            best = row
            break
    return Tuning(case.name, _table(rows, option_columns(names)), best, 1.0, names)


def tune(study: Study, case_name: str, sm: StewartModel,
         progress: Callable[[int, int], None] | None = None,
         believed_ke: tuple[float, float] | None = None, points: int = RANGE_POINTS) -> Tuning:
    """Gains of Eq. 12 for one case of ``study`` by the module's rule.

    Parameters
    ----------
    study : Study
        The loaded study file; its plant, task, impedance, environment and sampling are the
        case's.
    case_name : str
        The case to tune (an ``eq13`` case, in any reading of Eq. 12, or an
        ``eq10_integral`` or ``eq9_integral`` case: its ``rho``).
    sm : StewartModel
        The actual plant.
    progress : callable, optional
        Called as ``progress(done, total)`` after each linear screen and each simulation.
    believed_ke : (float, float), optional
        A believed range ``(low, high)`` of the plant's stiffness (N/m): each candidate
        judged at ``points`` log-spaced stiffnesses over it, the worst case (the module's
        rule); default: the study's environment alone.
    points : int
        The stiffnesses of the range (ends included, at least 2).

    Returns
    -------
    Tuning
        Every candidate and the choice.
    """
    try:
        case = study.case(case_name)
    except KeyError:
        names = ", ".join(c.name for c in study.cases)
        raise StudyError(f"{study.path or study.name}: no case {case_name!r} (cases: {names})") from None
    entry = law_entry(case.law)
    plants = plant_cases(case, believed_ke, points)
    result = _tune(case, entry, sm, progress, plants)
    if believed_ke is not None:
        result.plant_ke = tuple(environment_stiffness(c.environment) for c in plants)
    return result


def _tune(case: Case, entry, sm: StewartModel, progress, plants: list[Case]) -> Tuning:
    """:func:`tune` of ``case`` (its law's ``entry``) judged on ``plants`` (the worst case)."""
    case_name = case.name
    if entry.source is not None:  # a law of one's own: the options it declares tunable
        if not entry.tunable:
            raise StudyError(f"case {case_name!r} runs {case.law}: its class declares no tunable options "
                             "(a class attribute tunable = {'option': (low, high)})")
        return _tune_options(case, sm, progress, entry.tunable, plants)
    if not (entry.needs_gains or entry.needs_integral):
        raise StudyError(f"case {case_name!r} runs {case.law}: tune finds gains for "
                         f"{', '.join(tunable_laws())} only")
    if entry.needs_integral:
        return _tune_rho(case, sm, progress, plants)
    if force_norm(case.Fd) == 0.0:
        raise StudyError(f"case {case_name!r}: tuning Gp |Fd| needs a non-zero desired force")
    scale = grid_scale(case, sm)
    signed_p = [sign * g for g in GP_GRID for sign in (1.0, -1.0)]
    signed_i = [sign * g for g in GI_GRID for sign in (1.0, -1.0)]
    pairs = [(scale * p, scale * i) for p, i in itertools.product(signed_p, signed_i)]
    screens = [_Screen(c, sm) for c in plants]

    def screen(cp: float, ci: float) -> tuple[bool, float, str]:
        return _worst([one(cp, ci) for one in screens])

    total = 3 * len(pairs)
    rows: list[dict] = []
    done = 0
    for cp, ci in pairs:
        verdicts = [screen(cp, ci), screen(2.0 * cp, ci), screen(cp, 2.0 * ci)]
        done += 3
        if progress is not None:
            progress(done, total)
        (stable, pole, why), (twice_p, _, why_p), (twice_i, _, why_i) = verdicts
        rows.append({"gp_times_fd": cp, "gi_times_fd": ci, "linear_stable": stable,
                     "linear_max_real_pole_per_s": pole, "stable_with_twice_gp": twice_p,
                     "stable_with_twice_gi": twice_i, "admissible": stable and twice_p and twice_i,
                     "reason": why or why_p or why_i})
    admissible = [r for r in rows if r["admissible"]]
    _simulate(admissible, lambda r, c: with_gains(c, r["gp_times_fd"], r["gi_times_fd"]), plants, sm, progress,
              done)
    best = None
    for row in _in_order_of_choice([r for r in admissible if r["holds"]], ("gp_times_fd", "gi_times_fd")):
        cp, ci = row["gp_times_fd"], row["gi_times_fd"]
        doubled = ((cp, ci), (2.0 * cp, ci), (cp, 2.0 * ci))
        if all(_python_control_stable(with_gains(c, p, i), sm) for p, i in doubled for c in plants):
            best = row
            break
    return Tuning(case_name, _table(rows, COLUMNS), best, scale)
