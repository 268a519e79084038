"""The launcher's executor of process faults (`faults.kill`, `faults.freeze`), node `fault_injector`
in the swarm's namespace:

    python -m uav_sim_node.nodes.faults --scenario FILE [overrides] --pid uav1=PID --pid uav2=PID ...

It follows simulated time (the clock's ticks in lockstep, as a reader the clock waits for before step
0, so that a fast run cannot outpace its start-up; in real time the wall time since the recorder's
`swarm/start`) and, at the first time ≥ at_s, sends SIGKILL to a killed aircraft's process, or
SIGSTOP to a frozen one and SIGCONT `for_s` wall seconds later. It hears the clock, so a kill
lands a few steps after at_s in lockstep (the clock runs ahead while the signal is on its way):
a kill is measured, not reproduced step for step. It logs every signal and exits 0 when all are sent.
"""
from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass

from .. import wire
from ..scenario import add_arguments
from .runtime import SWARM_QOS, NodeSession, exit_process, node_main


@dataclass
class Action:
    at_s: float
    aircraft: str
    signal: signal.Signals
    resume_after_s: float = 0.0  # SIGSTOP: SIGCONT this many wall seconds later


def planned_actions(faults) -> list[Action]:
    """The scenario's process faults in time order."""
    actions = [Action(k.at_s, k.aircraft, signal.SIGKILL) for k in faults.kill]
    actions += [Action(f.at_s, f.aircraft, signal.SIGSTOP, f.for_s) for f in faults.freeze]
    return sorted(actions, key=lambda a: a.at_s)


class FaultInjector:
    def __init__(self, session: NodeSession, scenario, pids: dict[str, int], mode: str):
        self.session, self.pids = session, pids
        self.pending = planned_actions(scenario.faults)
        self.resumes: list[tuple[float, str]] = []  # (monotonic time, aircraft)
        self.sim_time_s = -1.0
        self.start_monotonic = None
        node = session.node
        self.step_s = scenario.step_s
        if mode == "lockstep":  # a tick reader the clock waits for (swarm.sh counts it): no step before it hears
            self.subscription = node.create_subscription(wire.UInt64MultiArray, "lockstep/tick", self.on_tick, SWARM_QOS)
        else:
            self.subscription = node.create_subscription(wire.Header, "swarm/start", self.on_start, SWARM_QOS)

    def on_tick(self, msg) -> None:
        """Tick k: the clock's go for step k, at t_k = k dt."""
        self.sim_time_s = int(msg.data[0]) * self.step_s

    def on_start(self, msg) -> None:
        self.start_monotonic = time.monotonic() + (wire.seconds_of(msg.stamp) - time.time())

    def now_s(self) -> float:
        if self.start_monotonic is not None:
            return time.monotonic() - self.start_monotonic
        return self.sim_time_s

    def send(self, aircraft: str, sig: signal.Signals) -> None:
        try:
            os.kill(self.pids[aircraft], sig)
            self.session.logger.info(f"{sig.name} to {aircraft} (pid {self.pids[aircraft]}) at t = {self.now_s():.3f} s")
        except ProcessLookupError:
            self.session.logger.warning(f"{sig.name} to {aircraft}: the process had already ended")

    def act(self) -> bool:
        """Send what is due; True once nothing is left to send."""
        t = self.now_s()
        while self.pending and self.pending[0].at_s <= t:
            action = self.pending.pop(0)
            self.send(action.aircraft, action.signal)
            if action.signal == signal.SIGSTOP:
                self.resumes.append((time.monotonic() + action.resume_after_s, action.aircraft))
        for entry in [r for r in self.resumes if r[0] <= time.monotonic()]:
            self.resumes.remove(entry)
            self.send(entry[1], signal.SIGCONT)
        return not self.pending and not self.resumes


def add_fault_arguments(parser) -> None:
    add_arguments(parser, required=False)
    parser.add_argument("--pid", action="append", default=[], help="AIRCRAFT=PID of an aircraft process (one per aircraft)")
    parser.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")


def run(session: NodeSession, args, scenario) -> int:
    pids = {}
    for item in args.pid:
        aircraft, _, pid = item.partition("=")
        pids[aircraft] = int(pid)
    missing = sorted({a.aircraft for a in planned_actions(scenario.faults)} - set(pids))
    if missing:
        session.logger.error(f"invalid input: no --pid for {', '.join(missing)}")
        return 2
    injector = FaultInjector(session, scenario, pids, args.mode)
    session.spin_until(injector.act)
    return 0


def main(argv=None) -> int:
    return node_main("fault_injector", argv, add_fault_arguments, run)


if __name__ == "__main__":
    exit_process(main())
