"""Reference tracking with formation coupling: the skeleton's guidance law.

Velocity demand (all ENU, SI):

    δ_i   = p_i − p_ref,i                                   own tracking deviation
    c_i   = −k_p δ_i − k_c Σ_j w_ij (δ_i − δ̂_j)             correction, saturated to |c_i| ≤ c_max
    v_des = v_ref,i + c_i
    a_des = a_ref,i + k_v (v_des − v_i)

δ̂_j is the neighbour's deviation from its own reference, computed from the position it last
broadcast (event_comm's estimate) and its reference, which every aircraft knows from the
scenario. The consensus term is what makes the formation a formation: an aircraft that falls
behind its slot pulls its neighbours towards it instead of every aircraft tracking alone.
The plant maps (v_des, a_des) to its own inputs (`Plant.command_for`). The paper-001 sliding-mode
law replaces this object behind the same `command(t, state, neighbours)` call.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from event_comm import NO_CORRECTION

from .references import Reference


@dataclass(frozen=True)
class TrackingGains:
    position_gain_per_s: float
    velocity_gain_per_s: float
    consensus_gain_per_s: float
    max_correction_mps: float


def saturate_norm(vector: np.ndarray, limit: float) -> np.ndarray:
    norm = float(np.linalg.norm(vector))
    return vector if norm <= limit else vector * (limit / norm)


class ReferenceTracker:
    """Guidance of one aircraft. `neighbour_weights` are the in-edges w_ij of the directed graph."""

    def __init__(self, plant, reference: Reference, neighbour_references: Mapping[str, Reference],
                 neighbour_weights: Mapping[str, float], gains: TrackingGains):
        self.plant = plant
        self.reference = reference
        self.neighbour_references = dict(neighbour_references)
        self.neighbour_weights = dict(neighbour_weights)
        self.gains = gains

    def command(self, t: float, state: np.ndarray, neighbours: Sequence, broadcast) -> np.ndarray:
        """`neighbours`: estimates with `.sender`, `.position_m`, in roster order. `broadcast`: the
        gate's decision (called once; this law corrects no reference and estimates no disturbance)."""
        g = self.gains
        own = self.plant.kinematics(state)
        ref = self.reference.sample(t)
        deviation = own.position_m - ref.position_m
        coupling = np.zeros(3)
        for estimate in neighbours:
            neighbour_deviation = estimate.position_m - self.neighbour_references[estimate.sender].sample(t).position_m
            coupling += self.neighbour_weights[estimate.sender] * (deviation - neighbour_deviation)
        correction = saturate_norm(-g.position_gain_per_s * deviation - g.consensus_gain_per_s * coupling, g.max_correction_mps)
        velocity_des = ref.velocity_mps + correction
        accel_des = ref.acceleration_mps2 + g.velocity_gain_per_s * (velocity_des - own.velocity_mps)
        broadcast(NO_CORRECTION, None)
        return self.plant.command_for(state, velocity_des, accel_des)

    def diagnostics(self) -> dict[str, object]:
        """Nothing beyond the command: this law has no internal state worth reporting."""
        return {}
