"""Algorithm 1 at the acceleration level (`ConeReferenceCorrection`): the desired trajectory to the
bit with nothing near, the reference a double integrator of a_ref inside the envelope, airspeed
limits, the return and rejoin; the one-row QP against closed forms (the half-space projection,
and the box-and-row projection by its KKT multiplier); the counted fallback where the stated
envelope is left; and the audit's filter-only obstacle check of paper 001 (perfect tracking),
where the APF-CBF filter has infeasible steps and this one none."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import assume, event, example, given, settings
from hypothesis import strategies as st

from collision_avoidance import (BarrierSettings, ReferenceLimits, ReferenceCorrection, SafetyFilter, SafetyMargins,
                                 Spheres, closed_form_single_row)
from collision_avoidance.collision_cone import ConeSettings, closest_approach
from collision_avoidance.safety_qp import PASS_THROUGH, REFERENCE_FEASIBLE
from collision_avoidance.cone_correction import (AccelerationQP, ConeReferenceCorrection, MovingSpheres, ReturnGains,
                                                 SafetyEnvelope)
from collision_avoidance.envelope import AccelerationEnvelope, wind_axes

DT_S = 0.02
RADIUS_M = 1.5
SAFETY = SafetyEnvelope(pair_eps_min=3.0, obstacle_eps_min=3.0, min_airspeed_mps=60.0, max_airspeed_mps=300.0)
ROW_TOLERANCE_MPS2 = 1e-6  # OSQP's eps 1e-8 on accelerations of tens of m/s², after polishing
NOWHERE = MovingSpheres.none()


@dataclass(frozen=True)
class Sample:
    position_m: np.ndarray
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray


def paper001_envelope(velocity_mps, mass_kg: float = 200.0) -> AccelerationEnvelope:
    """ros_ws/config/paper001_formation.yaml's point mass at the reference velocity: S·C_D = 0.05 m²,
    T_max = 6 kN, n_max = 6, φ_max = 80°."""
    speed = float(np.linalg.norm(velocity_mps))
    drag_n = 0.5 * 1.225 * speed ** 2 * 0.05
    return AccelerationEnvelope.point_mass(mass_kg, drag_n, 6000.0, 6.0, math.radians(80.0),
                                           math.asin(max(-1.0, min(1.0, velocity_mps[2] / speed))))


def line(start_m, velocity_mps):
    start, velocity = np.asarray(start_m, float), np.asarray(velocity_mps, float)
    return lambda t: Sample(start + velocity * t, velocity.copy(), np.zeros(3))


def cone_filter(max_rows: int = 4, barrier=None, gains: ReturnGains = ReturnGains()) -> ConeReferenceCorrection:
    return ConeReferenceCorrection(RADIUS_M, SAFETY, DT_S, max_rows, barrier=barrier, gains=gains)


def fly(correction: ConeReferenceCorrection, desired, obstacles: Spheres, steps: int):
    """Perfect tracking: the aircraft is its reference. Returns the outputs and the envelopes used."""
    outputs, envelopes = [], []
    for k in range(steps):
        sample = desired(k * DT_S)
        velocity = sample.velocity_mps if not outputs or not outputs[-1].corrected else \
            outputs[-1].velocity_mps + DT_S * outputs[-1].acceleration_mps2
        envelopes.append(paper001_envelope(velocity))
        outputs.append(correction.correct(sample, envelopes[-1], NOWHERE, obstacles))
    return outputs, envelopes


# --- nothing near ---------------------------------------------------------------------------------

vectors = st.tuples(*[st.floats(-300.0, 300.0)] * 3).map(np.array)
accelerations = st.tuples(st.floats(0.0, 4.0), st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)).map(np.array)


@settings(max_examples=60)
@given(st.lists(accelerations, min_size=1, max_size=15),
       st.tuples(st.floats(-20.0, 20.0), st.floats(-20.0, 20.0), st.floats(-5.0, 5.0)).map(np.array),
       st.floats(0.0, 2 * math.pi))
@example([np.array([0.0, 0.0, 2.0])], np.array([-5.0, 0.0, -5.0]), 0.0)
def test_with_nothing_near_a_flyable_desired_trajectory_is_the_reference_to_the_bit(segments, velocity, bearing):
    """Bodies outside every activation region (receding, or beyond τ_on and R_near) and a desired
    trajectory the reference can fly (a double integrator at 100-140 m/s, climbing or descending at
    most 5 m/s at the start, whose acceleration, 0-4 m/s² along and ±2 m/s² across in the wind axes
    of each segment's start, changing every 0.2 s, lies inside f·P): Algorithm 1's first branch at
    every step. (With up to 20 m/s of descent, or the accelerations drawn as world-frame vectors,
    the trajectory left the envelope: descending at 10° at 106 m/s even a constant speed needs more
    deceleration than drag gives, and the filter rightly corrected it.)"""
    correction = cone_filter()
    p_d, v_d = np.zeros(3), np.array([120.0, 0.0, 0.0]) + velocity
    samples = []
    for a_wind in segments:
        a_d = wind_axes(v_d) @ a_wind
        for _ in range(10):
            samples.append(Sample(p_d, v_d, a_d))
            p_d, v_d = p_d + v_d * DT_S + 0.5 * DT_S ** 2 * a_d, v_d + a_d * DT_S
    samples.append(Sample(p_d, v_d, segments[-1]))
    for sample, following in zip(samples, samples[1:]):
        direction = sample.velocity_mps / np.linalg.norm(sample.velocity_mps)
        behind = sample.position_m - 50.0 * direction + 5.0 * np.array([0.0, math.cos(bearing), math.sin(bearing)])
        neighbours = MovingSpheres([behind], [0.5 * sample.velocity_mps], [RADIUS_M])  # slower, behind: receding
        out = correction.correct(sample, paper001_envelope(sample.velocity_mps), neighbours,
                                 Spheres([sample.position_m + 1e5 * direction], [15.0]), desired_next=following)
        assert out.corrected is False and correction.status.last == "pass-through"
        for got, want in ((out.position_m, sample.position_m), (out.velocity_mps, sample.velocity_mps),
                          (out.acceleration_mps2, sample.acceleration_mps2)):
            np.testing.assert_array_equal(got, want)
    assert correction.status.solves == 0 and correction.status.pass_throughs == len(samples) - 1


def test_a_desired_trajectory_that_jumps_is_followed_as_a_double_integrator():
    """A step of the desired velocity (a formation change's exponential at its switch: 25 m/s
    across at once) is not passed on: the reference turns onto it inside f·P and rejoins it."""
    correction = cone_filter()
    switch = 50
    def desired(k):
        t, lateral = k * DT_S, max(0, k - switch) * DT_S
        return Sample(np.array([200.0 * t, 100.0 * (1.0 - math.exp(-lateral / 4.0)), 0.0]),
                      np.array([200.0, 25.0 * math.exp(-lateral / 4.0) * (k >= switch), 0.0]),
                      np.array([0.0, -6.25 * math.exp(-lateral / 4.0) * (k >= switch), 0.0]))
    outputs = [correction.correct(desired(k), paper001_envelope(desired(k).velocity_mps), NOWHERE, Spheres.none(),
                                  desired_next=desired(k + 1)) for k in range(3000)]
    assert not any(out.corrected for out in outputs[:switch - 1])
    for before, out in zip(outputs, outputs[1:]):  # to rounding; within rejoin_mps on the step it rejoins
        tolerance = 1e-9 if out.corrected or not before.corrected else ReturnGains().rejoin_mps
        np.testing.assert_allclose(out.velocity_mps, before.velocity_mps + DT_S * before.acceleration_mps2, rtol=0.0, atol=tolerance)
        usable = correction.usable_envelope(paper001_envelope(before.velocity_mps), before.velocity_mps)
        assert usable.contains(wind_axes(before.velocity_mps).T @ before.acceleration_mps2, ROW_TOLERANCE_MPS2)
    assert outputs[switch].corrected and not outputs[-1].corrected  # it rejoined


# --- near an obstacle -----------------------------------------------------------------------------

OBSTACLE = Spheres([[3000.0, 0.0, 20.0]], [15.0])  # 20 m above the path: r̲ = 49.5 m
PASS_STEPS = 3500


@pytest.fixture(scope="module")
def obstacle_pass():
    correction = cone_filter()
    desired = line([0.0, 0.0, 0.0], [200.0, 0.0, 0.0])
    outputs, envelopes = fly(correction, desired, OBSTACLE, PASS_STEPS)
    return correction, desired, outputs, envelopes


def test_the_corrected_reference_is_a_double_integrator_of_a_ref(obstacle_pass):
    correction, desired, outputs, _ = obstacle_pass
    corrected = [k for k, out in enumerate(outputs) if out.corrected]
    assert corrected and corrected == list(range(corrected[0], corrected[-1] + 1))
    first = corrected[0]
    np.testing.assert_allclose(outputs[first].position_m, desired(first * DT_S).position_m, rtol=0.0, atol=1e-9)  # leaves p_d from p_d
    np.testing.assert_allclose(outputs[first].velocity_mps, desired(first * DT_S).velocity_mps, rtol=0.0, atol=1e-9)
    for k in corrected[1:]:  # to rounding: the filter holds c = p_ref − p_d, p_d(t) is evaluated afresh
        before = outputs[k - 1]
        np.testing.assert_allclose(outputs[k].velocity_mps, before.velocity_mps + DT_S * before.acceleration_mps2,
                                   rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(outputs[k].position_m, before.position_m + DT_S * before.velocity_mps
                                   + 0.5 * DT_S ** 2 * before.acceleration_mps2, rtol=0.0, atol=1e-9)
    assert correction.status.fallbacks == 0 and correction.status.solves > 0


def test_once_the_barrier_stops_acting_the_return_law_predicts_the_reference(obstacle_pass):
    """What a neighbour does with the sender's last report (`predicted_correction`): from the last
    step on which the QP changed the acceleration, every later corrected reference to rounding, and within
    rejoin_m of p_d once it rejoined. A prediction that ignored the return law (the correction held,
    or extrapolated as a double integrator) is metres off within seconds, so this fails on it."""
    correction, desired, outputs, _ = obstacle_pass
    replay = cone_filter()
    acted = []
    for k in range(PASS_STEPS):
        out = replay.correct(desired(k * DT_S), paper001_envelope(outputs[k].velocity_mps), NOWHERE, OBSTACLE)
        acted.append(replay.status.last not in (PASS_THROUGH, REFERENCE_FEASIBLE))
    last_acting = max(k for k, a in enumerate(acted) if a)
    report = outputs[last_acting]
    d = desired(last_acting * DT_S)
    c, c_dot, c_ddot = report.position_m - d.position_m, report.velocity_mps - d.velocity_mps, report.acceleration_mps2
    worst_m, held_worst_m = 0.0, 0.0
    for k in range(last_acting, PASS_STEPS):
        predicted, _ = correction.predicted_correction(c, c_dot, c_ddot, k - last_acting)
        actual = outputs[k].position_m - desired(k * DT_S).position_m
        worst_m = max(worst_m, float(np.linalg.norm(predicted - actual)))
        held_worst_m = max(held_worst_m, float(np.linalg.norm(c - actual)))
    assert worst_m < ReturnGains().rejoin_m
    assert held_worst_m > 1.0  # the check has something to catch
    # the sender's side of it: no broadcast needed while the prediction holds, one once it is off by δ
    shared, steps, last = (c, c_dot, c_ddot), PASS_STEPS - 1 - last_acting, desired((PASS_STEPS - 1) * DT_S)
    c_now, c_dot_now = outputs[-1].position_m - last.position_m, outputs[-1].velocity_mps - last.velocity_mps
    assert not correction.departs_from(shared, steps, c_now, c_dot_now)
    assert correction.departs_from(shared, steps, c_now + [0.0, 0.0, 1.01 * SAFETY.share_tolerance_m], c_dot_now)
    assert correction.departs_from(shared, steps, c_now, c_dot_now + [1.01 * SAFETY.share_tolerance_mps, 0.0, 0.0])
    assert correction.departs_from(None, 0, c_now, c_dot_now)  # nothing shared yet


def test_a_ref_stays_in_the_usable_envelope_and_never_brakes_beyond_drag(obstacle_pass):
    correction, _, outputs, envelopes = obstacle_pass
    for out, envelope in zip(outputs, envelopes):
        if not out.corrected:
            continue
        usable = correction.usable_envelope(envelope, out.velocity_mps)
        x = wind_axes(out.velocity_mps).T @ out.acceleration_mps2
        assert usable.contains(x, ROW_TOLERANCE_MPS2)
        assert x[0] >= SAFETY.reference_fraction * envelope.along_min_mps2 - ROW_TOLERANCE_MPS2  # −f D/m at worst


def test_the_obstacle_is_cleared_and_the_reference_rejoins_the_desired_trajectory(obstacle_pass):
    _, desired, outputs, _ = obstacle_pass
    clearance = min(np.linalg.norm(out.position_m - OBSTACLE.centres_m[0]) for out in outputs)
    cone_radius = SAFETY.cone_radii_m(RADIUS_M, [], OBSTACLE.radii_m)[0]
    assert clearance >= cone_radius - 1e-6  # ≥ r̲ + b: the barrier holds on the reference
    last = max(k for k, out in enumerate(outputs) if out.corrected)
    assert last < PASS_STEPS - 1, "the reference never rejoined the desired trajectory"
    for k in range(last + 1, PASS_STEPS):
        assert outputs[k].corrected is False
        np.testing.assert_array_equal(outputs[k].position_m, desired(k * DT_S).position_m)
    # it rejoined from within rejoin_m, having returned (not jumped) to p_d
    would_be = outputs[last].position_m + DT_S * outputs[last].velocity_mps + 0.5 * DT_S ** 2 * outputs[last].acceleration_mps2
    assert np.linalg.norm(would_be - desired((last + 1) * DT_S).position_m) < ReturnGains().rejoin_m


@settings(max_examples=100)
@given(st.floats(0.0, 400.0), st.floats(-20.0, 20.0), st.floats(1.0, 40.0))
def test_airspeed_limits_close_the_along_track_bounds(speed_mps, along_min, along_max):
    envelope = AccelerationEnvelope(-abs(along_min) - 0.1, along_max, -9.8, 30.0, 20.0)
    usable = cone_filter().usable_envelope(envelope, [speed_mps, 0.0, 0.0])
    f, e = SAFETY.reference_fraction, SAFETY
    low = max(f * envelope.along_min_mps2, -e.airspeed_rate_per_s * (speed_mps - e.min_airspeed_mps))
    high = min(f * envelope.along_max_mps2, e.airspeed_rate_per_s * (e.max_airspeed_mps - speed_mps))
    assert usable.along_min_mps2 <= usable.along_max_mps2
    if low <= high:
        assert (usable.along_min_mps2, usable.along_max_mps2) == pytest.approx((low, high))
    if e.min_airspeed_mps <= speed_mps <= e.max_airspeed_mps:
        assert usable.along_min_mps2 <= 0.0 <= usable.along_max_mps2  # holding the speed stays possible
    elif speed_mps < e.min_airspeed_mps:
        assert usable.along_min_mps2 > 0.0 or usable.along_min_mps2 == usable.along_max_mps2
    np.testing.assert_allclose(usable.box()[0][1:], f * envelope.box()[0][1:])


# --- the one-row QP against closed forms ---------------------------------------------------------

unit_vectors = st.tuples(st.floats(0.0, 2 * math.pi), st.floats(-1.0, 1.0)).map(
    lambda a: np.array([math.sqrt(1 - a[1] ** 2) * math.cos(a[0]), math.sqrt(1 - a[1] ** 2) * math.sin(a[0]), a[1]]))


def box_and_row_projection(x_des, lo, hi, normal, bound) -> np.ndarray:
    """argmin ‖x − x_des‖² s.t. lo ≤ x ≤ hi, n·x ≥ b by its KKT conditions: x(λ) = clip(x_des + λ n,
    lo, hi) with λ ≥ 0 the root of the non-decreasing n·x(λ) = b (bisection), λ = 0 if x(0) meets it."""
    def x_of(lam):
        return np.clip(x_des + lam * normal, lo, hi)

    if normal @ x_of(0.0) >= bound:
        return x_of(0.0)
    low, high = 0.0, 1.0
    while normal @ x_of(high) < bound:
        high *= 2.0
    for _ in range(200):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if normal @ x_of(middle) < bound else (low, middle)
    return x_of(high)


@settings(max_examples=200)
@given(st.tuples(*[st.floats(-40.0, 40.0)] * 3).map(np.array), unit_vectors, st.floats(0.0, 0.95),
       st.tuples(*[st.floats(1.0, 30.0)] * 6))
def test_the_qp_with_the_box_and_one_row_is_the_kkt_projection(x_des, normal, reach, sides):
    """Also where the row is parallel to a box face with its bound at 0 (reach = 0, n = ±e_k)."""
    lo, hi = -np.array(sides[:3]), np.array(sides[3:])
    support = float(np.where(normal > 0.0, normal * hi, normal * lo).sum())  # max of n·x over the box
    bound = reach * support  # a row the box meets with room to spare (at reach = 1 only a corner would)
    x, outcome = AccelerationQP(4).solve(x_des, lo, hi, normal[None, :], np.array([bound]))
    assert outcome in ("solved", "reference feasible")
    np.testing.assert_allclose(x, box_and_row_projection(x_des, lo, hi, normal, bound), atol=1e-6)


@settings(max_examples=150, deadline=None)
@given(unit_vectors, st.floats(0.2, 2.5), st.floats(0.0, 40.0), st.floats(0.5, 1.0), vectors)
def test_the_filter_with_one_neighbour_is_the_half_space_projection_of_a_des(across, tau_s, miss_m, share, a_d):
    """A generous envelope (no bank wedge, ±1000 m/s², no airspeed limits) leaves the row alone: a_ref is the
    projection of a_des = a_d (on the desired trajectory) onto the row's half-space, with q̂ and the
    bound from the module's formulas."""
    v = np.array([200.0, 0.0, 0.0])
    neighbour_v = np.array([-150.0, 20.0, 5.0])
    relative = v - neighbour_v
    side = across - (across @ relative) / (relative @ relative) * relative
    assume(np.linalg.norm(side) >= 1e-3)  # `across` along the relative velocity has no side to miss on
    miss_vector = miss_m * side / np.linalg.norm(side)
    neighbour_p = -(miss_vector - tau_s * relative)  # p_i = 0: p = q − τ v
    envelope = AccelerationEnvelope(-1000.0, 1000.0, -1000.0, 1000.0, 1000.0)
    correction = ConeReferenceCorrection(RADIUS_M, SafetyEnvelope(3.0, 3.0), DT_S, 4)  # no airspeed limits either
    neighbours = MovingSpheres([neighbour_p], [neighbour_v], [RADIUS_M])
    out = correction.correct(Sample(np.zeros(3), v, a_d), envelope, neighbours, Spheres.none(), [share])
    cone_radius = SAFETY.cone_radii_m(RADIUS_M, [RADIUS_M], [])[0]
    usable = correction.usable_envelope(envelope, v)  # f·1000 m/s², along-track down to −‖v‖ (v_min = 0, γ_V = 1/s)
    s = ConeSettings()
    tau_on = math.sqrt(s.recovery_exponent * share * cone_radius / (s.demand_fraction * usable.escape_mps2()))
    if tau_s > tau_on and np.linalg.norm(neighbour_p) > s.near_range_factor * cone_radius:
        event("row not active")
        return  # the test of nothing near covers it
    h = miss_m - cone_radius
    bound = -share * s.keep_rate_per_s * h / tau_s if h >= 0.0 else \
        min(share * s.recovery_exponent * -h / tau_s ** 2, s.demand_cap * usable.escape_mps2())
    _, _, normal = closest_approach(-neighbour_p[None, :], relative[None, :])
    expected = closed_form_single_row(a_d, normal[0], bound)
    binds = not usable.contains(wind_axes(v).T @ expected)
    event("the envelope binds" if binds else "compared with the closed form")
    if not binds:
        np.testing.assert_allclose(out.acceleration_mps2, expected, atol=1e-6)
    assert correction.status.fallbacks == 0


# --- leaving the stated envelope: the counted fallback ---------------------------------------------

def test_a_gate_narrower_than_two_cones_has_no_solution_and_the_fallback_is_counted():
    """Two obstacles either side of the path, 60 m apart at 1.2 km: both rows recover in opposite
    directions (outside "one encounter at a time"); the QP has no solution, the relaxed QP flies
    the least violating acceleration, and the status says so."""
    correction = cone_filter()
    gate = Spheres([[1200.0, 30.0, 0.0], [1200.0, -30.0, 0.0]], [15.0, 15.0])
    out = correction.correct(Sample(np.zeros(3), np.array([200.0, 0.0, 0.0]), np.zeros(3)),
                             paper001_envelope([200.0, 0.0, 0.0]), NOWHERE, gate)
    assert correction.status.fallbacks == 1 and correction.status.solves == 1
    assert correction.status.last.startswith("fallback: relaxed")
    assert out.corrected is True
    usable = correction.usable_envelope(paper001_envelope([200.0, 0.0, 0.0]), [200.0, 0.0, 0.0])
    assert usable.contains(wind_axes([200.0, 0.0, 0.0]).T @ out.acceleration_mps2, ROW_TOLERANCE_MPS2)


def test_bad_input_is_a_clear_error_and_changes_nothing():
    correction = cone_filter(max_rows=1)
    sample = Sample(np.zeros(3), np.array([200.0, 0.0, 0.0]), np.zeros(3))
    envelope = paper001_envelope(sample.velocity_mps)
    with pytest.raises(ValueError, match="max_rows = 1"):
        correction.correct(sample, envelope, MovingSpheres([[500.0, 0, 0]], [[0.0, 0, 0]], [1.0]), Spheres([[9e3, 0, 0]], [1.0]))
    with pytest.raises(ValueError, match="desired velocity_mps"):
        correction.correct(Sample(np.zeros(3), np.array([np.nan, 0, 0]), np.zeros(3)), envelope, NOWHERE, Spheres.none())
    with pytest.raises(ValueError, match="neighbour_shares"):
        correction.correct(sample, envelope, MovingSpheres([[500.0, 0, 0]], [[0.0, 0, 0]], [1.0]), Spheres.none(), [0.0])
    assert correction.status.steps == 0
    with pytest.raises(ValueError, match="velocities of shape"):
        MovingSpheres([[0.0, 0, 0]], [[1.0, 2.0]], [1.0])
    with pytest.raises(ValueError, match="reference_fraction = 1.5"):
        SafetyEnvelope(3.0, 3.0, reference_fraction=1.5)
    with pytest.raises(ValueError, match="pair_eps_min = 1.0"):
        SafetyEnvelope(1.0, 3.0)


# --- (a) the audit's filter-only check of paper 001's obstacle ----------------------------------

PAPER001_OBSTACLE = Spheres([[6000.0, 50.0, 80.0]], [15.0])
PATHS = {"uav2": (50.0, 50.0), "uav3": (-50.0, 50.0), "uav1": (50.0, -50.0), "uav4": (-50.0, -50.0)}
"""The second-stage paths (y, z) of ros_ws/config/paper001_formation.yaml, 30/104/130/164 m from the obstacle."""
START_X_M = 3000.0
STEPS = 1500  # 30 s at 200 m/s: 15 s to the obstacle, 15 s past it


def apf_cbf_fallbacks(y_m: float, z_m: float) -> int:
    """paper001_formation.yaml's APF-CBF filter (δ 0.3/0.1, ε 3/5 and 3/30, γ = 1, 40 m/s² box,
    190-260 m/s, k_r = 0.5) flying its own reference."""
    safety = SafetyFilter(RADIUS_M, ReferenceLimits(260.0, 190.0, 40.0, DT_S),
                          BarrierSettings(SafetyMargins(3.0, 5.0), delta=0.3, decay_rate_per_s=1.0,
                                          obstacle_margins=SafetyMargins(3.0, 30.0), obstacle_delta=0.1),
                          max_rows=1, initial_velocity_mps=[200.0, 0.0, 0.0])
    correction = ReferenceCorrection(safety, DT_S, 0.5)
    desired = line([START_X_M, y_m, z_m], [200.0, 0.0, 0.0])
    position = desired(0.0).position_m
    for k in range(STEPS):
        position = correction.correct(position, desired(k * DT_S), Spheres.none(), PAPER001_OBSTACLE).position_m
    return safety.status.fallbacks


@pytest.mark.parametrize("aircraft", PATHS)
def test_paper001_obstacle_filter_only_no_infeasible_step_where_apf_cbf_has_them(aircraft):
    y_m, z_m = PATHS[aircraft]
    correction = cone_filter(max_rows=1)
    outputs, _ = fly(correction, line([START_X_M, y_m, z_m], [200.0, 0.0, 0.0]), PAPER001_OBSTACLE, STEPS)
    clearance = min(np.linalg.norm(out.position_m - PAPER001_OBSTACLE.centres_m[0]) for out in outputs)
    assert correction.status.fallbacks == 0
    assert clearance >= 3.0 * (RADIUS_M + 15.0) + SAFETY.sampling_allowance_m - 1e-6  # r̲_ik + b
    offset = math.hypot(y_m - 50.0, z_m - 80.0)
    assert (apf_cbf_fallbacks(y_m, z_m) > 0) == (offset < 150.0)  # the audit: 67/42/29/0 infeasible steps
