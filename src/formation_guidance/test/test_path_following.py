"""Beard & McLain ch. 10 vector fields and the ch. 11 path manager (formation_guidance.path_following)
against closed forms, and a Zagi-like kinematic aircraft flying a line-arc-line path."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_guidance.path_following import (GRAVITY_MPS2, ArcSegment, LineSegment, PathFollowingGuidance, PathManager,
                                               VectorFieldGains, coordinated_turn_rate_radps, orbit_command,
                                               orbit_roll_feedforward_rad, straight_line_command, wrap_angle)
from planner import dubins_path  # a sibling package of this repo: a missing one is a broken install, not a skip
from kinematic_zagi import ALTITUDE_TIME_CONSTANT_S, COURSE_TIME_CONSTANT_S, ZAGI_KINEMATIC, BroadcastCounter

GAINS = VectorFieldGains(line_gain_per_m=0.02, approach_angle_rad=math.pi / 3.0, orbit_gain=2.0)
SPEED_MPS = 14.0
STEP_S = 0.02
coordinate = st.floats(-2000.0, 2000.0)
angle = st.floats(-math.pi, math.pi)
ROUND_OFF = 1e-6
"""Far away π/2 − arctan x = 1/x − 1/(3x³) + ... equals the bound 1/x to within the round-off of
a difference of numbers near π/2 (relative 1e-16/1e-6)."""


def unit(yaw_rad: float, climb: float = 0.0) -> np.ndarray:
    v = np.array([math.cos(yaw_rad), math.sin(yaw_rad), climb])
    return v / np.linalg.norm(v)


def angle_gap(a: float, b: float) -> float:
    return abs(wrap_angle(a - b))


# ----------------------------------------------------------------------------- straight line

@settings(max_examples=100, deadline=None)
@given(coordinate, coordinate, angle, st.floats(-3000.0, 3000.0), st.floats(-300.0, 300.0))
def test_line_field_against_its_closed_form(rx, ry, yaw, along_m, right_m):
    """χ_c = χ_q − χ_∞ (2/π) arctan(k e): e measured here as the signed distance to the right of the
    line, from a right-pointing normal; on the line (e = 0) the command is the line's course."""
    q = unit(yaw)
    right_normal = np.array([q[1], -q[0], 0.0])
    origin = np.array([rx, ry, 50.0])
    position = origin + along_m * q + right_m * right_normal
    cmd = straight_line_command(position, origin, q, SPEED_MPS, GAINS)
    line_course = math.atan2(q[0], q[1])
    expected = line_course - GAINS.approach_angle_rad * 2.0 / math.pi * math.atan(GAINS.line_gain_per_m * right_m)
    assert cmd.cross_track_m == pytest.approx(right_m, abs=1e-7)
    assert angle_gap(cmd.course_rad, expected) < 1e-9
    on_line = straight_line_command(origin + along_m * q, origin, q, SPEED_MPS, GAINS)
    assert angle_gap(on_line.course_rad, line_course) < 1e-9
    assert cmd.course_rate_radps == 0.0


@given(angle, st.floats(1e4, 1e7), st.sampled_from([-1.0, 1.0]))
def test_line_field_far_away_approaches_the_line_at_chi_infinity(yaw, distance_m, side):
    """|e| → ∞: χ_c → χ_q ∓ χ_∞, within (2χ_∞/π)/(k|e|) (π/2 − arctan x < 1/x)."""
    q = unit(yaw)
    position = side * distance_m * np.array([q[1], -q[0], 0.0])
    cmd = straight_line_command(position, np.zeros(3), q, SPEED_MPS, GAINS)
    limit = math.atan2(q[0], q[1]) - side * GAINS.approach_angle_rad
    tail = 2.0 * GAINS.approach_angle_rad / math.pi / (GAINS.line_gain_per_m * distance_m)
    assert angle_gap(cmd.course_rad, limit) <= tail * (1.0 + ROUND_OFF)


