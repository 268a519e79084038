"""One aircraft as one OS process: one node, `aircraft`, in the aircraft's namespace.

    uavswarm-aircraft --scenario FILE --id uavK [--aircraft N] [--duration S] [--mode lockstep|realtime]
                      [--ros-args -r __ns:=/fleet/uavK -p use_sim_time:=true --log-level debug ...]

The node publishes its topics under its own namespace (relative names: `state`, `cmd`,
`broadcast`, `diagnostics`, `ack`; namespace `/uavK` by default, any namespace ending in `/uavK`
with `-r __ns:=...`), and hears the swarm's shared topics in the parent namespace: each
in-neighbour's `<swarm>/uavJ/broadcast` and the clock's `<swarm>/lockstep/tick` (or the recorder's
`<swarm>/swarm/start` in real time). Its parameters are the scenario and its overrides
(`scenario`, `id`, `aircraft`, `duration_s`, `trigger`, `avoidance`, `observer`), `mode`,
`discovery_timeout_s` and `witnesses` (readers outside the run of every aircraft's acks, such as a
test's witness: the aircraft announces readiness only once its ack writer has matched them too, so
they hear every ack from step 0); `use_sim_time` makes the node's ROS clock follow `/clock` (the launcher sets
it in lockstep; the clock it reads is reported in the timing diagnostics as `node_time_s`). The node
only moves messages: the step itself is the `OnboardStack` (the ROS-free agent step as
messages), the same object the in-process runner drives.

Lockstep: on tick k (once the in-neighbour broadcasts of steps ≤ k−1 are here, see
`lockstep.LockstepInbox`) the aircraft steps and acknowledges; a tick past the last step ends it.
Real time: steps at wall-clock times 1/step_s apart from a common start; broadcasts are used as
they arrive; deadline misses (a step starting more than one period late) and timer lateness are
reported in diagnostics. Exit status: 0 after the last step, 1 on a timeout or when the clock
declared this aircraft lost (it was frozen or too slow), 2 on invalid input, 130 when interrupted.

The broadcasts and ticks are taken as CDR bytes (raw subscriptions) and read by `uav_sim_node.codec`,
as the in-process runner reads them; the step's messages go out as the `OnboardStack`'s bytes.
Received broadcasts are checked (`OnboardStack.on_broadcast`, `wire.broadcast_rejection`; bytes
that are not an Odometry count as "malformed"); in
lockstep a broadcast without the run's token (parameter `run_token`, which the launcher draws for
each run) is dropped before the lockstep inbox counts it, so a foreign writer on a neighbour's
topic cannot shift the counts. rclpy 7.1.6 gives no publisher GID per message (its message info
holds source and reception timestamps and sequence numbers only, and the EventsExecutor fails on
message-info callbacks), so writers are identified per message by the token; the graph's endpoint
GIDs are watched as well: every writer on a neighbour's broadcast topic that is not the neighbour's
own aircraft node counts in the `foreign_writers` of the timing diagnostics.

Planned routes (paper 002): the aircraft flies the route the planner node publishes on its
`<swarm>/uavK/reference` (latched). It builds its step only once the route has arrived, and only
then looks for its peers and announces readiness: the clock (or the real-time start) waits for
every aircraft's readiness, so no step is taken before every aircraft holds its route.
"""
from __future__ import annotations

import time

import numpy as np

from .. import codec, wire
from ..agent import build_agent
from ..lockstep import LockstepInbox, parse_tick
from ..onboard import OnboardStack
from ..scenario import Scenario, ScenarioError, add_arguments
from ..topics import READY_STEP
from .runtime import (EXIT_INVALID, LATCHED_QOS, SWARM_QOS, NodeSession, add_witnesses_argument, check_witnesses,
                      exit_process, flush, matched, node_main, parameter_argument, swarm_namespace, topic_in)

REALTIME_LINGER_S = 0.5
TOPIC_TYPES = {"state": wire.Odometry, "cmd": wire.Vector3Stamped, "diagnostics": wire.DiagnosticArray,
               "broadcast": wire.Odometry, "ack": wire.UInt64MultiArray}


class InvalidRoute(ValueError):
    """The message on /uavK/reference does not describe lines and arcs to fly."""


