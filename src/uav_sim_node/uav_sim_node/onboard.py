"""One aircraft's step as messages: what both runners publish (or record) at step k, and how a
received broadcast reaches the neighbour table. The in-process runner and the aircraft process
call exactly this, so their recordings agree message for message."""
from __future__ import annotations

from typing import Optional

from event_comm import BroadcastReport

from .agent import AircraftAgent
from . import wire

DIAGNOSTICS_PERIOD_S = 1.0


class OnboardStack:
    def __init__(self, agent: AircraftAgent, final_step: int):
        self.agent = agent
        self.id = agent.id
        self.final_step = final_step
        self.received: dict[str, int] = {s: 0 for s in agent.neighbours.in_neighbours}
        self.diagnostics_every = max(1, round(DIAGNOSTICS_PERIOD_S / agent.step_s))
        # One message object per topic, refilled each step (see `wire.odometry`).
        self.messages = {"state": wire.Odometry(), "cmd": wire.Vector3Stamped(), "broadcast": wire.Odometry(),
                         "ack": wire.UInt64MultiArray()}

    def topic(self, leaf: str) -> str:
        return f"/{self.id}/{leaf}"

    def step(self, k: int, timing: Optional[dict] = None) -> list[tuple[str, object]]:
        """`advance(k)`, then `decide(k, timing)`."""
        self.advance(k)
        return self.decide(k, timing)

    def advance(self, k: int) -> None:
        """The plant at t_k (step 0: the initial state)."""
        self.agent.advance(k)

    def decide(self, k: int, timing: Optional[dict] = None) -> list[tuple[str, object]]:
        """The messages of step k as [(topic, message)] in publication order (the messages are
        this stack's own, refilled at the next call: publish or serialise them before).

        Except at the final step K (no interval follows it, so no command or broadcast is of use)
        the aircraft decides; a run of K steps thus has K+1 states, K commands and at most K
        broadcasts. The order puts the lockstep critical path first: the ack (the clock's next
        tick waits for it), then the broadcast (neighbours need it at the next step), then what
        only the recorder reads: state, cmd, diagnostics when due."""
        agent = self.agent
        t = agent.time_of(k)
        m = self.messages
        report = agent.decide(k) if k < self.final_step else None
        out = [(self.topic("ack"), wire.ack_message(k, agent.gate.counters.events, m["ack"]))]
        if report is not None:
            out.append((self.topic("broadcast"), wire.broadcast_message(report, m["broadcast"])))
        out.append((self.topic("state"), wire.state_message(self.id, t, agent.kinematics(), m["state"])))
        if k < self.final_step:
            out.append((self.topic("cmd"), wire.command_message(t, agent.command, m["cmd"])))
        if self.diagnostics_due(k):
            out.append((self.topic("diagnostics"), wire.diagnostics_message(t, self.diagnostics(k, timing))))
        return out

    def diagnostics_due(self, k: int) -> bool:
        return k % self.diagnostics_every == 0 or k == self.final_step

    def diagnostics(self, k: int, timing: Optional[dict]) -> dict[str, dict[str, object]]:
        c = self.agent.gate.counters
        rejected = self.agent.neighbours.rejected
        statuses = {
            f"{self.id}/event_comm": {"events": c.events, "forced_events": c.forced, "suppressed": c.suppressed, "last_inter_event_s": c.last_inter_event_s,
                                      **self.agent.gate.trigger.state(),
                                      "rejected_unknown_sender": rejected["unknown_sender"], "rejected_invalid": rejected["invalid"],
                                      "rejected_stale": rejected["stale"], "received": sum(self.received.values())},
            f"{self.id}/timing": {"step": k, **(timing or {})},
        }
        guidance = self.agent.guidance.diagnostics()
        if guidance:
            statuses[f"{self.id}/guidance"] = guidance
        return statuses

    def on_broadcast(self, sender: str, msg) -> Optional[BroadcastReport]:
        """A broadcast from `sender` arrived: number it and hand it to the neighbour table."""
        if sender not in self.received:
            self.agent.neighbours.rejected["unknown_sender"] += 1
            return None
        self.received[sender] += 1
        report = wire.report_from_broadcast(sender, self.received[sender], msg)
        return report if self.agent.neighbours.receive(report) else None
