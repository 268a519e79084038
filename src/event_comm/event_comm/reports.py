"""What one aircraft tells the others: a broadcast report, and its validation."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

MAX_PLAUSIBLE_SPEED_MPS = 1000.0
"""Above this a reported velocity is physically impossible for the fixed-wing aircraft here."""


@dataclass(frozen=True)
class Correction:
    """How far the sender's corrected reference (Algorithm 1) is from its desired trajectory:
    p_ref − p_d (m), v_ref − v_d (m/s) and a_ref − a_d (m/s²), ENU. Zero while it avoids nothing."""

    position_m: np.ndarray
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @classmethod
    def none(cls) -> Correction:
        return cls(np.zeros(3), np.zeros(3), np.zeros(3))

    @property
    def active(self) -> bool:
        return bool(np.any(self.position_m) or np.any(self.velocity_mps) or np.any(self.acceleration_mps2))


NO_CORRECTION = Correction.none()


@dataclass(frozen=True)
class BroadcastReport:
    """State shared on `/uavK/broadcast`: sender id, its broadcast sequence number (1, 2, ...),
    the time it was sampled (s), ENU position (m) and velocity (m/s), and its reference
    correction then, from which a receiver knows the sender's tracking error against its corrected
    reference, e(t_k) = p(t_k) − p_d(t_k) − (p_ref − p_d)(t_k): paper 001 eq. 32's e_j(t_k)."""

    sender: str
    seq: int
    stamp_s: float
    position_m: np.ndarray
    velocity_mps: np.ndarray
    correction: Correction = NO_CORRECTION


class ReportRejected(ValueError):
    """A received report that must not reach the guidance; the message says why."""


def validate_report(report: BroadcastReport) -> BroadcastReport:
    vectors = (report.position_m, report.velocity_mps, report.correction.position_m, report.correction.velocity_mps,
               report.correction.acceleration_mps2)
    if not (math.isfinite(report.stamp_s) and all(map(math.isfinite, np.concatenate(vectors, axis=None).tolist()))):
        raise ReportRejected(f"report {report.seq} from {report.sender} has a non-finite field")
    speed = float(np.linalg.norm(report.velocity_mps))
    if speed > MAX_PLAUSIBLE_SPEED_MPS:
        raise ReportRejected(f"report {report.seq} from {report.sender}: speed {speed:.1f} m/s exceeds {MAX_PLAUSIBLE_SPEED_MPS} m/s")
    if report.seq < 1:
        raise ReportRejected(f"report from {report.sender} has sequence number {report.seq} < 1")
    return report
