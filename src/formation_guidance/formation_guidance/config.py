"""The `formation:` and `guidance:` sections of a scenario, and the references, tracking laws and
observers built from them.

    formation: {type: orbit, center_m, radius_m, airspeed_mps, direction, slots_deg}
             | {type: formation_change, start_m, velocity_mps, stage_times_s, time_constant_s, offsets_m}
             | {type: straight_legs, legs: {uavK: {start_m, velocity_mps}}}   each aircraft on its own line
             | {type: planned_routes}                  the planner's routes (paper 002)
    guidance:  {type: reference_tracking, <gains>}
             | {type: sliding_mode, surface_per_s, position_per_s2, reaching_per_s, observer: {...}}
             | {type: circular_formation, orbit_gain, phase_gain_per_s, min_airspeed_mps, max_airspeed_mps}
             | {type: path_following, line_gain_per_m, approach_angle_deg, orbit_gain}
"""
from __future__ import annotations

import math
import re
from typing import Annotated, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, Strict, field_validator, model_validator

from .observer import FiniteTimeDisturbanceObserver, NeuralNetworkObserver, ObserverGains
from .path_following import VectorFieldGains
from .phase_spacing import PhaseSpacing
from .references import FormationChangeReference, LineReference, OrbitReference, Reference
from .sliding_mode import SlidingModeGains, SlidingModeTracker
from .tracking import TrackingGains


