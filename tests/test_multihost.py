"""Aircraft on different hosts of one DDS domain form one swarm: the services of
docker/compose.yaml (recorder, clock, uav1..uav4), each in its own network namespace on one
bridge (`netns.Hosts`, `multihost.run_hosted_swarm`), run the default scenario in lockstep over
UDP, and the recording equals the in-process run to 1e-9.

A link cut mid-run (uav4's switch port down for PARTITION_S) stalls the lockstep: the clock
needs every aircraft's ack before the next tick, so no tick follows the cut until the link is
back; reliable DDS then retransmits what was lost (the participants' 20 s lease outlasts the
cut, so nobody is forgotten), the run resumes and completes with the in-process result, every
process exiting 0. With multicast blocked at every host, discovery by unicast peers forms the
same swarm: half the hosts use ROS_STATIC_PEERS, half a Fast DDS XML initial-peers profile
(each way alone: `multihost.run_hosted_swarm(..., "static_peers" | "xml_peers")`, bench/partition.py).
"""
from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from conftest import BIN, DEFAULT_SCENARIO, by_topic
from multihost import Partition, run_hosted_swarm, service_commands
from netns import unavailable_reason
from witness import longest_tick_gap_s, sent_counts
from uav_sim_node.scenario import load

pytestmark = [pytest.mark.dds, pytest.mark.wall_clock, pytest.mark.skipif(bool(reason := unavailable_reason()), reason=reason or "")]

PARTITION_DURATION_S = 60.0  # 3000 steps: still running 2 s after the start on an idle machine (600 steps took < 2 s)
PARTITION_S = 3.0
SETTLE_S = 0.5
"""After the cut, what was already on its way (an ack in a socket buffer, a tick in flight) may
still arrive within this; after it nothing can, since every tick needs uav4's ack."""


def inprocess(tmp_path, duration_s: float):
    subprocess.run([BIN / "uavswarm", "sim", "--scenario", DEFAULT_SCENARIO, "--duration", str(duration_s), "--out", tmp_path,
                    "--name", "ip"], check=True, capture_output=True)
    return tmp_path / "ip"


def assert_equal_runs(distributed, local) -> None:
    got, want = by_topic(distributed), by_topic(local)
    assert sorted(got) == sorted(want)
    for topic in want:
        assert len(got[topic]) == len(want[topic]), topic
        worst = max(float(np.max(np.abs(a - b))) for a, b in zip(got[topic], want[topic]))
        assert worst <= 1e-9, f"{topic}: hosted and in-process runs differ by {worst}"


def assert_nothing_lost(run, duration_s: float) -> None:
    """Recorded against sent: the witness's acks say what each aircraft sent, the recording holds it all."""
    scenario = load(DEFAULT_SCENARIO, duration_s=duration_s)
    stats = json.loads(subprocess.run([BIN / "uavswarm", "stats", run.run_dir, "--json"], check=True, capture_output=True,
                                      text=True).stdout)
    sent = sent_counts(run.heard, scenario.ids)
    for aircraft in scenario.ids:
        recorded = stats["aircraft"][aircraft]
        assert sent[aircraft]["states"] == scenario.final_step + 1, sent
        assert recorded["states"] == sent[aircraft]["states"] and recorded["broadcasts"] == sent[aircraft]["broadcasts"], (aircraft, recorded)
    assert stats["interrupted"] is False


def test_partition_stalls_the_lockstep_which_resumes_and_completes_as_in_process(tmp_path):
    run = run_hosted_swarm(tmp_path / "hosted", PARTITION_DURATION_S, "multicast", Partition("uav4", 2.0, PARTITION_S))
    assert run.exit_codes == {service: 0 for service in service_commands()}, (run.exit_codes, run.logs)
    ticks = [h for h in run.heard if "tick" in h]
    during = [h["tick"] for h in ticks if run.cut_at_s + SETTLE_S < h["wall_s"] < run.restored_at_s]
    assert during == [], f"the clock ticked while uav4 was cut off: {during[:5]}"
    assert longest_tick_gap_s(run.heard) >= PARTITION_S - SETTLE_S
    assert ticks[-1]["tick"] == load(DEFAULT_SCENARIO, duration_s=PARTITION_DURATION_S).final_step + 1, "the run completed"
    assert any(h["wall_s"] > run.restored_at_s for h in ticks), "the lockstep resumed after the link came back"
    assert_nothing_lost(run, PARTITION_DURATION_S)
    assert_equal_runs(run.run_dir, inprocess(tmp_path, PARTITION_DURATION_S))


def test_unicast_peers_form_the_swarm_with_multicast_blocked(tmp_path):
    """Half the hosts discover by ROS_STATIC_PEERS, half by a Fast DDS XML initial-peers profile."""
    duration_s = 4.0
    run = run_hosted_swarm(tmp_path / "hosted", duration_s, "mixed_peers")
    assert run.exit_codes == {service: 0 for service in service_commands()}, (run.exit_codes, run.logs)
    assert all(n > 0 for n in run.multicast_dropped.values()), f"every host tried multicast and had it dropped: {run.multicast_dropped}"
    assert_nothing_lost(run, duration_s)
    assert_equal_runs(run.run_dir, inprocess(tmp_path, duration_s))


def own_namespaces(hosts) -> list[str]:
    listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True, check=True).stdout.split()
    return [name for name in listed if name.startswith(f"{hosts.prefix}-")]


def test_hosts_clean_up_processes_and_namespaces_when_the_body_fails():
    from netns import Hosts

    with pytest.raises(RuntimeError, match="the test body failed"):
        with Hosts(["a", "b"]) as hosts:
            sleeper = hosts.start("b", ["sleep", "60"])
            assert len(own_namespaces(hosts)) == 3  # a, b and the switch
            raise RuntimeError("the test body failed")
    assert sleeper.poll() is not None, "the process started in a host was stopped"
    assert own_namespaces(hosts) == []
