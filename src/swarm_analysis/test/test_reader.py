"""swarm_analysis.reader (the codec read of a recording) against an independent decoder: mcap_ros2's
pure-Python CDR decoder over mcap's own log-time order, the numbers taken out of its message
objects as the reader did before the codec (`wire.seconds_of`, `wire.world_velocity`). Exact
equality throughout: both decoders read the same IEEE doubles, and the reader's stacked matmul
must round each world velocity as the per-message 3×3 product does.

Recordings: an in-process run, and hand-written ones that a run does not produce but a recorder
may hold: log times out of file order with ties, a foreign publisher's frame ids on a state
topic, a topic of the wrong type, a truncated message."""
from __future__ import annotations

import json
from collections import Counter, defaultdict
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from swarm_analysis.reader import aircraft_topic, read_recording
from uav_sim_node import wire
from uav_sim_node.recording import RecordingError, RunWriter, mcap_path_of, read_metadata
from uav_sim_node.runner import run_facts, run_inprocess, run_topics
from uav_sim_node.scenario import load

REPO = Path(__file__).resolve().parents[3]
DEFAULT = REPO / "ros_ws" / "config" / "default.yaml"


def oracle(run) -> dict:
    """What the recording holds, decoded by mcap_ros2 in mcap's log-time order."""
    facts = read_metadata(run)["uavswarm"]
    documented = {name: topic for topic, name in json.loads(facts.get("topic_names", "{}")).items()}
    counts, tracks = Counter(), defaultdict(lambda: ([], [], []))
    broadcasts, commands, diagnostics = defaultdict(list), defaultdict(lambda: ([], [])), {}
    with open(mcap_path_of(run), "rb") as f:
        for _schema, channel, _message, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(log_time_order=True):
            topic = documented.get(channel.topic, channel.topic)
            counts[topic] += 1
            aircraft, leaf = aircraft_topic(topic)
            if leaf == "state":
                p = msg.pose.pose.position
                tracks[aircraft][0].append(wire.seconds_of(msg.header.stamp))
                tracks[aircraft][1].append((p.x, p.y, p.z))
                tracks[aircraft][2].append(tuple(float(v) for v in wire.world_velocity(msg)))
            elif leaf == "broadcast":
                broadcasts[aircraft].append(wire.seconds_of(msg.header.stamp))
            elif leaf == "cmd":
                commands[aircraft][0].append(wire.seconds_of(msg.header.stamp))
                commands[aircraft][1].append((msg.vector.x, msg.vector.y, msg.vector.z))
            elif leaf == "diagnostics":
                for status in msg.status:
                    diagnostics[status.name] = {kv.key: kv.value for kv in status.values}
    return {"counts": list(counts.items()), "tracks": dict(tracks), "broadcasts": dict(broadcasts), "commands": dict(commands),
            "diagnostics": diagnostics}


def read(run) -> dict:
    """The same numbers out of `read_recording`, shaped as `oracle`'s."""
    r = read_recording(run)
    return {"counts": list(r.counts.items()),
            "tracks": {a: (t.stamps_s, t.positions_m, t.velocities_mps) for a, t in r.tracks.items()},
            "broadcasts": r.broadcast_stamps, "commands": {a: (c.stamps_s, c.values) for a, c in r.commands.items()},
            "diagnostics": r.diagnostics}


def assert_same(run) -> dict:
    expected, got = oracle(run), read(run)
    for key in expected:
        assert got[key] == expected[key], key
    return got


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    return run_inprocess(load(DEFAULT, duration_s=2.0), tmp_path_factory.mktemp("runs") / "default")


def test_a_run_reads_as_mcap_ros2_decodes_it(flown):
    got = assert_same(flown)
    scenario = load(DEFAULT, duration_s=2.0)
    assert sorted(got["tracks"]) == sorted(scenario.ids)
    assert all(len(stamps) == scenario.final_step + 1 for stamps, _, _ in got["tracks"].values())  # step 0 and every step after
    assert {f"{a}/event_comm" for a in scenario.ids} <= set(got["diagnostics"])


SCENARIO = load(DEFAULT, aircraft=2, duration_s=1.0)


