"""Algorithm 1 of paper 001 at the acceleration level, around the collision-cone barrier.

The corrected reference is the desired trajectory plus a correction c = p_ref − p_d whose
acceleration the filter decides, each step t_k of length dt, from the desired samples at t_k and
t_k + dt, through the step's feed-forward a_ff = (v_d(t_k + dt) − v_d(t_k))/dt:

    a_des = a_ff − k_v ċ − k_p c                                   return to the desired trajectory
    a_ref = argmin ‖a − a_des‖²  s.t.  a ∈ f·P (wind axes of v_ref),   one barrier row per body
    c ← c + ċ dt + ½ (a_ref − a_ff) dt² + m_p,   ċ ← ċ + (a_ref − a_ff) dt + m_v

and returns (p_ref, v_ref, a_ref)(t_k) = (p_d + c, v_d + ċ, a_ref). (m_p, m_v) is what the desired
trajectory did beyond its own double-integrator step with a_ff: O(j dt³) on a smooth one, the
size of the jump where it jumps. So the reference is always the double integrator of an a_ref
inside f·P, up to that O(j dt³) (inside the sampling allowance b below): a desired trajectory
whose velocity jumps (a formation change's exponential at its switch) or that asks for more
than f·P is followed as closely as the envelope allows, and the aircraft is never asked to fly a
step. Holding the correction rather than (p_ref, v_ref), with the feed-forward from the next
sample, keeps the return law exact on a curving desired trajectory, where a held a_d would leave
the reference a steady ½ j dt / k_p behind (0.25 m in paper 001's formation changes) and it would
never rejoin. P is the aircraft's acceleration envelope at its current
velocity (`envelope.AccelerationEnvelope`, filled by the plant each step), f the fraction of it
the reference may use (the rest is the tracking controller's), and the rows are those of
`collision_cone.CollisionCone` (or of a compared barrier with the same `rows` call). The QP has
three unknowns, the wind-axis components x = Rᵀa (R = `envelope.wind_axes(v_ref)`), in which the
envelope is a box and two constant bank rows; it is the same projection problem as the velocity
filter's, solved by `safety_qp.VelocityQP`'s OSQP problem (set up once, warm-started) with one
setting changed (`AccelerationQP`).

The airspeed limits are barrier conditions on ‖v_ref‖ folded into the along-track bounds:
a_t ≥ −γ_V (‖v_ref‖ − v_min) and a_t ≤ γ_V (v_max − ‖v_ref‖) keep v_min ≤ ‖v_ref‖ ≤ v_max and
admit a = 0 in between.

Algorithm 1's first branch holds to the bit: while no row is active and the desired trajectory is
flyable (a_ff inside f·P, no jump) the reference is the desired trajectory itself, and it stays
so while the desired acceleration already satisfies every row. Once corrected, the reference
returns along the critically damped k_p, k_v law and is the desired trajectory again, exactly,
when it is within rejoin_m and rejoin_mps of it and the desired acceleration satisfies every row
(so also in a formation whose rows stay active, their aircraft closer than their activation
range but clear of each other's cones).

While neither a row nor the envelope changes the return law's acceleration, the correction
follows the return law alone, the linear recursion (c, ċ) ← Φ (c, ċ) of the update above with
a_ref = a_des: a neighbour that knows (c, ċ, c̈) at t_k predicts it (`predicted_correction`)
instead of being told each step. The aircraft compares its correction each step with what its
receivers predict from its last broadcast and broadcasts when they differ by more than
(δ_p, δ_v) (`departs_from`): so every receiver knows every neighbour's reference within δ_p
(0.1 m) in position and δ_v (0.02 m/s) in velocity, at the cost of a broadcast on the steps
the barrier bends the reference faster than that.

Stated safety envelope (the argument is in the `collision_cone` docstring; the property test
`test/test_cone_safety_property.py` checks it on random traffic, with no excuse clause):

- r_c = r̲_ij + 2e + b + δ_p for a pair and r̲_ik + e + b for an obstacle (r̲ = ε_min (r_i + r_j)):
  e is the tracking lag allowance (every aircraft stays within e of its corrected reference: the
  tracking controller's part), b the sampling allowance (b ≥ ½ A_rel dt² plus the O(dt²) per step
  of the sampled condition; 0.5 m covers dt ≤ 0.05 s for paper 001's point mass), δ_p the
  sharing tolerance of a neighbour's reference (its δ_v moves the predicted miss distance by at
  most δ_v τ_on, 0.12 m at τ_on = 6 s, inside b);
- the reference uses the fraction f of the envelope, and the aircraft can hold its velocity
  (a = 0 inside the envelope, escape acceleration A > 0; a steep dive that accelerates at idle
  is outside);
- neighbours' states are their corrected references at t_k, known within (δ_p, δ_v) (the
  sender's broadcasts and the return law between them, `departs_from`; with δ = 0 exactly),
  share ½ when both run this filter; obstacles and neighbours that do not avoid this aircraft fly
  straight (share 1);
- closing speeds from v_slow = √(r_c κ A/(p/2 − 1)) (7 m/s for a pair) up to 500 m/s (two
  aircraft at 250 m/s: tested; the argument itself has no upper limit while the recovery window
  τ_on spans many steps, τ_on ≥ 20 dt); the relative accelerations that hasten a recovering
  body's closest approach are rows of the QP (`CollisionCone.pace_rows`: τ̇ ≥ −(p/2)), so a
  return to a desired trajectory that flies two references into each other is slowed to what
  the recovery can turn;
- every encounter starts outside its activation region, and encounters come one at a time
  (while one row recovers, every other active row keeps h_j ≥ κ A τ_j/(s_j γ)).
Inside it, d_ij ≥ r̲_ij and d_ik ≥ r̲_ik at all times and no QP is without a solution; the relaxed
fallback exists for what lies outside (dense simultaneous encounters, gates between obstacles)
and is counted in `status.fallbacks`.

`status` is the velocity filters' `FilterStatus`; its `barrier` is here the smallest h_k = m_k − r_c
(m) of the last step (NaN without bodies), not the paper's dimensionless h.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .collision_cone import BarrierRows, CollisionCone
from .correction import CorrectedReference, OwnState
from .envelope import AccelerationEnvelope, wind_axes
from .potentials import Spheres, all_finite
from .safety_qp import (FALLBACK, PASS_THROUGH, REFERENCE_FEASIBLE, RELAXATION_WEIGHT, FilterStatus, VelocityQP,
                        finite_vector, positive_finite)

WEDGE_ROWS = 2


class AccelerationQP(VelocityQP):
    """`VelocityQP` with OSQP's step size ρ adapted every 25 iterations. With the velocity filter's
    setting (the interval follows the setup time, which for three unknowns never triggers it) a
    row parallel to a box face with its bound near 0, which the collision-course convention
    produces (q̂ along the lateral axis), holds ADMM at ρ = 0.1 for all 4000 iterations. A row
    nearly parallel to a box face whose solution sits in the corner they make (degenerate: both
    active) still needed more: over 3000 random one-row problems 11 reached 4000 iterations, none
    20000 (ρ = 1 instead: 16 failed), so the limit is 20000; easy problems stop at their tolerance
    as before."""

    SETTINGS = dict(VelocityQP.SETTINGS, adaptive_rho_interval=25, max_iter=20000)


@dataclass(frozen=True)
class MovingSpheres:
    """k neighbours to keep clear of: centres (k×3, m), velocities (k×3, m/s), radii (k, m)."""

    centres_m: np.ndarray
    velocities_mps: np.ndarray
    radii_m: np.ndarray
    spheres: Spheres = field(init=False, repr=False, compare=False)
    """The same bodies without their velocities, validated here once (the velocity filters read these)."""

    def __post_init__(self):
        spheres = Spheres(self.centres_m, self.radii_m)
        velocities = np.asarray(self.velocities_mps, dtype=float)
        velocities = velocities.reshape(0, 3) if velocities.size == 0 else velocities
        if velocities.shape != spheres.centres_m.shape or not all_finite(velocities):
            raise ValueError(f"velocities of shape {velocities.shape}: expected finite numbers, one 3-vector (m/s) "
                             "per centre")
        object.__setattr__(self, "centres_m", spheres.centres_m)
        object.__setattr__(self, "radii_m", spheres.radii_m)
        object.__setattr__(self, "velocities_mps", velocities)
        object.__setattr__(self, "spheres", spheres)

    @classmethod
    def none(cls) -> MovingSpheres:
        return cls(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))

    def __len__(self) -> int:
        return len(self.radii_m)


@dataclass(frozen=True)
class SafetyEnvelope:
    """pair_eps_min, obstacle_eps_min: ε_min of r̲ = ε_min (r_i + r_j) (paper 001 §3.2).
    reference_fraction: f. lag_allowance_m: e. sampling_allowance_m: b. share_tolerance_m/_mps:
    δ_p, δ_v, how far a neighbour's corrected reference as its receivers predict it may be from the
    true one before it is broadcast. min/max_airspeed_mps and airspeed_rate_per_s: v_min, v_max,
    γ_V of the reference's airspeed. See the module docstring."""

    pair_eps_min: float
    obstacle_eps_min: float
    reference_fraction: float = 0.8
    lag_allowance_m: float = 0.0
    sampling_allowance_m: float = 0.5
    share_tolerance_m: float = 0.1
    share_tolerance_mps: float = 0.02
    min_airspeed_mps: float = 0.0
    max_airspeed_mps: float = np.inf
    airspeed_rate_per_s: float = 1.0

    def __post_init__(self):
        for name in ("pair_eps_min", "obstacle_eps_min"):
            if not 1.0 < getattr(self, name) < np.inf:
                raise ValueError(f"{name} = {getattr(self, name)}: expected ε_min > 1")
        if not 0.0 < self.reference_fraction <= 1.0:
            raise ValueError(f"reference_fraction = {self.reference_fraction}: expected 0 < f ≤ 1")
        for name in ("lag_allowance_m", "sampling_allowance_m", "share_tolerance_m", "share_tolerance_mps"):
            if not 0.0 <= getattr(self, name) < np.inf:
                raise ValueError(f"{name} = {getattr(self, name)}: expected a tolerance ≥ 0 (m, m/s)")
        if not 0.0 <= self.min_airspeed_mps < self.max_airspeed_mps:
            raise ValueError(f"min_airspeed_mps = {self.min_airspeed_mps}, max_airspeed_mps = {self.max_airspeed_mps}: "
                             "expected 0 ≤ v_min < v_max")
        positive_finite(self.airspeed_rate_per_s, "airspeed_rate_per_s", "a positive rate (1/s)")

    def cone_radii_m(self, own_radius_m: float, neighbour_radii_m, obstacle_radii_m) -> np.ndarray:
        """r_c of every neighbour, then every obstacle (m)."""
        pair = (self.pair_eps_min * (own_radius_m + np.asarray(neighbour_radii_m, float)) + 2.0 * self.lag_allowance_m
                + self.share_tolerance_m)
        obstacle = self.obstacle_eps_min * (own_radius_m + np.asarray(obstacle_radii_m, float)) + self.lag_allowance_m
        return np.concatenate((pair, obstacle)) + self.sampling_allowance_m


