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

A lost aircraft (`LostWatch`: no acknowledgement within `faults.lost_after_s` of the others')
is marked in every later tick by LOST_FLAG on its count, which stays at what it last
acknowledged: its neighbours wait for nothing more of it, the recorder no longer waits for its
messages, and the clock goes on with the rest.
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
        """`announced`: sender → n_j(k−1) from tick k; a lost sender is waited for no more."""
        lost = getattr(announced, "lost", frozenset())
        return all(self.released[s] + len(self.pending[s]) >= announced[s] for s in self.in_neighbours if s not in lost)

    def release(self, announced: Mapping[str, int]) -> list[tuple[str, object]]:
        """The broadcasts the step may use and has not seen yet, in roster order of the senders
        (of a lost sender, those of the announced that arrived)."""
        out = []
        for sender in self.in_neighbours:
            while self.released[sender] < announced[sender] and self.pending[sender]:
                out.append((sender, self.pending[sender].popleft()))
                self.released[sender] += 1
        return out


LOST_FLAG = 1 << 63
"""Set on a lost aircraft's count in the tick (a count never comes near 2^63)."""


class Announced(dict):
    """sender → n_j(k−1) of a tick, and `lost`: the aircraft the clock declared lost."""

    def __init__(self, counts: Mapping[str, int], lost: Iterable[str] = ()):
        super().__init__(counts)
        self.lost = frozenset(lost)


def tick_data(k: int, roster: Iterable[str], broadcasts_sent: Mapping[str, int], lost: Iterable[str] = ()) -> list[int]:
    """Tick k as sent on /lockstep/tick: [k, n_1(k−1), ..., n_N(k−1)], LOST_FLAG on a lost aircraft's n."""
    lost = set(lost)
    return [k, *(broadcasts_sent.get(a, 0) | (LOST_FLAG if a in lost else 0) for a in roster)]


def parse_tick(data, roster: tuple[str, ...]) -> tuple[int, Announced]:
    if len(data) != len(roster) + 1:
        raise ValueError(f"tick with {len(data)} fields for a roster of {len(roster)} aircraft")
    counts = {a: int(n) & ~LOST_FLAG for a, n in zip(roster, data[1:])}
    return int(data[0]), Announced(counts, (a for a, n in zip(roster, data[1:]) if int(n) & LOST_FLAG))


class LostWatch:
    """The clock's patience: an aircraft that has not acknowledged the current step `lost_after_s`
    (wall time) after the tick went out is lost. `now` is a monotonic clock in seconds."""

    def __init__(self, lost_after_s: float):
        self.lost_after_s = lost_after_s
        self.lost: dict[str, int] = {}  # aircraft → the step it did not acknowledge
        self.tick_sent_at = None

    def ticked(self, now: float) -> None:
        self.tick_sent_at = now

    def overdue(self, step: int, waiting_for: Iterable[str], now: float) -> list[str]:
        """Declare lost (and return) those of `waiting_for` past the patience at `step`."""
        if self.tick_sent_at is None or now - self.tick_sent_at < self.lost_after_s:
            return []
        newly = [a for a in waiting_for if a not in self.lost]
        for a in newly:
            self.lost[a] = step
        return newly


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
        self.lost: frozenset = frozenset()

    def on_message(self, topic: str) -> None:
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def on_tick(self, k: int, broadcasts_sent: Mapping[str, int]) -> None:
        """Tick k announces n_j(k−1) (and the lost aircraft, whose messages are no longer waited for)."""
        self.lost = self.lost | getattr(broadcasts_sent, "lost", frozenset())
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
                   for a in self.ids if a not in self.lost)

    def forget(self, k: int) -> None:
        self.announced.pop(k, None)
