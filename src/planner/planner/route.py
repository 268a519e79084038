"""The one interface every route offers to whoever flies it.

A route is a curve in the ENU world frame (x east, y north, z up; m) parametrised by its arc
length s ∈ [0, length_m]. Every route — a 2-D or 3-D Dubins path, a Pythagorean-hodograph quintic,
a re-planned composite — answers the same questions:

- `position(s)`, `tangent(s)` (unit vector), `curvature(s)` (1/m, of the space curve, ≥ 0) and
  `yaw(s)` (ENU yaw of the tangent, counter-clockwise from east), all vectorised over arrays of s;
- `sample(step_m)`: poses at arc lengths at most `step_m` apart, first and last pose included,
  (n, 3) columns x, y, yaw for a planar route and (n, 4) x, y, z, yaw for a 3-D one;
- `segments(chord_error_m)`: the straight lines and circular arcs (helices when climbing) the
  route is made of, or that approximate it within `chord_error_m` where it is not made of them
  (`exact_segments` says which). These are what a Beard & McLain ch. 11 path manager flies:
  a `Line` is their (origin r, direction q) and an `Arc` their orbit (centre c, radius ρ,
  direction λ), with λ = +1 counter-clockwise seen from above (a left turn) in ENU.

`Line` and `Arc` are routes themselves; `Chain` joins any routes end to end.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

CONTINUITY_TOLERANCE_M = 1e-6
"""How far the end of one part of a `Chain` may lie from the start of the next (m; and the same
number, dimensionless, for their unit tangents): round-off, not a gap."""


class Route(ABC):
    """A curve parametrised by arc length; see the module docstring."""

    planar: bool
    """True when the route lies in a horizontal plane and `sample` returns (x, y, yaw)."""

    exact_segments: bool = True
    """True when `segments()` is the route itself, False when it approximates it."""

    @property
    @abstractmethod
    def length_m(self) -> float:
        """Arc length of the whole route (m)."""

    @abstractmethod
    def position(self, s_m) -> np.ndarray:
        """ENU position(s) at arc length(s) `s_m`: shape (..., 3), m."""

    @abstractmethod
    def tangent(self, s_m) -> np.ndarray:
        """Unit tangent(s) at arc length(s) `s_m`: shape (..., 3)."""

    @abstractmethod
    def curvature(self, s_m) -> np.ndarray:
        """Curvature κ(s) ≥ 0 of the space curve (1/m), shape of `s_m`."""

    @property
    @abstractmethod
    def max_curvature_per_m(self) -> float:
        """max over s of κ(s) (1/m)."""

    @abstractmethod
    def segments(self, chord_error_m: float = 0.1) -> tuple[Line | Arc, ...]:
        """Lines and arcs, each within `chord_error_m` of the route (exact ones: the route itself).
        Zero-length pieces are left out: a path manager has nothing to fly on them."""

    def yaw(self, s_m) -> np.ndarray:
        """ENU yaw of the tangent (rad, counter-clockwise from east)."""
        t = self.tangent(s_m)
        return np.arctan2(t[..., 1], t[..., 0])

    def flight_path_angle(self, s_m) -> np.ndarray:
        """Flight-path angle γ = asin(t_z) of the tangent (rad, positive climbing)."""
        return np.arcsin(np.clip(self.tangent(s_m)[..., 2], -1.0, 1.0))

    def arc_lengths(self, step_m: float) -> np.ndarray:
        """Arc lengths from 0 to `length_m`, both included, evenly spaced at most `step_m` apart
        (two values, 0 and 0, for a route of zero length: its start and its end)."""
        if not step_m > 0.0:
            raise ValueError(f"step_m = {step_m}: expected a positive arc-length step (m)")
        count = max(2, math.ceil(self.length_m / step_m - 1e-12) + 1)
        return np.linspace(0.0, self.length_m, count)

    def sample(self, step_m: float) -> np.ndarray:
        """Poses along the route from start to end: (n, 3) x, y, yaw if planar else (n, 4) x, y, z, yaw."""
        s = self.arc_lengths(step_m)
        p = self.position(s)
        columns = (p[:, 0], p[:, 1]) if self.planar else (p[:, 0], p[:, 1], p[:, 2])
        return np.column_stack(columns + (self.yaw(s),))

    @property
    def start_m(self) -> np.ndarray:
        return self.position(0.0)

    @property
    def end_m(self) -> np.ndarray:
        return self.position(self.length_m)


def _as_array(s_m) -> np.ndarray:
    return np.asarray(s_m, dtype=float)


@dataclass(frozen=True)
class Line(Route):
    """Straight segment from `start_m` along unit `direction` for `length` m (a climb if the
    direction has a z component). Its direction is kept even at zero length, so a degenerate
    segment inside a Dubins word still has the tangent the aircraft flies there."""

    start: np.ndarray
    direction: np.ndarray
    length: float
    kind: str = field(default="S", init=False)

    def __post_init__(self):
        start = np.asarray(self.start, dtype=float).reshape(3)
        direction = np.asarray(self.direction, dtype=float).reshape(3)
        norm = float(np.linalg.norm(direction))
        if not abs(norm - 1.0) < 1e-9:
            raise ValueError(f"line direction {direction} has norm {norm}: expected a unit vector")
        if not (self.length >= 0.0 and math.isfinite(self.length)):
            raise ValueError(f"line length = {self.length}: expected a finite length ≥ 0 (m)")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "direction", direction / norm)

    @classmethod
    def between(cls, start_m, end_m) -> Line:
        start, end = np.asarray(start_m, dtype=float), np.asarray(end_m, dtype=float)
        chord = end - start
        length = float(np.linalg.norm(chord))
        if length == 0.0:
            raise ValueError(f"line from {start} to itself: the direction is undefined")
        return cls(start, chord / length, length)

    @property
    def planar(self) -> bool:
        return self.direction[2] == 0.0

    @property
    def length_m(self) -> float:
        return self.length

    @property
    def start_m(self) -> np.ndarray:
        return self.start

    @cached_property
    def end_m(self) -> np.ndarray:
        return self.start + self.length * self.direction

    @property
    def centre_m(self) -> None:
        """A straight segment has no centre (kept so every segment answers (type, length, centre))."""
        return None

    def position(self, s_m) -> np.ndarray:
        return self.start + _as_array(s_m)[..., None] * self.direction

    def tangent(self, s_m) -> np.ndarray:
        return np.broadcast_to(self.direction, _as_array(s_m).shape + (3,)).copy()

    def curvature(self, s_m) -> np.ndarray:
        return np.zeros(_as_array(s_m).shape)

    @property
    def max_curvature_per_m(self) -> float:
        return 0.0

    def segments(self, chord_error_m: float = 0.1) -> tuple[Line, ...]:
        return (self,) if self.length > 0.0 else ()

    def reversed(self) -> Line:
        return Line(self.end_m, -self.direction, self.length)

    def lifted(self, altitude_m: float, climb_per_m: float) -> Line:
        """The same segment starting at `altitude_m`, climbing `climb_per_m` per metre flown horizontally."""
        horizontal = self.direction[:2] / max(np.linalg.norm(self.direction[:2]), 1e-300)
        direction = np.append(horizontal, climb_per_m) / math.hypot(1.0, climb_per_m)
        start = np.array([self.start[0], self.start[1], altitude_m])
        horizontal_length = self.length * float(np.linalg.norm(self.direction[:2]))
        return Line(start, direction, horizontal_length * math.hypot(1.0, climb_per_m))

    @property
    def horizontal_length_m(self) -> float:
        return self.length * float(np.linalg.norm(self.direction[:2]))


@dataclass(frozen=True)
class Arc(Route):
    """Circular arc about `centre` (its z is the altitude where the arc starts) of `radius_m`,
    turning `direction` = +1 counter-clockwise (left) or −1 clockwise (right) seen from above,
    from polar angle `start_angle_rad` (of the start point about the centre, from east) through
    `sweep_rad` ≥ 0 (more than 2π for a helix of several turns), climbing `climb_m` on the way."""

    centre: np.ndarray
    radius_m: float
    direction: int
    start_angle_rad: float
    sweep_rad: float
    climb_m: float = 0.0

    def __post_init__(self):
        centre = np.asarray(self.centre, dtype=float).reshape(3)
        if not (self.radius_m > 0.0 and math.isfinite(self.radius_m)):
            raise ValueError(f"arc radius_m = {self.radius_m}: expected a finite radius > 0 (m)")
        if self.direction not in (1, -1):
            raise ValueError(f"arc direction = {self.direction}: expected +1 (left, CCW) or −1 (right, CW)")
        if not (self.sweep_rad >= 0.0 and math.isfinite(self.sweep_rad)):
            raise ValueError(f"arc sweep_rad = {self.sweep_rad}: expected a finite angle ≥ 0 (rad)")
        object.__setattr__(self, "centre", centre)

    @classmethod
    def leaving(cls, position_m, yaw_rad: float, radius_m: float, direction: int, sweep_rad: float,
                climb_m: float = 0.0) -> Arc:
        """The arc an aircraft at `position_m` flying `yaw_rad` turns through (left: direction +1)."""
        x, y, z = np.asarray(position_m, dtype=float).reshape(3)
        # The centre lies a radius to the left (or right) of the heading.
        cx = x - direction * radius_m * math.sin(yaw_rad)
        cy = y + direction * radius_m * math.cos(yaw_rad)
        return cls(np.array([cx, cy, z]), radius_m, direction, yaw_rad - direction * math.pi / 2.0, sweep_rad, climb_m)

    @property
    def kind(self) -> str:
        return "L" if self.direction > 0 else "R"

    @property
    def planar(self) -> bool:
        return self.climb_m == 0.0

    @property
    def centre_m(self) -> np.ndarray:
        return self.centre

    @property
    def horizontal_length_m(self) -> float:
        return self.radius_m * self.sweep_rad

    @cached_property
    def length_m(self) -> float:
        return math.hypot(self.horizontal_length_m, self.climb_m)

    @cached_property
    def start_m(self) -> np.ndarray:
        angle = self.start_angle_rad
        return np.array([self.centre[0] + self.radius_m * math.cos(angle), self.centre[1] + self.radius_m * math.sin(angle),
                         self.centre[2]])

    @cached_property
    def end_m(self) -> np.ndarray:
        angle = self.end_angle_rad
        return np.array([self.centre[0] + self.radius_m * math.cos(angle), self.centre[1] + self.radius_m * math.sin(angle),
                         self.centre[2] + self.climb_m])

    def _fraction(self, s_m) -> np.ndarray:
        s = _as_array(s_m)
        return s / self.length_m if self.length_m > 0.0 else np.zeros(s.shape)

    def _polar_angle(self, s_m) -> np.ndarray:
        return self.start_angle_rad + self.direction * self.sweep_rad * self._fraction(s_m)

    def position(self, s_m) -> np.ndarray:
        u = self._fraction(s_m)
        angle = self.start_angle_rad + self.direction * self.sweep_rad * u
        return np.stack([self.centre[0] + self.radius_m * np.cos(angle),
                         self.centre[1] + self.radius_m * np.sin(angle),
                         self.centre[2] + self.climb_m * u], axis=-1)

    def tangent(self, s_m) -> np.ndarray:
        angle = self._polar_angle(s_m)
        if self.length_m == 0.0:
            horizontal, vertical = 1.0, 0.0
        else:
            horizontal, vertical = self.horizontal_length_m / self.length_m, self.climb_m / self.length_m
        return np.stack([-self.direction * horizontal * np.sin(angle), self.direction * horizontal * np.cos(angle),
                         np.full(np.shape(angle), vertical)], axis=-1)

    def curvature(self, s_m) -> np.ndarray:
        return np.full(_as_array(s_m).shape, self.max_curvature_per_m)

    @property
    def max_curvature_per_m(self) -> float:
        """κ = ρ/(ρ² + b²) of a helix of radius ρ and pitch b = climb/sweep per radian: 1/ρ when level."""
        if self.climb_m == 0.0:
            return 1.0 / self.radius_m
        pitch = self.climb_m / self.sweep_rad if self.sweep_rad > 0.0 else math.inf
        return self.radius_m / (self.radius_m**2 + pitch**2)

    def segments(self, chord_error_m: float = 0.1) -> tuple[Arc, ...]:
        return (self,) if self.sweep_rad > 0.0 else ()

    @property
    def end_angle_rad(self) -> float:
        return self.start_angle_rad + self.direction * self.sweep_rad

    def reversed(self) -> Arc:
        centre = np.array([self.centre[0], self.centre[1], self.centre[2] + self.climb_m])
        return Arc(centre, self.radius_m, -self.direction, self.end_angle_rad, self.sweep_rad, -self.climb_m)

    def lifted(self, altitude_m: float, climb_per_m: float) -> Arc:
        centre = np.array([self.centre[0], self.centre[1], altitude_m])
        return Arc(centre, self.radius_m, self.direction, self.start_angle_rad, self.sweep_rad,
                   self.horizontal_length_m * climb_per_m)


class Chain(Route):
    """Routes joined end to end (each part starts where the previous ends, with the same tangent)."""

    def __init__(self, parts, planar: bool | None = None, joined_by_construction: bool = False):
        """`joined_by_construction`: the caller built each part from the end of the previous one
        (a Dubins word), so the join check — most of the cost of a short chain — is skipped."""
        self.parts = tuple(parts)
        if not self.parts:
            raise ValueError("a chain needs at least one part")
        if not joined_by_construction:
            self._check_joins()
        # Arc length is carried by the parts of non-zero length only (all of them zero: the first).
        self._active = [p for p in self.parts if p.length_m > 0.0] or [self.parts[0]]
        self._offsets = np.concatenate([[0.0], np.cumsum([p.length_m for p in self._active])])
        self.planar = all(p.planar for p in self.parts) if planar is None else planar
        self.exact_segments = all(p.exact_segments for p in self.parts)

    def _check_joins(self) -> None:
        """Each part starts where the previous ends, and with the tangent the last part of non-zero
        length ended with (a part of zero length has a position but no direction of its own)."""
        tangent = None
        for k, (before, after) in enumerate(zip(self.parts, self.parts[1:])):
            gap = float(np.linalg.norm(before.end_m - after.start_m))
            if before.length_m > 0.0:
                tangent = before.tangent(before.length_m)
            turn = float(np.linalg.norm(tangent - after.tangent(0.0))) if tangent is not None and after.length_m > 0.0 else 0.0
            if gap > CONTINUITY_TOLERANCE_M or turn > CONTINUITY_TOLERANCE_M:
                raise ValueError(f"chain parts {k} and {k + 1} do not join: gap {gap:.3g} m, tangent jump {turn:.3g}: "
                                 "expected each part to start where the previous ends, with its tangent")

    @property
    def length_m(self) -> float:
        return float(self._offsets[-1])

    def _evaluate(self, method: str, s_m, trailing: tuple) -> np.ndarray:
        s = _as_array(s_m)
        flat = s.reshape(-1)
        # Each s belongs to the last part whose start it has reached (ends go to the last part).
        index = np.clip(np.searchsorted(self._offsets, flat, side="right") - 1, 0, len(self._active) - 1)
        out = np.empty(flat.shape + trailing)
        for k in np.unique(index):
            mask = index == k
            out[mask] = getattr(self._active[k], method)(flat[mask] - self._offsets[k])
        return out.reshape(s.shape + trailing)

    def position(self, s_m) -> np.ndarray:
        return self._evaluate("position", s_m, (3,))

    def tangent(self, s_m) -> np.ndarray:
        return self._evaluate("tangent", s_m, (3,))

    def curvature(self, s_m) -> np.ndarray:
        return self._evaluate("curvature", s_m, ())

    @property
    def max_curvature_per_m(self) -> float:
        return max(p.max_curvature_per_m for p in self.parts if p.length_m > 0.0) if self.length_m > 0.0 else 0.0

    def segments(self, chord_error_m: float = 0.1) -> tuple[Line | Arc, ...]:
        return tuple(segment for part in self.parts for segment in part.segments(chord_error_m))

    @property
    def start_m(self) -> np.ndarray:
        return self.parts[0].start_m

    @property
    def end_m(self) -> np.ndarray:
        return self.parts[-1].end_m


def joint_poses(route: Route, max_turn_rad: float = math.pi / 8.0, chord_error_m: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """The route as the poses a path manager needs to rebuild its lines and arcs: (s, poses) with
    s the arc lengths (n,) and poses (n, 4) x, y, z, yaw (ENU; yaw of the tangent), from start to
    end, every joint between `segments(chord_error_m)` included and each arc cut into equal pieces
    of at most `max_turn_rad` (< π).

    Between consecutive poses the route is then either the straight line joining them (equal
    yaws) or the one circular arc leaving the first pose tangentially through the second (its
    turn is the yaw change, its radius chord / (2 sin(turn/2))), climbing linearly: circular
    interpolation, so the list rebuilds the route exactly (PH legs: their chords)."""
    if not 0.0 < max_turn_rad < math.pi:
        raise ValueError(f"max_turn_rad = {max_turn_rad}: expected an angle in (0, π) rad")
    s_offsets, poses = [], []
    s = 0.0
    for piece in route.segments(chord_error_m) or (Line(route.start_m, route.tangent(0.0), 0.0),):
        pieces = 1 if isinstance(piece, Line) else max(1, math.ceil(piece.sweep_rad / max_turn_rad - 1e-12))
        for k in range(pieces):
            s_local = piece.length_m * k / pieces
            s_offsets.append(s + s_local)
            poses.append(_pose_at(piece, s_local))
        s += piece.length_m
        last = piece
    s_offsets.append(s)
    poses.append(_pose_at(last, last.length_m))
    return np.array(s_offsets), np.array(poses)


def _pose_at(piece: Line | Arc, s_m: float) -> tuple[float, float, float, float]:
    x, y, z = piece.position(s_m)
    return float(x), float(y), float(z), float(piece.yaw(s_m))
