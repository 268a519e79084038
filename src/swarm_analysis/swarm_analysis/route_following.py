"""`uavswarm flight RUN`: how a recorded paper-002 run followed its planned routes.

Per aircraft, from its recorded /uavK/state: the horizontal distance to what it was sent to fly —
its planned route, then on past the goal along the goal's heading (the run-out the guidance
appends) — exactly, to the route's lines and arcs, against the follower's derived cross-track
bound (`FollowingEnvelope.cross_track_bound_m`, see formation_guidance.path_following); the
altitude error (planar routes); the schedule error |p − p_d(t)| against the route timed at V;
the clearance from the obstacles (to beat the safety radius r_s) and from the air-defence zones
(to beat the zone margin); and the closest approach of every pair at equal times (to beat the
safety distance). With --plots: `flight.png` (the plan's map with the flown tracks) and
`cross_track.png` (the distance to the route over time, the bound dashed).

The plan is the recording's own scenario planned again: planning is deterministic, and the
recorded /uavK/reference messages are that plan (tests/test_paper002_e2e.py checks it).
"""
from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from formation_guidance.path_following import FollowingEnvelope
from planner import Chain, Cylinder, KeepOut, Line, draw_plan
from uav_sim_node.recording import RecordingError

from .reader import read_recording, track_arrays
from .tables import Column, render

POINT_RADIUS_M = 1e-9
"""Radius of the cylinder that stands for a recorded position when its distance is measured."""


def flown_geometry(scenario, aircraft_plan) -> Chain:
    """The planned route at its altitude, then the run-out along the goal's heading."""
    route = aircraft_plan.flown.route
    run_out = Line(route.end_m, route.tangent(route.length_m), aircraft_plan.task.airspeed_mps * scenario.duration_s)
    return Chain(route.parts + (run_out,), planar=True)


def distances_to(geometry, positions_m: np.ndarray) -> np.ndarray:
    """Exact horizontal distance of each position to `geometry`'s lines and arcs."""
    points = KeepOut([Cylinder(tuple(p[:2]), POINT_RADIUS_M) for p in positions_m], np.zeros(len(positions_m)))
    return points.clearances_m(geometry) + POINT_RADIUS_M


def following_envelope(scenario, aircraft_id: str) -> FollowingEnvelope:
    """The follower's envelope for the aircraft: its airspeed, turn radius, the step, its plant's course lag τ."""
    task = scenario.planner.aircraft[aircraft_id]
    model = scenario.spec(aircraft_id).model
    return FollowingEnvelope(task.airspeed_mps, scenario.step_s, task.turn_radius_m, model.tau_course_s, scenario.guidance.gains)


@dataclass(frozen=True)
class AircraftFlight:
    """One aircraft's recorded flight against its route (arrays per recorded state; m, s)."""

    aircraft_id: str
    stamps_s: np.ndarray
    positions_m: np.ndarray
    cross_track_m: np.ndarray
    bound_m: float
    altitude_error_m: float
    schedule_error_m: float
    obstacle_clearance_m: float
    air_defence_clearance_m: float


@dataclass(frozen=True)
class RouteFlight:
    """A run's flights, the pairs' closest approaches and the limits each figure must beat."""

    run: str
    plan: object  # planner.Plan
    aircraft: tuple[AircraftFlight, ...]
    closest_m: dict[str, float]  # "uav1-uav2" → closest approach at equal times
    safety_radius_m: float
    zone_margin_m: float
    safety_distance_m: float

    @property
    def safe_and_within_bounds(self) -> bool:
        return (all(a.cross_track_m.max() <= a.bound_m and a.obstacle_clearance_m > self.safety_radius_m
                    and a.air_defence_clearance_m > self.zone_margin_m for a in self.aircraft)
                and all(d > self.safety_distance_m for d in self.closest_m.values()))

    def figures(self) -> dict:
        return {"run": self.run, "safe_and_within_bounds": self.safe_and_within_bounds,
                "safety_radius_m": self.safety_radius_m, "zone_margin_m": self.zone_margin_m,
                "safety_distance_m": self.safety_distance_m, "closest_m": self.closest_m,
                "aircraft": {a.aircraft_id: {"max_cross_track_m": float(a.cross_track_m.max()), "bound_m": a.bound_m,
                                             "altitude_error_m": a.altitude_error_m, "schedule_error_m": a.schedule_error_m,
                                             "obstacle_clearance_m": a.obstacle_clearance_m,
                                             "air_defence_clearance_m": a.air_defence_clearance_m}
                             for a in self.aircraft}}


