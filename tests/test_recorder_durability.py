"""The recorder never loses what it was sent before a stop, counted with a standard MCAP reader
against what the senders say they sent (their acks, heard by `witness.py`).

* An aircraft SIGKILLed mid-run: the launcher names it and how it died, the lockstep stalls, the
  launcher stops the rest with SIGINT; the recorder's file is closed with its summary and index,
  and holds every state the others sent (their acks count them) — nothing received is lost — and
  the killed one's up to the last it acknowledged, but for that one's state if the kill fell
  between its ack and its state.
* The recorder SIGKILLed mid-run: the launcher names it and recovers the file; what the recovery
  keeps is, per topic, a prefix of what was sent, short of it by at most the chunk the recorder was
  filling plus the steps the clock let the aircraft run past the recorder (bound derived below).
"""
from __future__ import annotations

import math
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from conftest import DEFAULT_SCENARIO, SWARM_SH, descendants, only_run_dir
from test_launcher import node_role
from witness import read, sent_counts
from uav_sim_node.nodes.clock import RECORDER_WINDOW_STEPS
from uav_sim_node.nodes.recorder import cdr_stamp_ns
from uav_sim_node.recording import CHUNK_BYTES, MESSAGE_RECORD_BYTES, mcap_path_of, read_metadata
from uav_sim_node.scenario import load

pytestmark = [pytest.mark.dds, pytest.mark.wall_clock]
WITNESS = Path(__file__).resolve().parent / "witness.py"
IDS = ("uav1", "uav2", "uav3", "uav4")
HEARTBEAT_PERIOD_S = 3.0
"""Fast DDS's default for a reliable writer (rmw_fastrtps sets none): a sample lost on its first
delivery reaches the reader after the writer's next heartbeat and the reader's request."""
SETTLE_S = round(3 * HEARTBEAT_PERIOD_S)
"""How long the launcher lets the stalled survivors and the recorder be after the first death,
before its SIGINT: long enough for a lost last state to be repaired (a 2 s settle once cut off
uav4's last state on a slow host: 372 recorded, 373 acknowledged), with a margin of two more
heartbeats for a loaded machine."""
PATIENCE_S = 600
"""The clock's `faults.lost_after_s` in these runs: beyond the settle, so that the lockstep stays
stalled until the SIGINT (at the default 5 s it declares the killed aircraft lost and goes on
with the others, whose states of the last steps are then still on their way to the lagging
recorder when the SIGINT comes)."""