@dataclass(frozen=True)
class ReturnGains:
    """k_p (1/s²) and k_v (1/s) of the return to the desired trajectory (default: critically
    damped at 0.25 rad/s), and how close the reference must be to rejoin it (m, m/s)."""

    position_per_s2: float = 0.0625
    velocity_per_s: float = 0.5
    rejoin_m: float = 1e-3
    rejoin_mps: float = 1e-3

    def __post_init__(self):
        for name in ("position_per_s2", "velocity_per_s", "rejoin_m", "rejoin_mps"):
            positive_finite(getattr(self, name), name, "a positive number")


class ConeReferenceCorrection:
    """Algorithm 1 of one aircraft (module docstring): `correct` returns the corrected reference
    (p_ref, v_ref, a_ref) at t_k, `status` counts steps, pass-throughs, solves and fallbacks and
    keeps the last outcome and the smallest barrier h_k (m) of the last step.

    max_rows: the most neighbours plus obstacles a call may bring. barrier: an object with
    `CollisionCone.rows`'s call (default: the collision cone with default settings).
    neighbour_share: s of a neighbour when `correct` is given no shares."""

    def __init__(self, own_radius_m: float, envelope: SafetyEnvelope, step_s: float, max_rows: int,
                 barrier=None, gains: ReturnGains = ReturnGains(), neighbour_share: float = 0.5):
        self.own_radius_m = positive_finite(own_radius_m, "own_radius_m", "a positive radius (m)")
        self.envelope = envelope
        self.step_s = positive_finite(step_s, "step_s", "a positive step (s)")
        if max_rows < 0:
            raise ValueError(f"max_rows = {max_rows}: expected a number ≥ 0")
        self.max_rows = max_rows
        self.barrier = CollisionCone() if barrier is None else barrier
        self.gains = gains
        if not 0.0 < neighbour_share <= 1.0:
            raise ValueError(f"neighbour_share = {neighbour_share}: expected 0 < s ≤ 1")
        self.neighbour_share = neighbour_share
        self.status = FilterStatus()
        self._qp = AccelerationQP(2 * max_rows + WEDGE_ROWS)
        self._relaxed = AccelerationQP(2 * max_rows + WEDGE_ROWS, slack_weight=RELAXATION_WEIGHT)
        # (c, ċ) and the desired (p_d, v_d) expected at t_{k+1}, from the step at t_k; None before the first
        self._held: Optional[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = None

    def correct_for(self, own: OwnState, desired, neighbours: MovingSpheres, obstacles: Spheres, neighbour_shares=None,
                    desired_next=None) -> CorrectedReference:
        """Algorithm 1's common call: the reference filter protects the reference's own state, so of
        the aircraft it reads only the acceleration envelope."""
        return self.correct(desired, own.envelope, neighbours, obstacles, neighbour_shares, desired_next)

    def correct(self, desired, envelope: AccelerationEnvelope, neighbours: MovingSpheres, obstacles: Spheres,
                neighbour_shares=None, desired_next=None) -> CorrectedReference:
        """The corrected reference at t_k. desired: the desired sample (position_m, velocity_mps,
        acceleration_mps2) at t_k; desired_next: the sample at t_k + dt, whose velocity gives the
        step's feed-forward a_ff = (v_d(t_k + dt) − v_d(t_k))/dt (None: a_ff = a_d(t_k));
        envelope: the aircraft's acceleration envelope now; neighbours: their corrected
        references at t_k; neighbour_shares: s per neighbour (1 for one that does not avoid this
        aircraft), default `neighbour_share`."""
        p_d = finite_vector(desired.position_m, "desired position_m")
        v_d = finite_vector(desired.velocity_mps, "desired velocity_mps")
        a_d = finite_vector(desired.acceleration_mps2, "desired acceleration_mps2")
        a_ff = a_d if desired_next is None else (finite_vector(desired_next.velocity_mps, "next desired velocity_mps") - v_d) / self.step_s
        if len(neighbours) + len(obstacles) > self.max_rows:
            raise ValueError(f"{len(neighbours)} neighbours and {len(obstacles)} obstacles for a filter set up "
                             f"with max_rows = {self.max_rows}")
        shares = self._shares(neighbours, obstacles, neighbour_shares)
        c, c_dot = self._correction_now(p_d, v_d)
        p, v = p_d + c, v_d + c_dot
        usable = self.usable_envelope(envelope, v)
        rows = self.rows(p, v, usable, neighbours, obstacles, shares)
        self.status.steps += 1
        self.status.barrier = float(rows.barrier.min()) if len(rows.barrier) else float("nan")
        active = rows.active
        close = np.linalg.norm(c) < self.gains.rejoin_m and np.linalg.norm(c_dot) < self.gains.rejoin_mps
        axes = wind_axes(v)
        if close and not active.any() and usable.contains(axes.T @ a_ff):
            return self._desired(p_d, v_d, a_d, a_ff, PASS_THROUGH)
        a_des = a_ff - self.gains.velocity_per_s * c_dot - self.gains.position_per_s2 * c
        lo, hi = self.qp_box(usable)
        wedge_normals, wedge_bounds = usable.wedge_rows()
        body_normals, body_bounds = rows.conditions()
        normals = np.vstack((body_normals @ axes, wedge_normals))
        bounds = np.concatenate((body_bounds, wedge_bounds))
        x, outcome = self._qp.solve(axes.T @ a_des, lo, hi, normals, bounds)
        if outcome == REFERENCE_FEASIBLE and close:
            return self._desired(p_d, v_d, a_d, a_ff, REFERENCE_FEASIBLE)
        if outcome != REFERENCE_FEASIBLE:
            self.status.solves += 1
        if x is None:
            x, outcome = self._fall_back(axes.T @ a_des, lo, hi, normals, bounds, len(wedge_bounds), outcome)
        a_ref = axes @ x
        self.status.last = outcome
        self._held = (*self.advanced(c, c_dot, a_ref - a_ff), *self.advanced(p_d, v_d, a_ff))
        return CorrectedReference(p, v, a_ref, True)

    def advanced(self, position, velocity, acceleration) -> tuple[np.ndarray, np.ndarray]:
        """(position, velocity) one step on with the acceleration held."""
        dt = self.step_s
        return position + velocity * dt + 0.5 * dt ** 2 * acceleration, velocity + acceleration * dt

    def _correction_now(self, p_d, v_d) -> tuple[np.ndarray, np.ndarray]:
        """(c, ċ) at t_k: the last step's correction carried one step on, plus what the desired
        trajectory did beyond the feed-forward it was expected to follow (O(j dt³) on a smooth
        one; a jump of the desired trajectory, which the reference does not make, becomes part of
        the correction)."""
        if self._held is None:
            return np.zeros(3), np.zeros(3)
        c, c_dot, expected_p, expected_v = self._held
        return c + expected_p - p_d, c_dot + expected_v - v_d

    def departs_from(self, shared, steps: int, correction_m, correction_mps) -> bool:
        """Whether the correction (c, ċ) now is further than the sharing tolerance (δ_p, δ_v) from
        what its receivers predict from the correction last shared, `shared` = (c, ċ, c̈) `steps`
        steps ago (None: none shared yet): then it must be shared now."""
        if shared is None:
            return True
        predicted_m, predicted_mps = self.predicted_correction(*shared, steps)
        return bool(np.linalg.norm(np.asarray(correction_m) - predicted_m) > self.envelope.share_tolerance_m
                    or np.linalg.norm(np.asarray(correction_mps) - predicted_mps) > self.envelope.share_tolerance_mps)

    def predicted_correction(self, correction_m, correction_mps, correction_mps2, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """(c, ċ) `steps` steps after a report of (c, ċ, c̈) at t_k, for a sender whose barrier
        has not acted since: the reported step with its c̈, then the return law's recursion
        Φ = [[1 − ½k_p dt², dt − ½k_v dt²], [−k_p dt, 1 − k_v dt]] per axis. It is the sender's
        own update, so the prediction is its reference to rounding, until it rejoins p_d (then
        within rejoin_m, rejoin_mps of it)."""
        if steps < 0:
            raise ValueError(f"steps = {steps}: expected a number of steps ≥ 0 since the report")
        c, c_dot = np.asarray(correction_m, float), np.asarray(correction_mps, float)
        if steps == 0:
            return c, c_dot
        c, c_dot = self.advanced(c, c_dot, np.asarray(correction_mps2, float))
        k_p, k_v, dt = self.gains.position_per_s2, self.gains.velocity_per_s, self.step_s
        law = np.array([[1.0 - 0.5 * k_p * dt ** 2, dt - 0.5 * k_v * dt ** 2], [-k_p * dt, 1.0 - k_v * dt]])
        transition = np.linalg.matrix_power(law, steps - 1)
        return transition[0, 0] * c + transition[0, 1] * c_dot, transition[1, 0] * c + transition[1, 1] * c_dot

    def usable_envelope(self, envelope: AccelerationEnvelope, velocity_mps) -> AccelerationEnvelope:
        """f·P with the along-track bounds tightened by the airspeed conditions (module docstring);
        outside [v_min, v_max] they close on the acceleration towards it that f·P allows."""
        e = self.envelope
        usable = envelope.scaled(e.reference_fraction)
        v = np.asarray(velocity_mps, dtype=float)
        speed_mps = math.sqrt(float(v @ v))
        low = min(max(usable.along_min_mps2, -e.airspeed_rate_per_s * (speed_mps - e.min_airspeed_mps)),
                  usable.along_max_mps2)
        high = max(min(usable.along_max_mps2, e.airspeed_rate_per_s * (e.max_airspeed_mps - speed_mps)), low)
        return AccelerationEnvelope(low, high, usable.normal_min_mps2, usable.normal_max_mps2, usable.lateral_max_mps2,
                                    usable.max_bank_rad, usable.lift_gravity_mps2)

    def rows(self, position_m, velocity_mps, usable: AccelerationEnvelope, neighbours: MovingSpheres,
             obstacles: Spheres, shares: np.ndarray) -> BarrierRows:
        """The barrier rows of every neighbour, then every obstacle, for the reference at
        (position_m, velocity_mps): the escape acceleration of a neighbour is the ball's, of an
        obstacle the disc's across the flight path (`AccelerationEnvelope.escape_mps2`)."""
        centres = np.concatenate((neighbours.centres_m, obstacles.centres_m))
        velocities = np.concatenate((neighbours.velocities_mps, np.zeros((len(obstacles), 3))))
        escape = np.repeat([usable.escape_mps2(), usable.escape_mps2(across_only=True)],
                           [len(neighbours), len(obstacles)])
        radii = self.envelope.cone_radii_m(self.own_radius_m, neighbours.radii_m, obstacles.radii_m)
        return self.barrier.rows(position_m - centres, velocity_mps - velocities, radii, shares, escape)

    @staticmethod
    def qp_box(usable: AccelerationEnvelope) -> tuple[np.ndarray, np.ndarray]:
        """The envelope's box for the QP (wind axes). A lower normal bound at the bank wedge's apex
        is implied by the wedge and left out: three constraints through one edge make a degenerate
        vertex, on which OSQP converges slowly, exactly where a push-over at zero lift is the answer."""
        lo, hi = usable.box()
        if usable.has_bank_wedge and lo[1] <= -usable.lift_gravity_mps2:
            lo[1] = -np.inf
        return lo, hi

    def _shares(self, neighbours: MovingSpheres, obstacles: Spheres, neighbour_shares) -> np.ndarray:
        if neighbour_shares is None:
            neighbour_shares = np.full(len(neighbours), self.neighbour_share)
        shares = np.asarray(neighbour_shares, dtype=float).reshape(-1)
        if len(shares) != len(neighbours) or not ((shares > 0.0) & (shares <= 1.0)).all():
            raise ValueError(f"neighbour_shares = {neighbour_shares!r}: expected one share 0 < s ≤ 1 per neighbour")
        return np.concatenate((shares, np.ones(len(obstacles))))

    def _fall_back(self, x_des, lo, hi, normals, bounds, hard_rows: int, outcome: str) -> tuple[np.ndarray, str]:
        """The relaxed QP (barrier rows relaxed by one slack, the bank rows kept), or, if OSQP fails
        on it too, straight flight held within the box."""
        self.status.fallbacks += 1
        x, relaxed_outcome = self._relaxed.solve(x_des, lo, hi, normals, bounds, hard_rows)
        if x is not None:
            return x, f"{FALLBACK}: relaxed ({outcome})"
        return np.clip(np.zeros(3), lo, hi), f"{FALLBACK}: hold ({outcome}; relaxed: {relaxed_outcome})"

    def _desired(self, p_d, v_d, a_d, a_ff, outcome: str) -> CorrectedReference:
        """Algorithm 1's first branch: the desired sample itself."""
        self._held = (np.zeros(3), np.zeros(3), *self.advanced(p_d, v_d, a_ff))
        self.status.last = outcome
        self.status.pass_throughs += outcome == PASS_THROUGH
        return CorrectedReference(p_d, v_d, a_d, False)
