"""Deconfliction of several aircraft's routes in time (paper 002 eq. 22-23, Fig. 2-3).

Eq. (22) plans each aircraft i = 1 … n_UAV through its points j = 2 … n_p with |κ_i| < κ_max;
eq. (23) adds the constraints Ш_safety and Ш_length (the symbols are garbled in the OCR): read
here as the safety distance between aircraft at equal times and the length of the routes.

Each route is flown at its aircraft's airspeed from its departure time (0 plus any delay), so
aircraft i is at route_i(V_i (t − τ_i)) while airborne. Before departure and after arrival an
aircraft is not in the shared airspace (it has not entered it yet, or has left it) and takes no
part. Two aircraft are in conflict when, both airborne, they come closer than the separation.

Separation is checked at times spaced so that the two aircraft move at most `resolution_m`
relative to each other between samples; the true closest approach is then at least the sampled
one less resolution_m / 2, and that lower bound is what must reach the separation.

Conflicts are resolved in priority order (the order the aircraft are given): each aircraft keeps
clear of those before it, the first flies its route unchanged. A conflicting route is re-planned
either by a departure delay or through an intermediate point beside where the conflict occurs
(Fig. 3's UAV2), whichever arrives sooner.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import NoRouteError
from .replanning import Replanner, WaypointRoute
from .route import Route


@dataclass(frozen=True)
class DeconflictionSettings:
    """delay_step_s / max_delay_s: the departure delays tried; resolution_m: see the module
    docstring; offsets: distances of intermediate points from the conflict, as multiples of
    (separation + turn radius); delays: whether a departure delay may resolve a conflict at all
    (not for aircraft that are airborne from the start: only an intermediate point then)."""

    delay_step_s: float = 2.0
    max_delay_s: float = 120.0
    resolution_m: float = 1.0
    offsets: tuple[float, ...] = (1.0, 2.0, 3.0)
    delays: bool = True

    def __post_init__(self):
        for name in ("delay_step_s", "max_delay_s", "resolution_m"):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} = {value}: expected a finite value > 0")
        if not self.offsets or min(self.offsets) <= 0.0:
            raise ValueError(f"offsets = {self.offsets}: expected positive factors")


@dataclass(frozen=True)
class TimedRoute:
    """A route flown at `airspeed_mps` from `delay_s`, at `altitude_m` added to the route's own z."""

    route: Route
    airspeed_mps: float
    delay_s: float = 0.0
    altitude_m: float = 0.0

    def __post_init__(self):
        if not (self.airspeed_mps > 0.0 and math.isfinite(self.airspeed_mps)):
            raise ValueError(f"airspeed_mps = {self.airspeed_mps}: expected a finite airspeed > 0 (m/s)")
        if not (self.delay_s >= 0.0 and math.isfinite(self.delay_s)):
            raise ValueError(f"delay_s = {self.delay_s}: expected a finite delay ≥ 0 (s)")

    @property
    def departure_s(self) -> float:
        return self.delay_s

    @property
    def arrival_s(self) -> float:
        return self.delay_s + self.route.length_m / self.airspeed_mps

    def position_at(self, t_s) -> np.ndarray:
        """ENU positions at times `t_s` (…, 3); NaN where the aircraft is not airborne."""
        t = np.asarray(t_s, dtype=float)
        s = self.airspeed_mps * (t - self.delay_s)
        # At the arrival time s may exceed the length by round-off: still airborne.
        airborne = (s >= 0.0) & (s <= self.route.length_m * (1.0 + 1e-12) + 1e-9)
        p = self.route.position(np.clip(s, 0.0, self.route.length_m)) + np.array([0.0, 0.0, self.altitude_m])
        return np.where(airborne[..., None], p, np.nan)

    def sample(self, t_s: float) -> RouteSample:
        """Where the plan has the aircraft at time `t_s`, as a reference trajectory (position,
        velocity, acceleration; ENU, SI): on the route at s = V (t − τ); at the start, still,
        before departure; after arrival straight on along the goal's tangent at V, which is what
        a path follower does past its last segment. The acceleration V² dT/ds is the central
        difference of the tangent over ±DERIVATIVE_STEP_M (exact on lines and arcs away from
        their joints, the mean of both sides at a joint, where the curvature jumps)."""
        length = self.route.length_m
        s = self.airspeed_mps * (t_s - self.delay_s)
        lift = np.array([0.0, 0.0, self.altitude_m])
        if s <= 0.0:
            return RouteSample(self.route.start_m + lift, np.zeros(3), np.zeros(3))
        if s >= length:
            tangent = self.route.tangent(length)
            return RouteSample(self.route.end_m + lift + (s - length) * tangent, self.airspeed_mps * tangent, np.zeros(3))
        h = min(DERIVATIVE_STEP_M, s, length - s)
        turning = (self.route.tangent(s + h) - self.route.tangent(s - h)) / (2.0 * h) if h > 0.0 else np.zeros(3)
        return RouteSample(self.route.position(s) + lift, self.airspeed_mps * self.route.tangent(s), self.airspeed_mps**2 * turning)


