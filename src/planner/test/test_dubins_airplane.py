"""3-D Dubins airplane paths: geometry checked directly, lengths and cases against OMPL's
OwenStateSpace (in a child process, see owen_oracle.py)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from owen_oracle import owen_paths

from planner import Arc, dubins_airplane_path, dubins_length_m
from angles import wrap_angle

pytest.importorskip("ompl.base")

OMPL_CATEGORY = {"low": "LOW_ALTITUDE", "medium": "MEDIUM_ALTITUDE", "high": "HIGH_ALTITUDE"}


def check_geometry(path, start, goal, radius_m, max_flight_path_rad):
    """The invariants every Dubins airplane path must meet, from its samples and segments."""
    scale = max(1.0, *map(abs, start[:3]), *map(abs, goal[:3]))
    x, y, z = path.end_m
    assert max(abs(x - goal[0]), abs(y - goal[1]), abs(z - goal[2])) < 1e-9 * scale
    assert abs(wrap_angle(float(path.yaw(path.length_m)) - goal[3])) < 1e-9
    assert np.allclose(path.start_m, start[:3], atol=1e-12 * scale)
    s = path.arc_lengths(radius_m / 10.0)
    assert np.all(np.abs(path.flight_path_angle(s)) <= max_flight_path_rad + 1e-12)
    pieces = path.segments()
    assert all(p.radius_m >= radius_m * (1.0 - 1e-12) for p in pieces if isinstance(p, Arc))
    horizontal_m = sum(p.horizontal_length_m for p in pieces)
    assert path.length_m == pytest.approx(math.hypot(horizontal_m, goal[2] - start[2]), rel=1e-12, abs=1e-12)
    assert horizontal_m * math.tan(max_flight_path_rad) >= abs(goal[2] - start[2]) * (1.0 - 1e-12)
    # A second, independent length: the chords of a dense sampling.
    points = path.position(path.arc_lengths(radius_m / 50.0))
    assert np.linalg.norm(np.diff(points, axis=0), axis=1).sum() == pytest.approx(path.length_m, rel=1e-3, abs=1e-9)
    assert path.max_curvature_per_m <= 1.0 / radius_m * (1.0 + 1e-12)
    assert path.sample(1.0).shape[1] == 4


def expected_category(start, goal, radius_m, max_flight_path_rad) -> str:
    """Owen et al. 2014's cases from the 2-D length L: low |Δz| ≤ L tan γ̄, high |Δz| ≥ (L + 2πR) tan γ̄."""
    planar_m = dubins_length_m((start[0], start[1], start[3]), (goal[0], goal[1], goal[3]), radius_m)
    climb_m = abs(goal[2] - start[2])
    slope = math.tan(max_flight_path_rad)
    return "low" if climb_m <= planar_m * slope else "high" if climb_m >= (planar_m + 2 * math.pi * radius_m) * slope else "medium"


pose = st.tuples(st.floats(-200, 200), st.floats(-200, 200), st.floats(-150, 150), st.floats(-4, 4))


@settings(max_examples=60, deadline=None)
@given(pose, pose, st.floats(5.0, 40.0), st.floats(0.1, 0.6))
def test_geometry_of_random_paths(start, goal, radius_m, max_flight_path_rad):
    path = dubins_airplane_path(start, goal, radius_m, max_flight_path_rad)
    check_geometry(path, start, goal, radius_m, max_flight_path_rad)
    assert path.category == expected_category(start, goal, radius_m, max_flight_path_rad)
    if path.category != "low" and math.isclose(path.flight_path_rad, math.copysign(max_flight_path_rad, goal[2] - start[2])):
        assert path.length_m == pytest.approx(abs(goal[2] - start[2]) / math.sin(max_flight_path_rad), rel=1e-9)


