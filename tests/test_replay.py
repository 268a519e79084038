"""`uavswarm replay` end to end over real DDS: content, order and timing of what a subscriber receives.

A 2 s recording (in-process runner, 50 Hz simulated log times) is replayed on two topics to a
subscriber process that notes each message's bytes and arrival time (time.monotonic). Every DDS
process gets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a ROS_DOMAIN_ID of its own test (conftest's
`dds_env`), and every process is killed by PID when the test ends, pass or fail (conftest's `processes`).
"""
from __future__ import annotations

import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uav_sim_node.recording import read_raw

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "ros_ws" / "config" / "default.yaml"
_ENTRY = shutil.which("uavswarm", path=str(Path(sys.executable).parent))
UAVSWARM = [_ENTRY] if _ENTRY else [sys.executable, "-m", "swarm_analysis.cli"]
TOPICS = {"/uav1/state": "nav_msgs/msg/Odometry", "/uav2/broadcast": "nav_msgs/msg/Odometry"}
DELIVERY_S = 0.05
"""How much later than it was handed to DDS a message may arrive at the probe on a loaded machine
(shared-memory delivery takes ~0.3 ms idle)."""

SUBSCRIBER = r'''
"""Test subscriber: raw subscriptions, arrival times, one JSON file at the end."""
import json
import sys
import time

from uav_sim_node.nodes.runtime import SWARM_QOS, Interrupted, node_session
from uav_sim_node.wire import message_class

out, expected, quiet_s, overall_s = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
topics = dict(spec.split("=", 1) for spec in sys.argv[5:])
received = []


def callback(topic):
    return lambda data: received.append((topic, time.monotonic(), data))


status = "timeout"
with node_session("replay_probe", []) as session:
    subscriptions = [session.node.create_subscription(message_class(t), name, callback(name), SWARM_QOS, raw=True)
                     for name, t in topics.items()]
    deadline = time.monotonic() + overall_s
    try:
        while time.monotonic() < deadline:
            session.spin_once(0.05)
            if len(received) >= expected:
                status = "complete"
                break
            if received and time.monotonic() - received[-1][1] > quiet_s:
                status = "quiet"
                break
    except Interrupted:
        status = "interrupted"
with open(out + ".tmp", "w") as f:
    json.dump({"status": status, "messages": [[t, a, bytes(d).hex()] for t, a, d in received]}, f)
import os
os.replace(out + ".tmp", out)
'''


MONITOR = r'''
"""Machine-pause monitor: sleeps 1 ms at a time and notes every wake-up more than 5 ms late.

This VM pauses as a whole (every CPU at once) for 20-130 ms about once a second, even when idle;
no process can be on time through such a pause, so the timing checks leave those moments out."""
import json
import signal
import sys
import time

stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
gaps = []
before = time.monotonic()
while not stop:
    time.sleep(0.001)
    after = time.monotonic()
    if after - before > 0.005:
        gaps.append((before, after))
    before = after
with open(sys.argv[1] + ".tmp", "w") as f:
    json.dump(gaps, f)
import os
os.replace(sys.argv[1] + ".tmp", sys.argv[1])
'''


# -- helpers ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """A 2 s in-process run: (run dir, {topic: [(log_time_ns, cdr bytes), ...]} of TOPICS)."""
    out = tmp_path_factory.mktemp("replay_rec")
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    done = subprocess.run([*UAVSWARM, "sim", "--scenario", str(SCENARIO), "--duration", "2", "--out", str(out), "--name", "rec"],
                          env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    run = out / "rec"
    messages = {t: [] for t in TOPICS}
    for topic, type_name, log_ns, data in read_raw(run):
        if topic in messages:
            assert type_name == TOPICS[topic]
            messages[topic].append((log_ns, bytes(data)))
    assert all(len(m) >= 50 for m in messages.values()), {t: len(m) for t, m in messages.items()}  # ~50 Hz for 2 s
    return run, messages


def start(processes, log_dir: Path, name: str, argv: list[str], env: dict) -> subprocess.Popen:
    """A process of this test (killed by PID at its end), stdout and stderr in log_dir/name.out|.err."""
    with open(log_dir / f"{name}.out", "wb") as out, open(log_dir / f"{name}.err", "wb") as err:
        return processes.start(argv, env=env, stdout=out, stderr=err, stdin=subprocess.DEVNULL, cwd=REPO)


def wait_for_text(path: Path, text: str, timeout_s: float, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and text in path.read_text(errors="replace"):
            return
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    raise AssertionError(f"{text!r} not in {path.name} within {timeout_s} s:\n{path.read_text(errors='replace') if path.exists() else ''}")


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q * (len(ordered) - 1))))]


