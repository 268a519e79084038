"""The plant side of a scenario: `models:`, `aircraft:`, `generate:` and `disturbance:`, and the
plants built from them. Angles in files are degrees (`_deg`, `_degps`); the resolved values and
the plants use radians.

    models:   {<name>: {kind: point_mass, ...} | {kind: kinematic, ...} | {kind: six_dof, airframe, autopilot, ...}}
    aircraft: [{id: uav1, model: <name>, mass_kg: 200.0, initial: {...}}, ...]
    generate: {model, mass_kg, phase_lag_deg, radial_offset_m, altitude_offset_m}
    disturbance: {type: none} | {type: sinusoidal, amplitude_mps2, frequency_radps, axis_phase_deg, phase_per_index_deg}
               | {type: wind, steady_enu_mps, turbulence: {...}, seed}

The wind is the scenario's one air mass: every `six_dof` aircraft flies in the same `WindField`
(steady wind plus frozen, seeded Dryden gusts), in every process of a run; `plant_of` hands each
model what it takes of the scenario's disturbance.
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import Annotated, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, Strict, model_validator

from .autopilot import Autopilot
from .autopilot_design import AutopilotDesign
from .flying_wing import FlyingWing, zagi_parameters
from .plants import (Disturbance, KinematicPlant, KinematicPlantLimits, PointMassLimits, PointMassPlant, no_disturbance)
from .six_dof import FlyingWingPlant
from .trim import TrimError
from .wind import DrydenTurbulence, WindField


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

    @property
    def airspeed_range_mps(self) -> tuple[float, float]:
        """The airspeeds the plant flies a command at: [v_min, v_max]."""
        return self.min_airspeed_mps, self.max_airspeed_mps

    @property
    def course_loop_rate_per_s(self) -> float:
        """α_χ of χ̇ = α_χ (χ_c − χ): 1/τ_χ."""
        return 1.0 / self.tau_course_s


class SixDofAutopilotConfig(Config):
    """The designer's choices of the successive-loop-closure autopilot (`autopilot_design.AutopilotDesign`,
    Beard & McLain ch. 6): every gain is computed from them and the airframe's trims. The defaults
    are AutopilotDesign's."""

    design_airspeed_mps: float = Field(13.0, gt=0.0, description="the wings-level trim the gains are designed at (m/s)")
    min_airspeed_mps: float = Field(10.0, gt=0.0, description="V_min: the airspeed stays above it; commands are clamped to "
                                                                "V_min plus the computed turn-dip margin (m/s)")
    max_airspeed_mps: float = Field(15.0, gt=0.0, description="V_max, the largest airspeed command flown (m/s)")
    max_roll_deg: float = Field(30.0, gt=0.0, lt=90.0, description="bank limit of the course loop (deg)")
    roll_error_max_deg: float = Field(30.0, gt=0.0, lt=90.0, description="roll error at which the ailerons saturate (deg)")
    roll_damping: float = Field(0.9, gt=0.0, description="ζ_φ of the roll loop")
    course_separation: float = Field(5.0, gt=1.0, description="W_χ: ω_nχ = min(ω_nφ, ω_DR)/W_χ (the book: 5-10)")
    course_damping: float = Field(1.0, gt=0.0, description="ζ_χ of the course loop")
    pitch_error_max_deg: float = Field(10.0, gt=0.0, lt=90.0, description="pitch error at which the elevator saturates (deg)")
    pitch_damping: float = Field(0.9, gt=0.0, description="ζ_θ of the pitch loop")
    altitude_separation: float = Field(15.0, gt=1.0, description="W_h: ω_nh ≤ ω_nθ/W_h (the book: 5-15)")
    altitude_damping: float = Field(1.0, gt=0.0, description="ζ_h of the altitude loop")
    airspeed_error_max_mps: float = Field(2.0, gt=0.0, description="airspeed error at which the throttle reserve saturates (m/s)")
    airspeed_damping: float = Field(1.0, ge=1.0, description="ζ_V ≥ 1 of the airspeed loop (no overshoot below V_min)")
    climb_reserve_fraction: float = Field(0.5, gt=0.0, lt=1.0, description="share of the sustainable climb and descent the "
                                                                            "altitude loop may command")

    @property
    def design(self) -> AutopilotDesign:
        angles = {"max_roll_rad": self.max_roll_deg, "roll_error_max_rad": self.roll_error_max_deg,
                  "pitch_error_max_rad": self.pitch_error_max_deg}
        fields = {k: v for k, v in self.model_dump().items() if not k.endswith("_deg")}
        return AutopilotDesign(**fields, **{k: math.radians(v) for k, v in angles.items()})


