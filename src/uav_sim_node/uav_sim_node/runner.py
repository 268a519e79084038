"""The in-process runner: every aircraft in one loop, no DDS, the lockstep information pattern.

    for k = 0..K:
        every plant advances to t_k                      → hooks' `advanced(k, swarm)`
        every aircraft (roster order) decides step k     → its messages of step k
        the broadcasts of step k reach the out-neighbours' tables, read by the codec from the CDR
        bytes the sender wrote, so what a neighbour sees is bit for bit what it would see over DDS
                                                         → hooks' `published(k, t_ns, messages)`

Without hooks nobody reads a step's messages, so the runner makes the broadcasts alone
(`OnboardStack.act`); with hooks every aircraft's messages are the aircraft process's bytes
(`OnboardStack.records`), but for the ack, whose counts the ticks carry.

Splitting the advance from the decisions changes nothing (no aircraft reads another's state
within a step), and it gives a hook the truth at t_k before anyone acts on it: the observers'
comparison and the property tests read the plants there; the recording hook writes the messages.
`run_inprocess` is this loop with the recording hook: the distributed runner's layout, log times
in simulated time.

With planned routes the runner plans as the planner node does (the same deterministic
`Scenario.plan`) and hands each aircraft its /uavK/reference after a round trip through CDR
bytes, the message an aircraft process receives: both runners fly routes rebuilt from the same
bytes, so lockstep equals in-process to the bit here too.

Faults: the scenario's message faults act in each receiver's `OnboardStack`, as in the aircraft
process; a killed aircraft (`faults.kill`) takes no step from the first t_k ≥ at_s on, and the
others go on, as under the lockstep clock once it declared the aircraft lost.
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Callable, Iterable, Optional, Protocol

from . import codec, numerics, wire
from .agent import build_agent
from .lockstep import tick_data
from .onboard import OnboardStack
from .recording import RunWriter
from .scenario import Scenario
from .topics import swarm_topics


class StepHook(Protocol):
    def advanced(self, k: int, swarm: InProcessSwarm) -> None:
        """Every plant is at t_k; nobody has decided step k yet."""

    def published(self, k: int, t_ns: int, messages: list[tuple[str, bytes]]) -> None:
        """Step k's messages, serialised, in the order the distributed runner records them."""


class InProcessSwarm:
    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.references = planned_references(scenario)
        routes = {a: wire.route_poses(wire.deserialize_message(data, wire.Path))[1] for a, data in self.references.items()}
        self.stacks = [OnboardStack(build_agent(scenario, a, routes.get(a)), scenario.final_step, scenario.faults)
                       for a in scenario.ids]
        self.by_id = {s.id: s for s in self.stacks}
        self.out_neighbours = {a: scenario.out_neighbours(a) for a in scenario.ids}
        self.killed_at_s = {a: scenario.faults.killed_at_s(a) for a in scenario.ids}

    @property
    def agents(self):
        return [s.agent for s in self.stacks]

    def alive(self, k: int) -> list[OnboardStack]:
        """The aircraft that take step k: all but those killed at or before t_k."""
        t = k * self.scenario.step_s
        return [s for s in self.stacks if (killed := self.killed_at_s[s.id]) is None or t < killed]

    def step(self, k: int, hooks: Iterable[StepHook] = ()) -> None:
        """Step k. Without hooks nobody reads the step's messages: only the broadcasts are made."""
        hooks = tuple(hooks)
        stacks = self.alive(k)
        for stack in stacks:
            stack.advance(k)
        for hook in hooks:
            hook.advanced(k, self)
        stamp = wire.cdr_stamp(k * self.scenario.step_s)
        messages = self.clock_messages(k, stamp) if hooks else []
        broadcasts = []
        for stack in stacks:
            broadcast = stack.act(k)
            if broadcast is not None:
                broadcasts.append((stack.id, broadcast[1]))
            if hooks:  # the aircraft's messages in the distributed runner's order; what its ack says is in the ticks
                messages += ([] if broadcast is None else [broadcast]) + stack.records(k)
        self.deliver(broadcasts)
        for hook in hooks:
            hook.published(k, stamp.sec * 1_000_000_000 + stamp.nanosec, messages)

    def deliver(self, broadcasts: list[tuple[str, bytes]]) -> None:
        """Each (sender, CDR bytes) to the sender's out-neighbours, as DDS would hand it to theirs."""
        for sender, data in broadcasts:
            heard = wire.HeardBroadcast(codec.decode_odometry(data))  # one reading, one report, for every receiver
            for receiver in self.out_neighbours[sender]:
                self.by_id[receiver].on_broadcast(sender, heard)

    def clock_messages(self, k: int, stamp: codec.Time) -> list[tuple[str, bytes]]:
        """Tick k (the broadcasts every aircraft has sent before step k) and /clock at t_k (`stamp`)."""
        sent_so_far = {s.id: s.agent.gate.counters.events for s in self.stacks}
        return [("/lockstep/tick", codec.encode_uint64_multi_array(codec.UInt64MultiArray(tuple(tick_data(k, self.scenario.ids, sent_so_far))))),
                ("/clock", codec.encode_clock(stamp))]

    def run(self, hooks: Iterable[StepHook] = (), progress: Optional[Callable[[float], None]] = None) -> float:
        """Steps 0..K; returns the wall time taken (s)."""
        hooks = tuple(hooks)
        wall_start = time.perf_counter()
        for k in range(self.scenario.final_step + 1):
            self.step(k, hooks)
            if progress is not None:
                progress(k * self.scenario.step_s)
        return time.perf_counter() - wall_start


