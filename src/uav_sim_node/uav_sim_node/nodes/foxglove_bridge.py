"""The live view, node `foxglove` in the swarm's namespace: serves a run while it flies over the
Foxglove WebSocket protocol (foxglove-sdk), for Foxglove to open at ws://HOST:PORT.

    uavswarm-foxglove --scenario FILE [--aircraft N] [--duration S] [--mode lockstep|realtime]
                      [--port 8765] [--host 127.0.0.1] [--ros-args ...]

Like the recorder it subscribes raw to every swarm topic under the name its subscription resolves
to, and hands the CDR bytes unchanged to one foxglove-sdk channel per topic: `cdr` encoding and
the `ros2msg` schema the recorder writes into its MCAP (`recording.msgdef_text`), so Foxglove
decodes the live run as it decodes the recording. Log times are wall time (a live view).
The lockstep ticks are left out (infrastructure, one per step), and so is the real-time start.

The run must not count the viewer as one of its readers: before they start, the aircraft wait
until their writers have matched as many readers as the run has (recorder, out-neighbours), and
the recorder until its start message has one per aircraft, so an extra reader discovered first
could stand in for a missing one. So the bridge never subscribes to `/swarm/start`, and in
lockstep it subscribes to `/clock` alone (nobody counts its readers) and to the rest at the first
`/clock`, step 0, which the clock sends only once everyone is matched. In real time the start
travels on no topic it may hear, so it subscribes at once; a real-time run tolerates a missed
message (the statistics count them). Its subscriptions are best effort: a viewer that falls
behind loses messages instead of holding a reliable writer's history, and nobody waits for its
acknowledgement, so the run is the same with or without a viewer. The formation markers travel on no topic (the recorder
writes them from the scenario): the bridge builds them the same way and sends them again every
MARKERS_PERIOD_S, so a viewer that connects late still gets them.

The server listens on loopback (127.0.0.1) unless `--host` says otherwise. The protocol has no
authentication: whoever reaches the port sees the run, so expose it deliberately (an SSH tunnel
to the loopback port, or `--host` an address of a trusted network). Ends on SIGINT/SIGTERM: the
launcher stops it with the run.
"""
from __future__ import annotations

import ipaddress
import time

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .. import wire
from ..recording import msgdef_text
from ..runner import run_topics
from ..scenario import add_arguments
from .recorder import resolved_names
from .runtime import EXIT_INVALID, exit_process, node_main

DEFAULT_PORT = 8765
LOOPBACK = "127.0.0.1"
MARKERS = "/swarm/markers"
NOT_VIEWED = ("/lockstep/tick", "/swarm/start")
STARTS_LOCKSTEP = "/clock"
MARKERS_PERIOD_S = 2.0
VIEWER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE)


def ros2_channel(topic: str, type_name: str):
    """A foxglove-sdk channel carrying CDR bytes of `type_name` ('nav_msgs/msg/Odometry')."""
    import foxglove

    schema = foxglove.Schema(name=type_name, encoding="ros2msg", data=msgdef_text(type_name).encode())
    return foxglove.Channel(topic, message_encoding="cdr", schema=schema)


class FoxgloveBridge:
    """Every viewed topic of the run → its channel on the server (channels at once, subscriptions
    when the run allows, see the module docstring)."""

    def __init__(self, session, scenario, mode: str):
        self.session = session
        self.types = {t: type_name for t, type_name in run_topics(scenario).items() if t not in NOT_VIEWED}
        self.names = resolved_names(session.node, self.types)
        self.channels = {topic: ros2_channel(self.names[topic], type_name) for topic, type_name in self.types.items()}
        self.markers = wire.serialize_message(wire.formation_markers(scenario))
        self.subscriptions = {}
        if mode == "lockstep":
            self.subscribe(STARTS_LOCKSTEP)
        else:
            self.subscribe_all()
        self.send_markers()
        self.marker_timer = session.node.create_timer(MARKERS_PERIOD_S, self.send_markers)

    def subscribe(self, topic: str) -> None:
        self.subscriptions[topic] = self.session.node.create_subscription(
            wire.message_class(self.types[topic]), self.names[topic], lambda data: self.forward(topic, data), VIEWER_QOS, raw=True)

    def subscribe_all(self) -> None:
        for topic in self.types:
            if topic != MARKERS and topic not in self.subscriptions:
                self.subscribe(topic)

    def forward(self, topic: str, data: bytes) -> None:
        self.channels[topic].log(bytes(data), log_time=time.time_ns())
        if topic == STARTS_LOCKSTEP and len(self.subscriptions) == 1:
            self.subscribe_all()

    def send_markers(self) -> None:
        self.channels[MARKERS].log(self.markers, log_time=time.time_ns())


def is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return host == "localhost"


def add_bridge_arguments(parser) -> None:
    add_arguments(parser, required=False)
    parser.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep", help="parameter mode")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"WebSocket port (parameter port, default {DEFAULT_PORT})")
    parser.add_argument("--host", default=LOOPBACK, help="address to listen on (parameter host; default loopback only; "
                                                         "the protocol has no authentication)")


def run(session, args, scenario) -> int:
    import foxglove

    port = session.parameter("port", int(args.port))
    host = session.parameter("host", args.host)
    mode = session.parameter("mode", args.mode)
    if not 0 <= port <= 65535 or mode not in ("lockstep", "realtime"):
        session.logger.error(f"invalid input: port = {port}, mode = {mode!r}: expected a TCP port 0-65535 (0: any free one) "
                             "and lockstep or realtime")
        return EXIT_INVALID
    try:
        server = foxglove.start_server(name=f"uavswarm {scenario.name}", host=host, port=port)
    except Exception as err:  # noqa: BLE001 - the SDK raises its own error type for a port in use or a bad address
        session.logger.error(f"invalid input: host = {host!r}, port = {port}: expected an address and port free to listen on ({err})")
        return EXIT_INVALID
    bridge = FoxgloveBridge(session, scenario, mode)
    if not is_loopback(host):
        session.logger.warning(f"serving the run to anyone who reaches {host}:{server.port} (no authentication)")
    session.logger.info(f"Foxglove WebSocket: ws://{host}:{server.port} ({len(bridge.channels)} channels)")
    try:
        session.spin_until(lambda: False)
    finally:
        server.stop()
    return 0


def main(argv=None) -> int:
    return node_main("foxglove", argv, add_bridge_arguments, run)


if __name__ == "__main__":
    exit_process(main())
