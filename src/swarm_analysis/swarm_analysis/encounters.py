"""Encounters of many aircraft at once, on straight legs in the ground frame: the geometry families
of the safety matrix (`bench/safety_matrix.py`) and of the layers' property test.

Every aircraft flies a straight leg of its own (`formation: straight_legs`), level, and the legs of
a case meet at `meet_s`:

- swap: N aircraft from a circle round one point through it, headings spread round the circle
  (each within a quarter of its share of it), missing the point by up to 3 m: all at once.
- head_on: two groups flying east and west on the same lanes 40 m apart, head-on pair by pair.
- converging: headings spread over 120°, through one point.
- overtaking: one lane (3 m of lateral scatter), speeds spread over 190-260 m/s, every aircraft at
  the same point at `meet_s`: the faster overtake the slower, all of them at once.
- random: headings, speeds (195-255 m/s), meeting points (within 150 m) and times (±2 s) at random,
  no two legs within 20 m of each other before meet_s − 4 s.

Half the cases (odd seeds) put an obstacle (radius 15 m) on uav1's leg 6 s before the meeting
(overtaking: 3 s after it, the lane being everyone's, so that no aircraft meets it before its
activation range), up to 10 m off it. Cases are built on a base scenario's models, guidance, avoidance, trigger and
disturbance (paper 001's), every aircraft hearing every other; an observer's rule grid is widened
to the legs' headings.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

GEOMETRIES = ("swap", "head_on", "converging", "overtaking", "random")
LANE_M = 40.0
OBSTACLE_RADIUS_M = 15.0
OBSTACLE_LEAD_S = 6.0
OBSTACLE_TRAIL_S = 3.0
RANDOM_RANGE_M = 20.0
RANDOM_LEAD_S = 4.0

LINKS: dict[str, dict] = {
    "none": {},
    "100 ms": {"delay": {"fixed_s": 0.1, "jitter_s": 0.02}},
    "200 ms": {"delay": {"fixed_s": 0.2, "jitter_s": 0.05}},
    "300 ms": {"delay": {"fixed_s": 0.3, "jitter_s": 0.05}},
    "30 % loss": {"drop": {"model": "independent", "probability": 0.3}},
    "30 % loss + 100 ms": {"drop": {"model": "independent", "probability": 0.3}, "delay": {"fixed_s": 0.1}},
    "50 % bursts + 200 ms": {"drop": {"model": "gilbert_elliott", "good_to_bad": 0.2, "bad_to_good": 0.2},
                             "delay": {"fixed_s": 0.2}},
    "uav1 silent + 200 ms": {"silence": [{"aircraft": "uav1", "at_s": 5.0}], "delay": {"fixed_s": 0.2}},
}
"""The links of the matrix (`faults:` sections): delays with jitter, independent loss,
Gilbert-Elliott bursts of mean length 5 messages at a mean loss of 50 %, and a neighbour that goes
silent for good 5 s in (its radio: it flies on) over a 200 ms link."""


def first_encounter_s(starts_m: np.ndarray, velocities_mps: np.ndarray, range_m: float) -> float:
    """The first time two of the straight tracks come within `range_m` horizontally (s, from t = 0;
    inf if never)."""
    first = math.inf
    for i in range(len(starts_m)):
        for j in range(i + 1, len(starts_m)):
            p, v = (starts_m[i] - starts_m[j])[:2], (velocities_mps[i] - velocities_mps[j])[:2]
            a, b, c = float(v @ v), 2.0 * float(p @ v), float(p @ p) - range_m ** 2
            if c <= 0.0:
                return 0.0
            if a > 0.0 and b * b >= 4.0 * a * c and (t := (-b - math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)) >= 0.0:
                first = min(first, t)
    return first


@dataclass(frozen=True)
class EncounterCase:
    """One case: `geometry` of GEOMETRIES, `aircraft` N, `seed`; legs meet at `meet_s`, the run
    lasts `after_s` longer."""

    geometry: str
    aircraft: int
    seed: int
    meet_s: float = 15.0
    after_s: float = 8.0
    speed_mps: float = 200.0

    def __post_init__(self):
        if self.geometry not in GEOMETRIES:
            raise ValueError(f"geometry = {self.geometry!r}: expected one of {', '.join(GEOMETRIES)}")
        if self.aircraft < 2:
            raise ValueError(f"aircraft = {self.aircraft}: expected at least 2 aircraft for an encounter")

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(f"uav{i + 1}" for i in range(self.aircraft))

    @property
    def has_obstacle(self) -> bool:
        return self.seed % 2 == 1

    def legs(self) -> tuple[np.ndarray, np.ndarray]:
        """(starts, velocities), N×3 each (m, m/s)."""
        rng = np.random.default_rng([self.seed, self.aircraft, GEOMETRIES.index(self.geometry)])
        n, t = self.aircraft, self.meet_s
        if self.geometry == "random":
            return self._random_legs(rng)
        if self.geometry == "head_on":
            east = np.arange(n) % 2 == 0
            lanes = (np.arange(n) // 2 - (math.ceil(n / 2) - 1) / 2) * LANE_M + rng.uniform(-3.0, 3.0, n)
            headings, speeds, misses = np.where(east, 0.0, math.pi), np.full(n, self.speed_mps), lanes * np.where(east, 1.0, -1.0)
        elif self.geometry == "overtaking":
            headings = np.full(n, rng.uniform(0.0, 2 * math.pi))
            speeds, misses = rng.permutation(np.linspace(190.0, 260.0, n)), rng.uniform(-3.0, 3.0, n)
        else:
            spread = 2 * math.pi / n if self.geometry == "swap" else (2 * math.pi / 3) / max(n - 1, 1)
            first = rng.uniform(0.0, 2 * math.pi) - (0.0 if self.geometry == "swap" else math.pi / 3)
            headings = first + spread * (np.arange(n) + rng.uniform(-0.25, 0.25, n))
            speeds, misses = np.full(n, self.speed_mps), rng.uniform(-3.0, 3.0, n)
        return _through(np.zeros((n, 2)), headings, speeds, misses, np.full(n, t))

    def _random_legs(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Drawn again until no two legs come within RANDOM_RANGE_M before meet_s − RANDOM_LEAD_S
        (two near-parallel legs would otherwise meet from the start)."""
        n = self.aircraft
        for _ in range(10_000):
            legs = _through(rng.uniform(-150.0, 150.0, (n, 2)), rng.uniform(0.0, 2 * math.pi, n), rng.uniform(195.0, 255.0, n),
                            np.zeros(n), self.meet_s + rng.uniform(-2.0, 2.0, n))
            if first_encounter_s(*legs, RANDOM_RANGE_M) >= self.meet_s - RANDOM_LEAD_S:
                return legs
        raise ValueError(f"no random legs of {n} aircraft without an early encounter (seed {self.seed})")

    def obstacle(self) -> dict | None:
        """uav1's obstacle (odd seeds), as a scenario entry."""
        if not self.has_obstacle:
            return None
        rng = np.random.default_rng([self.seed, self.aircraft, 99])
        starts, velocities = self.legs()
        heading = velocities[0, :2] / np.linalg.norm(velocities[0, :2])
        lead_s = -OBSTACLE_TRAIL_S if self.geometry == "overtaking" else OBSTACLE_LEAD_S
        point = starts[0, :2] + velocities[0, :2] * (self.meet_s - lead_s)
        point = point + rng.uniform(-10.0, 10.0) * np.array([-heading[1], heading[0]])
        return {"center_m": [float(point[0]), float(point[1]), float(rng.uniform(-10.0, 10.0))], "radius_m": OBSTACLE_RADIUS_M}

    def scenario(self, base: dict, faults: dict | None = None) -> dict:
        """The scenario (raw, as loaded from YAML) of this case on `base`'s settings, with `faults`."""
        starts, velocities = self.legs()
        raw = {key: value for key, value in base.items() if key not in ("formation", "aircraft", "obstacles", "faults")}
        model = base["aircraft"][0]["model"]
        raw.update(name=f"{self.geometry}_{self.aircraft}_{self.seed}", duration_s=self.meet_s + self.after_s)
        raw["formation"] = {"type": "straight_legs",
                            "legs": {a: {"start_m": [float(x) for x in starts[i]], "velocity_mps": [float(x) for x in velocities[i]]}
                                     for i, a in enumerate(self.ids)}}
        raw["aircraft"] = [{"id": a, "model": model} for a in self.ids]
        obstacle = self.obstacle()
        raw["obstacles"] = [] if obstacle is None else [obstacle]
        observer = raw.get("guidance", {}).get("observer", {})
        if "grid_lower_mps" in observer:  # the rule grid over every heading the legs fly
            reach = float(np.abs(velocities).max()) + 10.0
            raw["guidance"] = {**raw["guidance"], "observer": {**observer, "grid_lower_mps": [-reach, -reach, observer["grid_lower_mps"][2]],
                                                               "grid_upper_mps": [reach, reach, observer["grid_upper_mps"][2]]}}
        communication = dict(base["communication"])
        communication["graph"] = {"type": "complete", "pinned": {a: 1.0 for a in self.ids}}
        raw["communication"] = communication
        if faults:
            raw["faults"] = {"seed": self.seed, **faults}
        return raw


def _through(points_m: np.ndarray, headings_rad: np.ndarray, speeds_mps: np.ndarray, misses_m: np.ndarray,
             times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Level legs that pass `misses_m` to the left of `points_m` at `times_s`."""
    direction = np.stack((np.cos(headings_rad), np.sin(headings_rad)), axis=1)
    left = np.stack((-direction[:, 1], direction[:, 0]), axis=1)
    n = len(points_m)
    velocities = np.zeros((n, 3))
    velocities[:, :2] = direction * speeds_mps[:, None]
    starts = np.zeros((n, 3))
    starts[:, :2] = points_m + left * misses_m[:, None] - velocities[:, :2] * times_s[:, None]
    return starts, velocities
