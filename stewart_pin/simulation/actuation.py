r"""What the legs apply: the commanded forces delayed, saturated and lagged.

A law commands the leg forces ``u_k`` at sample ``k``; the legs apply ``tau_k``, held over the
sample (zero-order hold), through three models, each off by default, in this order:

1. a delay of ``N`` samples (``[sensing] delay_samples``): ``v_k = u_{k-N}``, and before the
   first ``N`` samples have passed the first command acts (``v_k = u_0`` for ``k < N``);
2. saturation at the model's actuator effort limits (``[actuation] saturate``;
   ``model.effortLimit`` of the actuated joints, ``inf`` where the model gives none):
   ``s_k = clip(v_k, -limit, limit)``;
3. a first-order lag of time constant ``T_a`` (``[actuation] lag_s``), per control sample:
   ``tau_k = a tau_{k-1} + (1 - a) s_k`` with ``a = exp(-T / T_a)`` (:func:`lag_pole`; the
   lag's exact response at the end of a sample to ``s_k`` held over it, applied over the
   sample; it starts at rest at its first input, ``tau_{-1} = s_0``).

:class:`Actuators` runs them sample by sample (the Python loop); the compiled kernel's twin
is ``cpp/actuation.cpp``. :class:`SignalState` is what the sensing and actuation chain
carries from one sample to the next (the force filter, the delay line, the lag), from which a
run resumes. :func:`delay_lag_form` is their linear model for the stability analysis (the
delay and the lag are linear; saturation is not and is left out: a linear verdict is local,
about an equilibrium inside the limits).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stewart_pin.control.sensing import SensingSettings


@dataclass(frozen=True)
class ActuationSettings:
    """The study format's ``[actuation]``: ``saturate`` (clip the forces at the model's effort
    limits) and ``lag_s`` (s; 0: none), the time constant of a first-order lag."""

    saturate: bool = False
    lag_s: float = 0.0

    @property
    def any(self) -> bool:
        """True when a model is on."""
        return self.saturate or self.lag_s > 0.0

    def problem(self) -> str | None:
        """What is wrong with the settings, or ``None``."""
        if not isinstance(self.saturate, bool):
            return f"saturate must be true or false, got {self.saturate!r}"
        if not (np.isfinite(self.lag_s) and self.lag_s >= 0.0):
            return f"lag_s must be a time constant >= 0 (s), got {self.lag_s:g}"
        return None


def lag_pole(lag_s: float, T: float) -> float:
    """The pole ``a = exp(-T / T_a)`` of the actuator lag sampled at ``T``; 0 for no lag."""
    return float(np.exp(-T / lag_s)) if lag_s > 0.0 else 0.0


@dataclass
class SignalState:
    """The state of the sensing and actuation chain between two samples: the force filter's
    last output (6), the delay line (the last ``N`` commands, oldest first, ``N x 6``) and the
    lag's last output (6); ``None`` where a model is off or before its first sample."""

    force_filter: np.ndarray | None = None
    delay_line: np.ndarray | None = None
    lag: np.ndarray | None = None


def effort_limits(sm) -> np.ndarray:
    """The actuated legs' effort limits (N) of the model ``sm`` (``inf`` where none)."""
    lim = np.array(sm.model.effortLimit[sm.actuated_v], float)
    return np.where(lim > 0.0, lim, np.inf)


class Actuators:
    """The commanded leg forces to the applied ones (module docstring), sample by sample.

    Parameters
    ----------
    sensing : SensingSettings
        Its ``delay_samples``.
    actuation : ActuationSettings
        Saturation and lag.
    period : float
        The control period (s).
    limits : array of 6 floats
        The effort limits (N) used if ``actuation.saturate``.
    state : SignalState, optional
        Where to start (its ``delay_line`` and ``lag``); ``None``: at the first command.
    """

    def __init__(self, sensing: SensingSettings, actuation: ActuationSettings, period: float,
                 limits=None, state: SignalState | None = None):
        self.N = int(sensing.delay_samples)
        self.limits = (np.asarray(limits, float) if actuation.saturate and limits is not None else None)
        self.pole = lag_pole(actuation.lag_s, period)
        self.lagged = actuation.lag_s > 0.0
        st = SignalState() if state is None else state
        self.line = None if st.delay_line is None else np.array(st.delay_line, float)
        self.last = None if st.lag is None else np.array(st.lag, float)

    def apply(self, u: np.ndarray) -> np.ndarray:
        """The forces applied over this sample from the command ``u`` of this sample."""
        v = u
        if self.N > 0:
            if self.line is None:
                self.line = np.tile(u, (self.N, 1))
            v = self.line[0].copy()
            self.line = np.vstack([self.line[1:], u])
        if self.limits is not None:
            v = np.clip(v, -self.limits, self.limits)
        if self.lagged:
            prev = v if self.last is None else self.last
            self.last = self.pole * prev + (1.0 - self.pole) * v
            return self.last.copy()
        return v


def delay_lag_form(N: int, lag_pole_: float, lagged: bool, T: float | None, lag_s: float = 0.0):
    r"""``(A, B, C, D)`` of the linear chain from the commanded to the applied leg forces.

    Sampled at ``T``: the delay's shift register ``w`` (``6 N`` states, ``w_{k+1} = [w_k[1:],
    u_k]``, ``v_k = w_k[0]``) then the lag (6 states ``p``, ``tau_k = a p_k + (1 - a) v_k``,
    ``p_{k+1} = tau_k``). Continuous (``T = None``): the lag ``p' = (v - p) / T_a``, ``tau =
    p``; a delay has no finite continuous form and is left out of the continuous loop (the
    loop as simulated is the sampled one). ``None`` when the chain is the identity.
    """
    n_delay = 6 * N if T is not None else 0
    n_lag = 6 if lagged else 0
    if n_delay + n_lag == 0:
        return None
    I6 = np.eye(6)
    # the delay: states w (oldest first), input u, output v
    if n_delay:
        Aw = np.zeros((n_delay, n_delay))
        Aw[:-6, 6:] = np.eye(n_delay - 6)
        Bw = np.zeros((n_delay, 6))
        Bw[-6:] = I6
        Cw = np.zeros((6, n_delay))
        Cw[:, :6] = I6
        Dw = np.zeros((6, 6))
    else:
        Aw, Bw, Cw, Dw = np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((6, 0)), I6
    if not n_lag:
        return Aw, Bw, Cw, Dw
    if T is None:
        Al, Bl, Cl, Dl = -I6 / lag_s, I6 / lag_s, I6, np.zeros((6, 6))
    else:
        a = lag_pole_
        Al, Bl, Cl, Dl = a * I6, (1 - a) * I6, a * I6, (1 - a) * I6
    # in series: u -> delay -> lag
    A = np.block([[Aw, np.zeros((n_delay, 6))], [Bl @ Cw, Al]])
    B = np.vstack([Bw, Bl @ Dw])
    C = np.hstack([Dl @ Cw, Cl])
    D = Dl @ Dw
    return A, B, C, D
