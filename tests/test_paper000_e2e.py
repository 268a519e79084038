"""End-to-end: paper 000's overtaking case (ros_ws/config/paper000_circular.yaml, its full 150 s) as
four aircraft processes over real DDS in lockstep, each a 6-DOF Zagi under its autopilot flying
the circular formation with APFfCM, and the same scenario in the in-process runner.

What the issue asks of the scenario, checked on the recordings themselves (`uavswarm stats`'
paper-000 numbers, `swarm_analysis.circular`):
- the two runs agree to 1e-9 in every state, command and broadcast, and in their guidance
  diagnostics;
- no collision, with a margin, and the margin claimed is one number: APFfCM's separation floor
  without a lag term, min(d_x, T_tresh/R) (`apffcm.separation_floor_m` with τ_χ = 0), d_x the
  dominance distance of the commanded fields, R the largest distance from the centre flown. The
  6-DOF course loop is second order and type 2 (no first-order τ_χ to put in the lag term); the
  test requires the lag-free floor of the 6-DOF runs too. Here T_tresh/R binds (5000 m² over
  about 208 m: 24 m, against d_x = 55.5 m), 16 times the 1.5 m collision distance (the Zagi's span);
  the test asserts the separation flown against the floor, and the floor above the collision
  distance (else the margin would be none);
- the overtaking: uav1 starts behind uav2 (oriented T_prod < 0) and ends ahead of it (> 0),
  passing once, within the run;
- all aircraft back on the orbit in the target order: at the end every aircraft within
  ORBIT_BOUND_M of the orbit, every relative phase within PHASE_BOUND_RAD of its slot's, and every
  pair next to each other round the target formation in that order.
Wall time on a loaded 2-core machine: 55-90 s for both runs, with the load (47-51 s of CPU, the
aircraft processes' included).
"""
from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from collision_avoidance.apffcm import separation_floor_m
from conftest import BIN, REPO, by_topic, guidance_statuses, recorded_swarm_run
from swarm_analysis.results import run_stats
from uav_sim_node.scenario import load

pytestmark = pytest.mark.dds
PAPER000_SCENARIO = REPO / "ros_ws" / "config" / "paper000_circular.yaml"
IDS = ("uav1", "uav2", "uav3", "uav4")
ORBIT_BOUND_M = 1.0
"""At the end the aircraft fly the orbit: the orbit field's zero-order-hold offset V dt/(2 k_orbit)
is 0.19 m at 15 m/s and dt = 0.05 s; the rest of the bound is the autopilot's own."""
PHASE_BOUND_RAD = math.radians(1.0)


@pytest.fixture(scope="module")
def scenario():
    return load(PAPER000_SCENARIO)


@pytest.fixture(scope="module")
def lockstep_run(tmp_path_factory):
    run_dir, _result = recorded_swarm_run(tmp_path_factory.mktemp("paper000_lockstep"), "--scenario", PAPER000_SCENARIO,
                                          "--mode", "lockstep", timeout=600)
    return run_dir


@pytest.fixture(scope="module")
def inprocess_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper000_inprocess")
    subprocess.run([BIN / "uavswarm", "sim", "--scenario", PAPER000_SCENARIO, "--out", out, "--name", "ip"], check=True,
                   capture_output=True)
    return out / "ip"


@pytest.fixture(scope="module")
def stats(lockstep_run):
    return run_stats(lockstep_run)


def test_lockstep_run_equals_inprocess_run(lockstep_run, inprocess_run, scenario):
    distributed, local = by_topic(lockstep_run), by_topic(inprocess_run)
    assert sorted(distributed) == sorted(local)
    for aircraft in IDS:
        assert len(local[f"/{aircraft}/state"]) == scenario.final_step + 1
        assert len(local[f"/{aircraft}/broadcast"]) == scenario.final_step  # periodic, every step
    for topic in local:
        assert len(distributed[topic]) == len(local[topic]), topic
        worst = max(float(np.max(np.abs(a - b))) for a, b in zip(distributed[topic], local[topic]))
        assert worst <= 1e-9, f"{topic}: lockstep and in-process differ by {worst}"
    assert guidance_statuses(lockstep_run) == guidance_statuses(inprocess_run)


def test_the_aircraft_are_six_dof_zagis_and_report_their_guidance(lockstep_run, scenario):
    assert {a.model.kind for a in scenario.aircraft} == {"six_dof"}
    statuses = guidance_statuses(lockstep_run)
    assert set(statuses) == set(IDS)
    first_avoidance = min(t for t, values in statuses["uav1"] if values.get("avoiding") == "True")
    assert first_avoidance < 30.0  # uav1 avoided uav2 while overtaking it
    assert statuses["uav1"][-1][1]["avoiding"] == "False"


def test_no_collision_with_the_stated_margin(stats, scenario):
    p = stats.paper000
    assert p.method == "apffcm"
    params = scenario.avoidance.circular(scenario.guidance.min_airspeed_mps, scenario.guidance.max_airspeed_mps).params
    largest_radius_m = scenario.formation.radius_m + p.max_path_error_m
    floor = separation_floor_m(params, 0.0, largest_radius_m)  # the margin claimed (module docstring)
    assert floor > scenario.safety_distance_m  # a floor at or below the collision distance is no margin
    assert stats.collisions == 0
    assert stats.min_separation_m >= floor, (stats.min_separation_m, floor)


def test_uav1_overtakes_uav2_once(stats):
    (pair,) = stats.paper000.overtaking_pairs
    assert (pair.ahead, pair.behind) == ("uav1", "uav2")
    assert pair.started_behind and pair.ended_ahead and pair.order_changes == 1
    assert pair.window_s[1] < stats.duration_s  # the manoeuvre ended within the run


def test_back_on_the_orbit_in_the_target_order(stats, scenario):
    from swarm_analysis.circular import phase_errors_rad

    flight = stats.circular_flight
    radius = np.hypot(flight.positions_m[-1, :, 0] - scenario.formation.center_m[0],
                      flight.positions_m[-1, :, 1] - scenario.formation.center_m[1])
    assert np.abs(radius - scenario.formation.radius_m).max() <= ORBIT_BOUND_M
    assert np.abs(phase_errors_rad(flight, scenario)[-1]).max() <= PHASE_BOUND_RAD
    assert stats.paper000.in_target_order
    assert stats.paper000.time_to_reform_s is not None


def test_compare_puts_both_recordings_beside_table_1(lockstep_run, inprocess_run, capsys):
    """`uavswarm compare --json` on the two recordings: the paper's rows, and ours from each run,
    the same pair with the same numbers (lockstep ≡ in-process); only APFfCM's turn-around claim
    can be decided without a standard-APF run."""
    import json

    from swarm_analysis import cli

    assert cli.main(["compare", "--json", str(lockstep_run), str(inprocess_run)]) == 0
    result = json.loads(capsys.readouterr().out)
    lines = result["paper000_table1"]
    assert [(x["method"], x["source"] == "paper") for x in lines] == [("apffcm", True), ("apffcm", False), ("apffcm", False),
                                                                      ("standard_apf", True)]
    ours = [{k: v for k, v in x.items() if k != "source"} for x in lines[1:3]]
    assert ours[0]["pair"] == "uav1-uav2"
    for key, value in ours[0].items():
        assert ours[1][key] == (value if not isinstance(value, float) else pytest.approx(value, abs=1e-9)), key
    claims = {c["claim"]: c["ours"] for c in result["paper000_claims"]}
    assert claims.pop("APFfCM does not turn round (max |chi| < pi)") is True
    assert set(claims.values()) == {None}
