"""A recording read back: its facts, its scenario (resolved again from the attachment with the
run's own overrides), and what the analysis needs of its messages, in one pass. Topics are
named as documented (`/uavK/state`): a run under a namespace or with remapped topics lists the
names it used in its facts (`topic_names`), and they are mapped back.

Everything downstream is computed from the MCAP alone: the recorder's counts are what crossed
the wire, the aircraft's last diagnostics are their own counters.
"""
from __future__ import annotations

import json
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from uav_sim_node.recording import RecordingError, mcap_path_of, read_attachment, read_metadata
from uav_sim_node.scenario import Scenario, parse, resolve
from uav_sim_node.scenario_upgrade import is_first_layout, upgrade
from uav_sim_node.wire import seconds_of, world_velocity


@dataclass
class AircraftTrack:
    """One aircraft's recorded states as lists (ENU, SI): stamps, positions, world-frame velocities."""

    stamps_s: list = field(default_factory=list)
    positions_m: list = field(default_factory=list)
    velocities_mps: list = field(default_factory=list)


@dataclass
class CommandTrack:
    """One aircraft's recorded plant commands (`/uavK/cmd`): stamps and the three numbers."""

    stamps_s: list = field(default_factory=list)
    values: list = field(default_factory=list)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(stamps, values (n, 3)) sorted by stamp."""
        t = np.asarray(self.stamps_s, float)
        order = np.argsort(t, kind="stable")
        return t[order], np.asarray(self.values, float).reshape(-1, 3)[order]


@dataclass
class Recording:
    """What `read_recording` returns: the run's facts and scenario, per-topic message counts,
    state tracks, commands and broadcast stamps per aircraft, and the last value of every
    diagnostics status."""

    path: Path
    facts: dict[str, str]
    result: dict[str, str]
    scenario: Scenario
    counts: Counter
    tracks: dict[str, AircraftTrack]
    broadcast_stamps: dict[str, list]
    diagnostics: dict[str, dict[str, str]]
    commands: dict[str, CommandTrack] = field(default_factory=dict)

    @property
    def ids(self) -> tuple[str, ...]:
        return self.scenario.ids


def read_recording(run) -> Recording:
    facts = read_metadata(run)
    run_facts = facts.get("uavswarm", {})
    if "aircraft" not in run_facts or "duration_s" not in run_facts:
        raise RecordingError(f"{mcap_path_of(run)}: not a uavswarm recording (no 'uavswarm' metadata record)")
    scenario = recorded_scenario(run, run_facts)
    counts: Counter[str] = Counter()
    tracks: dict[str, AircraftTrack] = defaultdict(AircraftTrack)
    broadcast_stamps: dict[str, list] = defaultdict(list)
    commands: dict[str, CommandTrack] = defaultdict(CommandTrack)
    diagnostics: dict[str, dict[str, str]] = {}
    documented = {name: topic for topic, name in json.loads(run_facts.get("topic_names", "{}")).items()}
    for recorded, msg in _decoded(run):
        topic = documented.get(recorded, recorded)
        counts[topic] += 1
        aircraft, leaf = aircraft_topic(topic)
        if leaf == "state":
            p = msg.pose.pose.position
            track = tracks[aircraft]
            track.stamps_s.append(seconds_of(msg.header.stamp))
            track.positions_m.append((p.x, p.y, p.z))
            track.velocities_mps.append(tuple(float(v) for v in world_velocity(msg)))
        elif leaf == "broadcast":
            broadcast_stamps[aircraft].append(seconds_of(msg.header.stamp))
        elif leaf == "cmd":
            command = commands[aircraft]
            command.stamps_s.append(seconds_of(msg.header.stamp))
            command.values.append((msg.vector.x, msg.vector.y, msg.vector.z))
        elif leaf == "diagnostics":
            for status in msg.status:
                diagnostics[status.name] = {kv.key: kv.value for kv in status.values}
    return Recording(mcap_path_of(run), run_facts, facts.get("uavswarm.result", {}), scenario, counts, dict(tracks),
                     dict(broadcast_stamps), diagnostics, dict(commands))


def recorded_scenario(run, run_facts: dict[str, str]) -> Scenario:
    """The scenario of the run, as its processes resolved it (roster size, duration, overrides); a
    recording of the first scenario layout is read in the current one (`scenario_upgrade`)."""
    ids = [a for a in run_facts.get("aircraft", "").split(",") if a]
    text = read_attachment(run, "scenario.yaml").decode()
    raw = parse(text)
    if is_first_layout(raw):
        text = yaml.safe_dump(upgrade(raw), sort_keys=False)
    return resolve(text, aircraft=len(ids), duration_s=float(run_facts["duration_s"]),
                   trigger=run_facts.get("trigger"), avoidance=run_facts.get("avoidance"), observer=run_facts.get("observer"))


def aircraft_topic(topic: str) -> tuple[str | None, str | None]:
    """'/uav3/state' → ('uav3', 'state'); (None, None) for a topic that is not an aircraft's."""
    parts = topic.split("/")
    if len(parts) != 3 or not parts[1].startswith("uav"):
        return None, None
    return parts[1], parts[2]


def _decoded(run) -> Iterator[tuple[str, object]]:
    with open(mcap_path_of(run), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, decoded in reader.iter_decoded_messages(log_time_order=True):
            yield channel.topic, decoded


def track_arrays(track: AircraftTrack) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(stamps, positions, velocities) as arrays sorted by stamp, repeated stamps dropped."""
    t = np.asarray(track.stamps_s, float)
    order = np.argsort(t, kind="stable")
    keep = np.concatenate([[True], np.diff(stamp_keys(t[order])) > 0]) if len(t) else np.zeros(0, bool)
    order = order[keep]
    return t[order], np.asarray(track.positions_m, float).reshape(-1, 3)[order], np.asarray(track.velocities_mps, float).reshape(-1, 3)[order]


def stamp_keys(stamps_s) -> np.ndarray:
    """Integer microseconds: stamps as exact keys for matching samples across aircraft."""
    return np.round(np.asarray(stamps_s, float) * 1e6).astype(np.int64)
