"""Fault injection: the `faults:` section of a scenario, and the receiving side's faulty link.

    faults:
      seed: 7                                    # every message fault follows from it
      drop: {model: independent, probability: 0.1}
      #     {model: gilbert_elliott, good_to_bad: 0.05, bad_to_good: 0.3, loss_good: 0.0, loss_bad: 0.8}
      delay: {fixed_s: 0.05, jitter_s: 0.02}     # fixed + uniform[0, jitter]
      duplicate: {probability: 0.05}             # a second copy one step after the first
      reorder: {probability: 0.05, extra_s: 0.1} # held back this much longer, so later ones overtake it
      kill: [{aircraft: uav3, at_s: 20.0}]       # SIGKILL at simulated time t
      freeze: [{aircraft: uav2, at_s: 10.0, for_s: 3.0}]   # SIGSTOP, SIGCONT for_s wall seconds later
      silence: [{aircraft: uav4, at_s: 8.0, for_s: 5.0}]   # its radio: every broadcast lost (for_s omitted: for good)
      lost_after_s: 5.0                          # the lockstep clock's patience with a silent aircraft

Message faults act where a broadcast is received (`/uavK/broadcast` at each out-neighbour), after
the receiver numbered it off the wire, so every sender's own count, the lockstep clock's counts and
the recording stay true: the fault is in what the receiver's guidance gets, not in what was sent.
They are decided in the per-aircraft step both runners share (`onboard.OnboardStack`), with one
random stream per (receiver, sender) link seeded from (seed, receiver number, sender number), and
a fixed number of draws per message whatever is decided, so a link's decisions depend on nothing
but the seed and that link's messages, in order: a lockstep run over DDS with faults equals the
in-process run with the same faults.

Delivery is in steps: broadcast j (sampled at t_j) is usable at the first step k ≥ j + 1 with
t_k ≥ t_j + delay (no delay: step j + 1, the fault-free information pattern). Process faults are
executed by the launcher (`nodes/faults.py`); the in-process runner emulates a kill by taking no
step of the killed aircraft from the first t_k ≥ at_s on (a freeze, which stops wall time only,
changes nothing there).
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from typing import Annotated, Literal, Optional, Union

import numpy as np
import yaml
from pydantic import Field

from .config import AIRCRAFT_ID_PATTERN, Config
from .config_errors import ScenarioError

DRAWS_PER_MESSAGE = 5
"""drop-chain transition, loss, delay jitter, duplication, reordering: always drawn, all five (on
a link with message faults; without, nothing is decided and nothing drawn), a silenced message too."""


class IndependentDropConfig(Config):
    model: Literal["independent"] = Field(description="independent losses")
    probability: float = Field(ge=0.0, le=1.0, description="each broadcast is lost with this probability, independently")

    @property
    def mean_loss(self) -> float:
        return self.probability


class GilbertElliottDropConfig(Config):
    """Bursty loss: a two-state Markov chain per link, stepped once per message (Gilbert 1960,
    Elliott 1963); losses happen with loss_good in the good state and loss_bad in the bad one."""

    model: Literal["gilbert_elliott"] = Field(description="bursty losses, a two-state chain")
    good_to_bad: float = Field(gt=0.0, le=1.0, description="P(good → bad) per message")
    bad_to_good: float = Field(gt=0.0, le=1.0, description="P(bad → good) per message (1/mean burst length)")
    loss_good: float = Field(0.0, ge=0.0, le=1.0, description="loss probability in the good state")
    loss_bad: float = Field(1.0, ge=0.0, le=1.0, description="loss probability in the bad state")

    @property
    def mean_loss(self) -> float:
        """Stationary loss rate: π_bad = g→b / (g→b + b→g)."""
        bad = self.good_to_bad / (self.good_to_bad + self.bad_to_good)
        return bad * self.loss_bad + (1.0 - bad) * self.loss_good


DropConfig = Annotated[Union[IndependentDropConfig, GilbertElliottDropConfig], Field(discriminator="model")]


class DelayConfig(Config):
    fixed_s: float = Field(0.0, ge=0.0, description="every broadcast arrives this much later (s)")
    jitter_s: float = Field(0.0, ge=0.0, description="plus a uniform random delay in [0, jitter_s] (s)")


class ProbabilityConfig(Config):
    probability: float = Field(ge=0.0, le=1.0, description="per broadcast")


class ReorderConfig(Config):
    probability: float = Field(ge=0.0, le=1.0, description="per broadcast: held back, so that later ones overtake it")
    extra_s: float = Field(gt=0.0, description="how much longer a held-back broadcast takes (s)")


class KillConfig(Config):
    aircraft: str = Field(pattern=AIRCRAFT_ID_PATTERN, description="the aircraft whose process gets SIGKILL")
    at_s: float = Field(ge=0.0, description="at this simulated time (s)")


class FreezeConfig(Config):
    aircraft: str = Field(pattern=AIRCRAFT_ID_PATTERN, description="the aircraft whose process gets SIGSTOP")
    at_s: float = Field(ge=0.0, description="at this simulated time (s)")
    for_s: float = Field(gt=0.0, description="SIGCONT this many wall-clock seconds later (s)")


class SilenceConfig(Config):
    """A radio that goes silent (dead, jammed, or the aircraft partitioned from the rest): every
    broadcast the aircraft sends from at_s on is lost at every receiver, for for_s (for good
    without it). The aircraft itself flies on, and its own counts and the recording stay true."""

    aircraft: str = Field(pattern=AIRCRAFT_ID_PATTERN, description="the aircraft whose broadcasts are lost")
    at_s: float = Field(ge=0.0, description="from this simulated time (s)")
    for_s: Optional[float] = Field(None, gt=0.0, description="for this long (simulated s); for good without it")

    def steps(self, step_s: float) -> tuple[int, float]:
        """(first, last) step of the silence, last = inf for good."""
        first = math.ceil(self.at_s / step_s - 1e-9)
        return first, (math.inf if self.for_s is None else first + math.ceil(self.for_s / step_s - 1e-9) - 1)


class FaultsConfig(Config):
    seed: int = Field(0, ge=0, description="seed of every message fault (one stream per receiver-sender link)")
    drop: Optional[DropConfig] = Field(None, description="lost broadcasts: independent or Gilbert-Elliott bursts")
    delay: DelayConfig = Field(DelayConfig(), description="late broadcasts")
    duplicate: Optional[ProbabilityConfig] = Field(None, description="broadcasts delivered twice")
    reorder: Optional[ReorderConfig] = Field(None, description="broadcasts overtaken by later ones")
    kill: list[KillConfig] = Field([], description="aircraft processes killed (SIGKILL) during the run")
    freeze: list[FreezeConfig] = Field([], description="aircraft processes stopped (SIGSTOP) and continued (SIGCONT)")
    silence: list[SilenceConfig] = Field([], description="aircraft whose broadcasts are all lost for a while (their radio)")
    lost_after_s: float = Field(5.0, gt=0.0, description="lockstep: an aircraft that has not acknowledged a step this long "
                                                         "(wall s) after the others is declared lost and the run goes on")

    @property
    def message_faults(self) -> bool:
        return (self.drop is not None or self.delay.fixed_s > 0.0 or self.delay.jitter_s > 0.0
                or self.duplicate is not None or self.reorder is not None or bool(self.silence))

    def silent_steps(self, aircraft_id: str, step_s: float) -> tuple[tuple[int, float], ...]:
        """The (first, last) steps over which the aircraft's broadcasts are all lost."""
        return tuple(s.steps(step_s) for s in self.silence if s.aircraft == aircraft_id)

    def killed_at_s(self, aircraft_id: str) -> Optional[float]:
        times = [k.at_s for k in self.kill if k.aircraft == aircraft_id]
        return min(times) if times else None


