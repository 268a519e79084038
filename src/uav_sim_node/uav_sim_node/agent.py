"""The per-aircraft step that both runners share, and its construction from a scenario.

At step k (t_k = k·dt) an aircraft
  1. integrates its plant from t_{k−1} to t_k with the command it computed at step k−1,
  2. computes a new command from its own state at t_k and the neighbour broadcasts it holds
     (those of steps ≤ k−1: the runner delivers them before calling `decide`),
  3. asks its gate whether to broadcast its state of step k.
Nothing here knows whether it runs in one process or over DDS.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from collision_avoidance import Spheres, unfiltered_correction
from event_comm import BroadcastGate, BroadcastReport, NeighbourTable, estimator_named
from formation_guidance import FormationGuidance, Reference, ReferenceTracker
from formation_guidance.config import SlidingModeConfig

from .frames import course_to_yaw
from .plants import Kinematics
from .scenario import AircraftSpec, Scenario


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
        """The command of step k, and the report to broadcast (None when the trigger does not
        fire): the guidance asks the gate once, with what only it knows (its reference correction,
        its disturbance estimate)."""
        t = self.time_of(k)
        kin = self.kinematics()
        reports = []

        def broadcast(correction, disturbance_mps2, must_send: bool = False) -> bool:
            reports.append(self.gate.maybe_broadcast(t, kin.position_m, kin.velocity_mps, correction, disturbance_mps2,
                                                     must_send))
            return reports[-1] is not None

        self.command = self.guidance.command(t, self.state, self.neighbours.estimates(t), broadcast)
        if len(reports) != 1:
            raise RuntimeError(f"{self.id}: the guidance asked the gate {len(reports)} times at step {k}, expected once")
        return reports[0]

    def kinematics(self) -> Kinematics:
        return self.plant.kinematics(self.state)


def build_plant(spec: AircraftSpec, scenario: Scenario):
    return spec.model.plant(spec.mass_kg, scenario.disturbance.at(spec.index))


def build_agent(scenario: Scenario, aircraft_id: str) -> AircraftAgent:
    spec = scenario.spec(aircraft_id)
    plant = build_plant(spec, scenario)
    init = spec.initial
    state = plant.initial_state(init.position_m, init.airspeed_mps, course_to_yaw(init.course_rad), init.flight_path_rad)
    build_guidance = build_formation_guidance if isinstance(scenario.guidance, SlidingModeConfig) else build_reference_tracker
    guidance = build_guidance(scenario, spec, plant, state)
    comm = scenario.communication
    in_neighbours = [s for s, _ in comm.in_edges[aircraft_id]]
    own_estimate = estimator_named(comm.estimator, scenario.desired_trajectory(spec.id))
    gate = BroadcastGate(aircraft_id, comm.trigger.build(scenario.step_s, own_estimate))
    neighbours = NeighbourTable(in_neighbours, {s: estimator_named(comm.estimator, scenario.desired_trajectory(s)) for s in in_neighbours},
                                comm.stale.after_s, comm.stale.uncertainty_growth_mps or scenario.formation.speed_mps)
    return AircraftAgent(aircraft_id, plant, state, guidance, gate, neighbours, scenario.step_s)


def _neighbour_references(scenario: Scenario, aircraft_id: str) -> dict[str, Reference]:
    return {s: scenario.desired_trajectory(s) for s, _ in scenario.communication.in_edges[aircraft_id]}


def build_reference_tracker(scenario: Scenario, spec: AircraftSpec, plant, _state) -> ReferenceTracker:
    return ReferenceTracker(plant, scenario.desired_trajectory(spec.id), _neighbour_references(scenario, spec.id),
                            dict(scenario.communication.in_edges[spec.id]), scenario.guidance.gains)


UNFILTERED_RADIUS_M = 1.0
"""Without avoidance: a valid size for the neighbour spheres, which no filter then reads."""


def build_formation_guidance(scenario: Scenario, spec: AircraftSpec, plant, state) -> FormationGuidance:
    """Paper 001: Algorithm 1 with the scenario's filter, the sliding-mode law, the observer."""
    guidance, comm = scenario.guidance, scenario.communication
    in_edges = comm.in_edges[spec.id]
    hears_me = set(scenario.out_neighbours(spec.id))
    shares = {s: 0.5 if s in hears_me else 1.0 for s, _ in in_edges}  # a deaf neighbour does not avoid: take it all
    kin = plant.kinematics(state)
    avoidance = scenario.avoidance
    if avoidance is None or avoidance.method == "none":
        radius_m, correction = UNFILTERED_RADIUS_M, unfiltered_correction(scenario.step_s)
    else:
        radius_m = avoidance.aircraft_radius_m
        correction = avoidance.build(scenario.step_s, kin.velocity_mps, len(in_edges), len(scenario.obstacles))
    obstacles = Spheres(np.array([o.center_m for o in scenario.obstacles]).reshape(-1, 3),
                        np.array([o.radius_m for o in scenario.obstacles]))
    return FormationGuidance(plant, scenario.desired_trajectory(spec.id), _neighbour_references(scenario, spec.id), dict(in_edges),
                             shares, radius_m, guidance.tracker(comm.pinning[spec.id]), correction, obstacles,
                             guidance.observer.build(kin.position_m, kin.velocity_mps), scenario.step_s, guidance.sampled_errors,
                             protects_references=avoidance is not None and avoidance.decides_acceleration)
