"""APF-CBF reference correction (paper 001 §3.2, Algorithm 1): one safety filter per aircraft.

Each step the aircraft's filter turns the desired velocity v_d into the velocity it may fly:

    v_ref = argmin ||v − v_d||²   s.t.   one barrier row per neighbour and per obstacle,
                                         speed and acceleration limits,

solved in OSQP, set up once per aircraft and warm-started. When every potential is zero, v_d
passes through untouched and nothing is solved (Algorithm 1's first branch). The paper's
equations in §3.2 carry no legible numbers in the OCR; they are named here by what they define.

Interpretations (the OCR lost operators and signs):

- Barrier: h = 1/(1 + ΣΦ) − δ with 0 < δ < 1 (`barrier`), ∇h = −∇ΣΦ/(1 + ΣΦ)²
  (`barrier_gradient`). The paper's condition "(∇Φ_ij + ∇Φ_ik) v ≤ (1 + ΣΦ)² α(h)" is
  ∇h·v ≥ −α(h) with the signs restored, and α(h) = γh, a linear extended class-K function of
  rate γ (1/s, `BarrierSettings.decay_rate_per_s`); the paper's α is not legible.
- One row per body: the paper sums the potentials of all neighbours and of the nearest obstacle
  into one h. Here every body k (each neighbour, each obstacle, not only the nearest) has the
  paper's barrier of that pair alone, h_k = 1/(1 + Φ_k) − δ, and its own row
  ∇_{p_i}h_k · v ≥ −γ s_k h_k. Because 1/(1 + ΣΦ) ≤ 1/(1 + Φ_k), the paper's h ≤ h_k for every
  k: its safe set {h ≥ 0} lies inside every pair's safe set. The per-pair rows are less
  conservative (a crowd of bodies each at a safe distance does not make the aircraft unsafe) and
  each still keeps its pair safe on its own: h_k ≥ 0 ⇔ Φ_k ≤ 1/δ − 1 < ∞ ⇒ d_k > r̲_k. The
  paper's h over all bodies is still reported (`FilterStatus.barrier`).
- Who makes the pair safe: an obstacle does not move, so the aircraft takes all of it, s_k = 1.
  A neighbour runs the same filter (reciprocal avoidance, as in Wang, Ames & Egerstedt's safety
  barrier certificates): with ∇_{p_j}h_k = −∇_{p_i}h_k, the two aircraft's rows with s_k = ½
  add up to ḣ_k = ∇_{p_i}h_k·(v_i − v_j) ≥ −γ h_k. That holds exactly when both use the same
  positions; neighbour positions are taken as given (in the stack: the estimates from their
  broadcasts), so with estimates it holds up to their error.
- Inside r̲, Φ is infinite; h_k is written as x/(Δr + x ln(x/Δr)) − δ with x = d − r̲
  (`pair_barriers`), which equals 1/(1 + Φ) − δ on the band, tends to −δ at r̲ and has the finite
  slope 1/Δr there, so a pair already too close still gets a row that pushes it apart.
- Speed: a per-axis box |v_x|, |v_y|, |v_z| ≤ v_max (so ||v|| ≤ √3 v_max). Acceleration: the
  box |v − v_prev| ≤ a_max·dt per axis around the previous output. The two boxes are intersected;
  if they do not meet (v_prev already beyond v_max by more than a_max·dt) the acceleration bound
  is the physical one and wins (`ReferenceLimits.velocity_box`).
- Minimum airspeed ||v|| ≥ v_min is not convex; it is replaced by its tangent half-space at the
  current direction of flight ê = v_prev/||v_prev||: ê·v ≥ v_min. The half-space lies inside
  {||v|| ≥ v_min}, so every accepted velocity flies at least v_min. With v_min = 0 (a point that
  may hover) the row is left out; so it is while v_prev = 0.
- If v_d already satisfies every row it is the minimiser, returned without a solve.
- Fallback, when OSQP reports anything but "solved" (infeasible rows, iteration limit,
  inaccurate): the relaxed QP, min ||v − v_d||² + ρσ² with the barrier rows relaxed by one
  slack σ ≥ 0, within the box and above the minimum airspeed (`VelocityQP` with
  `slack_weight`): the velocity the limits allow that comes closest to meeting the barrier
  rows. It is feasible whenever the box meets the minimum-airspeed row. Only if OSQP fails on
  it too: turn away at the flight speed, towards the part of the ascent direction of Σ_k h_k
  across the direction of flight, as hard as the box allows (`_escape_velocity`). Braking would
  be the answer for a vehicle that can stop; a fixed-wing cannot. Every fallback is counted in
  `FilterStatus`, never raised. The barrier condition is first order: it does not foresee the
  acceleration bound, so a fast approach with a small a_max·dt can leave no feasible velocity;
  this is where the fallback is met in practice.

Algorithm 1 also integrates v_ref into p_ref and differentiates it into a_ref:
`correction.ReferenceCorrection` does, around this filter; this module returns v_ref.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import osqp
from scipy import sparse

from .potentials import SafetyMargins, Spheres, all_finite

SOLVED = "solved"
REFERENCE_FEASIBLE = "reference feasible"
PASS_THROUGH = "pass-through"
FALLBACK = "fallback"
TINY = np.finfo(float).tiny
RELAXATION_WEIGHT = 1e4
"""ρ of the relaxed QP, per (m/s)² of the largest row violation against the change of v."""
MIN_GRADIENT_PER_M = 1e-12
"""Barrier rows are scaled by 1/max(||∇h||, this): a row without direction (a body at the
aircraft's own position) keeps 0·v ≥ b, which OSQP reports infeasible when b > 0."""


def barrier(total_potential, delta: float):
    """The paper's CBF h = 1/(1 + ΣΦ) − δ (dimensionless, in (−δ, 1 − δ]); ΣΦ = +∞ gives −δ."""
    return 1.0 / (1.0 + np.asarray(total_potential, dtype=float)) - delta


def barrier_gradient(total_potential: float, total_potential_gradient) -> np.ndarray:
    """∇h = −∇ΣΦ / (1 + ΣΦ)² (1/m), from ΣΦ and its gradient ∇ΣΦ (1/m)."""
    return -np.asarray(total_potential_gradient, dtype=float) / (1.0 + total_potential) ** 2


def pair_barriers(position_m, centres_m, inner_m, outer_m, delta) -> tuple[np.ndarray, np.ndarray]:
    """Per-body barriers h_k = 1/(1 + Φ_k) − δ_k (k) and their gradients ∇_{p_i}h_k (k×3, 1/m);
    `delta` is one δ or one per body.

    With x = d − r̲ clipped to [0, Δr], 1/(1 + Φ) = x/(Δr + x ln(x/Δr)) and
    dh/dd = (Δr − x)/(Δr + x ln(x/Δr))², so h = 1 − δ and ∇h = 0 beyond r̄, h = −δ and
    |∇h| = 1/Δr on and inside r̲ (the limits of the band's formula); Δr + x ln(x/Δr) ≥
    Δr (1 − 1/e) > 0 keeps both finite. A body at the aircraft's own position has no direction:
    its gradient is zero.
    """
    offsets_m = np.asarray(position_m, dtype=float) - centres_m
    distances_m = np.sqrt(np.einsum("ij,ij->i", offsets_m, offsets_m))
    width_m = outer_m - inner_m
    gap_m = np.minimum(np.maximum(distances_m - inner_m, 0.0), width_m)
    denominator_m = width_m + gap_m * np.log(np.maximum(gap_m, TINY) / width_m)
    slope_per_m = (width_m - gap_m) / denominator_m ** 2
    gradients = (slope_per_m / np.maximum(distances_m, TINY))[:, None] * offsets_m
    return gap_m / denominator_m - delta, gradients


def closed_form_single_row(desired_velocity_mps, normal, bound: float) -> np.ndarray:
    """argmin ||v − v_d||² s.t. aᵀv ≥ b:  v_d + max(0, b − aᵀv_d)/||a||² · a."""
    v_d = np.asarray(desired_velocity_mps, dtype=float)
    a = np.asarray(normal, dtype=float)
    return v_d + max(0.0, bound - float(a @ v_d)) / float(a @ a) * a


@dataclass(frozen=True)
class ReferenceLimits:
    """Speed and acceleration limits of the corrected velocity, all per axis of the world frame.

    max_speed_mps: |v_x|, |v_y|, |v_z| ≤ v_max. min_airspeed_mps: ||v|| ≥ v_min, linearised
    about the direction of flight (0: no minimum). max_accel_mps2 and step_s: the velocity may
    change by at most a_max·dt per axis and step (np.inf: no limit).
    """

    max_speed_mps: float
    min_airspeed_mps: float
    max_accel_mps2: float
    step_s: float

    def __post_init__(self):
        if not 0.0 <= self.min_airspeed_mps < self.max_speed_mps:
            raise ValueError(f"min_airspeed_mps = {self.min_airspeed_mps}, max_speed_mps = {self.max_speed_mps}: "
                             "expected 0 ≤ v_min < v_max")
        if not self.max_accel_mps2 > 0.0:
            raise ValueError(f"max_accel_mps2 = {self.max_accel_mps2}: expected a number > 0")
        if not 0.0 < self.step_s < np.inf:
            raise ValueError(f"step_s = {self.step_s}: expected a positive number of seconds")

    def velocity_box(self, previous_velocity_mps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) per axis: the speed box clipped into the acceleration box around v_prev."""
        reach_mps = self.max_accel_mps2 * self.step_s
        low_mps, high_mps = previous_velocity_mps - reach_mps, previous_velocity_mps + reach_mps
        return (np.minimum(np.maximum(-self.max_speed_mps, low_mps), high_mps),
                np.minimum(np.maximum(self.max_speed_mps, low_mps), high_mps))


@dataclass(frozen=True)
class BarrierSettings:
    """margins: ε_min, ε_max of aircraft pairs; obstacle_margins: those of obstacles (paper 001
    Table 2 lists r̄_ik, r̲_ik apart from r̄_ij, r̲_ij; default: the pairs'). delta: δ in
    h = 1/(1 + ΣΦ) − δ, 0 < δ < 1, for pairs; obstacle_delta: for obstacles (default: the
    pairs'). A body may get as close as Φ = 1/δ − 1: δ sets the buffer between the safe set and
    r̲, which must absorb how far an aircraft lags behind its corrected reference.
    decay_rate_per_s: γ in α(h) = γh. neighbour_share: the part s of a pair's barrier condition
    each aircraft takes on (½: both aircraft run this filter)."""

    margins: SafetyMargins
    delta: float = 0.1
    decay_rate_per_s: float = 1.0
    neighbour_share: float = 0.5
    obstacle_margins: Optional[SafetyMargins] = None
    obstacle_delta: Optional[float] = None

    @property
    def margins_of_obstacles(self) -> SafetyMargins:
        return self.margins if self.obstacle_margins is None else self.obstacle_margins

    @property
    def delta_of_obstacles(self) -> float:
        return self.delta if self.obstacle_delta is None else self.obstacle_delta

    def __post_init__(self):
        for name, value in (("delta", self.delta), ("obstacle_delta", self.delta_of_obstacles)):
            if not 0.0 < value < 1.0:
                raise ValueError(f"{name} = {value}: expected 0 < δ < 1")
        if not 0.0 < self.decay_rate_per_s < np.inf:
            raise ValueError(f"decay_rate_per_s = {self.decay_rate_per_s}: expected a positive rate (1/s)")
        if not 0.0 < self.neighbour_share <= 1.0:
            raise ValueError(f"neighbour_share = {self.neighbour_share}: expected 0 < s ≤ 1")


@dataclass
class FilterStatus:
    """What the filter did, for diagnostics. steps: calls. pass_throughs: calls with every
    potential zero. solves: OSQP solves. fallbacks: solves without a solution, where the fallback
    velocity was flown. last: the last call's outcome ("pass-through", "reference feasible",
    "solved", "fallback: relaxed (<OSQP status>)", "fallback: turn away (<statuses>)").
    barrier: the paper's h over all bodies at the last call, with the pairs' δ (the paper has one
    δ; the per-body rows use each body's own)."""

    steps: int = 0
    pass_throughs: int = 0
    solves: int = 0
    fallbacks: int = 0
    last: str = "none"
    barrier: float = float("nan")


class VelocityQP:
    """min ||v − v_d||²  s.t.  lo ≤ v ≤ hi (per axis),  n_k·v ≥ b_k for k < max_rows, in OSQP.

    Set up once with a dense pattern; each solve writes the rows in use, leaves the rest as
    0·v ≥ −∞ and calls `update` (warm-started from the previous solution when `warm_start`).
    Polishing makes the solution exact on its active set; when it cannot find that set (a row
    violated by v_d by less than about 1e-6, where OSQP also prints "Polishing not needed" to
    stdout), the tolerances of 1e-8 keep the ADMM solution within about 1e-6 m/s. No data
    scaling: P = I and unit-normal rows are scaled already, and re-scaling on every update costs
    time (a third of the solve at 49 rows).

    With `slack_weight` ρ the rows are relaxed by one slack σ ≥ 0 (m/s): min ||v − v_d||² + ρσ²
    s.t. the box and n_k·v + σ ≥ b_k. That problem is always feasible (the box is never empty):
    its solution is the velocity within the box that comes closest to meeting every row, the
    largest violation weighed by ρ against the change of v. Rows passed as `hard_rows` keep no
    slack (the relaxed problem is then feasible only if they and the box meet).
    """

    SETTINGS = dict(verbose=False, eps_abs=1e-8, eps_rel=1e-8, polishing=True, scaling=0, max_iter=4000)

    def __init__(self, max_rows: int, warm_start: bool = True, slack_weight: Optional[float] = None):
        if max_rows < 0:
            raise ValueError(f"max_rows = {max_rows}: expected a number ≥ 0")
        self.max_rows = max_rows
        self._slack = int(slack_weight is not None)
        self._first_row = 3 + self._slack  # the box, then σ ≥ 0 when relaxed
        unknowns = 3 + self._slack
        self._rows = np.zeros((self._first_row + max_rows, unknowns), order="F")
        self._rows[:unknowns] = np.eye(unknowns)
        self._rows[self._first_row:, 3:] = 1.0
        self._lower = np.full(self._first_row + max_rows, -np.inf)
        self._upper = np.full(self._first_row + max_rows, np.inf)
        self._lower[3:self._first_row] = 0.0
        pattern = sparse.csc_matrix(np.ones_like(self._rows))
        pattern.data[:] = self._rows.ravel(order="F")
        self._q = np.zeros(unknowns)
        cost = sparse.diags([1.0, 1.0, 1.0] + ([slack_weight] if self._slack else []), format="csc")
        self._solver = osqp.OSQP()
        self._solver.setup(cost, self._q, pattern, self._lower, self._upper, warm_starting=warm_start, **self.SETTINGS)

    def solve(self, desired_velocity_mps: np.ndarray, lo: np.ndarray, hi: np.ndarray, normals: np.ndarray,
              bounds: np.ndarray, hard_rows: int = 0) -> tuple[Optional[np.ndarray], str]:
        """(v, "solved" or "reference feasible"), or (None, OSQP's status) without a solution.
        Relaxed, the last `hard_rows` rows keep no slack."""
        count = len(bounds)
        if count > self.max_rows:
            raise ValueError(f"{count} rows for a QP set up with max_rows = {self.max_rows}")
        v_d = desired_velocity_mps
        if ((lo <= v_d) & (v_d <= hi)).all() and (normals @ v_d >= bounds).all():
            return v_d.copy(), REFERENCE_FEASIBLE
        # Rows go in with unit normals: the same half-spaces, but OSQP (run unscaled) converges
        # in few iterations whatever the barrier gradients' magnitude.
        norms = np.linalg.norm(normals, axis=1) if count else np.zeros(0)
        norms = np.where(norms > 0.0, norms, 1.0)
        first, last = self._first_row, self._first_row + count
        self._rows[first:last, :3] = normals / norms[:, None]
        self._rows[last:, :3] = 0.0
        if self._slack:
            self._rows[first:last - hard_rows, 3] = 1.0
            self._rows[last - hard_rows:, 3] = 0.0
        self._lower[:3], self._upper[:3] = lo, hi
        self._lower[first:last] = bounds / norms
        self._lower[last:] = -np.inf
        self._q[:3] = -v_d
        self._solver.update(q=self._q, Ax=self._rows.ravel(order="F"), l=self._lower, u=self._upper)
        result = self._solver.solve(raise_error=False)
        if result.info.status_val != osqp.SolverStatus.OSQP_SOLVED:
            return None, result.info.status
        return result.x[:3], SOLVED


class VelocityFilter:
    """What every reference-velocity filter of one aircraft holds: its radius r_i (m), the limits,
    the previous output v_prev (m/s) and a `FilterStatus`; `_record` makes an output the next
    v_prev and the status's last outcome."""

    def __init__(self, own_radius_m: float, limits: ReferenceLimits, initial_velocity_mps, status: FilterStatus):
        self.own_radius_m = positive_finite(own_radius_m, "own_radius_m", "a positive radius (m)")
        self.limits = limits
        self.velocity_mps = finite_vector(initial_velocity_mps, "initial_velocity_mps")
        self.status = status

    def _record(self, velocity_mps: np.ndarray, outcome: str) -> np.ndarray:
        self.status.last = outcome
        self.status.pass_throughs += outcome == PASS_THROUGH
        self.velocity_mps = velocity_mps
        return velocity_mps.copy()


class SafetyFilter(VelocityFilter):
    """The APF-CBF reference correction of one aircraft (see the module docstring).

    own_radius_m: r_i. max_rows: the most neighbours plus obstacles a call may bring (fixes the
    QP's size). initial_velocity_mps: v_prev for the first call's acceleration box and direction
    of flight; afterwards v_prev is the filter's previous output.
    """

    def __init__(self, own_radius_m: float, limits: ReferenceLimits, settings: BarrierSettings, max_rows: int,
                 initial_velocity_mps):
        super().__init__(own_radius_m, limits, initial_velocity_mps, FilterStatus(barrier=1.0 - settings.delta))
        self.settings = settings
        self.max_rows = max_rows
        self._qp = VelocityQP(max_rows + 1)  # + the minimum-airspeed row
        self._relaxed = VelocityQP(max_rows + 1, slack_weight=RELAXATION_WEIGHT)
        self._obstacle_terms: Optional[tuple] = None  # (obstacles, r̲, r̄, s, δ) of the last obstacle set

    def correct(self, position_m, desired_velocity_mps, neighbours: Spheres, obstacles: Spheres,
                neighbour_shares=None) -> np.ndarray:
        """The corrected velocity v_ref (m/s) at `position_m` (m) for the desired `desired_velocity_mps`.

        neighbour_shares: s_k per neighbour, for a graph where some neighbours do not hear this
        aircraft (they do not avoid it: take the whole pair, s = 1); default `settings.neighbour_share`."""
        position = finite_vector(position_m, "position_m")
        v_d = finite_vector(desired_velocity_mps, "desired_velocity_mps")
        if len(neighbours) + len(obstacles) > self.max_rows:
            raise ValueError(f"{len(neighbours)} neighbours and {len(obstacles)} obstacles for a filter set up "
                             f"with max_rows = {self.max_rows}")
        h, gradients, shares, deltas = self._barriers(position, neighbours, obstacles, neighbour_shares)
        active = h < 1.0 - deltas
        self.status.steps += 1
        self.status.barrier = float(barrier(self._total_potential(h, deltas), self.settings.delta))
        if not active.any():
            return self._record(v_d, PASS_THROUGH)
        lo, hi = self.limits.velocity_box(self.velocity_mps)
        normals, bounds = self._rows(h[active], gradients[active], shares[active])
        v, outcome = self._qp.solve(v_d, lo, hi, normals, bounds)
        if outcome == REFERENCE_FEASIBLE:
            return self._record(v, outcome)
        self.status.solves += 1
        if v is None:
            self.status.fallbacks += 1
            relaxed, relaxed_outcome = self._relaxed.solve(v_d, lo, hi, normals, bounds, len(bounds) - int(active.sum()))
            if relaxed is not None:
                return self._record(relaxed, f"{FALLBACK}: relaxed ({outcome})")
            return self._record(np.clip(self._escape_velocity(gradients[active]), lo, hi),
                                f"{FALLBACK}: turn away ({outcome}; relaxed: {relaxed_outcome})")
        return self._record(v, outcome)

    def _barriers(self, position: np.ndarray, neighbours: Spheres, obstacles: Spheres, neighbour_shares):
        """h_k, ∇h_k, the share s_k and δ_k of every neighbour, then every obstacle."""
        centres_m = np.concatenate((neighbours.centres_m, obstacles.centres_m))
        pair_inner_m, pair_outer_m = self.settings.margins.shells(self.own_radius_m, neighbours.radii_m)
        obstacle_inner_m, obstacle_outer_m, obstacle_shares, obstacle_deltas = self._obstacles(obstacles)
        if neighbour_shares is None:
            neighbour_shares = np.full(len(neighbours), self.settings.neighbour_share)
        shares = np.concatenate((np.asarray(neighbour_shares, float).reshape(len(neighbours)), obstacle_shares))
        deltas = np.concatenate((np.full(len(neighbours), self.settings.delta), obstacle_deltas))
        h, gradients = pair_barriers(position, centres_m, np.concatenate((pair_inner_m, obstacle_inner_m)),
                                     np.concatenate((pair_outer_m, obstacle_outer_m)), deltas)
        return h, gradients, shares, deltas

    def _obstacles(self, obstacles: Spheres) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(r̲, r̄, s = 1, δ) of every obstacle: the same from step to step for the same obstacles
        (a frozen set of spheres), so worked out once for them."""
        if self._obstacle_terms is None or self._obstacle_terms[0] is not obstacles:
            inner_m, outer_m = self.settings.margins_of_obstacles.shells(self.own_radius_m, obstacles.radii_m)
            self._obstacle_terms = (obstacles, inner_m, outer_m, np.ones(len(obstacles)),
                                    np.full(len(obstacles), self.settings.delta_of_obstacles))
        return self._obstacle_terms[1:]

    def _total_potential(self, h: np.ndarray, deltas: np.ndarray) -> float:
        """ΣΦ_k from 1/(1 + Φ_k) = h_k + δ_k (+∞ if a body is within r̲, where h_k + δ_k = 0)."""
        inverse = h + deltas
        return np.inf if (inverse <= 0.0).any() else float((1.0 / inverse).sum()) - len(inverse)

    def _rows(self, h: np.ndarray, gradients: np.ndarray, shares: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Barrier rows ∇h_k·v ≥ −γ s_k h_k scaled to unit normals, and the minimum-airspeed row."""
        norms = np.sqrt(np.einsum("ij,ij->i", gradients, gradients))
        scale = 1.0 / np.maximum(norms, MIN_GRADIENT_PER_M)
        normals = gradients * scale[:, None]
        bounds = -self.settings.decay_rate_per_s * shares * h * scale
        speed_mps = np.linalg.norm(self.velocity_mps)
        if self.limits.min_airspeed_mps > 0.0 and speed_mps > 0.0:
            normals = np.vstack((normals, self.velocity_mps / speed_mps))
            bounds = np.append(bounds, self.limits.min_airspeed_mps)
        return normals, bounds

    def _escape_velocity(self, gradients: np.ndarray) -> np.ndarray:
        """Turn away at the flight speed: v_prev plus |v_prev| along the part of Σ∇h_k across the
        direction of flight (the caller clips it into the acceleration box, so the turn is as hard
        as the limits allow). Head-on, where that part vanishes, the aircraft turns upwards (or
        east when flying vertically); a point at rest moves along Σ∇h_k at v_min."""
        ascent = gradients.sum(axis=0)
        speed_mps = np.linalg.norm(self.velocity_mps)
        if speed_mps == 0.0:
            norm = np.linalg.norm(ascent)
            return ascent * (self.limits.min_airspeed_mps / norm) if norm > 0.0 else np.zeros(3)
        heading = self.velocity_mps / speed_mps
        for direction in (ascent, np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])):
            across = direction - (direction @ heading) * heading
            norm = np.linalg.norm(across)
            if norm > 1e-9 * max(1.0, np.linalg.norm(direction)):
                return self.velocity_mps + speed_mps / norm * across
        return self.velocity_mps.copy()

def shells_of(own_radius_m: float, neighbours: Spheres, obstacles: Spheres, pair_margins: SafetyMargins,
              obstacle_margins: SafetyMargins) -> tuple[np.ndarray, np.ndarray]:
    """(r̲, r̄) of every neighbour, then every obstacle, each with its own margins."""
    pair_inner, pair_outer = pair_margins.shells(own_radius_m, neighbours.radii_m)
    obstacle_inner, obstacle_outer = obstacle_margins.shells(own_radius_m, obstacles.radii_m)
    return np.concatenate((pair_inner, obstacle_inner)), np.concatenate((pair_outer, obstacle_outer))


def positive_finite(value: float, name: str, expected: str) -> float:
    """`value` if it is a finite number > 0, else ValueError naming `name` and what was `expected`."""
    if not 0.0 < value < np.inf:
        raise ValueError(f"{name} = {value}: expected {expected}")
    return value


def finite_vector(value, name: str) -> np.ndarray:
    """A copy of `value` as a float vector of 3 finite numbers, or ValueError naming `name`."""
    vector = np.array(value, dtype=float)
    if vector.shape != (3,) or not all_finite(vector):
        raise ValueError(f"{name} = {value!r}: expected 3 finite numbers")
    return vector
