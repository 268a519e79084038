"""swarm_analysis.circular on flights written down in closed form: a pass on a counter-clockwise
orbit in which uav1 (on the orbit, required ahead) overtakes uav2 (5 m outside it until t = 90 s),
both flying their circles' tangents, every course command a fixed 0.1 rad off the flown course.
Then I_course = χ_sum = 0, I_path = e0 × (the window's length, the last interval a trapezoid down
to 0), U = 2 c (window length)/α_χ, and the window runs from the first sample of APFfCM's Condition
1 (evaluated here with the core's `Apffcm.is_active` on distances and `ordering_product` on single
points: an independent path through the same definitions) to the first sample back on the orbit."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from collision_avoidance.apffcm import Apffcm, CircularAvoidanceParams, ordering_product
from swarm_analysis.circular import (CircularFlight, command_deviation_rad, cyclic_order, oriented_ordering_m2, paper000_stats,
                                     phase_errors_rad)
from uav_sim_node.scenario import resolve

RADIUS_M, OFFSET_M, SPEED_MPS, COMMAND_OFFSET_RAD, TAU_S = 150.0, 5.0, 13.0, 0.1, 2.0
DT_S, DURATION_S, BACK_ON_ORBIT_S = 0.05, 100.0, 90.0
SCENARIO = resolve(f"""
name: pass
duration_s: {DURATION_S}
step_s: {DT_S}
safety_distance_m: 1.5
formation: {{type: orbit, center_m: [0.0, 0.0, 100.0], radius_m: {RADIUS_M}, airspeed_mps: {SPEED_MPS}, direction: counterclockwise,
            slots_deg: {{uav1: 0.0, uav2: -90.0}}}}
models:
  zagi: {{kind: kinematic, tau_course_s: {TAU_S}, tau_airspeed_s: 3.0, tau_altitude_s: 1.5, tau_climb_s: 0.5, min_airspeed_mps: 10.0,
         max_airspeed_mps: 15.0, max_turn_rate_degps: 25.0, max_climb_rate_mps: 3.0}}
aircraft: [{{id: uav1, model: zagi}}, {{id: uav2, model: zagi}}]
guidance: {{type: circular_formation, phase_gain_per_s: 0.04, min_airspeed_mps: 11.0, max_airspeed_mps: 15.0}}
collision_avoidance:
  method: apffcm
  apffcm: {{danger_radius_m: 100.0, overtake_threshold_m2: 5.0e+3, repulsion_gain_m4ps: 1.0e+7, path_weight: 0.5}}
