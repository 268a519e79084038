"""Altitude layers over committed references: a safety layer whose guarantee does not read the link.

The collision-cone filter (`cone_correction`) protects the neighbours' corrected references as its
receivers predict them from their broadcasts: over a delay d a neighbour's reference may leave that
prediction at the envelope's full reach, and with many encounters at once the pairwise rows need
not intersect. Its tolerance is d ≤ 20 ms, one encounter at a time. This layer removes both
dependencies (`shared/reviews/safety-anchors.md` §0, §4: committed intent, a backup common to all
aircraft, vertical sense by rule).

Committed references (computed before take-off, by every aircraft alike)
-----------------------------------------------------------------------
Every aircraft of a scenario knows every aircraft's desired trajectory (the scenario's) and the
obstacles. From them each computes, for the whole run and for every aircraft, the same corrected
reference (p_ref, v_ref, a_ref) on the step grid, in two independent parts:

- **Horizontal**: the desired horizontal trajectory through the return law of `cone_correction`
  (a_des = a_ff − k_v ċ − k_p c on the correction c = p_ref − p_d), its acceleration kept in a box
  of the horizontal track axes (along ∈ [−a_dec, a_acc], |lateral| ≤ a_lat) and outside every
  obstacle's horizontal collision cone (`collision_cone.CollisionCone` rows on the horizontal
  offsets: an obstacle is avoided as the vertical cylinder of radius r_c,k round its sphere, so
  the altitude never matters for it).
- **Vertical**: aircraft i has an altitude layer z*_i. Layers keep the aircraft's order at t = 0
  (by desired altitude, ties by roster order) and are at least Δz apart; among such layers those
  nearest the initial altitudes in the least-squares sense (isotonic regression). The reference's
  altitude follows its desired altitude, or its layer while *engaged*, through a bounded
  time-optimal law (`vertical_acceleration`: climb ≤ a_up, descent ≤ a_down, vertical speed ≤ w_max).
  Aircraft i is engaged at step k when some other aircraft's horizontal reference comes within
  R_h of its own during [t_k, t_k + T_i], T_i the time the law needs to reach the layer from
  rest at its desired altitude (`move_times_s`); two engagements less than 2 T_i apart are
  joined, so that an aircraft is never caught on its way back, moving away from its layer.

No input of either part is heard over the link: the references are committed intent that travels
in the scenario, not in the broadcasts. Broadcasts still carry what the formation law needs
(paper 001's consensus errors); the trigger decides them alone (no broadcast is forced).

Safety argument
---------------
Let R_h = r̲_ij + 2e_h + b and Δz = r̲_ij + 2e_z + b + 2ε_z, with e_h and e_z how far an aircraft
may be from its reference across and up or down (the tracking controller's part, measured apart:
the disturbances move the aircraft across far more than up, `bench/safety_matrix.py`) and ε_z
(`layer_tolerance_m`) how close to its layer an engaged reference is. Whenever two horizontal
references are closer than R_h at t_s, both aircraft have been engaged over [t_s − T, t_s] and are
on their layers within ε_z, at least Δz − 2ε_z apart vertically, so the aircraft are ≥ r̲_ij apart
up or down; otherwise the references are R_h apart across and the aircraft ≥ r̲_ij apart across
(b covers the motion between samples). Obstacles: the horizontal reference keeps ≥ r_c,k − b =
r̲_ik + e_h from the obstacle's axis, so d_ik ≥ r̲_ik. The plan is *certified*
when it is made (`plan_layers`): every pair of references and every reference-obstacle pair is
measured continuously between samples over the whole run, and a plan that falls short is refused
with the pair, the time and the reason, so no run flies an uncertified plan.

Envelope (what the guarantee assumes; nothing about the link)
-------------------------------------------------------------
- Every aircraft tracks its reference within e_h across and e_z up or down (the tracking
  controller's part, as e is for the cone);
  the reference's accelerations (the boxes above) lie inside the part f of the aircraft's
  acceleration envelope (checked every step: `LayerStatus.envelope_exits`).
- The desired trajectories and obstacles are the scenario's, known to all, and the first
  encounter of each aircraft comes after its move time (else the certificate fails at start-up).
- The layers fit the airspace: N aircraft span (N − 1) Δz (16 aircraft with r̲ = 9 m, e_z = 1 m:
  Δz = 12 m, 180 m).
- Obstacle encounters one at a time per aircraft (the cone's envelope); gates narrower than two
  cones fail the certificate.
Inside it, any delay, jitter, loss (independent or in bursts), duplication, reordering and any
number of aircraft meeting at once leave the separation unchanged: the link is not read. A
neighbour that goes silent is protected from what it committed to for as long as it flies it:
partitioned or with a dead radio it flies its plan, so nothing changes; a killed aircraft leaves
the airspace. What the layer cannot see is a neighbour that leaves its committed reference by more
than e_h, e_z (a frozen or failing autopilot): that is outside the envelope.

Why this design (`bench/safety_matrix.py`; the measured table is in the README)
---------------------------------------------------------------------------------
A per-step filter on heard states (cone_cbf, apf_cbf) needs the neighbour's state now: delay adds
½ ΔA d² of position and ΔA d of velocity uncertainty per neighbour (1.5 m and 15 m/s at 200 ms
with ΔA = 2 × 37 m/s²), and the cone's miss distance moves τ ΔA d with it (30 m at τ = 2 s); at
16 aircraft meeting at once the pairwise rows have no common solution at 200 m/s, where a 90° turn
takes 6.5 s. A vertical layer per aircraft is a backup common to all aircraft that is feasible for
any number of encounters and any horizontal geometry, head-on included, and decided by rule, so
symmetric encounters need no tie-break and no message. Measured (`bench/safety_matrix.py`: 4, 8
and 16 aircraft meeting at once in five geometries at 200 m/s, paper 001's stack; cases with a
pair inside r̲_ij or an obstacle inside r̲_ik, continuous; the baselines on seed 0 only):

    link                        layers (this)      collision cone     APF-CBF (paper 001)
    none                        0 / 60             5 / 15             14 / 15
    100 / 200 / 300 ms          0 / 180            12 / 35            32 / 35
    30 % loss (+ 100 ms)        0 / 120            9 / 25             23 / 25
    50 % bursts + 200 ms        0 / 60             7 / 15             14 / 15
    a radio silent + 200 ms     0 / 60             3 / 10             9 / 10
    closest pair / r̲_ij         1.30               0.00               0.01
    broadcasts / aircraft-s     11.2 (none forced) 10.2 (2.1 forced)  7.7
    step p99 at N = 16 (alone)  0.61 ms            2.51 ms            1.18 ms
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.optimize import isotonic_regression

from .collision_cone import CollisionCone
from .cone_correction import AccelerationQP
from .correction import CorrectedReference, OwnState
from .envelope import wind_axes
from .layer_certificate import LayerCertificateError, certify_obstacles, segment_minimum, separation_margins
from .potentials import Spheres
from .safety_qp import PASS_THROUGH, RELAXATION_WEIGHT, FilterStatus, positive_finite

BRAKING_SHARE = 0.8
"""The part of the braking acceleration the law's braking curve w = √(2 · share · a |ε|) assumes:
the rest absorbs the held acceleration of the discrete step, so the law never overshoots."""
REJOIN_M = 1e-3
REJOIN_MPS = 1e-3
"""How close the reference must be to the desired trajectory to become it again (m, m/s)."""
UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class LayerSettings:
    """e_h (lag_allowance_m) and e_z (vertical_lag_allowance_m), how far every aircraft may be from
    its reference across and up or down; b (sampling_allowance_m), ε_z (layer_tolerance_m); the vertical law's
    a_up, a_down, w_max and its final approach rate (1/s); the horizontal box a_acc, a_dec, a_lat;
    the return law's k_p, k_v; T (lookahead_s): None derives it per aircraft from the law."""

    lag_allowance_m: float
    vertical_lag_allowance_m: float = 1.0
    sampling_allowance_m: float = 0.5
    layer_tolerance_m: float = 0.25
    climb_mps2: float = 8.0
    descent_mps2: float = 4.0
    vertical_speed_mps: float = 30.0
    settle_per_s: float = 2.0
    along_accel_mps2: float = 8.0
    along_decel_mps2: float = 3.0
    lateral_mps2: float = 15.0
    return_position_per_s2: float = 1.0
    return_velocity_per_s: float = 2.0
    lookahead_s: Optional[float] = None

    def __post_init__(self):
        for name in ("lag_allowance_m", "vertical_lag_allowance_m", "sampling_allowance_m", "layer_tolerance_m"):
            if not 0.0 <= getattr(self, name) < np.inf:
                raise ValueError(f"{name} = {getattr(self, name)}: expected a tolerance ≥ 0 (m)")
        for name in ("climb_mps2", "descent_mps2", "vertical_speed_mps", "settle_per_s", "along_accel_mps2", "along_decel_mps2",
                     "lateral_mps2", "return_position_per_s2", "return_velocity_per_s"):
            positive_finite(getattr(self, name), name, "a positive number")
        if self.lookahead_s is not None:
            positive_finite(self.lookahead_s, "lookahead_s", "a positive time (s)")

    def horizontal_range_m(self, pair_minimum_m: float) -> float:
        """R_h = r̲_ij + 2e_h + b (m)."""
        return pair_minimum_m + 2.0 * self.lag_allowance_m + self.sampling_allowance_m

    def layer_spacing_m(self, pair_minimum_m: float) -> float:
        """Δz = r̲_ij + 2e_z + b + 2ε_z (m)."""
        return pair_minimum_m + 2.0 * self.vertical_lag_allowance_m + self.sampling_allowance_m + 2.0 * self.layer_tolerance_m

    def obstacle_cone_m(self, obstacle_minimum_m) -> np.ndarray:
        """r_c,k = r̲_ik + e_h + b (m): the obstacle's cylinder is kept across."""
        return np.asarray(obstacle_minimum_m, float) + self.lag_allowance_m + self.sampling_allowance_m


