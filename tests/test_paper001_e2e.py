"""End-to-end: the paper-001 scenario as four aircraft processes over real DDS in lockstep, and in
the in-process runner (ros_ws/config/paper001_formation.yaml, 100 s, dynamic trigger, FWNN
observer, sliding-mode formation law), with the paper's APF-CBF reference correction and with the
collision-cone filter (`--avoidance cone_cbf`).

What the issue asks of the scenario, checked on the recordings themselves:
- the two runs agree to 1e-9 in every state, command and broadcast;
- no collision: every pair stays beyond r̲_ij = ε_min (r_i + r_j) = 9 m;
- the obstacle is cleared: every aircraft stays beyond r̲_ik = ε_min (r_i + r_o) = 49.5 m;
- after each formation change the tracking error |p − p_d| of every aircraft converges below
  TRACKING_BOUND_M: on stage two before the obstacle and on stage three (`converged_windows_s`:
  the settling time after a change is a measurement pinned, shared by both methods; the obstacle
  band is derived);
- the QP fallbacks are reported in the diagnostics, equal in both runs: APF-CBF's all in the
  obstacle pass (`obstacle_pass_s`, derived from the band), the collision-cone filter's none at all;
- the dynamic trigger sends fewer broadcasts than one per step.
"""
from __future__ import annotations

import itertools
import subprocess

import numpy as np
import pytest

from conftest import BIN, PAPER001_SCENARIO, by_topic, guidance_statuses, recorded_swarm_run
from uav_sim_node.scenario import load

pytestmark = pytest.mark.dds
IDS = ("uav1", "uav2", "uav3", "uav4")
TRACKING_BOUND_M = 0.5
SETTLE_AFTER_CHANGE_S = 8.0
"""A measurement, pinned (not derived): after each formation change (scenario stage_times_s, 10 s and
40 s) the tracking error falls below TRACKING_BOUND_M within this time, for both methods, where no
avoidance bends the reference. Measured: 6.5 s after the 10 s change on both, 3.6 s after the 40 s
change with apf_cbf. The linear error loop of eq. 40 (ë + (Λ+Q)ė + (H+QΛ)e = 0, decay 1.25/s) from
the change's velocity step alone would settle in about 4 s; the envelope's saturation during the step
and the event-triggered coupling slow it, by an amount not derived here."""
CONE_OBSTACLE_ROW_ON_S = 23.8
"""Measured: the collision-cone filter's obstacle row is active from 6.2 s before the obstacle (its
activation range, not APF-CBF's band)."""
CONE_PAIR_ROWS_OFF_S = 59.0
"""Measured: the collision-cone filter's pair rows bend the references of the shrinking square until
59 s (by 0.4 m at most)."""


def obstacle_pass_s(scenario) -> tuple[float, float]:
    """When the formation is within the obstacle's potential band, APF-CBF's r̄_ik = ε_max (r_i + r_o)
    = 495 m, along track: every slot offset is across track, so x(t) = x_0 + v t, and the band is
    crossed from (x_o − x_0 − r̄)/v to (x_o − x_0 + r̄)/v: 27.5-32.5 s at 200 m/s."""
    (obstacle,) = scenario.obstacles
    avoidance, formation = scenario.avoidance, scenario.formation
    band_m = avoidance.obstacle_margins.eps_max * (avoidance.aircraft_radius_m + obstacle.radius_m)
    along_m, speed_mps = obstacle.center_m[0] - formation.start_m[0], formation.velocity_mps[0]
    return (along_m - band_m) / speed_mps, (along_m + band_m) / speed_mps


