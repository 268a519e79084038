"""End-to-end: four aircraft processes over real DDS in lockstep, against the in-process runner.

One 10 s lockstep run of the default scenario (module fixture) backs several checks: it must
equal the in-process run to 1e-9 in every recorded state, command and broadcast; its MCAP must
hold one broadcast per step per aircraft, as `uavswarm stats --json` reports; and standard
readers must read every message back.
"""
from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from mcap.reader import make_reader

from conftest import BIN, DEFAULT_SCENARIO, by_topic, recorded_swarm_run
from uav_sim_node.recording import mcap_path_of, read_attachment, read_metadata
from uav_sim_node.scenario import load

pytestmark = pytest.mark.dds
DURATION_S = 10.0


@pytest.fixture(scope="module")
def lockstep_run(tmp_path_factory):
    return recorded_swarm_run(tmp_path_factory.mktemp("lockstep"), "--scenario", DEFAULT_SCENARIO, "--aircraft", "4",
                              "--mode", "lockstep", "--duration", str(DURATION_S))


@pytest.fixture(scope="module")
def inprocess_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("inprocess")
    subprocess.run([BIN / "uavswarm", "sim", "--scenario", DEFAULT_SCENARIO, "--aircraft", "4", "--duration", str(DURATION_S),
                    "--out", out, "--name", "ip"], check=True, capture_output=True)
    return out / "ip"


def test_lockstep_run_equals_inprocess_run(lockstep_run, inprocess_run):
    distributed, local = by_topic(lockstep_run[0]), by_topic(inprocess_run)
    assert sorted(distributed) == sorted(local)
    steps = load(DEFAULT_SCENARIO, duration_s=DURATION_S).final_step
    for aircraft in ("uav1", "uav2", "uav3", "uav4"):
        assert len(local[f"/{aircraft}/state"]) == steps + 1 and len(local[f"/{aircraft}/broadcast"]) == steps
    for topic in local:
        assert len(distributed[topic]) == len(local[topic]), topic
        worst = max(float(np.max(np.abs(a - b))) for a, b in zip(distributed[topic], local[topic]))
        assert worst <= 1e-9, f"{topic}: lockstep and in-process differ by {worst}"


def test_neighbours_shape_the_trajectories(inprocess_run, tmp_path):
    """The equivalence above means something only if broadcasts change what aircraft do."""
    text = DEFAULT_SCENARIO.read_text().replace("consensus_gain_per_s: 0.1", "consensus_gain_per_s: 0.0")
    scenario = tmp_path / "uncoupled.yaml"
    scenario.write_text(text)
    subprocess.run([BIN / "uavswarm", "sim", "--scenario", scenario, "--duration", str(DURATION_S), "--out", tmp_path, "--name", "u"],
                   check=True, capture_output=True)
    coupled, uncoupled = by_topic(inprocess_run)["/uav1/state"], by_topic(tmp_path / "u")["/uav1/state"]
    assert max(float(np.max(np.abs(a[1:4] - b[1:4]))) for a, b in zip(coupled, uncoupled)) > 0.1


def test_stats_report_one_broadcast_per_step(lockstep_run):
    run_dir, result = lockstep_run
    stats = json.loads(subprocess.run([BIN / "uavswarm", "stats", run_dir, "--json"], check=True, capture_output=True, text=True).stdout)
    steps = load(DEFAULT_SCENARIO, duration_s=DURATION_S).final_step
    assert stats["mode"] == "lockstep" and stats["steps"] == steps
    assert set(stats["aircraft"]) == {"uav1", "uav2", "uav3", "uav4"}
    for aircraft, s in stats["aircraft"].items():
        assert s["broadcasts"] == steps, aircraft
        assert s["broadcasts_sent"] == steps and s["broadcasts_lost"] == 0, aircraft
        assert s["inter_event_min_s"] == pytest.approx(0.02)
        assert s["delivery_ratio"] == 1.0, aircraft
    assert stats["collisions"] == 0 and stats["min_separation_m"] > stats["safety_distance_m"]
    assert stats["real_time_factor"] > 0
    assert f"recording: {run_dir}" in result.stdout and "real-time factor" in result.stdout


def test_standard_readers_read_every_message(lockstep_run):
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    run_dir = lockstep_run[0]
    mcap_file = mcap_path_of(run_dir)
    with open(mcap_file, "rb") as f:
        summary = make_reader(f).get_summary()
    total = summary.statistics.message_count
    assert total > 0
    assert all("offered_qos_profiles" in c.metadata for c in summary.channels.values())
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    with open(mcap_file, "rb") as f:
        assert sum(1 for _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()) == total
    for path in (run_dir, mcap_file):  # the rosbag2 directory and the bare file
        with AnyReader([path]) as reader:
            count = 0
            for connection, _t, raw in reader.messages():
                reader.deserialize(raw, connection.msgtype)
                count += 1
        assert count == total, path
    assert read_metadata(run_dir)["rosbag2"]["ROS_DISTRO"] == "jazzy"
    assert read_attachment(run_dir, "scenario.yaml").decode() == DEFAULT_SCENARIO.read_text()
