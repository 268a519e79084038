"""The log-type potential of paper 001 §3.2 and the FIRAS potential of paper 000 eq. (2):
closed forms, shape, and gradients against central finite differences."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from collision_avoidance import (SafetyMargins, Spheres, firas_gradient, firas_potential, log_potential,
                                 log_potential_gradient)

INNER_M, OUTER_M = 3.0, 10.0
STEP_M = 1e-6

unit_interval = st.floats(0.01, 0.99)
directions = st.tuples(st.floats(0.0, 2 * np.pi), st.floats(-1.0, 1.0)).map(
    lambda a: np.array([np.sqrt(1 - a[1] ** 2) * np.cos(a[0]), np.sqrt(1 - a[1] ** 2) * np.sin(a[0]), a[1]]))


def central_difference(f, position: np.ndarray) -> np.ndarray:
    return np.array([(f(position + STEP_M * e) - f(position - STEP_M * e)) / (2 * STEP_M) for e in np.eye(3)])


def point_at(distance_m: float, direction: np.ndarray, centre_m: np.ndarray) -> np.ndarray:
    return centre_m + distance_m * direction / np.linalg.norm(direction)


def test_log_potential_closed_form():
    d = 5.0  # ln((5 − 3)/7) + (10 − 5)/(5 − 3)
    assert log_potential(d, INNER_M, OUTER_M) == pytest.approx(math.log(2.0 / 7.0) + 2.5)


def test_log_potential_is_zero_on_and_beyond_the_outer_boundary_and_infinite_inside_the_inner_one():
    np.testing.assert_array_equal(log_potential([OUTER_M, 10.5, 1e6], INNER_M, OUTER_M), 0.0)
    np.testing.assert_array_equal(log_potential([INNER_M, 1.0, 0.0], INNER_M, OUTER_M), np.inf)
    assert log_potential(INNER_M + 1e-9, INNER_M, OUTER_M) > 1e8


@given(unit_interval, unit_interval)
def test_log_potential_is_positive_in_the_band_and_grows_as_the_distance_shrinks(a, b):
    near, far = sorted((INNER_M + a * (OUTER_M - INNER_M), INNER_M + b * (OUTER_M - INNER_M)))
    phi_near, phi_far = log_potential([near, far], INNER_M, OUTER_M)
    assert phi_far > 0.0
    assert phi_near >= phi_far
    if far - near > 1e-6:
        assert phi_near > phi_far


def test_log_potential_is_c1_across_the_outer_boundary():
    centre = np.zeros(3)
    just_inside = log_potential_gradient(point_at(OUTER_M - 1e-7, np.array([1.0, 0, 0]), centre), [centre],
                                         INNER_M, OUTER_M)
    assert np.linalg.norm(just_inside) < 1e-8
    assert log_potential(OUTER_M - 1e-4, INNER_M, OUTER_M) < 1e-9  # Φ ≈ (r̄ − d)²/(2 Δr²)


@given(unit_interval, directions)
def test_log_potential_gradient_matches_finite_differences(fraction, direction):
    centre = np.array([100.0, -20.0, 50.0])
    position = point_at(INNER_M + fraction * (OUTER_M - INNER_M), direction, centre)
    gradient = log_potential_gradient(position, [centre], INNER_M, OUTER_M)[0]
    numeric = central_difference(lambda p: log_potential(np.linalg.norm(p - centre), INNER_M, OUTER_M), position)
    np.testing.assert_allclose(gradient, numeric, rtol=1e-5, atol=1e-6 * np.linalg.norm(gradient))
    assert gradient @ (position - centre) <= 0.0  # points towards the body: Φ falls away from it


def test_log_potential_gradient_of_several_bodies_and_outside_the_band():
    centres = np.array([[0.0, 0.0, 0.0], [20.0, 0.0, 0.0]])
    gradients = log_potential_gradient([5.0, 0.0, 0.0], centres, INNER_M, OUTER_M)
    np.testing.assert_allclose(gradients[0], [(5.0 - 10.0) / 2.0 ** 2, 0, 0])
    np.testing.assert_array_equal(gradients[1], 0.0)  # 15 m away: beyond r̄


def test_log_potential_gradient_inside_the_minimum_safe_distance_is_an_error():
    with pytest.raises(ValueError, match="minimum safe distance"):
        log_potential_gradient([1.0, 0.0, 0.0], [[0.0, 0.0, 0.0]], INNER_M, OUTER_M)


def test_obstacle_shells_use_the_obstacle_radius():
    margins = SafetyMargins(eps_min=1.2, eps_max=3.0)
    inner, outer = margins.shells(own_radius_m=5.0, radii_m=[15.0, 5.0])  # an obstacle, then an aircraft
    np.testing.assert_allclose(inner, [1.2 * 20.0, 1.2 * 10.0])
    np.testing.assert_allclose(outer, [3.0 * 20.0, 3.0 * 10.0])


@pytest.mark.parametrize("eps_min, eps_max", [(1.0, 3.0), (2.0, 2.0), (0.5, 3.0), (1.5, math.inf)])
def test_safety_margins_reject_impossible_values(eps_min, eps_max):
    with pytest.raises(ValueError, match="eps_min"):
        SafetyMargins(eps_min, eps_max)


def test_spheres_validate_their_input():
    assert len(Spheres.none()) == 0
    assert Spheres([[1.0, 2.0, 3.0]], [4.0]).centres_m.shape == (1, 3)
    with pytest.raises(ValueError, match="radii"):
        Spheres([[0.0, 0.0, 0.0]], [1.0, 2.0])
    with pytest.raises(ValueError, match="finite"):
        Spheres([[0.0, np.nan, 0.0]], [1.0])
    with pytest.raises(ValueError, match="radii"):
        Spheres([[0.0, 0.0, 0.0]], [0.0])
    with pytest.raises(ValueError, match="k×3"):
        Spheres([[0.0, 0.0]], [1.0])


def test_firas_closed_form_and_influence_distance():
    assert firas_potential(2.0, gain=3.0, influence_m=4.0) == pytest.approx(0.5 * 3.0 * (0.5 - 0.25) ** 2)
    np.testing.assert_array_equal(firas_potential([4.0, 5.0], gain=3.0, influence_m=4.0), 0.0)


@given(st.floats(0.5, 7.9), directions)
def test_firas_gradient_matches_finite_differences(distance_m, direction):
    centre = np.array([-3.0, 4.0, 1.0])
    position = point_at(distance_m, direction, centre)
    gradient = firas_gradient(position, [centre], gain=2.0, influence_m=8.0)[0]
    numeric = central_difference(lambda p: firas_potential(np.linalg.norm(p - centre), 2.0, 8.0), position)
    np.testing.assert_allclose(gradient, numeric, rtol=1e-5, atol=1e-7)


def test_firas_gradient_at_the_body_itself_is_an_error():
    with pytest.raises(ValueError, match="no direction"):
        firas_gradient([1.0, 1.0, 1.0], [[1.0, 1.0, 1.0]], gain=1.0, influence_m=5.0)
