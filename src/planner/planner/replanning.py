"""Re-planning a Dubins route around what it must keep clear of (paper 002, Fig. 2-3, eq. 21).

When a route breaks eq. (21) — it passes closer to an obstacle than the safety radius, or enters
an air-defence zone — the paper re-plans it "either by changing the curvature between two points
... or ... using the intermediate point". Both are done here, in that order, leg by leg:

1. curvature change: the other Dubins words between the same poses (the paper's "two trajectory
   avoidance options ... for each obstacle": passing it on one side or the other) and the words
   at larger turn radii (`ReplanSettings.radius_factors` × R; never tighter than R), shortest
   first; the first that is clear replaces the leg;
2. intermediate point: if none is clear, waypoints are generated beside the first footprint the
   leg violates — on both sides of the leg, at several distances from it, heading along the leg
   (Fig. 3: "the intermediate points are generated" for each intersection) — and the route is
   re-planned through each, both new legs again by 1 and 2.

The candidates form a best-first search on route length, a leg counted at its shortest path
until its curvature change has been tried (which happens only for candidates that come up). It
stops at the first route that is clear everywhere, and raises `NoRouteError` when the start or goal itself is too close to a
footprint, when a plan would need more than `max_waypoints` intermediate points, or after
`max_expansions` expansions: the search always ends.
"""
from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass

import numpy as np

from .dubins import DubinsPath, dubins_path, normalised, word_parameters
from .errors import NoRouteError
from .obstacles import KeepOut
from .route import Chain, Route

Pose2 = tuple[float, float, float]


@dataclass(frozen=True)
class ReplanSettings:
    """Limits and choices of the re-planning search.

    radius_factors: turn radii tried for a curvature change, as multiples of the minimum R (≥ 1).
    waypoint_offsets: distances of intermediate points from a footprint's bounding circle, as
      multiples of (safety allowance + R): far enough that a Dubins path can turn onto the
      tangent heading there without cutting back into it.
    max_waypoints: the most intermediate points one route may have.
    max_expansions: the most search nodes expanded before giving up.
    """

    radius_factors: tuple[float, ...] = (1.0, 1.5, 2.0)
    waypoint_offsets: tuple[float, ...] = (1.0, 2.0, 3.5)
    max_waypoints: int = 6
    max_expansions: int = 300

    def __post_init__(self):
        if not self.radius_factors or min(self.radius_factors) < 1.0:
            raise ValueError(f"radius_factors = {self.radius_factors}: expected factors ≥ 1 (never tighter than R)")
        if not self.waypoint_offsets or min(self.waypoint_offsets) <= 0.0:
            raise ValueError(f"waypoint_offsets = {self.waypoint_offsets}: expected positive factors")
        for name in ("max_waypoints", "max_expansions"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} = {getattr(self, name)}: expected at least 1")


def start_pose(route: Route) -> Pose2:
    x, y, _ = route.start_m
    return float(x), float(y), float(route.yaw(0.0))


def end_pose(route: Route) -> Pose2:
    x, y, _ = route.end_m
    return float(x), float(y), float(route.yaw(route.length_m))


class WaypointRoute(Chain):
    """Planar legs (Dubins paths or PH quintics) joined at waypoints with a common heading:
    `waypoints` are the poses (x, y, yaw) the legs join at, start and goal included."""

    def __init__(self, legs):
        self.legs = tuple(legs)
        self.waypoints = (start_pose(self.legs[0]),) + tuple(end_pose(leg) for leg in self.legs)
        super().__init__(self.legs, planar=True)

    @property
    def word(self) -> str:
        """The legs' Dubins words ("PH" for a PH leg), space-separated."""
        return " ".join(getattr(leg, "word", "PH") for leg in self.legs)

    def __repr__(self) -> str:
        return f"WaypointRoute({self.word}, {self.length_m:.3f} m, {len(self.legs) - 1} intermediate points)"


@dataclass
class _Leg:
    path: DubinsPath
    blocking: int | None  # footprint index `path` violates first, None if clear
    final: bool  # the curvature change has been tried: `path` is the best this pose pair gets


