"""Re-planning around obstacles and air-defence zones: every route it returns keeps clear,
and "no route" is a clear error reached in bounded time."""
import math
import time

import numpy as np
import pytest
from matplotlib.path import Path as MplPath
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import (AirDefenceZone, Cylinder, KeepOut, NoRouteError, Polygon, Replanner, ReplanSettings, dubins_path,
                     replan)
from angles import wrap_angle

RADIUS_M = 40.0
SAFETY_M = 15.0
START, GOAL = (0.0, 0.0, 0.0), (2000.0, 0.0, 0.0)


def sampled_positions(route, step_m: float = 1.0) -> np.ndarray:
    return route.position(route.arc_lengths(step_m))[:, :2]


def check_flyable_and_clear(route, obstacles, zones, polygons=()):
    """What the issue asks of a re-planned route, measured independently of the planner's own
    clearance code: by dense sampling (1 m: a sample is within 0.5 m of every point)."""
    assert np.allclose(route.start_m[:2], START[:2]) and np.allclose(route.end_m[:2], GOAL[:2], atol=1e-9)
    assert abs(wrap_angle(float(route.yaw(route.length_m)) - GOAL[2])) < 1e-9
    assert route.max_curvature_per_m <= 1.0 / RADIUS_M * (1.0 + 1e-12)
    points = sampled_positions(route)
    for obstacle in obstacles:
        distance = np.linalg.norm(points - obstacle.centre_m, axis=1) - obstacle.radius_m
        assert distance.min() > SAFETY_M - 0.5
    for zone in zones:
        assert np.all(np.linalg.norm(points - zone.centre_m, axis=1) > zone.radius_m - 0.5)
    for polygon in polygons:
        assert polygon_distances_m(polygon, points).min() > SAFETY_M - 0.5
    # and exactly, by the planner's own measure: every clearance exceeds what is required
    keep_out = KeepOut.around([*obstacles, *polygons], SAFETY_M, [z.footprint for z in zones])
    assert len(keep_out) == 0 or np.all(keep_out.clear(keep_out.clearances_m(route)))


def polygon_distances_m(polygon, points: np.ndarray) -> np.ndarray:
    """Distance of each point to `polygon` (0 inside), by matplotlib's point-in-polygon test and the
    distance to each edge: independent of the planner's polygon code."""
    vertices = np.asarray(polygon.vertices_m)
    a, b = vertices, np.roll(vertices, -1, axis=0)
    edge = b - a
    along = np.clip(np.einsum("pek,ek->pe", points[:, None, :] - a, edge) / np.sum(edge * edge, axis=1), 0.0, 1.0)
    nearest = a + along[..., None] * edge
    distances = np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1)
    return np.where(MplPath(vertices).contains_points(points), 0.0, distances)


