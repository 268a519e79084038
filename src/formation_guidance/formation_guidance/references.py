"""Reference trajectories: pure functions of time returning position, velocity and acceleration (ENU, SI)."""
from __future__ import annotations

import math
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

    def sample(self, t: float) -> ReferenceSample:
        velocity = np.asarray(self.velocity_mps, float)
        return ReferenceSample(np.asarray(self.start_m, float) + velocity * t, velocity, np.zeros(3))