DERIVATIVE_STEP_M = 1e-3
"""Arc-length step of `TimedRoute.sample`'s acceleration (m)."""


@dataclass(frozen=True)
class RouteSample:
    """A timed route's reference sample: position (m), velocity (m/s) and acceleration (m/s²), ENU."""

    position_m: np.ndarray
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray


@dataclass(frozen=True)
class ClosestApproach:
    """Least sampled distance `distance_m` between two timed routes, at `time_s`; `bound_m` is the
    guaranteed lower bound of the true least distance (sampled − resolution/2)."""

    distance_m: float
    time_s: float
    bound_m: float


def closest_approach(a: TimedRoute, b: TimedRoute, resolution_m: float = 1.0) -> ClosestApproach:
    """Closest approach of two aircraft while both are airborne (inf if never at the same time)."""
    start, end = max(a.departure_s, b.departure_s), min(a.arrival_s, b.arrival_s)
    if start > end:
        return ClosestApproach(math.inf, math.nan, math.inf)
    step = resolution_m / (a.airspeed_mps + b.airspeed_mps)
    times = np.append(np.arange(start, end, step), end)
    distance = np.linalg.norm(a.position_at(times) - b.position_at(times), axis=1)
    k = int(np.nanargmin(distance))
    return ClosestApproach(float(distance[k]), float(times[k]), float(distance[k]) - resolution_m / 2.0)


@dataclass(frozen=True)
class Deconflicted:
    """One aircraft's flown route after deconfliction: `resolution` says how ("none", "delay",
    "intermediate point"), `closest_m` its closest approach to the aircraft before it."""

    timed: TimedRoute
    resolution: str
    closest_m: float = math.inf
    notes: tuple[str, ...] = field(default=())


def _closest_to(candidate: TimedRoute, fixed, resolution_m: float) -> ClosestApproach:
    approaches = [closest_approach(candidate, other, resolution_m) for other in fixed]
    return min(approaches, key=lambda c: c.bound_m, default=ClosestApproach(math.inf, math.nan, math.inf))


def _by_delay(timed: TimedRoute, fixed, separation_m: float, settings: DeconflictionSettings) -> TimedRoute | None:
    delays = np.arange(settings.delay_step_s, settings.max_delay_s + 1e-9, settings.delay_step_s)
    for delay in delays:
        candidate = TimedRoute(timed.route, timed.airspeed_mps, timed.delay_s + float(delay), timed.altitude_m)
        if _closest_to(candidate, fixed, settings.resolution_m).bound_m >= separation_m:
            return candidate
    return None