NO_FAULTS = FaultsConfig()


# ----------------------------------------------------------------------------- the faulty link

def link_rng(seed: int, receiver_index: int, sender_index: int) -> np.random.Generator:
    """The random stream of one link, independent of every other (numpy SeedSequence spawning keys)."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, receiver_index, sender_index])))


@dataclass
class LinkFaults:
    """What happens to the broadcasts of one sender at one receiver: `delivery_steps(j)` gives
    the steps at which broadcast j (sent at step j) is handed over: none (lost), one, or two
    (duplicated)."""

    config: FaultsConfig
    step_s: float
    rng: np.random.Generator
    silent_steps: tuple[tuple[int, float], ...] = ()
    bad_state: bool = False
    faulty: bool = field(init=False)

    def __post_init__(self):
        self.faulty = self.config.message_faults

    def delivery_steps(self, sent_step: int) -> list[int]:
        if not self.faulty:  # nothing to decide, nothing drawn: the fault-free step j + 1
            return [sent_step + 1]
        transition, loss, jitter, duplicate, reorder = self.rng.random(DRAWS_PER_MESSAGE)
        if self._lost(transition, loss) or any(first <= sent_step <= last for first, last in self.silent_steps):
            return []
        c = self.config
        delay_s = c.delay.fixed_s + c.delay.jitter_s * jitter
        if c.reorder is not None and reorder < c.reorder.probability:
            delay_s += c.reorder.extra_s
        first = sent_step + self._steps_of(delay_s)
        if c.duplicate is not None and duplicate < c.duplicate.probability:
            return [first, first + 1]
        return [first]

    def _steps_of(self, delay_s: float) -> int:
        """Steps from sending to use: at least one, and t_k ≥ t_j + delay (a nanosecond of slack for round-off)."""
        return max(1, math.ceil(delay_s / self.step_s - 1e-9))

    def _lost(self, transition: float, loss: float) -> bool:
        drop = self.config.drop
        if drop is None:
            return False
        if isinstance(drop, IndependentDropConfig):
            return loss < drop.probability
        self.bad_state = transition >= drop.bad_to_good if self.bad_state else transition < drop.good_to_bad
        return loss < (drop.loss_bad if self.bad_state else drop.loss_good)


@dataclass
class FaultyDelivery:
    """The receiver's queue of broadcasts on their way: `push` what arrived (sent at step j),
    `due(k)` what step k may use, in the order of (delivery step, arrival)."""

    links: dict[str, LinkFaults]
    step_s: float
    queue: list = field(default_factory=list)
    arrivals: int = 0
    dropped: int = 0
    duplicated: int = 0
    delayed: int = 0

    @classmethod
    def for_receiver(cls, config: FaultsConfig, step_s: float, receiver_index: int, senders: dict[str, int]) -> FaultyDelivery:
        """`senders`: in-neighbour id → its aircraft number."""
        return cls({s: LinkFaults(config, step_s, link_rng(config.seed, receiver_index, i), config.silent_steps(s, step_s))
                    for s, i in senders.items()}, step_s)

    def push(self, sender: str, sent_step: int, item) -> None:
        steps = self.links[sender].delivery_steps(sent_step)
        self.dropped += not steps
        self.duplicated += len(steps) > 1
        self.delayed += bool(steps) and steps[0] > sent_step + 1
        for step in steps:
            heapq.heappush(self.queue, (step, self.arrivals, item))
            self.arrivals += 1

    def due(self, k: int) -> list:
        out = []
        while self.queue and self.queue[0][0] <= k:
            out.append(heapq.heappop(self.queue)[2])
        return out


def with_fault_overrides(section, overrides: str) -> dict:
    """The file's `faults:` with `--faults` applied: `a.b=value` sets key b of mapping a (values
    in YAML: numbers, `[...]` lists); `a=none` removes key a."""
    merged = dict(section) if isinstance(section, dict) else {}
    for item in _top_level_items(overrides):
        key, sep, text = item.partition("=")
        path = [k.strip() for k in key.split(".")]
        if not sep or not all(path):
            raise ScenarioError("--faults", item, "KEY=VALUE pairs separated by commas, keys of the faults: section (drop.probability=0.1)")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            raise ScenarioError(f"--faults {key}", text, "a YAML value") from None
        node = merged
        for name in path[:-1]:
            child = node.get(name)
            node[name] = dict(child) if isinstance(child, dict) else {}
            node = node[name]
        if value in (None, "none"):
            node.pop(path[-1], None)
        else:
            node[path[-1]] = value
    return merged


def _top_level_items(text: str) -> list[str]:
    """`text` split at the commas outside brackets and braces (YAML flow values keep theirs)."""
    items, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        depth += (ch in "[{") - (ch in "]}")
        if ch == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    return items + [text[start:]]
