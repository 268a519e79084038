"""The lockstep clock, node `lockstep_clock` in the swarm's namespace: publishes tick k on
`lockstep/tick` (with every aircraft's broadcast count, see `lockstep.py`) and t_k on `/clock`
once every aircraft acknowledged step k−1 (`uavK/ack`) and the recorder (`recorder/ack`) is no
more than RECORDER_WINDOW_STEPS behind, and a tick past the last step to end the run.

    uavswarm-clock --scenario FILE [--aircraft N] [--duration S] [--ros-args -r __ns:=/fleet ...]

`/clock` is absolute, as ROS 2's time source reads it (remap it to run two swarms on one domain).
It starts when every aircraft and the recorder announced readiness (an ack with step 2^64−1,
sent once they discovered all their peers) and its tick writer has matched every aircraft, the
recorder and the run's `witnesses` (parameter: readers outside the run, such as a test's witness),
so no message of step 0 meets an unmatched reader.

A dead or frozen aircraft does not stop the run: one that has not acknowledged a step
`faults.lost_after_s` after its tick is declared lost (logged as a warning, marked in every later
tick, see `lockstep.py`), and the clock goes on with the others. The lost aircraft and the step
they missed are in the clock's last log line.
"""
from __future__ import annotations

import time

from .. import codec, wire
from ..lockstep import LostWatch, tick_data
from ..scenario import ScenarioError, add_arguments
from ..topics import READY_STEP
from .runtime import (EXIT_INVALID, SWARM_QOS, NodeSession, add_witnesses_argument, check_witnesses, exit_process, flush,
                      node_main)

RECORDER = "recorder"
RECORDER_WINDOW_STEPS = 10
"""How many steps the recorder may lag. Tick k+1 needs every aircraft's ack of step k but only
the recorder's ack of step k − W: the recorder leaves the critical path of a step, and since
each writer sends at most one message per topic per step, at most W + 1 messages per writer are
unrecorded, far inside the KEEP_LAST(500) history, so the reliable readers lose nothing. The
recorder learns the last broadcast counts from the end tick and closes once it holds them all."""


class LockstepClock:
    def __init__(self, session: NodeSession, scenario, witnesses: int = 0):
        self.session, self.scenario, self.witnesses = session, scenario, witnesses
        node = session.node
        self.participants = (*scenario.ids, RECORDER)
        self.clock_publisher = node.create_publisher(wire.Clock, "/clock", SWARM_QOS)
        self.tick_publisher = node.create_publisher(wire.UInt64MultiArray, "lockstep/tick", SWARM_QOS)
        self.broadcasts_sent: dict[str, int] = {}
        self.ready: set[str] = set()
        self.acked: dict[int, set[str]] = {}
        self.recorded = -1  # the recorder acknowledges steps in order: its latest is enough
        self.current = -1
        self.watch = LostWatch(scenario.faults.lost_after_s)
        self.subscriptions = [node.create_subscription(wire.UInt64MultiArray, f"{p}/ack", lambda data, p=p: self.on_ack(p, data),
                                                       SWARM_QOS, raw=True)
                              for p in self.participants]

    def on_ack(self, participant: str, data: bytes) -> None:
        """An acknowledgement's CDR bytes, read by the codec: [step, broadcasts sent so far]."""
        msg = codec.decode_uint64_multi_array(data)
        step = int(msg.data[0])
        if step == READY_STEP:
            self.ready.add(participant)
            return
        if participant == RECORDER:
            self.recorded = step
        elif participant not in self.watch.lost:  # a lost aircraft's late acks change nothing
            self.acked.setdefault(step, set()).add(participant)
            self.broadcasts_sent[participant] = int(msg.data[1])
        self.advance()

    def advance(self) -> None:
        while self.may_advance():
            self.acked.pop(self.current, None)
            self.tick(self.current + 1)

    def waiting_for(self) -> list[str]:
        acked = self.acked.get(self.current, set())
        return [a for a in self.scenario.ids if a not in acked and a not in self.watch.lost]

    def may_advance(self) -> bool:
        k, final = self.current, self.scenario.final_step
        if k > final:
            return False
        return not self.waiting_for() and self.recorded >= k - RECORDER_WINDOW_STEPS

    def check_lost(self) -> None:
        """Declare lost the aircraft that kept the clock waiting too long, and go on without them."""
        if 0 <= self.current <= self.scenario.final_step:
            for a in self.watch.overdue(self.current, self.waiting_for(), time.monotonic()):
                self.session.logger.warning(f"{a} lost: no acknowledgement of step {self.current} within "
                                            f"{self.watch.lost_after_s:g} s; going on with the others")
            self.advance()

    def tick(self, k: int) -> None:
        self.current = k
        tick = codec.UInt64MultiArray(tuple(tick_data(k, self.scenario.ids, self.broadcasts_sent, self.watch.lost)))
        self.tick_publisher.publish(codec.encode_uint64_multi_array(tick))
        self.clock_publisher.publish(codec.encode_clock(wire.cdr_stamp(k * self.scenario.step_s)))
        self.watch.ticked(time.monotonic())

    def run(self, discovery_timeout_s: float) -> float:
        """Returns the wall time (s) from tick 0 to the last acknowledgement."""
        tick_readers = len(self.participants) + self.witnesses
        if not self.session.spin_until(lambda: len(self.ready) == len(self.participants)
                                       and self.tick_publisher.get_subscription_count() >= tick_readers, discovery_timeout_s):
            missing = sorted(set(self.participants) - self.ready)
            raise TimeoutError(f"clock: not ready within {discovery_timeout_s} s: {', '.join(missing) or 'tick subscribers'} "
                               f"(tick readers matched: {self.tick_publisher.get_subscription_count()} of {tick_readers})")
        self.session.logger.info(f"starting: tick readers matched {self.tick_publisher.get_subscription_count()} "
                                 f"(needed {tick_readers})")
        start = time.perf_counter()
        self.tick(0)
        self.session.spin_until(lambda: self.check_lost() or self.current > self.scenario.final_step)
        wall = time.perf_counter() - start
        flush([self.tick_publisher, self.clock_publisher])
        return wall


def add_clock_arguments(parser) -> None:
    add_arguments(parser, required=False)
    parser.add_argument("--discovery-timeout", type=float, default=60.0, help="parameter discovery_timeout_s (s)")
    add_witnesses_argument(parser)


def run(session: NodeSession, args, scenario) -> int:
    timeout_s = session.parameter("discovery_timeout_s", float(args.discovery_timeout))
    witnesses = session.parameter("witnesses", int(args.witnesses))
    try:
        check_witnesses(witnesses)
    except ScenarioError as err:
        session.logger.error(f"invalid input: {err}")
        return EXIT_INVALID
    clock = LockstepClock(session, scenario, witnesses)
    wall = clock.run(timeout_s)
    steps = scenario.final_step
    lost = ", ".join(f"{a} at step {k}" for a, k in clock.watch.lost.items()) or "none"
    session.logger.info(f"{steps} steps in {wall:.3f} s ({steps / wall:.1f} steps/s); lost aircraft: {lost}")
    return 0


def main(argv=None) -> int:
    return node_main("lockstep_clock", argv, add_clock_arguments, run)


if __name__ == "__main__":
    exit_process(main())
