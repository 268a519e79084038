"""The recorder never loses what it was sent before a stop, counted with a standard MCAP reader
against what the senders say they sent (their acks, heard by `witness.py`, a reader the run
waits for before step 0: `swarm.sh --witnesses 1`, so it hears every ack from the first).

* An aircraft SIGKILLed from outside the run (a crash, the OOM killer, a kill by hand) is a lost
  aircraft, not the end of the run: the launcher names it and how it died, the clock declares it
  lost after `faults.lost_after_s`, the others fly to the end, and the recorder closes the file
  with its summary and index holding every state and broadcast the others sent, and the killed
  one's up to the last it acknowledged, but for that one's state if the kill fell between its ack
  and its state. The launcher exits 1.
* The recorder SIGKILLed mid-run: the lockstep stalls, the launcher names the recorder, stops the
  rest and recovers the file; what the recovery keeps is, per topic, a prefix of what was sent,
  short of it by at most the chunk the recorder was filling plus the steps the clock let the
  aircraft run past the recorder (bound derived below).
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from conftest import BIN, DEFAULT_SCENARIO, SWARM_SH, descendants, only_run_dir
from test_launcher import node_role
from waiting import wait_until
from witness import WITNESSING, ack_steps, latest_tick, read, sent_counts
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
"""How long the launcher lets the stalled survivors be after the recorder's death, before its
SIGINT: long enough for an ack lost on its first delivery to be repaired to the witness, with a
margin of two more heartbeats for a loaded machine."""
START_TIMEOUT_S = 120.0
"""Discovery (the aircraft wait up to 60 s for their peers) and the first steps, on a loaded host."""


def start_run_and_witness(tmp_path, processes, env, duration_s: float, *launcher_args):
    """A lockstep run under the launcher that waits for one witness, and the witness, started
    together; returns once the witness has heard every aircraft."""
    out = tmp_path / "runs"
    heard = tmp_path / "witness.jsonl"
    witness = processes.start([sys.executable, WITNESS, "--scenario", DEFAULT_SCENARIO, "--duration", duration_s, "--out", heard],
                              env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    launcher = processes.start(["bash", SWARM_SH, "--scenario", DEFAULT_SCENARIO, "--duration", duration_s, "--witnesses", "1",
                                *launcher_args, "--out", out], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = witness.stdout.readline()  # the witness prints it, or ends: no wait without an end
    assert line.strip() == WITNESSING, f"the witness ended without hearing every aircraft: {line!r} {witness.stderr.read()}"
    return out, launcher, witness, heard


def wait_for_step(heard: Path, step: int) -> None:
    """Until the witness has heard tick `step`: the run is that far."""
    wait_until(lambda: heard.exists() and latest_tick(read(heard)) >= step, START_TIMEOUT_S, f"the witness to hear tick {step}",
               seen=lambda: latest_tick(read(heard)) if heard.exists() else "no witness file")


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


KILL_STEP = 75
"""The issue's case: uav3 killed 1.5 s into the default scenario's 40 s (step 75 of 2000)."""


def test_an_aircraft_killed_from_outside_is_lost_and_the_others_fly_to_the_end(tmp_path, processes, dds_env):
    duration_s = 40.0
    out, launcher, witness, heard = start_run_and_witness(tmp_path, processes, dds_env, duration_s)
    wait_for_step(heard, KILL_STEP)
    victim = pid_of(launcher, "aircraft", "uav3")
    os.kill(victim, signal.SIGKILL)
    stdout, stderr = launcher.communicate(timeout=300)
    assert launcher.returncode == 1, stderr
    assert f"uav3 (pid {victim}) killed by SIGKILL (status 137) before the run ended" in stderr, stderr
    assert "1 aircraft process(es) failed" in stderr and "ended early" not in stderr, stderr
    # the witness ends by itself once it has heard every survivor's last ack, uav3 marked lost and the end tick
    wait_until(lambda: witness.poll() is not None, 60, "the witness to hear the end of the run",
               seen=lambda: sent_counts(read(heard), IDS))
    assert witness.returncode == 0
    sent = sent_counts(read(heard), IDS)
    run_dir = only_run_dir(out)
    assert "uav3 is lost to the run; the others fly on" in (run_dir / "logs" / "launcher.log").read_text()
    assert "lost aircraft: uav3 at step" in (run_dir / "logs" / "clock.log").read_text()
    assert read_metadata(run_dir)["uavswarm.result"]["end"] == "completed"
    with open(mcap_path_of(run_dir), "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None, "a clean close writes the summary"
        assert summary.statistics.message_count == message_count(run_dir) > 0
        assert len(summary.chunk_indexes) == summary.statistics.chunk_count > 1, "and the chunk index"
    counts = recorded(run_dir)
    steps = load(DEFAULT_SCENARIO, duration_s=duration_s).final_step
    for aircraft in IDS:
        states = counts[f"/{aircraft}/state"]
        assert states == list(range(len(states))), aircraft  # every one, in order
        assert ack_steps(read(heard), aircraft) == list(range(sent[aircraft]["states"])), f"the witness heard every ack of {aircraft}"
        if aircraft == "uav3":
            # An aircraft publishes step k's ack before its state (the ack is on the lockstep's
            # critical path, onboard.OnboardStack.step), so one killed between the two has
            # acknowledged a state it never sent (seen: 357 acknowledged, 356 recorded).
            assert sent[aircraft]["states"] - 1 <= len(states) <= sent[aircraft]["states"], (len(states), sent)
            assert KILL_STEP <= sent[aircraft]["states"] < steps, sent
        else:  # flew to t = 40 s, and everything it sent is recorded
            assert len(states) == sent[aircraft]["states"] == steps + 1, (aircraft, len(states), sent)
            assert len(counts.get(f"/{aircraft}/broadcast", [])) == sent[aircraft]["broadcasts"] > 0, aircraft
    # the summary counts no loss: uav3's counter is from its last diagnostics, and what it sent
    # after them is on neither side
    stats = json.loads(subprocess.run([BIN / "uavswarm", "stats", run_dir, "--json"], check=True, capture_output=True, text=True).stdout)
    assert {a: s["broadcasts_lost"] for a, s in stats["aircraft"].items()} == dict.fromkeys(IDS, 0), stats["aircraft"]
    assert "uav4" in stdout


def test_killed_recorder_loses_at_most_the_chunk_it_was_filling(tmp_path, processes, dds_env):
    duration_s = 600.0
    out, launcher, witness, heard = start_run_and_witness(tmp_path, processes, dds_env, duration_s, "--settle", str(SETTLE_S))
    # By tick 500 the recorder has acknowledged step 500 − W − 1 at least (the clock's window), so
    # it holds over 480 steps of 4 aircraft's states, commands and broadcasts (over 1 MB of records):
    # several CHUNK_BYTES chunks closed and on disk before the kill.
    wait_for_step(heard, 500)
    victim = pid_of(launcher, "recorder")
    children = descendants(launcher.pid)
    os.kill(victim, signal.SIGKILL)
    _stdout, stderr = launcher.communicate(timeout=120)
    sent = stop_witness(witness, heard)
    for aircraft in IDS:
        assert ack_steps(read(heard), aircraft) == list(range(sent[aircraft]["states"])), f"the witness heard every ack of {aircraft}"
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
    steps = load(DEFAULT_SCENARIO, duration_s=duration_s).final_step
    assert all(sent[a]["states"] < steps for a in IDS), "killed mid-run"
