"""The broadcast gate: asks the trigger and, when it fires, produces the numbered report to send."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .reports import NO_CORRECTION, BroadcastReport, Correction
from .triggers import TriggerPolicy


@dataclass
class GateCounters:
    events: int = 0
    suppressed: int = 0
    last_inter_event_s: float = float("nan")
    shortest_inter_event_s: float = float("inf")


@dataclass
class BroadcastGate:
    """send_while_corrected: every step on which the sender's reference is corrected is an event,
    whatever the trigger says, so that its neighbours know its corrected reference exactly (an
    acceleration-level safety filter protects the neighbours' references, see collision_avoidance's
    `cone_correction`); the events count as any other."""

    sender: str
    trigger: TriggerPolicy
    last_sent: Optional[BroadcastReport] = None
    counters: GateCounters = field(default_factory=GateCounters)
    send_while_corrected: bool = False

    def maybe_broadcast(self, t: float, position_m: np.ndarray, velocity_mps: np.ndarray, correction: Correction = NO_CORRECTION,
                        disturbance_mps2=None) -> Optional[BroadcastReport]:
        """The report to send at t, or None: the trigger decides from the state, the sender's
        reference correction and its disturbance estimate ŵ (m/s²; None: no observer)."""
        triggered = self.trigger.should_send(t, position_m, velocity_mps, self.last_sent, correction, disturbance_mps2)
        if not (triggered or (self.send_while_corrected and (correction.active or self._last_was_corrected))):
            self.counters.suppressed += 1
            return None
        if self.last_sent is not None:
            self.counters.last_inter_event_s = t - self.last_sent.stamp_s
            self.counters.shortest_inter_event_s = min(self.counters.shortest_inter_event_s, self.counters.last_inter_event_s)
        report = BroadcastReport(self.sender, self.counters.events + 1, t, np.array(position_m, float), np.array(velocity_mps, float),
                                 correction)
        self.counters.events += 1
        self.last_sent = report
        return report

    @property
    def _last_was_corrected(self) -> bool:
        """The step after the reference rejoined p_d is sent too: it tells the neighbours so."""
        return self.last_sent is not None and self.last_sent.correction.active