AIRFRAMES = {"zagi": zagi_parameters}
"""Airframe tables shipped with the package: the Zagi of Beard & McLain App. E (`data/zagi.yaml`)."""


@lru_cache(maxsize=None)
def _autopilot(airframe: str, config: SixDofAutopilotConfig) -> tuple[FlyingWing, Autopilot]:
    """The airframe and its autopilot (the gain design trims the airframe a dozen times: done once
    per process and configuration)."""
    aircraft = FlyingWing(AIRFRAMES[airframe]())
    return aircraft, Autopilot.for_aircraft(aircraft, config.design)


class SixDofModel(Config):
    """The nonlinear 6-DOF flying wing under its successive-loop-closure autopilot
    (`six_dof.FlyingWingPlant`): the same (course, airspeed, altitude) command as `kinematic`. It
    flies in the scenario's wind (`disturbance: {type: wind}` or still air); its mass is the
    airframe's."""

    kind: Literal["six_dof"]
    airframe: Literal["zagi"] = Field("zagi", description="the airframe table: zagi, Beard & McLain App. E as shipped in "
                                                           "uav_sim_node/data/zagi.yaml (two corrections, see flying_wing)")
    autopilot: SixDofAutopilotConfig = Field(SixDofAutopilotConfig(), description="the autopilot designer's choices")
    integration_step_s: float = Field(0.01, gt=0.0, description="RK4 step of the rigid body and period of the digital "
                                                                "autopilot; a guidance step is split into equal sub-steps "
                                                                "no longer than this (s)")

    @model_validator(mode="after")
    def _flyable(self):
        """The gains come from trims: a design whose trims do not exist (a bank limit the elevons
        cannot hold at V_min, a design airspeed outside [V_min, V_max]) is rejected here, not
        when an aircraft is built."""
        try:
            _autopilot(self.airframe, self.autopilot)
        except (ValueError, TrimError) as err:
            raise ValueError(f"autopilot = {self.autopilot.model_dump()}: expected an autopilot the airframe can be trimmed "
                             f"for ({err})") from None
        return self

    @property
    def mass_kg(self) -> float:
        return _autopilot(self.airframe, self.autopilot)[0].parameters.mass

    @property
    def airspeed_range_mps(self) -> tuple[float, float]:
        """[the autopilot's airspeed floor, V_max]: the commands it flies unclamped."""
        autopilot = _autopilot(self.airframe, self.autopilot)[1]
        return autopilot.airspeed_floor_mps, autopilot.design.max_airspeed_mps

    @property
    def course_loop_rate_per_s(self) -> float:
        """α_χ: ω_nχ, the course loop's designed natural frequency."""
        return _autopilot(self.airframe, self.autopilot)[1].gains.omega_course

    def plant(self, wind: WindField) -> FlyingWingPlant:
        aircraft, autopilot = _autopilot(self.airframe, self.autopilot)
        return FlyingWingPlant(aircraft, autopilot, wind, self.integration_step_s)


Model = Annotated[Union[PointMassModel, KinematicModel, SixDofModel], Field(discriminator="kind")]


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

        recent: list[tuple[float, np.ndarray]] = []  # the last two (t, d(t)), read-only

        def disturbance(t: float) -> np.ndarray:
            """d(t), remembered for the last two times asked: RK4 asks twice at a step's midpoint,
            and a step's end is mostly the next step's start."""
            for time_s, value in recent:
                if time_s == t:
                    return value
            value = amplitude * np.sin(frequency * t + index_phase + axis_phase)
            value.flags.writeable = False
            recent[:] = recent[-1:] + [(t, value)]
            return value

        return disturbance


