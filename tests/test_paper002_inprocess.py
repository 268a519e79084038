"""Paper 002 in one process (no DDS): ros_ws/config/paper002_threats.yaml planned and flown by
the in-process runner, the run the DDS end-to-end test compares its lockstep run with.

- What the aircraft are sent is the plan: each recorded /uavK/reference holds the plan's route
  poses and times (`AircraftPlan.route_poses`), and the lines and arcs rebuilt from it are the
  planned route (to 1e-6 m along its whole length).
- The flight (tests/paper002_checks.py): within the derived cross-track bound of the route, no
  pair closer than the safety distance, every obstacle cleared by more than r_s, no air-defence
  zone entered, both goals reached.
- Why the flight keeps r_s: the routes keep r_s + following_margin_m and the loader requires the
  margin to exceed the follower's bound, so clearance − cross-track > r_s holds by construction;
  checked here on the plan's figures.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import DEFAULT_SCENARIO, PAPER002_SCENARIO, by_topic, guidance_statuses
from paper002_checks import assert_goals_reached, check_flight, envelope
from formation_guidance.path_following import LineSegment, segments_through_poses
from swarm_analysis.route_following import route_flight
from uav_sim_node import wire
from uav_sim_node.recording import RecordingError
from uav_sim_node.runner import run_inprocess
from uav_sim_node.scenario import load


@pytest.fixture(scope="module")
def scenario():
    return load(PAPER002_SCENARIO)


@pytest.fixture(scope="module")
def run(tmp_path_factory, scenario):
    return run_inprocess(scenario, tmp_path_factory.mktemp("paper002") / "ip")


def test_the_scenario_exercises_the_planner(scenario):
    """Both ways through the wall are ranked (free, and the jammed gap), and uav2's first route
    conflicts with uav1's: deconfliction re-plans it through an intermediate point (Fig. 3)."""
    plan = scenario.plan
    assert plan.components_n == 1
    for aircraft in plan.aircraft:
        probabilities = [r.suppression_probability for r in aircraft.ranked]
        assert probabilities == sorted(probabilities) and probabilities[0] == 0.0 and max(probabilities) == pytest.approx(0.3)
    first, second = plan.aircraft
    assert first.resolution == "none" and second.resolution == "intermediate point"
    assert plan.min_separation_m >= scenario.planner.separation_m


def test_the_references_are_the_plan(run, scenario):
    topics = by_topic(run)
    for aircraft in scenario.plan.aircraft:
        recorded = topics[f"/{aircraft.task.aircraft_id}/reference"]
        assert len(recorded) == 1
        times, poses = aircraft.route_poses()
        rows = recorded[0].reshape(-1, 8)
        np.testing.assert_array_equal(rows[:, 1:4], poses[:, :3])
        np.testing.assert_allclose(rows[:, 0] * 1e-9, times, atol=1e-9)  # stamps in whole nanoseconds
        message = wire.route_message(times, poses)
        assert np.allclose(wire.route_poses(message)[1][:, 3], poses[:, 3], atol=1e-12, rtol=0.0)
        # Between poses k and k+1 the rebuilt segment is the route from s_k to s_(k+1).
        segments = segments_through_poses(wire.route_poses(message)[1])
        s = (times - aircraft.delay_s) * aircraft.task.airspeed_mps
        route = aircraft.flown.route
        assert len(segments) == len(poses) - 1
        for segment, s0, s1 in zip(segments, s, s[1:]):
            u = np.linspace(0.0, 1.0, 9)
            planned = route.position(s0 + u * (s1 - s0))[:, :2]
            rebuilt = rebuilt_positions(segment, u)[:, :2]
            assert np.abs(planned - rebuilt).max() < 1e-6


def rebuilt_positions(segment, u: np.ndarray) -> np.ndarray:
    """Points at fractions `u` of a path_following segment's length (a line or an arc)."""
    if isinstance(segment, LineSegment):
        return segment.start_m + np.outer(u * segment.length_m, segment.direction)
    angle = segment.start_angle_rad + segment.direction * segment.sweep_rad * u
    return np.column_stack([segment.centre_m[0] + segment.radius_m * np.cos(angle),
                            segment.centre_m[1] + segment.radius_m * np.sin(angle), segment.centre_m[2] + segment.climb_m * u])


def test_the_flight_follows_the_routes_safely_to_the_goals(run, scenario):
    check_flight(scenario, by_topic(run))
    assert_goals_reached(scenario, guidance_statuses(run))


def test_the_margins_make_the_flight_safe_by_construction(scenario):
    planner = scenario.planner
    for aircraft in scenario.plan.aircraft:
        bound = envelope(scenario, aircraft.task.aircraft_id).cross_track_bound_m
        assert planner.following_margin_m >= bound
        assert aircraft.flown.clearance_m - bound > planner.safety_radius_m
        assert aircraft.flown.air_defence_clearance_m - bound > planner.zone_margin_m


def test_route_flight_meets_its_limits_only_while_every_figure_does(run, scenario):
    """`uavswarm flight`'s verdict (its exit code): the figures of this run meet every limit, and
    breaking any one of them — a bound below the error flown, an obstacle or an air-defence zone
    closer than allowed, a pair too close — breaks the verdict."""
    flight = route_flight(run)
    assert flight.safe_and_within_bounds
    first = flight.aircraft[0]
    broken = {"bound_m": 0.5 * float(first.cross_track_m.max()), "obstacle_clearance_m": flight.safety_radius_m,
              "air_defence_clearance_m": flight.zone_margin_m}
    for field, value in broken.items():
        aircraft = (dataclasses.replace(first, **{field: value}),) + flight.aircraft[1:]
        assert not dataclasses.replace(flight, aircraft=aircraft).safe_and_within_bounds, field
    assert not dataclasses.replace(flight, closest_m={"uav1-uav2": flight.safety_distance_m}).safe_and_within_bounds


def test_route_flight_refuses_a_run_without_planned_routes(tmp_path):
    run = run_inprocess(load(DEFAULT_SCENARIO, duration_s=0.2), tmp_path / "default")
    with pytest.raises(RecordingError, match="flies no planned routes"):
        route_flight(run)
