"""One aircraft's step as messages: what both runners publish (or record) at step k, as CDR
bytes, and how a received broadcast reaches the neighbour table. The in-process runner and the
aircraft process call exactly this, so their recordings agree byte for byte.

A received broadcast's bytes are read by the codec (`read_broadcast`: None, counted as "malformed",
when they are not an Odometry); the message is then numbered (`received`), checked
(`wire.broadcast_rejection`: dropped and counted by reason in `rejected`), turned into a report
and put on its way through the scenario's message faults (`faults.FaultyDelivery`); at step k the
reports due by then reach the neighbour table (which drops duplicates and reports overtaken by
newer ones as `stale`), before the aircraft decides."""
from __future__ import annotations

from collections import Counter
from typing import Optional

from . import codec, wire
from .agent import AircraftAgent
from .faults import NO_FAULTS, FaultsConfig, FaultyDelivery

DIAGNOSTICS_PERIOD_S = 1.0


class OnboardStack:
    """`faults`: the scenario's; `run_token`: the number every broadcast of the run carries (0:
    broadcasts carry none and none is checked)."""

    def __init__(self, agent: AircraftAgent, final_step: int, faults: FaultsConfig = NO_FAULTS, run_token: int = 0):
        self.agent = agent
        self.id = agent.id
        self.final_step = final_step
        self.run_token = run_token
        self.received: dict[str, int] = {s: 0 for s in agent.neighbours.in_neighbours}
        self.rejected: Counter[str] = Counter()
        self.delivery = FaultyDelivery.for_receiver(faults, agent.step_s, aircraft_number(self.id),
                                                    {s: aircraft_number(s) for s in agent.neighbours.in_neighbours})
        self.diagnostics_every = max(1, round(DIAGNOSTICS_PERIOD_S / agent.step_s))

    def topic(self, leaf: str) -> str:
        return f"/{self.id}/{leaf}"

    def step(self, k: int, timing: Optional[dict] = None) -> list[tuple[str, bytes]]:
        """`advance(k)`, then `decide(k, timing)`."""
        self.advance(k)
        return self.decide(k, timing)

    def advance(self, k: int) -> None:
        """The plant at t_k (step 0: the initial state)."""
        self.agent.advance(k)

    def decide(self, k: int, timing: Optional[dict] = None) -> list[tuple[str, bytes]]:
        """The messages of step k as [(topic, CDR bytes)] in publication order.

        Except at the final step K (no interval follows it, so no command or broadcast is of use)
        the aircraft decides; a run of K steps thus has K+1 states, K commands and at most K
        broadcasts. The order puts the lockstep critical path first: the broadcast (neighbours
        need it at the next step), then the ack (the clock's next tick waits for it; after the
        broadcast, so that an aircraft killed between the two never announces a broadcast it did
        not send), then what only the recorder reads (`records`)."""
        broadcast = self.act(k)
        out = [] if broadcast is None else [broadcast]
        out.append((self.topic("ack"), codec.encode_uint64_multi_array(codec.UInt64MultiArray((k, self.agent.gate.counters.events)))))
        return out + self.records(k, timing)

    def act(self, k: int) -> Optional[tuple[str, bytes]]:
        """Step k's decision alone: the reports due reach the neighbour table, the aircraft decides
        (not at K), and its broadcast comes back as (topic, CDR bytes), None when it sends none.
        The in-process runner without hooks calls only this: nobody reads the other messages."""
        agent = self.agent
        for report in self.delivery.due(k):
            agent.neighbours.receive(report)
        report = agent.decide(k) if k < self.final_step else None
        if report is None:
            return None
        return self.topic("broadcast"), codec.encode_odometry(wire.broadcast_fields(report, self.run_token))

    def records(self, k: int, timing: Optional[dict] = None) -> list[tuple[str, bytes]]:
        """What only the recorder reads of step k, after `act(k)`: state, cmd (not at K), diagnostics when due."""
        t = self.agent.time_of(k)
        out = [(self.topic("state"), codec.encode_odometry(wire.state_fields(self.id, t, self.agent.kinematics())))]
        if k < self.final_step:
            out.append((self.topic("cmd"), codec.encode_vector3_stamped(wire.command_fields(t, self.agent.command))))
        if self.diagnostics_due(k):
            out.append((self.topic("diagnostics"), codec.encode_diagnostic_array(wire.diagnostics_fields(t, self.diagnostics(k, timing)))))
        return out

    def diagnostics_due(self, k: int) -> bool:
        return k % self.diagnostics_every == 0 or k == self.final_step

    def diagnostics(self, k: int, timing: Optional[dict]) -> dict[str, dict[str, object]]:
        c = self.agent.gate.counters
        rejected = self.agent.neighbours.rejected
        d = self.delivery
        statuses = {
            f"{self.id}/event_comm": {"events": c.events, "forced_events": c.forced, "suppressed": c.suppressed, "last_inter_event_s": c.last_inter_event_s,
                                      **self.agent.gate.trigger.state(),
                                      "rejected_unknown_sender": rejected["unknown_sender"] + self.rejected["unknown_sender"],
                                      "rejected_invalid": rejected["invalid"], "rejected_stale": rejected["stale"],
                                      **{f"rejected_{reason}": self.rejected[reason] for reason in wire.BROADCAST_REJECTIONS},
                                      "received": sum(self.received.values()),
                                      "fault_dropped": d.dropped, "fault_delayed": d.delayed, "fault_duplicated": d.duplicated,
                                      **self.agent.neighbours.status()},
            f"{self.id}/timing": {"step": k, **(timing or {})},
        }
        guidance = self.agent.guidance.diagnostics()
        if guidance:
            statuses[f"{self.id}/guidance"] = guidance
        return statuses

    def now_s(self) -> float:
        """The time of the last step this aircraft took (its plant's time)."""
        return self.agent.time_of(self.agent.next_step - 1)

    def read_broadcast(self, data: bytes) -> Optional[wire.HeardBroadcast]:
        """A broadcast's bytes read by the codec; None, counted as "malformed", when they are not an Odometry."""
        heard = wire.received_broadcast(data)
        if heard is None:
            self.rejected["malformed"] += 1
        return heard

    def on_broadcast(self, sender: str, heard: wire.HeardBroadcast) -> bool:
        """A broadcast heard on `sender`'s topic (as the codec read it, `read_broadcast`): count it,
        check it, and put it on its way to the neighbour table (through the message faults).
        False when it is rejected."""
        if sender not in self.received:
            self.rejected["unknown_sender"] += 1
            return False
        self.received[sender] += 1
        reason = wire.broadcast_rejection(sender, heard.msg, self.now_s(), self.run_token)
        if reason is not None:
            self.rejected[reason] += 1
            return False
        report = heard.report(sender)
        self.delivery.push(sender, round(report.stamp_s / self.agent.step_s), report)
        return True

    def of_this_run(self, sender: str, heard: wire.HeardBroadcast) -> bool:
        """Lockstep, before the inbox counts a message: False (and the rejection counted, by the
        first reason that applies) for one that does not carry the run's token, so a foreign writer
        on a neighbour's topic cannot shift the lockstep counts. This run's own messages are checked
        after they are counted (`on_broadcast`)."""
        if not self.run_token or wire.carried_token(heard.msg) == float(self.run_token):
            return True
        self.rejected[wire.broadcast_rejection(sender, heard.msg, self.now_s(), 0) or "foreign"] += 1
        return False


def aircraft_number(aircraft_id: str) -> int:
    """uavK → K."""
    return int(aircraft_id[3:])