@given(angle, st.floats(-0.3, 0.3), st.floats(-500.0, 500.0), st.floats(-100.0, 100.0))
def test_line_altitude_is_the_lines_altitude_where_the_aircraft_is(yaw, climb, along_horizontal_m, right_m):
    """h_c = r_z + s·q_z/|q_h| with s the signed horizontal distance along the line (also before
    its origin); the climb-rate feed-forward is V q_z/|q_h|."""
    q = unit(yaw, climb)
    origin = np.array([10.0, -20.0, 80.0])
    horizontal = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    position = origin + along_horizontal_m * horizontal + right_m * np.array([horizontal[1], -horizontal[0], 0.0])
    position[2] = 0.0  # the aircraft's own altitude does not enter
    cmd = straight_line_command(position, origin, q, SPEED_MPS, GAINS)
    assert cmd.altitude_m == pytest.approx(80.0 + along_horizontal_m * climb, abs=1e-9)
    assert cmd.climb_rate_mps == pytest.approx(SPEED_MPS * climb, rel=1e-12)


# ----------------------------------------------------------------------------- orbit

def tangent_course(polar_rad: float, direction: int) -> float:
    """Course of the velocity (−s sin θ, s cos θ) of motion on a circle at polar angle θ (from east)."""
    return math.atan2(-direction * math.sin(polar_rad), direction * math.cos(polar_rad))


@settings(max_examples=100, deadline=None)
@given(angle, st.sampled_from([1, -1]), st.floats(20.0, 500.0), st.floats(0.05, 20.0))
def test_orbit_field_fixed_point_is_the_circle(polar, direction, radius_m, distance_over_radius):
    """On the circle the command is the tangent course; elsewhere the commanded radial speed
    V cos(χ_c − φ) = −V sin(arctan(k (d − ρ)/ρ)) drives d towards ρ, zero only at d = ρ."""
    centre = np.array([30.0, -40.0, 100.0])
    radial = np.array([math.cos(polar), math.sin(polar), 0.0])
    on_circle = orbit_command(centre + radius_m * radial, centre, radius_m, direction, 100.0, SPEED_MPS, GAINS)
    assert angle_gap(on_circle.course_rad, tangent_course(polar, direction)) < 1e-9
    assert on_circle.cross_track_m == pytest.approx(0.0, abs=1e-9)
    d = distance_over_radius * radius_m
    cmd = orbit_command(centre + d * radial, centre, radius_m, direction, 100.0, SPEED_MPS, GAINS)
    radial_speed = SPEED_MPS * float(np.dot([math.sin(cmd.course_rad), math.cos(cmd.course_rad)], radial[:2]))
    expected = -SPEED_MPS * math.sin(math.atan(GAINS.orbit_gain * (d - radius_m) / radius_m))
    assert radial_speed == pytest.approx(expected, abs=1e-9)
    assert cmd.cross_track_m == pytest.approx(d - radius_m, abs=1e-9)


@given(angle, st.sampled_from([1, -1]), st.floats(1e4, 1e7))
def test_orbit_field_far_away_heads_for_the_centre(polar, direction, distance_m):
    """d → ∞: χ_c → the course towards the centre, within ρ/(k (d − ρ))."""
    radius_m = 150.0
    position = distance_m * np.array([math.cos(polar), math.sin(polar), 0.0])
    cmd = orbit_command(position, np.zeros(3), radius_m, direction, 0.0, SPEED_MPS, GAINS)
    to_centre = math.atan2(-position[0], -position[1])
    assert angle_gap(cmd.course_rad, to_centre) <= radius_m / (GAINS.orbit_gain * (distance_m - radius_m)) * (1.0 + ROUND_OFF)


@given(st.floats(8.0, 20.0), st.floats(30.0, 500.0), st.sampled_from([1, -1]))
def test_roll_feedforward_is_the_steady_turn_of_the_orbit(speed, radius_m, direction):
    """φ_ff = λ arctan(V²/(gρ)) is the bank of the coordinated turn of radius ρ: its course rate
    g tan φ_ff / V is −s·V/ρ (course from north, clockwise: a counter-clockwise orbit decreases it)."""
    roll = orbit_roll_feedforward_rad(speed, radius_m, direction)
    assert math.tan(abs(roll)) == pytest.approx(speed**2 / (GRAVITY_MPS2 * radius_m), rel=1e-12)
    assert coordinated_turn_rate_radps(roll, speed) == pytest.approx(-direction * speed / radius_m, rel=1e-12)
    cmd = orbit_command(np.array([radius_m, 0.0, 0.0]), np.zeros(3), radius_m, direction, 0.0, speed, GAINS)
    assert cmd.course_rate_radps == pytest.approx(-direction * speed / radius_m, rel=1e-12)


# ----------------------------------------------------------------------------- flights