class AircraftProcess:
    def __init__(self, session: NodeSession, scenario: Scenario, aircraft_id: str, mode: str, run_token: int = 0,
                 witnesses: int = 0):
        self.session, self.scenario, self.id, self.mode, self.run_token = session, scenario, aircraft_id, mode, run_token
        self.witnesses = witnesses
        node = session.node
        self.swarm = swarm_namespace(node.get_namespace(), aircraft_id)
        self.stack = None if scenario.flies_routes else self.onboard_stack()
        self.declared_lost = False
        self.inbox = LockstepInbox(s for s, _ in scenario.communication.in_edges[aircraft_id])
        self.publishers = {leaf: node.create_publisher(msg_type, leaf, SWARM_QOS) for leaf, msg_type in TOPIC_TYPES.items()}
        self.subscriptions = [node.create_subscription(wire.Odometry, topic_in(self.swarm, f"{sender}/broadcast"),
                                                       lambda data, s=sender: self.on_broadcast(s, data), SWARM_QOS, raw=True)
                              for sender in self.inbox.in_neighbours]
        if mode == "lockstep":
            self.subscriptions.append(node.create_subscription(wire.UInt64MultiArray, topic_in(self.swarm, "lockstep/tick"),
                                                               self.on_tick, SWARM_QOS, raw=True))
        else:
            self.subscriptions.append(node.create_subscription(wire.Header, topic_in(self.swarm, "swarm/start"), self.on_start, SWARM_QOS))
        self.route = None
        if scenario.flies_routes:
            self.subscriptions.append(node.create_subscription(wire.Path, topic_in(self.swarm, f"{aircraft_id}/reference"),
                                                               self.on_route, LATCHED_QOS))
        self.start_epoch_ns: int | None = None
        self.pending_tick: tuple[int, dict] | None = None
        self.started = False
        self.finished = False
        self.lateness_s: list[float] = []
        self.deadline_misses = 0
        self.wall_start = 0.0
        self.cpu_start = time.process_time()

    def onboard_stack(self, route=None) -> OnboardStack:
        """The aircraft's step (flying `route`, the planner's poses, with planned routes), with the
        scenario's message faults and the run's token."""
        return OnboardStack(build_agent(self.scenario, self.id, route), self.scenario.final_step, self.scenario.faults,
                            self.run_token)

    # -- the planned route --------------------------------------------------------------------
    def on_route(self, msg) -> None:
        if self.route is None:
            self.route = wire.route_poses(msg)[1]

    def receive_route(self, timeout_s: float) -> None:
        """Wait for the planner's route, then build the step that flies it."""
        if not self.session.spin_until(lambda: self.route is not None, timeout_s):
            raise TimeoutError(f"{self.id}: no route on {topic_in(self.swarm, f'{self.id}/reference')} within {timeout_s} s")
        try:
            self.stack = self.onboard_stack(self.route)
        except ValueError as err:
            raise InvalidRoute(f"{self.id}: the route received is not one to fly: {err}") from None
        self.session.logger.info(f"route received: {len(self.route)} poses")

    # -- discovery ----------------------------------------------------------------------------
    def required_matches(self) -> tuple[dict, dict]:
        """Every reader of this aircraft's topics (the recorder; out-neighbours for broadcasts; the
        clock, or in real time the recorder, and the run's witnesses for acks) and every writer it
        listens to. Counted on the writer side: a writer sends only to the readers it has matched."""
        outs = len(self.scenario.out_neighbours(self.id))
        need = {"state": 1, "cmd": 1, "diagnostics": 1, "broadcast": outs + 1, "ack": 1 + self.witnesses}
        return {self.publishers[leaf]: n for leaf, n in need.items()}, {s: 1 for s in self.subscriptions}

    def wait_for_peers(self, timeout_s: float) -> None:
        pubs, subs = self.required_matches()
        if not self.session.spin_until(lambda: matched(pubs, subs), timeout_s):
            raise TimeoutError(f"{self.id}: peers not discovered within {timeout_s} s "
                               f"(readers matched per writer: {self.matched_readers()}, needed: {self.needed_readers(pubs)}; "
                               f"writers matched per subscription: {[s.get_publisher_count() for s in subs]})")
        self.session.logger.info(f"peers matched: readers per writer {self.matched_readers()}")

    def needed_readers(self, pubs: dict) -> str:
        return " ".join(f"{leaf}={pubs[p]}" for leaf, p in self.publishers.items())

    def matched_readers(self) -> str:
        """How many readers each of this aircraft's writers has matched ('state=1 cmd=1 ...'): the
        writer side of discovery, which decides who is sent anything."""
        return " ".join(f"{leaf}={p.get_subscription_count()}" for leaf, p in self.publishers.items())

    # -- lockstep -----------------------------------------------------------------------------
    def announce_ready(self) -> None:
        if not self.started and self.start_epoch_ns is None:
            self.publishers["ack"].publish(wire.ack_message(READY_STEP, 0))

    def on_tick(self, data: bytes) -> None:
        k, announced = parse_tick(codec.decode_uint64_multi_array(data).data, self.scenario.ids)
        self.started = True
        if self.id in announced.lost:
            self.declared_lost = self.finished = True
            return
        if k > self.scenario.final_step:
            self.finished = True
            return
        self.pending_tick = (k, announced)
        self.try_step()

    def on_broadcast(self, sender: str, data: bytes) -> None:
        if self.stack is None:  # no route yet: no step runs before every aircraft has its route, so none of ours
            return
        heard = self.stack.read_broadcast(data)
        if heard is None:
            return
        if self.mode == "realtime":
            self.stack.on_broadcast(sender, heard)
            return
        if self.stack.of_this_run(sender, heard):
            self.inbox.on_broadcast(sender, heard)
            self.try_step()

    def try_step(self) -> None:
        if self.pending_tick is None or not self.inbox.ready(self.pending_tick[1]):
            return
        k, announced = self.pending_tick
        for sender, heard in self.inbox.release(announced):
            self.stack.on_broadcast(sender, heard)
        self.pending_tick = None
        self.publish(self.stack.step(k, self.node_clock() if self.stack.diagnostics_due(k) else None))

    def node_clock(self) -> dict:
        """The node's ROS clock: simulated time from /clock with use_sim_time, else the system clock;
        the writers on the in-neighbours' broadcast topics that are not theirs; and the readers
        each of this aircraft's writers has matched."""
        return {"node_time_s": self.session.node.get_clock().now().nanoseconds * 1e-9, "foreign_writers": self.foreign_writers(),
                "matched_readers": self.matched_readers()}

    def foreign_writers(self) -> int:
        """Writers (by endpoint GID in the ROS graph) on a neighbour's broadcast topic other than
        the neighbour's aircraft node."""
        node, count = self.session.node, 0
        for sender in self.inbox.in_neighbours:
            own = (topic_in(self.swarm, sender), "aircraft")
            count += sum((info.node_namespace, info.node_name) != own
                         for info in node.get_publishers_info_by_topic(topic_in(self.swarm, f"{sender}/broadcast")))
        return count

    def publish(self, outputs) -> None:
        for topic, msg in outputs:
            self.publishers[topic.rsplit("/", 1)[-1]].publish(msg)

    # -- real time ----------------------------------------------------------------------------
    def on_start(self, msg) -> None:
        self.start_epoch_ns = wire.nanoseconds_of(msg.stamp)

    def run_realtime(self) -> None:
        """Step k at wall time start + k·dt, spinning for messages in between. The start is the
        recorder's, common to all aircraft, so every link is up for the same span. The schedule
        is absolute (no drift): a late step is still taken, and counted as a deadline miss when
        it starts more than one period late."""
        dt = self.scenario.step_s
        self.wall_start = time.monotonic() + (self.start_epoch_ns * 1e-9 - time.time())
        self.cpu_start = time.process_time()
        for k in range(self.scenario.final_step + 1):
            deadline = self.wall_start + k * dt
            while (remaining := deadline - time.monotonic()) > 0:
                self.session.spin_once(remaining)
            self.step_realtime(k)
        self.publish_final_diagnostics()
        self.finished = True

    def publish_final_diagnostics(self) -> None:
        """Real time: the last diagnostics wait REALTIME_LINGER_S after the last step, so that the
        neighbours' last broadcasts, late by a host stall, are counted as received."""
        self.session.spin_for(REALTIME_LINGER_S)
        k = self.scenario.final_step
        msg = wire.diagnostics_message(self.stack.agent.time_of(k), self.stack.diagnostics(k, self.timing()))
        self.publishers["diagnostics"].publish(msg)

    def timing(self) -> dict:
        """Real-time health: deadline misses (a step starting over one period late), timer
        lateness percentiles (s), and this process's CPU time and wall time since the start (s)."""
        p50, p99 = np.percentile(self.lateness_s, [50, 99])
        return {"deadline_misses": self.deadline_misses, "lateness_p50_s": float(p50), "lateness_p99_s": float(p99),
                "max_lateness_s": max(self.lateness_s), "cpu_s": time.process_time() - self.cpu_start,
                "wall_elapsed_s": time.monotonic() - self.wall_start, **self.node_clock()}

    def step_realtime(self, k: int) -> None:
        lateness = time.monotonic() - (self.wall_start + k * self.scenario.step_s)
        self.lateness_s.append(lateness)
        self.deadline_misses += lateness > self.scenario.step_s
        last = k == self.scenario.final_step
        timing = self.timing() if self.stack.diagnostics_due(k) else None
        self.publish([(t, m) for t, m in self.stack.step(k, timing)
                      if not t.endswith("/ack") and not (last and t.endswith("/diagnostics"))])

    # -- run ----------------------------------------------------------------------------------
    def run(self, discovery_timeout_s: float) -> None:
        wire.warm_up()
        if self.stack is None:
            self.receive_route(discovery_timeout_s)
        self.wait_for_peers(discovery_timeout_s)
        announcer = self.session.node.create_timer(0.2, self.announce_ready)
        self.announce_ready()
        if not self.session.spin_until(lambda: self.started or self.start_epoch_ns is not None, discovery_timeout_s):
            raise TimeoutError(f"{self.id}: no {'tick' if self.mode == 'lockstep' else 'start'} within {discovery_timeout_s} s of being ready")
        announcer.cancel()
        self.session.logger.info(f"{self.mode} run of {self.scenario.final_step} steps started")
        if self.mode == "lockstep":
            self.session.spin_until(lambda: self.finished)
        else:
            self.run_realtime()
        if self.declared_lost:
            raise TimeoutError(f"{self.id}: declared lost by the clock (stopped or too slow) at step {self.stack.agent.next_step}")
        flush(self.publishers.values())
        self.session.logger.info(f"finished: {self.stack.agent.gate.counters.events} broadcasts sent")


