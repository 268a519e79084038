"""Collision avoidance for a circular formation: paper 000's APFfCM (Muslimov 2025, §2) and the
standard rotational APF it improves on (its Fig. 1, the algorithm of its ref. [20]).

Both are a layer on top of orbit following and phase spacing: they take the path-following
course command χ_c and speed command v_VF of one aircraft and return the course and speed it
flies, from the positions of its neighbours (horizontal components, ENU; paper 000's model (1)
is planar, the altitude is held). Nothing here knows how χ_c and v_VF were made.

Pairs. The paper numbers a pair so that aircraft i must end up ahead of aircraft i+1 in the
target formation; its T_prod tells whether i already is. Every aircraft evaluates each
neighbour as such a pair, taking the role "overtaking" (it is the i: required ahead of the
neighbour) or "overtaken" (it is the i+1), so the two aircraft of a pair compute the same
condition from their own estimates.

Eq. (2), FIRAS (`potentials.firas_potential`):  U = ½ k_r (1/d − 1/d_o)² for d ≤ d_o, else 0.
  With k_r in m⁴/s, −∇U is a velocity (m/s), the units of the path-following term below.

T_prod (§2, "third modification"):  T_prod = n·(d_i × d_{i+1}), n = [0, 0, 1], d_k the vector from
  the orbit's centre to aircraft k. The paper states its sign rule for its clockwise formation:
  T_prod > 0 ⟺ i is ahead of i+1 (within the central angle π). For either sense of rotation we
  use the oriented product −s·T_prod (s = +1 counter-clockwise), which is the paper's T_prod
  for s = −1 and is positive when i is ahead (`ordering_product`). Units: m².

Condition 1:  d ≤ d_o and T_prod < T_tresh;  Condition 2: its negation.

Sub-algorithms 1-2 (overtaking aircraft i), under Condition 1:
  f_i = R(λ)(−∇_{q_i} U(q_i, q_{i+1})) + η f^VF(q_i),   χ_c,i = atan2(f_E, f_N);  else f_i = f^VF(q_i).
Sub-algorithms 3-4 (overtaken aircraft i+1), under Condition 1:
  f_{i+1} = −∇_{q_{i+1}} U(q_{i+1}, q_i) + η f^VF(q_{i+1});  else f^VF(q_{i+1}).
with f^VF = v_VF [sin χ_c, cos χ_c] (east, north), the path-following velocity.

Interpretations of the OCR (paper 000, §2):
- Eq. (4), R(λ): λ = 1 is the paper's clockwise formation, and then i turns "with
  counterclockwise rotational modification", R(1) = [[0, −1], [1, 0]], a +90° rotation of the
  column vector [E, N]. The product is printed as −∇U R(λ) (a row vector times R, which would
  rotate the other way); the expanded Sub-algorithm 2 for the clockwise case fixes the sense:
  v_E = η sin χ_c − K (p_i^N − p_{i+1}^N), v_N = η cos χ_c + K (p_i^E − p_{i+1}^E), K = k_r(1/d −
  1/d_o)/d³ (the OCR prints both superscripts as "c"; read N then E; the paper's η is our η v_VF,
  see below), which is R(1) applied to
  the column vector −∇U = K (q_i − q_{i+1}). It sends i round the inside of the orbit, as the text
  says it should. Here the rotation is +90° for a clockwise formation and −90° for a
  counter-clockwise one (λ = −s).
- Sub-algorithms 2 and 4 divide by d³; the second OCR copy of 4 shows d²: d³ is the gradient of (2).
- Condition 2 of Sub-algorithms 2 and 4 carries η_v ("a coefficient that depends on the
  implementation of the path following algorithm"), Condition 1 carries η. Read: η_v f^VF with
  η_v = 1 is the path-following velocity itself (the course is unchanged by any η_v > 0, atan2
  being scale-free), and η (dimensionless, `path_weight`) weights it against the repulsion
  under Condition 1; the paper asks η "sufficiently small" (its eq. 12).
- Speed sub-algorithm (5) is lost in the OCR. What survives: v^c ∈ [v_min, v_max]; (6) is "a
  simplified version of (5)" in which "the artificial potential field is used only for course
  control"; and "(5)-(6) imply that the velocity components in Sub-algorithms 2 and 4 are
  multiplied by the same positive coefficient if the velocity modulus is outside the limit
  values". Read: (5) flies the field itself, speed = |f| saturated to [v_min, v_max]
  (`speed_rule="field_modulus"`); under Condition 2, |f| = v_VF.
- (6), as printed (`speed_rule="switched"`): under Condition 1 the overtaking aircraft flies
  v_max, the overtaken one v_min; under Condition 2 both fly v_VF.
- Several neighbours (the paper treats one pair): the active pairs' terms add up in f; under (6)
  an aircraft that is overtaking in some active pair and overtaken in none flies v_max, the
  converse v_min, and one that is both keeps v_VF.

How close a pair can come (APFfCM, one active pair per aircraft). Write ĝ = (q_i − q_{i+1})/d and
r(d) = |∇U| = k_r (1/d − 1/d_o)/d². The overtaking aircraft's field is η v_VF,i u_i + r Rĝ with Rĝ ⊥ ĝ,
so flying it, |ĝ·q̇_i| ≤ V_i η v_VF,i/(r − η v_VF,i); the overtaken one's is η v_VF,j u_j − r ĝ, so
−ĝ·q̇_{i+1} ≥ V_{i+1} (r − η v_VF,j)/(r + η v_VF,j). With x = r/(η v_max) (v_VF ≤ v_max) and the flown
speeds in [v_min, v_max]:

    ḋ ≥ −v_max/(x − 1) + v_min (x − 1)/(x + 1) > 0   for x > x*,  v_min (x* − 1)² = v_max (x* + 1),

so on paper 000's model (1), where the course is the commanded one, a pair in Condition 1
cannot close inside the dominance distance d_x, r(d_x) = x* η v_max (`dominance_distance_m`).
In Condition 2 with d ≤ d_o the pair has T_prod ≥ T_tresh, and since T_prod is twice the area of
the triangle (centre, q_i, q_{i+1}) = d·h with h ≤ min(|d_i|, |d_{i+1}|), d ≥ T_tresh/R (R the
largest distance from the centre flown): that branch needs no dynamics. A course hold that lags
the command (first order, τ_χ) is, to first order, a delay by τ_χ (the mean of its impulse
response), over which a pair closes by at most 2 v_max τ_χ. Hence the floor claimed for such a
plant (`separation_floor_m`; an estimate for the lag, a proof for model (1)):

    d ≥ min(d_x − 2 v_max τ_χ, T_tresh/R).

Standard APF (Fig. 1, the baseline of Table 1): the paper's first modification only (path
following in place of an attractive potential). Both aircraft of a pair turn with the rotated
repulsion R(λ)(−∇U) + η f^VF whenever d ≤ d_o, with no T_prod test; the overtaken one therefore
circles its pursuer, which in the paper is the full turn-around. The paper does not say how
its speed is commanded; we compare it flying v_VF (`speed_rule="path_following"`: the speed
sub-algorithm is one of APFfCM's parts) and, for reference, with (6).
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Literal, Sequence

import numpy as np

from .potentials import firas_gradient
from .safety_qp import positive_finite

OVERTAKING = "overtaking"
OVERTAKEN = "overtaken"
SpeedRule = Literal["switched", "field_modulus", "path_following"]
SPEED_RULES = ("switched", "field_modulus", "path_following")


def triple_product(centre_to_i, centre_to_next) -> float:
    """T_prod = n·(d_i × d_{i+1}) with n = [0, 0, 1] (m²): the vertical component of the cross
    product of the horizontal vectors from the orbit's centre to aircraft i and i+1."""
    return float(centre_to_i[0] * centre_to_next[1] - centre_to_i[1] * centre_to_next[0])


