"""End-to-end: ros_ws/config/paper002_threats.yaml planned by the planner node and flown by two
aircraft processes over real DDS in lockstep (swarm.sh starts the planner node because the
scenario has a planner section), against the in-process runner, which plans the same routes
itself.

- The planner node is the source: the recorded /uavK/reference messages are the plan computed
  here, in the test process, message for message (so the three processes that planned, and the
  one that did not, agree).
- Lockstep ≡ in-process: every recorded state, command, broadcast and reference agrees to 1e-9.
- The flight (tests/paper002_checks.py): within the derived cross-track bound of each route, no
  pair closer than the safety distance, obstacles cleared by more than r_s, no air-defence zone
  entered, both goals reached; `uavswarm flight` reports the same figures and writes its plots.
- The start: an aircraft builds its step and announces readiness only once its route has arrived
  (so the clock cannot tick before every aircraft has one); alone, without a planner, it waits
  its discovery timeout and fails saying so.
"""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import BIN, PAPER002_SCENARIO, by_topic, guidance_statuses, numeric, recorded_swarm_run
from paper002_checks import assert_goals_reached, check_flight
from uav_sim_node import wire
from uav_sim_node.scenario import load

pytestmark = pytest.mark.dds


@pytest.fixture(scope="module")
def scenario():
    return load(PAPER002_SCENARIO)


@pytest.fixture(scope="module")
def lockstep_run(tmp_path_factory):
    run_dir, result = recorded_swarm_run(tmp_path_factory.mktemp("paper002_lockstep"), "--scenario", PAPER002_SCENARIO,
                                         "--mode", "lockstep", timeout=300)
    assert (run_dir / "logs" / "planner.log").exists(), "swarm.sh started no planner node"
    return run_dir


@pytest.fixture(scope="module")
def inprocess_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper002_inprocess")
    subprocess.run([BIN / "uavswarm", "sim", "--scenario", PAPER002_SCENARIO, "--out", out, "--name", "ip"],
                   check=True, capture_output=True)
    return out / "ip"


def test_the_planner_node_sent_the_plan(lockstep_run, scenario):
    recorded = by_topic(lockstep_run)
    planned = wire.reference_messages(scenario.plan)
    assert sorted(t for t in recorded if t.endswith("/reference")) == [f"/{a}/reference" for a in scenario.ids]
    for aircraft_id, msg in planned.items():
        (sent,) = recorded[f"/{aircraft_id}/reference"]
        np.testing.assert_array_equal(sent, numeric("nav_msgs/msg/Path", wire.serialize_message(msg)))


def test_lockstep_run_equals_inprocess_run(lockstep_run, inprocess_run, scenario):
    distributed, local = by_topic(lockstep_run), by_topic(inprocess_run)
    assert sorted(distributed) == sorted(local)
    for aircraft_id in scenario.ids:
        assert len(local[f"/{aircraft_id}/state"]) == scenario.final_step + 1
    for topic in local:
        assert len(distributed[topic]) == len(local[topic]), topic
        worst = max(float(np.max(np.abs(a - b))) for a, b in zip(distributed[topic], local[topic]))
        assert worst <= 1e-9, f"{topic}: lockstep and in-process differ by {worst}"


@pytest.fixture(scope="module")
def checked_flight(lockstep_run, scenario):
    return check_flight(scenario, by_topic(lockstep_run))


def test_the_aircraft_follow_their_routes_safely_to_their_goals(lockstep_run, scenario, checked_flight):
    assert_goals_reached(scenario, guidance_statuses(lockstep_run))


def test_uavswarm_flight_reports_the_run_and_writes_its_plots(lockstep_run, scenario, checked_flight, tmp_path):
    """The command a user runs on the recording (it reads the recording's states and plans its
    scenario again): the figures the checks computed from the raw messages, exit 0 (every limit
    met), and both plots."""
    result = subprocess.run([BIN / "uavswarm", "flight", lockstep_run, "--json", "--plots", tmp_path],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    reported = json.loads(result.stdout)
    assert reported["safe_and_within_bounds"] is True
    for aircraft_id in scenario.ids:
        figures = reported["aircraft"][aircraft_id]
        for key, checked_key in (("max_cross_track_m", "max cross-track m"), ("bound_m", "bound m"),
                                 ("schedule_error_m", "max |p - p_d(t)| m"), ("obstacle_clearance_m", "obstacle clearance m"),
                                 ("air_defence_clearance_m", "air-defence clearance m")):
            assert figures[key] == pytest.approx(checked_flight[f"{aircraft_id} {checked_key}"], abs=1e-9), key
    assert reported["closest_m"]["uav1-uav2"] == pytest.approx(checked_flight["uav1-uav2 closest m"], abs=1e-9)
    for name in ("flight.png", "cross_track.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, name


def test_an_aircraft_without_its_route_never_gets_ready(processes, dds_env):
    proc = processes.start([sys.executable, "-m", "uav_sim_node.nodes.aircraft", "--scenario", PAPER002_SCENARIO, "--id", "uav1",
                            "--discovery-timeout", "2"], env=dds_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    log, _ = proc.communicate(timeout=60)
    assert proc.returncode == 1, log
    assert "no route on /uav1/reference within 2.0 s" in log and "started" not in log