class Replanner:
    """Finds a clear Dubins route at turn radius ≥ `radius_m` around the footprints of `keep_out`."""

    def __init__(self, keep_out: KeepOut, radius_m: float, settings: ReplanSettings = ReplanSettings()):
        if not (radius_m > 0.0 and math.isfinite(radius_m)):
            raise ValueError(f"radius_m = {radius_m}: expected a finite turn radius > 0 (m)")
        self.keep_out, self.radius_m, self.settings = keep_out, radius_m, settings
        self._legs: dict[tuple[Pose2, Pose2], _Leg] = {}

    def leg(self, start: Pose2, goal: Pose2) -> _Leg:
        """The leg between two poses as far as it has been worked out: first the shortest Dubins
        path and what it hits; after `change_curvature`, the shortest clear candidate if any."""
        key = (start, goal)
        if key not in self._legs:
            path = dubins_path(start, goal, self.radius_m)
            blocking = self.keep_out.first_violation(path)
            self._legs[key] = _Leg(path, blocking, blocking is None)
        return self._legs[key]

    def change_curvature(self, start: Pose2, goal: Pose2) -> _Leg:
        """The shortest clear path among every word at every radius factor (step 1 of the module
        docstring), else the shortest path and what it hits; the leg is final after this."""
        # Ranked by length from their parameters; a path is built only when it is checked.
        candidates = sorted((factor * sum(parameters), factor, word, parameters)
                            for factor in self.settings.radius_factors
                            for word, parameters in word_parameters(*normalised(start, goal, factor * self.radius_m)).items())
        leg = self.leg(start, goal)
        for _, factor, word, parameters in candidates:
            path = DubinsPath(start, goal, factor * self.radius_m, word, parameters)
            if self.keep_out.first_violation(path) is None:
                leg = _Leg(path, None, True)
                break
        self._legs[(start, goal)] = _Leg(leg.path, leg.blocking, True)
        return self._legs[(start, goal)]

    def _check_end(self, name: str, pose: Pose2) -> None:
        clearance = self.keep_out.point_clearances_m(pose)
        if not np.all(self.keep_out.clear(clearance)):
            k = int(np.argmin(clearance - self.keep_out.required_m))
            raise NoRouteError(f"the {name} ({pose[0]:.1f}, {pose[1]:.1f}) is {clearance[k]:.1f} m from keep-out "
                               f"footprint {k}, which requires more than {self.keep_out.required_m[k]:.1f} m: no route "
                               f"can leave or reach it")

    def blocking_group(self, index: int) -> np.ndarray:
        """The footprints no route can pass between, starting from footprint `index`: linked when
        the gap between their bounding circles is less than both clearances plus a turn diameter
        2R (room to turn into the gap and out of it). Indices, `index` first."""
        centres = np.array([f.bounding_centre_m for f in self.keep_out.footprints])
        reach = np.array([f.bounding_radius_m for f in self.keep_out.footprints]) + self.keep_out.required_m
        group, frontier = [index], [index]
        while frontier:
            k = frontier.pop()
            gaps = np.linalg.norm(centres - centres[k], axis=1) - reach - reach[k]
            linked = [int(j) for j in np.flatnonzero(gaps < 2.0 * self.radius_m) if j not in group]
            group += linked
            frontier += linked
        return np.array(group)

    def intermediate_points(self, leg: _Leg) -> list[Pose2]:
        """Poses beside the footprint `leg` hits, on both sides of the leg, heading along it (Fig. 3);
        if every one of them falls inside a neighbour, poses beside the whole group of footprints
        too close to pass between (`blocking_group`): else the search would end there with no
        route where one exists around the group. Only then, so that the search (and its time) is
        unchanged wherever the poses beside the first footprint do."""
        start, goal = leg.path.start_pose, leg.path.goal_pose
        chord = np.array([goal[0] - start[0], goal[1] - start[1]])
        heading = math.atan2(chord[1], chord[0]) if np.any(chord != 0.0) else start[2]
        points = self._points_beside((leg.blocking,), heading)
        if not points:
            group = self.blocking_group(leg.blocking)
            points = self._points_beside(tuple(group), heading) if len(group) > 1 else []
        return points

    def _points_beside(self, members: tuple[int, ...], heading: float) -> list[Pose2]:
        """Clear poses heading `heading` on both sides of footprints `members` (the first is the one
        hit), beyond every member's bounding circle along the normal through the first's centre."""
        normal = np.array([-math.sin(heading), math.cos(heading)])
        centre = self.keep_out.footprints[members[0]].bounding_centre_m
        allowance_m = float(np.max(self.keep_out.required_m[list(members)])) + self.radius_m
        points = []
        for offset, side in itertools.product(self.settings.waypoint_offsets, (1.0, -1.0)):
            extent_m = max(side * float(normal @ (self.keep_out.footprints[k].bounding_centre_m - centre))
                           + self.keep_out.footprints[k].bounding_radius_m for k in members)
            position = centre + side * normal * (extent_m + offset * allowance_m)
            pose = (float(position[0]), float(position[1]), heading)
            if np.all(self.keep_out.clear(self.keep_out.point_clearances_m(pose))):
                points.append(pose)
        return points

    def plan(self, start: Pose2, goal: Pose2, via: tuple[Pose2, ...] = ()) -> WaypointRoute:
        """The shortest clear route the search finds from `start` through the poses `via` to `goal`."""
        start, goal = tuple(map(float, start)), tuple(map(float, goal))
        via = tuple(tuple(map(float, pose)) for pose in via)
        for name, pose in (("start", start), ("goal", goal)) + tuple((f"via point {k}", p) for k, p in enumerate(via)):
            self._check_end(name, pose)
        counter = itertools.count()
        initial = (start,) + via + (goal,)
        frontier = [(self._length(initial), next(counter), initial)]
        seen = {initial}
        expansions = 0
        while frontier:
            _, _, poses = heapq.heappop(frontier)
            legs = [self.leg(a, b) for a, b in zip(poses, poses[1:])]
            blocked = next((k for k, leg in enumerate(legs) if leg.blocking is not None), None)
            if blocked is None:
                return WaypointRoute([leg.path for leg in legs])
            if not legs[blocked].final:
                # Curvature change first, only for candidates that come up: re-queued at the new length.
                self.change_curvature(poses[blocked], poses[blocked + 1])
                heapq.heappush(frontier, (self._length(poses), next(counter), poses))
                continue
            expansions += 1
            if expansions > self.settings.max_expansions:
                break
            if len(poses) - 2 - len(via) >= self.settings.max_waypoints:
                continue
            for point in self.intermediate_points(legs[blocked]):
                child = poses[:blocked + 1] + (point,) + poses[blocked + 1:]
                if child not in seen:
                    seen.add(child)
                    heapq.heappush(frontier, (self._length(child), next(counter), child))
        raise NoRouteError(f"no clear route from ({start[0]:.1f}, {start[1]:.1f}) to ({goal[0]:.1f}, {goal[1]:.1f}) at "
                           f"turn radius ≥ {self.radius_m:.1f} m: {min(expansions, self.settings.max_expansions)} "
                           f"expansions with up to {self.settings.max_waypoints} intermediate points left every "
                           f"candidate too close to a keep-out footprint")

    def _length(self, poses) -> float:
        return sum(self.leg(a, b).path.length_m for a, b in zip(poses, poses[1:]))


def replan(start: Pose2, goal: Pose2, radius_m: float, keep_out: KeepOut,
           settings: ReplanSettings = ReplanSettings()) -> WaypointRoute:
    """A route from `start` to `goal` (x_m, y_m, yaw_rad) at turn radius ≥ `radius_m` that keeps
    every footprint of `keep_out` at its required clearance; NoRouteError if the search finds none."""
    return Replanner(keep_out, radius_m, settings).plan(start, goal)