def vertical_acceleration(settings: LayerSettings, error_m, error_rate_mps, target_mps2, step_s: float) -> np.ndarray:
    """The vertical law (arrays alike): the acceleration (m/s², up) that brings the error
    ε = z − z_target to 0 with |ε̇| ≤ w_max along the braking curve, and the final approach
    ε̇ = −k ε; the target's own acceleration fed forward; within [−a_down, a_up]."""
    error = np.asarray(error_m, float)
    braking = np.where(error < 0.0, settings.descent_mps2, settings.climb_mps2)  # below: climbing, braked by descending
    rate = np.minimum(np.minimum(settings.vertical_speed_mps, np.sqrt(2.0 * BRAKING_SHARE * braking * np.abs(error))),
                      settings.settle_per_s * np.abs(error))
    wanted = -np.copysign(rate, error)
    return np.clip(target_mps2 + (wanted - error_rate_mps) / step_s, -settings.descent_mps2, settings.climb_mps2)


def move_times_s(settings: LayerSettings, distances_m, step_s: float, away_speeds_mps=0.0) -> np.ndarray:
    """T per distance D: the time the law needs to come within ε_z of a layer D away and stay
    there, from rest at its desired altitude, or moving away from the layer as fast as that
    altitude itself moves (`away_speeds_mps`); both directions, the slower one. An aircraft is
    never re-engaged on its way back (`_engagement` joins engagements closer than 2T), so this is
    its worst state. Simulated: the reference is exactly this discrete law while engaged."""
    distances = np.asarray(distances_m, float)
    start = np.concatenate((distances, -distances))
    away = np.broadcast_to(np.asarray(away_speeds_mps, float), distances.shape)
    error, rate = start.copy(), np.copysign(np.tile(away, 2), start)
    settled_at = np.full(len(start), np.nan)
    limit = 10.0 * (distances.max(initial=0.0) / settings.vertical_speed_mps + 1.0 / settings.settle_per_s
                    + settings.vertical_speed_mps / min(settings.descent_mps2, settings.climb_mps2)) + 10.0
    t, done = 0.0, np.zeros(len(start), dtype=bool)
    while not done.all():
        if t > limit:
            raise ValueError(f"the vertical law does not settle within {limit:.0f} s from {distances.max()} m: check its settings")
        a = vertical_acceleration(settings, error, rate, 0.0, step_s)
        error, rate, t = error + rate * step_s + 0.5 * a * step_s ** 2, rate + a * step_s, t + step_s
        inside = np.abs(error) <= settings.layer_tolerance_m
        settled_at = np.where(inside, np.where(np.isnan(settled_at), t, settled_at), np.nan)
        done = inside & (np.abs(rate) <= settings.settle_per_s * settings.layer_tolerance_m)  # final approach: |ε| only falls
    return np.maximum(settled_at[: len(distances)], settled_at[len(distances):])