def follow(guidance, state: np.ndarray, duration_s: float) -> dict[str, np.ndarray]:
    """Fly `guidance` on the Zagi-like plant; samples at every step."""
    out = {"position": [], "cross_track": [], "segment": [], "altitude_cmd": []}
    for k in range(int(round(duration_s / STEP_S))):
        broadcast = BroadcastCounter()
        command = guidance.command(k * STEP_S, state, [], broadcast)
        assert broadcast.calls == 1
        out["position"].append(state[:3].copy())
        out["cross_track"].append(guidance.last_field.cross_track_m)
        out["segment"].append(guidance.manager.segment_index)
        out["altitude_cmd"].append(command[2])
        state = ZAGI_KINEMATIC.step(state, command, k * STEP_S, STEP_S)
    return {name: np.array(values) for name, values in out.items()}


RADIUS_M = 120.0
ALTITUDE_M = 50.0


def line_arc_line() -> tuple[LineSegment, ArcSegment, LineSegment]:
    """Dubins-like: 500 m north, a right turn of 250° (more than half a turn: it starts inside its
    own end half-plane) of radius 120 m, 400 m on."""
    first = LineSegment([0.0, 0.0, ALTITUDE_M], [0.0, 1.0, 0.0], 500.0)
    arc = ArcSegment([RADIUS_M, 500.0, ALTITUDE_M], RADIUS_M, -1, math.pi, math.radians(250.0))
    return first, arc, LineSegment(arc.end_m, arc.end_tangent, 400.0)


def test_the_gains_damp_both_loops_at_least_critically():
    """ζ ≥ 1 of the linearised loops at the speed flown (module docstring of path_following),
    which the flights below rely on."""
    assert GAINS.line_damping_ratio(SPEED_MPS, COURSE_TIME_CONSTANT_S) >= 1.0
    assert GAINS.orbit_damping_ratio(SPEED_MPS, RADIUS_M, COURSE_TIME_CONSTANT_S) >= 1.0
    assert SPEED_MPS / RADIUS_M < ZAGI_KINEMATIC.limits.max_turn_rate_radps


def test_an_offset_start_decays_without_overshoot():
    """From 15 m right of the first line, on its course: with ζ ≥ 1 the linearised error
    e(t) = e₀ (s₂e^{s₁t} − s₁e^{s₂t})/(s₂ − s₁) is positive and falling; the flown error follows it
    (the arctan only lowers the gain for large e, which slows the approach: e ≥ the linear e)."""
    e0 = 15.0
    guidance = PathFollowingGuidance(ZAGI_KINEMATIC, line_arc_line(), SPEED_MPS, GAINS)
    flight = follow(guidance, ZAGI_KINEMATIC.initial_state([e0, 0.0, ALTITUDE_M], SPEED_MPS, math.pi / 2.0), 30.0)
    error = flight["cross_track"][flight["segment"] == 0]
    assert error.max() <= e0 + 1e-9
    assert (error > 0.0).all(), "no overshoot"
    assert (np.diff(error) <= 1e-9).all(), "monotone"
    tau = COURSE_TIME_CONSTANT_S
    stiffness = 2.0 * GAINS.approach_angle_rad * GAINS.line_gain_per_m * SPEED_MPS / (math.pi * tau)
    s1, s2 = np.roots([1.0, 1.0 / tau, stiffness]).real.max(), np.roots([1.0, 1.0 / tau, stiffness]).real.min()
    t = np.arange(len(error)) * STEP_S
    linear = e0 * (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s2 - s1)
    # The linear model sees the course command at once; the plant holds it for a step (lag ≤ one step).
    assert (error >= linear - 1e-9).all()
    late = t >= 20.0
    assert (error[late] <= 1.1 * linear[late] + 0.01).all(), "decays at the linear model's slow rate"


