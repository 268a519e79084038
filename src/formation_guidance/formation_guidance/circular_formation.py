"""Paper 000's onboard guidance of one aircraft of a circular formation, behind the project's
guidance call `command(t, state, neighbours, broadcast)`:

    position → orbit vector field (B&M ch. 10)                       → χ_c^VF, φ_ff
    own and neighbours' phases → phase spacing (`phase_spacing`)    → v_VF
    (χ_c^VF, v_VF), neighbours → avoidance (none | APFfCM | standard APF, `collision_avoidance.apffcm`)
                                                                    → (χ_c, v_c)
    (χ_c, v_c, h_orbit) → `plant.command_for` leads                 → plant command triple

While no pair avoids, the orbit's roll feed-forward reaches the plant as its course rate
(`path_following.plant_command`); while a pair avoids, the course comes from the avoidance
field, which is no orbit, and the feed-forward is dropped.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Optional, Sequence

import numpy as np

from collision_avoidance.apffcm import AvoidanceCommand, Intruder, RotationalAvoidance
from collision_avoidance.safety_qp import positive_finite
from event_comm import NO_CORRECTION

from .path_following import FieldCommand, VectorFieldGains, orbit_command, plant_command
from .phase_spacing import PhaseSpacing, phase_angle_rad, required_ahead


@dataclass(frozen=True)
class Orbit:
    """The formation's circle: centre (ENU, m; its z is the altitude flown), radius (m), direction
    +1 counter-clockwise or −1 clockwise seen from above."""

    centre_m: tuple[float, float, float]
    radius_m: float
    direction: int

    def __post_init__(self):
        if len(self.centre_m) != 3 or not all(math.isfinite(c) for c in self.centre_m):
            raise ValueError(f"centre_m = {self.centre_m}: expected 3 finite numbers (ENU, m)")
        positive_finite(self.radius_m, "radius_m", "a positive orbit radius (m)")
        if self.direction not in (1, -1):
            raise ValueError(f"direction = {self.direction}: expected +1 (counter-clockwise) or −1 (clockwise)")

    @property
    def altitude_m(self) -> float:
        return self.centre_m[2]


@dataclass(frozen=True)
class CircularStep:
    """What the guidance decided at one step, for diagnostics and metrics: the orbit field's course
    and the phase-spacing speed, the course and speed asked of the plant (before the plant's own
    leads) and the phase error; the avoidance's answer when there is an avoidance."""

    path_course_rad: float
    path_airspeed_mps: float
    course_cmd_rad: float
    airspeed_cmd_mps: float
    phase_error_rad: float
    avoidance: Optional[AvoidanceCommand]


class CircularFormationGuidance:
    """Orbit following, phase spacing and the chosen avoidance for aircraft `aircraft_id`.

    target_phases_rad: θ*_k of every aircraft of the formation (phase convention of
    `phase_spacing`); the neighbours' ids must be among them. avoidance: an `Apffcm`, a
    `StandardApf` or None. `plant` offers `kinematics(state)` and `command_for`."""

    def __init__(self, plant, aircraft_id: str, orbit: Orbit, target_phases_rad: Mapping[str, float], spacing: PhaseSpacing,
                 gains: VectorFieldGains = VectorFieldGains(), avoidance: Optional[RotationalAvoidance] = None):
        if aircraft_id not in target_phases_rad:
            raise ValueError(f"aircraft_id = {aircraft_id!r}: expected one of the target phases' ids {sorted(target_phases_rad)}")
        if not math.isclose(spacing.radius_m, orbit.radius_m):
            raise ValueError(f"spacing.radius_m = {spacing.radius_m}: expected the orbit's radius {orbit.radius_m} m")
        self.plant = plant
        self.aircraft_id = aircraft_id
        self.orbit = orbit
        self.target_phases_rad = dict(target_phases_rad)
        self.spacing = spacing
        self.gains = gains
        self.avoidance = avoidance
        self.last_step: Optional[CircularStep] = None

    def command(self, t: float, state: np.ndarray, neighbours: Sequence, broadcast) -> np.ndarray:
        """`neighbours`: estimates with `.sender`, `.position_m`; `broadcast` is called once (this
        law corrects no reference and estimates no disturbance)."""
        own = self.plant.kinematics(state)
        orbit = self.orbit
        speed = math.hypot(own.velocity_mps[0], own.velocity_mps[1])
        path = orbit_command(own.position_m, orbit.centre_m, orbit.radius_m, orbit.direction, orbit.altitude_m, speed,
                             self.gains)
        phase_error = self.spacing.phase_error_rad(self._phase(own.position_m), self._neighbour_phases(neighbours))
        path_airspeed = self.spacing.airspeed_mps(phase_error)
        flown, airspeed, avoidance = path, path_airspeed, None
        if self.avoidance is not None:
            avoidance = self.avoidance.adjust(own.position_m, orbit.centre_m, orbit.direction, path.course_rad, path_airspeed,
                                              self._intruders(neighbours))
            if avoidance.active:
                flown = FieldCommand(avoidance.course_rad, path.altitude_m, 0.0, 0.0, path.cross_track_m)
                airspeed = avoidance.airspeed_mps
        self.last_step = CircularStep(path.course_rad, path_airspeed, flown.course_rad, airspeed, phase_error, avoidance)
        broadcast(NO_CORRECTION, None)
        return plant_command(self.plant, state, own.position_m, flown, flown.course_rad, airspeed)

    def _phase(self, position_m) -> float:
        return phase_angle_rad(position_m, self.orbit.centre_m, self.orbit.direction)

    def _target(self, aircraft_id: str) -> float:
        if aircraft_id not in self.target_phases_rad:
            raise ValueError(f"neighbour {aircraft_id!r}: expected one of the formation's aircraft {sorted(self.target_phases_rad)}")
        return self.target_phases_rad[aircraft_id]

    def _neighbour_phases(self, neighbours: Sequence) -> list[tuple[float, float]]:
        own_target = self._target(self.aircraft_id)
        return [(self._phase(n.position_m), self._target(n.sender) - own_target) for n in neighbours]

    def _intruders(self, neighbours: Sequence) -> list[Intruder]:
        own_target = self._target(self.aircraft_id)
        return [Intruder(n.sender, n.position_m, required_ahead(own_target, self._target(n.sender))) for n in neighbours]

    def diagnostics(self) -> dict[str, object]:
        """Commands, phase error and the avoidance's pairs for /uavK/diagnostics."""
        step = self.last_step
        if step is None:
            return {}
        out: dict[str, object] = {"course_cmd_rad": step.course_cmd_rad, "airspeed_cmd_mps": step.airspeed_cmd_mps,
                                  "path_course_rad": step.path_course_rad, "path_airspeed_mps": step.path_airspeed_mps,
                                  "phase_error_rad": step.phase_error_rad}
        if step.avoidance is not None:
            out["avoiding"] = step.avoidance.active
            for pair in step.avoidance.pairs:
                out[f"ordering_product_{pair.sender}_m2"] = pair.ordering_product_m2
                out[f"avoiding_{pair.sender}"] = pair.active
        return out