def layer_altitudes(initial_altitudes_m, spacing_m: float) -> np.ndarray:
    """z*_i: the altitudes nearest the initial ones (least squares) that keep their order (ties
    by roster order) and are ≥ Δz apart: with w_k = z*_(k) − k Δz in sorted order, the gaps are
    ≥ Δz exactly when w is non-decreasing, the isotonic regression of z_(k) − k Δz."""
    z = np.asarray(initial_altitudes_m, float)
    order = np.lexsort((np.arange(len(z)), z))
    ranks = np.arange(len(z)) * spacing_m
    layers = np.empty(len(z))
    layers[order] = isotonic_regression(z[order] - ranks).x + ranks
    return layers


@dataclass(frozen=True)
class DesiredTracks:
    """The desired trajectories of N aircraft on the step grid: positions and velocities at t_k for
    k = 0..K+1 (N×(K+2)×3; the last sample gives the last step's feed-forward) and accelerations
    at t_k, k = 0..K (N×(K+1)×3), m, m/s, m/s², ENU."""

    positions_m: np.ndarray
    velocities_mps: np.ndarray
    accelerations_mps2: np.ndarray

    @property
    def steps(self) -> int:
        return self.accelerations_mps2.shape[1] - 1


@dataclass(frozen=True)
class LayerPlan:
    """The committed references of every aircraft (N×(K+1)×3 each), whether each was engaged at
    each step, the layers, the look-ahead steps per aircraft, the plan's obstacle fallbacks per
    aircraft, and the certificate: the smallest separation margin per aircraft and step (m,
    `layer_certificate.separation_margins`)."""

    positions_m: np.ndarray
    velocities_mps: np.ndarray
    accelerations_mps2: np.ndarray
    desired: DesiredTracks
    engaged: np.ndarray
    layers_m: np.ndarray
    lookahead_steps: np.ndarray
    fallbacks: np.ndarray
    separation_m: np.ndarray


