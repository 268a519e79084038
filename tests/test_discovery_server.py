"""The launcher's `--discovery server` end to end: a 4-aircraft lockstep run whose processes find
each other through a Fast DDS Discovery Server that the launcher starts and stops.

One 10 s run (module fixture; as long as tests/test_lockstep_e2e.py's in-process run, which it is
compared with) backs the checks: it completes; its recording holds every aircraft's broadcasts,
as many as each aircraft counted sending; it equals the in-process run to 1e-9 (the core
invariant, which must not depend on how endpoints were discovered); and the server process the
launcher logged is gone once the launcher returns. Bad `--discovery` input exits 2 before
any process starts.
"""
from __future__ import annotations

import json
import re
import socket
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import BIN, DEFAULT_SCENARIO, by_topic, recorded_swarm_run, run_swarm
from test_lockstep_e2e import DURATION_S, inprocess_run  # noqa: F401 - the 4-aircraft in-process run, a fixture
from uav_sim_node.scenario import load

pytestmark = [pytest.mark.dds, pytest.mark.wall_clock]
AIRCRAFT = ("uav1", "uav2", "uav3", "uav4")


@pytest.fixture(scope="module")
def server_run(tmp_path_factory):
    return recorded_swarm_run(tmp_path_factory.mktemp("server"), "--scenario", DEFAULT_SCENARIO, "--aircraft", "4",
                              "--mode", "lockstep", "--duration", str(DURATION_S), "--discovery", "server", timeout=120)


def server_pid(run_dir: Path) -> int:
    line = re.search(r"^discovery server pid (\d+) on 127\.0\.0\.1:(\d+)$", (run_dir / "logs" / "launcher.log").read_text(), re.M)
    assert line, "the launcher did not log a discovery server on loopback"
    return int(line.group(1))


def test_the_run_completes_and_the_server_is_gone(server_run):
    run_dir, result = server_run
    assert f"recording: {run_dir}" in result.stdout
    assert "Server is running" in (run_dir / "logs" / "discovery_server.log").read_text()
    pid = server_pid(run_dir)
    try:
        command = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return  # no such process
    assert b"fast-discovery-server" not in command, f"discovery server pid {pid} still runs"


def test_every_broadcast_sent_was_recorded(server_run):
    stats = json.loads(subprocess.run([BIN / "uavswarm", "stats", server_run[0], "--json"], check=True, capture_output=True,
                                      text=True).stdout)
    steps = load(DEFAULT_SCENARIO, duration_s=DURATION_S).final_step
    assert stats["steps"] == steps and set(stats["aircraft"]) == set(AIRCRAFT)
    for aircraft, s in stats["aircraft"].items():
        assert s["broadcasts_sent"] == steps, aircraft  # the default scenario's trigger is periodic: one a step
        assert s["broadcasts"] == s["broadcasts_sent"] and s["broadcasts_lost"] == 0, aircraft
        assert s["delivery_ratio"] == 1.0, aircraft


def test_server_discovered_run_equals_inprocess_run(server_run, inprocess_run):
    distributed, local = by_topic(server_run[0]), by_topic(inprocess_run)
    assert sorted(distributed) == sorted(local) and all(f"/{a}/broadcast" in local for a in AIRCRAFT)
    for topic in local:
        assert len(distributed[topic]) == len(local[topic]), topic
        worst = max(float(np.max(np.abs(a - b))) for a, b in zip(distributed[topic], local[topic]))
        assert worst <= 1e-9, f"{topic}: lockstep (discovery server) and in-process differ by {worst}"


@pytest.mark.parametrize("args, message", [
    (("--discovery", "foo"), "--discovery 'foo': expected simple or server"),
    (("--discovery", "server", "--discovery-port", "70000"), "--discovery-port '70000': expected a UDP port number"),
    (("--discovery-port", "11811"), "--discovery-port needs --discovery server"),
    (("--discovery", "server", "--discovery-host", "localhost"), "'localhost': expected an IPv4 address of this machine"),
])
def test_bad_discovery_options_start_nothing(tmp_path, processes, dds_env, args, message):
    result = run_swarm(processes, dds_env, tmp_path / "runs", "--scenario", DEFAULT_SCENARIO, "--aircraft", "2", *args)
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").iterdir())


def test_a_busy_port_is_refused(tmp_path, processes, dds_env):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as holder:
        holder.bind(("127.0.0.1", 0))
        port = holder.getsockname()[1]
        result = run_swarm(processes, dds_env, tmp_path / "runs", "--scenario", DEFAULT_SCENARIO, "--aircraft", "2",
                           "--discovery", "server", "--discovery-port", str(port))
    assert result.returncode == 2 and f"UDP port {port} on 127.0.0.1 is in use" in result.stderr, result.stderr
    assert not any((tmp_path / "runs").iterdir())
