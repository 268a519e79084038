"""Planning a whole scenario: ranked, flyable, deconflicted routes for every aircraft (paper 002).

`plan_scenario(problem)` is the pure function a `uavswarm plan` command or a planner node calls:

1. the zone grid, its threat clusters and the route graph with the no-fly clusters and the cells
   too close to an obstacle cut out, and its strongly connected components (`zone_graph`);
2. per aircraft, the least suppressed cell paths from the graph, one per corridor
   (`distinct_cell_paths`; or Yen's k shortest, `cell_paths`), each
   shortened by pulling the string between cell centres — a shortcut is taken only if it keeps
   clear of every footprint and is no more suppressed than the cells it skips — and rid of
   corners closer than 2R to a neighbour (which a Dubins path could only fly with a loop), then smoothed
   into a flyable route through the remaining corners: Dubins legs at the aircraft's turn radius,
   re-planned around obstacles and air-defence zones (`replanning`), optionally replaced by PH
   quintics tuned to the same curvature bound where those keep clear too. The distinct routes
   found are ranked by their exact suppression probability, then length;
3. in the order the aircraft are given, each flies its best route that can be deconflicted from
   the aircraft before it, by a departure delay or an intermediate point (`deconfliction`).

Routes are planar: each aircraft flies at its own `altitude_m` (the paper's group planning, eq.
22, is in (x, y, θ)); `AircraftPlan.reference_poses` gives the poses at that altitude.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import networkx as nx
import numpy as np

from .deconfliction import DeconflictionSettings, TimedRoute, closest_approach, deconflict_one, resolutions_tried
from .errors import NoRouteError
from .obstacles import Cylinder, KeepOut, Polygon
from .ph import tuned_ph_quintic
from .replanning import Replanner, ReplanSettings, WaypointRoute
from .route import joint_poses
from .threats import AirDefenceZone, EWZone, suppression_probability
from .zone_graph import (ClusterSettings, FlightArea, ZoneClusters, ZoneGrid, cell_paths, cluster_zones,
                         distinct_cell_paths, edge_suppression, path_suppression, route_graph, segment_keeps_clear)

Pose2 = tuple[float, float, float]
SMOOTHINGS = ("dubins", "ph")
ALTERNATIVES = ("corridors", "yen")


def _pose(name: str, pose) -> Pose2:
    values = tuple(float(v) for v in pose)
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{name} = {pose}: expected a finite pose (x_m, y_m, yaw_rad)")
    return values


@dataclass(frozen=True)
class AircraftTask:
    """One aircraft's task: fly from `start` to `goal` (x_m, y_m, yaw_rad; ENU) at `airspeed_mps`,
    turning no tighter than `turn_radius_m` (R = V²/(g tan φ_max), `dubins.turn_radius_m`), at `altitude_m`."""

    aircraft_id: str
    start: Pose2
    goal: Pose2
    airspeed_mps: float
    turn_radius_m: float
    altitude_m: float = 0.0

    def __post_init__(self):
        if not self.aircraft_id:
            raise ValueError("aircraft_id = '': expected a name such as 'uav1'")
        object.__setattr__(self, "start", _pose(f"{self.aircraft_id} start", self.start))
        object.__setattr__(self, "goal", _pose(f"{self.aircraft_id} goal", self.goal))
        for name in ("airspeed_mps", "turn_radius_m"):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"{self.aircraft_id} {name} = {value}: expected a finite value > 0")
        if not math.isfinite(self.altitude_m):
            raise ValueError(f"{self.aircraft_id} altitude_m = {self.altitude_m}: expected a finite altitude (m)")


@dataclass(frozen=True)
class PlannerSettings:
    """safety_radius_m: r_s of eq. (21), the clearance from every obstacle; separation_m: the
    distance aircraft keep from each other at equal times (eq. 23); zone_margin_m: the clearance
    from air-defence zones (0: just not entered); routes_per_aircraft: how many ranked routes to
    find; candidate_paths: the most graph paths drawn to find them; length_weight_per_m: the
    tie-break weight per metre added to the suppression weight of graph edges (1e-6: a km weighs
    as much as 0.1 % of suppression); smoothing: "dubins" or "ph" (PH legs where they fit);
    alternatives: how the candidate cell paths are drawn — "corridors" (`distinct_cell_paths`,
    the best path through each corridor, corridors 2R apart) or "yen" (`cell_paths`, Yen's k
    shortest simple paths: in a grid mostly variants of the best corridor)."""

    safety_radius_m: float
    separation_m: float
    zone_margin_m: float = 0.0
    routes_per_aircraft: int = 3
    candidate_paths: int = 12
    length_weight_per_m: float = 1e-6
    smoothing: str = "dubins"
    alternatives: str = "corridors"
    clustering: ClusterSettings = ClusterSettings()
    replanning: ReplanSettings = ReplanSettings()
    deconfliction: DeconflictionSettings = DeconflictionSettings()

    def __post_init__(self):
        for name in ("safety_radius_m", "zone_margin_m"):
            value = getattr(self, name)
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} = {value}: expected a finite distance ≥ 0 (m)")
        if not (self.separation_m > 0.0 and math.isfinite(self.separation_m)):
            raise ValueError(f"separation_m = {self.separation_m}: expected a finite distance > 0 (m)")
        if not 1 <= self.routes_per_aircraft <= self.candidate_paths:
            raise ValueError(f"routes_per_aircraft = {self.routes_per_aircraft}, candidate_paths = {self.candidate_paths}: "
                             "expected 1 ≤ routes_per_aircraft ≤ candidate_paths")
        if self.smoothing not in SMOOTHINGS:
            raise ValueError(f"smoothing = {self.smoothing!r}: expected one of {SMOOTHINGS}")
        if self.alternatives not in ALTERNATIVES:
            raise ValueError(f"alternatives = {self.alternatives!r}: expected one of {ALTERNATIVES}")


@dataclass(frozen=True)
class PlanningProblem:
    """Everything `plan_scenario` needs: the aircraft (in priority order), the flight area and its
    grid, the obstacles, the threat zones and the settings."""

    aircraft: tuple[AircraftTask, ...]
    area: FlightArea
    settings: PlannerSettings
    obstacles: tuple[Cylinder | Polygon, ...] = ()
    air_defence: tuple[AirDefenceZone, ...] = ()
    ew_zones: tuple[EWZone, ...] = ()

    def __post_init__(self):
        for name in ("aircraft", "obstacles", "air_defence", "ew_zones"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if not self.aircraft:
            raise ValueError("aircraft = (): expected at least one AircraftTask")
        ids = [a.aircraft_id for a in self.aircraft]
        if len(set(ids)) != len(ids):
            raise ValueError(f"aircraft ids {ids}: expected each id once")
        for task in self.aircraft:
            for name, pose in (("start", task.start), ("goal", task.goal)):
                if not self.area.contains(pose):
                    raise ValueError(f"{task.aircraft_id} {name} {pose[:2]} lies outside the flight area {self.area}")

    def keep_out(self) -> KeepOut:
        """Obstacles at the safety radius and air-defence zones at their margin."""
        return KeepOut.around(self.obstacles, self.settings.safety_radius_m,
                              [zone.footprint for zone in self.air_defence], self.settings.zone_margin_m)


@dataclass(frozen=True)
class RankedRoute:
    """A flyable route and its figures: length (m), max curvature (1/m), total suppression
    probability (exact, on the route; `graph_suppression` is the graph's estimate for its cell
    path), clearance from the obstacles and from the air-defence zones (m; inf if there are none),
    and the cell path it came from."""

    route: WaypointRoute
    length_m: float
    max_curvature_per_m: float
    suppression_probability: float
    clearance_m: float
    air_defence_clearance_m: float
    graph_suppression: float
    cells: tuple[int, ...]


def _evaluate(route: WaypointRoute, cells, graph_suppression: float, problem: PlanningProblem) -> RankedRoute:
    obstacles = KeepOut.around(problem.obstacles)
    zones = KeepOut.around(zones=[zone.footprint for zone in problem.air_defence])
    clearance = lambda keep_out: float(np.min(keep_out.clearances_m(route))) if len(keep_out) else math.inf
    return RankedRoute(route, route.length_m, route.max_curvature_per_m, suppression_probability(route, problem.ew_zones),
                       clearance(obstacles), clearance(zones), graph_suppression, tuple(int(c) for c in cells))


@dataclass(frozen=True)
class AircraftPlan:
    """One aircraft's ranked routes and the one it flies: `flown` (the best ranked route that could
    be deconflicted, ranked[flown_rank − 1], re-planned through an intermediate point if that was
    the resolution), departing `delay_s` late; `closest_m` its closest approach to the aircraft
    planned before it."""

    task: AircraftTask
    ranked: tuple[RankedRoute, ...]
    flown: RankedRoute
    flown_rank: int
    delay_s: float
    resolution: str
    closest_m: float

    @property
    def timed(self) -> TimedRoute:
        return TimedRoute(self.flown.route, self.task.airspeed_mps, self.delay_s, self.task.altitude_m)

    def route_poses(self, max_turn_rad: float = math.pi / 8.0) -> tuple[np.ndarray, np.ndarray]:
        """(times, poses) of the flown route for a path manager (`route.joint_poses`: every joint,
        arcs cut into pieces of at most `max_turn_rad`): poses (n, 4) x, y, z, yaw at `altitude_m`,
        times (n,) when the plan has the aircraft there (departure + s/V, s)."""
        s, poses = joint_poses(self.flown.route, max_turn_rad)
        poses[:, 2] += self.task.altitude_m
        return self.delay_s + s / self.task.airspeed_mps, poses

    def reference_poses(self, step_m: float) -> np.ndarray:
        """(n, 4) x, y, z, yaw of the flown route at `altitude_m`, at most `step_m` apart."""
        poses = self.flown.route.sample(step_m)
        return np.column_stack([poses[:, 0], poses[:, 1], np.full(len(poses), self.task.altitude_m), poses[:, 2]])


@dataclass(frozen=True)
class Plan:
    """The result of `plan_scenario`: per-aircraft plans and the zone model they came from."""

    problem: PlanningProblem
    aircraft: tuple[AircraftPlan, ...]
    grid: ZoneGrid
    clusters: ZoneClusters
    graph: nx.DiGraph
    components_n: int
    min_separation_m: float

    def table(self) -> list[dict]:
        """One row per ranked route: what a `plan` command prints."""
        return [{"aircraft": plan.task.aircraft_id, "rank": rank, "flown": rank == plan.flown_rank,
                 "length_m": ranked.length_m, "max_curvature_per_m": ranked.max_curvature_per_m,
                 "suppression_probability": ranked.suppression_probability, "clearance_m": ranked.clearance_m,
                 "air_defence_clearance_m": ranked.air_defence_clearance_m}
                for plan in self.aircraft for rank, ranked in enumerate(plan.ranked, start=1)]


def _lead_points(task: AircraftTask, keep_out: KeepOut) -> tuple[np.ndarray, np.ndarray]:
    """Where the polyline through the zone graph begins and ends: 2R straight ahead of the start
    and 2R short of the goal along its heading — so the Dubins legs leave and reach the poses
    without looping — or the poses themselves where that lead does not keep clear."""
    lead_m = 2.0 * task.turn_radius_m
    ends = []
    for pose, sign in ((task.start, 1.0), (task.goal, -1.0)):
        point = np.asarray(pose[:2]) + sign * lead_m * np.array([math.cos(pose[2]), math.sin(pose[2])])
        ends.append(point if segment_keeps_clear(keep_out, np.asarray(pose[:2]), point) else np.asarray(pose[:2], dtype=float))
    return ends[0], ends[1]


def _nearest_node(grid: ZoneGrid, graph: nx.DiGraph, point) -> int:
    nodes = np.fromiter(graph.nodes, dtype=int)
    if len(nodes) == 0:
        raise NoRouteError("the route graph is empty: every cell is cut out by air defence or obstacles")
    return int(nodes[np.argmin(np.linalg.norm(grid.centres_m[nodes] - np.asarray(point[:2]), axis=1))])


def pull_string(points: np.ndarray, keep_out: KeepOut, ew_zones) -> np.ndarray:
    """The corners left of a polyline after taking every shortcut from each kept corner to the
    farthest later one that keeps clear of `keep_out` and is no more suppressed than the stretch
    it replaces."""
    steps = edge_suppression(points[:-1], points[1:], ew_zones)
    along = np.concatenate([[0.0], np.cumsum(steps)])
    kept, i = [0], 0
    while i < len(points) - 1:
        j = len(points) - 1
        while j > i + 1:
            shortcut = edge_suppression(points[i:i + 1], points[j:j + 1], ew_zones)[0]
            if shortcut <= along[j] - along[i] + 1e-12 and segment_keeps_clear(keep_out, points[i], points[j]):
                break
            j -= 1
        kept.append(j)
        i = j
    return points[kept]


def drop_close_corners(corners: np.ndarray, spacing_m: float, keep_out: KeepOut) -> np.ndarray:
    """Interior corners closer than `spacing_m` to a neighbour removed where the segment between
    their neighbours keeps clear: a Dubins path cannot turn through corners closer than about
    2R without a loop."""
    corners = list(corners)
    k = 1
    while k < len(corners) - 1:
        close = min(np.linalg.norm(corners[k] - corners[k - 1]), np.linalg.norm(corners[k + 1] - corners[k])) < spacing_m
        if close and segment_keeps_clear(keep_out, corners[k - 1], corners[k + 1]):
            del corners[k]
            k = max(k - 1, 1)
        else:
            k += 1
    return np.array(corners)


def _distinct(points: np.ndarray) -> np.ndarray:
    """The points without repeats of the one before."""
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(points, axis=0)) > 1e-9, axis=1)
    return points[keep]


def _corner_poses(corners: np.ndarray) -> tuple[Pose2, ...]:
    """Interior corners with the heading that bisects the turn there."""
    poses = []
    for before, at, after in zip(corners, corners[1:], corners[2:]):
        incoming, outgoing = at - before, after - at
        direction = incoming / np.linalg.norm(incoming) + outgoing / np.linalg.norm(outgoing)
        if np.linalg.norm(direction) < 1e-9:  # a reversal: keep the incoming heading
            direction = incoming
        poses.append((float(at[0]), float(at[1]), math.atan2(direction[1], direction[0])))
    return tuple(poses)


def _with_ph_legs(route: WaypointRoute, keep_out: KeepOut, radius_m: float) -> WaypointRoute:
    """Each Dubins leg replaced by the shortest PH quintic with |κ| < 1/R between its end poses,
    where such a quintic exists and keeps clear of every footprint."""
    legs = []
    for leg, (a, b) in zip(route.legs, zip(route.waypoints, route.waypoints[1:])):
        try:
            curve = tuned_ph_quintic((a[0], a[1], 0.0), (math.cos(a[2]), math.sin(a[2]), 0.0), (b[0], b[1], 0.0),
                                     (math.cos(b[2]), math.sin(b[2]), 0.0), 1.0 / radius_m)
        except NoRouteError:
            legs.append(leg)
            continue
        legs.append(curve if len(keep_out.violations(curve)) == 0 else leg)
    return WaypointRoute(legs)


def rank_routes(task: AircraftTask, problem: PlanningProblem, grid: ZoneGrid, graph: nx.DiGraph) -> tuple[RankedRoute, ...]:
    """Up to `routes_per_aircraft` distinct flyable routes for `task`, least suppressed first."""
    settings = problem.settings
    keep_out = grid.keep_out
    replanner = Replanner(keep_out, task.turn_radius_m, settings.replanning)
    first, last = _lead_points(task, keep_out)
    start_cell, goal_cell = _nearest_node(grid, graph, first), _nearest_node(grid, graph, last)
    found: dict[tuple, RankedRoute] = {}
    if settings.alternatives == "corridors":
        paths = distinct_cell_paths(graph, grid, start_cell, goal_cell, 2.0 * task.turn_radius_m)
    else:
        paths = cell_paths(graph, start_cell, goal_cell)
    for cells in itertools.islice(paths, settings.candidate_paths):
        points = np.vstack([first, grid.centres_m[cells], last])
        pulled = drop_close_corners(pull_string(points, keep_out, problem.ew_zones), 2.0 * task.turn_radius_m, keep_out)
        corners = _distinct(np.vstack([task.start[:2], pulled, task.goal[:2]]))
        key = tuple(np.round(corners, 3).ravel())
        if key in found:
            continue
        try:
            route = replanner.plan(task.start, task.goal, _corner_poses(corners))
        except NoRouteError:
            continue
        if settings.smoothing == "ph":
            route = _with_ph_legs(route, keep_out, task.turn_radius_m)
        found[key] = _evaluate(route, cells, path_suppression(graph, cells), problem)
        if len(found) == settings.routes_per_aircraft:
            break
    if not found:
        raise NoRouteError(f"{task.aircraft_id}: none of the {settings.candidate_paths} least suppressed cell paths "
                           "could be smoothed into a flyable route clear of obstacles and air-defence zones")
    return tuple(sorted(found.values(), key=lambda r: (r.suppression_probability, r.length_m)))


def _flown(task: AircraftTask, ranked, fixed, problem: PlanningProblem, keep_out: KeepOut) -> AircraftPlan:
    """The first ranked route that can be kept clear of the aircraft already planned."""
    settings = problem.settings
    replanner = Replanner(keep_out, task.turn_radius_m, settings.replanning)
    for rank, candidate in enumerate(ranked, start=1):
        timed = TimedRoute(candidate.route, task.airspeed_mps, 0.0, task.altitude_m)
        result = deconflict_one(timed, fixed, settings.separation_m, replanner, settings.deconfliction)
        if result is not None:
            flown = candidate if result.timed.route is candidate.route else _evaluate(result.timed.route, candidate.cells,
                                                                                       candidate.graph_suppression, problem)
            return AircraftPlan(task, ranked, flown, rank, result.timed.delay_s, result.resolution, result.closest_m)
    raise NoRouteError(f"{task.aircraft_id}: none of its {len(ranked)} ranked routes can be kept {settings.separation_m} m "
                       f"from the aircraft planned before it: {resolutions_tried(settings.deconfliction)} clears the conflict")


def plan_scenario(problem: PlanningProblem) -> Plan:
    """Ranked, flyable, deconflicted routes for every aircraft of `problem` (see the module docstring)."""
    keep_out = problem.keep_out()
    grid = ZoneGrid(problem.area, problem.air_defence, problem.ew_zones, keep_out)
    clusters = cluster_zones(grid, problem.settings.clustering)
    graph = route_graph(grid, clusters, problem.settings.length_weight_per_m)
    components_n = nx.number_strongly_connected_components(graph)
    plans: list[AircraftPlan] = []
    for task in problem.aircraft:
        ranked = rank_routes(task, problem, grid, graph)
        plans.append(_flown(task, ranked, [p.timed for p in plans], problem, keep_out))
    separations = [closest_approach(a.timed, b.timed, problem.settings.deconfliction.resolution_m).distance_m
                   for a, b in itertools.combinations(plans, 2)]
    return Plan(problem, tuple(plans), grid, clusters, graph, components_n, min(separations, default=math.inf))