def add_aircraft_arguments(parser) -> None:
    add_arguments(parser, required=False)
    parser.add_argument("--id", help="aircraft id, uavK (parameter id)")
    parser.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep", help="parameter mode")
    parser.add_argument("--discovery-timeout", type=float, default=60.0, help="parameter discovery_timeout_s (s)")
    parser.add_argument("--run-token", type=int, default=0, help="parameter run_token: the number this run's broadcasts carry (0: none)")
    add_witnesses_argument(parser)


def run(session: NodeSession, args, scenario: Scenario) -> int:
    aircraft_id = session.parameter("id", args.id or "")
    mode = session.parameter("mode", args.mode)
    timeout_s = session.parameter("discovery_timeout_s", float(args.discovery_timeout))
    run_token = session.parameter("run_token", int(args.run_token))
    witnesses = session.parameter("witnesses", int(args.witnesses))
    try:
        scenario.spec(aircraft_id)
        if mode not in ("lockstep", "realtime"):
            raise ScenarioError("mode", mode, "lockstep or realtime")
        if not 0 <= run_token < 2**53:
            raise ScenarioError("run_token", run_token, "an integer in [0, 2^53) (0: none)")
        check_witnesses(witnesses)
        process = AircraftProcess(session, scenario, aircraft_id, mode, run_token, witnesses)
    except (ScenarioError, ValueError) as err:
        session.logger.error(f"invalid input: {err}")
        return EXIT_INVALID
    try:
        process.run(timeout_s)
    except InvalidRoute as err:
        session.logger.error(f"invalid input: {err}")
        return EXIT_INVALID
    return 0


def default_namespace(args, argv) -> str:
    """/<id> (the id of -p id:=..., else of --id); a `-r __ns:=...` in the ROS arguments overrides it."""
    aircraft_id = parameter_argument(argv, "id") or args.id
    return f"/{aircraft_id}" if aircraft_id else ""


def main(argv=None) -> int:
    return node_main("aircraft", argv, add_aircraft_arguments, run, namespace_of=default_namespace)


if __name__ == "__main__":
    exit_process(main())
