"""The receiving side: what an aircraft knows of its in-neighbours between their broadcasts."""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from .estimators import Estimator, ZeroOrderHold
from .reports import BroadcastReport, Correction, ReportRejected, validate_report


@dataclass(frozen=True)
class NeighbourEstimate:
    """A neighbour as this aircraft knows it at time t: its estimated position and velocity, how
    old the report behind them is, and the reference correction the report carried."""

    sender: str
    position_m: np.ndarray
    velocity_mps: np.ndarray
    age_s: float
    correction: Correction
    uncertainty_m: float = 0.0
    """0 while fresh; for a stale neighbour, how far it may be from the estimate (`NeighbourTable`)."""


class NeighbourTable:
    """Latest report per in-neighbour, and estimates from it (`estimators.py`: one estimator per
    in-neighbour, zero-order hold by default). Estimates come in roster order
    (the order of `in_neighbours`) so that sums over neighbours agree bit for bit in every runner.
    Reports from aircraft outside `in_neighbours`, stale (older sequence number) reports and
    invalid ones are dropped and counted in `rejected` by reason.

    Missing neighbours: a neighbour whose latest report is older than `stale_after_s` is stale.
    Its estimate is still the estimator's prediction, but with an uncertainty radius
        u(a) = v_u · (a − a_stale),   a the report's age,
    v_u = `uncertainty_growth_mps`, the fastest the neighbour can move away from the prediction
    (its speed, for the zero-order hold): wherever it went since, it is within u of the estimate.
    The guidance adds u to the neighbour's radius, so the safety distance r̲ = ε_min (r_i + r_j)
    grows by ε_min u ≥ u. Below the timeout u = 0: silence is what event triggering is for, and
    the sender's trigger bounds the gap to its estimate while its messages arrive. A report after
    the timeout makes the neighbour fresh again (`recoveries`). None: never stale.
    """

    def __init__(self, in_neighbours: Sequence[str], estimators: Mapping[str, Estimator] | None = None,
                 stale_after_s: float | None = None, uncertainty_growth_mps: float = 0.0):
        self.in_neighbours = tuple(in_neighbours)
        self.estimators = {s: (estimators or {}).get(s, ZeroOrderHold()) for s in self.in_neighbours}
        self.latest: dict[str, BroadcastReport] = {}
        self.rejected: Counter[str] = Counter()
        self.stale_after_s = stale_after_s
        self.uncertainty_growth_mps = uncertainty_growth_mps
        self.stale: set[str] = set()
        self.stale_events = 0
        self.recoveries = 0
        self.oldest_age_s = 0.0

    def receive(self, report: BroadcastReport) -> bool:
        """Take a report; True if it became the neighbour's latest."""
        if report.sender not in self.in_neighbours:
            self.rejected["unknown_sender"] += 1
            return False
        try:
            validate_report(report)
        except ReportRejected:
            self.rejected["invalid"] += 1
            return False
        current = self.latest.get(report.sender)
        if current is not None and report.seq <= current.seq:
            self.rejected["stale"] += 1
            return False
        self.latest[report.sender] = report
        return True

    def estimates(self, t: float) -> list[NeighbourEstimate]:
        """The estimates at t; updates which neighbours are stale (call once per step)."""
        out = []
        for sender in self.in_neighbours:
            report = self.latest.get(sender)
            if report is not None:
                position, velocity = self.estimators[sender].predict(report, t)
                age = t - report.stamp_s
                out.append(NeighbourEstimate(sender, position, velocity, age, report.correction, self._uncertainty(sender, age)))
        self.oldest_age_s = max((e.age_s for e in out), default=0.0)
        return out

    def _uncertainty(self, sender: str, age_s: float) -> float:
        if self.stale_after_s is None or age_s <= self.stale_after_s:
            if sender in self.stale:
                self.stale.discard(sender)
                self.recoveries += 1
            return 0.0
        if sender not in self.stale:
            self.stale.add(sender)
            self.stale_events += 1
        return self.uncertainty_growth_mps * (age_s - self.stale_after_s)

    def status(self) -> dict[str, object]:
        """For /uavK/diagnostics: the stale neighbours (roster order), how often one went stale and
        came back, the oldest report's age at the last estimate (s)."""
        return {"stale_neighbours": ",".join(s for s in self.in_neighbours if s in self.stale), "stale_events": self.stale_events,
                "stale_recoveries": self.recoveries, "oldest_neighbour_age_s": float(self.oldest_age_s)}
