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
  entered, both goals reached.
- The start: an aircraft builds its step and announces readiness only once its route has arrived
  (so the clock cannot tick before every aircraft has one); alone, without a planner, it waits
  its discovery timeout and fails saying so.
"""
from __future__ import annotations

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


def test_the_aircraft_follow_their_routes_safely_to_their_goals(lockstep_run, scenario):
    check_flight(scenario, by_topic(lockstep_run))
    assert_goals_reached(scenario, guidance_statuses(lockstep_run))


def test_an_aircraft_without_its_route_never_gets_ready(processes, dds_env):
    proc = processes.start([sys.executable, "-m", "uav_sim_node.nodes.aircraft", "--scenario", PAPER002_SCENARIO, "--id", "uav1",
                            "--discovery-timeout", "2"], env=dds_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    log, _ = proc.communicate(timeout=60)
    assert proc.returncode == 1, log
    assert "no route on /uav1/reference within 2.0 s" in log and "started" not in log