def ordering_product(position_i, position_next, centre_m, direction: int) -> float:
    """−s·T_prod (m²), s = `direction` (+1 counter-clockwise): positive when aircraft i is ahead
    of aircraft i+1 along the orbit, within the central angle π (module docstring)."""
    d_i = (position_i[0] - centre_m[0], position_i[1] - centre_m[1])
    d_next = (position_next[0] - centre_m[0], position_next[1] - centre_m[1])
    return -direction * triple_product(d_i, d_next)


def rotated_quarter(vector_en, sense: int) -> np.ndarray:
    """`vector_en` (east, north) rotated by sense·90°, sense = +1 counter-clockwise."""
    return np.array([-sense * vector_en[1], sense * vector_en[0]])


@dataclass(frozen=True)
class CircularAvoidanceParams:
    """k_r (m⁴/s), η (dimensionless), [v_min, v_max] (m/s), d_o (m), T_tresh (m²) and the speed rule of
    paper 000 §2 (module docstring); d_o = 100 m and T_tresh = 5·10³ are the paper's (§3). The
    course depends on k_r/η alone (atan2 is scale-free); speed rule (5) also on k_r and η apart."""

    repulsion_gain_m4ps: float
    path_weight: float
    min_airspeed_mps: float
    max_airspeed_mps: float
    danger_radius_m: float = 100.0
    overtake_threshold_m2: float = 5.0e3
    speed_rule: SpeedRule = "switched"

    def __post_init__(self):
        positive_finite(self.repulsion_gain_m4ps, "repulsion_gain_m4ps", "a positive FIRAS gain k_r (m⁴/s)")
        positive_finite(self.danger_radius_m, "danger_radius_m", "a positive danger-zone radius d_o (m)")
        positive_finite(self.overtake_threshold_m2, "overtake_threshold_m2", "a positive T_tresh (m²)")
        positive_finite(self.path_weight, "path_weight", "a positive weight η of the path-following field")
        positive_finite(self.min_airspeed_mps, "min_airspeed_mps", "a positive v_min (m/s)")
        if not self.min_airspeed_mps < self.max_airspeed_mps < math.inf:
            raise ValueError(f"max_airspeed_mps = {self.max_airspeed_mps}: expected a finite v_max > "
                             f"min_airspeed_mps = {self.min_airspeed_mps}")
        if self.speed_rule not in SPEED_RULES:
            raise ValueError(f"speed_rule = {self.speed_rule!r}: expected one of {SPEED_RULES}")


