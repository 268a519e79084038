"""Numbers out of a recording: what crossed the wire, how close aircraft came, how well they tracked.

Everything here is computed from the MCAP alone (its messages, its `uavswarm` metadata and its
scenario attachment): broadcast counts are what the recorder received over DDS, and they are
checked against the aircraft's own counters (their last `/uavK/diagnostics`), so a difference
shows up as lost or extra messages.
"""
from __future__ import annotations

import itertools
import json
import math
from collections import Counter, defaultdict
from dataclasses import dataclass

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from .agent import slot_reference
from .recording import RecordingError, mcap_path_of, read_attachment, read_metadata
from .scenario import resolve


@dataclass
class AircraftTrack:
    stamps_s: list
    positions_m: list


def _decoded(run):
    with open(mcap_path_of(run), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            yield channel.topic, message, decoded


def _stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def load_run(run):
    """Topic counts, per-aircraft state tracks, broadcast stamps and last diagnostics."""
    counts: Counter[str] = Counter()
    tracks: dict[str, AircraftTrack] = defaultdict(lambda: AircraftTrack([], []))
    broadcast_stamps: dict[str, list] = defaultdict(list)
    diagnostics: dict[str, dict[str, str]] = {}
    for topic, _message, msg in _decoded(run):
        counts[topic] += 1
        parts = topic.split("/")
        if len(parts) != 3 or not parts[1].startswith("uav"):
            continue
        aircraft, leaf = parts[1], parts[2]
        if leaf == "state":
            p = msg.pose.pose.position
            tracks[aircraft].stamps_s.append(_stamp_s(msg))
            tracks[aircraft].positions_m.append((p.x, p.y, p.z))
        elif leaf == "broadcast":
            broadcast_stamps[aircraft].append(_stamp_s(msg))
        elif leaf == "diagnostics":
            for status in msg.status:
                diagnostics[status.name] = {kv.key: kv.value for kv in status.values}
    return counts, dict(tracks), dict(broadcast_stamps), diagnostics


def separation(tracks: dict[str, AircraftTrack], safety_distance_m: float) -> dict:
    """Minimum pairwise distance over the stamps all aircraft share, and the pairs that came
    closer than the safety distance (each pair counted once, with the first time)."""
    ids = sorted(tracks, key=lambda a: int(a[3:]))
    by_stamp = [dict(zip(np.round(np.asarray(tracks[a].stamps_s) * 1e6).astype(np.int64), tracks[a].positions_m)) for a in ids]
    common = sorted(set.intersection(*(set(s) for s in by_stamp))) if by_stamp else []
    best = (math.inf, None, None)
    collisions = {}
    for stamp in common:
        points = [np.asarray(s[stamp]) for s in by_stamp]
        for (i, a), (j, b) in itertools.combinations(enumerate(ids), 2):
            d = float(np.linalg.norm(points[i] - points[j]))
            if d < best[0]:
                best = (d, f"{a}-{b}", stamp * 1e-6)
            if d < safety_distance_m and f"{a}-{b}" not in collisions:
                collisions[f"{a}-{b}"] = stamp * 1e-6
    return {"min_separation_m": best[0], "min_separation_pair": best[1], "min_separation_t_s": best[2],
            "collisions": len(collisions), "collision_pairs": collisions, "samples": len(common)}


def tracking_errors(scenario, tracks: dict[str, AircraftTrack]) -> dict[str, dict]:
    out = {}
    for spec in scenario.aircraft:
        track = tracks.get(spec.id)
        if not track or not track.stamps_s:
            continue
        reference = slot_reference(scenario, spec)
        errors = np.array([np.linalg.norm(np.asarray(p) - reference.sample(t).position_m) for t, p in zip(track.stamps_s, track.positions_m)])
        out[spec.id] = {"tracking_rms_m": float(np.sqrt(np.mean(errors**2))), "tracking_final_m": float(errors[-1])}
    return out


def inter_event(stamps: list) -> dict:
    gaps = np.diff(np.asarray(stamps))
    if gaps.size == 0:
        return {"inter_event_min_s": None, "inter_event_median_s": None}
    return {"inter_event_min_s": float(gaps.min()), "inter_event_median_s": float(np.median(gaps))}


def run_stats(run, with_events: bool = False) -> dict:
    """`with_events`: also the broadcast stamps per aircraft, under "events" (for plots)."""
    facts = read_metadata(run)
    run_facts = facts.get("uavswarm", {})
    if "aircraft" not in run_facts or "duration_s" not in run_facts:
        raise RecordingError(f"{mcap_path_of(run)}: not a uavswarm recording (no 'uavswarm' metadata record)")
    result = facts.get("uavswarm.result", {})
    ids = [a for a in run_facts.get("aircraft", "").split(",") if a]
    scenario = resolve(read_attachment(run, "scenario.yaml").decode(), aircraft=len(ids), duration_s=float(run_facts["duration_s"]),
                       trigger=run_facts.get("trigger"))
    counts, tracks, broadcast_stamps, diagnostics = load_run(run)
    duration = scenario.duration_s
    tracking = tracking_errors(scenario, tracks)
    aircraft = {}
    for a in ids:
        recorded = counts.get(f"/{a}/broadcast", 0)
        comm = diagnostics.get(f"{a}/event_comm", {})
        timing = diagnostics.get(f"{a}/timing", {})
        sent = int(comm["events"]) if "events" in comm else None
        aircraft[a] = {
            "broadcasts": recorded,
            "broadcasts_sent": sent,
            "broadcasts_lost": None if sent is None else sent - recorded,
            "broadcast_rate_hz": recorded / duration,
            **inter_event(broadcast_stamps.get(a, [])),
            "states": counts.get(f"/{a}/state", 0),
            "rejected": sum(int(comm.get(k, 0)) for k in ("rejected_unknown_sender", "rejected_invalid", "rejected_stale")),
            "deadline_misses": int(timing["deadline_misses"]) if "deadline_misses" in timing else None,
            **{key: float(timing[key]) if key in timing else None for key in ("lateness_p50_s", "lateness_p99_s", "max_lateness_s", "cpu_s")},
            **tracking.get(a, {}),
        }
    for a in ids:
        received = diagnostics.get(f"{a}/event_comm", {}).get("received")
        expected = sum(aircraft[s]["broadcasts_sent"] or 0 for s, _ in scenario.communication.in_edges[a])
        aircraft[a]["neighbour_broadcasts_received"] = None if received is None else int(received)
        aircraft[a]["neighbour_broadcasts_expected"] = expected
        aircraft[a]["delivery_ratio"] = None if received is None or expected == 0 else int(received) / expected
    infrastructure = {t: n for t, n in counts.items() if t in ("/lockstep/tick", "/swarm/start")}
    return {
        "run": str(mcap_path_of(run)),
        "scenario": run_facts.get("scenario"),
        "mode": run_facts.get("mode"),
        "trigger": scenario.communication.policy,
        "aircraft_count": len(ids),
        "steps": scenario.final_step,
        "duration_s": duration,
        "wall_time_s": float(result["wall_time_s"]) if "wall_time_s" in result else None,
        "real_time_factor": float(result["real_time_factor"]) if "real_time_factor" in result else None,
        "interrupted": result.get("interrupted") == "true",
        "safety_distance_m": scenario.safety_distance_m,
        "broadcasts_total": sum(a["broadcasts"] for a in aircraft.values()),
        "broadcasts_if_periodic": len(ids) * scenario.final_step,
        "delivery_ratio": _delivery(aircraft),
        "infrastructure_messages": sum(infrastructure.values()),
        **separation(tracks, scenario.safety_distance_m),
        "aircraft": aircraft,
        "topics": dict(sorted(counts.items())),
        **({"events": broadcast_stamps} if with_events else {}),
    }


def _delivery(aircraft: dict) -> float | None:
    """Neighbour broadcasts received over those sent to them, swarm-wide (from the nodes' counters)."""
    counted = [v for v in aircraft.values() if v["neighbour_broadcasts_received"] is not None]
    expected = sum(v["neighbour_broadcasts_expected"] for v in counted)
    return sum(v["neighbour_broadcasts_received"] for v in counted) / expected if expected else None


def _reduction(s: dict) -> str:
    periodic = s["broadcasts_if_periodic"]
    return f"{100.0 * (1.0 - s['broadcasts_total'] / periodic):.1f} % fewer" if periodic else "-"


def _fmt(value, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def format_stats(s: dict) -> str:
    lines = [
        f"run           {s['run']}",
        f"scenario      {s['scenario']}  ({s['mode']}, {s['trigger']} trigger, {s['aircraft_count']} aircraft, {s['steps']} steps, "
        f"{s['duration_s']:g} s simulated)",
        f"wall time     {_fmt(s['wall_time_s'], '.2f')} s   real-time factor {_fmt(s['real_time_factor'], '.2f')}"
        + ("   (interrupted)" if s["interrupted"] else ""),
        f"separation    min {s['min_separation_m']:.2f} m ({s['min_separation_pair']} at t = {_fmt(s['min_separation_t_s'], '.2f')} s); "
        f"safety distance {s['safety_distance_m']:g} m; collisions {s['collisions']}",
        f"messages      broadcasts {s['broadcasts_total']} ({_reduction(s)} against {s['broadcasts_if_periodic']} if sent every step), "
        f"infrastructure {s['infrastructure_messages']} (ticks, start), "
        f"neighbour delivery {_fmt(s['delivery_ratio'] and 100 * s['delivery_ratio'], '.2f')} %",
        "",
        f"{'aircraft':<9}{'bcasts':>8}{'sent':>8}{'lost':>6}{'rate Hz':>9}{'iet min s':>11}{'iet med s':>11}{'track rms m':>13}{'final m':>9}{'misses':>8}",
    ]
    for a, v in s["aircraft"].items():
        lines.append(f"{a:<9}{v['broadcasts']:>8}{_fmt(v['broadcasts_sent'], 'd'):>8}{_fmt(v['broadcasts_lost'], 'd'):>6}"
                     f"{v['broadcast_rate_hz']:>9.2f}{_fmt(v['inter_event_min_s'], '.3f'):>11}{_fmt(v['inter_event_median_s'], '.3f'):>11}"
                     f"{_fmt(v.get('tracking_rms_m'), '.2f'):>13}{_fmt(v.get('tracking_final_m'), '.2f'):>9}{_fmt(v['deadline_misses'], 'd'):>8}")
    return "\n".join(lines)


def finite_or_none(value):
    """JSON has no inf or nan: they become null (json.dumps would write the non-standard Infinity)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    return value


def to_json(s: dict) -> str:
    return json.dumps(finite_or_none(s), indent=2, allow_nan=False)