def aircraft_flight(scenario, aircraft_plan, stamps_s: np.ndarray, positions_m: np.ndarray) -> AircraftFlight:
    aircraft_id = aircraft_plan.task.aircraft_id
    problem = scenario.plan.problem
    obstacles = KeepOut.around(problem.obstacles)
    zones = KeepOut.around(zones=[z.footprint for z in problem.air_defence])
    schedule = [np.linalg.norm(p - aircraft_plan.timed.sample(t).position_m) for t, p in zip(stamps_s, positions_m)]
    return AircraftFlight(
        aircraft_id, stamps_s, positions_m, distances_to(flown_geometry(scenario, aircraft_plan), positions_m),
        following_envelope(scenario, aircraft_id).cross_track_bound_m,
        float(np.abs(positions_m[:, 2] - aircraft_plan.task.altitude_m).max()), float(max(schedule)),
        float(min(obstacles.point_clearances_m(p).min() for p in positions_m)) if len(obstacles) else float("inf"),
        float(min(zones.point_clearances_m(p).min() for p in positions_m)) if len(zones) else float("inf"))


def route_flight(run) -> RouteFlight:
    """The flights of recording `run` (a run directory or .mcap) against its scenario's plan."""
    recording = read_recording(run)
    scenario = recording.scenario
    if not scenario.flies_routes:
        raise RecordingError(f"{recording.path}: scenario {scenario.name!r} flies no planned routes "
                         f"(formation {scenario.formation.type!r}): expected a planner: section")
    flights = []
    for aircraft_plan in scenario.plan.aircraft:
        aircraft_id = aircraft_plan.task.aircraft_id
        track = recording.tracks.get(aircraft_id)
        if track is None or not track.stamps_s:
            raise RecordingError(f"{recording.path}: no /{aircraft_id}/state recorded: expected the aircraft's flight")
        stamps_s, positions_m, _ = track_arrays(track)
        flights.append(aircraft_flight(scenario, aircraft_plan, stamps_s, positions_m))
    closest = {}
    for a, b in itertools.combinations(flights, 2):
        common, ia, ib = np.intersect1d(np.round(a.stamps_s * 1e9), np.round(b.stamps_s * 1e9), return_indices=True)
        closest[f"{a.aircraft_id}-{b.aircraft_id}"] = float(np.linalg.norm(a.positions_m[ia] - b.positions_m[ib], axis=1).min())
    return RouteFlight(str(recording.path), scenario.plan, tuple(flights), closest, scenario.planner.safety_radius_m,
                       scenario.planner.zone_margin_m, scenario.safety_distance_m)


FLIGHT_COLUMNS = (
    Column("aircraft", lambda a: a.aircraft_id, width=10, left=True),
    Column("max cross-track m", lambda a: float(a.cross_track_m.max()), ".3f", 19),
    Column("bound m", lambda a: a.bound_m, ".3f", 10),
    Column("altitude err m", lambda a: a.altitude_error_m, ".2e", 16),
    Column("|p - p_d(t)| m", lambda a: a.schedule_error_m, ".3f", 16),
    Column("obstacle clearance m", lambda a: a.obstacle_clearance_m, ".1f", 22),
    Column("AD clearance m", lambda a: a.air_defence_clearance_m, ".1f", 16),
)


def format_flight(flight: RouteFlight) -> str:
    lines = render(FLIGHT_COLUMNS, flight.aircraft)
    lines += [f"closest approach {pair}: {d:.2f} m" for pair, d in flight.closest_m.items()]
    lines.append(f"limits: cross-track ≤ bound, obstacle clearance > r_s = {flight.safety_radius_m:g} m, AD clearance > "
                 f"{flight.zone_margin_m:g} m, pairs > {flight.safety_distance_m:g} m: "
                 f"{'all met' if flight.safe_and_within_bounds else 'NOT MET'}")
    return "\n".join(lines)


def flight_json(flight: RouteFlight) -> str:
    return json.dumps(flight.figures(), indent=2)


def plot_flight(flight: RouteFlight, out_dir) -> list[Path]:
    """`flight.png` (the map with the flown tracks, black dashed) and `cross_track.png`."""
    from .plots import output_dir, pyplot, save

    out_dir = output_dir(out_dir)
    written = [draw_plan(flight.plan, out_dir / "flight.png", tracks={a.aircraft_id: a.positions_m for a in flight.aircraft},
                         title=f"{Path(flight.run).name}: planned routes and flown tracks")]
    plt = pyplot()
    fig, axes = plt.subplots(len(flight.aircraft), 1, figsize=(10, 2.6 * len(flight.aircraft)), sharex=True, squeeze=False)
    for ax, a in zip(axes[:, 0], flight.aircraft):
        ax.plot(a.stamps_s, a.cross_track_m, lw=0.8, label="distance to the route")
        ax.axhline(a.bound_m, color="k", ls="--", lw=0.8, label=f"derived bound {a.bound_m:.2f} m")
        ax.set_ylabel(f"{a.aircraft_id} (m)")
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("t (s)")
    axes[0, 0].set_title("cross-track error: horizontal distance to the planned route and its run-out")
    fig.tight_layout()
    written.append(save(fig, out_dir / "cross_track.png"))
    return written
