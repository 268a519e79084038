"""Altitude layers over committed references (`collision_avoidance.layers`): the parts against
independent oracles, and the plan's certificate against a dense resampling of the references.

- `layer_altitudes` against SciPy's SLSQP on the same least-squares problem with the gap constraints.
- The vertical law from random states: within its budgets, and within ε_z of the layer by the
  move time `move_times_s` gives for that distance, staying there.
- Plans of random straight-line traffic meeting at one point (any number of aircraft, any
  headings, head-on included), every pair's first encounter (horizontal range R_h) after the
  move time (the envelope, checked on the desired tracks): the references, resampled 20 times per step
  from their own double-integrator steps, keep every pair ≥ r̲ + 2e_h apart across or ≥ r̲ + 2e_z
  up or down at every instant, and every obstacle's axis ≥ r̲_ik + e_h; an encounter before the
  move time is refused, naming the pair.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from collision_avoidance import (DesiredTracks, LayerCertificateError, LayerSettings, Spheres, layer_altitudes, move_times_s,
                                 plan_layers, vertical_acceleration)

DT_S = 0.05
PAIR_MINIMUM_M = 9.0
SETTINGS = LayerSettings(lag_allowance_m=6.0)
NO_OBSTACLES = Spheres(np.zeros((0, 3)), np.zeros(0))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-100.0, 100.0, allow_nan=False), min_size=1, max_size=12), st.floats(1.0, 30.0))
def test_layers_are_the_nearest_ordered_altitudes_spaced_apart(altitudes, spacing):
    z = np.array(altitudes)
    layers = layer_altitudes(z, spacing)
    order = np.lexsort((np.arange(len(z)), z))
    assert np.all(np.diff(layers[order]) >= spacing - 1e-9)
    gaps = [{"type": "ineq", "fun": (lambda x, a=a, b=b: x[b] - x[a] - spacing)} for a, b in zip(order[:-1], order[1:])]
    oracle = minimize(lambda x: np.sum((x - z) ** 2), layers + 1.0, constraints=gaps, method="SLSQP",
                      options={"ftol": 1e-12, "maxiter": 500})
    assert np.sum((layers - z) ** 2) <= oracle.fun + 1e-6 * (1.0 + oracle.fun)


@settings(max_examples=80, deadline=None)
@given(st.floats(0.0, 150.0), st.sampled_from([1.0, -1.0]), st.floats(0.0, 1.0))
def test_the_vertical_law_reaches_its_layer_by_the_move_time_within_its_budgets(distance_m, side, start_fraction):
    """From any point between the desired altitude (D from the layer) and the layer, at rest."""
    error, rate = side * distance_m * start_fraction, 0.0
    arrival = move_times_s(SETTINGS, np.array([distance_m]), DT_S)[0]
    for k in range(int(math.ceil(arrival / DT_S)) + int(20.0 / DT_S)):
        a = float(vertical_acceleration(SETTINGS, error, rate, 0.0, DT_S))
        assert -SETTINGS.descent_mps2 - 1e-12 <= a <= SETTINGS.climb_mps2 + 1e-12
        assert abs(rate) <= SETTINGS.vertical_speed_mps + 1e-9
        error, rate = error + rate * DT_S + 0.5 * a * DT_S ** 2, rate + a * DT_S
        if (k + 1) * DT_S >= arrival - 1e-9:
            assert abs(error) <= SETTINGS.layer_tolerance_m + 1e-9, f"{abs(error):.3f} m from the layer at {(k + 1) * DT_S:.2f} s"


def straight_tracks(starts_m: np.ndarray, velocities_mps: np.ndarray, steps: int) -> DesiredTracks:
    t = np.arange(steps + 2) * DT_S
    positions = starts_m[:, None, :] + t[None, :, None] * velocities_mps[:, None, :]
    velocities = np.repeat(velocities_mps[:, None, :], steps + 2, axis=1)
    return DesiredTracks(positions, velocities, np.zeros((len(starts_m), steps + 1, 3)))


def meeting(n: int, headings_rad, speeds_mps, meet_s: float, misses_m, altitudes_m):
    """n aircraft on straight lines through (near) one point at t = meet_s."""
    headings = np.asarray(headings_rad)
    velocities = np.stack((np.cos(headings), np.sin(headings), np.zeros(n)), axis=1) * np.asarray(speeds_mps)[:, None]
    across = np.stack((-np.sin(headings), np.cos(headings), np.zeros(n)), axis=1) * np.asarray(misses_m)[:, None]
    starts = across - meet_s * velocities
    starts[:, 2] = altitudes_m
    return starts, velocities


def first_encounter_s(starts_m, velocities_mps, range_m: float) -> float:
    """The first time two straight horizontal tracks come within `range_m` (s; inf if never)."""
    first = np.inf
    for i in range(len(starts_m)):
        for j in range(i + 1, len(starts_m)):
            p, v = (starts_m[i] - starts_m[j])[:2], (velocities_mps[i] - velocities_mps[j])[:2]
            a, b, c = v @ v, 2.0 * p @ v, p @ p - range_m ** 2
            if c <= 0.0:
                return 0.0
            if a > 0.0 and b * b - 4.0 * a * c >= 0.0 and (t := (-b - math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)) >= 0.0:
                first = min(first, t)
    return first


def resampled(plan, substeps: int = 20) -> np.ndarray:
    """The references between the samples, from each step's own double integrator (N×(K·substeps)×3)."""
    s = np.arange(substeps) / substeps * DT_S
    p, v, a = plan.positions_m[:, :-1], plan.velocities_mps[:, :-1], plan.accelerations_mps2[:, :-1]
    dense = p[:, :, None] + v[:, :, None] * s[None, None, :, None] + 0.5 * a[:, :, None] * s[None, None, :, None] ** 2
    return dense.reshape(len(p), -1, 3)


