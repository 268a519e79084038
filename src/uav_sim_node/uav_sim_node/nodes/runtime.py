"""Process plumbing shared by every node process: environment, QoS, one node on one executor,
`--ros-args`, parameters, signals, matching, shutdown.

Measured facts behind the choices: EventsExecutor driven by `spin_once` in the main thread costs
about 0.2 ms CPU per delivered message against 0.55 ms for SingleThreadedExecutor, and
MultiThreadedExecutor degrades to a few Hz at full CPU in this rclpy wheel (7.1.6); discovery is
kept on localhost unless the caller set a range; shutdown goes executor → node → context, since
destroying a node first can spin forever.

Signals: rclpy's own handlers are not installed. SIGINT and SIGTERM set the session's `signal`
(the handler runs in the main thread between spins, which return at least every POLL_S), and
the next `spin_*` call raises `Interrupted`. So how a run ended is what happened: a signal was
received or it was not, whatever the executor was doing at the time.
"""
from __future__ import annotations

import os
import signal
import time
from contextlib import contextmanager
from typing import Callable, Iterable, Iterator, NoReturn, Optional

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

SWARM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=500, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""What is published once and must reach late joiners too (the planner's routes and markers)."""
POLL_S = 0.05
EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130
TEARDOWN_TIMEOUT_S = 3.0
COMPLETED_LINE = "run completed; tearing down"
"""What a node process writes to stderr once its run has succeeded, before rclpy's teardown
(ros_ws/launch/swarm.sh reads it). Not through the ROS logger: under `--log-level warn` that
would drop it, and a process that hung after completing would fail the run."""


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived; `str()` names the signal."""


def configure_environment() -> None:
    """Keep discovery on this host unless a scenario or test asked for more."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def split_ros_args(argv: list[str]) -> list[str]:
    """The arguments meant for argparse: `argv` without its `--ros-args ... [--]` sections."""
    from rclpy.utilities import remove_ros_args

    return remove_ros_args(args=["program", *argv])[1:]


class NodeSession:
    """One rclpy context, one node, an EventsExecutor, and the signal that ends the process."""

    def __init__(self, node, executor):
        self.node = node
        self.executor = executor
        self.signal: Optional[str] = None
        self.exit_status = EXIT_FAILED
        """What the process exits with if its teardown hangs (`teardown_watchdog`): the caller sets
        it to its result before leaving the session; a failure until then."""

    @property
    def logger(self):
        return self.node.get_logger()

    def parameter(self, name: str, default):
        """Declare `name` with `default` (what the command line gave) and return its value: a
        `--ros-args -p name:=value` overrides the default, as for any ROS 2 node."""
        return self.node.declare_parameter(name, default).value

    def spin_once(self, timeout_s: float) -> None:
        self._raise_if_interrupted()
        self.executor.spin_once(timeout_sec=max(0.0, min(timeout_s, POLL_S)))
        self._raise_if_interrupted()

    def spin_until(self, done: Callable[[], bool], timeout_s: Optional[float] = None) -> bool:
        """Spin until `done()`; False on timeout; `Interrupted` on SIGINT/SIGTERM."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not done():
            if deadline is not None and time.monotonic() > deadline:
                return False
            self.spin_once(POLL_S if deadline is None else deadline - time.monotonic())
        return True

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while (remaining := end - time.monotonic()) > 0:
            self.spin_once(remaining)

    def _raise_if_interrupted(self) -> None:
        if self.signal is not None:
            raise Interrupted(self.signal)

    def _on_signal(self, signum, _frame) -> None:
        self.signal = signal.Signals(signum).name


@contextmanager
def node_session(name: str, ros_argv: list[str], namespace: str = "") -> Iterator[NodeSession]:
    """The node `name` in `namespace` (a `-r __ns:=...` in `ros_argv` overrides it), torn down in
    the safe order. `ros_argv` is the process's whole argument list: rclpy takes its `--ros-args`."""
    configure_environment()
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.context.Context()
    rclpy.init(args=["program", *ros_argv], context=context, signal_handler_options=SignalHandlerOptions.NO)
    executor = EventsExecutor(context=context)
    node = rclpy.create_node(name, namespace=namespace, context=context)
    executor.add_node(node)
    session = NodeSession(node, executor)
    previous = {s: signal.signal(s, session._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield session
    finally:
        with teardown_watchdog(session):
            executor.shutdown()
            node.destroy_node()
            if context.ok():
                rclpy.shutdown(context=context)
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextmanager
def teardown_watchdog(session: NodeSession, timeout_s: float = TEARDOWN_TIMEOUT_S) -> Iterator[None]:
    """Exit the process with `session.exit_status` if the teardown inside has not returned
    within `timeout_s`. Seen on loaded machines: processes still running seconds after their run
    had completed, in the destruction of rclpy's objects (`exit_process` skips the part of it that
    the interpreter's finalisation does; this bounds the part that the teardown does). Everything a
    run produces is durable before the teardown starts, so cutting it short loses nothing; peers
    see the participant leave by its lease expiring instead of by its goodbye. A teardown blocked
    in native code that holds the GIL is beyond a Python thread: the launcher's grace period ends it."""
    import sys
    import threading

    def give_up() -> None:
        session.logger.warning(f"teardown did not finish within {timeout_s:g} s: exiting without it")
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(session.exit_status)

    watchdog = threading.Timer(timeout_s, give_up)
    watchdog.daemon = True
    watchdog.start()
    try:
        yield
    finally:
        watchdog.cancel()


def exit_process(status: int) -> NoReturn:
    """End a node process with `status`, skipping the interpreter's finalisation. Measured on
    loaded machines: the final garbage collection, destroying rclpy's and Fast DDS's objects, took
    seconds after a run had completed (py-spy: `gc_collect_main` in rclpy's destructors), long
    enough for the launcher to find the process still running and kill it. Everything the process
    produces is written, acknowledged and torn down in order before this (`node_session`)."""
    import ctypes
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    ctypes.CDLL(None).fflush(None)  # the C streams rcutils logs to
    os._exit(status)


def matched(publishers: dict, subscriptions: dict) -> bool:
    """`publishers`: publisher → subscribers it needs; `subscriptions`: subscription → publishers it needs."""
    return (all(p.get_subscription_count() >= n for p, n in publishers.items())
            and all(s.get_publisher_count() >= n for s, n in subscriptions.items()))


def flush(publishers: Iterable, timeout_s: float = 2.0) -> None:
    """Wait until reliable readers acknowledged what was published, so an exit loses nothing."""
    from rclpy.duration import Duration

    for publisher in publishers:
        publisher.wait_for_all_acked(Duration(seconds=timeout_s))


def swarm_namespace(node_namespace: str, aircraft_id: str) -> str:
    """The namespace the swarm's shared topics live in: the aircraft's namespace without its last
    component `/<aircraft_id>` ('/' for '/uav1', '/fleet' for '/fleet/uav1'). ValueError when the
    namespace does not end in the aircraft's id (its topics would not be where the others look)."""
    head, _, last = node_namespace.rstrip("/").rpartition("/")
    if last != aircraft_id:
        raise ValueError(f"namespace = {node_namespace!r}: expected one ending in /{aircraft_id} (the aircraft's id)")
    return head or "/"


def topic_in(namespace: str, relative: str) -> str:
    """`relative` under `namespace`, fully qualified."""
    return f"{namespace.rstrip('/')}/{relative}"


def add_witnesses_argument(parser) -> None:
    parser.add_argument("--witnesses", type=int, default=0,
                        help="parameter witnesses: readers outside the run of every aircraft's acks and the clock's ticks "
                             "(a test's witness, say) that the run waits for before step 0, as it waits for its own")


def check_witnesses(witnesses: int) -> None:
    from ..scenario import ScenarioError

    if witnesses < 0:
        raise ScenarioError("witnesses", witnesses, "a whole number of readers, 0 or more")


def parameter_argument(argv: list[str], name: str) -> Optional[str]:
    """The value of `-p name:=value` (or `--param`) in the `--ros-args` sections of `argv`, the last one given."""
    value = None
    for flag, item in zip(argv, argv[1:]):
        if flag in ("-p", "--param") and item.startswith(f"{name}:="):
            value = item.split(":=", 1)[1]
    return value


def node_main(name: str, argv: Optional[list[str]], add_arguments: Callable, run: Callable,
              namespace_of: Callable = lambda _args, _argv: "") -> int:
    """The `main()` of every node process: parse the command line (without its `--ros-args`), open
    the node, load the scenario from its parameters, `run(session, args, scenario)`.

    Exit status: what `run` returns (0), 1 on a TimeoutError it raises, 2 on an invalid scenario,
    130 on SIGINT/SIGTERM. A run that succeeded says so on stderr (COMPLETED_LINE) before the
    teardown: everything it produced is written and acknowledged by then, so the launcher does
    not fail a run for a process that hangs after it (see `teardown_watchdog`), whatever the log level."""
    import argparse
    import sys

    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog=f"uavswarm-{name}", description=f"the {name} process of a uavswarm run "
                                     "(ROS 2 arguments after --ros-args)")
    add_arguments(parser)
    args = parser.parse_args(split_ros_args(argv))
    with node_session(name, argv, namespace_of(args, argv)) as session:
        session.exit_status = _run_node(session, args, run)
        if session.exit_status == EXIT_OK:
            print(f"[{session.node.get_fully_qualified_name()}]: {COMPLETED_LINE}", file=sys.stderr, flush=True)
    return session.exit_status


def _run_node(session: NodeSession, args, run: Callable) -> int:
    from ..scenario import ScenarioError

    try:
        scenario = scenario_from_parameters(session, args)
    except ScenarioError as err:
        session.logger.error(f"invalid input: {err}")
        return EXIT_INVALID
    try:
        return run(session, args, scenario)
    except Interrupted as err:
        session.logger.info(f"stopped by {err}")
        return EXIT_INTERRUPTED
    except TimeoutError as err:
        session.logger.error(str(err))
        return EXIT_FAILED


def scenario_from_parameters(session: NodeSession, args):
    """The scenario and its overrides as ROS parameters (`scenario`, `aircraft`, `duration_s`,
    `trigger`, `avoidance`, `observer`), their defaults from the command line; 0 or '' for an
    override: the scenario's own value."""
    from ..scenario import ScenarioError, load

    path = session.parameter("scenario", args.scenario or "")
    aircraft = session.parameter("aircraft", args.aircraft or 0)
    duration_s = session.parameter("duration_s", float(args.duration or 0.0))
    overrides = {key: session.parameter(key, getattr(args, key) or "") or None for key in ("trigger", "avoidance", "observer", "faults")}
    if not path:
        raise ScenarioError("scenario", path, "a scenario YAML file (--scenario FILE or -p scenario:=FILE)")
    return load(path, aircraft or None, duration_s or None, **overrides)
