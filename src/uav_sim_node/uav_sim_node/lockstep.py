"""The lockstep protocol's bookkeeping, free of ROS (README, "Architecture" and "Topics").

Each aircraft acknowledges step k with n_j(k), the number of broadcasts it has sent up to and
including step k. The clock publishes tick k only after every aircraft acknowledged step k−1
(and the recorder is at most a bounded window behind, see `clock.py`), and the tick carries
every n_j(k−1) in roster order. DDS orders
messages per writer but not across writers, so a tick can overtake a neighbour's broadcast,
and a fast neighbour's broadcast of step k can arrive before this aircraft computes step k.
Hence, at tick k, an aircraft
  * waits until it holds n_j(k−1) broadcasts from each in-neighbour j;
  * hands the guidance exactly the first n_j(k−1) broadcasts of j (later ones stay buffered),
so its information at step k is the broadcasts of steps ≤ k−1, as in the in-process runner.
Carrying the counts in the tick (rather than having every aircraft also hear its in-neighbours'
acks) saves each aircraft one delivery per in-neighbour per step.
"""
from __future__ import annotations

from collections import deque
from typing import Iterable, Mapping


class LockstepInbox:
    """Buffers in-neighbour broadcasts; releases what a step may use."""

    def __init__(self, in_neighbours: Iterable[str]):
        self.in_neighbours = tuple(in_neighbours)
        self.pending: dict[str, deque] = {s: deque() for s in self.in_neighbours}
        self.released: dict[str, int] = {s: 0 for s in self.in_neighbours}

    def on_broadcast(self, sender: str, msg) -> None:
        if sender in self.pending:
            self.pending[sender].append(msg)

    def ready(self, announced: Mapping[str, int]) -> bool:
        """`announced`: sender → n_j(k−1) from tick k."""
        return all(self.released[s] + len(self.pending[s]) >= announced[s] for s in self.in_neighbours)

    def release(self, announced: Mapping[str, int]) -> list[tuple[str, object]]:
        """The broadcasts the step may use and has not seen yet, in roster order of the senders."""
        out = []
        for sender in self.in_neighbours:
            while self.released[sender] < announced[sender]:
                out.append((sender, self.pending[sender].popleft()))
                self.released[sender] += 1
        return out


def tick_data(k: int, roster: Iterable[str], broadcasts_sent: Mapping[str, int]) -> list[int]:
    """Tick k as sent on /lockstep/tick: [k, n_1(k−1), ..., n_N(k−1)]."""
    return [k, *(broadcasts_sent.get(a, 0) for a in roster)]


def parse_tick(data, roster: tuple[str, ...]) -> tuple[int, dict[str, int]]:
    if len(data) != len(roster) + 1:
        raise ValueError(f"tick with {len(data)} fields for a roster of {len(roster)} aircraft")
    return int(data[0]), {a: int(n) for a, n in zip(roster, data[1:])}


class RecorderLedger:
    """What the recorder must hold before it acknowledges step k: for every aircraft k+1 states,
    min(k+1, K) commands (none at the final step K), the n_j(k) broadcasts that tick k+1 (or
    the end tick, for k = K) announces, and the diagnostics due by step k; and the topics
    `required_once` (the planner's latched routes and markers) before any step. The recorder
    hears no acks: the next tick tells it everything they would."""

    def __init__(self, aircraft_ids: Iterable[str], diagnostics_every: int, final_step: int, required_once: Iterable[str] = ()):
        self.ids = tuple(aircraft_ids)
        self.required_once = tuple(required_once)
        self.diagnostics_every = diagnostics_every
        self.final_step = final_step
        self.counts: dict[str, int] = {}
        self.announced: dict[int, dict[str, int]] = {}

    def on_message(self, topic: str) -> None:
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def on_tick(self, k: int, broadcasts_sent: Mapping[str, int]) -> None:
        """Tick k announces n_j(k−1)."""
        if k > 0:
            self.announced[k - 1] = dict(broadcasts_sent)

    def diagnostics_due(self, k: int) -> int:
        return k // self.diagnostics_every + 1 + (k == self.final_step and k % self.diagnostics_every != 0)

    def complete(self, k: int) -> bool:
        announced = self.announced.get(k)
        if announced is None:
            return False
        c = self.counts.get
        return all(c(topic, 0) >= 1 for topic in self.required_once) and all(c(f"/{a}/state", 0) >= k + 1 and c(f"/{a}/cmd", 0) >= min(k + 1, self.final_step)
                   and c(f"/{a}/broadcast", 0) >= announced[a] and c(f"/{a}/diagnostics", 0) >= self.diagnostics_due(k)
                   for a in self.ids)

    def forget(self, k: int) -> None:
        self.announced.pop(k, None)
