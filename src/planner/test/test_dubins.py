"""2-D Dubins paths against their definition and against OMPL's DubinsStateSpace."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import WORDS, DubinsPath, dubins_length_m, dubins_path, dubins_words, turn_radius_m
from angles import wrap_angle

ob = pytest.importorskip("ompl.base")

END_TOLERANCE = 1e-9  # the bound on how exactly every word ends at the goal pose (m, rad)

coordinate = st.floats(-300.0, 300.0)
yaw = st.floats(-4.0 * math.pi, 4.0 * math.pi)
radius = st.floats(0.5, 80.0)
pose = st.tuples(coordinate, coordinate, yaw)


def _ompl_states(start, goal, radius_m: float):
    space = ob.DubinsStateSpace(radius_m)
    a, b = space.allocState(), space.allocState()
    a.setXY(start[0], start[1])
    a.setYaw(start[2])
    b.setXY(goal[0], goal[1])
    b.setYaw(goal[2])
    return space, a, b


def ompl_length(start, goal, radius_m: float) -> float:
    space, a, b = _ompl_states(start, goal, radius_m)
    return space.distance(a, b)


def ompl_miss(start, goal, radius_m: float, fraction: float = 1e-10) -> tuple[float, float]:
    """How far OMPL's own path begins and ends from the given poses: (position miss in m, heading
    miss in rad), less what a `fraction` of it at either end can account for: OMPL's `interpolate`
    returns the poses themselves at t = 0 and 1, so it is sampled just inside them."""
    space, a, b = _ompl_states(start, goal, radius_m)
    length = space.distance(a, b)
    positions, headings = [], []
    for t, pose in ((fraction, start), (1.0 - fraction, goal)):
        state = space.allocState()
        space.interpolate(a, b, t, state)
        positions.append(math.hypot(state.getX() - pose[0], state.getY() - pose[1]) - fraction * length)
        headings.append(abs(wrap_angle(state.getYaw() - pose[2])) - fraction * length / radius_m)
    return max(positions), max(headings)


def ompl_misses_beyond_roundoff(start, goal, radius_m: float) -> bool:
    """Whether OMPL's path misses the given poses by more than the round-off of the poses: 1e-12
    of the largest coordinate (m, at least 1 m) in position, 1e-12 rad in heading (yaws within
    ±4π carry about 1e-15 rad)."""
    position_m, heading_rad = ompl_miss(start, goal, radius_m)
    scale_m = max(1.0, abs(start[0]), abs(start[1]), abs(goal[0]), abs(goal[1]))
    return position_m > 1e-12 * scale_m or heading_rad > 1e-12


def end_error(path: DubinsPath, goal) -> float:
    x, y, _ = path.end_m
    return max(abs(x - goal[0]), abs(y - goal[1]), abs(wrap_angle(float(path.yaw(path.length_m)) - goal[2])))


@settings(max_examples=200, deadline=None)
@given(pose, pose, radius)
def test_every_word_ends_at_the_goal_pose_and_the_chosen_one_is_the_shortest(start, goal, radius_m):
    words = dubins_words(start, goal, radius_m)
    assert words, "LSL and RSR always exist"
    for path in words:
        assert end_error(path, goal) < END_TOLERANCE, path
        assert path.word in WORDS and "".join(s.kind for s in path.word_segments) == path.word
    chosen = dubins_path(start, goal, radius_m)
    assert chosen.word == words[0].word
    # Words tied to round-off (e.g. a single arc written as LSL or as LSR) are equally short.
    assert chosen.length_m <= min(p.length_m for p in words) * (1.0 + 1e-12)
    assert dubins_length_m(start, goal, radius_m) == pytest.approx(chosen.length_m, abs=1e-12)


@settings(max_examples=200, deadline=None)
@given(pose, pose, radius)
def test_lengths_equal_ompl(start, goal, radius_m):
    """Equal to 1e-6 except where OMPL's tolerances — its DUBINS_EPS shortcut for poses within
    1e-6 R of each other, angles within 1e-7 rad below zero taken as zero, arcs within 5e-7 rad
    of 2π snapped to none — give a path that does not join the given poses (ours then does)."""
    path = dubins_path(start, goal, radius_m)
    ompl = ompl_length(start, goal, radius_m)
    if abs(path.length_m - ompl) > 1e-6:
        assert ompl_misses_beyond_roundoff(start, goal, radius_m)
        assert end_error(path, goal) < END_TOLERANCE


@settings(max_examples=40, deadline=None)
@given(pose, pose, radius)
def test_curvature_is_bounded_and_samples_follow_the_path(start, goal, radius_m):
    path = dubins_path(start, goal, radius_m)
    assert path.max_curvature_per_m <= 1.0 / radius_m * (1.0 + 1e-12)
    step = radius_m / 20.0
    poses = path.sample(step)
    assert poses.shape[1] == 3
    assert np.allclose(poses[0], [start[0], start[1], poses[0, 2]]) and abs(wrap_angle(poses[0, 2] - start[2])) < 1e-12
    assert np.allclose(poses[-1, :2], goal[:2], atol=END_TOLERANCE)
    chords = np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1)
    assert np.all(chords <= step * (1.0 + 1e-9))
    # Independent of the segment formulas: the heading may turn at most 1/R per metre of arc,
    # and the chords of a fine sampling add up to the length (short of it by < the sagitta sum).
    turn = np.abs(np.array([wrap_angle(a) for a in np.diff(poses[:, 2])]))
    spacing = path.length_m / max(len(poses) - 1, 1)
    assert np.all(turn <= spacing / radius_m * (1.0 + 1e-9) + 1e-12)
    assert chords.sum() == pytest.approx(path.length_m, rel=1e-3, abs=1e-9)


def test_coincident_poses_give_the_path_of_length_zero():
    for start, goal in (((1.0, 2.0, 0.5), (1.0, 2.0, 0.5)), ((1.0, 2.0, 0.5), (1.0, 2.0, 0.5 + 2.0 * math.pi))):
        path = dubins_path(start, goal, 3.0)
        assert path.length_m == 0.0
        poses = path.sample(1.0)
        assert len(poses) == 2 and np.allclose(poses[:, :2], [1.0, 2.0])
        assert path.segments() == ()


def test_collinear_goal_ahead_is_a_straight_and_behind_needs_two_half_turns():
    radius_m = 2.0
    ahead = dubins_path((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), radius_m)
    assert ahead.length_m == pytest.approx(10.0, abs=1e-12)
    assert [s.kind for s in ahead.segments()] == ["S"]
    behind = dubins_path((0.0, 0.0, 0.0), (-5.0, 0.0, 0.0), radius_m)
    # Two half turns on the same side (2πR) with the straight back between them: 2πR + 5.
    assert behind.length_m == pytest.approx(2.0 * math.pi * radius_m + 5.0, abs=1e-12)
    assert behind.length_m == pytest.approx(ompl_length((0, 0, 0), (-5, 0, 0), radius_m), abs=1e-9)
    # A goal 1 nm behind: a full loop and 1 nm back (OMPL's shortcut answers 1 nm here), and the
    # same point turned by 1e-7 rad: a full loop too (OMPL: 0).
    turned = dubins_path((0.0, 0.0, 0.0), (0.0, 0.0, 1e-7), radius_m)
    assert turned.length_m == pytest.approx(2.0 * math.pi * radius_m, abs=1e-6)
    assert end_error(turned, (0.0, 0.0, 1e-7)) < END_TOLERANCE
    just_behind = dubins_path((0.0, 0.0, 0.0), (-1e-9, 0.0, 0.0), radius_m)
    assert just_behind.length_m == pytest.approx(2.0 * math.pi * radius_m + 1e-9, abs=1e-12)
    assert end_error(just_behind, (-1e-9, 0.0, 0.0)) < END_TOLERANCE


def test_reversal_on_the_spot_is_a_three_arc_word():
    radius_m = 2.0
    path = dubins_path((0.0, 0.0, 0.0), (0.0, 0.0, math.pi), radius_m)
    assert path.word in ("RLR", "LRL")
    # The middle circle touches both turning circles, which are 2R apart: arcs of π/3, 5π/3, π/3.
    assert path.length_m == pytest.approx(7.0 * math.pi / 3.0 * radius_m, abs=1e-12)
    assert path.length_m == pytest.approx(ompl_length((0, 0, 0), (0, 0, math.pi), radius_m), abs=1e-9)


@pytest.mark.parametrize("turn", [1, -1])
@pytest.mark.parametrize("angle", np.linspace(0.05, 2.0 * math.pi - 0.05, 23))
def test_goal_on_the_turning_circle_is_a_single_arc(turn, angle):
    """The straight of LSL/RSR is zero here and its p² comes out as ±1e-16: zero, one arc."""
    radius_m = 7.3
    start = (12.0, -4.0, 0.7)
    centre = (start[0] - turn * radius_m * math.sin(start[2]), start[1] + turn * radius_m * math.cos(start[2]))
    heading = start[2] + turn * angle
    goal = (centre[0] + turn * radius_m * math.sin(heading), centre[1] - turn * radius_m * math.cos(heading), heading)
    path = dubins_path(start, goal, radius_m)
    assert path.length_m == pytest.approx(radius_m * angle, abs=1e-9)
    arcs = path.segments()
    assert len(arcs) == 1 and arcs[0].kind == ("L" if turn > 0 else "R")
    assert np.allclose(arcs[0].centre_m[:2], centre, atol=1e-12)
    assert end_error(path, goal) < END_TOLERANCE


def test_segment_description_gives_type_length_and_centre():
    radius_m = 5.0
    path = dubins_path((0.0, 0.0, 0.3), (40.0, 20.0, 2.0), radius_m)
    segments = path.word_segments
    assert "".join(s.kind for s in segments) == path.word
    assert sum(s.length_m for s in segments) == pytest.approx(path.length_m, abs=1e-12)
    for segment in segments:
        if segment.kind == "S":
            assert segment.centre_m is None
        else:
            arc = segment.piece
            points = arc.position(np.linspace(0.0, arc.length_m, 9))[:, :2]
            assert np.allclose(np.linalg.norm(points - segment.centre_m, axis=1), radius_m, atol=1e-12)


def test_turn_radius_from_airspeed_and_bank():
    # R = V²/(g tan φ): 25 m/s at 30° of bank with g = 9.8 m/s².
    assert turn_radius_m(25.0, math.radians(30.0)) == pytest.approx(625.0 / (9.8 * math.tan(math.radians(30.0))))
    with pytest.raises(ValueError, match="max_bank_rad"):
        turn_radius_m(25.0, math.pi / 2.0)


def test_bad_input_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match="radius_m"):
        dubins_path((0, 0, 0), (1, 1, 0), 0.0)
    with pytest.raises(ValueError, match="goal"):
        dubins_path((0, 0, 0), (1, float("nan"), 0), 1.0)
    with pytest.raises(ValueError, match="start"):
        dubins_path((0, 0), (1, 1, 0), 1.0)


def test_near_zero_yaw_that_ompl_rounds_to_zero():
    """Found by the property test: OMPL takes a goal yaw of −6e-8 rad as 0 and flies a path ending
    at yaw 0; ours ends at −6e-8 and is 1e-6 m shorter."""
    start, goal, radius_m = (0.0, 0.0, -9.0), (0.0, 0.0, -5.960464477539063e-08), 23.0
    path = dubins_path(start, goal, radius_m)
    assert end_error(path, goal) < END_TOLERANCE
    assert ompl_length(start, goal, radius_m) - path.length_m > 1e-6
    assert ompl_miss(start, goal, radius_m)[1] > 5e-8


def test_a_heading_change_of_round_off_size_at_the_same_point_is_a_full_turn():
    """Found by the property test (a fresh-clone suite run): the goal is the start turned 6.4e-12
    rad to the left. OMPL's DUBINS_EPS shortcut takes the poses as equal and gives length 0, a
    path that misses the goal heading by those 6.4e-12 rad (its heading miss was once weighed in
    metres against the coordinates' round-off, 4e-12 m here, and the test failed); ours joins the
    poses exactly, which at the same point takes a full turn, 2πR."""
    start, goal, radius_m = (0.0, 4.0, 0.0), (0.0, 4.0, 6.388316112706646e-12), 0.5
    path = dubins_path(start, goal, radius_m)
    assert end_error(path, goal) < END_TOLERANCE
    assert path.length_m == pytest.approx(2.0 * math.pi * radius_m, rel=1e-9)
    assert ompl_length(start, goal, radius_m) == 0.0
    assert ompl_misses_beyond_roundoff(start, goal, radius_m)


@pytest.mark.parametrize("word, middle", [("LSR", 0.0), ("RSL", 0.0), ("RLR", math.pi), ("LRL", math.pi)])
@pytest.mark.parametrize("first, last", [(0.4, 1.1), (2.5, 0.3)])
def test_words_on_their_feasibility_boundary_are_found(word, middle, first, last):
    """Goals reached by flying a word whose circles are exactly 2R (a crossing tangent of zero
    length) or 4R apart (a middle arc of π): the circle distance lands on the boundary up to
    round-off δ ≈ ε, and the word is still found and ends at the goal. Its length is a square
    root of the distance there — p = √((D−2)(D+2)), or p = 2π − 2 asin(D/4) ≈ π + 2√(2δ) with t
    and q each carrying p/2 — so it is found to 8√ε R (10√ε R allowed), not to round-off."""
    from planner.dubins import DubinsPath

    radius_m, start = 9.0, (3.0, -7.0, 0.6)
    flown = DubinsPath(start, (0.0, 0.0, 0.0), radius_m, word, (first, middle, last))  # the goal is where it ends
    x, y, _ = flown.end_m
    goal = (float(x), float(y), float(flown.yaw(flown.length_m)))
    found = {path.word: path for path in dubins_words(start, goal, radius_m)}
    assert word in found
    assert end_error(found[word], goal) < END_TOLERANCE
    sqrt_eps = math.sqrt(np.finfo(float).eps)
    assert found[word].length_m == pytest.approx(radius_m * (first + middle + last), abs=10.0 * sqrt_eps * radius_m)
    assert dubins_path(start, goal, radius_m).length_m <= found[word].length_m + 1e-12
