"""Reference trajectories: pure functions of time returning position, velocity and acceleration (ENU, SI)."""
from __future__ import annotations

import bisect
import functools
import math
import weakref
from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class ReferenceSample:
    position_m: np.ndarray
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray


class Reference(Protocol):
    def sample(self, t: float) -> ReferenceSample: ...


SAMPLE_CACHE_SIZE = 4096
"""Samples a reference keeps before it forgets them all: a few per aircraft and step."""
_SAMPLES = "_remembered_samples"
_shared_tables: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Reference → its table t → sample, one table per set of equal references."""


def memoised(sample):
    """`sample(reference, t)` remembered by (reference, t): a reference is a frozen value and its
    sample a pure function of time, and every aircraft samples its own and each in-neighbour's
    reference at the same t_k (and at the stamps of their broadcasts), so most calls repeat one
    already made, by this aircraft or another holding an equal reference. Equal references share
    one table (found by hash once per reference object, which then holds it: hashing a reference
    on every call would cost more than many samples); the arrays of a sample are shared by those
    callers and therefore read-only. A reference with an unhashable field is sampled afresh each
    call."""
    @functools.wraps(sample)
    def wrapper(reference, t: float) -> ReferenceSample:
        table = reference.__dict__.get(_SAMPLES)
        if table is None:
            try:
                table = _shared_tables.setdefault(reference, {})
            except TypeError:  # an unhashable field (an array given for a tuple): computed every time
                return sample(reference, t)
            object.__setattr__(reference, _SAMPLES, table)  # a cache, not a field: equality and hash ignore it
        result = table.get(t)
        if result is None:
            if len(table) >= SAMPLE_CACHE_SIZE:
                table.clear()
            result = table[t] = sample(reference, t)
            for array in (result.position_m, result.velocity_mps, result.acceleration_mps2):
                array.flags.writeable = False
        return result
    return wrapper


@dataclass(frozen=True)
class OrbitReference:
    """A point moving on a horizontal circle: the circular-formation slot of paper 000.

    θ(t) = θ₀ + s·(V/R)·t with s = +1 counter-clockwise (seen from above), −1 clockwise;
    p = c + R [cos θ, sin θ, 0].
    """

    center_m: tuple[float, float, float]
    radius_m: float
    airspeed_mps: float
    phase_rad: float
    direction: int = 1

    @property
    def angular_rate_radps(self) -> float:
        return self.direction * self.airspeed_mps / self.radius_m

    @memoised
    def sample(self, t: float) -> ReferenceSample:
        omega = self.angular_rate_radps
        theta = self.phase_rad + omega * t
        radial = np.array([math.cos(theta), math.sin(theta), 0.0])
        tangential = np.array([-math.sin(theta), math.cos(theta), 0.0])
        return ReferenceSample(
            np.asarray(self.center_m, float) + self.radius_m * radial,
            self.radius_m * omega * tangential,
            -self.radius_m * omega**2 * radial,
        )


@dataclass(frozen=True)
class LineReference:
    """Straight, constant-velocity flight: p = p₀ + v t."""

    start_m: tuple[float, float, float]
    velocity_mps: tuple[float, float, float]

    @memoised
    def sample(self, t: float) -> ReferenceSample:
        velocity = np.array(self.velocity_mps, float)
        return ReferenceSample(np.asarray(self.start_m, float) + velocity * t, velocity, np.zeros(3))


@dataclass(frozen=True)
class FormationChangeReference:
    """A slot in a formation that flies at constant velocity and changes shape in stages
    (paper 001 §4, the references p_d1..p_d4):

        p_d(t) = p₀ + v t + o(t),   o(t) = o_s + (o(t_s) − o_s) e^{−(t − t_s)/τ}   for t_s ≤ t < t_{s+1}

    with o(t) = o_0 before the second stage. `stage_times_s` are t_0 = 0 < t_1 < ...; `offsets_m`
    the slot offsets o_s (m) from the formation's moving centre p₀ + v t. o(t_s) is the previous
    stage's value at the switch, so p_d is continuous; its velocity steps by (o_s − o(t_s))/τ at
    each switch, as the paper's exponential transitions do.
    """

    start_m: tuple[float, float, float]
    velocity_mps: tuple[float, float, float]
    stage_times_s: tuple[float, ...]
    offsets_m: tuple[tuple[float, float, float], ...]
    time_constant_s: float

    def __post_init__(self):
        times = self.stage_times_s
        if len(times) != len(self.offsets_m) or not times or times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError(f"stage_times_s = {times}: expected 0 = t_0 < t_1 < ... with one offset per stage")
        if not self.time_constant_s > 0.0:
            raise ValueError(f"time_constant_s = {self.time_constant_s}: expected a positive time constant (s)")

    @functools.cached_property
    def _start_offsets(self) -> tuple[np.ndarray, ...]:
        """o(t_s) for every stage s: where each transition starts from (stage 0 holds o_0); a
        function of the frozen fields alone, so worked out once per reference."""
        starts = [np.asarray(self.offsets_m[0], float)]
        for s in range(1, len(self.offsets_m)):
            target = np.asarray(self.offsets_m[s - 1], float)
            decay = math.exp(-(self.stage_times_s[s] - self.stage_times_s[s - 1]) / self.time_constant_s)
            starts.append(target + (starts[s - 1] - target) * decay)
        return tuple(starts)

    def _offset(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """o(t), o'(t), o''(t) in the stage t falls in."""
        stage = max(0, bisect.bisect_right(self.stage_times_s, t) - 1)
        target = np.asarray(self.offsets_m[stage], float)
        if stage == 0:
            return target, np.zeros(3), np.zeros(3)
        tau = self.time_constant_s
        gap = (self._start_offsets[stage] - target) * math.exp(-(t - self.stage_times_s[stage]) / tau)
        return target + gap, -gap / tau, gap / tau**2

    @memoised
    def sample(self, t: float) -> ReferenceSample:
        offset, rate, accel = self._offset(t)
        velocity = np.asarray(self.velocity_mps, float)
        return ReferenceSample(np.asarray(self.start_m, float) + velocity * t + offset, velocity + rate, accel)
