"""What a flight of ros_ws/config/paper002_threats.yaml must show, checked on recorded states
(shared by the in-process test and the DDS end-to-end test).

- Path following: every recorded position lies within the follower's derived cross-track bound
  (`FollowingEnvelope.cross_track_bound_m`: V dt/(2 k_orbit) + (V dt)²/R + 4ζτV²dt/(e R), see
  formation_guidance.path_following) of what the aircraft was sent to fly: its planned route,
  then on past the goal along the goal's heading (the run-out the guidance appends). Distances
  are exact, to the route's lines and arcs (`swarm_analysis.route_following.distances_to`, what
  `uavswarm flight` reports), horizontally; the altitude is held to the route's (planar routes).
- Safety: every pair apart by more than safety_distance_m at equal times, every obstacle cleared
  by more than the safety radius r_s, no air-defence zone ever entered (zone margin 0).
- The goal reached: the guidance crossed the goal's half-plane and flies the run-out (its
  diagnostics' segment index).
"""
from __future__ import annotations

import itertools

import numpy as np

from planner import KeepOut
from formation_guidance.path_following import segments_through_poses
from swarm_analysis.route_following import distances_to, flown_geometry
from swarm_analysis.route_following import following_envelope as envelope


def states_of(topics: dict, aircraft_id: str) -> tuple[np.ndarray, np.ndarray]:
    """(times s, positions m) of an aircraft's recorded /uavK/state (`conftest.by_topic` rows)."""
    rows = np.array(topics[f"/{aircraft_id}/state"])
    return rows[:, 0] * 1e-9, rows[:, 1:4]


def check_flight(scenario, topics: dict) -> dict[str, float]:
    """Assert what the module docstring lists; returns the figures (m) for the report."""
    plan = scenario.plan
    figures = {}
    positions = {}
    for aircraft in plan.aircraft:
        aircraft_id = aircraft.task.aircraft_id
        times, flown = states_of(topics, aircraft_id)
        assert len(times) == scenario.final_step + 1
        positions[aircraft_id] = flown
        error = distances_to(flown_geometry(scenario, aircraft), flown)
        bound = envelope(scenario, aircraft_id).cross_track_bound_m
        assert error.max() <= bound, f"{aircraft_id}: {error.max():.3f} m off its route, bound {bound:.3f} m"
        assert np.abs(flown[:, 2] - aircraft.task.altitude_m).max() < 1e-6, f"{aircraft_id} left its altitude"
        figures[f"{aircraft_id} max cross-track m"] = float(error.max())
        figures[f"{aircraft_id} bound m"] = bound
        schedule = np.array([np.linalg.norm(p - aircraft.timed.sample(t).position_m) for t, p in zip(times, flown)])
        figures[f"{aircraft_id} max |p - p_d(t)| m"] = float(schedule.max())
        obstacles = KeepOut.around(plan.problem.obstacles)
        clearance = np.array([obstacles.point_clearances_m(p) for p in flown]).min()
        assert clearance > scenario.planner.safety_radius_m, f"{aircraft_id}: {clearance:.2f} m from an obstacle"
        figures[f"{aircraft_id} obstacle clearance m"] = float(clearance)
        zones = KeepOut.around(zones=[z.footprint for z in plan.problem.air_defence])
        zone_clearance = np.array([zones.point_clearances_m(p) for p in flown]).min()
        assert zone_clearance > scenario.planner.zone_margin_m, f"{aircraft_id} entered an air-defence zone"
        figures[f"{aircraft_id} air-defence clearance m"] = float(zone_clearance)
    for a, b in itertools.combinations(positions, 2):
        closest = float(np.linalg.norm(positions[a] - positions[b], axis=1).min())
        assert closest > scenario.safety_distance_m, f"{a}-{b} came within {closest:.1f} m"
        figures[f"{a}-{b} closest m"] = closest
    return figures


def assert_goals_reached(scenario, statuses: dict) -> None:
    """`conftest.guidance_statuses` of the run: at the end every aircraft flies the run-out, the
    segment after its route's last (it crossed the goal's half-plane)."""
    for aircraft in scenario.plan.aircraft:
        aircraft_id = aircraft.task.aircraft_id
        route_segments = len(segments_through_poses(aircraft.route_poses()[1]))
        last = statuses[aircraft_id][-1][1]
        assert int(last["segment"]) == route_segments, f"{aircraft_id} ended on segment {last['segment']} of {route_segments} + run-out"