def plan_layers(desired: DesiredTracks, obstacles: Spheres, pair_minimum_m: float, obstacle_minimum_m, step_s: float,
                settings: LayerSettings, ids: tuple[str, ...]) -> LayerPlan:
    """The committed references of the module docstring, certified; LayerCertificateError naming
    the first pair (or aircraft and obstacle) it cannot keep clear."""
    n, steps = desired.positions_m.shape[0], desired.steps
    feedforward = np.diff(desired.velocities_mps, axis=1) / step_s  # a_ff(t_k), k = 0..K
    obstacle_cones = settings.obstacle_cone_m(obstacle_minimum_m)
    horizontal, horizontal_rate, horizontal_accel, fallbacks = _horizontal_plan(desired, feedforward, obstacles, obstacle_cones,
                                                                                step_s, settings)
    layers = layer_altitudes(desired.positions_m[:, 0, 2], settings.layer_spacing_m(pair_minimum_m))
    travel = np.abs(layers[:, None] - desired.positions_m[:, : steps + 1, 2]).max(axis=1)
    climb_rates = np.abs(desired.velocities_mps[:, : steps + 1, 2]).max(axis=1)
    times = np.full(n, settings.lookahead_s) if settings.lookahead_s else move_times_s(settings, travel, step_s, climb_rates)
    lookahead = np.ceil(times / step_s).astype(int)
    engaged = _engagement(horizontal, settings.horizontal_range_m(pair_minimum_m), lookahead)
    vertical, vertical_rate, vertical_accel = _vertical_plan(desired, feedforward, layers, engaged, step_s, settings)
    positions = np.concatenate((horizontal, vertical[..., None]), axis=2)
    velocities = np.concatenate((horizontal_rate, vertical_rate[..., None]), axis=2)
    accelerations = np.concatenate((horizontal_accel, vertical_accel[..., None]), axis=2)
    between = 0.25 * float(np.linalg.norm(accelerations, axis=2).max(initial=0.0)) * step_s ** 2  # ⅛ |Δa| dt², |Δa| ≤ 2 max|a|
    separation = separation_margins(positions, ids, pair_minimum_m + 2.0 * settings.lag_allowance_m + between,
                              pair_minimum_m + 2.0 * settings.vertical_lag_allowance_m + between, step_s)
    certify_obstacles(horizontal, obstacles, obstacle_cones - settings.sampling_allowance_m + 0.5 * between, ids, step_s)
    return LayerPlan(positions, velocities, accelerations, desired, engaged, layers, lookahead, fallbacks, separation)


