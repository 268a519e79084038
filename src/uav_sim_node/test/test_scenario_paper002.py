"""The paper-002 scenario (ros_ws/config/paper002_threats.yaml) through the loader: the planned-routes
composition (formation planned_routes, guidance path_following, the planner section), the
initial states the planner's start poses give, p_d as the timed route, and the invalid variants,
each a ScenarioError naming its key: the sections that go together, the cross-checks no single
section sees (the roster's tasks, the models that fly them, the follower's damping, turn rate and
cross-track margin, no departure delays), the planner's own refusals, and a problem without a
route (found when planning, before anything starts)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from scenario_edits import delete_key, edited, resolve_raw, set_key
from uav_sim_node.frames import course_to_yaw
from uav_sim_node.scenario import ScenarioError, load

REPO = Path(__file__).resolve().parents[3]
PAPER = REPO / "ros_ws" / "config" / "paper002_threats.yaml"
RAW = yaml.safe_load(PAPER.read_text())
TASKS = RAW["planner"]["aircraft"]


def test_the_file_resolves_to_planned_routes_flown_from_the_start_poses():
    sc = load(PAPER)
    assert sc.flies_routes and sc.ids == ("uav1", "uav2")
    for spec in sc.aircraft:
        task = TASKS[spec.id]
        assert spec.initial.position_m == (*task["start"]["position_m"], task["altitude_m"])
        assert spec.initial.airspeed_mps == task["airspeed_mps"] and spec.initial.flight_path_rad == 0.0
        assert course_to_yaw(spec.initial.course_rad) == pytest.approx(math.radians(task["start"]["yaw_deg"]), abs=1e-15)
    # p_d(t) is the planned route at V from t = 0: its start at t = 0, V t along it later.
    plan = sc.plan
    for aircraft in plan.aircraft:
        reference = sc.desired_trajectory(aircraft.task.aircraft_id)
        np.testing.assert_allclose(reference.sample(0.0).position_m, sc.spec(aircraft.task.aircraft_id).initial.position_m, atol=1e-9)
        s = aircraft.task.airspeed_mps * 60.0
        np.testing.assert_allclose(reference.sample(60.0).position_m[:2], aircraft.flown.route.position(s)[:2], atol=1e-9)


def _point_mass(raw):
    raw["models"]["heavy"] = {"kind": "point_mass", "mass_kg": 200.0, "drag_area_m2": 0.5, "max_thrust_n": 3000.0,
                              "max_load_factor": 3.0, "max_bank_deg": 60.0, "min_airspeed_mps": 15.0}
    raw["aircraft"][1]["model"] = "heavy"


INVALID = [
    ("planned routes without a planner", delete_key(["planner"]), "planner"),
    ("planned routes with another guidance", set_key(["guidance"], {"type": "reference_tracking", "position_gain_per_s": 0.25,
                                                                     "velocity_gain_per_s": 1.0, "consensus_gain_per_s": 0.0,
                                                                     "max_correction_mps": 5.0}), "guidance.type"),
    ("a planner with an orbit formation", set_key(["formation"], {"type": "orbit", "center_m": [0.0, 0.0, 150.0], "radius_m": 500.0,
                                                                   "airspeed_mps": 25.0}), "formation.type"),
    ("a point-mass aircraft", _point_mass, "uav2.model"),
    ("an airspeed the model cannot fly", set_key(["planner", "aircraft", "uav1", "airspeed_mps"], 40.0), "planner.aircraft.uav1.airspeed_mps"),
    ("an orbit gain below critical damping", set_key(["guidance", "orbit_gain"], 1.2), "guidance.orbit_gain"),
    ("a line gain below critical damping", set_key(["guidance", "line_gain_per_m"], 0.02), "guidance.line_gain_per_m"),
    ("a bank that breaks the orbit loop's damping", set_key(["planner", "aircraft", "uav2", "max_bank_deg"], 50.0), "guidance.orbit_gain"),
    ("turns faster than the course hold follows", set_key(["models", "small_fixed_wing", "max_turn_rate_degps"], 13.5),
     "planner.aircraft.uav1.max_bank_deg"),
    ("a margin below the cross-track bound", set_key(["planner", "following_margin_m"], 0.5), "planner.following_margin_m"),
    ("departure delays", set_key(["planner", "deconfliction", "delays"], True), "planner.deconfliction.delays"),
    ("receivers holding the neighbours' routes", set_key(["communication", "estimate"], "reference_offset"), "communication.estimate"),
    ("an initial state off the route", set_key(["aircraft", 0, "initial"], {"position_m": [100.0, 500.0, 150.0], "airspeed_mps": 25.0,
                                                                          "course_deg": 90.0}), "aircraft[0].initial"),
    ("a separation no larger than a collision", set_key(["planner", "separation_m"], 20.0), "planner.separation_m"),
    ("a task for an aircraft not in the roster", set_key(["planner", "aircraft", "uav5"], TASKS["uav1"]), "planner.aircraft.uav5"),
    ("a start outside the area", set_key(["planner", "aircraft", "uav1", "start", "position_m"], [-10.0, 500.0]),
     "planner.aircraft.uav1.start.position_m"),
    ("an unknown planner key", set_key(["planner", "colour"], "red"), "planner.colour"),
    ("a flat polygon", set_key(["planner", "obstacles", 1, "vertices_m"], [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]),
     "planner.obstacles[1].vertices_m"),
    ("a certain suppression", set_key(["planner", "ew_zones", 0, "suppression_probability"], 1.0),
     "planner.ew_zones[0].suppression_probability"),
    ("an unknown EW model", set_key(["planner", "ew_zones", 1, "model"], "per_hour"), "planner.ew_zones[1].model"),
    ("a negative cell", set_key(["planner", "area", "cell_m"], -100.0), "planner.area.cell_m"),
    ("an unknown obstacle type", set_key(["planner", "obstacles", 0, "type"], "sphere"), "planner.obstacles[0].type"),
    ("a yaw as a string", set_key(["planner", "aircraft", "uav2", "goal", "yaw_deg"], "east"), "planner.aircraft.uav2.goal.yaw_deg"),
]


@pytest.mark.parametrize("edit, key", [(e, k) for _, e, k in INVALID], ids=[n for n, *_ in INVALID])
def test_invalid_variant_raises_scenario_error_naming_the_key(edit, key):
    with pytest.raises(ScenarioError) as err:
        resolve_raw(edited(RAW, edit))
    assert err.value.key == key, str(err.value)
    assert str(err.value).startswith(f"{key} = ") and "expected" in str(err.value)


AVOIDANCE = {"method": "none", "aircraft_radius_m": 1.5, "pair_margins": {"eps_min": 3.0, "eps_max": 5.0},
             "obstacle_margins": {"eps_min": 3.0, "eps_max": 30.0}, "return_gain_per_s": 0.5,
             "reference_limits": {"max_speed_mps": 40.0, "min_airspeed_mps": 15.0, "max_accel_mps2": 10.0}}


def test_a_collision_avoidance_section_is_refused_with_planned_routes():
    """The section (which derives the safety distance, so the file gives none) is named."""
    raw = edited(edited(RAW, delete_key(["safety_distance_m"])), set_key(["collision_avoidance"], AVOIDANCE))
    with pytest.raises(ScenarioError) as err:
        resolve_raw(raw)
    assert err.value.key == "collision_avoidance"


def test_more_aircraft_than_tasks_name_the_missing_task():
    with pytest.raises(ScenarioError) as err:
        load(PAPER, aircraft=3)
    assert err.value.key == "planner.aircraft.uav3"


def test_a_goal_ringed_by_air_defence_has_no_route_and_says_so():
    """Planning, not loading, finds it: `Scenario.plan` raises a ScenarioError under `planner`
    with the planner's reason (the cut splits the route graph)."""
    ring = [{"center_m": [2900.0 + 300.0 * math.cos(a), 500.0 + 300.0 * math.sin(a)], "radius_m": 150.0}
            for a in np.linspace(0.0, 2.0 * math.pi, 12, endpoint=False)]
    sc = resolve_raw(edited(RAW, set_key(["planner", "air_defence"], ring)))
    with pytest.raises(ScenarioError) as err:
        sc.plan
    assert err.value.key == "planner" and "strongly connected" in err.value.expected