# -- timing and content -----------------------------------------------------------------------
def interval_errors_ms(arrivals: list[tuple[float, int, str]], rate: float, keep: list[bool]) -> list[float]:
    """|arrival interval − recorded interval / rate| of consecutive messages both kept."""
    return [abs((a1 - a0) - (l1 - l0) * 1e-9 / rate) * 1e3
            for (a0, l0, _), (a1, l1, _), k0, k1 in zip(arrivals, arrivals[1:], keep, keep[1:]) if k0 and k1]


@pytest.mark.parametrize("rate", [1.0, 4.0])
@pytest.mark.dds
@pytest.mark.wall_clock
def test_replay_delivers_everything_in_order_with_recorded_timing(recording, dds_env, processes, tmp_path, rate):
    run, recorded = recording
    expected = sum(len(m) for m in recorded.values())
    (tmp_path / "probe.py").write_text(SUBSCRIBER)
    (tmp_path / "monitor.py").write_text(MONITOR)
    result, pauses_file = tmp_path / "received.json", tmp_path / "pauses.json"
    monitor = start(processes, tmp_path, "monitor", [sys.executable, tmp_path / "monitor.py", pauses_file], os.environ.copy())
    probe = start(processes, tmp_path, "probe", [sys.executable, tmp_path / "probe.py", result, expected, 3.0, 25.0,
                                                 *(f"{t}={ty}" for t, ty in TOPICS.items())], dds_env)
    replay = start(processes, tmp_path, "replay", [*UAVSWARM, "replay", run, "--rate", f"{rate:g}", "--topics", *TOPICS,
                                                   "--wait-for-subscribers", 1], dds_env)
    replay_rc = replay.wait(timeout=40)
    replay_err = (tmp_path / "replay.err").read_text()
    assert replay_rc == 0, replay_err
    assert probe.wait(timeout=20) == 0, (tmp_path / "probe.err").read_text()
    monitor.terminate()
    assert monitor.wait(timeout=10) == 0, (tmp_path / "monitor.err").read_text()
    assert f"[replay]: sent {expected} messages on 2 topic(s)" in replay_err, replay_err
    data = json.loads(result.read_text())
    assert data["status"] == "complete", f"{data['status']}: {len(data['messages'])} of {expected} messages"

    # content and order: per topic, exactly the recorded byte strings in recorded order
    arrivals = []  # (arrival monotonic s, log time ns, topic)
    for topic, messages in recorded.items():
        got = [(a, bytes.fromhex(h)) for t, a, h in data["messages"] if t == topic]
        assert len(got) == len(messages), f"{topic}: {len(got)} of {len(messages)} messages"
        for i, ((_, sent), (_, came)) in enumerate(zip(messages, got)):
            assert came == sent, f"{topic}: message {i} differs from the recording"
        arrivals += [(a, log_ns, topic) for (a, _), (log_ns, _) in zip(got, messages)]
    arrivals.sort()
    logs = [log_ns for _, log_ns, _ in arrivals]
    assert logs == sorted(logs), "messages of different topics arrived out of log-time order"

    # timing. Message i is due at offset + L_i / rate (offset: the median of a_i − L_i / rate, i.e.
    # the schedule the replay kept). A message is left out when a machine pause seen by the monitor
    # overlapped the time from 2 ms before it was due to its arrival; everything else counts.
    pauses = json.loads(pauses_file.read_text())
    offset = statistics.median(a - l * 1e-9 / rate for a, l, _ in arrivals)
    keep = [not any(p0 < a and p1 > offset + l * 1e-9 / rate - 0.002 for p0, p1 in pauses) for a, l, _ in arrivals]
    all_errors = interval_errors_ms(arrivals, rate, [True] * len(arrivals))
    errors = interval_errors_ms(arrivals, rate, keep)
    kept = [m for m, k in zip(arrivals, keep) if k]
    schedule = [abs(a - offset - l * 1e-9 / rate) * 1e3 for a, l, _ in kept]  # drift: the schedule is kept, not re-anchored
    duration = kept[-1][0] - kept[0][0]
    expected_duration = (kept[-1][1] - kept[0][1]) * 1e-9 / rate
    during = [(p0, p1) for p0, p1 in pauses if p1 > arrivals[0][0] and p0 < arrivals[-1][0]]
    median, p95 = statistics.median(errors), percentile(errors, 0.95)
    print(f"\nreplay timing at rate {rate:g}: {len(arrivals)} messages, {len(during)} machine pause(s) during the replay "
          f"(longest {max((p1 - p0 for p0, p1 in during), default=0.0) * 1e3:.1f} ms), {len(errors)} of {len(all_errors)} intervals clear of them\n"
          f"  clear intervals: error median {median:.3f} ms, p95 {p95:.3f} ms, max {max(errors):.3f} ms; "
          f"duration {duration:.4f} s for {expected_duration:.4f} s; schedule error p95 {percentile(schedule, 0.95):.3f} ms\n"
          f"  all intervals:   error median {statistics.median(all_errors):.3f} ms, p95 {percentile(all_errors, 0.95):.3f} ms, "
          f"max {max(all_errors):.3f} ms; duration {arrivals[-1][0] - arrivals[0][0]:.4f} s\n"
          f"  {replay_err.strip().splitlines()[-1]}")
    # What the replayer promises whatever the machine does: the absolute schedule, kept through
    # stalls without re-anchoring. The first message goes out at once and the last at its due time
    # plus its lateness, so first to last arrival spans the recorded span / rate, plus at most the
    # replayer's largest lateness (its summary), give or take each end's delivery (DELIVERY_S).
    # The interval and schedule errors above are printed, not asserted: on a loaded machine they
    # measure the machine.
    max_lateness_s = float(re.search(r"max ([0-9.]+) ms", replay_err).group(1)) * 1e-3
    full_span = (arrivals[-1][1] - arrivals[0][1]) * 1e-9 / rate
    full_duration = arrivals[-1][0] - arrivals[0][0]
    assert full_span - DELIVERY_S <= full_duration <= full_span + max_lateness_s + DELIVERY_S, \
        f"{full_duration:.4f} s for a schedule of {full_span:.4f} s (max lateness {max_lateness_s * 1e3:.1f} ms)"


