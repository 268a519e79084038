"""Paper 000's overtaking case on the kinematic model, through the whole in-process stack
(scenario loader, agent, event gate, neighbour estimates from CDR broadcasts, circular formation
guidance, APFfCM or the standard APF): ros_ws/config/paper000_circular.yaml with every aircraft
on its `zagi_kinematic` model (the same Zagi at the autopilot level), APFfCM against the standard
APF, measured by `swarm_analysis.circular` as `uavswarm stats` measures a recording.

The paper's claims (Table 1, Fig. 1 against Fig. 5) checked here, all of which hold on this model:
APFfCM lower on I_course, I_path and χ_sum than the standard APF; with APFfCM no aircraft turns
round (max |χ − χ_tangent| < π), with the standard APF one does (≥ π). Both complete the
overtaking and re-form in the target order; APFfCM keeps every pair beyond its lag-free
separation floor min(d_x, T_tresh/R) (the model's τ_χ = 2.4 s makes the lagged floor of
`apffcm.separation_floor_m` negative: it bounds nothing here, so the claim is the lag-free one).
"""
from __future__ import annotations

import math

import pytest
import yaml

from collision_avoidance.apffcm import separation_floor_m
from conftest import REPO
from swarm_analysis.circular import FlightRecorder, paper000_stats
from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import resolve

PAPER000_SCENARIO = REPO / "ros_ws" / "config" / "paper000_circular.yaml"


def kinematic_scenario(avoidance: str):
    raw = yaml.safe_load(PAPER000_SCENARIO.read_text())
    for entry in raw["aircraft"]:
        entry["model"] = "zagi_kinematic"
    return resolve(yaml.safe_dump(raw, sort_keys=False), avoidance=avoidance)


def fly(avoidance: str):
    scenario = kinematic_scenario(avoidance)
    recorder = FlightRecorder(scenario.ids)
    InProcessSwarm(scenario).run([recorder])
    return scenario, paper000_stats(scenario, recorder.flight)


@pytest.fixture(scope="module")
def runs():
    return {method: fly(method) for method in ("apffcm", "standard_apf")}


def overtaking_pair(stats):
    (pair,) = stats.overtaking_pairs
    assert (pair.ahead, pair.behind) == ("uav1", "uav2")
    return pair


def test_the_aircraft_fly_the_kinematic_model(runs):
    scenario, _ = runs["apffcm"]
    assert {a.model.kind for a in scenario.aircraft} == {"kinematic"}
    assert scenario.aircraft[0].model.course_loop_rate_per_s == pytest.approx(1.0 / 2.4)


@pytest.mark.parametrize("method", ["apffcm", "standard_apf"])
def test_both_overtake_and_re_form_in_the_target_order(runs, method):
    scenario, stats = runs[method]
    pair = overtaking_pair(stats)
    assert pair.started_behind and pair.ended_ahead
    assert stats.in_target_order and stats.time_to_reform_s is not None
    assert stats.min_separation_m > scenario.safety_distance_m


def test_apffcm_is_lower_on_i_course_i_path_and_chi_sum(runs):
    ours, theirs = overtaking_pair(runs["apffcm"][1]), overtaking_pair(runs["standard_apf"][1])
    assert ours.integral_course_rad_s < theirs.integral_course_rad_s
    assert ours.integral_path_m_s < theirs.integral_path_m_s
    assert ours.chi_sum_rad < theirs.chi_sum_rad


def test_only_the_standard_apf_turns_round(runs):
    assert max(runs["apffcm"][1].max_course_deviation_rad.values()) < math.pi
    assert max(runs["standard_apf"][1].max_course_deviation_rad.values()) >= math.pi


def test_apffcm_keeps_the_lag_free_separation_floor(runs):
    scenario, stats = runs["apffcm"]
    params = scenario.avoidance.circular(scenario.guidance.min_airspeed_mps, scenario.guidance.max_airspeed_mps).params
    lagged = separation_floor_m(params, scenario.aircraft[0].model.tau_course_s, scenario.formation.radius_m + stats.max_path_error_m)
    assert lagged < 0.0  # why the claim is the lag-free floor (module docstring)
    floor = separation_floor_m(params, 0.0, scenario.formation.radius_m + stats.max_path_error_m)
    assert stats.min_separation_m >= floor