def written(run_dir: Path, messages, topics=None) -> Path:
    """A recording of `messages` (topic, log time ns, rclpy message), written in the order given."""
    writer = RunWriter(run_dir, SCENARIO.source, run_facts(SCENARIO, "inprocess"), topics or run_topics(SCENARIO))
    for topic, log_time_ns, msg in messages:
        writer.write(topic, log_time_ns, wire.serialize_message(msg))
    return writer.close()


def state(t_s: float, x_m: float, aircraft: str = "uav1"):
    return wire.odometry(aircraft, t_s, (x_m, 2.0, 100.0), (12.0, 1.0, 0.5), 0.1, 0.05, 0.3 + x_m)


def command_in(frame_id: str):
    msg = wire.command_message(0.03, (0.3, 13.0, 100.0))
    msg.header.frame_id = frame_id
    return msg


def test_log_time_order_ties_and_foreign_frame_ids_read_as_mcap_orders_them(tmp_path):
    """Written out of log-time order, with ties in log time (kept in file order by mcap) and in
    stamps (of which `track_arrays` keeps the first); one state on /uav1/state with another
    aircraft's frame ids and one command in another frame (a foreign publisher's): those topics
    are read a message at a time."""
    messages = [("/uav1/state", 3_000, state(0.06, 3.0)), ("/uav1/state", 1_000, state(0.02, 1.0)),
                ("/uav1/state", 2_000, state(0.04, 2.0)), ("/uav1/state", 2_000, state(0.04, 2.5, aircraft="uav9")),
                ("/uav2/state", 2_000, state(0.04, 7.0, aircraft="uav2")), ("/uav1/broadcast", 5_000, state(0.1, 1.0)),
                ("/uav1/broadcast", 4_000, state(0.08, 1.0)), ("/uav2/cmd", 2_000, wire.command_message(0.04, (0.1, 12.0, 100.0))),
                ("/uav2/cmd", 1_000, wire.command_message(0.02, (0.2, 12.5, 100.0))), ("/uav2/cmd", 1_500, command_in("map")),
                ("/uav1/diagnostics", 2_000, wire.diagnostics_message(0.04, {"uav1/event_comm": {"events": 3}})),
                ("/uav2/diagnostics", 2_000, wire.diagnostics_message(0.04, {"uav1/event_comm": {"events": 4}})),
                ("/uav1/diagnostics", 1_000, wire.diagnostics_message(0.02, {"uav1/event_comm": {"events": 5}})),
                ("/lockstep/tick", 1_500, wire.ack_message(1, 2))]
    got = assert_same(written(tmp_path / "shuffled", messages))
    assert got["tracks"]["uav1"][1] == [(1.0, 2.0, 100.0), (2.0, 2.0, 100.0), (2.5, 2.0, 100.0), (3.0, 2.0, 100.0)]
    assert got["broadcasts"]["uav1"] == [0.08, 0.1]
    assert got["diagnostics"] == {"uav1/event_comm": {"events": "4"}}  # the latest log time, the later of the tie in file order
    assert dict(got["counts"])["/lockstep/tick"] == 1


def test_a_decoded_topic_of_another_type_is_refused(tmp_path):
    topics = {**run_topics(SCENARIO), "/uav1/cmd": "nav_msgs/msg/Odometry"}
    run = written(tmp_path / "typed", [("/uav1/cmd", 1_000, state(0.02, 1.0))], topics)
    with pytest.raises(RecordingError, match=r"/uav1/cmd recorded as nav_msgs/msg/Odometry .*expected geometry_msgs/msg/Vector3Stamped"):
        read_recording(run)


def test_a_truncated_state_names_its_topic_and_field(tmp_path):
    writer = RunWriter(tmp_path / "cut", SCENARIO.source, run_facts(SCENARIO, "inprocess"), run_topics(SCENARIO))
    writer.write("/uav1/state", 1_000, wire.serialize_message(state(0.02, 1.0)))
    writer.write("/uav1/state", 2_000, wire.serialize_message(state(0.04, 2.0))[:300])
    with pytest.raises(RecordingError, match=r"/uav1/state: nav_msgs/msg/Odometry: 300 bytes"):
        read_recording(writer.close())