def start_run_and_witness(tmp_path, processes, env):
    """A long lockstep run under the launcher, and a witness joining once its processes exist (after
    the launcher's domain probe, which would count the witness as a foreign node)."""
    out = tmp_path / "runs"
    launcher = processes.start(["bash", SWARM_SH, "--scenario", DEFAULT_SCENARIO, "--duration", "600", "--settle", str(SETTLE_S),
                                "--faults", f"lost_after_s={PATIENCE_S}", "--out", out],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list(out.glob("*/logs/uav4.log")):
        time.sleep(0.1)
    heard = tmp_path / "witness.jsonl"
    witness = processes.start([sys.executable, WITNESS, "--scenario", DEFAULT_SCENARIO, "--duration", "600", "--out", heard], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Its counts are what it hears after matching every aircraft's acks; a kill before that (once
    # seen: two aircraft with none heard) would leave nothing to compare the recording with.
    ready, _, _ = select.select([witness.stdout], [], [], 60.0)
    assert ready and "witnessing" in witness.stdout.readline(), "the witness did not match every aircraft's acks within 60 s"
    deadline = time.monotonic() + 120  # chunks (256 KiB each before compression) on disk
    while time.monotonic() < deadline and sum(p.stat().st_size for p in out.glob("*/*.mcap")) < 300_000:
        time.sleep(0.2)
    return out, launcher, witness, heard


def pid_of(launcher, role: str, aircraft: str | None = None) -> int:
    for pid in descendants(launcher.pid):
        if node_role(pid) == role and (aircraft is None or f"\0{aircraft}\0" in open(f"/proc/{pid}/cmdline").read()):
            return pid
    raise AssertionError(f"no {role} {aircraft or ''} process")


STEP_NS = round(load(DEFAULT_SCENARIO).step_s * 1e9)


def recorded(run_dir) -> dict[str, list[int]]:
    """topic → the step of each of its messages in file order (header stamp / step), read with
    mcap's own reader: states are stamped t_k, so an aircraft's states must read 0, 1, 2, ..."""
    out: dict[str, list[int]] = {}
    with open(mcap_path_of(run_dir), "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            if channel.topic.startswith("/uav"):
                out.setdefault(channel.topic, []).append(round(cdr_stamp_ns(message.data) / STEP_NS))
    return out


def message_count(run_dir) -> int:
    with open(mcap_path_of(run_dir), "rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages())


def stop_witness(witness, heard):
    os.kill(witness.pid, signal.SIGINT)
    witness.communicate(timeout=30)
    return sent_counts(read(heard), IDS)


def test_killed_aircraft_is_reported_and_the_recorder_closes_with_everything_it_was_sent(tmp_path, processes, dds_env):
    out, launcher, witness, heard = start_run_and_witness(tmp_path, processes, dds_env)
    victim = pid_of(launcher, "aircraft", "uav2")
    os.kill(victim, signal.SIGKILL)
    _stdout, stderr = launcher.communicate(timeout=120)
    sent = stop_witness(witness, heard)
    assert launcher.returncode == 1, stderr
    assert f"uav2 (pid {victim}) killed by SIGKILL (status 137) before the run ended" in stderr, stderr
    run_dir = only_run_dir(out)
    assert "killed by SIGKILL" in (run_dir / "logs" / "launcher.log").read_text()
    assert read_metadata(run_dir)["uavswarm.result"]["end"] == "signal SIGINT"
    with open(mcap_path_of(run_dir), "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None, "a clean close writes the summary"
        assert summary.statistics.message_count == message_count(run_dir) > 0
        assert len(summary.chunk_indexes) == summary.statistics.chunk_count > 1, "and the chunk index"
    counts = recorded(run_dir)
    for aircraft in IDS:
        states = counts[f"/{aircraft}/state"]
        assert states == list(range(len(states))), aircraft  # every one, in order
        if aircraft == "uav2":
            # An aircraft publishes step k's ack before its state (the ack is on the lockstep's
            # critical path, onboard.OnboardStack.step), so one killed between the two has
            # acknowledged a state it never sent (seen: 357 acknowledged, 356 recorded).
            assert len(states) >= sent[aircraft]["states"] - 1, (len(states), sent)
        else:
            assert len(states) == sent[aircraft]["states"] > 0, (aircraft, len(states), sent)
            assert len(counts.get(f"/{aircraft}/broadcast", [])) == sent[aircraft]["broadcasts"], aircraft


def test_killed_recorder_loses_at_most_the_chunk_it_was_filling(tmp_path, processes, dds_env):
    out, launcher, witness, heard = start_run_and_witness(tmp_path, processes, dds_env)
    victim = pid_of(launcher, "recorder")
    children = descendants(launcher.pid)
    os.kill(victim, signal.SIGKILL)
    _stdout, stderr = launcher.communicate(timeout=120)
    sent = stop_witness(witness, heard)
    assert launcher.returncode == 1, stderr
    assert f"recorder (pid {victim}) killed by SIGKILL (status 137) before the run ended" in stderr, stderr
    assert "recovering" in stderr and "ended early" in stderr
    assert not [pid for pid in children if os.path.exists(f"/proc/{pid}") and "zombie" not in open(f"/proc/{pid}/status").read()]
    run_dir = only_run_dir(out)
    assert int(read_metadata(run_dir)["uavswarm.recovered"]["messages"]) == message_count(run_dir)
    with AnyReader([run_dir]) as reader:  # rosbags opens it too, through the metadata.yaml the recovery wrote
        assert sum(1 for c, _t, _raw in reader.messages() if c.topic == "/uav1/state") > 10
    counts = recorded(run_dir)
    with open(mcap_path_of(run_dir), "rb") as f:
        state_bytes = len(next(m for _s, c, m in make_reader(f).iter_messages(topics=["/uav1/state"])).data)
    # The recorder acknowledged some step r, holding everything of steps ≤ r; the clock lets the
    # aircraft run to r + W + 1 at most, so at most W + 1 steps were sent and never received. Of
    # what it received, only the unfinished chunk is lost: under CHUNK_BYTES of records, each step
    # of which holds len(IDS) states, so fewer than CHUNK_BYTES / (N · state record) + 1 steps.
    chunk_steps = math.ceil(CHUNK_BYTES / (len(IDS) * (MESSAGE_RECORD_BYTES + state_bytes))) + 1
    bound = chunk_steps + RECORDER_WINDOW_STEPS + 1
    for aircraft in IDS:
        states = counts[f"/{aircraft}/state"]
        assert states == list(range(len(states))), aircraft  # a prefix: nothing missing before the cut
        lost = sent[aircraft]["states"] - len(states)
        assert 0 <= lost <= bound, (aircraft, sent[aircraft], len(states), bound)
        broadcasts_lost = sent[aircraft]["broadcasts"] - len(counts.get(f"/{aircraft}/broadcast", []))
        assert 0 <= broadcasts_lost <= bound, aircraft
    steps = load(DEFAULT_SCENARIO, duration_s=600).final_step
    assert all(sent[a]["states"] < steps for a in IDS), "killed mid-run"
