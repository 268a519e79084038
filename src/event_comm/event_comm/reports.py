"""What one aircraft tells the others: a broadcast report, and its validation."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MAX_PLAUSIBLE_SPEED_MPS = 1000.0
"""Above this a reported velocity is physically impossible for the fixed-wing aircraft here."""


@dataclass(frozen=True)
class BroadcastReport:
    """State shared on `/uavK/broadcast`: sender id, its broadcast sequence number (1, 2, ...),
    the time it was sampled (s), ENU position (m) and velocity (m/s)."""

    sender: str
    seq: int
    stamp_s: float
    position_m: np.ndarray
    velocity_mps: np.ndarray


class ReportRejected(ValueError):
    """A received report that must not reach the guidance; the message says why."""


def validate_report(report: BroadcastReport) -> BroadcastReport:
    values = [report.stamp_s, *report.position_m, *report.velocity_mps]
    if not all(math.isfinite(v) for v in values):
        raise ReportRejected(f"report {report.seq} from {report.sender} has a non-finite field")
    speed = float(np.linalg.norm(report.velocity_mps))
    if speed > MAX_PLAUSIBLE_SPEED_MPS:
        raise ReportRejected(f"report {report.seq} from {report.sender}: speed {speed:.1f} m/s exceeds {MAX_PLAUSIBLE_SPEED_MPS} m/s")
    if report.seq < 1:
        raise ReportRejected(f"report from {report.sender} has sequence number {report.seq} < 1")
    return report