def _by_intermediate_point(timed: TimedRoute, conflict: ClosestApproach, fixed, separation_m: float,
                           replanner: Replanner, settings: DeconflictionSettings) -> TimedRoute | None:
    """Through a point beside the own position at the conflict, on the side away from the nearest
    other aircraft, inserted among the route's waypoints; the re-planned route keeps its keep-out."""
    route = timed.route
    if not isinstance(route, WaypointRoute):
        raise TypeError(f"deconfliction by intermediate point needs a WaypointRoute, got {type(route).__name__}")
    s_conflict = timed.airspeed_mps * (conflict.time_s - timed.delay_s)
    own = timed.position_at(conflict.time_s)
    others = [p for p in (other.position_at(conflict.time_s) for other in fixed) if np.all(np.isfinite(p))]
    nearest = min(others, key=lambda p: float(np.linalg.norm(p - own)))
    yaw = float(route.yaw(s_conflict))
    normal = np.array([-math.sin(yaw), math.cos(yaw)])
    side = -1.0 if np.dot(normal, nearest[:2] - own[:2]) > 0.0 else 1.0
    leg = min(int(np.searchsorted(np.cumsum([leg.length_m for leg in route.legs]), s_conflict)), len(route.legs) - 1)
    best = None
    for offset in settings.offsets:
        point = own[:2] + side * normal * offset * (separation_m + replanner.radius_m)
        via = route.waypoints[1:leg + 1] + ((float(point[0]), float(point[1]), yaw),) + route.waypoints[leg + 1:-1]
        try:
            rerouted = replanner.plan(route.waypoints[0], route.waypoints[-1], via)
        except NoRouteError:
            continue
        candidate = TimedRoute(rerouted, timed.airspeed_mps, timed.delay_s, timed.altitude_m)
        if _closest_to(candidate, fixed, settings.resolution_m).bound_m >= separation_m:
            if best is None or candidate.arrival_s < best.arrival_s:
                best = candidate
    return best


def deconflict_one(timed: TimedRoute, fixed, separation_m: float, replanner: Replanner,
                   settings: DeconflictionSettings = DeconflictionSettings()) -> Deconflicted | None:
    """`timed` kept `separation_m` from every route of `fixed`: unchanged, delayed or through an
    intermediate point, whichever arrives first; None if neither works within the settings."""
    conflict = _closest_to(timed, fixed, settings.resolution_m)
    if conflict.bound_m >= separation_m:
        return Deconflicted(timed, "none", conflict.distance_m)
    delayed = _by_delay(timed, fixed, separation_m, settings) if settings.delays else None
    options = [(c, name) for c, name in ((delayed, "delay"),
                                         (_by_intermediate_point(timed, conflict, fixed, separation_m, replanner, settings),
                                          "intermediate point")) if c is not None]
    if not options:
        return None
    chosen, name = min(options, key=lambda option: option[0].arrival_s)
    return Deconflicted(chosen, name, _closest_to(chosen, fixed, settings.resolution_m).distance_m,
                        (f"conflict at t = {conflict.time_s:.1f} s, {conflict.distance_m:.1f} m apart",))


def deconflict(timed_routes, separation_m: float, replanners, settings: DeconflictionSettings = DeconflictionSettings()
               ) -> list[Deconflicted]:
    """Deconflict routes in priority order (eq. 23's safety constraint); NoRouteError naming the
    aircraft that cannot be kept clear of those before it."""
    if not (separation_m > 0.0 and math.isfinite(separation_m)):
        raise ValueError(f"separation_m = {separation_m}: expected a finite separation > 0 (m)")
    done: list[Deconflicted] = []
    for k, (timed, replanner) in enumerate(zip(timed_routes, replanners)):
        result = deconflict_one(timed, [d.timed for d in done], separation_m, replanner, settings)
        if result is None:
            raise NoRouteError(f"route {k} cannot be kept {separation_m} m from the routes before it: {resolutions_tried(settings)} "
                               "clears the conflict")
        done.append(result)
    return done


def resolutions_tried(settings: DeconflictionSettings) -> str:
    """What was tried to resolve a conflict, for the error that none did."""
    return (f"no departure delay up to {settings.max_delay_s} s and no intermediate point" if settings.delays
            else "no intermediate point (departure delays are not allowed)")
