"""How a process ends is what happened to it. SIGINT and SIGTERM, wherever they land, end the node
session with `Interrupted` and the recorder writes `end: signal SIG...`, `interrupted: true`.

The race this replaces: rclpy's own handler shut the context down between spins, the recorder's
loop then ended another way and its file said `interrupted: false` about 1 run in 15. Here the
signal lands at random moments of a busy executor many times in one process (the mechanism), and
at random moments of a recorder's life in separate processes (the account it writes).
"""
from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time

import pytest

from conftest import DEFAULT_SCENARIO
from waiting import wait_until
from uav_sim_node.recording import read_metadata

pytestmark = [pytest.mark.dds, pytest.mark.wall_clock]

TRIALS = 60
"""In-process trials: a 1-in-15 failure survives 60 of them with probability (14/15)^60 < 2e-2."""

SIGNALLED_SPIN = r'''
import os, random, signal, sys, threading, time
from uav_sim_node.nodes.runtime import POLL_S, Interrupted, node_session
from std_msgs.msg import UInt64MultiArray

trials, random_seed = int(sys.argv[1]), int(sys.argv[2])
rng = random.Random(random_seed)
outcomes = []
with node_session("signal_probe", []) as session:
    publisher = session.node.create_publisher(UInt64MultiArray, "probe", 10)
    session.node.create_subscription(UInt64MultiArray, "probe", lambda msg: sum(range(2000)), 10)
    session.node.create_timer(0.001, lambda: publisher.publish(UInt64MultiArray(data=[1, 2, 3])))  # a busy executor
    for trial in range(trials):
        which = rng.choice([signal.SIGINT, signal.SIGTERM])
        threading.Timer(rng.uniform(0.0, 0.03), os.kill, (os.getpid(), which)).start()
        start = time.monotonic()
        try:
            session.spin_until(lambda: False, timeout_s=5.0)
            outcomes.append("not interrupted")
        except Interrupted as err:
            outcomes.append(f"{err} {time.monotonic() - start:.3f}" if str(err) == which.name else f"wrong {err}")
        session.signal = None
print("\n".join(outcomes))
'''


def test_a_signal_anywhere_in_a_busy_spin_interrupts_it(tmp_path, dds_env):
    probe = tmp_path / "probe.py"
    probe.write_text(SIGNALLED_SPIN)
    done = subprocess.run([sys.executable, probe, str(TRIALS), str(random.randrange(2**31))], env=dds_env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    outcomes = done.stdout.strip().split("\n")
    assert len(outcomes) == TRIALS
    for outcome in outcomes:
        name, _, seconds = outcome.partition(" ")
        assert name in ("SIGINT", "SIGTERM"), outcomes
        assert float(seconds) < 0.03 + 0.5, outcome  # within the signal's delay and a few polls


RECORDER_RUNS = 6


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signalled_recorder_always_records_how_it_ended(tmp_path, dds_env, processes, signum):
    """A recorder alone (no aircraft: it waits for them), signalled at a random moment of up to 1.5 s
    after its file exists, exits 130 with `end: signal ...` in a readable file."""
    rng = random.Random()
    for run in range(RECORDER_RUNS):
        out = tmp_path / f"run{run}"
        recorder = processes.start([sys.executable, "-m", "uav_sim_node.nodes.recorder", "--scenario", DEFAULT_SCENARIO, "--out", out],
                                   env=dds_env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        wait_until(lambda: list(out.glob("*.mcap")), 60, "the recorder's file")  # its node and file exist
        time.sleep(rng.uniform(0.0, 1.5))  # the stimulus: a signal at a random moment of its wait, not a synchronisation
        os.kill(recorder.pid, signum)
        _out, err = recorder.communicate(timeout=30)
        assert recorder.returncode == 130, err
        facts = read_metadata(out)["uavswarm.result"]
        assert facts["end"] == f"signal {signal.Signals(signum).name}" and facts["interrupted"] == "true", (facts, err)
        assert "Traceback" not in err, err


HUNG_TEARDOWN = r'''
import sys, time
from uav_sim_node.nodes.runtime import node_session
with node_session("teardown_probe", []) as session:
    session.node.destroy_node = lambda: time.sleep(120)  # the teardown hangs for good
    session.exit_status = int(sys.argv[1])
print("left the session")
'''


def test_a_teardown_that_hangs_ends_with_the_runs_exit_status(tmp_path, dds_env):
    """A process whose rclpy teardown never returns still exits, with the status it had when the
    session ended, soon after TEARDOWN_TIMEOUT_S and long before the hang would end."""
    from uav_sim_node.nodes.runtime import TEARDOWN_TIMEOUT_S

    probe = tmp_path / "probe.py"
    probe.write_text(HUNG_TEARDOWN)
    start = time.monotonic()
    done = subprocess.run([sys.executable, probe, "7"], env=dds_env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 7, done.stderr
    assert "teardown did not finish" in done.stderr
    assert "left the session" not in done.stdout  # it exited from inside the teardown
    assert time.monotonic() - start < TEARDOWN_TIMEOUT_S + 30.0  # start-up included; the hang is 120 s