def test_low_altitude_is_the_planar_path_at_a_constant_climb():
    path = dubins_airplane_path((0, 0, 0, 0), (100, 0, 10, 0), 20.0, 0.3)
    assert path.category == "low" and path.word == "LSL"
    assert path.length_m == pytest.approx(math.hypot(100, 10), abs=1e-12)
    assert path.flight_path_rad == pytest.approx(math.atan(0.1), abs=1e-15)


def test_medium_altitude_adds_an_intermediate_turn():
    start, goal, radius_m, gamma = (0, 0, 0, 0), (10, 0, 5, 0), 2.0, 0.3
    path = dubins_airplane_path(start, goal, radius_m, gamma)
    assert path.category == "medium" and "+" in path.word and path.word.index("+") == 1  # the turn first: climbing
    assert path.length_m == pytest.approx(5.0 / math.sin(gamma), rel=1e-12)
    check_geometry(path, start, goal, radius_m, gamma)
    descending = dubins_airplane_path((0, 0, 5, 0), (10, 0, 0, 0), radius_m, gamma)  # the turn last when descending
    assert descending.category == "medium" and descending.word.endswith(("+L", "+R"))


def test_high_altitude_adds_helix_turns_at_the_climbing_end():
    start, goal, radius_m, gamma = (0, 0, 0, 0), (10, 0, 60, 0), 2.0, 0.3
    path = dubins_airplane_path(start, goal, radius_m, gamma)
    extra_m = 60 / math.tan(gamma) - 10
    turns = math.floor(extra_m / (2 * math.pi * radius_m))
    assert path.category == "high" and path.word.startswith(f"{turns}×")
    assert path.extension_sweep_rad == pytest.approx(2 * math.pi * turns)
    assert path.extension_radius_m == pytest.approx(extra_m / (2 * math.pi * turns)) and path.extension_radius_m >= radius_m
    assert path.length_m == pytest.approx(60 / math.sin(gamma), rel=1e-12)
    check_geometry(path, start, goal, radius_m, gamma)
    descending = dubins_airplane_path((0, 0, 60, 0), (10, 0, 0, 0), radius_m, gamma)
    assert descending.word.split("+")[-1].startswith(f"{turns}×")
    check_geometry(descending, (0, 0, 60, 0), (10, 0, 0, 0), radius_m, gamma)


def test_a_climb_on_the_spot_too_short_for_a_loop_is_one_loop_at_a_shallower_angle():
    """Two poses over the same point admit no horizontal length below 2πR: a climb needing less
    flies the loop at the flight-path angle it needs (OMPL finds no path at all)."""
    start, goal, radius_m, gamma = (0, 0, 0, 0), (0, 0, 1, 0), 10.0, 0.3
    path = dubins_airplane_path(start, goal, radius_m, gamma)
    assert path.category == "medium"
    assert path.flight_path_rad == pytest.approx(math.atan(1 / (2 * math.pi * radius_m)), rel=1e-9)
    check_geometry(path, start, goal, radius_m, gamma)
    assert owen_paths([[list(start), list(goal), radius_m, gamma]]) == [None]


