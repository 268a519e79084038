"""The broadcast gate: asks the trigger and, when it fires, produces the numbered report to send."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .reports import NO_CORRECTION, BroadcastReport, Correction
from .triggers import TriggerPolicy


@dataclass
class GateCounters:
    """events: reports sent, of which `forced` by the sender's guidance (its barrier acting)
    rather than by the trigger; suppressed: steps without a report."""

    events: int = 0
    forced: int = 0
    suppressed: int = 0
    last_inter_event_s: float = float("nan")
    shortest_inter_event_s: float = float("inf")


@dataclass
class BroadcastGate:
    sender: str
    trigger: TriggerPolicy
    last_sent: Optional[BroadcastReport] = None
    counters: GateCounters = field(default_factory=GateCounters)

    def maybe_broadcast(self, t: float, position_m: np.ndarray, velocity_mps: np.ndarray, correction: Correction = NO_CORRECTION,
                        disturbance_mps2=None, must_send: bool = False) -> Optional[BroadcastReport]:
        """The report to send at t, or None: the trigger decides from the state, the sender's
        reference correction and its disturbance estimate ŵ (m/s²; None: no observer), unless the
        guidance says the report must go (must_send: its neighbours could not predict its
        reference, see collision_avoidance's `cone_correction`). The trigger is asked either
        way, so that its own state (the dynamic variable) sees every step."""
        triggered = self.trigger.should_send(t, position_m, velocity_mps, self.last_sent, correction, disturbance_mps2)
        if not (triggered or must_send):
            self.counters.suppressed += 1
            return None
        if self.last_sent is not None:
            self.counters.last_inter_event_s = t - self.last_sent.stamp_s
            self.counters.shortest_inter_event_s = min(self.counters.shortest_inter_event_s, self.counters.last_inter_event_s)
        report = BroadcastReport(self.sender, self.counters.events + 1, t, np.array(position_m, float), np.array(velocity_mps, float),
                                 correction)
        self.counters.events += 1
        self.counters.forced += not triggered
        self.last_sent = report
        return report
