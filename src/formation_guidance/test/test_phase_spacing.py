"""Phase spacing and the ordering rule (formation_guidance.phase_spacing) against closed forms; the
phase kinematics θ̇ = v/ρ of aircraft on the orbit integrated by scipy."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from collision_avoidance.apffcm import ordering_product
from formation_guidance.phase_spacing import PhaseSpacing, central_angle_rad, phase_angle_rad, required_ahead

CENTRE = (5.0, -7.0, 100.0)
RADIUS = 150.0
SPACING = PhaseSpacing(nominal_airspeed_mps=13.5, phase_gain_per_s=0.02, radius_m=RADIUS, min_airspeed_mps=10.0,
                       max_airspeed_mps=17.0)
angle = st.floats(-math.pi, math.pi)


def on_orbit(polar_rad: float) -> np.ndarray:
    return np.array([CENTRE[0] + RADIUS * math.cos(polar_rad), CENTRE[1] + RADIUS * math.sin(polar_rad), CENTRE[2]])


@given(angle, st.sampled_from([1, -1]))
def test_phase_grows_in_the_direction_of_motion(polar, direction):
    assert phase_angle_rad(on_orbit(polar), CENTRE, direction) == pytest.approx(direction * polar)
    later = on_orbit(polar + direction * 0.01)  # where the aircraft is a moment later
    assert central_angle_rad(phase_angle_rad(on_orbit(polar), CENTRE, direction), phase_angle_rad(later, CENTRE, direction)) > 0.0


def test_central_angles_are_taken_at_most_pi():
    assert central_angle_rad(0.0, math.radians(200.0)) == pytest.approx(math.radians(-160.0))
    assert central_angle_rad(math.radians(170.0), math.radians(-170.0)) == pytest.approx(math.radians(20.0))
    assert required_ahead(0.0, -math.pi / 2.0) and not required_ahead(-math.pi / 2.0, 0.0)
    assert not required_ahead(0.0, -3.0 * math.pi / 2.0), "270° ahead is 90° behind"


@given(angle, angle, st.sampled_from([1, -1]))
def test_the_triple_product_and_the_central_angle_agree(polar_i, polar_j, direction):
    """i ahead of j by α ∈ (0, π) ⟺ the oriented T_prod = ρ² sin α > 0 (paper 000's ordering rule)."""
    alpha = central_angle_rad(phase_angle_rad(on_orbit(polar_j), CENTRE, direction), phase_angle_rad(on_orbit(polar_i), CENTRE, direction))
    assume(1e-6 < abs(alpha) < math.pi - 1e-6)
    product = ordering_product(on_orbit(polar_i), on_orbit(polar_j), CENTRE, direction)
    assert product == pytest.approx(RADIUS**2 * math.sin(alpha), rel=1e-9, abs=1e-6)


@given(angle, st.floats(-10.0, 10.0))
def test_the_speed_law_and_its_limits(own_phase, error):
    speed = SPACING.airspeed_mps(error)
    assert speed == pytest.approx(min(max(13.5 + 0.02 * RADIUS * error, 10.0), 17.0))
    # Every neighbour exactly at its target central angle: no error, nominal speed.
    targets = [(own_phase + offset, offset) for offset in (-math.pi / 2.0, -math.pi, math.pi / 2.0)]
    assert SPACING.phase_error_rad(own_phase, targets) == pytest.approx(0.0, abs=1e-12)
    assert SPACING.airspeed_mps(0.0) == 13.5


def test_the_phase_error_is_the_mean_of_the_wrapped_errors():
    neighbours = [(0.5, 0.2), (-1.0, -1.5), (3.0, -3.0)]  # errors 0.3, 0.5 and wrap(6.0) = 6.0 − 2π
    assert PhaseSpacing.phase_error_rad(0.0, neighbours) == pytest.approx((0.3 + 0.5 + 6.0 - 2.0 * math.pi) / 3.0)
    assert PhaseSpacing.phase_error_rad(0.0, []) == 0.0


def relative_error(e0: float, times_s: np.ndarray) -> np.ndarray:
    """Two aircraft on the orbit, aircraft 2 required Δ* = −π/2 behind 1 (θ*_2 − θ*_1): the relative
    error e = θ_2 − θ_1 − Δ* flown with θ̇_k = v_k/ρ and each v_k from its own phase error."""
    offset = -math.pi / 2.0

    def rates(_t, theta):
        v1 = SPACING.airspeed_mps(SPACING.phase_error_rad(theta[0], [(theta[1], offset)]))
        v2 = SPACING.airspeed_mps(SPACING.phase_error_rad(theta[1], [(theta[0], -offset)]))
        return [v1 / RADIUS, v2 / RADIUS]

    solution = solve_ivp(rates, (0.0, times_s[-1]), [0.0, offset + e0], t_eval=times_s, rtol=1e-10, atol=1e-12, max_step=0.5)
    return solution.y[1] - solution.y[0] - offset


def test_two_aircraft_close_their_phase_error_exponentially():
    """Unsaturated, ė = −2 k_θ e: e(t) = e₀ e^{−2 k_θ t}."""
    e0 = 0.5  # k_θ ρ e₀ = 1.5 m/s < v_max − v_0 = 3.5 m/s: no saturation
    t = np.linspace(0.0, 100.0, 201)
    np.testing.assert_allclose(relative_error(e0, t), e0 * np.exp(-2.0 * 0.02 * t), rtol=1e-6, atol=1e-9)


def test_a_saturated_phase_error_closes_at_the_speed_difference_then_exponentially():
    """|k_θ ρ e| ≥ v_max − v_0: one flies v_max, the other v_min, and ė = −(v_max − v_min)/ρ until
    e = e_s = (v_max − v_0)/(k_θ ρ) at t_s = (e₀ − e_s) ρ/(v_max − v_min); then e_s e^{−2 k_θ (t − t_s)}."""
    e0 = 2.5
    e_s = (17.0 - 13.5) / (0.02 * RADIUS)
    t_s = (e0 - e_s) * RADIUS / (17.0 - 10.0)
    t = np.linspace(0.0, t_s + 60.0, 301)
    closed = np.where(t < t_s, e0 - (17.0 - 10.0) / RADIUS * t, e_s * np.exp(-2.0 * 0.02 * (t - t_s)))
    np.testing.assert_allclose(relative_error(e0, t), closed, atol=1e-6)


def test_a_gap_of_more_than_pi_is_closed_the_short_way():
    """e₀ = 200° is a −160° error: aircraft 2 closes the remaining 160° ahead rather than falling
    back 200°, so e rises monotonically to 360° (the same slot), never down to 0."""
    t = np.linspace(0.0, 300.0, 61)
    e = relative_error(math.radians(200.0), t)
    assert (np.diff(e) > 0.0).all()
    assert e[-1] == pytest.approx(2.0 * math.pi, abs=1e-3)


@pytest.mark.parametrize("kwargs, message", [
    ({"phase_gain_per_s": 0.0}, "phase_gain_per_s = 0.0"),
    ({"radius_m": -1.0}, "radius_m = -1.0"),
    ({"nominal_airspeed_mps": 20.0}, "nominal_airspeed_mps = 20.0"),
    ({"min_airspeed_mps": 0.0}, "min_airspeed_mps = 0.0"),
])
def test_bad_parameters_are_named(kwargs, message):
    base = {"nominal_airspeed_mps": 13.5, "phase_gain_per_s": 0.02, "radius_m": RADIUS, "min_airspeed_mps": 10.0,
            "max_airspeed_mps": 17.0}
    with pytest.raises(ValueError, match=message):
        PhaseSpacing(**{**base, **kwargs})