def test_against_ompl_owen_state_space():
    """OMPL as the independent computation over 300 random pose pairs: the same case, the same
    length — to 1e-6 at low altitude, and to OMPL's own root tolerance (it accepts a horizontal
    mismatch of 1e-5/tan γ̄, i.e. 1e-5/sin γ̄ in 3-D) at medium and high altitude. Where OMPL's
    root search fails it returns no path; our medium path is inexact (shallower than γ̄) only there."""
    rng = np.random.default_rng(11)
    cases = []
    for k in range(300):
        start = [*rng.uniform(-100, 100, 2), rng.uniform(-50, 50), rng.uniform(-4, 4)]
        goal = [*rng.uniform(-100, 100, 2), 0.0, rng.uniform(-4, 4)]
        radius_m, gamma = float(rng.uniform(5, 30)), float(rng.uniform(0.1, 0.5))
        # A third each of low, medium and high altitude: climbs of u L tan γ̄ for u in (0, 1),
        # (1, 1 + 2πR/L) and beyond, up or down.
        planar_m = dubins_length_m((start[0], start[1], start[3]), (goal[0], goal[1], goal[3]), radius_m)
        bounds = [(0.0, 1.0), (1.0, 1.0 + 2 * math.pi * radius_m / planar_m), (1.0 + 2 * math.pi * radius_m / planar_m, 4.0 + 2 * math.pi * radius_m / planar_m)][k % 3]
        goal[2] = start[2] + rng.choice([-1.0, 1.0]) * rng.uniform(*bounds) * planar_m * math.tan(gamma)
        cases.append([start, goal, radius_m, gamma])
    oracle = owen_paths(cases)
    compared = {"low": 0, "medium": 0, "high": 0}
    for (start, goal, radius_m, gamma), theirs in zip(cases, oracle):
        ours = dubins_airplane_path(start, goal, radius_m, gamma)
        exact = ours.category == "low" or math.isclose(abs(ours.flight_path_rad), gamma, rel_tol=1e-12)
        if theirs is None:
            assert ours.category != "low"
            continue
        assert exact, (start, goal, radius_m, gamma)
        assert theirs["category"] == OMPL_CATEGORY[ours.category]
        assert theirs["phi_rad"] >= 0.0  # OMPL adds φ, not |φ|, to its medium length: a negative φ would be a wrong length
        tolerance = 1e-6 if ours.category == "low" else 1e-5 / math.sin(gamma) + 1e-9
        assert ours.length_m == pytest.approx(theirs["length_m"], abs=tolerance)
        compared[ours.category] += 1
    assert min(compared.values()) >= 60, compared


def test_coincident_poses_give_the_path_of_length_zero():
    for goal in ((1.0, 2.0, 3.0, 0.5), (1.0, 2.0, 3.0, 0.5 + 2.0 * math.pi)):
        path = dubins_airplane_path((1.0, 2.0, 3.0, 0.5), goal, 10.0, 0.3)
        assert path.category == "low" and path.length_m == 0.0 and path.flight_path_rad == 0.0
        poses = path.sample(1.0)
        assert poses.shape == (2, 4) and np.allclose(poses[:, :3], [1.0, 2.0, 3.0], atol=1e-12)


@pytest.mark.parametrize("turn", [1, -1])
def test_a_goal_on_the_turning_circle_above_the_start_is_one_climbing_arc(turn):
    """The 2-D path is a single arc of angle α (its straight's p² comes out as ±1e-16, zero); a
    climb within R α tan γ̄ is that arc flown at γ = atan(Δz/(R α)): a helix piece of length
    √((R α)² + Δz²)."""
    radius_m, gamma, angle = 12.0, 0.3, 2.1
    start = (5.0, -3.0, 10.0, 0.4)
    centre = (start[0] - turn * radius_m * math.sin(start[3]), start[1] + turn * radius_m * math.cos(start[3]))
    heading = start[3] + turn * angle
    climb_m = 0.5 * radius_m * angle * math.tan(gamma)
    goal = (centre[0] + turn * radius_m * math.sin(heading), centre[1] - turn * radius_m * math.cos(heading),
            start[2] + climb_m, heading)
    path = dubins_airplane_path(start, goal, radius_m, gamma)
    assert path.category == "low" and len(path.segments()) == 1
    assert path.length_m == pytest.approx(math.hypot(radius_m * angle, climb_m), abs=1e-9)
    assert path.flight_path_rad == pytest.approx(math.atan(climb_m / (radius_m * angle)), abs=1e-12)
    check_geometry(path, start, goal, radius_m, gamma)


def test_bad_input_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match="max_flight_path_rad"):
        dubins_airplane_path((0, 0, 0, 0), (1, 1, 1, 0), 1.0, 0.0)
    with pytest.raises(ValueError, match="goal"):
        dubins_airplane_path((0, 0, 0, 0), (1, 1, 0), 1.0, 0.2)
