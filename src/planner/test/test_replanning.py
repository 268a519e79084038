"""Re-planning around obstacles and air-defence zones: every route it returns keeps clear,
and "no route" is a clear error reached in bounded time."""
import math
import time

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou
import pytest
from matplotlib.path import Path as MplPath
from hypothesis import event, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from planner import (AirDefenceZone, Cylinder, KeepOut, NoRouteError, Polygon, Replanner, ReplanSettings, dubins_path,
                     replan)
from planner.route import Chain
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


# --- an oracle of existence, independent of the planner, for the fields where it gives up ----------

def keep_out_margins_m(points: np.ndarray, obstacles, zones, polygons) -> np.ndarray:
    """At each point (x, y), the least clearance from a footprint less the clearance it requires
    (> 0: the point is clear): discs by numpy, polygons by `polygon_distances_m`, not the planner's code."""
    margin = np.full(len(points), np.inf)
    for obstacle in obstacles:
        margin = np.minimum(margin, np.linalg.norm(points - obstacle.centre_m, axis=1) - obstacle.radius_m - SAFETY_M)
    for zone in zones:
        margin = np.minimum(margin, np.linalg.norm(points - zone.centre_m, axis=1) - zone.radius_m)
    for polygon in polygons:
        margin = np.minimum(margin, polygon_distances_m(polygon, points) - SAFETY_M)
    return margin


class KeepOutGrid:
    """`keep_out_margins_m` at the centres of square cells (`cell_m`) over the footprints and a
    margin round them (they lie within x 30-1970 m, |y| ≤ 650 m; beyond the grid the plane is
    free). Clearance is 1-Lipschitz, so within a cell the margin differs from the centre's by at
    most the half-diagonal."""

    def __init__(self, obstacles, zones, polygons, cell_m: float = 4.0):
        self.cell_m, self.half_diagonal_m = cell_m, cell_m / math.sqrt(2.0)
        self.x_m = np.arange(-200.0, 2200.0 + cell_m, cell_m)
        self.y_m = np.arange(-900.0, 900.0 + cell_m, cell_m)
        x, y = np.meshgrid(self.x_m, self.y_m, indexing="ij")
        self.margin_m = keep_out_margins_m(np.stack([x.ravel(), y.ravel()], axis=1), obstacles, zones, polygons).reshape(x.shape)

    def cell(self, x_m: float, y_m: float) -> tuple[int, int]:
        return (min(max(round((x_m - self.x_m[0]) / self.cell_m), 0), len(self.x_m) - 1),
                min(max(round((y_m - self.y_m[0]) / self.cell_m), 0), len(self.y_m) - 1))

    def no_route_even_for_a_point(self) -> bool:
        """Proof that no route exists: not even a point free of the turn-radius bound gets from
        start to goal. A cell is blocked only when its centre is deeper than the half-diagonal
        inside a keep-out (then every point of it is too close); a clear route crosses only
        unblocked cells, each to an 8-neighbour, so start and goal in different 8-connected
        components of the unblocked cells leave none."""
        components, _ = ndimage.label(self.margin_m > -self.half_diagonal_m, structure=np.ones((3, 3)))
        return components[self.cell(*START[:2])] != components[self.cell(*GOAL[:2])]


SAMPLING_BUDGET_CHECKS = 200_000  # validity checks; see sampling_planner_route


def sampling_planner_route(obstacles, zones, polygons, grid: KeepOutGrid) -> Chain | None:
    """Proof that a route exists: OMPL's RRT on its Dubins state space (turn radius R) finds poses
    with 2 m of margin more than a cell's half-diagonal at their cell's centre (so at least 2 m
    more than required where they are), connected by Dubins paths checked every 0.1 % of the
    space's extent (about 3.3 m, so every point between is within 1.65 m of a checked one, and
    clear); the chain of the planner's Dubins paths through those poses is then checked like a
    re-planned route (`check_flyable_and_clear`). None if the budget of validity checks ends
    first. OMPL seeds its generator once per process, so the draw differs from run to run: in 300
    runs on each known field RRT needed at most 28 000 checks, and each further 7 000 cut the share
    of runs needing them tenfold, so a budget of 200 000 misses a route there with odds near 1e-24."""
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    space = ob.DubinsStateSpace(RADIUS_M)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, -300.0), bounds.setHigh(0, 2300.0), bounds.setLow(1, -1000.0), bounds.setHigh(1, 1000.0)
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    checks = [0]
    required_margin_m = 2.0 + grid.half_diagonal_m

    def valid(state) -> bool:
        checks[0] += 1
        return bool(grid.margin_m[grid.cell(state.getX(), state.getY())] > required_margin_m)

    setup.setStateValidityChecker(valid)
    setup.getSpaceInformation().setStateValidityCheckingResolution(0.001)
    start, goal = space.allocState(), space.allocState()
    for state, pose in ((start, START), (goal, GOAL)):
        state.setXY(pose[0], pose[1])
        state.setYaw(pose[2])
    setup.setStartAndGoalStates(start, goal, 1e-9)
    setup.setPlanner(og.RRT(setup.getSpaceInformation()))
    setup.solve(ob.PlannerTerminationCondition(lambda: checks[0] >= SAMPLING_BUDGET_CHECKS))
    if not setup.haveExactSolutionPath():
        return None
    poses = [(s.getX(), s.getY(), s.getYaw()) for s in setup.getSolutionPath().getStates()]
    poses[0], poses[-1] = START, GOAL  # OMPL's copies of them, to the last bit
    route = Chain([dubins_path(a, b, RADIUS_M) for a, b in zip(poses, poses[1:])])
    check_flyable_and_clear(route, obstacles, zones, polygons)
    return route