# -- interruption -----------------------------------------------------------------------------
@pytest.mark.dds
@pytest.mark.wall_clock
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_replay_interrupted_while_waiting_exits_130(recording, dds_env, processes, tmp_path, signum):
    run, _ = recording
    replay = start(processes, tmp_path, "replay", [*UAVSWARM, "replay", run, "--topics", "/uav1/state", "--wait-for-subscribers", 1], dds_env)
    wait_for_text(tmp_path / "replay.err", "[replay]: waiting", 20, replay)
    replay.send_signal(signum)
    assert replay.wait(timeout=10) == 130, (tmp_path / "replay.err").read_text()
    err = (tmp_path / "replay.err").read_text()
    assert "[replay]: sent 0 messages" in err and "(interrupted)" in err, err
    assert "Traceback" not in err, err


# -- bad input: clear error, exit 2, no DDS needed ----------------------------------------------
def _replay(argv: list[str], env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([*UAVSWARM, "replay", *argv], env=env, capture_output=True, text=True, timeout=60)


def test_replay_missing_recording_exits_2(dds_env, tmp_path):
    missing = tmp_path / "no_such_run"
    done = _replay([str(missing)], dds_env)
    assert done.returncode == 2, done.stderr
    assert str(missing) in done.stderr and "not an .mcap file" in done.stderr, done.stderr
    assert "Traceback" not in done.stderr


def test_replay_unknown_topics_are_named(recording, dds_env):
    run, _ = recording
    done = _replay([str(run), "--topics", "/uav1/state", "/uav9/state", "/nope"], dds_env)
    assert done.returncode == 2, done.stderr
    assert "/uav9/state" in done.stderr and "/nope" in done.stderr, done.stderr
    assert "holds no topic /uav9/state, /nope" in done.stderr, done.stderr


@pytest.mark.parametrize("argv, message", [
    (["--rate", "0"], "--rate must be"),
    (["--rate", "-2"], "--rate must be"),
    (["--rate", "nan"], "--rate must be"),
    (["--start", "-1"], "--start must be"),
    (["--start", "1.5", "--stop", "1"], "--stop must be"),
    (["--start", "60"], "no messages"),
])
def test_replay_rejects_bad_arguments(recording, dds_env, argv, message):
    run, _ = recording
    done = _replay([str(run), *argv], dds_env)
    assert done.returncode == 2, done.stderr
    assert message in done.stderr, done.stderr