def rectangle(centre, half_length_m: float, half_width_m: float, angle_rad: float) -> Polygon:
    u = np.array([math.cos(angle_rad), math.sin(angle_rad)])
    v = np.array([-u[1], u[0]])
    corners = [np.asarray(centre) + i * half_length_m * u + j * half_width_m * v for i, j in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
    return Polygon(tuple(tuple(map(float, c)) for c in corners))


def clear_of_ends(centre, radius_m) -> bool:
    return all(math.dist(centre, end[:2]) > radius_m + SAFETY_M + 2 * RADIUS_M for end in (START, GOAL))


field = st.lists(st.tuples(st.floats(150.0, 1850.0), st.floats(-400.0, 400.0), st.floats(20.0, 120.0)), min_size=1, max_size=12)


rectangles = st.lists(st.tuples(st.floats(150.0, 1850.0), st.floats(-400.0, 400.0), st.floats(10.0, 100.0),
                                 st.floats(10.0, 60.0), st.floats(0.0, math.pi)), max_size=3)


@settings(max_examples=25, deadline=None)
@given(field, st.lists(st.tuples(st.floats(300.0, 1700.0), st.floats(-500.0, 500.0), st.floats(40.0, 150.0)), max_size=2),
       rectangles)
def test_replanned_routes_clear_every_obstacle_and_never_enter_air_defence(obstacle_specs, zone_specs, rectangle_specs):
    obstacles = [Cylinder((x, y), r) for x, y, r in obstacle_specs if clear_of_ends((x, y), r)]
    zones = [AirDefenceZone((x, y), r) for x, y, r in zone_specs if clear_of_ends((x, y), r)]
    polygons = [rectangle((x, y), a, b, angle) for x, y, a, b, angle in rectangle_specs if clear_of_ends((x, y), math.hypot(a, b))]
    keep_out = KeepOut.around([*obstacles, *polygons], SAFETY_M, [z.footprint for z in zones])
    try:
        route = replan(START, GOAL, RADIUS_M, keep_out)
    except NoRouteError:
        return  # a field may leave no way through; what is returned must be clear, and is below
    check_flyable_and_clear(route, obstacles, zones, polygons)


def test_a_route_is_found_around_footprints_too_close_to_pass_between():
    """Found by a random field: between x = 180 and 470 m cylinders and an air-defence zone
    overlap (their keep-outs touch) from y = −420 to +400 m, so every point beside the first
    obstacle hit falls inside a neighbour; the route goes around the whole group (the field is
    open north of y = 400 m)."""
    obstacles = [Cylinder(c, r) for c, r in (((635.7, 240.8), 37.1), ((1455.3, -204.9), 69.5), ((179.9, -351.0), 55.8),
                                             ((370.7, 81.5), 103.2), ((590.7, -282.8), 66.9), ((1629.2, -357.7), 75.5),
                                             ((698.2, 264.4), 58.7), ((972.0, -82.3), 95.5), ((332.0, 292.4), 88.9),
                                             ((1113.4, 195.2), 88.6), ((313.2, -239.2), 97.2), ((390.7, -332.2), 59.9))]
    zones = [AirDefenceZone((466.7, -154.5), 148.7), AirDefenceZone((1445.1, 191.8), 117.2)]
    route = replan(START, GOAL, RADIUS_M, KeepOut.around(obstacles, SAFETY_M, [z.footprint for z in zones]))
    check_flyable_and_clear(route, obstacles, zones)


def test_a_blocked_word_is_replanned_by_a_curvature_change_first():
    """An obstacle beside the final left turn of the shortest path (LSL, about (600, 60)) is
    cleared by turning right instead (LSR, about (600, 140)): no intermediate point needed."""
    goal = (600.0, 100.0, math.pi)
    obstacle = Cylinder((660.0, 40.0), 10.0)
    keep_out = KeepOut.around([obstacle], SAFETY_M)
    shortest = dubins_path(START, goal, RADIUS_M)
    assert shortest.word == "LSL" and keep_out.first_violation(shortest) == 0
    route = replan(START, goal, RADIUS_M, keep_out)
    assert len(route.legs) == 1 and route.word != "LSL" and len(keep_out.violations(route)) == 0


def test_an_obstacle_on_the_straight_is_passed_through_an_intermediate_point():
    obstacle = Cylinder((1000.0, 0.0), 150.0)
    keep_out = KeepOut.around([obstacle], SAFETY_M)
    assert keep_out.first_violation(dubins_path(START, GOAL, RADIUS_M)) == 0
    route = replan(START, GOAL, RADIUS_M, keep_out)
    assert len(route.waypoints) >= 3  # Fig. 3: the route passes an intermediate point
    check_flyable_and_clear(route, [obstacle], [])


def test_polygons_are_kept_clear_too():
    wall = Polygon(((900.0, -300.0), (1100.0, -300.0), (1100.0, 300.0), (900.0, 300.0)))
    route = replan(START, GOAL, RADIUS_M, KeepOut.around([wall], SAFETY_M))
    points = sampled_positions(route)
    inside_x = (points[:, 0] > 900.0 - SAFETY_M) & (points[:, 0] < 1100.0 + SAFETY_M)
    assert np.all(np.abs(points[inside_x, 1]) > 300.0)


def test_a_goal_inside_an_obstacle_is_a_clear_error():
    with pytest.raises(NoRouteError, match="goal"):
        replan(START, GOAL, RADIUS_M, KeepOut.around([Cylinder((2000.0, 10.0), 30.0)], SAFETY_M))


def test_an_enclosed_goal_ends_in_a_clear_error_within_the_search_limit():
    """A ring of cylinders around the goal with no gap: the search must stop and say so."""
    ring = [Cylinder((2000.0 + 300.0 * math.cos(a), 300.0 * math.sin(a)), 60.0) for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)]
    settings_ = ReplanSettings(max_expansions=60)
    began = time.perf_counter()
    with pytest.raises(NoRouteError, match="expansions"):
        Replanner(KeepOut.around(ring, SAFETY_M), RADIUS_M, settings_).plan(START, GOAL)
    assert time.perf_counter() - began < 60.0  # bounded: not a timing target, a guard against no end


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="radius_factors"):
        ReplanSettings(radius_factors=(0.5,))
    with pytest.raises(ValueError, match="radius_m"):
        Replanner(KeepOut(), 0.0)
