"""PH quintics: the Pythagorean property, the Hermite data and the curvature tuning."""
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.polynomial import polynomial as P

from planner import NoRouteError, PHQuintic, tangent_from_angles, tuned_ph_quintic
from planner.ph import PLANAR_BRANCHES, _bernstein

point = st.tuples(*[st.floats(-100, 100)] * 3)
direction = st.tuples(st.floats(-0.6, 0.6), st.floats(-math.pi, math.pi))  # (θ, ψ)
speed = st.floats(20.0, 300.0)
branch = st.tuples(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi))


def speed_fit_residual(control_points: np.ndarray, degree: int = 4) -> float:
    """Largest deviation of |r'(q)| — computed from the Bézier control points alone — from its
    least-squares polynomial of `degree`, relative to its size."""
    q = np.linspace(0.0, 1.0, 60)
    speed = np.linalg.norm(_bernstein(5.0 * np.diff(control_points, axis=0), q), axis=1)
    fit = P.polyfit(q, speed, degree)
    return float(np.max(np.abs(P.polyval(q, fit) - speed)) / np.max(speed))


@settings(max_examples=60, deadline=None)
@given(point, direction, point, direction, speed, speed, branch)
def test_hodograph_length_is_a_quartic_and_the_hermite_data_hold(p0, a0, p5, a5, m0, m5, phases):
    assume(np.linalg.norm(np.subtract(p5, p0)) >= 1.0)  # ends (nearly) coincident are no route piece: pieces span metres or more
    t0, t5 = tangent_from_angles(*a0), tangent_from_angles(*a5)
    curve = PHQuintic(p0, t0, p5, t5, m0, m5, phases)
    b = curve.control_points
    scale = max(1.0, np.abs(b).max())
    # |r'(q)| is a polynomial (of degree 4): fitted to 1e-9, where a generic quintic is not.
    assert speed_fit_residual(b) < 1e-9
    # Eq. (20): b0, b5 the end points, r'(0) = m0 t0, r'(1) = m5 t5, so b1 = b0 + d0/5, b4 = b5 − d5/5.
    assert np.allclose(b[0], p0, atol=1e-12 * scale) and np.allclose(b[5], p5, atol=1e-9 * scale)
    assert np.allclose(b[1], np.add(p0, m0 * t0 / 5.0), atol=1e-9 * scale)
    assert np.allclose(b[4], np.subtract(p5, m5 * t5 / 5.0), atol=1e-9 * scale)
    assert np.allclose(curve.tangent(0.0), t0, atol=1e-9) and np.allclose(curve.tangent(curve.length_m), t5, atol=1e-9)
    # Arc length: the exact quintic against the chords of a dense sampling (independent).
    chords = np.linalg.norm(np.diff(curve.point(np.linspace(0.0, 1.0, 20001)), axis=0), axis=1).sum()
    assert curve.length_m == pytest.approx(chords, rel=1e-6)
    # The arc-length parametrisation inverts s(q).
    s = np.linspace(0.0, curve.length_m, 37)
    assert np.allclose(curve.arc_length_at(curve.parameter_at(s)), s, atol=1e-9 * curve.length_m)


def test_a_generic_quintic_fails_the_polynomial_speed_check():
    """The check above can fail: move b2 of a PH quintic and |r'| is no longer a polynomial."""
    curve = PHQuintic((0, 0, 0), (1, 0, 0), (100, 40, 10), (0, 1, 0), 120.0, 120.0)
    moved = curve.control_points.copy()
    moved[2] += (5.0, -3.0, 2.0)
    assert speed_fit_residual(curve.control_points) < 1e-12
    assert speed_fit_residual(moved) > 1e-4