def test_a_dubins_like_path_is_flown_within_the_derived_bound_and_switched_once_at_each_half_plane():
    """Started on the path. With the course-rate feed-forward the first-order course hold turns
    at the path's rate the moment it is asked, so in continuous time the error would stay zero;
    what remains comes from the zero-order hold of the command over a step dt:
      - on the arc the held command lags the turning field by V dt/(2ρ) on average, which the
        field makes up at the offset e = ρ·(V dt/(2ρ))/k_orbit = V dt/(2 k_orbit);
      - a half-plane is seen up to one step late: the aircraft is up to V dt past the switching
        point, off the new segment by (V dt)²/(2ρ) and by a course error V dt/ρ, which a loop
        with ζ ≥ 1 turns into an excursion of at most V·(V dt/ρ)·2ζτ/e (the peak of its response
        to an initial rate, at t = 1/ω_n = 2ζτ).
    """
    segments = line_arc_line()
    guidance = PathFollowingGuidance(ZAGI_KINEMATIC, segments, SPEED_MPS, GAINS)
    flight = follow(guidance, ZAGI_KINEMATIC.initial_state([0.0, 0.0, ALTITUDE_M], SPEED_MPS, math.pi / 2.0), 110.0)
    assert np.abs(flight["cross_track"]).max() <= switching_bound_m(RADIUS_M)
    switches = guidance.manager.switches
    assert [(s.from_index, s.to_index) for s in switches] == [(0, 1), (1, 2)]
    for switch in switches:
        ended = segments[switch.from_index]
        past = float(np.dot(switch.position_m[:2] - ended.end_m[:2], ended.end_tangent[:2]))
        assert 0.0 <= past <= SPEED_MPS * STEP_S, "switched at the half-plane, within one step"
    assert guidance.manager.finished
    assert flight["segment"][0] == 0 and flight["segment"][-1] == 2


def switching_bound_m(radius_m: float) -> float:
    """The cross-track bound of the test above for arcs of `radius_m` (its docstring)."""
    v, dt, tau = SPEED_MPS, STEP_S, COURSE_TIME_CONSTANT_S
    zeta = GAINS.orbit_damping_ratio(v, radius_m, tau)
    return v * dt / (2.0 * GAINS.orbit_gain) + (v * dt) ** 2 / (2.0 * radius_m) + v * (v * dt / radius_m) * 2.0 * zeta * tau / math.e


def test_a_planner_dubins_path_maps_onto_the_segments_field_by_field():
    """planner.route.Line(start, direction, length) and Arc(centre, radius_m, direction,
    start_angle_rad, sweep_rad, climb_m) are LineSegment and ArcSegment with the same fields in
    the same order: an RSR word flown from its start stays within the bound above."""
    radius = RADIUS_M
    path = dubins_path((0.0, 0.0, math.pi / 2.0), (600.0, 450.0, 0.0), radius)
    segments = [LineSegment(p.start, p.direction, p.length) if p.kind == "S" else
                ArcSegment(p.centre, p.radius_m, p.direction, p.start_angle_rad, p.sweep_rad, p.climb_m) for p in path.segments()]
    assert path.word == "RSR" and len(segments) == 3
    guidance = PathFollowingGuidance(ZAGI_KINEMATIC, segments, SPEED_MPS, GAINS)
    assert GAINS.orbit_damping_ratio(SPEED_MPS, radius, COURSE_TIME_CONSTANT_S) >= 1.0
    flight = follow(guidance, ZAGI_KINEMATIC.initial_state([0.0, 0.0, 0.0], SPEED_MPS, math.pi / 2.0), path.length_m / SPEED_MPS + 5.0)
    assert np.abs(flight["cross_track"]).max() <= switching_bound_m(radius)
    assert [(s.from_index, s.to_index) for s in guidance.manager.switches] == [(0, 1), (1, 2)]


def test_without_feedforward_the_orbit_settles_at_the_lag_offset():
    """A first-order course hold commanded the bare field lags a steady turn by τ·V/(ρ + e); the
    field supplies that lead outside the circle: arctan(k e/ρ) = τ V/(ρ + e) fixes e."""
    radius, direction, tau = RADIUS_M, -1, COURSE_TIME_CONSTANT_S
    state = ZAGI_KINEMATIC.initial_state([0.0, radius, ALTITUDE_M], SPEED_MPS, 0.0)  # north of the centre, heading east
    for k in range(int(60.0 / STEP_S)):
        field = orbit_command(state[:3], np.zeros(3), radius, direction, ALTITUDE_M, SPEED_MPS, GAINS)
        state = ZAGI_KINEMATIC.step(state, np.array([field.course_rad, SPEED_MPS, ALTITUDE_M]), k * STEP_S, STEP_S)
    offset = math.hypot(state[0], state[1]) - radius
    e = radius * math.tan(tau * SPEED_MPS / radius) / GAINS.orbit_gain
    for _ in range(50):
        e = radius * math.tan(tau * SPEED_MPS / (radius + e)) / GAINS.orbit_gain
    # The zero-order hold adds the V dt/(2k) of the test above.
    assert offset == pytest.approx(e + SPEED_MPS * STEP_S / (2.0 * GAINS.orbit_gain), rel=0.02)


