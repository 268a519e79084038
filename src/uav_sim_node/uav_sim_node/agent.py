"""The per-aircraft step that both runners share, and its construction from a scenario.

At step k (t_k = k·dt) an aircraft
  1. integrates its plant from t_{k−1} to t_k with the command it computed at step k−1,
  2. computes a new command from its own state at t_k and the neighbour broadcasts it holds
     (those of steps ≤ k−1: the runner delivers them before calling `decide`),
  3. asks its gate whether to broadcast its state of step k.
Nothing here knows whether it runs in one process or over DDS.
"""
from __future__ import annotations

import weakref
from typing import Optional

import numpy as np

from collision_avoidance import (DesiredTracks, LayeredReferenceCorrection, LayerPlan, Spheres, plan_layers,
                                 unfiltered_correction)
from event_comm import BroadcastGate, BroadcastReport, NeighbourTable, estimator_named
from formation_guidance import FormationGuidance, Reference, ReferenceTracker
from formation_guidance.circular_formation import CircularFormationGuidance, Orbit
from formation_guidance.config import CircularFormationConfig, PathFollowingConfig, ReferenceTrackingConfig, SlidingModeConfig
from formation_guidance.path_following import PathFollowingGuidance, run_out, segments_through_poses

from .config import plant_of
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
        self._kinematics: Optional[tuple[np.ndarray, Kinematics]] = None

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
        """What the world sees of the current state, worked out once per state (the decision and
        the state message both read it; a step replaces the state array, never changes it)."""
        if self._kinematics is None or self._kinematics[0] is not self.state:
            self._kinematics = (self.state, self.plant.kinematics(self.state))
        return self._kinematics[1]


def build_plant(spec: AircraftSpec, scenario: Scenario):
    return plant_of(spec.model, spec.mass_kg, scenario.disturbance, spec.index)


def build_agent(scenario: Scenario, aircraft_id: str, route_poses: Optional[np.ndarray] = None) -> AircraftAgent:
    """`route_poses`: with planned routes, the (n, 4) poses of the aircraft's /uavK/reference
    (`wire.route_poses`), the route it flies; the agent never plans."""
    spec = scenario.spec(aircraft_id)
    plant = build_plant(spec, scenario)
    init = spec.initial
    state = plant.initial_state(init.position_m, init.airspeed_mps, course_to_yaw(init.course_rad), init.flight_path_rad)
    if isinstance(scenario.guidance, PathFollowingConfig):
        guidance = build_path_following(scenario, spec, plant, route_poses)
    else:
        guidance = guidance_builder(scenario.guidance)(scenario, spec, plant, state)
    comm = scenario.communication
    in_neighbours = [s for s, _ in comm.in_edges[aircraft_id]]
    own_estimate = _estimator(scenario, spec.id)
    gate = BroadcastGate(aircraft_id, comm.trigger.build(scenario.step_s, own_estimate))
    neighbours = NeighbourTable(in_neighbours, {s: _estimator(scenario, s) for s in in_neighbours},
                                comm.stale.after_s, _stale_growth_mps(scenario))
    return AircraftAgent(aircraft_id, plant, state, guidance, gate, neighbours, scenario.step_s)


def guidance_builder(guidance):
    """The builder of the scenario's guidance type: paper 001's, paper 000's or the skeleton's
    tracker; TypeError for any other (no guidance falls back to another silently)."""
    if isinstance(guidance, SlidingModeConfig):
        return build_formation_guidance
    if isinstance(guidance, CircularFormationConfig):
        return build_circular_formation
    if isinstance(guidance, ReferenceTrackingConfig):
        return build_reference_tracker
    raise TypeError(f"guidance {type(guidance).__name__}: expected a sliding_mode, circular_formation or reference_tracking "
                    "section (path_following is built from its route)")


def _stale_growth_mps(scenario: Scenario) -> float:
    """How fast a silent neighbour's uncertainty radius grows (m/s): the scenario's
    `communication.stale.uncertainty_growth_mps`, else the formation's speed (planned routes: the
    fastest planned airspeed)."""
    growth = scenario.communication.stale.uncertainty_growth_mps
    if growth:
        return growth
    if scenario.planner is not None:
        return max(task.airspeed_mps for task in scenario.planner.aircraft.values())
    return scenario.formation.speed_mps