def existence_of_a_route(obstacles, zones, polygons) -> str:
    """What the oracle knows of a field: "no route exists", "a route exists" or "undecided"."""
    grid = KeepOutGrid(obstacles, zones, polygons)
    if grid.no_route_even_for_a_point():
        return "no route exists"
    return "a route exists" if sampling_planner_route(obstacles, zones, polygons, grid) is not None else "undecided"


# --- random fields ----------------------------------------------------------------------------------

field = st.lists(st.tuples(st.floats(150.0, 1850.0), st.floats(-400.0, 400.0), st.floats(20.0, 120.0)), min_size=1, max_size=12)
zone_field = st.lists(st.tuples(st.floats(300.0, 1700.0), st.floats(-500.0, 500.0), st.floats(40.0, 150.0)), max_size=2)
rectangles = st.lists(st.tuples(st.floats(150.0, 1850.0), st.floats(-400.0, 400.0), st.floats(10.0, 100.0),
                                 st.floats(10.0, 60.0), st.floats(0.0, math.pi)), max_size=3)


def footprints_of(obstacle_specs, zone_specs, rectangle_specs):
    """Cylinders, zones and rectangles of the drawn specs, less those too near an end to turn past."""
    obstacles = [Cylinder((x, y), r) for x, y, r in obstacle_specs if clear_of_ends((x, y), r)]
    zones = [AirDefenceZone((x, y), r) for x, y, r in zone_specs if clear_of_ends((x, y), r)]
    polygons = [rectangle((x, y), a, b, angle) for x, y, a, b, angle in rectangle_specs if clear_of_ends((x, y), math.hypot(a, b))]
    return obstacles, zones, polygons


def dense_field(seed: int):
    """The strategies' densest field (12 cylinders, 2 zones, 3 rectangles), drawn from the same
    ranges by a seeded generator."""
    rng = np.random.default_rng(seed)
    obstacle_specs = [(rng.uniform(150.0, 1850.0), rng.uniform(-400.0, 400.0), rng.uniform(20.0, 120.0)) for _ in range(12)]
    zone_specs = [(rng.uniform(300.0, 1700.0), rng.uniform(-500.0, 500.0), rng.uniform(40.0, 150.0)) for _ in range(2)]
    rectangle_specs = [(rng.uniform(150.0, 1850.0), rng.uniform(-400.0, 400.0), rng.uniform(10.0, 100.0),
                        rng.uniform(10.0, 60.0), rng.uniform(0.0, math.pi)) for _ in range(3)]
    return footprints_of(obstacle_specs, zone_specs, rectangle_specs)


@settings(max_examples=25, deadline=None)
@given(field, zone_field, rectangles)
def test_replanned_routes_clear_every_obstacle_and_never_enter_air_defence(obstacle_specs, zone_specs, rectangle_specs):
    """Every route returned is clear. A give-up is counted (hypothesis's statistics) with what the
    oracle knows of the field; that the give-ups stay few is the sweep's assertion below."""
    obstacles, zones, polygons = footprints_of(obstacle_specs, zone_specs, rectangle_specs)
    keep_out = KeepOut.around([*obstacles, *polygons], SAFETY_M, [z.footprint for z in zones])
    try:
        route = replan(START, GOAL, RADIUS_M, keep_out)
    except NoRouteError as give_up:
        assert "expansions" in str(give_up)  # start and goal are clear, so only the search's limit may end it
        event(f"gave up: {existence_of_a_route(obstacles, zones, polygons)}")
        return
    event("route found")
    check_flyable_and_clear(route, obstacles, zones, polygons)


KNOWN_GIVE_UPS_WHERE_A_ROUTE_EXISTS = {121, 163}  # the bounded search's known limitation (issue 22): measured


def test_in_200_dense_fields_the_search_gives_up_only_where_it_is_known_to():
    """A deterministic sweep of the densest random fields. The search is bounded, not complete
    (README: "may say so where a route exists"), and today it gives up on 2 of these 200 fields,
    121 and 163, on both of which the oracle finds a route: a measured known limitation of the
    planner (issue 22), not a derived bound, asserted not to grow. Every other field must get a
    clear route (so a planner that always gave up fails at field 0), and each give-up must be a
    known field that the oracle proves solvable; a planner that comes to solve one still passes
    (and the set should then shrink)."""
    give_ups = set()
    for seed in range(200):
        obstacles, zones, polygons = dense_field(seed)
        keep_out = KeepOut.around([*obstacles, *polygons], SAFETY_M, [z.footprint for z in zones])
        try:
            route = replan(START, GOAL, RADIUS_M, keep_out)
        except NoRouteError:
            assert seed in KNOWN_GIVE_UPS_WHERE_A_ROUTE_EXISTS, f"a new give-up, on dense field {seed}"
            # the known ones are solvable: the limitation is the planner's, not the field's
            assert existence_of_a_route(obstacles, zones, polygons) == "a route exists"
            give_ups.add(seed)
            continue
        check_flyable_and_clear(route, obstacles, zones, polygons)
    assert give_ups <= KNOWN_GIVE_UPS_WHERE_A_ROUTE_EXISTS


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
