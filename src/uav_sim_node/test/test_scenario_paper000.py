"""The paper-000 scenario (ros_ws/config/paper000_circular.yaml) through the loader: what it resolves
to (six_dof Zagis, a clockwise orbit with explicit slots, the circular formation guidance, APFfCM),
the `--avoidance` override between paper 000's methods, the plants built from the `six_dof` model
and the `wind` disturbance, and the invalid variants, each a ScenarioError naming its key. Values are
checked against the paper (§3: d_o = 100 m, T_tresh = 5·10³), the airframe table and the geometry
of the overtaking case, not against the file itself."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from scenario_edits import delete_key, edited, resolve_raw, set_key
from uav_sim_node.agent import build_agent
from uav_sim_node.autopilot_design import AutopilotDesign
from uav_sim_node.config import SixDofAutopilotConfig
from uav_sim_node.flying_wing import zagi_parameters
from uav_sim_node.scenario import ScenarioError, load, resolve
from uav_sim_node.six_dof import FlyingWingPlant

REPO = Path(__file__).resolve().parents[3]
PAPER = REPO / "ros_ws" / "config" / "paper000_circular.yaml"
PAPER_RAW = yaml.safe_load(PAPER.read_text())
PAPER001_RAW = yaml.safe_load((REPO / "ros_ws" / "config" / "paper001_formation.yaml").read_text())
IDS = ("uav1", "uav2", "uav3", "uav4")
LIGHT = {"horizontal_sigma_mps": 1.06, "horizontal_length_m": 200.0, "vertical_sigma_mps": 0.7, "vertical_length_m": 50.0}


def modified(edit, base=PAPER_RAW):
    return edited(base, edit)


def phase_along_flight(sc, position) -> float:
    """θ = s·atan2(y − c_y, x − c_x) (phase_spacing's convention)."""
    c = sc.formation.center_m
    return sc.formation.sense * math.atan2(position[1] - c[1], position[0] - c[0])


def wrapped(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


# ============================================================================ the file as it is

def test_paper_file_resolves_to_four_six_dof_zagis_on_a_clockwise_orbit():
    sc = load(PAPER)
    assert sc.ids == IDS and {a.model.kind for a in sc.aircraft} == {"six_dof"}
    assert [a.mass_kg for a in sc.aircraft] == [zagi_parameters().mass] * 4  # App. E: 1.56 kg
    assert sc.formation.sense == -1 and sc.guidance.type == "circular_formation"
    assert sc.safety_distance_m == 1.5  # given: paper 000's methods derive none


def test_paper_file_is_the_overtaking_case():
    """uav1 starts 45° behind uav2 and is required 90° ahead of it; uav3, uav4 start in their target
    places relative to uav2; everybody on the orbit, tangent, at v_0."""
    sc = load(PAPER)
    o = sc.formation
    theta = {a.id: phase_along_flight(sc, a.initial.position_m) for a in sc.aircraft}
    target = {a.id: o.sense * a.phase_rad for a in sc.aircraft}
    assert wrapped(theta["uav2"] - theta["uav1"]) == pytest.approx(math.radians(45.0), abs=1e-6)
    assert wrapped(target["uav1"] - target["uav2"]) == pytest.approx(math.radians(90.0), abs=1e-12)
    for a in ("uav3", "uav4"):
        assert wrapped((theta[a] - theta["uav2"]) - (target[a] - target["uav2"])) == pytest.approx(0.0, abs=1e-6)
    for a in sc.aircraft:
        rel = np.asarray(a.initial.position_m) - np.asarray(o.center_m)
        assert math.hypot(rel[0], rel[1]) == pytest.approx(o.radius_m, abs=1e-5)
        v = a.initial.velocity_mps
        assert np.dot(v[:2], rel[:2]) == pytest.approx(0.0, abs=1e-5) and np.linalg.norm(v) == pytest.approx(o.airspeed_mps)
        assert np.sign(rel[0] * v[1] - rel[1] * v[0]) == o.sense  # flying the orbit's way round


def test_paper_file_avoidance_is_apffcm_with_the_papers_parameters():
    sc = load(PAPER)
    avoidance = sc.avoidance.circular(sc.guidance.min_airspeed_mps, sc.guidance.max_airspeed_mps)
    p = avoidance.params
    assert type(avoidance).__name__ == "Apffcm"
    assert (p.danger_radius_m, p.overtake_threshold_m2, p.speed_rule) == (100.0, 5.0e3, "switched")
    assert (p.min_airspeed_mps, p.max_airspeed_mps) == (sc.guidance.min_airspeed_mps, sc.guidance.max_airspeed_mps)
    assert sc.avoidance.pair_reach_m == 100.0  # the potential starts at d_o


@pytest.mark.parametrize("method, kind", [("standard_apf", "StandardApf"), ("apffcm", "Apffcm"), ("none", None)])
def test_avoidance_override(method, kind):
    sc = load(PAPER, avoidance=method)
    guidance = build_agent(sc, "uav1").guidance
    assert sc.avoidance_method == method
    assert (guidance.avoidance is None) if kind is None else type(guidance.avoidance).__name__ == kind


def test_the_autopilot_section_defaults_are_the_designs():
    assert SixDofAutopilotConfig().design == AutopilotDesign()


def test_the_speeds_the_guidance_asks_are_flown_unclamped():
    """The loader's cross-check, stated: [v_min, v_max] of the guidance within every model's range."""
    sc = load(PAPER)
    for spec in sc.aircraft:
        low, high = spec.model.airspeed_range_mps
        assert low <= sc.guidance.min_airspeed_mps < sc.guidance.max_airspeed_mps <= high
    zagi = sc.aircraft[0].model
    plant = build_agent(sc, "uav1").plant
    assert zagi.airspeed_range_mps == (plant.autopilot.airspeed_floor_mps, 15.0)
    assert zagi.course_loop_rate_per_s == plant.autopilot.gains.omega_course


# ============================================================================ plants and wind

def test_six_dof_aircraft_fly_one_shared_gust_field():
    """disturbance type wind: every aircraft's plant samples the same air at the same place and time."""
    sc = resolve_raw(modified(set_key(["disturbance"], {"type": "wind", "steady_enu_mps": [2.0, -1.0, 0.0], "turbulence": LIGHT,
                                                        "seed": 7})))
    plants = [build_agent(sc, a).plant for a in IDS]
    assert all(isinstance(p, FlyingWingPlant) for p in plants)
    x = plants[0].initial_state((10.0, 20.0, 100.0), 13.0, 0.3)
    samples = [p.wind_ned(x, 12.5) for p in plants]
    assert all(s == samples[0] for s in samples)
    gust = np.asarray(samples[0]) - np.array([-1.0, 2.0, 0.0])  # minus the steady wind, NED
    assert 0.0 < np.linalg.norm(gust) < 10.0 * 1.06  # gusts of σ ≈ 1 m/s: present, and not absurd
    other = resolve_raw(modified(set_key(["disturbance"], {"type": "wind", "turbulence": LIGHT, "seed": 8})))
    assert build_agent(other, "uav1").plant.wind_ned(x, 12.5) != build_agent(sc, "uav1").plant.wind_ned(x, 12.5)


def test_without_wind_the_six_dof_aircraft_fly_in_still_air():
    plant = build_agent(load(PAPER), "uav2").plant
    assert plant.wind.is_steady and plant.wind.steady_enu_mps == (0.0, 0.0, 0.0)


def test_a_kinematic_aircraft_takes_the_steady_wind_as_its_ground_velocity_disturbance():
    def kinematic_in_wind(raw):
        raw["aircraft"][0]["model"] = "zagi_kinematic"
        raw["disturbance"] = {"type": "wind", "steady_enu_mps": [3.0, 0.0, 0.0]}

    sc = resolve_raw(modified(kinematic_in_wind))
    plant = build_agent(sc, "uav1").plant
    np.testing.assert_array_equal(plant.wind(17.0), [3.0, 0.0, 0.0])


def _kinematic_in_gusts(raw):
    raw["aircraft"][2]["model"] = "zagi_kinematic"
    raw["disturbance"] = {"type": "wind", "turbulence": LIGHT, "seed": 1}


def _point_mass_aircraft(raw):
    raw["models"]["point_mass"] = PAPER001_RAW["models"]["point_mass"]
    raw["aircraft"][0].update(model="point_mass")


def _apffcm_under_sliding_mode(raw):
    raw["collision_avoidance"]["apffcm"] = PAPER_RAW["collision_avoidance"]["apffcm"]
    raw["collision_avoidance"]["method"] = "apffcm"


def _circular_on_a_formation_change(raw):
    raw["formation"] = PAPER001_RAW["formation"]


INVALID = [
    ("a six_dof aircraft with its own mass", set_key(["aircraft", 1, "mass_kg"], 2.0), "aircraft[1].mass_kg"),
    ("an autopilot the Zagi cannot trim", set_key(["models", "zagi", "autopilot", "max_roll_deg"], 45.0), "models.zagi.autopilot"),
    ("a design airspeed above V_max", set_key(["models", "zagi", "autopilot", "design_airspeed_mps"], 16.0), "models.zagi.autopilot"),
    ("an unknown airframe", set_key(["models", "zagi", "airframe"], "cessna"), "models.zagi.airframe"),
    ("an integration step of 0", set_key(["models", "zagi", "integration_step_s"], 0.0), "models.zagi.integration_step_s"),
    ("an acceleration disturbance on six_dof aircraft",
     set_key(["disturbance"], {"type": "sinusoidal", "amplitude_mps2": [1.0, 1.0, 1.0], "frequency_radps": [0.1, 0.1, 0.1]}),
     "disturbance.type"),
    ("gusts on a kinematic aircraft", _kinematic_in_gusts, "disturbance.turbulence"),
    ("negative gust intensity", set_key(["disturbance"], {"type": "wind", "turbulence": {**LIGHT, "vertical_sigma_mps": -0.1}}),
     "disturbance.turbulence.vertical_sigma_mps"),
    ("negative gust seed", set_key(["disturbance"], {"type": "wind", "seed": -1}), "disturbance.seed"),
    ("a guidance v_max the autopilot clamps", set_key(["guidance", "max_airspeed_mps"], 16.0), "guidance.max_airspeed_mps"),
    ("a guidance v_min below the autopilot's floor", set_key(["guidance", "min_airspeed_mps"], 10.0), "guidance.min_airspeed_mps"),
    ("v_max not above v_min", set_key(["guidance", "max_airspeed_mps"], 11.0), "guidance.max_airspeed_mps"),
    ("v_0 outside [v_min, v_max]", set_key(["formation", "airspeed_mps"], 15.5), "formation.airspeed_mps"),
    ("a point-mass aircraft in the circular formation", _point_mass_aircraft, "uav1.model"),
    ("a circular formation off an orbit", _circular_on_a_formation_change, "formation.type"),
    ("an obstacle", set_key(["obstacles"], [{"center_m": [0.0, 0.0, 100.0], "radius_m": 10.0}]), "obstacles"),
    ("an aircraft without a slot", delete_key(["formation", "slots_deg", "uav3"]), "formation.slots_deg.uav3"),
    ("a slot under a bad id", set_key(["formation", "slots_deg", "plane"], 10.0), "formation.slots_deg.plane"),
    ("the method in use without its section", delete_key(["collision_avoidance", "apffcm"]), "collision_avoidance.apffcm"),
    ("a paper-001 correction on the circular formation", set_key(["collision_avoidance", "method"], "apf"), "collision_avoidance.apf"),
    ("an unknown speed rule", set_key(["collision_avoidance", "apffcm", "speed_rule"], "path_following"),
     "collision_avoidance.apffcm.speed_rule"),
    ("d_o of 0", set_key(["collision_avoidance", "standard_apf", "danger_radius_m"], 0.0), "collision_avoidance.standard_apf.danger_radius_m"),
    ("a radius without margins", set_key(["collision_avoidance", "aircraft_radius_m"], 0.71), "collision_avoidance.pair_margins"),
]


@pytest.mark.parametrize("edit, key", [(e, k) for _, e, k in INVALID], ids=[n for n, *_ in INVALID])
def test_invalid_variant_raises_scenario_error_naming_the_key(edit, key):
    with pytest.raises(ScenarioError) as err:
        resolve_raw(modified(edit))
    assert err.value.key == key
    assert str(err.value).startswith(f"{key} = ") and "expected" in str(err.value)


@pytest.mark.parametrize("overrides, key", [({"aircraft": 5}, "formation.slots_deg.uav5"), ({"avoidance": "apf_cbf"}, "collision_avoidance.apf_cbf"),
                                            ({"observer": "fwnn"}, "--observer")])
def test_invalid_override_raises_scenario_error_naming_the_key(overrides, key):
    with pytest.raises(ScenarioError) as err:
        load(PAPER, **overrides)
    assert err.value.key == key


def test_a_paper_001_correction_needs_its_fields_and_paper_000s_methods_need_the_circular_formation():
    with pytest.raises(ScenarioError) as err:
        resolve_raw(edited(PAPER001_RAW, delete_key(["collision_avoidance", "reference_limits"])))
    assert err.value.key == "collision_avoidance.reference_limits"
    with pytest.raises(ScenarioError) as err:
        resolve_raw(edited(PAPER001_RAW, _apffcm_under_sliding_mode))
    assert err.value.key == "collision_avoidance.method" and "circular" not in err.value.expected.split("with")[0]


def test_every_invalid_variant_is_valid_without_its_edit():
    """The table is meaningful: the unedited file resolves."""
    assert resolve_raw(edited(PAPER_RAW, lambda raw: None)).ids == IDS
