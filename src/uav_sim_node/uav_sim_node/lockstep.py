"""The lockstep protocol's bookkeeping, free of ROS (DESIGN.md, "Time").

The clock publishes tick k only after every aircraft and the recorder acknowledged step k−1.
An aircraft's ack of step k carries n_j(k), the number of broadcasts it has sent up to and
including step k. DDS orders messages per writer but not across writers, so a tick can overtake
a neighbour's broadcast, and a fast neighbour's broadcast of step k can arrive before this
aircraft computes step k. Hence, at tick k, an aircraft
  * waits until it holds, from each in-neighbour j, the ack of step k−1 and n_j(k−1) broadcasts;
  * hands the guidance exactly the first n_j(k−1) broadcasts of j (later ones stay buffered),
so its information at step k is the broadcasts of steps ≤ k−1, as in the in-process runner.
"""
from __future__ import annotations

from collections import deque
from typing import Iterable


class LockstepInbox:
    """Buffers in-neighbour broadcasts and acks; releases what step k may use."""

    def __init__(self, in_neighbours: Iterable[str]):
        self.in_neighbours = tuple(in_neighbours)
        self.pending: dict[str, deque] = {s: deque() for s in self.in_neighbours}
        self.released: dict[str, int] = {s: 0 for s in self.in_neighbours}
        self.announced: dict[str, dict[int, int]] = {s: {} for s in self.in_neighbours}

    def on_ack(self, sender: str, step: int, broadcasts_sent: int) -> None:
        if sender in self.announced:
            self.announced[sender][step] = broadcasts_sent

    def on_broadcast(self, sender: str, msg) -> None:
        if sender in self.pending:
            self.pending[sender].append(msg)

    def _needed(self, sender: str, k: int) -> int | None:
        """n_j(k−1), or None while that ack has not arrived. Step 0 needs nothing."""
        return 0 if k == 0 else self.announced[sender].get(k - 1)

    def ready_for(self, k: int) -> bool:
        for sender in self.in_neighbours:
            needed = self._needed(sender, k)
            if needed is None or self.released[sender] + len(self.pending[sender]) < needed:
                return False
        return True

    def release(self, k: int) -> list[tuple[str, object]]:
        """The broadcasts step k may use and has not seen yet, in roster order of the senders."""
        out = []
        for sender in self.in_neighbours:
            needed = self._needed(sender, k)
            while self.released[sender] < needed:
                out.append((sender, self.pending[sender].popleft()))
                self.released[sender] += 1
            self.announced[sender] = {s: n for s, n in self.announced[sender].items() if s >= k - 1}
        return out


class RecorderLedger:
    """What the recorder must hold before it acknowledges step k: for every aircraft its ack of
    step k, k+1 state and cmd messages, the n(k) broadcasts that ack announces and the
    diagnostics due by step k; and tick k itself."""

    def __init__(self, aircraft_ids: Iterable[str], diagnostics_every: int, final_step: int):
        self.ids = tuple(aircraft_ids)
        self.diagnostics_every = diagnostics_every
        self.final_step = final_step
        self.counts: dict[str, int] = {}
        self.acks: dict[str, dict[int, int]] = {a: {} for a in self.ids}

    def on_message(self, topic: str) -> None:
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def on_ack(self, sender: str, step: int, broadcasts_sent: int) -> None:
        if sender in self.acks:
            self.acks[sender][step] = broadcasts_sent

    def diagnostics_due(self, k: int) -> int:
        return k // self.diagnostics_every + 1 + (k == self.final_step and k % self.diagnostics_every != 0)

    def complete(self, k: int) -> bool:
        if self.counts.get("/clock", 0) < k + 1:
            return False
        for a in self.ids:
            announced = self.acks[a].get(k)
            if announced is None:
                return False
            c = self.counts.get
            if (c(f"/{a}/state", 0) < k + 1 or c(f"/{a}/cmd", 0) < k + 1 or c(f"/{a}/broadcast", 0) < announced
                    or c(f"/{a}/diagnostics", 0) < self.diagnostics_due(k)):
                return False
        return True

    def forget_before(self, k: int) -> None:
        for a in self.ids:
            self.acks[a] = {s: n for s, n in self.acks[a].items() if s >= k}