communication: {{trigger: {{policy: periodic}}, graph: {{type: complete}}, estimate: constant_velocity}}
""")


def circle(phase_rad: np.ndarray, radius_m: np.ndarray, speed_mps) -> tuple[np.ndarray, np.ndarray]:
    """Positions and tangent velocities (counter-clockwise) at polar angles `phase_rad`."""
    positions = np.stack([radius_m * np.cos(phase_rad), radius_m * np.sin(phase_rad), np.full_like(phase_rad, 100.0)], axis=1)
    velocities = np.asarray(speed_mps)[..., None] * np.stack([-np.sin(phase_rad), np.cos(phase_rad), np.zeros_like(phase_rad)], axis=1)
    return positions, velocities


@pytest.fixture(scope="module")
def flight():
    t = np.arange(round(DURATION_S / DT_S)) * DT_S
    omega_1, omega_2 = SPEED_MPS / RADIUS_M, 0.06
    radius_2 = np.where(t < BACK_ON_ORBIT_S, RADIUS_M + OFFSET_M, RADIUS_M)
    p1, v1 = circle(omega_1 * t, np.full_like(t, RADIUS_M), SPEED_MPS)
    p2, v2 = circle(math.radians(60.0) + omega_2 * t, radius_2, omega_2 * radius_2)
    positions, velocities = np.stack([p1, p2], axis=1), np.stack([v1, v2], axis=1)
    course = np.arctan2(velocities[..., 0], velocities[..., 1])
    return CircularFlight(("uav1", "uav2"), t, positions, velocities, course + COMMAND_OFFSET_RAD, np.full_like(course, SPEED_MPS))


def condition_1(flight) -> np.ndarray:
    params = CircularAvoidanceParams(1.0e7, 0.5, 11.0, 15.0, 100.0, 5.0e3)
    rule = Apffcm(params)
    return np.array([rule.is_active(math.dist(p[0, :2], p[1, :2]), ordering_product(p[0], p[1], (0.0, 0.0, 100.0), 1))
                     for p in flight.positions_m])


def test_the_pass_over_its_window_in_closed_form(flight):
    stats = paper000_stats(SCENARIO, flight)
    (pair,) = stats.pairs
    active = np.nonzero(condition_1(flight))[0]
    first, back = active[0], int(np.searchsorted(flight.times_s, BACK_ON_ORBIT_S - 1e-9))
    t = flight.times_s
    assert (pair.ahead, pair.behind) == ("uav1", "uav2")
    assert pair.started_behind and pair.ended_ahead and pair.order_changes == 1
    assert pair.window_s == [pytest.approx(t[first]), pytest.approx(t[back])]
    assert pair.avoiding_s == pytest.approx(len(active) * DT_S)
    assert pair.integral_course_rad_s == pytest.approx(0.0, abs=1e-9)
    assert pair.chi_sum_rad == pytest.approx(0.0, abs=1e-9)
    assert pair.max_course_deviation_rad == pytest.approx(0.0, abs=1e-9)
    assert pair.max_command_deviation_rad == pytest.approx(COMMAND_OFFSET_RAD, rel=1e-9)  # tangent flown, 0.1 rad asked for
    assert pair.integral_path_m_s == pytest.approx(OFFSET_M * (t[back - 1] - t[first]) + OFFSET_M * DT_S / 2.0, rel=1e-9)
    assert pair.control_effort == pytest.approx(2.0 * COMMAND_OFFSET_RAD * (t[back] - t[first]) * TAU_S, rel=1e-9)
    chord = (SPEED_MPS / RADIUS_M - 0.06) * RADIUS_M * DT_S  # how far the pair moves past each other in a step
    assert OFFSET_M <= pair.min_distance_m <= math.hypot(OFFSET_M, chord)


def test_the_command_deviation_continues_the_flown_one_through_a_turn_round():
    """χ_c − χ_tangent = χ + wrap(χ_c − χ): past ±π with the unwrapped flown deviation, and a command
    written a full turn away from the flown course is the same command."""
    flown = np.array([0.0, 1.0, 3.0, 3.5, 2.0 * math.pi])
    course = np.array([0.2, -2.5, 3.1, -3.0, 1.0])
    turn = np.array([0.3, -0.4, 0.1 + 2.0 * math.pi, 0.2 - 4.0 * math.pi, -0.5])
    np.testing.assert_allclose(command_deviation_rad(flown, course + turn, course), flown + [0.3, -0.4, 0.1, 0.2, -0.5], atol=1e-12)


def test_the_swarm_numbers(flight):
    stats = paper000_stats(SCENARIO, flight)
    assert stats.max_path_error_m == pytest.approx(OFFSET_M)
    assert stats.in_target_order  # uav1 ends 93° ahead of uav2
    assert stats.time_to_reform_s is None  # 93° is not the slots' 90°, within 2°
    assert stats.course_loop_rate_per_s == {"uav1": 1.0 / TAU_S, "uav2": 1.0 / TAU_S}
    assert max(stats.max_course_deviation_rad.values()) == pytest.approx(0.0, abs=1e-9)


def test_phase_errors_vanish_at_the_slots():
    polar = np.array([[0.3, 0.3 - math.pi / 2.0]])
    positions = np.stack([RADIUS_M * np.cos(polar), RADIUS_M * np.sin(polar), np.full_like(polar, 100.0)], axis=-1)
    at_slots = CircularFlight(("uav1", "uav2"), np.zeros(1), positions, np.zeros_like(positions), np.zeros((1, 2)), np.zeros((1, 2)))
    np.testing.assert_allclose(phase_errors_rad(at_slots, SCENARIO), 0.0, atol=1e-12)


def test_the_vectorised_ordering_is_the_cores():
    rng = np.random.default_rng(3)
    a, b = rng.normal(0.0, 100.0, (50, 3)), rng.normal(0.0, 100.0, (50, 3))
    centre = (5.0, -7.0, 0.0)
    for direction in (1, -1):
        expected = [ordering_product(p, q, centre, direction) for p, q in zip(a, b)]
        np.testing.assert_allclose(oriented_ordering_m2(a, b, centre, direction), expected, rtol=1e-12)


def test_the_target_order_round_the_paper_formation():
    paper = resolve((Path(__file__).resolve().parents[3] / "ros_ws" / "config" / "paper000_circular.yaml").read_text())
    assert cyclic_order(paper) == [("uav1", "uav2"), ("uav2", "uav3"), ("uav3", "uav4"), ("uav4", "uav1")]
    assert cyclic_order(SCENARIO) == [("uav1", "uav2")]


def test_the_four_paper_figures_are_written_for_circular_runs_only(flight, tmp_path):
    """Fig. 5, 6, 7 analogues and the commands against the flown values, one panel or line per
    circular-formation run; a run of another formation (no paper-000 numbers) gives none."""
    from types import SimpleNamespace

    from swarm_analysis.plots import plot_paper000

    stats = paper000_stats(SCENARIO, flight)
    runs = [SimpleNamespace(run=f"{m}.mcap", avoidance=m, observer="none", trigger="periodic", mode="inprocess", paper000=stats,
                            circular_flight=flight) for m in ("apffcm", "standard_apf")]
    paths = plot_paper000(runs, tmp_path)
    assert [p.name for p in paths] == ["paper000_trajectories.png", "paper000_pair_distance.png", "paper000_tprod.png",
                                       "paper000_commands.png"]
    for path in paths:
        data = path.read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000, path.name
    other = SimpleNamespace(**{**vars(runs[0]), "paper000": None})
    assert plot_paper000([other], tmp_path / "none") == []