def _estimator(scenario: Scenario, aircraft_id: str):
    """The receivers' estimator of `aircraft_id`; only reference_offset reads its p_d."""
    estimator = scenario.communication.estimator
    return estimator_named(estimator, scenario.desired_trajectory(aircraft_id) if estimator == "reference_offset" else None)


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
    elif avoidance.method == "layered":
        radius_m = avoidance.aircraft_radius_m
        correction = LayeredReferenceCorrection(layer_plan(scenario), scenario.ids.index(spec.id), avoidance.layered.reference_fraction)
    else:
        radius_m = avoidance.aircraft_radius_m
        correction = avoidance.build(scenario.step_s, kin.velocity_mps, len(in_edges), len(scenario.obstacles))
    return FormationGuidance(plant, scenario.desired_trajectory(spec.id), _neighbour_references(scenario, spec.id), dict(in_edges),
                             shares, radius_m, guidance.tracker(comm.pinning[spec.id]), correction, scenario_obstacles(scenario),
                             guidance.observer.build(kin.position_m, kin.velocity_mps), scenario.step_s, guidance.sampled_errors,
                             reads_envelope=avoidance is not None and avoidance.decides_acceleration,
                             protects_references=avoidance is not None and avoidance.shares_references)


def scenario_obstacles(scenario: Scenario) -> Spheres:
    return Spheres(np.array([o.center_m for o in scenario.obstacles]).reshape(-1, 3), np.array([o.radius_m for o in scenario.obstacles]))


_layer_plans: dict[int, tuple[weakref.ref, LayerPlan]] = {}
"""id(scenario) → (the scenario, its plan): every aircraft of a process flies from one plan."""


def layer_plan(scenario: Scenario) -> LayerPlan:
    """The committed references of every aircraft of a scenario with the `layered` method
    (`collision_avoidance.layers`), made once per scenario object and process, from the desired
    trajectories sampled at t_k = k dt as the aircraft sample them."""
    held = _layer_plans.get(id(scenario))
    if held is not None and held[0]() is scenario:
        return held[1]
    avoidance, dt = scenario.avoidance, scenario.step_s
    samples = [[scenario.desired_trajectory(a).sample(k * dt) for k in range(scenario.final_step + 2)] for a in scenario.ids]
    tracks = DesiredTracks(np.array([[s.position_m for s in track] for track in samples]),
                           np.array([[s.velocity_mps for s in track] for track in samples]),
                           np.array([[s.acceleration_mps2 for s in track[:-1]] for track in samples]))
    obstacles = scenario_obstacles(scenario)
    plan = plan_layers(tracks, obstacles, avoidance.pair_minimum_m, [avoidance.obstacle_minimum_m(r) for r in obstacles.radii_m], dt,
                       avoidance.layered.settings(), scenario.ids)
    for key in [key for key, (ref, _) in _layer_plans.items() if ref() is None]:
        del _layer_plans[key]
    _layer_plans[id(scenario)] = (weakref.ref(scenario), plan)
    return plan


def build_circular_formation(scenario: Scenario, spec: AircraftSpec, plant, _state) -> CircularFormationGuidance:
    """Paper 000: orbit following, phase spacing to the slots' relative phases, and the scenario's
    avoidance (APFfCM, the standard APF or none). A slot's phase along the direction of flight is
    s times its polar angle (`phase_spacing`'s convention)."""
    orbit_config, guidance = scenario.formation, scenario.guidance
    orbit = Orbit(tuple(orbit_config.center_m), orbit_config.radius_m, orbit_config.sense)
    targets = {a.id: orbit_config.sense * a.phase_rad for a in scenario.aircraft}
    avoidance = scenario.avoidance
    rotational = None if avoidance is None else avoidance.circular(guidance.min_airspeed_mps, guidance.max_airspeed_mps)
    return CircularFormationGuidance(plant, spec.id, orbit, targets, guidance.spacing(orbit_config), guidance.gains, rotational)


def build_path_following(scenario: Scenario, spec: AircraftSpec, plant, route_poses: Optional[np.ndarray]) -> PathFollowingGuidance:
    """Paper 002's routes flown by B&M's vector fields: the route's lines and arcs, then on past
    the goal along its heading (a run-out as long as the whole run), at the planned airspeed."""
    if route_poses is None:
        raise ValueError(f"{spec.id}: path_following needs the aircraft's route (its /uavK/reference)")
    task = scenario.planner.aircraft[spec.id]
    segments = segments_through_poses(route_poses)
    segments.append(run_out(segments, task.airspeed_mps * scenario.duration_s))
    return PathFollowingGuidance(plant, segments, task.airspeed_mps, scenario.guidance.gains)
