"""A whole scenario planned: ranked routes sorted by suppression probability, each flyable and
clear, the flown ones deconflicted, the map drawn. Figures are checked by dense sampling."""
import math

import numpy as np
import pytest

from planner import (AircraftTask, AirDefenceZone, Cylinder, EWZone, FlightArea, NoRouteError, PlannerSettings,
                     PlanningProblem, draw_plan, plan_scenario, turn_radius_m)
from angles import wrap_angle

RADIUS_M = turn_radius_m(25.0, math.radians(30.0))  # ≈ 110 m
SAFETY_M = 30.0
SEPARATION_M = 100.0

# An air-defence wall across x = 1500 m with two gaps: a short one (y ≈ 330-670 m) held by an
# EW zone suppressing the link with p = 0.3 on entry, and a long way round (y > 1480 m) free of it.
WALL = (AirDefenceZone((1500.0, 100.0), 230.0), AirDefenceZone((1500.0, 900.0), 230.0),
        AirDefenceZone((1500.0, 1250.0), 230.0))
JAMMER = EWZone((1500.0, 500.0), 250.0, 0.3)
OBSTACLE = Cylinder((800.0, 1300.0), 120.0)


def problem(**changes) -> PlanningProblem:
    fields = dict(
        aircraft=(AircraftTask("uav1", (100.0, 500.0, 0.0), (2900.0, 500.0, 0.0), 25.0, RADIUS_M, 100.0),
                  AircraftTask("uav2", (100.0, 900.0, 0.0), (2900.0, 300.0, 0.0), 25.0, RADIUS_M, 100.0)),
        area=FlightArea(0.0, 3000.0, 0.0, 2000.0, 100.0),
        settings=PlannerSettings(safety_radius_m=SAFETY_M, separation_m=SEPARATION_M),
        obstacles=(OBSTACLE,), air_defence=WALL, ew_zones=(JAMMER,))
    fields.update(changes)
    return PlanningProblem(**fields)


@pytest.fixture(scope="module")
def plan():
    return plan_scenario(problem())


def sampled(route, step_m: float = 1.0) -> np.ndarray:
    return route.position(route.arc_lengths(step_m))[:, :2]


def test_ranked_routes_are_sorted_by_suppression_and_each_is_flyable(plan):
    probabilities = set()
    for aircraft in plan.aircraft:
        ranked = aircraft.ranked
        assert len(ranked) >= 2
        keys = [(r.suppression_probability, r.length_m) for r in ranked]
        assert keys == sorted(keys)
        for r in ranked:
            route = r.route
            assert np.allclose(route.start_m[:2], aircraft.task.start[:2]) and np.allclose(route.end_m[:2], aircraft.task.goal[:2], atol=1e-9)
            assert abs(wrap_angle(float(route.yaw(route.length_m)) - aircraft.task.goal[2])) < 1e-9
            assert r.max_curvature_per_m <= 1.0 / RADIUS_M * (1.0 + 1e-12)
            points = sampled(route)
            # Clear of the obstacle by more than the safety radius, never inside an air-defence zone.
            assert np.min(np.linalg.norm(points - OBSTACLE.centre_m, axis=1)) - OBSTACLE.radius_m > SAFETY_M - 0.5
            for zone in WALL:
                assert np.all(np.linalg.norm(points - zone.centre_m, axis=1) > zone.radius_m - 0.5)
            # The suppression figure, recomputed: p = 0.3 if the route enters the jammer's zone at all.
            entered = np.any(np.linalg.norm(points - JAMMER.centre_m, axis=1) < JAMMER.radius_m)
            assert r.suppression_probability == pytest.approx(0.3 if entered else 0.0, abs=1e-12)
            probabilities.add(round(r.suppression_probability, 9))
    # Both ways through the wall appear: the free one ranked before the jammed one.
    assert probabilities == {0.0, 0.3}
    assert all(aircraft.ranked[0].suppression_probability == 0.0 for aircraft in plan.aircraft)