def _track_axes(velocities_mps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(along, left) unit vectors of horizontal velocities (N×2 each)."""
    speed = np.linalg.norm(velocities_mps, axis=1)
    if not (speed > 0.0).all():
        raise ValueError("a horizontal reference velocity of zero: the layers need every aircraft to fly (horizontal speed > 0)")
    along = velocities_mps / speed[:, None]
    return along, np.stack((-along[:, 1], along[:, 0]), axis=1)


def _horizontal_plan(desired: DesiredTracks, feedforward: np.ndarray, obstacles: Spheres, obstacle_cones: np.ndarray, step_s: float,
                     s: LayerSettings):
    """(p, v, a) of the horizontal references (N×(K+1)×2 each) and the obstacle fallbacks per aircraft."""
    n, steps = desired.positions_m.shape[0], desired.steps
    p_d, v_d, a_ff = desired.positions_m[:, :, :2], desired.velocities_mps[:, :, :2], feedforward[:, :, :2]
    lo, hi = np.array([-s.along_decel_mps2, 0.0, -s.lateral_mps2]), np.array([s.along_accel_mps2, 0.0, s.lateral_mps2])
    cone = CollisionCone()
    qp = AccelerationQP(2 * len(obstacles))
    relaxed = AccelerationQP(2 * len(obstacles), slack_weight=RELAXATION_WEIGHT)
    c, c_dot = np.zeros((n, 2)), np.zeros((n, 2))
    out_p, out_v, out_a = (np.empty((n, steps + 1, 2)) for _ in range(3))
    fallbacks = np.zeros(n, dtype=int)
    for k in range(steps + 1):
        p, v = p_d[:, k] + c, v_d[:, k] + c_dot
        a_des = a_ff[:, k] - s.return_velocity_per_s * c_dot - s.return_position_per_s2 * c
        along, left = _track_axes(v)
        wanted = np.stack((np.einsum("ij,ij->i", along, a_des), np.einsum("ij,ij->i", left, a_des)), axis=1)
        clipped = np.clip(wanted, lo[[0, 2]], hi[[0, 2]])
        a = clipped[:, :1] * along + clipped[:, 1:] * left
        passing = ~(c.any(axis=1) | c_dot.any(axis=1)) & (clipped == wanted).all(axis=1)
        a[passing] = a_ff[passing, k]  # the desired trajectory itself, to the bit, while it is flyable
        for i in _near_obstacles(p, v, obstacles, obstacle_cones, cone, s.lateral_mps2):
            a[i], failed = _avoiding(p[i], v[i], a_des[i], obstacles, obstacle_cones, cone, s.lateral_mps2, lo, hi, qp, relaxed)
            fallbacks[i] += failed
        out_p[:, k], out_v[:, k], out_a[:, k] = p, v, a
        c, c_dot = c + c_dot * step_s + 0.5 * (a - a_ff[:, k]) * step_s ** 2, c_dot + (a - a_ff[:, k]) * step_s
        c = c + (p_d[:, k] + v_d[:, k] * step_s + 0.5 * a_ff[:, k] * step_s ** 2 - p_d[:, k + 1])  # m_p: beyond a_ff's step
        rejoined = (np.linalg.norm(c, axis=1) < REJOIN_M) & (np.linalg.norm(c_dot, axis=1) < REJOIN_MPS)
        c[rejoined], c_dot[rejoined] = 0.0, 0.0
    return out_p, out_v, out_a, fallbacks


def _obstacle_rows(p, v, obstacles: Spheres, cones: np.ndarray, cone: CollisionCone, escape_mps2: float):
    """The cone rows of horizontal references (n×2 positions and velocities) against every
    obstacle's vertical cylinder, aircraft-major (n·M bodies)."""
    n, m = len(p), len(obstacles)
    offsets, velocities = np.zeros((n, m, 3)), np.zeros((n, m, 3))
    offsets[:, :, :2] = p[:, None, :] - obstacles.centres_m[None, :, :2]
    velocities[:, :, :2] = v[:, None, :]
    return cone.rows(offsets.reshape(-1, 3), velocities.reshape(-1, 3), np.tile(cones, n), np.ones(n * m), escape_mps2)


def _near_obstacles(p, v, obstacles: Spheres, cones, cone, escape_mps2) -> np.ndarray:
    """The aircraft with an obstacle row in force."""
    if not len(obstacles):
        return np.zeros(0, dtype=int)
    active = _obstacle_rows(p, v, obstacles, cones, cone, escape_mps2).active.reshape(len(p), len(obstacles))
    return np.flatnonzero(active.any(axis=1))


def _avoiding(p, v, a_des, obstacles, cones, cone, escape_mps2, lo, hi, qp, relaxed) -> tuple[np.ndarray, bool]:
    """The horizontal acceleration nearest a_des in the box and outside every obstacle's cone, in the
    wind axes of the horizontal velocity (their lift-up axis is ẑ, held at 0); (a, whether the
    relaxed problem had to answer)."""
    axes = wind_axes(np.array([v[0], v[1], 0.0]))
    normals, bounds = _obstacle_rows(p[None], v[None], obstacles, cones, cone, escape_mps2).conditions()
    target = axes.T @ np.array([a_des[0], a_des[1], 0.0])
    x, _ = qp.solve(target, lo, hi, normals @ axes, bounds)
    failed = x is None
    if failed:
        x, _ = relaxed.solve(target, lo, hi, normals @ axes, bounds, 0)
    x = np.clip(np.zeros(3), lo, hi) if x is None else x
    return (axes @ x)[:2], failed


def _engagement(horizontal_m: np.ndarray, range_m: float, lookahead_steps: np.ndarray) -> np.ndarray:
    """engaged[i, k]: another horizontal reference within R_h of i's between t_k and t_{k + T_i}
    (continuous between samples), with the gaps shorter than 2 T_i between two engagements
    engaged too: an aircraft goes back to its desired altitude only when it can be there, at rest,
    before it must leave it again."""
    n, samples = horizontal_m.shape[:2]
    close = np.zeros((n, samples), dtype=bool)
    for i, j in zip(*np.triu_indices(n, 1)):
        offsets = horizontal_m[i] - horizontal_m[j]
        near = segment_minimum(offsets[:-1], offsets[1:]) < range_m
        both = np.zeros(samples, dtype=bool)
        both[:-1] |= near
        both[1:] |= near
        close[i] |= both
        close[j] |= both
    counts = np.concatenate((np.zeros((n, 1)), np.cumsum(close, axis=1)), axis=1)
    k = np.arange(samples)
    engaged = np.empty((n, samples), dtype=bool)
    for i in range(n):
        engaged[i] = counts[i, np.minimum(k + lookahead_steps[i] + 1, samples)] > counts[i, k]
        _join_short_gaps(engaged[i], 2 * lookahead_steps[i])
    return engaged


def _join_short_gaps(engaged: np.ndarray, shortest: int) -> None:
    """Set, in place, every run of False shorter than `shortest` between two runs of True."""
    on = np.flatnonzero(engaged)
    if len(on) < 2:
        return
    for start, end in zip(on[:-1], on[1:]):
        if 1 < end - start <= shortest:
            engaged[start:end] = True


def _vertical_plan(desired: DesiredTracks, feedforward: np.ndarray, layers: np.ndarray, engaged: np.ndarray, step_s: float,
                   s: LayerSettings):
    """(z, ż, z̈) of the references (N×(K+1) each): the law towards the layer while engaged, towards
    the desired altitude otherwise, on the correction c_z = z_ref − z_d."""
    n, steps = desired.positions_m.shape[0], desired.steps
    z_d, w_d, a_ff = desired.positions_m[:, :, 2], desired.velocities_mps[:, :, 2], feedforward[:, :, 2]
    c, c_dot = np.zeros(n), np.zeros(n)
    out_z, out_w, out_a = (np.empty((n, steps + 1)) for _ in range(3))
    for k in range(steps + 1):
        z, w = z_d[:, k] + c, w_d[:, k] + c_dot
        on = engaged[:, k]
        error = np.where(on, z - layers, c)
        rate = np.where(on, w, c_dot)
        a = vertical_acceleration(s, error, rate, np.where(on, 0.0, a_ff[:, k]), step_s)
        resting = ~on & (c == 0.0) & (c_dot == 0.0) & (a_ff[:, k] >= -s.descent_mps2) & (a_ff[:, k] <= s.climb_mps2)
        a[resting] = a_ff[resting, k]
        out_z[:, k], out_w[:, k], out_a[:, k] = z, w, a
        c = c + c_dot * step_s + 0.5 * (a - a_ff[:, k]) * step_s ** 2 + (z_d[:, k] + w_d[:, k] * step_s + 0.5 * a_ff[:, k] * step_s ** 2
                                                                          - z_d[:, k + 1])
        c_dot = c_dot + (a - a_ff[:, k]) * step_s
        rejoined = ~engaged[:, min(k + 1, steps)] & (np.abs(c) < REJOIN_M) & (np.abs(c_dot) < REJOIN_MPS)
        c[rejoined], c_dot[rejoined] = 0.0, 0.0
    return out_z, out_w, out_a


@dataclass
class LayerStatus(FilterStatus):
    """`FilterStatus` with the layer's own counts: steps engaged, and steps whose reference
    acceleration left the usable envelope f·P of the aircraft's state (outside the envelope)."""

    engaged_steps: int = 0
    envelope_exits: int = 0


class LayeredReferenceCorrection:
    """One aircraft's part of a `LayerPlan`: `correct_for` returns its committed reference at t_k
    (the desired sample itself where the plan is the desired trajectory), whatever the neighbours
    are heard to do; `status` counts steps, pass-throughs, the plan's obstacle fallbacks, steps
    engaged and envelope exits, and keeps the smallest separation margin of the step (m)."""

    def __init__(self, plan: LayerPlan, index: int, reference_fraction: float):
        self.plan, self.index = plan, index
        self.reference_fraction = reference_fraction
        self.status = LayerStatus(fallbacks=int(plan.fallbacks[index]))
        self._next_step = 0

    def correct_for(self, own: OwnState, desired, neighbours, obstacles, neighbour_shares=None, desired_next=None) -> CorrectedReference:
        """The reference of the next step (the aircraft decides every step in turn, from step 0); the
        neighbours and obstacles are the common call's and not read."""
        reference = self.at_step(self._next_step, desired, own.envelope)
        self._next_step += 1
        return reference

    def at_step(self, k: int, desired, envelope) -> CorrectedReference:
        plan, i = self.plan, self.index
        if not 0 <= k < plan.positions_m.shape[1]:
            raise ValueError(f"step {k}: the plan covers steps 0..{plan.positions_m.shape[1] - 1} (the scenario's duration)")
        if not np.array_equal(np.asarray(desired.position_m, float), plan.desired.positions_m[i, k]):
            raise ValueError(f"step {k}: the desired position {desired.position_m} is not the one the plan was made from "
                             f"({plan.desired.positions_m[i, k]}): the plan belongs to another scenario or step")
        self.status.steps += 1
        self.status.engaged_steps += bool(plan.engaged[i, k])
        self.status.barrier = float(plan.separation_m[i, k])
        p, v, a = plan.positions_m[i, k], plan.velocities_mps[i, k], plan.accelerations_mps2[i, k]
        if envelope is not None and not envelope.scaled(self.reference_fraction).contains(wind_axes(v).T @ a, 1e-9):
            self.status.envelope_exits += 1
        if np.array_equal(p, plan.desired.positions_m[i, k]) and np.array_equal(v, plan.desired.velocities_mps[i, k]):
            self.status.pass_throughs += 1
            self.status.last = PASS_THROUGH
            return CorrectedReference(np.asarray(desired.position_m, float), np.asarray(desired.velocity_mps, float),
                                      np.asarray(desired.acceleration_mps2, float), False)
        self.status.last = "engaged" if plan.engaged[i, k] else "returning"
        return CorrectedReference(p, v, a, True)
