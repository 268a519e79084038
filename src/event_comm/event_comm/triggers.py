"""Broadcast trigger policies: each decides, from the aircraft's own state and what it last sent,
whether to broadcast now (`should_send`). Paper 001 §3.3, eq. (25)-(27), Remark 2.

Event triggers watch measurement errors E_p, E_v since the last broadcast (t_k), one of two ways:
* `estimate` (default): E_p = p − p̂, E_v = v − v̂, the gap between the aircraft's true state and
  what its receivers estimate from its last broadcast with their own estimator
  (`estimators.py`). What a neighbour's safety filter uses is that estimate, so this fires when
  it drifts, whatever the reason (a tracking error, or the aircraft turning away to avoid).
* `tracking_error`: the paper's E_p = e_p − e_p(t_k), E_v = e_v − e_v(t_k), e the tracking error
  against the corrected reference. With the `ReferenceOffset` estimator the two differ by how
  far the reference correction moved since t_k: E = (p − p̂) − (c(t) − c(t_k)), c = p_ref − p_d.

The ŵ term of eq. 26 (ŵ the aircraft's own disturbance estimate, m/s²), `disturbance_term`:
* `none`: left out.
* `literal`: ½‖ŵ‖², as the paper writes it. Under a persistent disturbance it alone exceeds any
  threshold the other terms meet (the paper's 3-5 m/s² give ½‖ŵ‖² ≥ 4.5), so it fires at every
  sample; and the Zeno argument, which bounds the time T needs to grow from 0 after an event,
  does not apply, since T does not start at 0.
* `increment`: ½‖ŵ − ŵ(t_k)‖², which is 0 right after every event as the Zeno proof needs (its
  T(t_k) = 0) and grows with how much the estimate, and so the control, changed since.

Both event triggers take the first call (nothing sent yet) as an event, are evaluated only at
their sample instants (every `sample_period_s`; the paper samples every 0.1 s), and never fire
sooner than `min_inter_event_s` after the last event: the explicit lower bound on inter-event
times that rules out Zeno behaviour in a sampled system.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Optional, Protocol, get_args

import numpy as np

from .estimators import Estimator
from .reports import NO_CORRECTION, BroadcastReport, Correction

TIME_TOLERANCE_S = 1e-9
"""Absorbs floating-point drift of t = k·dt when comparing times on the step grid."""
Watch = Literal["estimate", "tracking_error"]
DisturbanceTerm = Literal["none", "literal", "increment"]
WATCHES: tuple[str, ...] = get_args(Watch)
DISTURBANCE_TERMS: tuple[str, ...] = get_args(DisturbanceTerm)


class TriggerPolicy(Protocol):
    def should_send(self, t: float, position_m, velocity_mps, last_sent: Optional[BroadcastReport],
                    correction: Correction = NO_CORRECTION, disturbance_mps2=None) -> bool: ...

    def state(self) -> dict[str, float]:
        """The trigger's internal quantities at the last call, for diagnostics."""


@dataclass
class PeriodicTrigger:
    """Time-triggered broadcast every `period_s` (the paper's "without ETM" case at one step)."""

    period_s: float

    def __post_init__(self):
        if not self.period_s > 0:
            raise ValueError(f"period_s = {self.period_s}: expected a positive number of seconds")

    def should_send(self, t, position_m, velocity_mps, last_sent, correction=NO_CORRECTION, disturbance_mps2=None):
        return last_sent is None or t - last_sent.stamp_s >= self.period_s - TIME_TOLERANCE_S

    def state(self) -> dict[str, float]:
        return {}