@dataclass(frozen=True)
class Intruder:
    """A neighbour as the avoidance sees it: `position_m` (ENU, m) and whether this aircraft is
    `required_ahead` of it in the target formation (then this aircraft is the pair's i)."""

    sender: str
    position_m: np.ndarray
    required_ahead: bool


@dataclass(frozen=True)
class PairState:
    """One pair at one step: distance (m), the oriented T_prod of (i, i+1) (m²), this aircraft's
    role (OVERTAKING: it is i; OVERTAKEN: it is i+1) and whether the pair avoids (Condition 1 for
    APFfCM, d ≤ d_o for the standard APF)."""

    sender: str
    distance_m: float
    ordering_product_m2: float
    role: str
    active: bool


@dataclass(frozen=True)
class AvoidanceCommand:
    """Course (from north, rad) and airspeed (m/s) to fly, the field f they come from (east,
    north; m/s) and the state of every pair."""

    course_rad: float
    airspeed_mps: float
    field_mps: np.ndarray
    pairs: tuple[PairState, ...]

    @property
    def active(self) -> bool:
        return any(p.active for p in self.pairs)


def dominance_ratio(params: CircularAvoidanceParams) -> float:
    """x* > 1 with v_min (x* − 1)² = v_max (x* + 1): the ratio r/(η v_max) above which a pair
    flying the APFfCM fields separates (module docstring)."""
    v_min, v_max = params.min_airspeed_mps, params.max_airspeed_mps
    b = 2.0 * v_min + v_max
    return (b + math.sqrt(b * b - 4.0 * v_min * (v_min - v_max))) / (2.0 * v_min)


def dominance_distance_m(params: CircularAvoidanceParams) -> float:
    """d_x with k_r (1/d_x − 1/d_o)/d_x² = x* η v_max: inside it a pair in Condition 1 that flies
    its commanded courses cannot close (module docstring). The real root of the cubic
    c d³ + (k_r/d_o) d − k_r = 0, c = x* η v_max: its left side increases with d from −k_r at 0
    to c d_o³ at d_o, so there is one, in (0, d_o)."""
    c = dominance_ratio(params) * params.path_weight * params.max_airspeed_mps
    k, d_o = params.repulsion_gain_m4ps, params.danger_radius_m
    roots = np.roots([c, 0.0, k / d_o, -k])
    return float(roots[np.argmin(np.abs(roots.imag))].real)


