"""Paper 000's metrics (swarm_analysis.paper000) against closed forms on synthetic samples."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarm_analysis import paper000

CENTRE = (10.0, -20.0, 100.0)
RADIUS = 150.0


def circle(polar_rad, radius_m: float = RADIUS) -> np.ndarray:
    polar = np.asarray(polar_rad, dtype=float)
    return np.stack([CENTRE[0] + radius_m * np.cos(polar), CENTRE[1] + radius_m * np.sin(polar), np.full(polar.shape, CENTRE[2])],
                    axis=-1)


@given(st.floats(-math.pi, math.pi), st.sampled_from([1, -1]))
def test_the_tangent_course_is_the_course_of_motion_on_the_circle(polar, direction):
    velocity = direction * np.array([-math.sin(polar), math.cos(polar)])
    course = paper000.orbit_tangent_course_rad(circle(polar), CENTRE, direction)
    assert math.remainder(float(course) - math.atan2(velocity[0], velocity[1]), 2.0 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_course_deviation_is_zero_on_the_orbit_and_unwrapped_through_a_turn_round():
    t = np.linspace(0.0, 100.0, 2001)
    polar = -0.1 * t  # clockwise at 15 m/s on a 150 m circle
    positions = circle(polar)
    tangent = paper000.orbit_tangent_course_rad(positions, CENTRE, -1)
    np.testing.assert_allclose(paper000.course_deviation_rad(tangent, positions, CENTRE, -1), 0.0, atol=1e-12)
    loop = tangent + 0.08 * t  # a steady extra turn: 8 rad over the flight, more than one full loop
    deviation = paper000.course_deviation_rad(loop, positions, CENTRE, -1)
    np.testing.assert_allclose(deviation, 0.08 * t, atol=1e-9)
    assert paper000.max_course_deviation_rad(deviation) == pytest.approx(8.0) and 8.0 >= math.pi


def test_path_error_is_the_signed_distance_to_the_orbit():
    positions = np.stack([circle(0.3, RADIUS + 12.0), circle(2.0, RADIUS - 5.0)])
    np.testing.assert_allclose(paper000.path_error_m(positions, CENTRE, RADIUS), [12.0, -5.0], atol=1e-9)


def test_the_integrals_of_absolute_values():
    """Piecewise-linear samples with sign changes at samples: the trapezoid rule is exact.
    ∫₀¹⁰ |t − 4| dt = 8 + 18 = 26 and ∫₀¹⁰ 3 dt = 30."""
    t = np.linspace(0.0, 10.0, 101)
    assert paper000.integral_course(t, t - 4.0, np.full_like(t, -3.0)) == pytest.approx(56.0)
    assert paper000.integral_path(t, -(t - 4.0), np.full_like(t, 3.0)) == pytest.approx(56.0)


def test_control_effort_wraps_the_course_error_and_divides_by_the_loop_rate():
    """Errors 0.2 and (2π − 0.1 ≡ −0.1) for 10 s at α_χ = 0.5/s: U = (0.2 + 0.1)·10/0.5 = 6."""
    t = np.linspace(0.0, 10.0, 11)
    course = np.linspace(-3.0, 3.0, 11)
    effort = paper000.control_effort(t, course + 0.2, course, course + 2.0 * math.pi - 0.1, course, 0.5)
    assert effort == pytest.approx(6.0)
    with pytest.raises(ValueError, match="course_loop_rate_per_s = 0.0"):
        paper000.control_effort(t, course, course, course, course, 0.0)


def test_chi_sum_adds_the_one_sided_extents_of_both_aircraft():
    t = np.linspace(0.0, 2.0 * math.pi, 401)
    swinging = 0.5 * np.sin(t)                # +0.5 and −0.5: extent 1.0
    one_sided = 0.2 + 0.2 * np.sin(t) ** 2    # 0.2 to 0.4, never negative: extent 0.4
    assert paper000.chi_sum(swinging, one_sided) == pytest.approx(1.4)
    assert paper000.one_sided_extent_rad(-one_sided) == pytest.approx(0.4)


def test_separations():
    """Two aircraft on crossing straight lines: |Δp + Δv t| is smallest at t* = −Δp·Δv/|Δv|²."""
    t = np.linspace(0.0, 20.0, 20001)
    a = np.stack([12.0 * t, np.zeros_like(t), np.zeros_like(t)], axis=1)
    b = np.stack([100.0 + 0.0 * t, -80.0 + 10.0 * t, np.full_like(t, 30.0)], axis=1)  # its altitude does not count
    dp, dv = np.array([-100.0, 80.0]), np.array([12.0, -10.0])
    closest = np.linalg.norm(dp - dp.dot(dv) / dv.dot(dv) * dv)
    assert paper000.min_separation_m(np.stack([a, b], axis=1)) == pytest.approx(closest, abs=1e-3)
    np.testing.assert_allclose(paper000.separation_m(a[:1], b[:1]), [math.hypot(100.0, 80.0)])


def test_settling_and_the_time_to_reform():
    t = np.arange(10.0)
    assert paper000.settled_from(t, [False, True, False, True, True, True, True, True, True, True]) == 3.0
    assert paper000.settled_from(t, [True] * 9 + [False]) is None
    path = np.zeros((10, 2))
    phase = np.zeros((10, 2))
    phase[:6, 1] = 0.5  # aircraft 2 reaches its slot at t = 6
    path[4, 0] = 3.0    # aircraft 1 off the orbit at t = 4
    assert paper000.time_to_reform_s(t, path, phase, 1.0, 0.1, start_s=2.0) == 4.0
    phase[-1, 0] = 1.0
    assert paper000.time_to_reform_s(t, path, phase, 1.0, 0.1, start_s=2.0) is None


def test_the_manoeuvre_window():
    n = 20
    avoiding = np.zeros(n, bool)
    avoiding[5:9] = True
    error = np.zeros((n, 2))
    error[9:13, 1] = 4.0           # still off the orbit after the avoidance ends, back at 13
    deviation = np.zeros((n, 2))
    deviation[13, 0] = 2.0 * math.pi  # a full loop is back on the tangent course
    assert paper000.manoeuvre_window(np.arange(n), avoiding, error, deviation, 1.0, 0.1) == (5, 13)
    assert paper000.manoeuvre_window(np.arange(n), np.zeros(n, bool), error, deviation, 1.0, 0.1) is None


def test_table_1_as_printed():
    assert paper000.PAPER_TABLE_1["apffcm"] == paper000.Table1Row(62.38, 798.1, 43.76, 4.69)
    assert paper000.PAPER_TABLE_1["standard_apf"] == paper000.Table1Row(107.42, 966.1, None, 7.76)
