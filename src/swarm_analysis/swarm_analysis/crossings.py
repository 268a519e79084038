"""Swap-sides crossings: a family of scenarios in which aircraft of a formation trade slots, and
the closest approaches they fly. For property tests and sweeps of a safety filter in the whole
stack (plant, observer, tracking controller, trigger, neighbours known from their broadcasts).

A case starts from a base scenario (its models, guidance, avoidance and disturbance settings) and
replaces its formation: N aircraft fly east at the formation's speed in slots of the y-z plane
(m, around the formation centre) and at `switch_s` every aircraft is asked for the slot of a
permutation, through the formation change's exponential of time constant `time_constant_s`, so
that their paths cross in 3-D. An obstacle may sit on one aircraft's new path. Every aircraft
hears every other (complete graph) and is pinned.

`Approaches` is the step hook that measures what matters for safety: per pair and per obstacle the
smallest distance, continuous between the samples (the relative motion linear over a step: the
remaining error is ⅛ ‖Δa‖ dt², 0.005 m for two aircraft at 6 g and dt = 0.02 s).
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from collision_avoidance.layer_certificate import segment_minimum as closest_on_segments  # min over s ∈ [0, 1] of ‖start + s (end − start)‖


@dataclass(frozen=True)
class SwapCase:
    """slots_m: one (y, z) per aircraft (m); permutation: aircraft i moves to slot permutation[i];
    obstacle: (aircraft, offset y, offset z (m) from its new slot, x (m) along the track) or None."""

    slots_m: tuple[tuple[float, float], ...]
    permutation: tuple[int, ...]
    switch_s: float
    time_constant_s: float
    duration_s: float
    obstacle: tuple[int, float, float, float] | None = None
    obstacle_radius_m: float = 15.0

    def __post_init__(self):
        n = len(self.slots_m)
        if sorted(self.permutation) != list(range(n)):
            raise ValueError(f"permutation {self.permutation}: expected a permutation of 0..{n - 1}")
        if not 0.0 < self.switch_s < self.duration_s:
            raise ValueError(f"switch_s = {self.switch_s}: expected a time within the run (0, {self.duration_s}) s")

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(f"uav{i + 1}" for i in range(len(self.slots_m)))

    def scenario(self, base: dict) -> dict:
        """The scenario (raw, as loaded from YAML) of this case, on `base`'s settings."""
        raw = {key: value for key, value in base.items() if key not in ("formation", "aircraft", "obstacles")}
        formation = base["formation"]
        velocity = [float(v) for v in formation["velocity_mps"]]
        speed = float(np.linalg.norm(velocity))
        model = base["aircraft"][0]["model"]
        raw.update(name=f"swap_{len(self.slots_m)}", duration_s=self.duration_s)
        raw["formation"] = {"type": "formation_change", "start_m": [0.0, 0.0, 0.0], "velocity_mps": [speed, 0.0, 0.0],
                            "stage_times_s": [0.0, self.switch_s], "time_constant_s": self.time_constant_s,
                            "offsets_m": {a: [[0.0, *self.slots_m[i]], [0.0, *self.slots_m[self.permutation[i]]]]
                                          for i, a in enumerate(self.ids)}}
        raw["aircraft"] = [{"id": a, "model": model, "initial": {"position_m": [0.0, *self.slots_m[i]], "airspeed_mps": speed,
                                                                "course_deg": 90.0, "flight_path_deg": 0.0}}
                           for i, a in enumerate(self.ids)]
        raw["obstacles"] = []
        if self.obstacle is not None:
            aircraft, dy, dz, x = self.obstacle
            y, z = self.slots_m[self.permutation[aircraft]]
            raw["obstacles"] = [{"center_m": [x, y + dy, z + dz], "radius_m": self.obstacle_radius_m}]
        communication = dict(base["communication"])
        communication["graph"] = {"type": "complete", "pinned": {a: 1.0 for a in self.ids}}
        raw["communication"] = communication
        return raw


class Approaches:
    """Step hook: the smallest distance of every pair and of every aircraft to every obstacle
    centre (m), continuous between samples, and when it happened (s)."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.pairs = list(itertools.combinations(range(len(scenario.ids)), 2))
        self.obstacles = np.array([o.center_m for o in scenario.obstacles], dtype=float).reshape(-1, 3)
        self.pair_m = np.full(len(self.pairs), np.inf)
        self.pair_at_s = np.zeros(len(self.pairs))
        self.obstacle_m = np.full((len(scenario.ids), len(self.obstacles)), np.inf)
        self._previous = None

    def advanced(self, k: int, swarm) -> None:
        positions = np.array([agent.kinematics().position_m for agent in swarm.agents])
        previous = positions if self._previous is None else self._previous
        i, j = np.array(self.pairs).reshape(-1, 2).T
        if len(self.pairs):
            d = closest_on_segments(previous[i] - previous[j], positions[i] - positions[j])
            closer = d < self.pair_m
            self.pair_m[closer], self.pair_at_s[closer] = d[closer], k * self.scenario.step_s
        for o, centre in enumerate(self.obstacles):
            self.obstacle_m[:, o] = np.minimum(self.obstacle_m[:, o], closest_on_segments(previous - centre, positions - centre))
        self._previous = positions

    def published(self, k, t_ns, messages) -> None:
        pass

    def closest_pair(self) -> tuple[float, str, float]:
        """(distance m, "uavA-uavB", time s) of the closest pair."""
        n = int(np.argmin(self.pair_m))
        a, b = self.pairs[n]
        return float(self.pair_m[n]), f"{self.scenario.ids[a]}-{self.scenario.ids[b]}", float(self.pair_at_s[n])