def separation_floor_m(params: CircularAvoidanceParams, course_time_constant_s: float, max_radius_m: float) -> float:
    """min(d_x − 2 v_max τ_χ, T_tresh/R): the closest APFfCM lets a pair come on a plant whose
    course hold lags by τ_χ, with the aircraft within R of the orbit's centre (module docstring)."""
    lag_m = 2.0 * params.max_airspeed_mps * course_time_constant_s
    return min(dominance_distance_m(params) - lag_m, params.overtake_threshold_m2 / max_radius_m)


class RotationalAvoidance(ABC):
    """What APFfCM and the standard APF share; they differ in which pairs are active and in
    whose repulsion is rotated."""

    def __init__(self, params: CircularAvoidanceParams):
        self.params = params

    @abstractmethod
    def is_active(self, distance_m: float, ordering_m2: float) -> bool:
        """Whether a pair at `distance_m` with oriented T_prod `ordering_m2` avoids."""

    @abstractmethod
    def rotates(self, role: str) -> bool:
        """Whether the aircraft in `role` turns with the rotated repulsion."""

    def adjust(self, position_m, centre_m, direction: int, path_course_rad: float, path_airspeed_mps: float,
               intruders: Sequence[Intruder]) -> AvoidanceCommand:
        """Course and speed for this aircraft; `direction` is the orbit's sense (+1 counter-clockwise)."""
        p = self.params
        path_velocity = path_airspeed_mps * np.array([math.sin(path_course_rad), math.cos(path_course_rad)])
        repulsion = np.zeros(2)
        pairs = []
        for intruder in intruders:
            pair = self._pair(position_m, centre_m, direction, intruder)
            pairs.append(pair)
            if pair.active:
                push = -firas_gradient((position_m[0], position_m[1], 0.0), (intruder.position_m[0], intruder.position_m[1], 0.0),
                                       p.repulsion_gain_m4ps, p.danger_radius_m)[0, :2]
                repulsion += rotated_quarter(push, -direction) if self.rotates(pair.role) else push
        active = [pair for pair in pairs if pair.active]
        if not active:
            return AvoidanceCommand(path_course_rad, path_airspeed_mps, path_velocity, tuple(pairs))
        field = p.path_weight * path_velocity + repulsion
        speed = self._speed(field, path_airspeed_mps, {pair.role for pair in active})
        return AvoidanceCommand(math.atan2(field[0], field[1]), speed, field, tuple(pairs))

    def _pair(self, position_m, centre_m, direction: int, intruder: Intruder) -> PairState:
        distance = math.hypot(position_m[0] - intruder.position_m[0], position_m[1] - intruder.position_m[1])
        if intruder.required_ahead:
            role, ordering = OVERTAKING, ordering_product(position_m, intruder.position_m, centre_m, direction)
        else:
            role, ordering = OVERTAKEN, ordering_product(intruder.position_m, position_m, centre_m, direction)
        return PairState(intruder.sender, distance, ordering, role, self.is_active(distance, ordering))

    def _speed(self, field: np.ndarray, path_airspeed_mps: float, roles: set[str]) -> float:
        """Speed sub-algorithm (5) or (6), or the path-following speed (module docstring)."""
        p = self.params
        if p.speed_rule == "field_modulus":
            speed = float(np.hypot(field[0], field[1]))
        elif p.speed_rule == "switched" and roles == {OVERTAKING}:
            speed = p.max_airspeed_mps
        elif p.speed_rule == "switched" and roles == {OVERTAKEN}:
            speed = p.min_airspeed_mps
        else:
            speed = path_airspeed_mps
        return min(max(speed, p.min_airspeed_mps), p.max_airspeed_mps)


class Apffcm(RotationalAvoidance):
    """Paper 000's APFfCM: Condition 1 activates a pair; only the overtaking aircraft's repulsion
    is rotated (Sub-algorithms 1-4), the speed follows (6) by default or (5)."""

    def is_active(self, distance_m: float, ordering_m2: float) -> bool:
        return distance_m <= self.params.danger_radius_m and ordering_m2 < self.params.overtake_threshold_m2

    def rotates(self, role: str) -> bool:
        return role == OVERTAKING


class StandardApf(RotationalAvoidance):
    """The baseline of paper 000's Fig. 1 and Table 1: rotated repulsion on both aircraft of every
    pair within d_o, no T_prod test (module docstring)."""

    def is_active(self, distance_m: float, ordering_m2: float) -> bool:
        return distance_m <= self.params.danger_radius_m

    def rotates(self, role: str) -> bool:
        return True
