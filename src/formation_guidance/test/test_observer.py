"""The finite-time FWNN disturbance observer (paper 001 §3.1, eq. 10-20) on a point mass.

Plant, written here so that formation_guidance needs no simulator: a 200 kg point mass in a
coordinated turn, p' = v, v' = u/m − g ẑ + d(t), with the known input u = m (g ẑ + Ω ẑ × v) that
would hold a 200 m/s, Ω = 0.1 rad/s level turn without d. The observer is told the known
acceleration u/m − g ẑ and measures p; d is the paper's disturbance of aircraft i (§4)
d = [3 sin(0.3t + iπ/6), 4 cos(0.4t + iπ/6), 5 sin(0.5t + iπ/6)] m/s². The turn sweeps the
velocity, the networks' input, across their rule grid. Plant integrated by RK4 with the input held
over each 10 ms step; the observer starts with a velocity error of (2, −2, 1) m/s.

Comparison protocol (Fig. 10): both observers have the same gains κ₁, κ₂, ξ₁, η and their rules on
the same velocity grid; each gets the learning rate υ that gives the same adaptation gain
υ ‖ϑ(v̂₀)‖² = 800 m/s³ at the start. That gain sets the linearised error loop (s³ + κ₁s² + κ₂s + υ‖ϑ‖²
for ξ₁ → 1); with one υ for both, the comparison would only compare how the two bases are scaled.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_guidance.observer import (FiniteTimeDisturbanceObserver, FuzzyWaveletNetwork, NeuralNetworkObserver,
                                         ObserverGains, RadialBasisNetwork, mexican_hat, tanh_power)

DT_S = 0.01
MASS_KG = 200.0
GRAVITY_MPS2 = np.array([0.0, 0.0, 9.81])
UP = np.array([0.0, 0.0, 1.0])
SPEED_MPS = 200.0
TURN_RATE_RADPS = 0.1
VELOCITY_ERROR_MPS = np.array([2.0, -2.0, 1.0])
GRID_LOWER_MPS, GRID_UPPER_MPS, RULES_PER_INPUT = (-250.0, -250.0, -50.0), (250.0, 250.0, 50.0), 3
ADAPTATION_GAIN = 800.0  # υ ‖ϑ(v̂₀)‖², m/s³


def paper_disturbance(aircraft: int):
    phase = aircraft * math.pi / 6.0
    return lambda t: np.array([3.0 * math.sin(0.3 * t + phase), 4.0 * math.cos(0.4 * t + phase),
                               5.0 * math.sin(0.5 * t + phase)])


def make_observer(observer_class, position_m, velocity_mps, adaptation_gain=ADAPTATION_GAIN):
    network = observer_class.network_class.on_grid(GRID_LOWER_MPS, GRID_UPPER_MPS, RULES_PER_INPUT)
    basis = network.basis(np.asarray(velocity_mps, float))
    gains = ObserverGains(position_gain_mps=20.0, velocity_gain_mps2=40.0, exponent=0.9,
                          learning_rate=adaptation_gain / float(basis @ basis), leakage_per_s=0.1)
    return observer_class(gains, network, position_m, velocity_mps)


@dataclass(frozen=True)
class Flight:
    """Γ_x (m), Γ_v (m/s), Γ_w (m/s²) after every step, and the largest |ŵ| component seen."""

    times_s: np.ndarray
    gamma_x: np.ndarray
    gamma_v: np.ndarray
    gamma_w: np.ndarray
    largest_estimate_mps2: float

    def settling_time_s(self, errors: np.ndarray, bound: float) -> float:
        """The first time from which the error stays below the bound to the end of the flight."""
        above = np.flatnonzero(errors >= bound)
        if above.size == 0:
            return 0.0
        return math.inf if above[-1] == errors.size - 1 else float(self.times_s[above[-1] + 1])

    def steady_max(self, errors: np.ndarray, from_s: float) -> float:
        return float(errors[self.times_s >= from_s].max())


def fly(observer_class, disturbance, duration_s=20.0, velocity_error_mps=VELOCITY_ERROR_MPS,
        adaptation_gain=ADAPTATION_GAIN) -> Flight:
    position, velocity = np.zeros(3), np.array([SPEED_MPS, 0.0, 0.0])
    observer = make_observer(observer_class, position, velocity + velocity_error_mps, adaptation_gain)

    def derivative(t, state, known_acceleration):
        return np.concatenate([state[3:], known_acceleration + disturbance(t)])

    steps = int(round(duration_s / DT_S))
    errors, largest = np.empty((steps, 4)), 0.0
    for k in range(steps):
        t = k * DT_S
        thrust_lift_n = MASS_KG * (GRAVITY_MPS2 + TURN_RATE_RADPS * np.cross(UP, velocity))
        known_acceleration = thrust_lift_n / MASS_KG - GRAVITY_MPS2
        estimate = observer.step(position, known_acceleration, DT_S)
        state = np.concatenate([position, velocity])
        k1 = derivative(t, state, known_acceleration)
        k2 = derivative(t + DT_S / 2, state + DT_S / 2 * k1, known_acceleration)
        k3 = derivative(t + DT_S / 2, state + DT_S / 2 * k2, known_acceleration)
        k4 = derivative(t + DT_S, state + DT_S * k3, known_acceleration)
        state = state + DT_S / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        position, velocity = state[:3], state[3:]
        gammas = observer.estimation_errors(position, velocity, disturbance(t + DT_S))
        errors[k] = (t + DT_S, gammas.position_m, gammas.velocity_mps, gammas.disturbance_mps2)
        largest = max(largest, float(np.abs(estimate.disturbance_mps2).max()))
    return Flight(errors[:, 0], errors[:, 1], errors[:, 2], errors[:, 3], largest)


@functools.lru_cache(maxsize=None)
def paper_flight(observer_class, aircraft: int) -> Flight:
    return fly(observer_class, paper_disturbance(aircraft))


# --- building blocks -------------------------------------------------------------------------

def test_tanh_power_is_odd_bounded_and_a_signed_power_near_zero():
    x = np.linspace(-20.0, 20.0, 401)
    y = tanh_power(x, 0.7)
    np.testing.assert_allclose(y, -tanh_power(-x, 0.7))
    assert np.all(np.abs(y) <= 1.0)
    assert tanh_power(np.array([1e-4]), 0.7)[0] == pytest.approx(1e-4**0.7, rel=1e-6)
    assert tanh_power(np.array([0.0]), 0.7)[0] == 0.0


def test_mexican_hat_values():
    assert mexican_hat(np.array([0.0]))[0] == 1.0
    np.testing.assert_allclose(mexican_hat(np.array([-1.0, 1.0])), 0.0, atol=1e-15)
    assert mexican_hat(np.array([math.sqrt(3.0)]))[0] == pytest.approx(-2.0 * math.exp(-1.5))  # its minimum


def test_fuzzy_wavelet_basis_closed_form_for_two_rules_on_one_input():
    network = FuzzyWaveletNetwork(centres=[[0.0], [1.0]], widths=[[1.0], [1.0]], translations=[[0.0], [1.0]],
                                  dilations=[[2.0], [2.0]])
    strengths = np.array([1.0, math.exp(-1.0)]) / (1.0 + math.exp(-1.0))
    np.testing.assert_allclose(network.firing_strengths(np.array([0.0])), strengths)
    np.testing.assert_allclose(network.basis(np.array([0.0])), strengths * [1.0, 0.75 * math.exp(-0.125)])


def test_firing_strengths_are_normalised_even_far_outside_the_grid():
    network = FuzzyWaveletNetwork.on_grid(GRID_LOWER_MPS, GRID_UPPER_MPS, RULES_PER_INPUT)
    assert network.basis(np.zeros(3)).shape == (27 * 3,)
    for speed in ([200.0, 0.0, 0.0], [1e6, -1e6, 1e4]):
        strengths = network.firing_strengths(np.array(speed))
        assert np.all(np.isfinite(strengths)) and strengths.sum() == pytest.approx(1.0)
    assert np.argmax(network.firing_strengths(np.array([1e6, -1e6, 1e4]))) == np.argmin(
        np.linalg.norm(network.centres - [250.0, -250.0, 50.0], axis=1))


def test_radial_basis_closed_form():
    network = RadialBasisNetwork(centres=[[0.0, 0.0], [1.0, 2.0]], widths=[[1.0, 1.0], [2.0, 2.0]])
    np.testing.assert_allclose(network.basis(np.array([1.0, 0.0])), [math.exp(-1.0), math.exp(-1.0)])


def test_weight_update_is_eq_19():
    network = RadialBasisNetwork(centres=[[0.0]], widths=[[1.0]])
    network.weights[:] = [[1.0, -2.0, 0.5]]
    basis, signal = np.array([0.5]), np.array([0.3, -0.4, 0.0])
    network.adapt(basis, signal, learning_rate=10.0, leakage=2.0, dt=0.01)
    expected = [[1.0, -2.0, 0.5]] + 0.01 * (-10.0 * np.outer(basis, signal) - 2.0 * 0.5 * np.array([[1.0, -2.0, 0.5]]))
    np.testing.assert_allclose(network.weights, expected)


# --- parameters and inputs -------------------------------------------------------------------

VALID_GAINS = dict(position_gain_mps=20.0, velocity_gain_mps2=40.0, exponent=0.9, learning_rate=100.0,
                   leakage_per_s=0.1)


@pytest.mark.parametrize("name, value", [
    ("position_gain_mps", 0.0), ("position_gain_mps", -1.0), ("velocity_gain_mps2", 0.0),
    ("velocity_gain_mps2", math.nan), ("exponent", 0.5), ("exponent", 1.0), ("exponent", 0.3),
    ("learning_rate", 0.0), ("leakage_per_s", -0.1), ("leakage_per_s", math.inf)])
def test_theorem_2_constraints_are_enforced(name, value):
    with pytest.raises(ValueError, match=name):
        ObserverGains(**{**VALID_GAINS, name: value})


def test_second_exponent_follows_theorem_2():
    assert ObserverGains(**VALID_GAINS).velocity_exponent == pytest.approx(0.8)


def test_network_shapes_and_widths_are_checked():
    with pytest.raises(ValueError, match="widths"):
        FuzzyWaveletNetwork(centres=[[0.0, 0.0]], widths=[[1.0]])
    with pytest.raises(ValueError, match="dilations"):
        FuzzyWaveletNetwork(centres=[[0.0]], widths=[[1.0]], dilations=[[0.0]])
    with pytest.raises(ValueError, match="widths"):
        RadialBasisNetwork(centres=[[0.0]], widths=[[-1.0]])
    with pytest.raises(ValueError, match="rules_per_input"):
        RadialBasisNetwork.on_grid([0.0], [1.0], 1)


def test_each_observer_takes_its_own_network():
    with pytest.raises(TypeError, match="FuzzyWaveletNetwork"):
        FiniteTimeDisturbanceObserver(ObserverGains(**VALID_GAINS), RadialBasisNetwork([[0.0] * 3], [[1.0] * 3]),
                                      np.zeros(3), np.zeros(3))


def test_bad_measurement_is_rejected_and_changes_nothing():
    observer = make_observer(FiniteTimeDisturbanceObserver, np.zeros(3), [200.0, 0.0, 0.0])
    observer.step([1.0, 0.0, 0.0], np.zeros(3), DT_S)
    before, weights = observer.estimate, observer.network.weights.copy()
    for position, acceleration, dt in (([math.nan, 0.0, 0.0], np.zeros(3), DT_S), (np.zeros(2), np.zeros(3), DT_S),
                                       (np.zeros(3), [0.0, math.inf, 0.0], DT_S), (np.zeros(3), np.zeros(3), 0.0)):
        with pytest.raises(ValueError):
            observer.step(position, acceleration, dt)
    after = observer.estimate
    np.testing.assert_array_equal(after.position_m, before.position_m)
    np.testing.assert_array_equal(after.velocity_mps, before.velocity_mps)
    np.testing.assert_array_equal(observer.network.weights, weights)


# --- behaviour on the point mass -------------------------------------------------------------

# Regression pins, not derived bounds. Theorem 2 (paper 001) gives finite-time convergence of
# Γ_x, Γ_v, Γ_w into a neighbourhood whose radius grows with the networks' approximation error ε*,
# a constant the paper only assumes bounded; no number follows from it. The linearised loop of the
# module docstring (s³ + κ₁s² + κ₂s + υ‖ϑ‖²) gives about 0.16 m/s² of steady Γ_w on these sinusoids,
# but ignores the basis sweeping with the turn, which roughly doubles it. So the figures below are
# what was measured (at 105aeb9), each pin about 15-25 % above it:
# they record the behaviour and catch a change to it, and claim no more.
PINNED_SETTLE_GAMMA_W_S = 5.0     # measured 3.9-4.0 s into Γ_w < 0.5 m/s²
PINNED_SETTLE_GAMMA_V_S = 4.5     # measured 3.5-3.7 s into Γ_v < 0.2 m/s
PINNED_SETTLE_GAMMA_X_S = 4.5     # measured 3.5-3.7 s into Γ_x < 5 mm
PINNED_STEADY_GAMMA_W_MPS2 = 0.4  # measured ≤ 0.34 m/s² over 10-20 s (5 % of the 7 m/s² disturbance)
PINNED_STEADY_GAMMA_V_MPS = 0.12  # measured ≤ 0.093 m/s
PINNED_STEADY_GAMMA_X_M = 0.003   # measured ≤ 2.4 mm


@pytest.mark.parametrize("aircraft", [1, 2, 3, 4])
def test_regression_pin_fwnn_observer_errors_on_the_papers_disturbances(aircraft):
    """Records a measurement (see the pins above): the FWNN observer's settling times and steady
    errors on the paper's four disturbances."""
    flight = paper_flight(FiniteTimeDisturbanceObserver, aircraft)
    assert flight.settling_time_s(flight.gamma_w, 0.5) < PINNED_SETTLE_GAMMA_W_S
    assert flight.settling_time_s(flight.gamma_v, 0.2) < PINNED_SETTLE_GAMMA_V_S
    assert flight.settling_time_s(flight.gamma_x, 0.005) < PINNED_SETTLE_GAMMA_X_S
    assert flight.steady_max(flight.gamma_w, 10.0) < PINNED_STEADY_GAMMA_W_MPS2
    assert flight.steady_max(flight.gamma_v, 10.0) < PINNED_STEADY_GAMMA_V_MPS
    assert flight.steady_max(flight.gamma_x, 10.0) < PINNED_STEADY_GAMMA_X_M


