"""Routes as poses and back (formation_guidance.path_following.segments_through_poses), the run-out
past the goal, and the follower's envelope (`FollowingEnvelope`): its gain limits against the
damping closed forms, and its cross-track bound against a flight through the worst joint, a
reversal of turn."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_guidance.path_following import (ArcSegment, FollowingEnvelope, LineSegment, PathFollowingGuidance, VectorFieldGains,
                                               run_out, segments_through_poses, wrap_angle)
from planner import dubins_path  # a sibling package of this repo: a missing one is a broken install, not a skip
from planner.route import joint_poses
from kinematic_zagi import COURSE_TIME_CONSTANT_S, ZAGI_KINEMATIC, BroadcastCounter

coordinate = st.floats(-5000.0, 5000.0)
angle = st.floats(-math.pi, math.pi)


def pose_on(segment, fraction: float) -> list[float]:
    """(x, y, z, yaw) of a point a fraction of the way along a segment, from its own fields."""
    if isinstance(segment, LineSegment):
        position = segment.start_m + fraction * segment.length_m * segment.direction
        return [*position, math.atan2(segment.direction[1], segment.direction[0])]
    polar = segment.start_angle_rad + segment.direction * segment.sweep_rad * fraction
    position = segment.centre_m + np.array([segment.radius_m * math.cos(polar), segment.radius_m * math.sin(polar),
                                            segment.climb_m * fraction])
    return [*position, polar + segment.direction * math.pi / 2.0]


@settings(max_examples=200, deadline=None)
@given(coordinate, coordinate, st.floats(0.0, 500.0), st.floats(5.0, 2000.0), st.sampled_from([1, -1]), angle,
       st.floats(1e-3, math.pi - 1e-3), st.floats(-50.0, 50.0))
def test_an_arc_is_rebuilt_from_its_end_poses(cx, cy, cz, radius, direction, start_angle, sweep, climb):
    arc = ArcSegment([cx, cy, cz], radius, direction, start_angle, sweep, climb)
    (rebuilt,) = segments_through_poses([pose_on(arc, 0.0), pose_on(arc, 1.0)])
    assert isinstance(rebuilt, ArcSegment) and rebuilt.direction == direction
    scale = max(1.0, abs(cx), abs(cy), radius)
    np.testing.assert_allclose(rebuilt.centre_m, arc.centre_m, atol=1e-9 * scale / math.sin(sweep / 2.0))
    assert rebuilt.radius_m == pytest.approx(radius, rel=1e-9 / math.sin(sweep / 2.0), abs=1e-9 * scale / math.sin(sweep / 2.0))
    assert rebuilt.sweep_rad == pytest.approx(sweep, abs=1e-12)
    assert abs(wrap_angle(rebuilt.start_angle_rad - start_angle)) < 1e-9
    assert rebuilt.climb_m == pytest.approx(climb, abs=1e-9)


@given(coordinate, coordinate, angle, st.floats(1.0, 3000.0), st.floats(-0.2, 0.2))
def test_a_line_is_rebuilt_from_its_end_poses(x, y, yaw, length, slope):
    direction = np.array([math.cos(yaw), math.sin(yaw), slope]) / math.hypot(1.0, slope)
    line = LineSegment([x, y, 100.0], direction, length)
    (rebuilt,) = segments_through_poses([pose_on(line, 0.0), pose_on(line, 1.0)])
    assert isinstance(rebuilt, LineSegment)
    np.testing.assert_allclose(rebuilt.end_m, line.end_m, atol=1e-9 * max(1.0, abs(x), abs(y), length))
    assert rebuilt.length_m == pytest.approx(length, rel=1e-12)


def test_a_dubins_route_travels_as_poses_and_comes_back_whole():
    """planner.route.joint_poses → segments_through_poses: the rebuilt lines and arcs are the
    route (at fractions of each piece, to 1e-9 m), every arc in pieces of at most the turn asked."""
    rng = np.random.default_rng(11)
    for _ in range(50):
        start = (*rng.uniform(-800.0, 800.0, 2), rng.uniform(-math.pi, math.pi))
        goal = (*rng.uniform(-800.0, 800.0, 2), rng.uniform(-math.pi, math.pi))
        route = dubins_path(start, goal, rng.uniform(30.0, 200.0))
        s, poses = joint_poses(route, max_turn_rad=math.pi / 8.0)
        segments = segments_through_poses(poses)
        assert s[0] == 0.0 and s[-1] == pytest.approx(route.length_m, rel=1e-12)
        kept = np.flatnonzero(np.diff(s) > 0.0)
        assert len(segments) == len(kept)
        for segment, k in zip(segments, kept):
            assert isinstance(segment, LineSegment) or segment.sweep_rad <= math.pi / 8.0 + 1e-12
            for u in (0.0, 0.3, 1.0):
                expected = route.position(s[k] + u * (s[k + 1] - s[k]))
                assert np.abs(np.array(pose_on(segment, u)[:3]) - expected).max() < 1e-9


@pytest.mark.parametrize("poses, message", [
    ([[0.0, 0.0, 0.0, 0.0]], "at least two finite poses"),
    ([[0.0, 0.0, 0.0, 0.0], [1.0, math.nan, 0.0, 0.0]], "at least two finite poses"),
    ([[0.0, 0.0, 0.0, 0.0], [100.0, 10.0, 0.0, 0.0]], r"poses\[0\] → poses\[1\]"),  # a sideways step is no line
    ([[0.0, 0.0, 0.0, 0.0], [0.0, 100.0, 0.0, math.pi / 2.0]], r"poses\[0\] → poses\[1\]"),  # nor an arc tangent to pose 0
    ([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]], "two distinct positions"),
])
def test_poses_that_are_no_route_are_refused(poses, message):
    with pytest.raises(ValueError, match=message):
        segments_through_poses(poses)


def test_the_run_out_continues_level_along_the_last_tangent():
    arc = ArcSegment([0.0, 0.0, 50.0], 100.0, 1, 0.0, math.pi / 2.0, climb_m=10.0)
    line = run_out([arc], 500.0)
    np.testing.assert_allclose(line.start_m, arc.end_m)
    np.testing.assert_allclose(line.direction, [-1.0, 0.0, 0.0], atol=1e-15)
    assert line.length_m == 500.0


@given(st.floats(5.0, 60.0), st.floats(0.005, 0.1), st.floats(20.0, 1000.0), st.floats(0.2, 3.0))
def test_the_largest_gains_are_critically_damped(speed, step, radius, tau):
    """k_path = π/(8 χ_∞ V τ) and k_orbit = ρ/(4 V τ) give ζ = 1 in the closed forms of B&M ch. 10's loops."""
    limits = FollowingEnvelope(speed, step, radius, tau, VectorFieldGains())
    at_limit = FollowingEnvelope(speed, step, radius, tau, VectorFieldGains(limits.max_line_gain_per_m, math.pi / 3.0,
                                                                              limits.max_orbit_gain))
    assert at_limit.line_damping_ratio == pytest.approx(1.0, rel=1e-12)
    assert at_limit.orbit_damping_ratio == pytest.approx(1.0, rel=1e-12)
    assert at_limit.critically_damped or min(at_limit.line_damping_ratio, at_limit.orbit_damping_ratio) > 1.0 - 1e-12


