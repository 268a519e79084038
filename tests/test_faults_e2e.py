"""End-to-end faults over real DDS (four aircraft processes in lockstep, the launcher, the recorder):

- message faults (bursty loss, delay with jitter, duplication, reordering) decided at the
  receivers from the scenario's seed: the lockstep run equals the in-process run to 1e-9 in every
  state, command and broadcast, and every broadcast sent is recorded (the faults act after the
  wire);
- a SIGKILLed aircraft (the launcher's fault injector) does not stop the run: the clock declares
  it lost after `faults.lost_after_s`, marks it in the ticks, and the others finish cleanly;
- malformed and foreign broadcasts injected by a writer outside the run are all rejected by the
  receivers, counted by reason, and do not shift the lockstep counts (the run still equals the
  in-process run).
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from conftest import BIN, DEFAULT_SCENARIO, by_topic, only_run_dir, recorded_swarm_run, run_swarm
from uav_sim_node import wire
from uav_sim_node.lockstep import parse_tick
from uav_sim_node.nodes.clock import RECORDER_WINDOW_STEPS
from uav_sim_node.recording import read_metadata, read_raw
from uav_sim_node.scenario import load

pytestmark = [pytest.mark.dds, pytest.mark.wall_clock]
IDS = ("uav1", "uav2", "uav3", "uav4")
FAULTS = ("seed=3,drop.model=gilbert_elliott,drop.good_to_bad=0.1,drop.bad_to_good=0.3,delay.fixed_s=0.05,delay.jitter_s=0.04,"
          "duplicate.probability=0.1,reorder.probability=0.1,reorder.extra_s=0.06")
HERE = Path(__file__).resolve().parent


def inprocess(out: Path, *args) -> Path:
    subprocess.run([BIN / "uavswarm", "sim", "--scenario", DEFAULT_SCENARIO, *args, "--out", out, "--name", "ip"], check=True,
                   capture_output=True)
    return out / "ip"


def assert_equal_runs(distributed: dict, local: dict, topics) -> None:
    for topic in topics:
        assert len(distributed[topic]) == len(local[topic]), topic
        worst = max(float(np.max(np.abs(a - b))) for a, b in zip(distributed[topic], local[topic]))
        assert worst <= 1e-9, f"{topic}: lockstep and in-process differ by {worst}"


def statuses(run: Path, suffix: str) -> dict[str, list[dict[str, str]]]:
    out: dict[str, list] = {}
    for topic, type_name, _t, data in read_raw(run):
        if topic.endswith("/diagnostics"):
            for status in wire.deserialize_message(data, wire.message_class(type_name)).status:
                if status.name.endswith(suffix):
                    out.setdefault(status.name.split("/")[0], []).append({kv.key: kv.value for kv in status.values})
    return out


def last_statuses(run: Path, suffix: str) -> dict[str, dict[str, str]]:
    return {a: series[-1] for a, series in statuses(run, suffix).items()}


def test_faulty_lockstep_run_equals_inprocess_run(tmp_path):
    args = ("--duration", "10", "--trigger", "periodic", "--faults", FAULTS)
    run_dir, _ = recorded_swarm_run(tmp_path / "ls", "--scenario", DEFAULT_SCENARIO, "--mode", "lockstep", *args)
    local_dir = inprocess(tmp_path, *args)
    distributed, local = by_topic(run_dir), by_topic(local_dir)
    assert sorted(distributed) == sorted(local)
    assert_equal_runs(distributed, local, local)
    clean = by_topic(inprocess(tmp_path / "clean", "--duration", "10", "--trigger", "periodic"))
    assert any(float(np.max(np.abs(a[1:4] - b[1:4]))) > 1e-3 for a, b in zip(local["/uav2/state"], clean["/uav2/state"]))
    comm = {a: last_statuses(d, "/event_comm") for a, d in (("ls", run_dir), ("ip", local_dir))}
    for aircraft in IDS:
        assert int(comm["ls"][aircraft]["events"]) == len(distributed[f"/{aircraft}/broadcast"]) == 500  # every one sent is recorded
        for key in ("fault_dropped", "fault_delayed", "fault_duplicated", "rejected_stale", "received"):
            assert comm["ls"][aircraft][key] == comm["ip"][aircraft][key], (aircraft, key)
        assert int(comm["ls"][aircraft]["fault_dropped"]) > 0 and int(comm["ls"][aircraft]["fault_duplicated"]) > 0


def test_a_killed_aircraft_is_declared_lost_and_the_others_finish(tmp_path, processes, dds_env):
    faults = "lost_after_s=2.0,kill=[{aircraft: uav3, at_s: 4.0}]"
    scenario = tmp_path / "stale.yaml"  # periodic broadcasts every step: a neighbour silent for 0.5 s is missing
    scenario.write_text(DEFAULT_SCENARIO.read_text().replace("  estimate: reference_offset", "  estimate: reference_offset\n  stale: {after_s: 0.5}"))
    out = tmp_path / "runs"
    result = run_swarm(processes, dds_env, out, "--scenario", scenario, "--mode", "lockstep", "--duration", "12",
                       "--faults", faults, timeout=240)
    assert result.returncode == 0, result.stderr + result.stdout
    assert "killed by fault injection (SIGKILL)" in result.stderr
    run = only_run_dir(out)
    logs = run / "logs"
    assert "SIGKILL to uav3" in (logs / "faults.log").read_text()
    lost_at = re.search(r"uav3 lost: no acknowledgement of step (\d+)", (logs / "clock.log").read_text())
    assert lost_at, "the clock declared uav3 lost"
    kill_step = round(4.0 / load(DEFAULT_SCENARIO).step_s)
    assert int(lost_at[1]) >= kill_step  # the injector heard t = 4 s: the clock had all of uav3's acks to step 199
    steps = load(DEFAULT_SCENARIO, duration_s=12.0).final_step
    topics = by_topic(run)
    for aircraft in ("uav1", "uav2", "uav4"):
        assert len(topics[f"/{aircraft}/state"]) == steps + 1, aircraft
        assert "finished:" in (logs / f"{aircraft}.log").read_text()
    # Recorded: every state of the steps the recorder had acknowledged when tick 200 went out (it
    # may lag RECORDER_WINDOW_STEPS); what uav3 published after those and had not yet delivered
    # died with it (a killed writer resends nothing). Long before the end in any case.
    killed_states = len(topics["/uav3/state"])
    assert kill_step - RECORDER_WINDOW_STEPS <= killed_states < steps
    lost_in_ticks = [parse_tick(wire.deserialize_message(d, wire.UInt64MultiArray).data, IDS)[1].lost
                     for topic, _ty, _t, d in read_raw(run) if topic == "/lockstep/tick"]
    assert lost_in_ticks[0] == frozenset() and lost_in_ticks[-1] == {"uav3"}
    comm = last_statuses(run, "/event_comm")
    for hears_uav3 in ("uav4", "uav1"):
        assert comm[hears_uav3]["stale_neighbours"] == "uav3" and int(comm[hears_uav3]["stale_events"]) == 1
        assert float(comm[hears_uav3]["oldest_neighbour_age_s"]) > 12.0 - 4.5
    assert comm["uav2"]["stale_neighbours"] == ""


def test_malformed_and_foreign_broadcasts_are_all_rejected(tmp_path, processes, dds_env):
    launcher = processes.start(["bash", HERE.parent / "ros_ws" / "launch" / "swarm.sh", "--scenario", DEFAULT_SCENARIO, "--mode", "lockstep",
                                "--duration", "60", "--trigger", "periodic", "--out", tmp_path / "ls",
                                "--witnesses", "1",  # the intruder reads the acks and ticks: the run starts once it is matched
                                "--foreign", "warn"],  # the intruder is a foreign node on purpose: the preflight would refuse the domain
                               env=dds_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # uav1's out-neighbours (ring of two in-neighbours: uav2, uav3) and the recorder; it leaves once
    # uav2's and uav3's timing diagnostics have counted it
    intruder = processes.start([sys.executable, HERE / "foreign_writer.py", "--sender", "uav1", "--subscribers", "3", "--copies", "3",
                                "--aircraft", ",".join(IDS), "--seen-by", "uav2,uav3"],
                               env=dds_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    sent_out, sent_err = intruder.communicate(timeout=120)
    assert intruder.returncode == 0, sent_err
    stdout, stderr = launcher.communicate(timeout=300)
    assert launcher.returncode == 0, stderr + stdout
    sent = json.loads(sent_out)
    expected = Counter({"sender_mismatch": sent["sender_mismatch"], "non_finite": sent["non_finite"], "foreign": sent["foreign"],
                        "implausible_speed": sent["foreign_speed"], "implausible_position": sent["foreign_position"],
                        "implausible_orientation": sent["foreign_orientation"], "future_stamp": sent["foreign_stamp"]})
    run = only_run_dir(tmp_path / "ls")
    comm = last_statuses(run, "/event_comm")
    for receiver in ("uav2", "uav3"):
        rejected = Counter({r: int(comm[receiver][f"rejected_{r}"]) for r in wire.BROADCAST_REJECTIONS})
        assert rejected == expected, receiver
    for bystander in ("uav1", "uav4"):
        assert all(int(comm[bystander][f"rejected_{r}"]) == 0 for r in wire.BROADCAST_REJECTIONS)
    # the ROS graph showed the intruder's writer, and nothing else foreign, while it stayed (whether it
    # has gone before the run ends depends on the run's wall time, which the test does not control)
    for receiver in ("uav2", "uav3"):
        assert max(int(s["foreign_writers"]) for s in statuses(run, "/timing")[receiver]) == 1, receiver
    # the recorder keeps the run's own broadcasts only: the recording is the in-process run's, broadcasts included
    assert int(read_metadata(run)["uavswarm.result"]["foreign_broadcasts"]) == sum(expected.values())
    distributed, local = by_topic(run), by_topic(inprocess(tmp_path, "--duration", "60", "--trigger", "periodic"))
    assert_equal_runs(distributed, local, list(local))


def test_a_short_freeze_pauses_the_lockstep_run_and_changes_nothing(tmp_path, processes, dds_env):
    """SIGSTOP for 1.5 s, under the clock's patience (5 s): the clock waits, and the run is the
    fault-free in-process run to 1e-9."""
    result = run_swarm(processes, dds_env, tmp_path / "ls", "--scenario", DEFAULT_SCENARIO, "--mode", "lockstep", "--duration", "6",
                       "--faults", "freeze=[{aircraft: uav2, at_s: 2.0, for_s: 1.5}]", timeout=240)
    assert result.returncode == 0, result.stderr + result.stdout
    run = only_run_dir(tmp_path / "ls")
    log = (run / "logs" / "faults.log").read_text()
    assert "SIGSTOP to uav2" in log and "SIGCONT to uav2" in log
    assert "lost aircraft: none" in (run / "logs" / "clock.log").read_text()
    distributed, local = by_topic(run), by_topic(inprocess(tmp_path, "--duration", "6"))
    assert sorted(distributed) == sorted(local)
    assert_equal_runs(distributed, local, local)