def test_fwnn_and_plain_network_observers_compared_at_equal_adaptation_gain_report_no_clear_advantage():
    """Fig. 10's comparison, reported rather than asserted either way: which observer settles first
    depends on the band (at 0.5 m/s² the FWNN on all four aircraft, measured 3.9-4.0 s against
    4.3-4.7 s; at 0.4 m/s² aircraft 1 settles earlier with the plain network), and the plain
    network's steady error is no larger (0.28-0.29 against 0.29-0.34 m/s²). The paper claims the
    FWNN "significantly superior", with no figure; the tolerance stated here is a factor of 2 in
    steady error, and what is asserted is what is seen: neither observer has that advantage on any
    aircraft. Both converge: each settles into the 0.5 m/s² band within the FWNN's pin."""
    rows = []
    for aircraft in (1, 2, 3, 4):
        fwnn, plain = (paper_flight(cls, aircraft) for cls in (FiniteTimeDisturbanceObserver, NeuralNetworkObserver))
        rows.append((aircraft, fwnn.settling_time_s(fwnn.gamma_w, 0.5), plain.settling_time_s(plain.gamma_w, 0.5),
                     fwnn.steady_max(fwnn.gamma_w, 10.0), plain.steady_max(plain.gamma_w, 10.0)))
    table = "\n".join(f"aircraft {i}: settle(Γ_w<0.5) FWNN {tf:.2f} s, plain {tp:.2f} s; "
                      f"steady max Γ_w FWNN {sf:.3f}, plain {sp:.3f} m/s²" for i, tf, tp, sf, sp in rows)
    print("\n" + table)
    assert all(max(tf, tp) < PINNED_SETTLE_GAMMA_W_S for _, tf, tp, _, _ in rows), table
    assert all(0.5 < sf / sp < 2.0 for _, _, _, sf, sp in rows), table


