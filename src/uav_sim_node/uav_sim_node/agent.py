"""The per-aircraft step that both runners share, and its construction from a scenario.

At step k (t_k = k·dt) an aircraft
  1. integrates its plant from t_{k−1} to t_k with the command it computed at step k−1,
  2. computes a new command from its own state at t_k and the neighbour broadcasts it holds
     (those of steps ≤ k−1: the runner delivers them before calling `decide`),
  3. asks its gate whether to broadcast its state of step k.
Nothing here knows whether it runs in one process or over DDS.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from event_comm import (BroadcastGate, BroadcastReport, DynamicTrigger, NeighbourTable, PeriodicTrigger, StaticTrigger,
                        TriggerFunction, estimator_named)
from formation_guidance import OrbitReference, ReferenceTracker, TrackingGains

from .plants import KinematicLimits, KinematicPlant, Kinematics, PointMassLimits, PointMassPlant
from .scenario import AircraftSpec, Disturbance, Scenario
from .frames import course_to_yaw


class AircraftAgent:
    def __init__(self, aircraft_id: str, plant, state: np.ndarray, guidance, gate: BroadcastGate,
                 neighbours: NeighbourTable, step_s: float):
        self.id = aircraft_id
        self.plant = plant
        self.state = state
        self.guidance = guidance
        self.gate = gate
        self.neighbours = neighbours
        self.step_s = step_s
        self.command: Optional[np.ndarray] = None
        self.next_step = 0

    def time_of(self, k: int) -> float:
        return k * self.step_s

    def advance(self, k: int) -> None:
        """Integrate to t_k; step 0 is the initial state."""
        if k != self.next_step:
            raise RuntimeError(f"{self.id}: asked to advance to step {k}, expected step {self.next_step}")
        if k > 0:
            self.state = self.plant.step(self.state, self.command, self.time_of(k - 1), self.step_s)
        self.next_step = k + 1

    def decide(self, k: int) -> Optional[BroadcastReport]:
        t = self.time_of(k)
        self.command = self.guidance.command(t, self.state, self.neighbours.estimates(t))
        kin = self.kinematics()
        return self.gate.maybe_broadcast(t, kin.position_m, kin.velocity_mps)

    def kinematics(self) -> Kinematics:
        return self.plant.kinematics(self.state)


def disturbance_of(d: Disturbance, index: int):
    """d_a(t) = A_a sin(ω_a t + i·φ_i + φ_a): paper 001 §4 with A = (3, 4, 5), ω = (0.3, 0.4, 0.5),
    φ_i = π/6 and φ_y = π/2 (its d_y is a cosine)."""
    amplitude, frequency, axis_phase = (np.asarray(v, float) for v in (d.amplitude_mps2, d.frequency_radps, d.axis_phase_rad))
    index_phase = index * d.phase_per_index_rad

    def disturbance(t: float) -> np.ndarray:
        return amplitude * np.sin(frequency * t + index_phase + axis_phase)

    return disturbance


def build_plant(spec: AircraftSpec, scenario: Scenario):
    p = spec.model.params
    disturbance = disturbance_of(scenario.disturbance, spec.index)
    if spec.model.kind == "point_mass":
        limits = PointMassLimits(p["max_thrust_n"], p["max_load_factor"], math.radians(p["max_bank_deg"]), p["min_airspeed_mps"])
        return PointMassPlant(spec.mass_kg, limits, p["drag_area_m2"], disturbance=disturbance)
    limits = KinematicLimits(p["min_airspeed_mps"], p["max_airspeed_mps"], math.radians(p["max_turn_rate_degps"]), p["max_climb_rate_mps"])
    return KinematicPlant(p["tau_course_s"], p["tau_airspeed_s"], p["tau_altitude_s"], p["tau_climb_s"], limits, wind=disturbance)


def slot_reference(scenario: Scenario, spec: AircraftSpec) -> OrbitReference:
    o = scenario.orbit
    return OrbitReference(o.center_m, o.radius_m, o.airspeed_mps, spec.phase_rad, o.direction)


def build_trigger(policy: str, p: dict, receivers_estimate):
    """The policy of the scenario; an event trigger watches the receivers' estimate of this aircraft."""
    if policy == "periodic":
        return PeriodicTrigger(p["period_s"])
    function = TriggerFunction(p["position_weight"], p["velocity_weight"])
    if policy == "static":
        return StaticTrigger(receivers_estimate, function, p["threshold"], p["min_inter_event_s"])
    return DynamicTrigger(receivers_estimate, function, p["nu_per_s"], p["j_gain"], p["min_inter_event_s"], p["initial"])


def build_agent(scenario: Scenario, aircraft_id: str) -> AircraftAgent:
    spec = scenario.spec(aircraft_id)
    plant = build_plant(spec, scenario)
    init = spec.initial
    state = plant.initial_state(init.position_m, init.airspeed_mps, course_to_yaw(init.course_rad), init.flight_path_rad)
    in_edges = scenario.communication.in_edges[aircraft_id]
    g = scenario.guidance
    gains = TrackingGains(g["position_gain_per_s"], g["velocity_gain_per_s"], g["consensus_gain_per_s"], g["max_correction_mps"])
    guidance = ReferenceTracker(plant, slot_reference(scenario, spec),
                                {s: slot_reference(scenario, scenario.spec(s)) for s, _ in in_edges},
                                dict(in_edges), gains)
    comm = scenario.communication
    own_estimate = estimator_named(comm.estimator, slot_reference(scenario, spec))
    gate = BroadcastGate(aircraft_id, build_trigger(comm.policy, comm.trigger, own_estimate))
    neighbours = NeighbourTable([s for s, _ in in_edges],
                                {s: estimator_named(comm.estimator, slot_reference(scenario, scenario.spec(s))) for s, _ in in_edges})
    return AircraftAgent(aircraft_id, plant, state, guidance, gate, neighbours, scenario.step_s)