def planned_references(scenario: Scenario) -> dict[str, bytes]:
    """Each aircraft's /uavK/reference, serialised (none without planned routes)."""
    if not scenario.flies_routes:
        return {}
    return {a: wire.serialize_message(msg) for a, msg in wire.reference_messages(scenario.plan).items()}


class RecordingHook:
    """The hook that writes every step's messages into a run's MCAP."""

    def __init__(self, writer: RunWriter):
        self.writer = writer

    def advanced(self, k: int, swarm: InProcessSwarm) -> None:
        pass

    def published(self, k: int, t_ns: int, messages: list[tuple[str, bytes]]) -> None:
        for topic, data in messages:
            self.writer.write(topic, t_ns, data)


def run_topics(scenario: Scenario) -> dict[str, str]:
    """Acks are the clock's business only: the ticks carry what they say."""
    return {t.name: t.type for t in swarm_topics(scenario.ids, scenario.flies_routes) if not t.name.endswith("/ack")}


def run_facts(scenario: Scenario, mode: str, **extra) -> dict[str, str]:
    """A run's facts for its metadata; `numerics` is what the writing process computes with
    (uav_sim_node.numerics: every process of the venv runs the same pin)."""
    return {"scenario": scenario.name, "mode": mode, "trigger": scenario.communication.policy, "avoidance": scenario.avoidance_method,
            "observer": scenario.observer_type, "aircraft": ",".join(scenario.ids), "step_s": repr(scenario.step_s),
            "duration_s": repr(scenario.duration_s), "final_step": scenario.final_step, "safety_distance_m": repr(scenario.safety_distance_m),
            "numerics": numerics.in_effect(), **extra}


def run_inprocess(scenario: Scenario, run_dir: Path, progress: Optional[Callable[[float], None]] = None,
                  hooks: Iterable[StepHook] = ()) -> Path:
    """The scenario in one process, recorded to `run_dir` (plus any other `hooks`)."""
    writer = RunWriter(run_dir, scenario.source, run_facts(scenario, "inprocess"), run_topics(scenario))
    try:
        writer.write("/swarm/markers", 0, wire.serialize_message(wire.formation_markers(scenario)))
        swarm = InProcessSwarm(scenario)
        if scenario.flies_routes:  # latched at the start, as the planner node publishes them
            writer.write("/planner/markers", 0, wire.serialize_message(wire.plan_markers(scenario.plan)))
            for aircraft_id, data in swarm.references.items():
                writer.write(f"/{aircraft_id}/reference", 0, data)
        wall = swarm.run((RecordingHook(writer), *hooks), progress)
        writer.add_facts("uavswarm.result", {"wall_time_s": repr(wall), "real_time_factor": repr(scenario.duration_s / wall)})
    finally:
        writer.close()
    return run_dir
