"""The `planner:` section (planner.config) and what the flown plan is made of: the planning problem
it builds, its refusals (each naming its key), the route's joint poses, a timed route read as a
reference trajectory, and deconfliction without departure delays."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from pydantic import ValidationError

from planner import (Cylinder, DeconflictionSettings, KeepOut, Line, NoRouteError, Polygon, Replanner, TimedRoute,
                     deconflict, dubins_path, turn_radius_m)
from planner.config import PlannerConfig
from planner.route import joint_poses

SECTION = {
    "area": {"x_min_m": 0.0, "x_max_m": 3000.0, "y_min_m": 0.0, "y_max_m": 2000.0, "cell_m": 100.0},
    "safety_radius_m": 30.0, "following_margin_m": 1.5, "zone_margin_m": 2.0, "separation_m": 150.0,
    "obstacles": [{"type": "cylinder", "center_m": [800.0, 1300.0], "radius_m": 120.0},
                  {"type": "polygon", "vertices_m": [[2150.0, 1250.0], [2450.0, 1250.0], [2300.0, 1550.0]]}],
    "air_defence": [{"name": "SAM", "center_m": [1500.0, 900.0], "radius_m": 230.0}],
    "ew_zones": [{"center_m": [1500.0, 500.0], "radius_m": 250.0, "suppression_probability": 0.3},
                 {"center_m": [2600.0, 1900.0], "radius_m": 400.0, "suppression_probability": 0.05, "model": "per_km"}],
    "aircraft": {"uav1": {"start": {"position_m": [100.0, 500.0], "yaw_deg": 90.0}, "goal": {"position_m": [2900.0, 500.0], "yaw_deg": 0.0},
                          "airspeed_mps": 25.0, "max_bank_deg": 30.0, "altitude_m": 150.0}},
}


def section(**changes) -> dict:
    raw = copy.deepcopy(SECTION)
    raw.update(changes)
    return raw


def test_the_section_builds_the_problem():
    config = PlannerConfig.model_validate(SECTION)
    problem = config.problem(["uav1"])
    (task,) = problem.aircraft
    assert task.start == (100.0, 500.0, math.pi / 2.0) and task.altitude_m == 150.0
    assert task.turn_radius_m == pytest.approx(25.0**2 / (9.8 * math.tan(math.radians(30.0))), rel=1e-15)
    # The routes keep r_s and the zone margin, each plus the following margin.
    assert problem.settings.safety_radius_m == 31.5 and problem.settings.zone_margin_m == 3.5
    assert isinstance(problem.obstacles[0], Cylinder) and isinstance(problem.obstacles[1], Polygon)
    assert [z.model for z in problem.ew_zones] == ["per_entry", "per_km"]
    assert problem.settings.deconfliction.delays


@pytest.mark.parametrize("raw, location, text", [
    (section(area={**SECTION["area"], "x_max_m": -1.0}), ("area",), "x_max_m = -1.0: expected a number > x_min_m"),
    (section(obstacles=[{"type": "polygon", "vertices_m": [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]}]), ("obstacles", 0, "polygon", "vertices_m"),
     "expected a polygon of non-zero area"),
    (section(obstacles=[{"type": "sphere", "center_m": [0.0, 0.0], "radius_m": 1.0}]), ("obstacles", 0), "sphere"),
    (section(ew_zones=[{"center_m": [0.0, 0.0], "radius_m": 1.0, "suppression_probability": 1.0}]),
     ("ew_zones", 0, "suppression_probability"), "less than 1"),
    (section(aircraft={"plane1": SECTION["aircraft"]["uav1"]}), (), "aircraft.plane1"),
    (section(aircraft={"uav1": {**SECTION["aircraft"]["uav1"], "goal": {"position_m": [3100.0, 500.0], "yaw_deg": 0.0}}}),
     (), "aircraft.uav1.goal.position_m = [3100.0, 500.0]: expected a point inside the area"),
    (section(routes_per_aircraft=20), (), "routes_per_aircraft = 20: expected at most candidate_paths = 12"),
    (section(colour="red"), ("colour",), "Extra inputs"),
    (section(safety_radius_m="30"), ("safety_radius_m",), "valid number"),
])
def test_bad_sections_are_refused_at_their_key(raw, location, text):
    with pytest.raises(ValidationError) as caught:
        PlannerConfig.model_validate(raw)
    error = caught.value.errors()[0]
    assert tuple(error["loc"])[:len(location)] == location
    assert text in str(caught.value)


# ----------------------------------------------------------------------------- joint poses

def test_joint_poses_hold_every_joint_and_split_the_arcs():
    route = dubins_path((0.0, 0.0, 0.0), (300.0, 400.0, math.pi), 100.0)  # an arc-line-arc word
    s, poses = joint_poses(route, max_turn_rad=math.pi / 8.0)
    joints = np.cumsum([0.0] + [piece.length_m for piece in route.segments()])
    assert all(np.min(np.abs(s - j)) < 1e-9 for j in joints)
    np.testing.assert_allclose(poses[:, :3], route.position(s), atol=1e-9)
    np.testing.assert_allclose(np.cos(poses[:, 3]), np.cos(route.yaw(s)), atol=1e-12)
    turns = np.abs(np.angle(np.exp(1j * np.diff(poses[:, 3]))))
    assert turns.max() <= math.pi / 8.0 + 1e-12
    assert (np.diff(s) > 0.0).all()
    with pytest.raises(ValueError, match="max_turn_rad = 4.0"):
        joint_poses(route, max_turn_rad=4.0)


# ----------------------------------------------------------------------------- timed route as a reference

def test_a_timed_route_is_a_reference_trajectory():
    """p(t) = route(V (t − τ)) at the altitude, v = V t̂, a = V² dt̂/ds (V²/ρ towards the centre on
    an arc); still at the start before departure, straight on along the end tangent after arrival."""
    route = dubins_path((0.0, 0.0, 0.0), (0.0, 200.0, math.pi), 100.0)  # one left half-turn about (0, 100)
    assert route.word[0] == "L"
    timed = TimedRoute(route, airspeed_mps=20.0, delay_s=5.0, altitude_m=150.0)
    before = timed.sample(1.0)
    np.testing.assert_allclose(before.position_m, [0.0, 0.0, 150.0], atol=1e-12)
    assert not before.velocity_mps.any()
    middle = timed.sample(5.0 + 0.5 * route.length_m / 20.0)
    np.testing.assert_allclose(middle.position_m, [100.0, 100.0, 150.0], atol=1e-9)
    np.testing.assert_allclose(middle.velocity_mps, [0.0, 20.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(middle.acceleration_mps2, [-20.0**2 / 100.0, 0.0, 0.0], rtol=1e-6, atol=1e-9)
    after = timed.sample(5.0 + route.length_m / 20.0 + 2.0)
    np.testing.assert_allclose(after.position_m, [-40.0, 200.0, 150.0], atol=1e-9)
    np.testing.assert_allclose(after.velocity_mps, [-20.0, 0.0, 0.0], atol=1e-9)


# ----------------------------------------------------------------------------- no departure delays

def test_without_delays_a_conflict_takes_an_intermediate_point_or_is_a_clear_error():
    """Two aircraft meeting head on: with delays allowed the second may wait; without, it goes
    round through an intermediate point, or the error says delays were not allowed."""
    radius = turn_radius_m(25.0, math.radians(30.0))
    first = TimedRoute(Line(np.zeros(3), np.array([1.0, 0.0, 0.0]), 2000.0), 25.0)
    replanner = Replanner(KeepOut(), radius)
    second = TimedRoute(replanner.plan((2000.0, 0.0, math.pi), (0.0, 0.0, math.pi)), 25.0)
    resolved = deconflict([first, second], 150.0, [None, replanner], DeconflictionSettings(delays=False))
    assert resolved[1].resolution == "intermediate point" and resolved[1].timed.delay_s == 0.0
    assert resolved[1].closest_m >= 150.0
    blocked = TimedRoute(replanner.plan((2000.0, 0.0, math.pi), (0.0, 0.0, math.pi)), 25.0)
    with pytest.raises(NoRouteError, match="departure delays are not allowed"):
        deconflict([first, blocked], 150.0, [None, replanner], DeconflictionSettings(delays=False, offsets=(0.01,)))