def test_planar_data_give_planar_curves_and_four_branches():
    p0, p5 = (0.0, 0.0, 100.0), (200.0, 80.0, 100.0)
    t0, t5 = tangent_from_angles(0.0, 0.0), tangent_from_angles(0.0, 1.2)
    curves = [PHQuintic(p0, t0, p5, t5, 150.0, 150.0, b) for b in PLANAR_BRANCHES]
    for curve in curves:
        assert curve.planar and np.allclose(curve.control_points[:, 2], 100.0)
        assert curve.sample(5.0).shape[1] == 3
    # The four planar PH quintics of the same data are different curves.
    assert len({round(c.max_curvature_per_m, 9) for c in curves}) >= 3


@pytest.mark.parametrize("turn_rad, radius_m", [(0.3, 300.0), (1.2, 130.0), (2.4, 70.0)])
def test_tuning_meets_the_curvature_bound(turn_rad, radius_m):
    """Bounds the untuned curve (both tangent lengths equal to the chord) breaks."""
    p0, p5 = (0.0, 0.0, 0.0), (300.0, 100.0, 0.0)
    t0, t5 = tangent_from_angles(0.0, 0.0), tangent_from_angles(0.0, turn_rad)
    bound = 1.0 / radius_m
    chord_m = math.dist(p0, p5)
    assert PHQuintic(p0, t0, p5, t5, chord_m, chord_m).max_curvature_per_m > bound
    curve = tuned_ph_quintic(p0, t0, p5, t5, bound)
    assert curve.max_curvature_per_m < bound
    # Independent of the curvature formula: the tangent turns at most κ_max per metre of arc.
    s = curve.arc_lengths(0.5)
    tangents = curve.tangent(s)
    turning = np.arccos(np.clip(np.sum(tangents[1:] * tangents[:-1], axis=1), -1.0, 1.0))
    assert np.all(turning <= bound * np.diff(s) * (1.0 + 1e-6))
    assert np.allclose(curve.position(curve.length_m), p5, atol=1e-9)


def test_spatial_tuning_meets_the_bound_with_a_climb():
    p0, p5 = (0.0, 0.0, 0.0), (400.0, 150.0, 60.0)
    t0, t5 = tangent_from_angles(0.1, 0.0), tangent_from_angles(0.15, 1.0)
    curve = tuned_ph_quintic(p0, t0, p5, t5, 1.0 / 100.0)
    assert curve.max_curvature_per_m < 1.0 / 100.0
    assert not curve.planar and curve.sample(5.0).shape[1] == 4


def test_an_impossible_bound_is_a_clear_error():
    # A U-turn between points 20 m apart cannot be flown with turns of radius 1 km.
    with pytest.raises(NoRouteError, match="least max"):
        tuned_ph_quintic((0, 0, 0), (1, 0, 0), (0, 20, 0), (-1, 0, 0), 1.0 / 1000.0)


def test_chords_stay_within_their_error():
    curve = tuned_ph_quintic((0, 0, 0), (1, 0, 0), (300, 100, 0), (0, 1, 0), 1.0 / 80.0)
    error_m = 0.05
    lines = curve.segments(error_m)
    assert not curve.exact_segments
    assert np.allclose(lines[0].start_m, curve.start_m) and np.allclose(lines[-1].end_m, curve.end_m)
    dense = curve.position(curve.arc_lengths(0.2))
    for line in lines:
        ends = line.start_m, line.end_m
        inside = dense[(np.linalg.norm(dense - ends[0], axis=1) <= line.length_m) & (np.linalg.norm(dense - ends[1], axis=1) <= line.length_m)]
        offset = np.linalg.norm(np.cross(inside - ends[0], line.direction), axis=1)
        assert np.all(offset <= error_m * (1.0 + 1e-9))


def test_bad_input_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match="start_speed_m"):
        PHQuintic((0, 0, 0), (1, 0, 0), (10, 0, 0), (1, 0, 0), 0.0, 10.0)
    with pytest.raises(ValueError, match="goal_tangent"):
        PHQuintic((0, 0, 0), (1, 0, 0), (10, 0, 0), (0, 0, 0), 10.0, 10.0)
