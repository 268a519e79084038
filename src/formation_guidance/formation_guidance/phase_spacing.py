"""Phase spacing on a circular orbit and the formation's ordering rule (paper 000 §2: the
circular formation control its APFfCM runs on).

Phase θ_k: the polar angle of aircraft k about the orbit's centre, counted in the direction of
motion (θ = s·atan2(y − c_y, x − c_x), s = +1 counter-clockwise), so that "ahead" is "larger θ".

Ordering rule (paper 000 §2): the central angle between two aircraft is taken ≤ π, so aircraft j
is ahead of aircraft i by the central angle α_ij = wrap(θ_j − θ_i) ∈ [−π, π) when α_ij > 0;
equivalently the oriented triple product −s·n·(d_i × d_j) = −|d_i||d_j| sin α_ij of
`collision_avoidance.apffcm.ordering_product` is negative (i behind j). In the target
formation aircraft k sits at the target phase θ*_k; i is required ahead of j when
wrap(θ*_i − θ*_j) > 0.

Speed from the phase error. Paper 000 only cites its circular-formation control (refs [25, 26],
not among the seeds) and uses of it a speed command within [v_min, v_max] that changes the
aircraft's central angles (§2-3, the "k^vf" of its proof). The law here is our construction of
that, a consensus on the phase errors, saturated:

    e_i = (1/|N_i|) Σ_{j∈N_i} wrap(θ_j − θ_i − (θ*_j − θ*_i))       mean phase error to the neighbours
    v_i = sat(v_0 + k_θ ρ e_i, v_min, v_max)

An aircraft whose neighbours are further ahead than their target central angles speeds up.
On the orbit θ̇_i = v_i/ρ, so for two aircraft (unsaturated) the relative error e = θ_2 − θ_1 − Δ*
obeys ė = (v_2 − v_1)/ρ = −2 k_θ e: it decays as e^{−2 k_θ t}. Wrapping each error into [−π, π)
applies the ordering rule: an aircraft closes a gap the short way round.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

from collision_avoidance.safety_qp import positive_finite

from .path_following import wrap_angle


def phase_angle_rad(position_m, centre_m, direction: int) -> float:
    """θ = s·atan2(y − c_y, x − c_x): the polar angle about the centre in the direction of motion."""
    return direction * math.atan2(position_m[1] - centre_m[1], position_m[0] - centre_m[0])


def central_angle_rad(phase_from_rad: float, phase_to_rad: float) -> float:
    """α = wrap(θ_to − θ_from) ∈ [−π, π): how far `to` is ahead of `from` (the ≤ π rule)."""
    return wrap_angle(phase_to_rad - phase_from_rad)


def required_ahead(target_phase_rad: float, other_target_phase_rad: float) -> bool:
    """True when the target formation puts this aircraft ahead of the other (central angle ≤ π)."""
    return central_angle_rad(other_target_phase_rad, target_phase_rad) > 0.0


@dataclass(frozen=True)
class PhaseSpacing:
    """v_0 (m/s), k_θ (1/s), ρ (m) and [v_min, v_max] (m/s) of the speed law (module docstring)."""

    nominal_airspeed_mps: float
    phase_gain_per_s: float
    radius_m: float
    min_airspeed_mps: float
    max_airspeed_mps: float

    def __post_init__(self):
        positive_finite(self.phase_gain_per_s, "phase_gain_per_s", "a positive phase gain k_θ (1/s)")
        positive_finite(self.radius_m, "radius_m", "a positive orbit radius ρ (m)")
        positive_finite(self.min_airspeed_mps, "min_airspeed_mps", "a positive v_min (m/s)")
        if not self.min_airspeed_mps <= self.nominal_airspeed_mps <= self.max_airspeed_mps < math.inf:
            raise ValueError(f"nominal_airspeed_mps = {self.nominal_airspeed_mps}: expected v_min = {self.min_airspeed_mps} "
                             f"≤ v_0 ≤ v_max = {self.max_airspeed_mps} (finite)")

    @staticmethod
    def phase_error_rad(own_phase_rad: float, neighbours: Iterable[tuple[float, float]]) -> float:
        """e_i from (θ_j, θ*_j − θ*_i) of each neighbour; 0 with no neighbour."""
        errors = [central_angle_rad(own_phase_rad + target_offset, phase) for phase, target_offset in neighbours]
        return sum(errors) / len(errors) if errors else 0.0

    def airspeed_mps(self, phase_error_rad: float) -> float:
        """v_i = sat(v_0 + k_θ ρ e_i, v_min, v_max)."""
        speed = self.nominal_airspeed_mps + self.phase_gain_per_s * self.radius_m * phase_error_rad
        return min(max(speed, self.min_airspeed_mps), self.max_airspeed_mps)
