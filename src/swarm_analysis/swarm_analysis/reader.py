"""A recording read back: its facts, its scenario (resolved again from the attachment with the
run's own overrides), and what the analysis needs of its messages, in one pass. Topics are
named as documented (`/uavK/state`): a run under a namespace or with remapped topics lists the
names it used in its facts (`topic_names`), and they are mapped back.

Everything downstream is computed from the MCAP alone: the recorder's counts are what crossed
the wire, the aircraft's last diagnostics are their own counters.

The messages are read once (`mcap_messages`: the chunks through mcap's summary and record
parser, their Message records cut out with struct) with no message decoder: every topic is
counted, and only the aircraft topics the analysis reads (`DECODED_TYPES`) are decoded, straight
from their CDR bytes with `uav_sim_node.codec` (states, broadcasts and commands a topic at a time
as numpy arrays). Messages are taken in mcap's log-time order (`log_time_order=True`): ties in
file order. The numbers are those of mcap_ros2's decoder, bit for bit (test_reader checks it).
"""
from __future__ import annotations

import json
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from uav_sim_node import codec, codec_batch
from uav_sim_node.frames import rotation_from_quaternion
from uav_sim_node.recording import RecordingError, mcap_path_of, read_attachment, read_metadata
from uav_sim_node.scenario import Scenario, parse, resolve
from uav_sim_node.scenario_upgrade import is_first_layout, upgrade

from .mcap_messages import McapLayoutError, messages_in_log_time_order

DECODED_TYPES = {"state": codec.ODOMETRY, "broadcast": codec.ODOMETRY, "cmd": "geometry_msgs/msg/Vector3Stamped",
                 "diagnostics": "diagnostic_msgs/msg/DiagnosticArray"}
"""The aircraft topics the analysis decodes (`/uavK/<leaf>`), and the type each must have; every
other topic (ticks, clock, markers, routes, ...) is only counted."""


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
    documented = {name: topic for topic, name in json.loads(run_facts.get("topic_names", "{}")).items()}
    counts, payloads = _recorded_payloads(run, documented)
    tracks, broadcast_stamps, commands = {}, {}, {}
    for aircraft, messages in payloads["state"].items():
        stamps_s, positions_m, velocities_mps = _states(messages, f"/{aircraft}/state")
        tracks[aircraft] = AircraftTrack(stamps_s.tolist(), _rows(positions_m), _rows(velocities_mps))
    for aircraft, messages in payloads["broadcast"].items():
        broadcast_stamps[aircraft] = _joined(_batches(messages, codec_batch.decode_odometry_batch, f"/{aircraft}/broadcast"), "stamps_s").tolist()
    for aircraft, messages in payloads["cmd"].items():
        batches = _batches(messages, codec_batch.decode_vector3_stamped_batch, f"/{aircraft}/cmd")
        commands[aircraft] = CommandTrack(_joined(batches, "stamps_s").tolist(), _rows(_joined(batches, "vector")))
    diagnostics: dict[str, dict[str, str]] = {}
    for msg in _decoded_each(payloads["diagnostics"], codec.decode_diagnostic_array, "an aircraft's diagnostics"):
        for status in msg.status:
            diagnostics[status.name] = {kv.key: kv.value for kv in status.values}
    return Recording(mcap_path_of(run), run_facts, facts.get("uavswarm.result", {}), scenario, counts, tracks,
                     broadcast_stamps, diagnostics, commands)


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


def _recorded_payloads(run, documented: dict[str, str]) -> tuple[Counter, dict]:
    """One pass over the recording: messages per topic (documented names), and the CDR bytes of
    the decoded topics, leaf → aircraft → payloads in log-time order ("diagnostics": one list
    of every aircraft's, in log-time order across them, as a status's last value is the latest)."""
    path = mcap_path_of(run)
    with open(path, "rb") as f:
        try:
            channels, messages = messages_in_log_time_order(f)
        except McapLayoutError as err:
            raise RecordingError(f"{path}: {err}") from None
    payloads = {leaf: defaultdict(list) for leaf in DECODED_TYPES if leaf != "diagnostics"}
    payloads["diagnostics"] = []
    per_channel = Counter(channel_id for _, channel_id, _ in messages)
    routes = {cid: _route(path, *channels[cid], documented, payloads) for cid in per_channel}
    counts: Counter[str] = Counter()
    for cid, n in per_channel.items():
        counts[routes[cid][0]] += n
    sinks = {cid: sink.append for cid, (_, sink) in routes.items() if sink is not None}
    for _, channel_id, data in messages:
        append = sinks.get(channel_id)
        if append is not None:
            append(data)
    return counts, payloads


def _route(path: Path, schema, channel, documented: dict[str, str], payloads: dict) -> tuple[str, list | None]:
    """A channel's documented topic, and the list its payloads go to (None: only counted)."""
    topic = documented.get(channel.topic, channel.topic)
    aircraft, leaf = aircraft_topic(topic)
    expected = DECODED_TYPES.get(leaf)
    if expected is None:
        return topic, None
    recorded = None if schema is None else schema.name
    if recorded != expected or channel.message_encoding != "cdr":
        raise RecordingError(f"{path}: {channel.topic} recorded as {recorded} in {channel.message_encoding!r}: "
                             f"expected {expected} in 'cdr'")
    return topic, payloads["diagnostics"] if leaf == "diagnostics" else payloads[leaf][aircraft]


def _batches(payloads: list[bytes], decode_batch, topic: str) -> list:
    """A topic's messages as codec batches, in order. An aircraft's messages share one layout
    (fixed frame ids) and make one batch; a topic whose messages do not (a foreign publisher's
    frame ids) is read a message at a time."""
    try:
        return [decode_batch(payloads)]
    except codec.CodecError:
        return _decoded_each([[p] for p in payloads], decode_batch, topic)


def _joined(batches: list, name: str) -> np.ndarray:
    return np.concatenate([getattr(batch, name) for batch in batches])


def _states(payloads: list[bytes], topic: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(stamps (s), positions, world-frame velocities): each velocity the body-frame twist rotated
    by its attitude as `uav_sim_node.wire.world_velocity` does, in one stacked matmul: numpy
    computes each row's 3×3 product as that function's matmul does, hence with the same rounding
    (summed by hand or with einsum, a third of the components differ in the last bits)."""
    batches = _batches(payloads, codec_batch.decode_odometry_batch, topic)
    x, y, z, w = _joined(batches, "orientation_xyzw").T
    rotations = np.ascontiguousarray(np.moveaxis(rotation_from_quaternion(x, y, z, w), -1, 0))
    body_mps = _joined(batches, "linear_velocity_mps")
    return _joined(batches, "stamps_s"), _joined(batches, "position_m"), np.matmul(rotations, body_mps[:, :, None])[:, :, 0]


def _decoded_each(payloads: list[bytes], decode, topic: str) -> list:
    try:
        return [decode(p) for p in payloads]
    except codec.CodecError as error:
        raise RecordingError(f"{topic}: {error}") from None


def _rows(values: np.ndarray) -> list[tuple]:
    return list(map(tuple, values.tolist()))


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