@settings(max_examples=20, deadline=None)
@given(st.integers(2, 16), st.data())
def test_a_plan_of_any_number_of_aircraft_meeting_at_once_keeps_every_pair_apart(n, data):
    spread = data.draw(st.lists(st.floats(-0.3, 0.3), min_size=n, max_size=n))  # headings spread round the circle
    headings = data.draw(st.floats(0.0, 2 * math.pi)) + 2 * math.pi * (np.arange(n) + np.array(spread)) / n
    speeds = data.draw(st.lists(st.floats(150.0, 250.0), min_size=n, max_size=n))
    misses = data.draw(st.lists(st.floats(-3.0, 3.0), min_size=n, max_size=n))
    altitudes = data.draw(st.lists(st.floats(-5.0, 5.0), min_size=n, max_size=n))
    move_s = float(move_times_s(SETTINGS, np.array([n * SETTINGS.layer_spacing_m(PAIR_MINIMUM_M) + 10.0]), DT_S)[0])
    meet_s = move_s + 4.0
    starts, velocities = meeting(n, headings, speeds, meet_s, misses, altitudes)
    assume(first_encounter_s(starts, velocities, SETTINGS.horizontal_range_m(PAIR_MINIMUM_M)) >= move_s)  # the envelope
    plan = plan_layers(straight_tracks(starts, velocities, int((meet_s + 6.0) / DT_S)), NO_OBSTACLES, PAIR_MINIMUM_M, [], DT_S,
                       SETTINGS, tuple(f"uav{i + 1}" for i in range(n)))
    dense = resampled(plan)
    for i in range(n):
        for j in range(i + 1, n):
            across = np.linalg.norm(dense[i, :, :2] - dense[j, :, :2], axis=1) - (PAIR_MINIMUM_M + 2 * SETTINGS.lag_allowance_m)
            up = np.abs(dense[i, :, 2] - dense[j, :, 2]) - (PAIR_MINIMUM_M + 2 * SETTINGS.vertical_lag_allowance_m)
            worst = int(np.argmin(np.maximum(across, up)))
            assert max(across[worst], up[worst]) >= 0.0, f"uav{i + 1}-uav{j + 1}: {across[worst]:.2f} m across, {up[worst]:.2f} m up"
    assert np.ptp(plan.layers_m) <= (n - 1) * SETTINGS.layer_spacing_m(PAIR_MINIMUM_M) + 10.0 + 1e-6


def test_a_plan_without_encounters_is_the_desired_trajectory_itself():
    starts, velocities = meeting(3, [0.0, 0.0, 0.0], [200.0] * 3, 5.0, [-200.0, 0.0, 200.0], [0.0] * 3)
    tracks = straight_tracks(starts, velocities, 200)
    plan = plan_layers(tracks, NO_OBSTACLES, PAIR_MINIMUM_M, [], DT_S, SETTINGS, ("a", "b", "c"))
    assert not plan.engaged.any()
    assert np.array_equal(plan.positions_m, tracks.positions_m[:, :-1])
    assert np.array_equal(plan.velocities_mps, tracks.velocities_mps[:, :-1])


def test_an_encounter_before_the_move_time_is_refused_naming_the_pair():
    starts, velocities = meeting(2, [0.0, math.pi], [200.0, 200.0], 1.0, [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(LayerCertificateError, match="uav1 and uav2 apart"):
        plan_layers(straight_tracks(starts, velocities, 100), NO_OBSTACLES, PAIR_MINIMUM_M, [], DT_S, SETTINGS, ("uav1", "uav2"))


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 2 * math.pi), st.floats(-20.0, 20.0), st.floats(10.0, 25.0), st.floats(150.0, 250.0))
def test_a_planned_reference_keeps_clear_of_an_obstacle_on_its_path(heading, offset_m, radius_m, speed):
    """One obstacle up to 20 m off the desired line, met 8 s in: the horizontal reference keeps
    r̲_ik + e from its axis (the obstacle avoided as a vertical cylinder)."""
    starts, velocities = meeting(1, [heading], [speed], 8.0, [offset_m], [0.0])
    obstacle = Spheres(np.array([[0.0, 0.0, 5.0]]), np.array([radius_m]))
    minimum = 3.0 * (1.5 + radius_m)
    plan = plan_layers(straight_tracks(starts, velocities, 320), obstacle, PAIR_MINIMUM_M, [minimum], DT_S, SETTINGS, ("uav1",))
    clearance = np.linalg.norm(resampled(plan)[0, :, :2], axis=1).min()
    assert clearance >= minimum + SETTINGS.lag_allowance_m
    assert plan.fallbacks[0] == 0