def test_flown_routes_keep_their_separation(plan):
    first, second = (a.timed for a in plan.aircraft)
    t = np.arange(max(first.departure_s, second.departure_s), min(first.arrival_s, second.arrival_s), 0.01)
    closest = np.nanmin(np.linalg.norm(first.position_at(t) - second.position_at(t), axis=1))
    assert closest >= SEPARATION_M
    assert plan.min_separation_m >= SEPARATION_M
    poses = plan.aircraft[0].reference_poses(10.0)
    assert poses.shape[1] == 4 and np.all(poses[:, 2] == 100.0)


def test_the_zone_model_and_the_table(plan):
    assert plan.components_n == 1
    assert set(plan.clusters.classes) == {"no-fly", "impaired", "free"}
    rows = plan.table()
    assert len(rows) == sum(len(a.ranked) for a in plan.aircraft)
    assert sum(row["flown"] for row in rows) == 2
    assert set(rows[0]) == {"aircraft", "rank", "flown", "length_m", "max_curvature_per_m", "suppression_probability",
                            "clearance_m", "air_defence_clearance_m"}
    assert all(row["clearance_m"] > SAFETY_M and row["air_defence_clearance_m"] > 0.0 for row in rows)


def test_the_map_is_written(plan, tmp_path):
    path = draw_plan(plan, tmp_path / "plan.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_a_goal_ringed_by_air_defence_is_a_clear_error():
    ring = tuple(AirDefenceZone((2500.0 + 400.0 * math.cos(a), 500.0 + 400.0 * math.sin(a)), 180.0)
                 for a in np.linspace(0.0, 2.0 * math.pi, 12, endpoint=False))
    with pytest.raises(NoRouteError, match="strongly connected components"):
        plan_scenario(problem(air_defence=ring, aircraft=(AircraftTask("uav1", (100.0, 500.0, 0.0), (2500.0, 500.0, 0.0), 25.0, RADIUS_M),)))


def test_bad_problems_are_refused():
    task = AircraftTask("uav1", (100.0, 500.0, 0.0), (2900.0, 500.0, 0.0), 25.0, RADIUS_M)
    with pytest.raises(ValueError, match="each id once"):
        problem(aircraft=(task, task))
    with pytest.raises(ValueError, match="outside the flight area"):
        problem(aircraft=(AircraftTask("uav1", (-100.0, 500.0, 0.0), (2900.0, 500.0, 0.0), 25.0, RADIUS_M),))
    with pytest.raises(ValueError, match="turn_radius_m"):
        AircraftTask("uav1", (0, 0, 0), (1, 1, 0), 25.0, 0.0)
    with pytest.raises(ValueError, match="smoothing"):
        PlannerSettings(safety_radius_m=1.0, separation_m=1.0, smoothing="spline")


@pytest.mark.parametrize("smoothing, alternatives", [("ph", "corridors"), ("dubins", "yen")])
def test_ph_smoothing_and_yen_alternatives_also_give_flyable_routes(smoothing, alternatives):
    settings = PlannerSettings(safety_radius_m=SAFETY_M, separation_m=SEPARATION_M, smoothing=smoothing,
                               alternatives=alternatives, routes_per_aircraft=2, candidate_paths=4)
    plan = plan_scenario(problem(settings=settings, aircraft=problem().aircraft[:1]))
    legs = [type(leg).__name__ for r in plan.aircraft[0].ranked for leg in r.route.legs]
    if smoothing == "ph":
        assert "PHQuintic" in legs
    for r in plan.aircraft[0].ranked:
        assert r.max_curvature_per_m < 1.0 / RADIUS_M * (1.0 + 1e-12)
        points = sampled(r.route)
        assert np.min(np.linalg.norm(points - OBSTACLE.centre_m, axis=1)) - OBSTACLE.radius_m > SAFETY_M - 0.5
        for zone in WALL:
            assert np.all(np.linalg.norm(points - zone.centre_m, axis=1) > zone.radius_m - 0.5)
        assert abs(wrap_angle(float(r.route.yaw(r.route.length_m)) - 0.0)) < 1e-9
