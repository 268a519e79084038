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


class NeighbourTable:
    """Latest report per in-neighbour, and estimates from it (`estimators.py`: one estimator per
    in-neighbour, zero-order hold by default). Estimates come in roster order
    (the order of `in_neighbours`) so that sums over neighbours agree bit for bit in every runner.
    Reports from aircraft outside `in_neighbours`, stale (older sequence number) reports and
    invalid ones are dropped and counted in `rejected` by reason.
    """

    def __init__(self, in_neighbours: Sequence[str], estimators: Mapping[str, Estimator] | None = None):
        self.in_neighbours = tuple(in_neighbours)
        self.estimators = {s: (estimators or {}).get(s, ZeroOrderHold()) for s in self.in_neighbours}
        self.latest: dict[str, BroadcastReport] = {}
        self.rejected: Counter[str] = Counter()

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
        out = []
        for sender in self.in_neighbours:
            report = self.latest.get(sender)
            if report is not None:
                position, velocity = self.estimators[sender].predict(report, t)
                out.append(NeighbourEstimate(sender, position, velocity, t - report.stamp_s, report.correction))
        return out