@dataclass(frozen=True)
class TriggerFunction:
    """T_i(E_p, E_v) = w_v ||E_v||² + w_p ||E_p||² (eq. 26), plus its ŵ term when given.

    The paper's weights are products of bounds, σ̲(N)σ̲(Q)σ̲(A)/2 for E_v and
    3σ̲(Γ)σ̲(H)σ̲(Λ)σ̲(A) for E_p; they are parameters here (a scenario may compute them from
    its graph and gains): `velocity_weight` in 1/(m/s)², `position_weight` in 1/m².
    """

    position_weight: float
    velocity_weight: float

    def __post_init__(self):
        for name in ("position_weight", "velocity_weight"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} = {getattr(self, name)}: expected a number ≥ 0")

    def __call__(self, position_error_m: np.ndarray, velocity_error_mps: np.ndarray, disturbance_term_mps2=None) -> float:
        """With `disturbance_term_mps2` the vector whose ½‖·‖² eq. 26 adds (ŵ or ŵ − ŵ(t_k))."""
        w = 0.0 if disturbance_term_mps2 is None else 0.5 * float(np.dot(disturbance_term_mps2, disturbance_term_mps2))
        return (self.velocity_weight * float(np.dot(velocity_error_mps, velocity_error_mps))
                + self.position_weight * float(np.dot(position_error_m, position_error_m)) + w)


def measurement_errors(estimator: Estimator, t: float, position_m, velocity_mps, last_sent: BroadcastReport,
                       correction: Correction = NO_CORRECTION, watch: Watch = "estimate"):
    """(E_p, E_v): true state minus the receivers' estimate from `last_sent`; watching the tracking
    error, less how far the reference correction moved since (see the module docstring)."""
    p_hat, v_hat = estimator.predict(last_sent, t)
    e_p, e_v = np.asarray(position_m) - p_hat, np.asarray(velocity_mps) - v_hat
    if watch == "tracking_error":
        e_p = e_p - (correction.position_m - last_sent.correction.position_m)
        e_v = e_v - (correction.velocity_mps - last_sent.correction.velocity_mps)
    return e_p, e_v


@dataclass
class EventCondition:
    """What both event triggers share: the value T at a sample, when they may fire, and ŵ(t_k)."""

    estimator: Estimator
    trigger_function: TriggerFunction
    min_inter_event_s: float
    sample_period_s: float = 0.0  # 0: every call is a sample
    watch: Watch = "estimate"
    disturbance_term: DisturbanceTerm = "none"
    disturbance_at_event: Optional[np.ndarray] = field(init=False, default=None)

    def __post_init__(self):
        if not self.min_inter_event_s >= 0:
            raise ValueError(f"min_inter_event_s = {self.min_inter_event_s}: expected a number of seconds ≥ 0")
        if not self.sample_period_s >= 0:
            raise ValueError(f"sample_period_s = {self.sample_period_s}: expected a number of seconds ≥ 0")
        if self.watch not in WATCHES:
            raise ValueError(f"watch = {self.watch!r}: expected one of {', '.join(WATCHES)}")
        if self.disturbance_term not in DISTURBANCE_TERMS:
            raise ValueError(f"disturbance_term = {self.disturbance_term!r}: expected one of {', '.join(DISTURBANCE_TERMS)}")

    def is_sample(self, t: float) -> bool:
        if self.sample_period_s == 0.0:
            return True
        return abs(t - round(t / self.sample_period_s) * self.sample_period_s) <= TIME_TOLERANCE_S

    def may_fire(self, t: float, last_sent: BroadcastReport) -> bool:
        return t - last_sent.stamp_s >= self.min_inter_event_s - TIME_TOLERANCE_S

    def value(self, t, position_m, velocity_mps, last_sent, correction, disturbance_mps2) -> float:
        e_p, e_v = measurement_errors(self.estimator, t, position_m, velocity_mps, last_sent, correction, self.watch)
        return self.trigger_function(e_p, e_v, self.disturbance_vector(disturbance_mps2))

    def disturbance_vector(self, disturbance_mps2):
        """ŵ or ŵ − ŵ(t_k) as `disturbance_term` asks; None when there is no term (or no ŵ)."""
        if self.disturbance_term == "none" or disturbance_mps2 is None:
            return None
        w = np.asarray(disturbance_mps2, float)
        if self.disturbance_term == "literal" or self.disturbance_at_event is None:
            return w
        return w - self.disturbance_at_event

    def on_event(self, disturbance_mps2) -> float:
        """Note ŵ(t_k) and return T right after the event (E = 0): 0, or ½‖ŵ‖² for `literal`."""
        self.disturbance_at_event = None if disturbance_mps2 is None else np.array(disturbance_mps2, float)
        w = self.disturbance_vector(disturbance_mps2)
        return self.trigger_function(np.zeros(3), np.zeros(3), w)