def test_a_climbing_line_is_flown_at_its_altitude():
    """Climbing 1:20: the command leads the path's altitude by the plant's altitude lead (the
    climb rate times τ_h), so the steady error is zero where a bare h_c would lag by V q_z τ_h."""
    climb = 0.05
    line = LineSegment([0.0, 0.0, ALTITUDE_M], unit(math.pi / 2.0, climb), 1000.0)
    guidance = PathFollowingGuidance(ZAGI_KINEMATIC, [line], SPEED_MPS, GAINS)
    flight = follow(guidance, ZAGI_KINEMATIC.initial_state([0.0, 0.0, ALTITUDE_M], SPEED_MPS, math.pi / 2.0), 40.0)
    path_altitude = ALTITUDE_M + flight["position"][:, 1] * climb  # the line climbs `climb` per metre north
    error = flight["position"][:, 2] - path_altitude
    lag_without_lead = SPEED_MPS * climb * ALTITUDE_TIME_CONSTANT_S
    assert abs(error[-1]) < 0.01 * lag_without_lead
    assert np.abs(error).max() < lag_without_lead


# ----------------------------------------------------------------------------- manager and inputs

def test_helix_pieces_cover_the_arc_and_its_climb():
    arc = ArcSegment([0.0, 0.0, 10.0], 50.0, 1, 0.3, 5.0 * math.pi, climb_m=40.0)
    pieces = arc.pieces()
    assert len(pieces) == 10
    assert all(p.sweep_rad <= math.pi / 2.0 + 1e-12 for p in pieces)
    np.testing.assert_allclose(pieces[0].centre_m, arc.centre_m)
    np.testing.assert_allclose(pieces[-1].end_m, arc.end_m, atol=1e-9)
    for before, after in zip(pieces, pieces[1:]):
        np.testing.assert_allclose(before.end_m, after.centre_m + [after.radius_m * math.cos(after.start_angle_rad),
                                                                   after.radius_m * math.sin(after.start_angle_rad), 0.0],
                                   atol=1e-9)


def test_a_helix_commands_the_altitude_of_its_progress():
    arc = ArcSegment([0.0, 0.0, 10.0], 50.0, 1, 0.0, math.pi, climb_m=20.0)
    quarter = np.array([0.0, 50.0, 0.0])  # polar angle π/2: half-way
    assert arc.field(quarter, SPEED_MPS, GAINS).altitude_m == pytest.approx(20.0)
    behind = np.array([50.0 * math.cos(-0.2), 50.0 * math.sin(-0.2), 0.0])
    assert arc.field(behind, SPEED_MPS, GAINS).altitude_m == pytest.approx(10.0)


def test_the_manager_keeps_the_last_segment_after_its_end():
    line = LineSegment([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 100.0)
    manager = PathManager([line])
    assert manager.update(0.0, np.array([50.0, 0.0, 0.0])) is line and not manager.finished
    assert manager.update(1.0, np.array([150.0, 0.0, 0.0])) is line and manager.finished
    assert manager.switches == []


@pytest.mark.parametrize("build, message", [
    (lambda: VectorFieldGains(approach_angle_rad=2.0), "approach_angle_rad = 2.0"),
    (lambda: VectorFieldGains(line_gain_per_m=0.0), "line_gain_per_m = 0.0"),
    (lambda: LineSegment([0, 0, 0], [1, 1, 0], 10.0), "expected a unit vector"),
    (lambda: LineSegment([0, 0, 0], [0, 0, 1], 10.0), "a vertical line has no course"),
    (lambda: LineSegment([0, 0, 0], [1, 0, 0], -1.0), "length_m = -1.0"),
    (lambda: ArcSegment([0, 0, 0], 0.0, 1, 0.0, 1.0), "radius_m = 0.0"),
    (lambda: ArcSegment([0, 0, 0], 10.0, 2, 0.0, 1.0), "direction = 2"),
    (lambda: ArcSegment([0, 0, 0], 10.0, 1, 0.0, -1.0), "sweep_rad = -1.0"),
    (lambda: PathManager([]), "at least one"),
    (lambda: PathFollowingGuidance(ZAGI_KINEMATIC, [LineSegment([0, 0, 0], [1, 0, 0], 1.0)], 0.0), "airspeed_mps = 0.0"),
])
def test_bad_input_is_named(build, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        build()
