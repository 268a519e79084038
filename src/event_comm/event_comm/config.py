"""The `communication:` section of a scenario: trigger policy and parameters, the directed graph
with its pinning, and the receivers' estimator; and the objects built from it.

    communication:
      trigger: {policy: dynamic, periodic: {...}, static: {...}, dynamic: {...}}
      graph:   {type: ring, in_neighbours: 2, pinned: {uav1: 1.0}}
      estimate: reference_offset

Only the parameters of the policy in use are required; the others may be listed so that a
`--trigger` override can switch to them. Graph ids are checked against the roster when the
scenario is resolved (`Communication.resolve`): the file alone does not know the roster.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal, Mapping, Optional, Union, get_args

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .estimators import Estimator, EstimatorName
from .triggers import (DisturbanceTerm, DynamicTrigger, EventCondition, PeriodicTrigger, StaticTrigger, TriggerFunction, TriggerPolicy,
                       Watch)


class Config(BaseModel):
    """A scenario-file section: numbers are numbers (no strings, no booleans), finite, and no key
    is unknown."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


Policy = Literal["periodic", "static", "dynamic"]
POLICIES: tuple[str, ...] = get_args(Policy)


class PeriodicTriggerConfig(Config):
    period_steps: int = Field(1, ge=1, description="broadcast every this many steps (1: every step, the paper's 'without ETM')")

    def build(self, step_s: float, _receivers_estimate: Estimator) -> PeriodicTrigger:
        return PeriodicTrigger(self.period_steps * step_s)


class EventTriggerConfig(Config):
    """What both event triggers watch: T = w_p |E_p|² + w_v |E_v|² (+ the ŵ term) of paper 001
    eq. 26 at every sample, E the gap since the last broadcast (see `triggers`)."""

    position_weight: float = Field(ge=0.0, description="w_p of the trigger function (1/m²)")
    velocity_weight: float = Field(ge=0.0, description="w_v of the trigger function (1/(m/s)²)")
    min_inter_event_s: float = Field(ge=0.0, description="no event sooner than this after the last (s): the explicit bound against Zeno behaviour")
    sample_steps: int = Field(1, ge=1, description="evaluate the trigger every this many steps (the paper samples every 0.1 s)")
    watch: Watch = Field("estimate", description="estimate: the receivers' estimate of this aircraft drifting; "
                                                 "tracking_error: the paper's E = e − e(t_k) against the corrected reference")
    disturbance_term: DisturbanceTerm = Field("increment", description="eq. 26's ŵ term: none, literal ½‖ŵ‖², or increment "
                                                                       "½‖ŵ − ŵ(t_k)‖² (0 after each event, as the Zeno proof needs)")

    def condition(self, step_s: float, receivers_estimate: Estimator) -> EventCondition:
        return EventCondition(receivers_estimate, TriggerFunction(self.position_weight, self.velocity_weight), self.min_inter_event_s,
                              self.sample_steps * step_s if self.sample_steps > 1 else 0.0, self.watch, self.disturbance_term)


class StaticTriggerConfig(EventTriggerConfig):
    threshold: float = Field(gt=0.0, description="fire when T exceeds this (dimensionless): the paper's SETM")

    def build(self, step_s: float, receivers_estimate: Estimator) -> StaticTrigger:
        return StaticTrigger(self.condition(step_s, receivers_estimate), self.threshold)


class DynamicTriggerConfig(EventTriggerConfig):
    nu_per_s: float = Field(gt=0.0, description="ν of eq. 27 (1/s): larger fires more")
    j_gain: float = Field(gt=0.0, description="J_i of eq. 27 (1/s): larger fires less")
    initial: float = Field(0.0, ge=0.0, description="u_adp(0), the dynamic threshold at the start")

    def build(self, step_s: float, receivers_estimate: Estimator) -> DynamicTrigger:
        return DynamicTrigger(self.condition(step_s, receivers_estimate), self.nu_per_s, self.j_gain, self.initial)


class TriggerConfig(Config):
    policy: Policy = Field(description="the broadcast trigger in use (--trigger overrides it)")
    periodic: PeriodicTriggerConfig = Field(PeriodicTriggerConfig(), description="time-triggered sending")
    static: Optional[StaticTriggerConfig] = Field(None, description="static event trigger (paper 001 SETM)")
    dynamic: Optional[DynamicTriggerConfig] = Field(None, description="dynamic event trigger (paper 001 eq. 25-27, DETM)")

    @model_validator(mode="after")
    def _policy_has_parameters(self):
        self.parameters()
        return self

    def parameters(self) -> Union[PeriodicTriggerConfig, StaticTriggerConfig, DynamicTriggerConfig]:
        """The parameters of the policy in use; ValueError when the file gives none."""
        parameters = getattr(self, self.policy)
        if parameters is None:
            raise ValueError(f"{self.policy} = None: expected the parameters of the '{self.policy}' trigger in use")
        return parameters

    def with_policy(self, policy: str) -> TriggerConfig:
        """This section with another policy in use (the `--trigger` override)."""
        chosen = self.model_copy(update={"policy": policy})
        chosen.parameters()
        return chosen

    def build(self, step_s: float, receivers_estimate: Estimator) -> TriggerPolicy:
        """The trigger of the policy in use; an event trigger watches `receivers_estimate` of this aircraft."""
        return self.parameters().build(step_s, receivers_estimate)


PinnedGains = dict[str, Annotated[float, Field(ge=0.0)]]
PINNED = "b_i of the aircraft that track the formation's reference directly (absent: every aircraft, b = 1)"


