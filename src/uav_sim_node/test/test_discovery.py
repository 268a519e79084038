"""The discovery-server helpers the launcher uses, against sockets this test holds (no DDS)."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import time

import pytest

from uav_sim_node.discovery import cpu_seconds, free_udp_port, listening, server_paths, udp_port_free, wait_listening


@pytest.fixture
def held_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as holder:
        holder.bind(("127.0.0.1", 0))
        yield holder.getsockname()[1]


def test_a_held_port_is_busy_and_seen_listening_by_its_owner_only(held_port):
    assert not udp_port_free("127.0.0.1", held_port)
    assert listening(os.getpid(), "127.0.0.1", held_port)
    assert not listening(os.getppid(), "127.0.0.1", held_port)


def test_a_free_port_is_free_and_nobody_listens_on_it():
    port = free_udp_port("127.0.0.1")
    assert udp_port_free("127.0.0.1", port)
    assert not listening(os.getpid(), "127.0.0.1", port)


def test_wait_ends_false_when_the_process_ends_first():
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    started = time.monotonic()
    assert not wait_listening(child.pid, "127.0.0.1", free_udp_port("127.0.0.1"), timeout_s=5.0)
    assert time.monotonic() - started < 1.0


def test_cpu_seconds_grow_with_work():
    before = cpu_seconds(os.getpid())
    end = time.process_time() + 0.1
    while time.process_time() < end:
        pass
    assert cpu_seconds(os.getpid()) - before >= 0.05  # clock ticks are 10 ms: 0.1 s of work shows as ≥ 0.09 s


def test_the_server_ships_with_this_python():
    binary, libraries = server_paths()
    assert os.access(binary, os.X_OK)
    assert any(any(p.glob("libfastrtps.so*")) for p in libraries)
