"""The plant side of a scenario: `models:`, `aircraft:`, `generate:` and `disturbance:`, and the
plants built from them. Angles in files are degrees (`_deg`, `_degps`); the resolved values and
the plants use radians.

    models:   {<name>: {kind: point_mass, ...} | {kind: kinematic, ...}}
    aircraft: [{id: uav1, model: <name>, mass_kg: 200.0, initial: {...}}, ...]
    generate: {model, mass_kg, phase_lag_deg, radial_offset_m, altitude_offset_m}
    disturbance: {type: none} | {type: sinusoidal, amplitude_mps2, frequency_radps, axis_phase_deg, phase_per_index_deg}
"""
from __future__ import annotations

import math
from typing import Annotated, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, Strict, model_validator

from .plants import (Disturbance, KinematicPlant, KinematicPlantLimits, PointMassLimits, PointMassPlant, no_disturbance)


class Config(BaseModel):
    """A scenario-file section: numbers are numbers (no strings, no booleans), finite, and no key
    is unknown."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


Vector3 = Annotated[tuple[float, float, float], Strict(False)]
AIRCRAFT_ID_PATTERN = r"^uav[1-9][0-9]*$"


class PointMassModel(Config):
    """Paper 001 eq. 1-3 (`plants.PointMassPlant`)."""

    kind: Literal["point_mass"]
    mass_kg: float = Field(gt=0.0, description="mass of an aircraft of this model unless the aircraft gives its own (kg)")
    drag_area_m2: float = Field(gt=0.0, description="S·C_D: D = ½ ρ V² S C_D (m²)")
    max_thrust_n: float = Field(gt=0.0, description="thrust limit (N)")
    max_load_factor: float = Field(gt=0.0, description="largest lift over weight (g)")
    min_load_factor: float = Field(0.0, le=0.0, description="most negative lift over weight (g; 0: lift never pulls down)")
    max_bank_deg: float = Field(gt=0.0, le=90.0, description="bank limit (deg)")
    min_airspeed_mps: float = Field(gt=0.0, description="below it the command is full thrust (m/s)")
    drag_model_error: float = Field(0.0, gt=-1.0, description="the real drag is (1 + this) times the modelled one: an "
                                                              "unmodelled, state-dependent (∝ V²) deceleration")

    def plant(self, mass_kg: float, disturbance: Disturbance) -> PointMassPlant:
        limits = PointMassLimits(self.max_thrust_n, self.max_load_factor, math.radians(self.max_bank_deg), self.min_airspeed_mps,
                                 self.min_load_factor)
        return PointMassPlant(mass_kg, limits, self.drag_area_m2, disturbance=disturbance, drag_error_fraction=self.drag_model_error)


class KinematicModel(Config):
    """Paper 000 eq. 1 under an autopilot (`plants.KinematicPlant`)."""

    kind: Literal["kinematic"]
    tau_course_s: float = Field(gt=0.0, description="course-hold time constant (s)")
    tau_airspeed_s: float = Field(gt=0.0, description="airspeed-hold time constant (s)")
    tau_altitude_s: float = Field(gt=0.0, description="altitude-hold time constant (s)")
    tau_climb_s: float = Field(gt=0.0, description="climb-rate lag (s)")
    min_airspeed_mps: float = Field(gt=0.0, description="v_min (m/s)")
    max_airspeed_mps: float = Field(gt=0.0, description="v_max > v_min (m/s)")
    max_turn_rate_degps: float = Field(gt=0.0, description="course-rate limit (deg/s)")
    max_climb_rate_mps: float = Field(gt=0.0, description="climb-rate limit (m/s)")

    @model_validator(mode="after")
    def _speeds_ordered(self):
        if not self.max_airspeed_mps > self.min_airspeed_mps:
            raise ValueError(f"max_airspeed_mps = {self.max_airspeed_mps}: expected a number > min_airspeed_mps = {self.min_airspeed_mps}")
        return self

    def plant(self, _mass_kg: float, disturbance: Disturbance) -> KinematicPlant:
        """The scenario's disturbance acts as a wind (m/s) on this model, see `KinematicPlant`."""
        limits = KinematicPlantLimits(self.min_airspeed_mps, self.max_airspeed_mps, math.radians(self.max_turn_rate_degps),
                                      self.max_climb_rate_mps)
        return KinematicPlant(self.tau_course_s, self.tau_airspeed_s, self.tau_altitude_s, self.tau_climb_s, limits, wind=disturbance)


Model = Annotated[Union[PointMassModel, KinematicModel], Field(discriminator="kind")]


class InitialStateConfig(Config):
    position_m: Vector3 = Field(description="ENU position at t = 0 (m)")
    airspeed_mps: float = Field(gt=0.0, description="airspeed at t = 0 (m/s)")
    course_deg: float = Field(description="course from north, clockwise (deg)")
    flight_path_deg: float = Field(0.0, description="flight-path angle, positive climbing (deg)")


class AircraftConfig(Config):
    id: str = Field(pattern=AIRCRAFT_ID_PATTERN, description="uavK, K = 1, 2, ...: namespace, frame prefix and roster key")
    model: str = Field(description="a name under models:")
    mass_kg: Optional[float] = Field(None, gt=0.0, description="this aircraft's mass (kg; default: its model's)")
    initial: Optional[InitialStateConfig] = Field(None, description="the start (default: the roster rule's, see generate:)")


class GenerateConfig(Config):
    """The roster rule for aircraft beyond the list (`--aircraft N`) and listed ones without
    `initial`: on an orbit, behind the slot, outside and above it, flying tangentially."""

    model: Optional[str] = Field(None, description="model of generated aircraft (default: the first under models:)")
    mass_kg: Optional[float] = Field(None, gt=0.0, description="their mass (kg; default: the model's, else 1 kg)")
    phase_lag_deg: float = Field(0.0, description="start this far behind the slot along the orbit (deg)")
    radial_offset_m: float = Field(0.0, description="start this far outside the orbit (m)")
    altitude_offset_m: float = Field(0.0, description="start this far above the orbit (m)")


class NoDisturbanceConfig(Config):
    type: Literal["none"]

    def at(self, _index: int) -> Disturbance:
        return no_disturbance


class SinusoidalDisturbanceConfig(Config):
    """d_a(t) = A_a sin(ω_a t + i φ_i + φ_a) per ENU axis a, for aircraft i (paper 001 §4: A = (3, 4, 5)
    m/s², ω = (0.3, 0.4, 0.5) rad/s, φ_i = 30°, φ_y = 90°: its d_y is a cosine). An acceleration
    on the point mass, a wind (m/s) on the kinematic model."""

    type: Literal["sinusoidal"]
    amplitude_mps2: Vector3 = Field(description="A per axis (m/s²)")
    frequency_radps: Vector3 = Field(description="ω per axis (rad/s)")
    axis_phase_deg: Vector3 = Field((0.0, 0.0, 0.0), description="φ_a per axis (deg)")
    phase_per_index_deg: float = Field(0.0, description="φ_i: the phase added per aircraft number i (deg)")

    def at(self, index: int) -> Disturbance:
        amplitude, frequency = np.asarray(self.amplitude_mps2, float), np.asarray(self.frequency_radps, float)
        axis_phase = np.radians(np.asarray(self.axis_phase_deg, float))
        index_phase = index * math.radians(self.phase_per_index_deg)

        def disturbance(t: float) -> np.ndarray:
            return amplitude * np.sin(frequency * t + index_phase + axis_phase)

        return disturbance


DisturbanceConfig = Annotated[Union[NoDisturbanceConfig, SinusoidalDisturbanceConfig], Field(discriminator="type")]