def test_zero_disturbance_gives_a_near_zero_estimate():
    """Measured with the 2 m/s initial velocity error: Γ_w < 0.05 m/s² from 5.1 s, ≤ 0.008 m/s² after
    10 s; started on the true state the estimate never leaves 1e-8 m/s²."""
    def still(t):
        return np.zeros(3)

    flight = fly(FiniteTimeDisturbanceObserver, still, duration_s=15.0)
    assert flight.settling_time_s(flight.gamma_w, 0.05) < 6.0
    assert flight.steady_max(flight.gamma_w, 10.0) < 0.01
    exact = fly(FiniteTimeDisturbanceObserver, still, duration_s=5.0, velocity_error_mps=np.zeros(3))
    assert exact.gamma_w.max() < 1e-6 and exact.gamma_x.max() < 1e-6


def axis_triples(low: float, high: float):
    return st.tuples(*[st.floats(low, high)] * 3).map(np.array)


@pytest.mark.parametrize("observer_class", [FiniteTimeDisturbanceObserver, NeuralNetworkObserver])
@settings(max_examples=10, deadline=None)
@given(amplitude=axis_triples(0.0, 6.0), frequency=axis_triples(0.0, 1.0), phase=axis_triples(0.0, 2 * math.pi),
       velocity_error=axis_triples(-5.0, 5.0))
def test_estimates_stay_bounded_for_bounded_disturbances(observer_class, amplitude, frequency, phase,
                                                         velocity_error):
    """|d_j| ≤ 6 m/s² at up to 1 rad/s, initial velocity errors up to 5 m/s per axis. Measured over
    200 random cases (both observers): |ŵ| ≤ 36 m/s² (the transient), Γ_x ≤ 0.34 m, Γ_w ≤ 1.35 m/s²
    over 6-8 s."""
    flight = fly(observer_class, lambda t: amplitude * np.sin(frequency * t + phase), duration_s=8.0,
                 velocity_error_mps=velocity_error)
    assert flight.largest_estimate_mps2 < 60.0
    assert flight.gamma_x.max() < 1.0
    assert flight.steady_max(flight.gamma_w, 6.0) < 2.5
