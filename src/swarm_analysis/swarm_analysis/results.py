"""The numbers of one run, typed: `run_stats(RUN) -> RunStats` with an `AircraftStats` per aircraft.

Broadcast counts are what the recorder received over DDS, checked against the aircraft's own
counters (their last `/uavK/diagnostics`), so a difference shows as lost or extra messages.
QP solves and fallbacks are the safety filter's counters from the last `uavK/guidance` status
(None when the recording has none). The flown paths and broadcast stamps ride along for plots
(`paths`, `events`) but are not part of the JSON.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .circular import CircularFlight, Paper000Stats, flight_of_recording, paper000_stats
from .metrics import AvoidanceMetrics, FlownPath, ObstacleMargins, avoidance_metrics, inter_event, separation, tracking_errors
from .reader import Recording, read_recording, track_arrays

INFRASTRUCTURE_TOPICS = ("/lockstep/tick", "/swarm/start")
REJECTION_KEYS = ("rejected_unknown_sender", "rejected_invalid", "rejected_stale")
"""The neighbour table's reasons; the message checks add `rejected_<reason>` of uav_sim_node.wire's BROADCAST_REJECTIONS."""
TIMING_KEYS = ("lateness_p50_s", "lateness_p99_s", "max_lateness_s", "cpu_s")


@dataclass
class AircraftStats:
    broadcasts: int  # recorded
    broadcasts_sent: Optional[int]  # the aircraft's own count
    broadcasts_lost: Optional[int]
    broadcast_rate_hz: float
    inter_event_min_s: Optional[float]
    inter_event_median_s: Optional[float]
    states: int
    rejected: int
    deadline_misses: Optional[int]
    lateness_p50_s: Optional[float]
    lateness_p99_s: Optional[float]
    max_lateness_s: Optional[float]
    cpu_s: Optional[float]
    tracking_rms_m: Optional[float]
    tracking_final_m: Optional[float]
    obstacle_clearance_m: Optional[float]
    obstacle_clearance_t_s: Optional[float]
    obstacle_min_safe_m: Optional[float]
    max_curvature_per_m: Optional[float]
    jerk_integral_m2ps5: Optional[float]
    avoidance_window_s: Optional[float]
    avoidance_deviation_max_m: Optional[float]
    avoidance_deviation_rms_m: Optional[float]
    avoidance_max_curvature_per_m: Optional[float]
    avoidance_jerk_integral_m2ps5: Optional[float]
    qp_solves: Optional[int]
    qp_fallbacks: Optional[int]
    neighbour_broadcasts_received: Optional[int] = None
    neighbour_broadcasts_expected: int = 0
    delivery_ratio: Optional[float] = None
    broadcasts_forced: Optional[int] = None  # of broadcasts_sent, those the barrier forced (cone_cbf), not the trigger


@dataclass
class ObstacleStats:
    center_m: list
    radius_m: float
    min_safe_m: Optional[float]
    potential_from_m: Optional[float]


@dataclass
class RunStats:
    run: str
    scenario: str
    mode: str
    trigger: str
    aircraft_count: int
    steps: int
    duration_s: float
    wall_time_s: Optional[float]
    real_time_factor: Optional[float]
    interrupted: bool
    safety_distance_m: float
    broadcasts_total: int
    broadcasts_if_periodic: int
    delivery_ratio: Optional[float]
    infrastructure_messages: int
    min_separation_m: float
    min_separation_pair: Optional[str]
    min_separation_t_s: Optional[float]
    collisions: int
    collision_pairs: dict
    samples: int
    formation: str
    avoidance: str
    observer: str
    obstacles: list[ObstacleStats]
    pair_potential_from_m: Optional[float]
    obstacle_violations: Optional[int]  # aircraft that came within r̲_io of an obstacle
    qp_solves_total: Optional[int]
    qp_fallbacks_total: Optional[int]
    aircraft: dict[str, AircraftStats]
    topics: dict[str, int]
    events: dict[str, list] = field(default_factory=dict, repr=False)  # broadcast stamps per aircraft (s)
    paths: dict[str, FlownPath] = field(default_factory=dict, repr=False)
    paper000: Optional[Paper000Stats] = None  # circular-formation runs: paper 000's metrics
    circular_flight: Optional[CircularFlight] = field(default=None, repr=False)  # what they come from, for plots

    def to_jsonable(self) -> dict:
        data = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in ("events", "paths", "circular_flight")}
        data["aircraft"] = {a: dataclasses.asdict(s) for a, s in self.aircraft.items()}
        data["obstacles"] = [dataclasses.asdict(o) for o in self.obstacles]
        data["paper000"] = None if self.paper000 is None else dataclasses.asdict(self.paper000)
        return finite_or_none(data)

    def to_json(self) -> str:
        return json.dumps(self.to_jsonable(), indent=2, allow_nan=False)

    def total(self, key: str):
        """The sum of a per-aircraft count; None when any aircraft lacks it."""
        values = [getattr(a, key) for a in self.aircraft.values()]
        return None if not values or any(v is None for v in values) else sum(values)


def run_stats(run) -> RunStats:
    recording = read_recording(run)
    scenario = recording.scenario
    paths = flown_paths(recording)
    obstacles = obstacle_margins(scenario)
    pair_reach = None if scenario.avoidance is None else scenario.avoidance.pair_reach_m
    avoided = {a: avoidance_metrics(a, paths, obstacles, pair_reach, scenario.step_s) for a in paths}
    aircraft = {a: aircraft_stats(recording, a, paths.get(a), avoided.get(a, AvoidanceMetrics())) for a in recording.ids}
    for a in recording.ids:
        _fill_delivery(recording, aircraft, a)
    swarm_separation = separation(paths, scenario.safety_distance_m)
    result = recording.result
    stats = RunStats(
        run=str(recording.path), scenario=recording.facts.get("scenario"), mode=recording.facts.get("mode"),
        trigger=scenario.communication.policy, aircraft_count=len(recording.ids), steps=scenario.final_step,
        duration_s=scenario.duration_s, wall_time_s=_float(result.get("wall_time_s")),
        real_time_factor=_float(result.get("real_time_factor")), interrupted=result.get("interrupted") == "true",
        safety_distance_m=scenario.safety_distance_m, broadcasts_total=sum(s.broadcasts for s in aircraft.values()),
        broadcasts_if_periodic=len(recording.ids) * scenario.final_step, delivery_ratio=_delivery(aircraft),
        infrastructure_messages=sum(n for t, n in recording.counts.items() if t in INFRASTRUCTURE_TOPICS),
        **dataclasses.asdict(swarm_separation),
        formation=scenario.formation.type, avoidance=scenario.avoidance_method, observer=scenario.observer_type,
        obstacles=[ObstacleStats([float(v) for v in o.center_m], o.radius_m, o.min_safe_m, o.potential_from_m) for o in obstacles],
        pair_potential_from_m=pair_reach,
        obstacle_violations=(sum(m.inside_obstacle_minimum for m in avoided.values()) if obstacles and pair_reach is not None else None),
        qp_solves_total=None, qp_fallbacks_total=None, aircraft=aircraft, topics=dict(sorted(recording.counts.items())),
        events=recording.broadcast_stamps, paths=paths)
    stats.qp_solves_total, stats.qp_fallbacks_total = stats.total("qp_solves"), stats.total("qp_fallbacks")
    if scenario.guidance.type == "circular_formation":
        stats.circular_flight = flight_of_recording(recording)
        stats.paper000 = paper000_stats(scenario, stats.circular_flight)
    return stats


def flown_paths(recording: Recording) -> dict[str, FlownPath]:
    out = {}
    for spec in recording.scenario.aircraft:
        track = recording.tracks.get(spec.id)
        if track is None or not track.stamps_s:
            continue
        t, positions, velocities = track_arrays(track)
        reference = recording.scenario.desired_trajectory(spec.id)
        desired = np.array([reference.sample(tk).position_m for tk in t]).reshape(-1, 3)
        out[spec.id] = FlownPath(t, positions, velocities, desired)
    return out


def obstacle_margins(scenario) -> list[ObstacleMargins]:
    a = scenario.avoidance
    return [ObstacleMargins(np.asarray(o.center_m, float), o.radius_m, None if a is None else a.obstacle_minimum_m(o.radius_m),
                            None if a is None else a.obstacle_reach_m(o.radius_m)) for o in scenario.obstacles]


def recorded_up_to(stamps_s, t_s: float) -> int:
    """How many of the recorded broadcasts (stamps in s) were sent by `t_s`. The sent count is the
    aircraft's counter in its last diagnostics (step k): what it sent after them (an aircraft that
    died before its last step) is on neither side of the difference."""
    return sum(1 for t in stamps_s if t <= t_s)


def aircraft_stats(recording: Recording, aircraft: str, path: Optional[FlownPath], avoided: AvoidanceMetrics) -> AircraftStats:
    comm = recording.diagnostics.get(f"{aircraft}/event_comm", {})
    timing = recording.diagnostics.get(f"{aircraft}/timing", {})
    guidance = recording.diagnostics.get(f"{aircraft}/guidance", {})
    recorded = recording.counts.get(f"/{aircraft}/broadcast", 0)
    sent = _int(comm.get("events"))
    counted_to_step = _int(timing.get("step"))
    lost = None if sent is None else sent - (recorded if counted_to_step is None else
                                             recorded_up_to(recording.broadcast_stamps.get(aircraft, []),
                                                            (counted_to_step + 0.5) * recording.scenario.step_s))
    iet_min, iet_median = inter_event(recording.broadcast_stamps.get(aircraft, []))
    rms, final = tracking_errors(path) if path is not None else (None, None)
    return AircraftStats(
        broadcasts=recorded, broadcasts_sent=sent, broadcasts_lost=lost,
        broadcast_rate_hz=recorded / recording.scenario.duration_s, inter_event_min_s=iet_min, inter_event_median_s=iet_median,
        states=recording.counts.get(f"/{aircraft}/state", 0), rejected=sum(int(v) for k, v in comm.items() if k.startswith("rejected_")),
        deadline_misses=_int(timing.get("deadline_misses")), **{k: _float(timing.get(k)) for k in TIMING_KEYS},
        tracking_rms_m=rms, tracking_final_m=final,
        **{k: v for k, v in dataclasses.asdict(avoided).items() if k != "inside_obstacle_minimum"},
        qp_solves=_int(guidance.get("qp_solves")), qp_fallbacks=_int(guidance.get("qp_fallbacks")),
        broadcasts_forced=_int(comm.get("forced_events")))


def _fill_delivery(recording: Recording, aircraft: dict[str, AircraftStats], receiver: str) -> None:
    received = _int(recording.diagnostics.get(f"{receiver}/event_comm", {}).get("received"))
    expected = sum(aircraft[s].broadcasts_sent or 0 for s, _ in recording.scenario.communication.in_edges[receiver])
    stats = aircraft[receiver]
    stats.neighbour_broadcasts_received, stats.neighbour_broadcasts_expected = received, expected
    stats.delivery_ratio = None if received is None or expected == 0 else received / expected


def _delivery(aircraft: dict[str, AircraftStats]) -> Optional[float]:
    """Neighbour broadcasts received over those sent to them, swarm-wide (from the nodes' counters)."""
    counted = [v for v in aircraft.values() if v.neighbour_broadcasts_received is not None]
    expected = sum(v.neighbour_broadcasts_expected for v in counted)
    return sum(v.neighbour_broadcasts_received for v in counted) / expected if expected else None


def _int(text) -> Optional[int]:
    try:
        return int(text)
    except (TypeError, ValueError):
        return None


def _float(text) -> Optional[float]:
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def finite_or_none(value):
    """JSON has no inf or nan: they become null (json.dumps would write the non-standard Infinity)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    return value