SPEED_MPS, STEP_S, RADIUS_M = 13.5, 0.05, 60.0
GAINS = VectorFieldGains(line_gain_per_m=0.02, approach_angle_rad=math.pi / 3.0, orbit_gain=1.0)


def test_a_reversal_of_turn_is_flown_within_the_bound():
    """The bound's worst joint: a left half-turn into a right half-turn (an S), then a line. The
    Zagi-like kinematic plant (τ_χ = 1 s) flies it at 20 Hz from on the path; the largest
    cross-track error stays within `cross_track_bound_m`, with the turn rate within the plant's
    limit as `peak_turn_rate_radps` requires. The steady offset on an arc is the zero-order
    hold's lag, below its term V dt/(2 k_orbit) of the bound (measured: 0.81 of it, since the
    held command's lead and the field both move within a step); the reversal's transient decays
    without overshooting it (ζ ≥ 1)."""
    envelope = FollowingEnvelope(SPEED_MPS, STEP_S, RADIUS_M, COURSE_TIME_CONSTANT_S, GAINS)
    assert envelope.critically_damped
    assert envelope.peak_turn_rate_radps < ZAGI_KINEMATIC.limits.max_turn_rate_radps
    left = ArcSegment([0.0, RADIUS_M, 50.0], RADIUS_M, 1, -math.pi / 2.0, math.pi)
    right = ArcSegment([0.0, 3.0 * RADIUS_M, 50.0], RADIUS_M, -1, -math.pi / 2.0, math.pi)
    segments = [left, right]
    segments.append(run_out(segments, 300.0))
    guidance = PathFollowingGuidance(ZAGI_KINEMATIC, segments, SPEED_MPS, GAINS)
    state = ZAGI_KINEMATIC.initial_state([0.0, 0.0, 50.0], SPEED_MPS, 0.0)
    errors, flown = [], []
    for k in range(int(60.0 / STEP_S)):
        command = guidance.command(k * STEP_S, state, [], BroadcastCounter())
        errors.append(guidance.last_field.cross_track_m)
        flown.append(guidance.manager.segment_index)
        state = ZAGI_KINEMATIC.step(state, command, k * STEP_S, STEP_S)
    errors, flown = np.abs(errors), np.array(flown)
    assert [(s.from_index, s.to_index) for s in guidance.manager.switches] == [(0, 1), (1, 2)]
    assert errors.max() <= envelope.cross_track_bound_m
    lag_term = SPEED_MPS * STEP_S / (2.0 * GAINS.orbit_gain)
    steady = errors[np.flatnonzero(flown == 0)[-1]]  # the end of the first half-turn
    assert 0.5 * lag_term < steady <= lag_term
    assert errors[flown == 1].max() <= lag_term, "the reversal's transient stays within the steady offset"
