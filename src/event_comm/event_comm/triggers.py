"""Broadcast trigger policies: each decides, from the aircraft's own state and what it last sent,
whether to broadcast now. The static and dynamic event triggers of paper 001 (eq. 25-27) join
these behind the same `should_send` call."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Protocol

from .reports import BroadcastReport


class TriggerPolicy(Protocol):
    def should_send(self, t: float, position_m, velocity_mps, last_sent: Optional[BroadcastReport]) -> bool: ...


@dataclass
class PeriodicTrigger:
    """Time-triggered broadcast every `period_s` (the paper's "without ETM" case at one step).

    Fires at the first call and then whenever at least `period_s` has passed since the last
    broadcast; the `tolerance_s` absorbs floating-point drift of t = k·dt.
    """

    period_s: float
    tolerance_s: float = 1e-9

    def __post_init__(self):
        if not self.period_s > 0:
            raise ValueError(f"period_s = {self.period_s}: expected a positive number of seconds")

    def should_send(self, t, position_m, velocity_mps, last_sent):
        return last_sent is None or t - last_sent.stamp_s >= self.period_s - self.tolerance_s
