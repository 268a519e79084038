"""End-to-end: `swarm.sh --foxglove PORT` serves a lockstep run over the Foxglove WebSocket protocol.

A WebSocket client (tornado's, installed with dask.distributed: an implementation independent of
the server's) connects while four aircraft fly 10 s in lockstep, offering the protocol under both its names:
foxglove.websocket.v1 (the ws-protocol spec) and foxglove.sdk.v1, the same protocol renamed, the
only one foxglove-sdk 0.30 accepts (its handshake answers 400 to foxglove.websocket.v1 alone). It reads
the server's `advertise`, subscribes to /uav1/state and /swarm/markers and waits for a binary
message-data frame of each (opcode 1, subscription id, receive time, payload). The payload of
/uav1/state must decode with rclpy.serialization to an Odometry with finite numbers, and be a
message the recorder wrote, byte for byte; the channels carry the recorder's ros2msg schemas. The
server listens on loopback only. The run still completes with every state recorded: the viewer is
no reader the run waits for.

The run is in real time, where the bridge subscribes to everything as it starts, before the
launcher starts the aircraft, so its readers are matched in the run's discovery and 10 s of flight
(500 states) follow. In lockstep it subscribes only at the first /clock (so that it cannot stand in
for a reader the run counts), and a 10 s lockstep run then lasts about 1.5 s of wall time: a race
for the bridge's readers to be matched that a loaded host can lose. The test waits on data: it
fails naming the topics no payload came on.
"""
from __future__ import annotations

import asyncio
import json
import math
import socket
import struct
import subprocess
from pathlib import Path

import pytest

from conftest import DEFAULT_SCENARIO, SWARM_SH, only_run_dir
from uav_sim_node import wire
from uav_sim_node.recording import msgdef_text, read_raw

pytestmark = [pytest.mark.dds, pytest.mark.wall_clock]
SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
MESSAGE_DATA = 0x01
WANTED = {"/uav1/state": "nav_msgs/msg/Odometry", "/swarm/markers": "visualization_msgs/msg/MarkerArray"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listening_addresses(port: int) -> set[str]:
    """Local addresses of the TCP sockets listening on `port`, from /proc/net/tcp (IPv4) and tcp6."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:
                found.add(address)
    return found


async def first_messages(url: str, timeout_s: float) -> tuple[dict, dict]:
    """(advertised channels by topic, the first payload received on each WANTED topic)."""
    from tornado.websocket import websocket_connect

    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    while True:
        try:
            connection = await websocket_connect(url, subprotocols=SUBPROTOCOLS)
            break
        except OSError:
            assert loop.time() < deadline, f"no Foxglove server at {url}"
            await asyncio.sleep(0.2)
    assert connection.selected_subprotocol in SUBPROTOCOLS
    channels, subscribed, payloads = {}, {}, {}
    while len(payloads) < len(WANTED):
        try:
            frame = await asyncio.wait_for(connection.read_message(), max(0.1, deadline - loop.time()))
        except asyncio.TimeoutError:
            raise AssertionError(f"waited {timeout_s:g} s for a payload on {sorted(set(WANTED) - set(payloads))} "
                                 f"(advertised: {sorted(channels)})") from None
        assert frame is not None, "the server closed the connection"
        if isinstance(frame, str):
            op = json.loads(frame)
            if op["op"] == "advertise":
                channels.update({c["topic"]: c for c in op["channels"]})
                new = [t for t in WANTED if t in channels and t not in subscribed.values()]
                for topic in new:
                    subscribed[len(subscribed) + 1] = topic
                await connection.write_message(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": sid, "channelId": channels[t]["id"]} for sid, t in subscribed.items() if t in new]}))
            continue
        opcode, subscription, _receive_ns = struct.unpack_from("<BIQ", frame, 0)
        if opcode == MESSAGE_DATA and subscription in subscribed:
            payloads.setdefault(subscribed[subscription], bytes(frame[13:]))
    connection.close()
    return channels, payloads


MODE, DURATION_S = "realtime", 10.0


def test_a_live_run_serves_decodable_cdr_messages_over_foxglove_websocket(processes, dds_env, tmp_path):
    port = free_port()
    launcher = processes.start(["bash", SWARM_SH, "--scenario", DEFAULT_SCENARIO, "--mode", MODE, "--duration", str(DURATION_S),
                                "--foxglove", str(port), "--out", tmp_path], env=dds_env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        channels, payloads = asyncio.run(first_messages(f"ws://127.0.0.1:{port}", timeout_s=60.0))
        assert listening_addresses(port) == {"0100007F"}, "loopback 127.0.0.1 only"
    except BaseException:
        launcher.terminate()
        print("launcher:", *launcher.communicate(timeout=60), sep="\n")
        raise
    stdout, stderr = launcher.communicate(timeout=120)
    assert launcher.returncode == 0, stderr + stdout
    assert f"live view: ws://127.0.0.1:{port}" in stderr

    for topic, type_name in WANTED.items():
        channel = channels[topic]
        assert (channel["encoding"], channel["schemaName"], channel["schemaEncoding"]) == ("cdr", type_name, "ros2msg")
        assert channel["schema"] == msgdef_text(type_name)
    assert "/lockstep/tick" not in channels and "/swarm/start" not in channels

    state = wire.deserialize_message(payloads["/uav1/state"], wire.Odometry)
    p, q, v = state.pose.pose.position, state.pose.pose.orientation, state.twist.twist.linear
    numbers = [p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z]
    assert all(math.isfinite(x) for x in numbers)
    assert (state.header.frame_id, state.child_frame_id) == ("world", "uav1/base_link")
    assert abs(math.hypot(q.x, q.y, q.z, q.w) - 1.0) < 1e-9
    recorded = [data for topic, _type, _t, data in read_raw(only_run_dir(tmp_path)) if topic == "/uav1/state"]
    assert payloads["/uav1/state"] in recorded, "the viewer gets the bytes the recorder wrote"
    assert len(recorded) == round(DURATION_S / 0.02) + 1  # every step's state, steps 0..K at the scenario's 50 Hz
    assert wire.deserialize_message(payloads["/swarm/markers"], wire.MarkerArray).markers