class DrydenConfig(Config):
    """Dryden gusts (`wind.DrydenTurbulence`): Beard & McLain Table 4.1 gives, at 50 m, light
    σ_u = σ_v = 1.06 m/s, L_u = L_v = 200 m, σ_w = 0.7 m/s, L_w = 50 m (moderate: twice the σ's)."""

    horizontal_sigma_mps: float = Field(ge=0.0, description="σ_u = σ_v, horizontal gust intensity (m/s)")
    horizontal_length_m: float = Field(gt=0.0, description="L_u = L_v, horizontal length scale (m)")
    vertical_sigma_mps: float = Field(ge=0.0, description="σ_w, vertical gust intensity (m/s)")
    vertical_length_m: float = Field(gt=0.0, description="L_w, vertical length scale (m)")
    modes: int = Field(64, ge=1, description="Fourier modes per component field (more: a closer Dryden spectrum, slower)")

    @property
    def turbulence(self) -> DrydenTurbulence:
        return DrydenTurbulence(self.horizontal_sigma_mps, self.horizontal_length_m, self.vertical_sigma_mps, self.vertical_length_m)


class WindDisturbanceConfig(Config):
    """One air mass for the whole scenario (`wind.WindField`): a steady wind and, optionally, frozen
    Dryden gusts convected by it, fixed by `seed`, so every aircraft, in every process, sees the same
    air at the same place and time. The 6-DOF model flies in it; the kinematic model takes the
    steady part as its ground-velocity disturbance (it has no position to sample gusts at: a
    scenario with gusts and kinematic aircraft is rejected)."""

    type: Literal["wind"]
    steady_enu_mps: Vector3 = Field((0.0, 0.0, 0.0), description="the steady wind (ENU, m/s)")
    turbulence: Optional[DrydenConfig] = Field(None, description="Dryden gusts (none: steady air)")
    seed: int = Field(0, ge=0, description="the gust field's random seed")

    @property
    def wind_field(self) -> WindField:
        turbulence = None if self.turbulence is None else self.turbulence.turbulence
        modes = 64 if self.turbulence is None else self.turbulence.modes
        return WindField(tuple(self.steady_enu_mps), turbulence, self.seed, modes)

    def at(self, _index: int) -> Disturbance:
        steady = np.asarray(self.steady_enu_mps, float)

        def wind(_t: float) -> np.ndarray:
            return steady

        return wind


DisturbanceConfig = Annotated[Union[NoDisturbanceConfig, SinusoidalDisturbanceConfig, WindDisturbanceConfig],
                              Field(discriminator="type")]


STILL_AIR = WindField()


def plant_of(model: Model, mass_kg: float, disturbance: DisturbanceConfig, index: int):
    """Aircraft `index`'s plant: the 6-DOF model flies in the scenario's wind field (still air
    without one), the others take their disturbance as a function of time
    (`check_disturbance` has ruled out what a model cannot take)."""
    if isinstance(model, SixDofModel):
        return model.plant(disturbance.wind_field if isinstance(disturbance, WindDisturbanceConfig) else STILL_AIR)
    return model.plant(mass_kg, disturbance.at(index))


def check_disturbance(models_in_use: dict[str, Model], disturbance: DisturbanceConfig) -> None:
    """What a disturbance means for each model flown: an acceleration (point mass), a wind
    (kinematic: a function of time; 6-DOF: the wind field). ValueError naming the mismatch."""
    for name, model in models_in_use.items():
        if isinstance(model, SixDofModel) and isinstance(disturbance, SinusoidalDisturbanceConfig):
            raise ValueError(f"type = 'sinusoidal': expected none or wind with six_dof aircraft (model {name} flies in the "
                             "scenario's wind field)")
        if isinstance(model, PointMassModel) and isinstance(disturbance, WindDisturbanceConfig):
            raise ValueError(f"type = 'wind': expected none or sinusoidal with point_mass aircraft (model {name} takes an "
                             "acceleration disturbance)")
        if isinstance(model, KinematicModel) and isinstance(disturbance, WindDisturbanceConfig) and disturbance.turbulence is not None:
            raise ValueError(f"turbulence = {disturbance.turbulence.model_dump()}: expected none with kinematic aircraft (model "
                             f"{name} takes the wind as a function of time, with no position to sample gusts at)")