class RingGraph(Config):
    type: Literal["ring"]
    in_neighbours: int = Field(ge=1, description="uavK hears uav(K-1) ... uav(K-n), cyclically (clipped to N-1)")
    pinned: Optional[PinnedGains] = Field(None, description=PINNED)

    def in_edges(self, ids: tuple[str, ...]) -> dict[str, tuple[tuple[str, float], ...]]:
        n = len(ids)
        hops = min(self.in_neighbours, n - 1)
        senders = {r: {ids[(i - h) % n] for h in range(1, hops + 1)} for i, r in enumerate(ids)}
        return {r: tuple((s, 1.0) for s in ids if s in senders[r]) for r in ids}


class CompleteGraph(Config):
    type: Literal["complete"]
    pinned: Optional[PinnedGains] = Field(None, description=PINNED)

    def in_edges(self, ids: tuple[str, ...]) -> dict[str, tuple[tuple[str, float], ...]]:
        return {r: tuple((s, 1.0) for s in ids if s != r) for r in ids}


class Edge(Config):
    sender: str = Field(alias="from", description="the aircraft that sends (uavK)")
    receiver: str = Field(alias="to", description="the aircraft that hears it (uavK)")
    weight: float = Field(1.0, gt=0.0, description="w_ij of the Laplacian")


class ExplicitGraph(Config):
    type: Literal["explicit"]
    edges: list[Edge] = Field(description="directed edges; an aircraft hears only what an edge brings it")
    pinned: Optional[PinnedGains] = Field(None, description=PINNED)

    def in_edges(self, ids: tuple[str, ...]) -> dict[str, tuple[tuple[str, float], ...]]:
        incoming: dict[str, dict[str, float]] = {r: {} for r in ids}
        for i, edge in enumerate(self.edges):
            for name, aircraft in (("from", edge.sender), ("to", edge.receiver)):
                if aircraft not in ids:
                    raise ValueError(f"edges[{i}].{name} = {aircraft!r}: expected one of {', '.join(ids)}")
            if edge.sender == edge.receiver:
                raise ValueError(f"edges[{i}].to = {edge.receiver!r}: expected an aircraft other than 'from' (no self-loops)")
            incoming[edge.receiver][edge.sender] = edge.weight
        return {r: tuple((s, incoming[r][s]) for s in ids if s in incoming[r]) for r in ids}


Graph = Annotated[Union[RingGraph, CompleteGraph, ExplicitGraph], Field(discriminator="type")]


class StaleConfig(Config):
    """When a receiver stops trusting a silent neighbour (`neighbours.NeighbourTable`)."""

    after_s: Optional[float] = Field(None, gt=0.0, description="a neighbour whose last broadcast is older than this is stale (s; "
                                                               "absent: never). Event triggers are silent by design: choose it "
                                                               "above the longest inter-event time of a fault-free run")
    uncertainty_growth_mps: Optional[float] = Field(None, gt=0.0, description="how fast a stale neighbour's uncertainty radius grows "
                                                                            "(m/s; absent: the formation's speed)")


class CommunicationConfig(Config):
    trigger: TriggerConfig
    graph: Graph
    estimate: EstimatorName = Field("zero_order_hold", description="how receivers fill the gaps between broadcasts")
    stale: StaleConfig = Field(StaleConfig(), description="missing neighbours: when a silent one is treated conservatively")


InEdges = Mapping[str, tuple[tuple[str, float], ...]]


@dataclass(frozen=True)
class Communication:
    """The communication of a resolved scenario: the trigger section with the policy in use, the
    estimator, in-edges (receiver → ((sender, w_ij), ...) in roster order) and pinning b_i."""

    trigger: TriggerConfig
    estimator: str
    in_edges: InEdges
    pinning: Mapping[str, float]
    stale: StaleConfig = StaleConfig()

    @classmethod
    def resolve(cls, config: CommunicationConfig, ids: tuple[str, ...], policy: Optional[str] = None) -> Communication:
        """Against the roster `ids`; `policy` is the `--trigger` override. ValueError in the
        `key = value: expected ...` form (keys relative to `communication.`)."""
        trigger = config.trigger if policy is None else _prefixed("trigger.", lambda: config.trigger.with_policy(policy))
        in_edges = _prefixed("graph.", lambda: config.graph.in_edges(ids))
        return cls(trigger, config.estimate, in_edges, _pinning(config.graph.pinned, ids), config.stale)

    @property
    def policy(self) -> str:
        return self.trigger.policy

    def out_neighbours(self, aircraft_id: str) -> tuple[str, ...]:
        return tuple(r for r, edges in self.in_edges.items() if any(s == aircraft_id for s, _ in edges))


def _prefixed(prefix: str, build):
    """Run `build`; a `key = ...` ValueError it raises gets `prefix` before its key."""
    try:
        return build()
    except ValueError as err:
        raise ValueError(f"{prefix}{err}") from None


def _pinning(pinned: Optional[Mapping[str, float]], ids: tuple[str, ...]) -> dict[str, float]:
    if pinned is None:
        return {a: 1.0 for a in ids}
    for aircraft in pinned:
        if aircraft not in ids:
            raise ValueError(f"graph.pinned.{aircraft} = {pinned[aircraft]!r}: expected an aircraft of the roster {', '.join(ids)}")
    gains = {a: float(pinned.get(a, 0.0)) for a in ids}
    if not any(gains.values()):
        raise ValueError(f"graph.pinned = {dict(pinned)!r}: expected at least one pinned aircraft with b > 0")
    return gains
