"""Fixtures for tests that start real processes: every process runs with discovery on localhost
and a ROS_DOMAIN_ID claimed for the test alone, and is killed by PID when the test ends."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from uav_sim_node.domain import claim, release
from uav_sim_node.recording import read_raw
from uav_sim_node import wire

REPO = Path(__file__).resolve().parents[1]
SWARM_SH = REPO / "ros_ws" / "launch" / "swarm.sh"
DEFAULT_SCENARIO = REPO / "ros_ws" / "config" / "default.yaml"
PAPER001_SCENARIO = REPO / "ros_ws" / "config" / "paper001_formation.yaml"
PAPER002_SCENARIO = REPO / "ros_ws" / "config" / "paper002_threats.yaml"
BIN = Path(sys.executable).parent


NO_PROBE = {"UAVSWARM_PROBE_S": "0"}
"""The launcher's foreign-node probe (3 s a run) is off in the tests' launches: each runs on a domain
claimed for it alone, and tests/test_discovery_hygiene.py probes on purpose (`--probe`)."""


LOG_TAIL_LINES = 25


def log_tails(root: Path) -> list[tuple[str, str]]:
    """(name, last lines) of every process log under `root`: the aircraft's name the readers each
    of their writers had matched, the clock's its tick readers, the launcher's how each process ended."""
    out = []
    for log in sorted(Path(root).rglob("*.log")):
        lines = log.read_text(errors="replace").splitlines()[-LOG_TAIL_LINES:]
        out.append((f"{log.relative_to(root)} (last {len(lines)} lines)", "\n".join(lines)))
    return out


def run_roots(item) -> list[Path]:
    """Where a test's runs wrote their logs: its tmp_path, and the run directories its fixtures
    made (module-scoped recorded runs live under a directory of their own)."""
    roots = []
    for value in getattr(item, "funcargs", {}).values():
        for candidate in (value if isinstance(value, tuple) else (value,)):
            if isinstance(candidate, Path) and candidate.is_dir() and candidate not in roots:
                roots.append(candidate)
    return roots


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A failing DDS test explains itself: its report gets the tails of its runs' process logs."""
    outcome = yield
    report = outcome.get_result()
    if report.failed and report.when in ("setup", "call") and item.get_closest_marker("dds"):
        for root in run_roots(item):
            report.sections.extend(log_tails(root))


@pytest.fixture
def dds_env():
    """Environment for DDS processes: localhost discovery, a domain of this test's own."""
    domain = claim(os.getpid())
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain),
               UAVSWARM_PYTHON=sys.executable, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}", **NO_PROBE)
    try:
        yield env
    finally:
        release(domain)


class Processes:
    """Popen wrapper that remembers every process (and its process group) to kill it at the end."""

    def __init__(self):
        self.started: list[subprocess.Popen] = []

    def start(self, args, **kwargs) -> subprocess.Popen:
        proc = subprocess.Popen([str(a) for a in args], start_new_session=True, **kwargs)
        self.started.append(proc)
        return proc

    def cleanup(self) -> None:
        for proc in self.started:
            if proc.poll() is None:
                try:
                    os.killpg(proc.pid, signal.SIGINT)
                    proc.wait(timeout=10)
                except (ProcessLookupError, subprocess.TimeoutExpired):
                    pass
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()


@pytest.fixture
def processes():
    procs = Processes()
    try:
        yield procs
    finally:
        procs.cleanup()


def descendants(pid: int) -> list[int]:
    """All live descendants of `pid`, from /proc."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    out, stack = [], [pid]
    while stack:
        for child in children.get(stack.pop(), []):
            out.append(child)
            stack.append(child)
    return out


def run_swarm(processes: Processes, env: dict, out: Path, *args, timeout: float = 300) -> subprocess.CompletedProcess:
    proc = processes.start(["bash", SWARM_SH, *args, "--out", out], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    stdout, stderr = proc.communicate(timeout=timeout)
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)


def recorded_swarm_run(out: Path, *args, timeout: float = 300) -> tuple[Path, subprocess.CompletedProcess]:
    """One successful swarm.sh run into `out`, on a domain of its own with localhost discovery,
    every process it started killed afterwards: (its run directory, the launcher's result)."""
    domain = claim(os.getpid())
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain), UAVSWARM_PYTHON=sys.executable,
               **NO_PROBE)
    procs = Processes()
    try:
        result = run_swarm(procs, env, out, *args, timeout=timeout)
    finally:
        procs.cleanup()
        release(domain)
    assert result.returncode == 0, "\n".join([result.stderr + result.stdout, *(f"--- {name}\n{tail}" for name, tail in log_tails(out))])
    return only_run_dir(out), result


def only_run_dir(out: Path) -> Path:
    runs = [p for p in out.iterdir() if p.is_dir()]
    assert len(runs) == 1, runs
    return runs[0]


def numeric(type_name: str, data: bytes) -> np.ndarray:
    """The numbers a message carries (stamp included), for comparison to round-off."""
    msg = wire.deserialize_message(data, wire.message_class(type_name))
    if type_name == "nav_msgs/msg/Odometry":
        p, q, v = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
        return np.array([wire.nanoseconds_of(msg.header.stamp), p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z,
                         *msg.twist.covariance[wire.CORRECTION_SLOTS]])  # a broadcast's reference correction
    if type_name == "geometry_msgs/msg/Vector3Stamped":
        return np.array([wire.nanoseconds_of(msg.header.stamp), msg.vector.x, msg.vector.y, msg.vector.z])
    if type_name == "std_msgs/msg/UInt64MultiArray":
        return np.array(msg.data, dtype=float)
    if type_name == "nav_msgs/msg/Path":  # a planned route: every pose's stamp, position and orientation
        return np.array([[wire.nanoseconds_of(p.header.stamp), p.pose.position.x, p.pose.position.y, p.pose.position.z,
                          p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z, p.pose.orientation.w]
                         for p in msg.poses]).ravel()
    raise AssertionError(type_name)


def by_topic(run: Path) -> dict[str, list[np.ndarray]]:
    out = defaultdict(list)
    for topic, type_name, _t, data in read_raw(run):
        if topic.startswith("/uav") and not topic.endswith("/diagnostics"):
            out[topic].append(numeric(type_name, data))
    return out


def guidance_statuses(run: Path) -> dict[str, list[tuple[float, dict[str, str]]]]:
    """Every `uavK/guidance` diagnostics status of a recording: aircraft → [(t_s, key → value)]."""
    out = defaultdict(list)
    for topic, type_name, t_ns, data in read_raw(run):
        if topic.endswith("/diagnostics"):
            for status in wire.deserialize_message(data, wire.message_class(type_name)).status:
                if status.name.endswith("/guidance"):
                    out[status.name.split("/")[0]].append((t_ns * 1e-9, {kv.key: kv.value for kv in status.values}))
    return dict(out)