class Config(BaseModel):
    """A scenario-file section: numbers are numbers (no strings, no booleans), finite, and no key
    is unknown."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


Vector3 = Annotated[tuple[float, float, float], Strict(False)]
PositiveDiagonal = Annotated[tuple[Annotated[float, Field(gt=0.0)], Annotated[float, Field(gt=0.0)], Annotated[float, Field(gt=0.0)]],
                             Strict(False)]
AIRCRAFT_ID = re.compile(r"^uav([1-9][0-9]*)$")


# ----------------------------------------------------------------------------- formations

def moving(velocity_mps):
    """A velocity validator: a fixed-wing cannot hover."""
    if math.hypot(*velocity_mps) == 0.0:
        raise ValueError("a non-zero velocity (a fixed-wing cannot hover)")
    return velocity_mps


class OrbitConfig(Config):
    """The circular formation of paper 000: slot k of N at phase s·2π(k−1)/N on one orbit (uavK+1's
    slot 360°/N ahead of uavK's), or where `slots_deg` puts each aircraft's.

    A slot is given as its angle along the direction of flight θ = s·polar (deg: larger is further
    ahead, 0 east of the centre), so that "ahead" reads the same for both directions; the polar
    angle (from east, counter-clockwise) is s·θ."""

    type: Literal["orbit"]
    center_m: Vector3 = Field(description="orbit centre (ENU, m)")
    radius_m: float = Field(gt=0.0, description="orbit radius (m)")
    airspeed_mps: float = Field(gt=0.0, description="speed of the slots along the orbit (m/s)")
    direction: Literal["counterclockwise", "clockwise"] = Field("counterclockwise", description="seen from above")
    slots_deg: Optional[dict[str, float]] = Field(None, description="per aircraft id, its slot at t = 0 as the angle along "
                                                                     "the direction of flight (deg; larger is further ahead, "
                                                                     "0 east of the centre); default: 360(k−1)/N for uavK")

    @field_validator("slots_deg")
    @classmethod
    def _slots_of_aircraft(cls, slots):
        for aircraft_id in slots or {}:
            if not AIRCRAFT_ID.match(aircraft_id):
                raise ValueError(f"{aircraft_id} = {slots[aircraft_id]}: expected slots under an aircraft id uavK")
        return slots

    @property
    def sense(self) -> int:
        """+1 counter-clockwise, −1 clockwise."""
        return 1 if self.direction == "counterclockwise" else -1

    @property
    def speed_mps(self) -> float:
        return self.airspeed_mps

    def slot_phase_rad(self, index: int, count: int) -> float:
        """The slot's polar angle at t = 0 (rad, from east, counter-clockwise)."""
        if self.slots_deg is not None:
            return self.sense * math.radians(self.slots_deg[f"uav{index}"])
        return self.sense * 2.0 * math.pi * (index - 1) / count

    def missing_slot(self, aircraft_id: str) -> bool:
        """True when `slots_deg` places aircraft but not this one."""
        return self.slots_deg is not None and aircraft_id not in self.slots_deg

    def desired_trajectory(self, aircraft_id: str, index: int, count: int) -> Reference:
        return OrbitReference(self.center_m, self.radius_m, self.airspeed_mps, self.slot_phase_rad(index, count), self.sense)


class FormationChangeConfig(Config):
    """Paper 001 §4: a formation flying at constant velocity whose slots move in stages
    (`references.FormationChangeReference`)."""

    type: Literal["formation_change"]
    start_m: Vector3 = Field((0.0, 0.0, 0.0), description="formation centre at t = 0 (ENU, m)")
    velocity_mps: Vector3 = Field(description="formation velocity (ENU, m/s), not zero: a fixed-wing cannot hover")
    stage_times_s: list[float] = Field(description="increasing stage start times [0, t_1, ...] (s)")
    time_constant_s: float = Field(gt=0.0, description="τ of the exponential transitions between stages (s)")
    offsets_m: dict[str, list[Vector3]] = Field(description="per aircraft id, one slot offset (ENU, m) from the centre per stage")

    _moving = field_validator("velocity_mps")(classmethod(lambda cls, velocity: moving(velocity)))

    @field_validator("stage_times_s")
    @classmethod
    def _increasing(cls, times):
        if not times or times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError("increasing stage start times [0, t_1, ...] (s)")
        return times

    @model_validator(mode="after")
    def _one_offset_per_stage(self):
        for aircraft_id, stages in self.offsets_m.items():
            if not AIRCRAFT_ID.match(aircraft_id):
                raise ValueError(f"offsets_m.{aircraft_id} = {stages}: expected offsets under an aircraft id uavK")
            if len(stages) != len(self.stage_times_s):
                raise ValueError(f"offsets_m.{aircraft_id} = {[list(s) for s in stages]}: "
                                 f"expected one offset [x, y, z] per stage ({len(self.stage_times_s)})")
        return self

    @property
    def speed_mps(self) -> float:
        return math.hypot(*self.velocity_mps)

    def slot_phase_rad(self, _index: int, _count: int) -> float:
        return 0.0

    def desired_trajectory(self, aircraft_id: str, _index: int = 0, _count: int = 0) -> Reference:
        return FormationChangeReference(self.start_m, self.velocity_mps, tuple(self.stage_times_s), tuple(self.offsets_m[aircraft_id]),
                                        self.time_constant_s)


class LegConfig(Config):
    start_m: Vector3 = Field(description="where the aircraft's desired position is at t = 0 (ENU, m)")
    velocity_mps: Vector3 = Field(description="its constant velocity (ENU, m/s), not zero: a fixed-wing cannot hover")

    _moving = field_validator("velocity_mps")(classmethod(lambda cls, velocity: moving(velocity)))


class StraightLegsConfig(Config):
    """Every aircraft on a straight leg of its own at constant velocity (`references.LineReference`):
    crossings, head-on and overtaking encounters in the ground frame, at each aircraft's speed."""

    type: Literal["straight_legs"]
    legs: dict[str, LegConfig] = Field(description="per aircraft id, its leg")

    @field_validator("legs")
    @classmethod
    def _legs_of_aircraft(cls, legs):
        for aircraft_id in legs:
            if not AIRCRAFT_ID.match(aircraft_id):
                raise ValueError(f"{aircraft_id}: expected legs under an aircraft id uavK")
        return legs

    @property
    def speed_mps(self) -> float:
        """The fastest leg's speed."""
        return max(math.hypot(*leg.velocity_mps) for leg in self.legs.values())

    def slot_phase_rad(self, _index: int, _count: int) -> float:
        return 0.0

    def desired_trajectory(self, aircraft_id: str, _index: int = 0, _count: int = 0) -> Reference:
        leg = self.legs[aircraft_id]
        return LineReference(tuple(leg.start_m), tuple(leg.velocity_mps))


class PlannedRoutesConfig(Config):
    """Paper 002: every aircraft flies the route the planner plans for it (the `planner:`
    section), p_d(t) being that route at the aircraft's airspeed from its departure. The scenario
    loader builds p_d from the plan; this section only says so."""

    type: Literal["planned_routes"]

    def slot_phase_rad(self, _index: int, _count: int) -> float:
        return 0.0


Formation = Annotated[Union[OrbitConfig, FormationChangeConfig, StraightLegsConfig, PlannedRoutesConfig], Field(discriminator="type")]


# ----------------------------------------------------------------------------- guidance

class ReferenceTrackingConfig(Config):
    """The skeleton's tracking law with consensus coupling (`tracking.ReferenceTracker`)."""

    type: Literal["reference_tracking"]
    position_gain_per_s: float = Field(ge=0.0, description="k_p (1/s)")
    velocity_gain_per_s: float = Field(ge=0.0, description="k_v (1/s)")
    consensus_gain_per_s: float = Field(ge=0.0, description="k_c (1/s)")
    max_correction_mps: float = Field(ge=0.0, description="c_max, the saturation of the velocity correction (m/s)")

    @property
    def gains(self) -> TrackingGains:
        return TrackingGains(self.position_gain_per_s, self.velocity_gain_per_s, self.consensus_gain_per_s, self.max_correction_mps)


class NoObserverConfig(Config):
    type: Literal["none"]

    def build(self, _position_m, _velocity_mps) -> None:
        return None


class NetworkObserverConfig(Config):
    """Paper 001 §3.1, eq. 19-20: the finite-time observer with the FWNN (`fwnn`, the paper's
    FTFWNBO) or the plain radial-basis network (`neural`, its FTNBO baseline), with Theorem 2's
    constraints, and the network's rule grid over v̂."""

    type: Literal["fwnn", "neural"]
    position_gain_mps: float = Field(gt=0.0, description="κ₁, the largest velocity correction of p̂' (m/s)")
    velocity_gain_mps2: float = Field(gt=0.0, description="κ₂, the largest acceleration correction of v̂' (m/s²)")
    exponent: float = Field(gt=0.5, lt=1.0, description="ξ₁ in (0.5, 1) (Theorem 2); ξ₂ = 2ξ₁ − 1")
    adaptation_gain_mps3: float = Field(gt=0.0, description="υ‖ϑ(v̂₀)‖²: sets the learning rate υ at the start (m/s³)")
    leakage_per_s: float = Field(gt=0.0, description="η, the e-modification of the weight law (1/s)")
    rules_per_input: int = Field(ge=2, description="rules per input axis of the network's grid")
    grid_lower_mps: Vector3 = Field(description="lower corner of the rule grid over v̂ (ENU, m/s)")
    grid_upper_mps: Vector3 = Field(description="upper corner, above the lower on every axis (m/s)")

    @model_validator(mode="after")
    def _grid_ordered(self):
        if not all(u > lo for lo, u in zip(self.grid_lower_mps, self.grid_upper_mps)):
            raise ValueError(f"grid_upper_mps = {list(self.grid_upper_mps)}: expected a bound above grid_lower_mps on every axis")
        return self

    def covers(self, velocity_mps) -> bool:
        return all(lo <= v <= hi for lo, v, hi in zip(self.grid_lower_mps, velocity_mps, self.grid_upper_mps))

    def build(self, position_m, velocity_mps):
        """The learning rate υ gives the adaptation gain υ‖ϑ(v̂₀)‖² at the start, so that both
        observers are compared at one loop gain (see `observer`)."""
        observer_class = FiniteTimeDisturbanceObserver if self.type == "fwnn" else NeuralNetworkObserver
        network = observer_class.network_class.on_grid(self.grid_lower_mps, self.grid_upper_mps, self.rules_per_input)
        basis = network.basis(np.asarray(velocity_mps, float))
        gains = ObserverGains(self.position_gain_mps, self.velocity_gain_mps2, self.exponent,
                              self.adaptation_gain_mps3 / float(basis @ basis), self.leakage_per_s)
        return observer_class(gains, network, position_m, velocity_mps)


Observer = Annotated[Union[NoObserverConfig, NetworkObserverConfig], Field(discriminator="type")]
OBSERVER_TYPES: tuple[str, ...] = ("fwnn", "neural", "none")


class SlidingModeConfig(Config):
    """Paper 001 eq. 30-40 (`sliding_mode.SlidingModeTracker`) behind Algorithm 1, with an observer."""

    type: Literal["sliding_mode"]
    surface_per_s: PositiveDiagonal = Field(description="diagonal of Λ (1/s), per ENU axis")
    position_per_s2: PositiveDiagonal = Field(description="diagonal of H (1/s²)")
    reaching_per_s: PositiveDiagonal = Field(description="diagonal of Q (1/s)")
    observer: Observer = Field(NoObserverConfig(type="none"), description="disturbance observer (--observer overrides its type)")
    sampled_errors: bool = Field(False, description="eq. 40 on the own errors of the last broadcast, e(t_k), as the paper writes "
                                                    "them (false: measured every step)")

    def tracker(self, pinning: float) -> SlidingModeTracker:
        return SlidingModeTracker(SlidingModeGains(self.surface_per_s, self.position_per_s2, self.reaching_per_s), pinning)

    def with_observer(self, kind: str) -> SlidingModeConfig:
        """The `--observer` override: fwnn and neural swap on the same gains; none drops the observer;
        an observer the file does not configure cannot be asked for."""
        if kind == self.observer.type:
            return self
        if kind == "none":
            return self.model_copy(update={"observer": NoObserverConfig(type="none")})
        if isinstance(self.observer, NoObserverConfig):
            raise ValueError(f"--observer = {kind!r}: expected none: guidance.observer configures no observer (type none)")
        return self.model_copy(update={"observer": self.observer.model_copy(update={"type": kind})})


class CircularFormationConfig(Config):
    """Paper 000's circular formation (`circular_formation.CircularFormationGuidance`): the orbit
    vector field of B&M ch. 10, phase spacing to the slots' relative phases (`phase_spacing`, the
    speed within [v_min, v_max]) and the ordering rule, with `collision_avoidance.method` apffcm or
    standard_apf (or none) on top. The formation must be an orbit; v_0 is its airspeed."""

    type: Literal["circular_formation"]
    orbit_gain: float = Field(2.0, gt=0.0, description="k_orbit of χ_c = φ + λ(π/2 + arctan(k_orbit (d − ρ)/ρ)); ζ ≥ 1 of the "
                                                       "orbit loop needs k_orbit ≤ ρ/(4 V τ_χ)")
    phase_gain_per_s: float = Field(gt=0.0, description="k_θ of v_i = sat(v_0 + k_θ ρ e_i, v_min, v_max), e_i the mean "
                                                        "phase error to the neighbours (1/s)")
    min_airspeed_mps: float = Field(gt=0.0, description="v_min of the phase spacing and of the avoidance's speed rules (m/s)")
    max_airspeed_mps: float = Field(gt=0.0, description="v_max > v_min (m/s)")

    @model_validator(mode="after")
    def _speeds_ordered(self):
        if not self.max_airspeed_mps > self.min_airspeed_mps:
            raise ValueError(f"max_airspeed_mps = {self.max_airspeed_mps}: expected a number > min_airspeed_mps = {self.min_airspeed_mps}")
        return self

    @property
    def gains(self) -> VectorFieldGains:
        return VectorFieldGains(orbit_gain=self.orbit_gain)

    def spacing(self, orbit: OrbitConfig) -> PhaseSpacing:
        return PhaseSpacing(orbit.airspeed_mps, self.phase_gain_per_s, orbit.radius_m, self.min_airspeed_mps, self.max_airspeed_mps)



class PathFollowingConfig(Config):
    """Beard & McLain ch. 10-11: straight-line and orbit vector fields over the route's lines and
    arcs, switched by half-plane tests (`path_following.PathFollowingGuidance`)."""

    type: Literal["path_following"]
    line_gain_per_m: float = Field(gt=0.0, description="k_path of the straight-line field (1/m)")
    approach_angle_deg: float = Field(gt=0.0, le=90.0, description="χ_∞, the course far from a line relative to it (deg)")
    orbit_gain: float = Field(gt=0.0, description="k_orbit of the orbit field (dimensionless)")

    @property
    def gains(self) -> VectorFieldGains:
        return VectorFieldGains(self.line_gain_per_m, math.radians(self.approach_angle_deg), self.orbit_gain)


Guidance = Annotated[Union[ReferenceTrackingConfig, SlidingModeConfig, CircularFormationConfig, PathFollowingConfig], Field(discriminator="type")]


def observer_type(guidance) -> str:
    """fwnn, neural or none (none also for guidance without an observer)."""
    observer: Optional[Config] = getattr(guidance, "observer", None)
    return "none" if observer is None else observer.type
