"""Formation tracking by a sliding surface over the directed graph with pinning (paper 001 §3.3,
eq. 30-41). One aircraft i, ENU world frame, SI units.

    e_p,i = p_i − p_ref,i,   e_v,i = v_i − v_ref,i                               (30)
    ē_p,i = Σ_j w_ij (e_p,i − ê_p,j) + b_i e_p,i,   ē_v,i likewise               (32-34)
    S̃_i   = ē_v,i + Λ ē_p,i                                                     (35-39)
    a_i   = a_ref,i − ŵ_i − Λ e_v,i − H e_p,i − Q S̃_i                           (40)

and the plant turns the demanded acceleration into its input, u_i = B_i⁻¹(a_i + E_i) (eq. 3,
`Plant.command_for`). With ė_v = a_i + w_i − a_ref,i and ŵ = w, an aircraft that only tracks
(b_i = 1, no neighbours) obeys ë + (Λ + Q)ė + (H + QΛ)e = 0, stable for positive diagonal gains.

Interpretations (the OCR lost the operators):
- ê_p,j, ê_v,j are the neighbour's errors as this aircraft knows them: from the estimate of its
  last broadcast (event_comm) against the neighbour's *desired* trajectory p_d,j, which the
  scenario gives every aircraft. Its corrected reference p_ref,j is private to it. With the
  `reference_offset` estimator these are exactly the paper's event-sampled e_p,j(t_k), e_v,j(t_k).
- The aircraft's own errors are measured onboard at every step, so eq. 40 uses them as they are
  now; the paper writes e(t_k) for them too, and its trigger errors E = e − e(t_k) bound the
  difference. Own errors are taken against the corrected reference (Algorithm 1), so the
  reference correction is what the aircraft flies.
- Λ, H, Q are diagonal (per ENU axis); the paper's Table 2 gives Λ = diag(0.5, 0.5, 0.5).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class SlidingModeGains:
    """Diagonals of Λ (1/s), H (1/s²) and Q (1/s) of eq. 35-40, per ENU axis."""

    surface_per_s: tuple[float, float, float]
    position_per_s2: tuple[float, float, float]
    reaching_per_s: tuple[float, float, float]

    def __post_init__(self):
        for name in ("surface_per_s", "position_per_s2", "reaching_per_s"):
            value = np.asarray(getattr(self, name), float)
            if value.shape != (3,) or not (np.isfinite(value).all() and (value > 0.0).all()):
                raise ValueError(f"{name} = {getattr(self, name)!r}: expected 3 positive numbers (a positive diagonal)")


@dataclass(frozen=True)
class NeighbourError:
    """A neighbour's tracking errors as received (m, m/s) and the in-edge weight w_ij."""

    weight: float
    position_m: np.ndarray
    velocity_mps: np.ndarray


def consensus_errors(own_position_m: np.ndarray, own_velocity_mps: np.ndarray, pinning: float,
                     neighbours: Sequence[NeighbourError]) -> tuple[np.ndarray, np.ndarray]:
    """(ē_p, ē_v) of eq. 32-34 for one aircraft."""
    e_p, e_v = pinning * own_position_m, pinning * own_velocity_mps
    for n in neighbours:
        e_p = e_p + n.weight * (own_position_m - n.position_m)
        e_v = e_v + n.weight * (own_velocity_mps - n.velocity_mps)
    return e_p, e_v


class SlidingModeTracker:
    """Eq. 40 for one aircraft: the acceleration that tracks the corrected reference."""

    def __init__(self, gains: SlidingModeGains, pinning: float):
        if not pinning >= 0.0:
            raise ValueError(f"pinning = {pinning}: expected b_i ≥ 0")
        self.surface = np.asarray(gains.surface_per_s, float)
        self.position_gain = np.asarray(gains.position_per_s2, float)
        self.reaching = np.asarray(gains.reaching_per_s, float)
        self.pinning = pinning
        self.surface_value = np.zeros(3)

    def acceleration(self, position_error_m, velocity_error_mps, reference_accel_mps2, disturbance_mps2,
                     neighbours: Sequence[NeighbourError]) -> np.ndarray:
        """a_i (m/s²) from the own errors e_p, e_v, a_ref, the estimate ŵ and the neighbours' errors."""
        e_p, e_v = np.asarray(position_error_m, float), np.asarray(velocity_error_mps, float)
        consensus_p, consensus_v = consensus_errors(e_p, e_v, self.pinning, neighbours)
        self.surface_value = consensus_v + self.surface * consensus_p
        return (np.asarray(reference_accel_mps2, float) - np.asarray(disturbance_mps2, float)
                - self.surface * e_v - self.position_gain * e_p - self.reaching * self.surface_value)