@dataclass
class StaticTrigger:
    """Static event trigger: fire when T_i > `threshold` (a fixed threshold, the paper's SETM)."""

    condition: EventCondition
    threshold: float
    last_value: float = 0.0

    def __post_init__(self):
        if not self.threshold > 0:
            raise ValueError(f"threshold = {self.threshold}: expected a number > 0")

    def should_send(self, t, position_m, velocity_mps, last_sent, correction=NO_CORRECTION, disturbance_mps2=None):
        c = self.condition
        if last_sent is None:
            c.on_event(disturbance_mps2)
            return True
        if not c.is_sample(t):
            return False
        self.last_value = c.value(t, position_m, velocity_mps, last_sent, correction, disturbance_mps2)
        fire = c.may_fire(t, last_sent) and self.last_value > self.threshold
        if fire:
            c.on_event(disturbance_mps2)
        return fire

    def state(self) -> dict[str, float]:
        return {"trigger_value": self.last_value, "threshold": self.threshold}


@dataclass
class DynamicTrigger:
    """Dynamic event trigger of eq. (25)-(27): fire when T_i − u_adp > 0, with

        u̇_adp = −ν u_adp − T_i + J_i                                    (eq. 27)

    The OCR lost the signs of eq. (27); these are the ones Remark 2 asks for: at a steady T the
    variable settles at u* = (J − T)/ν, so a larger ν lowers the threshold (more triggers) and a
    larger J raises it (fewer). Between events T ≤ u, hence u̇ ≥ J − (1 + ν)u and u stays above
    min(u(t_k), J/(1 + ν)) > 0; it is propagated exactly from sample to sample with T held at its
    value after the last sample: after an event, the value T takes once E is reset (0, or ½‖ŵ‖²
    for the literal ŵ term), not the value that fired it. It is kept ≥ 0, so that a long-held
    large T cannot drive the threshold negative (which would fire at every sample). `initial` is
    u_adp(0).
    """

    condition: EventCondition
    nu_per_s: float
    j_gain: float
    initial: float = 0.0
    u_adp: float = field(init=False)
    last_t: Optional[float] = field(init=False, default=None)
    last_value: float = field(init=False, default=0.0)
    held_value: float = field(init=False, default=0.0)

    def __post_init__(self):
        if not self.nu_per_s > 0:
            raise ValueError(f"nu_per_s = {self.nu_per_s}: expected a number > 0 (ν of eq. 27)")
        if not self.j_gain > 0:
            raise ValueError(f"j_gain = {self.j_gain}: expected a number > 0 (J_i of eq. 27)")
        if not self.initial >= 0:
            raise ValueError(f"initial = {self.initial}: expected u_adp(0) ≥ 0")
        self.u_adp = self.initial

    def advance(self, t: float, value: float) -> None:
        """u_adp from the previous sample to t, with T held at `value`: the exact solution of (27)."""
        if self.last_t is not None and t > self.last_t:
            decay = math.exp(-self.nu_per_s * (t - self.last_t))
            steady = (self.j_gain - value) / self.nu_per_s
            self.u_adp = max(0.0, steady + (self.u_adp - steady) * decay)
        self.last_t = t

    def should_send(self, t, position_m, velocity_mps, last_sent, correction=NO_CORRECTION, disturbance_mps2=None):
        c = self.condition
        if last_sent is None:
            self.advance(t, 0.0)
            self.held_value = c.on_event(disturbance_mps2)
            return True
        if not c.is_sample(t):
            return False
        self.advance(t, self.held_value)
        self.last_value = self.held_value = c.value(t, position_m, velocity_mps, last_sent, correction, disturbance_mps2)
        fire = c.may_fire(t, last_sent) and self.last_value - self.u_adp > 0
        if fire:
            self.held_value = c.on_event(disturbance_mps2)
        return fire

    def state(self) -> dict[str, float]:
        return {"trigger_value": self.last_value, "u_adp": self.u_adp}