def converged_windows_s(scenario, method: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """Stage two after its settling and before any avoidance bends the reference, and stage three
    after its settling (and, with the cone filter, after its pair rows let go) to the end. One
    settling time for both methods; only where each method's avoidance acts differs."""
    _, second_change_s, third_change_s = scenario.formation.stage_times_s
    if method == "apf_cbf":
        avoidance_on_s, avoidance_off_s = obstacle_pass_s(scenario)[0], 0.0
    else:
        avoidance_on_s, avoidance_off_s = CONE_OBSTACLE_ROW_ON_S, CONE_PAIR_ROWS_OFF_S
    return ((second_change_s + SETTLE_AFTER_CHANGE_S, avoidance_on_s),
            (max(third_change_s + SETTLE_AFTER_CHANGE_S, avoidance_off_s), scenario.duration_s))


@pytest.fixture(scope="module")
def scenario():
    return load(PAPER001_SCENARIO)


@pytest.fixture(scope="module", params=["apf_cbf", "cone_cbf"])
def method(request):
    return request.param


@pytest.fixture(scope="module")
def lockstep_run(tmp_path_factory, method):
    run_dir, _result = recorded_swarm_run(tmp_path_factory.mktemp(f"paper001_lockstep_{method}"), "--scenario", PAPER001_SCENARIO,
                                          "--mode", "lockstep", "--avoidance", method, timeout=600)
    return run_dir


@pytest.fixture(scope="module")
def inprocess_run(tmp_path_factory, method):
    out = tmp_path_factory.mktemp(f"paper001_inprocess_{method}")
    subprocess.run([BIN / "uavswarm", "sim", "--scenario", PAPER001_SCENARIO, "--avoidance", method, "--out", out, "--name", "ip"],
                   check=True, capture_output=True)
    return out / "ip"


def test_lockstep_run_equals_inprocess_run(lockstep_run, inprocess_run, scenario):
    distributed, local = by_topic(lockstep_run), by_topic(inprocess_run)
    assert sorted(distributed) == sorted(local)
    for aircraft in IDS:
        assert len(local[f"/{aircraft}/state"]) == scenario.final_step + 1
        assert 0 < len(local[f"/{aircraft}/broadcast"]) < scenario.final_step  # the dynamic trigger
    for topic in local:
        assert len(distributed[topic]) == len(local[topic]), topic
        worst = max(float(np.max(np.abs(a - b))) for a, b in zip(distributed[topic], local[topic]))
        assert worst <= 1e-9, f"{topic}: lockstep and in-process differ by {worst}"
    assert guidance_statuses(lockstep_run) == guidance_statuses(inprocess_run)


def test_no_collision_obstacle_cleared_and_tracking_converges(inprocess_run, scenario, method):
    topics = by_topic(inprocess_run)
    times = np.array([s[0] for s in topics["/uav1/state"]]) * 1e-9
    positions = {a: np.array([s[1:4] for s in topics[f"/{a}/state"]]) for a in IDS}
    avoidance = scenario.avoidance
    pair_minimum = avoidance.pair_margins.eps_min * 2.0 * avoidance.aircraft_radius_m
    for a, b in itertools.combinations(IDS, 2):
        closest = float(np.min(np.linalg.norm(positions[a] - positions[b], axis=1)))
        assert closest > pair_minimum, f"{a}-{b} came within {closest:.2f} m (r_min {pair_minimum} m)"
    (obstacle,) = scenario.obstacles
    obstacle_minimum = avoidance.obstacle_margins.eps_min * (avoidance.aircraft_radius_m + obstacle.radius_m)
    clearance = {a: float(np.min(np.linalg.norm(positions[a] - np.asarray(obstacle.center_m), axis=1))) for a in IDS}
    assert min(clearance.values()) > obstacle_minimum, clearance
    assert clearance["uav2"] < 100.0  # the obstacle was on uav2's way: it had to avoid it
    for a in IDS:
        reference = scenario.desired_trajectory(a)
        errors = np.array([np.linalg.norm(x - reference.sample(t).position_m) for t, x in zip(times, positions[a])])
        for start, end in converged_windows_s(scenario, method):
            window = (times >= start) & (times <= end)
            assert errors[window].max() < TRACKING_BOUND_M, f"{a}: tracking error {errors[window].max():.2f} m on {start}-{end} s"


def test_qp_outcomes_are_reported(inprocess_run, scenario, method):
    """Counted in the diagnostics, consistent, and APF-CBF's fallbacks all fall in the obstacle pass:
    the obstacle's potential band, outside which the obstacle adds no row (`obstacle_pass_s`,
    27.5-32.5 s), so none by the last status (1 Hz) before it and all by the first after it; the
    collision-cone filter has none."""
    pass_start_s, pass_end_s = obstacle_pass_s(scenario)
    statuses = guidance_statuses(inprocess_run)
    assert set(statuses) == set(IDS)
    for a, series in statuses.items():
        last = series[-1][1]
        assert int(last["filter_steps"]) == scenario.final_step
        assert int(last["pass_throughs"]) + int(last["qp_solves"]) <= int(last["filter_steps"])
        assert 0 <= int(last["qp_fallbacks"]) <= int(last["qp_solves"])
        before = [int(values["qp_fallbacks"]) for t, values in series if t <= pass_start_s]
        after = [int(values["qp_fallbacks"]) for t, values in series if t >= pass_end_s]
        fallbacks = {round(t): int(values["qp_fallbacks"]) for t, values in series}
        if method == "cone_cbf":
            assert int(last["qp_fallbacks"]) == 0, (a, fallbacks)
        else:
            assert before[-1] == 0 and after[0] == int(last["qp_fallbacks"]), (a, fallbacks)
    assert int(statuses["uav2"][-1][1]["qp_solves"]) > 0  # uav2 corrected its reference around the obstacle
