"""Safety of the collision-cone filter inside its stated envelope, property-tested at filter level.

Random traffic: 4-8 aircraft of paper 001's point mass (200 kg, 6 kN, S·C_D = 0.05 m², 6 g, 80°)
at 150-250 m/s on straight desired lines in 3-D, built as a chain of designed encounters (a new
aircraft meets an earlier one at a chosen time, crossing at any angle in 3-D, head-on or
overtaking, on a course that misses it by at most 3 m) and up to two obstacles (radius 10-25 m)
on aircraft's paths, up to 20 m off them. Every aircraft runs `ConeReferenceCorrection` on its
neighbours' corrected references (shared exactly, share ½) and the obstacles; it flies its
reference perfectly, or (half the cases) as a double integrator under paper 001's disturbance
(sinusoids of 0.9, 1.2, 1.5 m/s²) tracking it with a PD loop inside its whole envelope.

The stated envelope (`cone_correction` and `collision_cone` docstrings) is checked on the desired
trajectories before anything flies (`inside_the_envelope`), never on the outcome:
- encounters: per aircraft, the bodies its desired line comes within r_c + h_sep + D_i + D_k of
  (h_sep = κ A τ_on/(s γ), D the deviation each aircraft's own encounters may cause, 1.5 s r_c
  per encounter; every other body keeps h ≥ h_sep, so its row admits a = 0 with that margin);
- every encounter starts outside its activation region (its closest approach T > τ_on + 1 s);
- one encounter at a time: an aircraft's encounters have disjoint windows [T − τ_on − 1, T + 1];
- closing speeds of those encounters ≥ v_slow = √(r_c κ A/(p/2 − 1));
- sampling dt = 0.05 s: b = 0.5 m ≥ ½ A_rel dt² (A_rel ≤ 2 × 58 m/s²); lag allowance e = 2 m,
  and the PD tracker keeps every aircraft within it (asserted: it is the tracker's part).
Inside it: zero violations of r̲_ij = 9 m and r̲_ik at any time (the continuous distance between
samples, bounded below by the linear closest approach minus ½ ‖Δa‖ dt²), and no QP without a
solution (no fallback), in every case.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from hypothesis import HealthCheck, assume, event, given, note, settings
from hypothesis import strategies as st

from collision_avoidance import Spheres
from collision_avoidance.cone_correction import ConeReferenceCorrection, MovingSpheres, SafetyEnvelope
from collision_avoidance.envelope import AccelerationEnvelope, wind_axes

DT_S = 0.05
RADIUS_M = 1.5
EPS_MIN = 3.0
PAIR_MINIMUM_M = EPS_MIN * 2 * RADIUS_M  # r̲_ij = 9 m
LAG_M = 2.0
SAFETY = SafetyEnvelope(EPS_MIN, EPS_MIN, lag_allowance_m=LAG_M, min_airspeed_mps=60.0, max_airspeed_mps=300.0)
TRACKING_PER_S = 2.0  # PD tracker: critically damped at 2 rad/s
DISTURBANCE_MPS2 = 0.3 * np.array([3.0, 4.0, 5.0])
"""Paper 001's sinusoids (3, 4, 5 m/s²) scaled to what the tracker's reserve can reject: at 150 m/s
the aircraft brakes at D/m = 3.4 m/s² at most, of which the reference may use f = 80 %."""
DISTURBANCE_RADPS = np.array([0.3, 0.4, 0.5])
SLOTS_S = ((5.5, 7.0), (15.0, 16.5))
"""Encounter times of pairs: each aircraft meets at most one other in each slot."""
OBSTACLE_SLOT_S = (19.0, 20.0)
"""Obstacles come later, on aircraft free in the second slot: their τ_on reaches 8 s."""
END_S = 22.0


@dataclass(frozen=True)
class Desired:
    position_m: np.ndarray
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray


@dataclass(frozen=True)
class Traffic:
    starts_m: np.ndarray  # n×3, positions at t = 0 of the desired straight lines
    velocities_mps: np.ndarray  # n×3
    obstacles: Spheres
    lagged: bool
    phases_rad: np.ndarray  # n: the disturbance's phase per aircraft


def envelope_at(velocity_mps) -> AccelerationEnvelope:
    speed = float(np.linalg.norm(velocity_mps))
    return AccelerationEnvelope.point_mass(200.0, 0.5 * 1.225 * speed ** 2 * 0.05, 6000.0, 6.0, math.radians(80.0),
                                           math.asin(max(-1.0, min(1.0, velocity_mps[2] / speed))))


# --- traffic ---------------------------------------------------------------------------------------

def direction(azimuth: float, elevation: float) -> np.ndarray:
    return np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth), math.sin(elevation)])


@st.composite
def traffic(draw) -> Traffic:
    n = draw(st.integers(4, 8))
    speeds = [draw(st.floats(150.0, 250.0))]
    headings = [direction(draw(st.floats(0.0, 2 * math.pi)), draw(st.floats(-0.2, 0.2)))]
    starts = [np.zeros(3)]
    busy = [set()]  # the slots each aircraft already meets someone in
    for k in range(1, n):
        partner = draw(st.integers(0, k - 1))
        free = [s for s in range(len(SLOTS_S)) if s not in busy[partner]]
        slot = draw(st.sampled_from(free)) if free else None
        kind = draw(st.sampled_from(["crossing", "head-on", "overtaking"]))
        base = headings[partner]
        if kind == "head-on":
            heading = -base
            speed = draw(st.floats(150.0, 250.0))
        elif kind == "overtaking":  # on the same line, 30-100 m/s faster or slower
            heading = base
            faster = speeds[partner] + draw(st.floats(30.0, 100.0))
            slower = speeds[partner] - draw(st.floats(30.0, 100.0))
            speed = faster if faster <= 250.0 and (slower < 150.0 or draw(st.booleans())) else slower
            assume(150.0 <= speed <= 250.0)
        else:
            heading = direction(draw(st.floats(0.0, 2 * math.pi)), draw(st.floats(-0.2, 0.2)))
            speed = draw(st.floats(150.0, 250.0))
        if slot is None:  # no free slot with this partner: an aircraft of its own, far from the others
            meet_s, miss = 12.0, np.array([0.0, 0.0, 3000.0 + 1000.0 * k])
        else:
            meet_s = draw(st.floats(*SLOTS_S[slot]))
            miss = np.array(draw(st.tuples(*[st.floats(-3.0, 3.0)] * 3)))
            busy[partner].add(slot)
        meeting = starts[partner] + speeds[partner] * base * meet_s + miss
        starts.append(meeting - speed * heading * meet_s)
        speeds.append(speed)
        headings.append(heading)
        busy.append({slot} if slot is not None else set())
    velocities = np.array([s * h for s, h in zip(speeds, headings)])
    centres, radii = [], []
    free = [i for i in range(n) if 1 not in busy[i]]
    for _ in range(min(len(free), draw(st.sampled_from([1, 2, 0])))):
        target = draw(st.sampled_from(free))
        free.remove(target)
        at_s = draw(st.floats(*OBSTACLE_SLOT_S))
        centres.append(starts[target] + velocities[target] * at_s + np.array(draw(st.tuples(*[st.floats(-20.0, 20.0)] * 3))))
        radii.append(draw(st.floats(10.0, 25.0)))
    obstacles = Spheres(np.array(centres).reshape(-1, 3), np.array(radii))
    return Traffic(np.array(starts), velocities, obstacles, draw(st.booleans()),
                   np.array(draw(st.lists(st.floats(0.0, 2 * math.pi), min_size=n, max_size=n))))


# --- the stated envelope, on the desired trajectories ----------------------------------------------

@dataclass(frozen=True)
class Encounter:
    body: str
    time_s: float  # of the desired lines' closest approach
    miss_m: float
    cone_radius_m: float
    share: float
    activation_s: float
    separation_m: float  # h_sep
    closing_mps: float
    escape_mps2: float


def encounters_of(i: int, t: Traffic, correction: ConeReferenceCorrection) -> list[Encounter]:
    settings_ = correction.barrier.settings
    usable = correction.usable_envelope(envelope_at(t.velocities_mps[i]), t.velocities_mps[i])
    out = []
    bodies = [(f"aircraft {j}", t.starts_m[j], t.velocities_mps[j], RADIUS_M, 0.5, usable.escape_mps2(), True)
              for j in range(len(t.starts_m)) if j != i]
    bodies += [(f"obstacle {k}", c, np.zeros(3), r, 1.0, usable.escape_mps2(across_only=True), False)
               for k, (c, r) in enumerate(zip(t.obstacles.centres_m, t.obstacles.radii_m))]
    for name, start, velocity, radius, share, escape, is_pair in bodies:
        offset, relative = t.starts_m[i] - start, t.velocities_mps[i] - velocity
        speed_sq = float(relative @ relative)
        time_s = max(0.0, -float(offset @ relative) / speed_sq) if speed_sq > 0.0 else 0.0
        radii = SAFETY.cone_radii_m(RADIUS_M, [radius] if is_pair else [], [] if is_pair else [radius])
        activation_s = float(correction.barrier.activation_time_s(radii[0], share, escape))
        separation = settings_.demand_fraction * escape * activation_s / (share * settings_.keep_rate_per_s)
        out.append(Encounter(name, time_s, float(np.linalg.norm(offset + time_s * relative)), float(radii[0]), share,
                             activation_s, separation, float(np.linalg.norm(relative)), escape))
    return out


def inside_the_envelope(t: Traffic) -> bool:
    correction = new_filter(len(t.starts_m), len(t.obstacles))
    n = len(t.starts_m)
    table = [encounters_of(i, t, correction) for i in range(n)]
    deviation = np.zeros(n)
    for _ in range(2 * n):  # the fixed point of "conflicts cause deviations, deviations make conflicts"
        conflicts = [[e for e in row if e.miss_m < e.cone_radius_m + e.separation_m + deviation[i]
                      + (deviation[int(e.body.split()[1])] if e.body.startswith("aircraft") else 0.0)]
                     for i, row in enumerate(table)]
        updated = np.array([max([1.5 * e.share * e.cone_radius_m for e in c], default=0.0) for c in conflicts])
        if np.array_equal(updated, deviation):
            break
        deviation = updated
    settings_ = correction.barrier.settings
    for row in conflicts:
        for e in row:
            slowest = math.sqrt(e.cone_radius_m * settings_.demand_fraction * e.escape_mps2
                                / (settings_.recovery_exponent / 2 - 1))
            if e.time_s - e.activation_s - 1.0 <= 0.0 or e.closing_mps < slowest:
                return False
        windows = sorted((e.time_s - e.activation_s - 1.0, e.time_s + 1.0) for e in row)
        if any(later[0] < earlier[1] for earlier, later in zip(windows, windows[1:])):
            return False
    return True


def new_filter(n: int, obstacles: int) -> ConeReferenceCorrection:
    return ConeReferenceCorrection(RADIUS_M, SAFETY, DT_S, max_rows=n - 1 + obstacles)


# --- flight ----------------------------------------------------------------------------------------

@dataclass
class Outcome:
    pair_margin_m: float = np.inf  # smallest d_ij − r̲_ij over the flight, between samples too
    obstacle_margin_m: float = np.inf
    fallbacks: int = 0
    solves: int = 0
    lag_m: float = 0.0


def closest_between_samples(offsets, relative_velocities, relative_accelerations) -> np.ndarray:
    """A lower bound of min over t ∈ [0, dt] of ‖Δp + Δv t + ½ Δa t²‖: the linear motion's minimum
    minus ½ ‖Δa‖ dt²."""
    speed_sq = np.einsum("ij,ij->i", relative_velocities, relative_velocities)
    t = np.clip(-np.einsum("ij,ij->i", offsets, relative_velocities) / np.maximum(speed_sq, 1e-300), 0.0, DT_S)
    linear = np.linalg.norm(offsets + t[:, None] * relative_velocities, axis=1)
    return linear - 0.5 * np.linalg.norm(relative_accelerations, axis=1) * DT_S ** 2


def tracking_acceleration(reference, position, velocity, disturbance) -> np.ndarray:
    """PD tracking of the reference, inside the aircraft's whole envelope (its box in wind axes),
    plus the disturbance the reference does not know of."""
    k = TRACKING_PER_S
    command = reference.acceleration_mps2 + 2 * k * (reference.velocity_mps - velocity) + k * k * (reference.position_m - position)
    axes = wind_axes(velocity)
    lo, hi = envelope_at(velocity).box()
    return axes @ np.clip(axes.T @ command, lo, hi) + disturbance


def fly(t: Traffic) -> Outcome:
    n = len(t.starts_m)
    filters = [new_filter(n, len(t.obstacles)) for _ in range(n)]
    outcome = Outcome()
    references = [Desired(t.starts_m[i].copy(), t.velocities_mps[i].copy(), np.zeros(3)) for i in range(n)]
    positions, velocities = t.starts_m.copy(), t.velocities_mps.copy()
    pairs = np.array(list(itertools.combinations(range(n), 2)))
    obstacle_minimum = EPS_MIN * (RADIUS_M + t.obstacles.radii_m)
    for k in range(int(END_S / DT_S)):
        time_s = k * DT_S
        shared_p = np.array([r.position_m for r in references])  # the references at t_k, shared exactly
        shared_v = np.array([r.velocity_mps for r in references])
        references = []
        for i, correction in enumerate(filters):
            others = np.arange(n) != i
            desired = Desired(t.starts_m[i] + t.velocities_mps[i] * time_s, t.velocities_mps[i].copy(), np.zeros(3))
            out = correction.correct(desired, envelope_at(shared_v[i]), MovingSpheres(shared_p[others], shared_v[others],
                                                                                       np.full(n - 1, RADIUS_M)),
                                     t.obstacles)
            references.append(out)
        if t.lagged:
            disturbance = DISTURBANCE_MPS2 * np.sin(DISTURBANCE_RADPS * time_s + t.phases_rad[:, None])
            accelerations = np.array([tracking_acceleration(r, p, v, d)
                                      for r, p, v, d in zip(references, positions, velocities, disturbance)])
        else:
            positions = np.array([r.position_m for r in references])
            velocities = np.array([r.velocity_mps for r in references])
            accelerations = np.array([r.acceleration_mps2 for r in references])
        outcome.lag_m = max(outcome.lag_m, float(np.max(np.linalg.norm(positions - [r.position_m for r in references], axis=1))))
        i, j = pairs.T
        outcome.pair_margin_m = min(outcome.pair_margin_m, float(np.min(closest_between_samples(
            positions[i] - positions[j], velocities[i] - velocities[j], accelerations[i] - accelerations[j]))) - PAIR_MINIMUM_M)
        for centre, minimum in zip(t.obstacles.centres_m, obstacle_minimum):
            outcome.obstacle_margin_m = min(outcome.obstacle_margin_m, float(np.min(closest_between_samples(
                positions - centre, velocities, accelerations))) - minimum)
        positions = positions + velocities * DT_S + 0.5 * accelerations * DT_S ** 2
        velocities = velocities + accelerations * DT_S
        references = [Desired(r.position_m + r.velocity_mps * DT_S + 0.5 * r.acceleration_mps2 * DT_S ** 2,
                              r.velocity_mps + r.acceleration_mps2 * DT_S, r.acceleration_mps2) for r in references]
    outcome.fallbacks = sum(f.status.fallbacks for f in filters)
    outcome.solves = sum(f.status.solves for f in filters)
    return outcome


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(traffic())
def test_inside_the_stated_envelope_no_pair_or_obstacle_comes_within_its_minimum_and_no_qp_fails(t):
    assume(inside_the_envelope(t))
    outcome = fly(t)
    note(f"{outcome}")
    event(f"{len(t.starts_m)} aircraft, {len(t.obstacles)} obstacles, {'lagged' if t.lagged else 'perfect'} tracking")
    assert outcome.solves > 0  # the filter had something to do
    assert outcome.lag_m <= LAG_M  # the tracker's part of the envelope
    assert outcome.fallbacks == 0
    assert outcome.pair_margin_m >= 0.0
    assert outcome.obstacle_margin_m >= 0.0
