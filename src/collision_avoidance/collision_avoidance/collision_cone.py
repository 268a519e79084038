"""Collision-cone barrier on the corrected reference's acceleration: one row per body.

The APF-CBF filter of paper 001 (`safety_qp`) bounds the closing speed by a first-order barrier
on the reference velocity; at 200 m/s that bound falls faster than a fixed-wing can turn: flying
paper 001's obstacle pass alone, its QP has no solution in 63 of 160 solves on the 30 m path
(`bench/safety_cone_study.py`). This module keeps the aircraft outside every body's collision
cone (C3BF: Tayal, Thontepu et al.) and decides the reference's acceleration, so that what the
barrier asks for is bounded by what the aircraft can fly.

Barrier (the collision cone, written as the predicted miss distance)
---------------------------------------------------------------------
For an aircraft i and a body k (a neighbour or an obstacle) let p = p_i − p_k, v = v_i − v_k
(relative position and velocity, world frame) and r_c the cone radius (`cone_correction`). The
unforced relative motion p + t v comes closest at

    τ = −⟨p, v⟩/‖v‖²   (time to go, s),     q = p + max(τ, 0) v,     m = ‖q‖ = min_{t ≥ 0} ‖p + t v‖,

and the barrier is the predicted miss distance beyond the cone radius,

    h = m − r_c   (m).

For an approaching body (τ > 0), m = d sin θ with θ the angle between −p and v, so h ≥ 0 ⟺
θ ≥ asin(r_c/d): the relative velocity is outside the collision cone of the sphere of radius r_c,
the safe set of C3BF, h_c = ⟨p, v⟩ + ‖p‖‖v‖ cos φ ≥ 0 with cos φ = √(d² − r_c²)/d (Tayal et al.).
For a receding body m = d. Two properties make this form the one to use:

- m ≤ d (t = 0 is a candidate of the minimum): h ≥ 0 ⇒ d ≥ r_c now, not only later.
- Zero drift. While the body approaches, the envelope theorem gives ∂m/∂p = q̂ and
  ∂m/∂v = τ q̂, and ⟨q̂, v⟩ = 0 at the minimiser, so along the motion

      ḣ = τ ⟨q̂, a_i − a_k⟩        (τ > 0)                                              (1)

  exactly: relative degree one in the acceleration, no term that a = 0 would have to fight.
  Receding (τ ≤ 0), h = d − r_c and ḣ = ⟨p̂, v⟩ ≥ 0 whatever the acceleration.

C3BF's own h_c = ‖v‖(√(L² + m² − r_c²) − L) (L = τ‖v‖, the distance to go along the line) has the
same zero set, but its gradient in v is ∝ m: on an exact collision course it has no lateral
component and its QP asks for braking. Here the gradient is τ q̂, never zero while approaching;
on an exact collision course (m below 1e-9 of the range) q̂ is the convention's
(`collision_course_escape`: v × ẑ, to the right of the relative velocity, as the rules of the air
turn both aircraft of a head-on pair).

Condition (one row per body, a second one while it recovers)
-------------------------------------------------------------
    τ ⟨q̂, a_i⟩ ≥ −s α(h, τ),     α(h, τ) = γ h        for h ≥ 0  (keep),
                                 α(h, τ) = p h/τ      for h < 0  (recover, p ≥ 2),

so the row is ⟨q̂, a_i⟩ ≥ b with b = −s γ h/τ (h ≥ 0) or b = min(s p |h|/τ², ½(1 + κ) A) (h < 0).
s is the aircraft's share of the pair: with a neighbour that runs the same filter on the same
relative state, q̂_ki = −q̂_ik and the bounds are equal, so the two rows with s = ½ add up to
(1) ≥ −α (reciprocal avoidance, as in Wang, Ames & Egerstedt); an obstacle (v_k = 0, a_k = 0)
or a neighbour that does not hear this aircraft gets s = 1 and is assumed to fly straight at
constant velocity. A is the escape acceleration: the radius of the largest ball around a = 0
inside the part of the envelope the reference may use (`AccelerationEnvelope.escape_mps2`; for
a static body q̂ ⊥ v_i, so the disc across the flight path counts). No row asks for more than A,
so each is satisfiable inside the envelope: a fixed-wing is never asked to brake harder than its
along-track limit (−D/m at idle), and for an obstacle never asked to brake at all (q̂ ⊥ v_i).

Activation (from the closing geometry and the envelope, no fixed band)
----------------------------------------------------------------------
A row is active while the body approaches (τ > 0) and either τ ≤ τ_on or d ≤ R_near:

    τ_on = √(p s r_c/(κ A)),     R_near = c_near r_c  (c_near ≥ √3),

i.e. within the range R_act = ‖v‖ τ_on along the line: proportional to the closing speed, and
longer the weaker the envelope (at 400 m/s head-on with A = 4.9 m/s²: 2.4 s, 960 m; the paper-001
obstacle at 200 m/s, A = 7.7 m/s²: 6.2 s, 1.2 km). τ_on is where the largest recovery, |h| = r_c
(m = 0), asks exactly κ A: a row never enters asking more than the fraction κ of A. R_near
catches slow pairs (overtaking), whose time to go stays long while they are already close.

Safety argument (continuous time; sampling and tracking are the envelope's allowances)
-------------------------------------------------------------------------------------
(i) Keep. With every active row at h ≥ 0, every bound is ≤ 0, so a_i = 0 meets every row and the
    QP is feasible (a = 0 lies in the envelope when the aircraft can hold its velocity). By (1), a
    row that holds keeps h ≥ 0 while it is active; receding, h = d − r_c does not decrease.
(ii) Recover. A row can enter with h₀ < 0 only at τ₀ ≥ τ_on with d₀ > R_near, or at d₀ = R_near
    (a row that becomes active when τ turns positive has h = d − r_c ≥ 0; one reaching τ_on
    within R_near was active already). Its demand is then s p|h₀|/τ₀² ≤ s p r_c/τ_on² = κ A.
    With the condition met, d|h|/dτ ≥ p|h|/((1 + ε)τ) where τ̇ = −(1 + ε): turning the relative
    velocity by the demand along q̂ hastens the closest approach by ε = m⟨q̂, a⟩/‖v‖² ≤ r_c κ A/‖v‖²,
    so at closing speeds ‖v‖ ≥ v_slow = √(r_c κ A/(p/2 − 1)) (7 m/s for a pair with the defaults)
    the recovery alone keeps ε ≤ p/2 − 1, and a second row per recovering body keeps every
    other acceleration (a return to the desired trajectory that flies the two into each other)
    from hastening the approach more: τ̇ = −1 − ⟨q + τv, a⟩/‖v‖² ≥ −(1 + ε) (`pace_rows`). Then
    |h(τ)| ≤ |h₀| (τ/τ₀)^{p'} with p' = p/(1 + ε) ≥ 2: the demand s p|h|/τ² ≤ κ A (τ/τ₀)^{p'−2}
    never grows (the cap ½(1 + κ) A never binds on this path) and h → 0 at the closest approach.
    Meanwhile d² = m² + L² with L = τ‖v‖ and m = r_c − |h|, so d ≥ r_c ⟺ L² ≥ 2 r_c|h| − |h|²,
    implied by L₀² ≥ 2 r_c|h₀| (the right side falls as τ^{p'}, faster than τ²), which entering
    at d₀ ≥ R_near ≥ √3 r_c guarantees: L₀² = d₀² − m₀² ≥ 3 r_c² − r_c².
(iii) One encounter at a time. If, while a row k recovers with demand c ≤ κ A along q̂_k, every
    other active row j keeps the margin s_j γ h_j/τ_j ≥ κ A (h_j ≥ κ A τ_j/(s_j γ), 3 m for a
    pair at τ_on with the defaults), a = c q̂_k meets every row and lies in the envelope (|a| ≤ A):
    the QP is feasible.
(iv) Sampling. a_ref is held over dt; between samples the motion leaves the sampled prediction by
    at most ½ A_rel dt² (A_rel ≤ 2 × 46 m/s² for paper 001's point mass at f = 0.8: 0.02 m at
    dt = 0.02 s, 0.12 m at 0.05 s), and at the samples (1) holds to O(dt²) per step; the sampling
    allowance b (0.5 m) in r_c covers both (measured, filter only: at the samples the references
    never came closer than r_c in 105 random cases at dt = 0.02 s; between samples the property
    test's lower bound, at dt = 0.05 s, stays above r_c − 0.005 m).
Hence d ≥ r_c − b for the corrected references, and with every aircraft within e of its
reference, d_ij ≥ r̲_ij and d_ik ≥ r̲_ik (`cone_correction`: r_c = r̲ + 2e + b, r̲ + e + b).

Outside that envelope (two bodies recovering at once in opposed directions, a gate between two
obstacles narrower than their cones, neighbours' states that disagree so that both aircraft of a
pair pick the same side) the QP can have no solution; the relaxed fallback then flies the least
violating acceleration and counts it.

Why this barrier (filter only, every aircraft on its own reference; `bench/safety_cone_study.py`)
--------------------------------------------------------------------------------------------------
Infeasible steps / solves and closest approach (m) of the same filter with three barriers:

    case (r̲ = 9 m for pairs)        miss-distance cone    C3BF (Tayal)        braking (WAE)
    head-on, exact                   0/240    9.50         248/248   3.02      1814/2388  2.46
    head-on, 3 m apart               0/240    9.50           0/240   9.50       264/2002  1622
    crossing at 90°                  0/240    9.50           8/242   9.58         0/3000  136
    crossing at 45°, climbing        0/237    9.50           2/238   9.57         0/1741  17.7
    overtaking at 100 m/s            0/256    9.50         203/1987  11.91      270/2348  9.45
    paper-001 obstacle, 30 m path    0/311   clearance 50.0  0/311   50.0       466/782   499.7

C3BF fails exactly where its gradient vanishes (head-on: 3 m, inside r̲) and, overtaking, asks
for braking the aircraft cannot do (its reference strays 1.9 km); the braking barrier
(h = √(2 Δa_max (‖Δp‖ − D_s)) + Δpᵀ Δv/‖Δp‖ with Δa_max = 2A, the pair's drag deceleration) needs
8 km to stop a 400 m/s closure and then brakes all the way (the reference strays 0.6-2.9 km, and it
still fails head-on). The cone in miss-distance form has neither defect.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

UP = np.array([0.0, 0.0, 1.0])
EAST = np.array([1.0, 0.0, 0.0])
EXACT_COURSE = 1e-9
"""A miss distance below this fraction of the range (or of 1 m) is an exact collision course:
q/m has no reliable direction there and the convention decides the side."""
CLOSEST_APPROACH_S = 1e-9
"""Time to go below which a body is at its closest approach: τ is held there, so that τ² does not
underflow (the recovery demand is at its cap long before)."""


@dataclass(frozen=True)
class BarrierRows:
    """One entry per body: `active` (bool), the barrier h (the barrier's unit: m for the cone),
    unit `normals` n (world frame) and `bounds` b (m/s²) of the aircraft's condition n·a_i ≥ b.
    A barrier may add second rows n'·a_i ≥ b' for some bodies (`paced`, bool per body, with
    `pace_normals` and `pace_bounds`): the cone's time-to-go rows of recovering bodies."""

    active: np.ndarray
    barrier: np.ndarray
    normals: np.ndarray
    bounds: np.ndarray
    paced: np.ndarray | None = None
    pace_normals: np.ndarray | None = None
    pace_bounds: np.ndarray | None = None

    def conditions(self) -> tuple[np.ndarray, np.ndarray]:
        """(normals, bounds) of every row in force: the active bodies' rows, then the paced ones'."""
        normals, bounds = self.normals[self.active], self.bounds[self.active]
        if self.paced is None or not self.paced.any():
            return normals, bounds
        return (np.vstack((normals, self.pace_normals[self.paced])),
                np.concatenate((bounds, self.pace_bounds[self.paced])))


@dataclass(frozen=True)
class ConeSettings:
    """keep_rate_per_s: γ of the keep side. recovery_exponent: p ≥ 2 of the recovery side.
    demand_fraction: κ, the part of the escape acceleration a row may ask for on entry.
    near_range_factor: c_near ≥ √3 of R_near = c_near r_c. See the module docstring."""

    keep_rate_per_s: float = 4.0
    recovery_exponent: float = 3.0
    demand_fraction: float = 0.5
    near_range_factor: float = 2.0

    @property
    def demand_cap(self) -> float:
        """The most a recovering row asks for, as a fraction of A: ½(1 + κ), above κ (so that it never
        binds where the activation rule holds) and below 1 (so that a capped row still leaves room
        inside the envelope: a row asking exactly A towards the nearest facet would leave only
        that facet)."""
        return 0.5 * (1.0 + self.demand_fraction)

    def __post_init__(self):
        if not 0.0 < self.keep_rate_per_s < np.inf:
            raise ValueError(f"keep_rate_per_s = {self.keep_rate_per_s}: expected a positive rate (1/s)")
        if not 2.0 <= self.recovery_exponent < np.inf:
            raise ValueError(f"recovery_exponent = {self.recovery_exponent}: expected p ≥ 2")
        if not 0.0 < self.demand_fraction <= 1.0:
            raise ValueError(f"demand_fraction = {self.demand_fraction}: expected 0 < κ ≤ 1")
        if not math.sqrt(3.0) <= self.near_range_factor < np.inf:
            raise ValueError(f"near_range_factor = {self.near_range_factor}: expected c_near ≥ √3")


def closest_approach(offsets_m, relative_velocities_mps) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(m, τ, q̂) per body for p = p_i − p_k (k×3, m) and v = v_i − v_k (k×3, m/s):
    τ = −⟨p, v⟩/‖v‖² (0 without relative motion), q = p + max(τ, 0) v, m = ‖q‖, q̂ = q/m, or the
    convention's direction on an exact collision course."""
    p = np.asarray(offsets_m, dtype=float).reshape(-1, 3)
    v = np.asarray(relative_velocities_mps, dtype=float).reshape(-1, 3)
    speed_sq = np.einsum("ij,ij->i", v, v)
    moving = speed_sq > 0.0
    tau = np.where(moving, -np.einsum("ij,ij->i", p, v) / np.where(moving, speed_sq, 1.0), 0.0)
    q = p + np.maximum(tau, 0.0)[:, None] * v
    miss = np.sqrt(np.einsum("ij,ij->i", q, q))
    exact = miss <= EXACT_COURSE * np.maximum(np.sqrt(np.einsum("ij,ij->i", p, p)), 1.0)
    directions = q / np.where(exact, 1.0, miss)[:, None]
    if exact.any():
        directions[exact] = collision_course_escape(v[exact], p[exact])
    return miss, tau, directions


def collision_course_escape(relative_velocities_mps: np.ndarray, offsets_m: np.ndarray) -> np.ndarray:
    """Unit escape directions on exact collision courses (k×3): v × ẑ, to the right of the
    relative velocity; v × x̂ when v is vertical; p̂ without relative motion. Each is odd in
    (p, v), so the two aircraft of a pair, which see (p, v) and (−p, −v), escape apart."""
    v = relative_velocities_mps
    speeds = np.sqrt(np.einsum("ij,ij->i", v, v))
    out = np.cross(v, UP)
    vertical = np.sqrt(np.einsum("ij,ij->i", out, out)) <= 1e-9 * speeds
    out[vertical] = np.cross(v[vertical], EAST)
    still = speeds == 0.0
    out[still] = offsets_m[still]
    norms = np.sqrt(np.einsum("ij,ij->i", out, out))
    return out / np.where(norms > 0.0, norms, 1.0)[:, None]


class CollisionCone:
    """The barrier rows of the module docstring, for k bodies at once."""

    def __init__(self, settings: ConeSettings = ConeSettings()):
        self.settings = settings

    def activation_time_s(self, cone_radius_m, share, escape_mps2) -> np.ndarray:
        """τ_on = √(p s r_c/(κ A)) per body (s); +∞ where the escape acceleration A is 0."""
        s = self.settings
        numerator = s.recovery_exponent * np.asarray(share, float) * np.asarray(cone_radius_m, float)
        denominator = s.demand_fraction * np.asarray(escape_mps2, float)
        return np.where(denominator > 0.0, np.sqrt(numerator / np.where(denominator > 0.0, denominator, 1.0)), np.inf)

    def rows(self, offsets_m, relative_velocities_mps, cone_radius_m, share, escape_mps2) -> BarrierRows:
        """Rows n·a_i ≥ b for bodies at p = p_i − p_k with v = v_i − v_k, cone radii r_c (m),
        shares s and escape accelerations A (m/s², one per body or one for all)."""
        s = self.settings
        p = np.asarray(offsets_m, dtype=float).reshape(-1, 3)
        miss, tau, normals = closest_approach(p, relative_velocities_mps)
        h = miss - cone_radius_m
        ranges = np.sqrt(np.einsum("ij,ij->i", p, p))
        active = (tau > 0.0) & ((tau <= self.activation_time_s(cone_radius_m, share, escape_mps2))
                                | (ranges <= s.near_range_factor * cone_radius_m))
        tau_safe = np.where(tau > 0.0, np.maximum(tau, CLOSEST_APPROACH_S), 1.0)
        keep = -share * s.keep_rate_per_s * h / tau_safe
        recover = np.minimum(share * s.recovery_exponent * -h / tau_safe ** 2,
                             s.demand_cap * np.asarray(escape_mps2, float))
        paced, pace_normals, pace_bounds = self.pace_rows(p, relative_velocities_mps, miss, tau, active & (h < 0.0),
                                                          cone_radius_m, share, escape_mps2, recover)
        return BarrierRows(active, h, normals, np.where(h >= 0.0, keep, recover), paced, pace_normals, pace_bounds)

    def slow_closing_mps(self, cone_radius_m, escape_mps2) -> np.ndarray:
        """v_slow = √(r_c κ A/(p/2 − 1)) per body (m/s): below it a recovery alone may hasten the
        closest approach by more than ε = p/2 − 1 (safety argument (ii))."""
        s = self.settings
        return np.sqrt(np.asarray(cone_radius_m, float) * s.demand_fraction * np.asarray(escape_mps2, float)
                       / (0.5 * s.recovery_exponent - 1.0))

    def pace_rows(self, offsets_m, relative_velocities_mps, miss_m, tau_s, recovering, cone_radius_m, share,
                  escape_mps2, demand_mps2):
        """Time-to-go rows of the bodies recovering at closing speeds ≥ v_slow (safety argument
        (ii)): τ̇ = −1 − ⟨w, a⟩/‖v‖² with w = q + τ v and a = a_i − a_k, so ⟨−w, a_i⟩ ≥ −s ε ‖v‖²
        (ε = p/2 − 1) keeps the closest approach from coming sooner than 1 + ε allows: the
        return to the desired trajectory may not fly the bodies into each other faster than the
        recovery can turn them (the two rows of a pair, s = ½ each, add up to ⟨w, a⟩ ≤ ε‖v‖²).
        The bound is relaxed to the recovery's own −b m where that is lower (a = b q̂ gives
        ⟨−w, a⟩ = −b m, q ⊥ v), so that the recovering row's acceleration always meets it.
        Returns (paced, normals, bounds)."""
        v = np.asarray(relative_velocities_mps, dtype=float).reshape(-1, 3)
        speed_sq = np.einsum("ij,ij->i", v, v)
        w = offsets_m + 2.0 * np.maximum(tau_s, 0.0)[:, None] * v  # q + τ v
        lengths = np.sqrt(np.einsum("ij,ij->i", w, w))
        paced = recovering & (lengths > 0.0) & (speed_sq >= self.slow_closing_mps(cone_radius_m, escape_mps2) ** 2)
        allowance = share * (0.5 * self.settings.recovery_exponent - 1.0) * speed_sq
        bounds = -np.maximum(allowance, miss_m * demand_mps2) / np.where(paced, lengths, 1.0)
        return paced, -w / np.where(paced, lengths, 1.0)[:, None], bounds
