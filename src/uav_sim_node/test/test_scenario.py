"""The scenario loader (uav_sim_node.scenario): what a file resolves to, the roster rule, the
graph, the overrides, and every kind of invalid input rejected with a message naming its key.

The tests run on BASE, a small scenario written here, so that tuning a shipped file never changes
what these tests check; the shipped files have their own tests (test_scenario_paper001.py,
tests/test_scenario_migration.py, tests/test_schema.py).
"""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from scenario_edits import delete_key, edited, resolve_raw, set_key
from uav_sim_node.frames import velocity_from_course
from uav_sim_node.scenario import ScenarioError, resolve

BASE_TEXT = """
name: base
duration_s: 60.0
step_s: 0.02
safety_distance_m: 10.0
formation: {type: orbit, center_m: [0.0, 0.0, 150.0], radius_m: 500.0, airspeed_mps: 40.0, direction: counterclockwise}
models:
  point_mass: {kind: point_mass, mass_kg: 200.0, drag_area_m2: 0.5, max_thrust_n: 3000.0, max_load_factor: 3.0,
               max_bank_deg: 60.0, min_airspeed_mps: 25.0}
  autopilot: {kind: kinematic, tau_course_s: 1.5, tau_airspeed_s: 2.0, tau_altitude_s: 4.0, tau_climb_s: 0.5,
              min_airspeed_mps: 25.0, max_airspeed_mps: 55.0, max_turn_rate_degps: 20.0, max_climb_rate_mps: 5.0}
aircraft:
  - {id: uav1, model: point_mass}
  - {id: uav2, model: point_mass, mass_kg: 203.0}
  - {id: uav3, model: autopilot}
  - {id: uav4, model: autopilot}
generate: {model: point_mass, phase_lag_deg: 8.0, radial_offset_m: 40.0, altitude_offset_m: 10.0}
guidance: {type: reference_tracking, position_gain_per_s: 0.25, velocity_gain_per_s: 1.0, consensus_gain_per_s: 0.1,
           max_correction_mps: 12.0}
communication:
  trigger:
    policy: periodic
    static: {threshold: 0.05, position_weight: 1.0, velocity_weight: 0.25, min_inter_event_s: 0.04}
    dynamic: {nu_per_s: 2.0, j_gain: 0.2, initial: 0.1, position_weight: 1.0, velocity_weight: 0.25, min_inter_event_s: 0.04}
  graph: {type: ring, in_neighbours: 2}
  estimate: reference_offset
"""
BASE = yaml.safe_load(BASE_TEXT)
IDS4 = ("uav1", "uav2", "uav3", "uav4")


def modified(edit, base=BASE):
    return edited(base, edit)


# ============================================================================ what a file resolves to

def test_listed_aircraft_keep_their_model_and_mass():
    sc = resolve(BASE_TEXT)
    assert sc.name == "base" and sc.source == BASE_TEXT
    assert sc.ids == IDS4 and [a.index for a in sc.aircraft] == [1, 2, 3, 4]
    assert [a.model_name for a in sc.aircraft] == ["point_mass", "point_mass", "autopilot", "autopilot"]
    assert [a.model.kind for a in sc.aircraft] == ["point_mass", "point_mass", "kinematic", "kinematic"]
    # uav1 takes its model's mass, uav2 its own; a kinematic model has none: the generated aircraft's, the generate model's
    assert [a.mass_kg for a in sc.aircraft] == [200.0, 203.0, 200.0, 200.0]
    assert (sc.duration_s, sc.step_s, sc.final_step, sc.safety_distance_m) == (60.0, 0.02, 3000, 10.0)


def test_angles_in_the_file_are_degrees_and_radians_once_resolved():
    sc = resolve(BASE_TEXT)
    plant = sc.aircraft[0].model.plant(200.0, sc.disturbance.at(1))
    assert plant.limits.max_bank_rad == pytest.approx(math.radians(60.0), rel=1e-15)
    kinematic = sc.aircraft[2].model.plant(1.0, sc.disturbance.at(3))
    assert kinematic.limits.max_turn_rate_radps == pytest.approx(math.radians(20.0), rel=1e-15)


def test_periodic_period_is_derived_from_the_step():
    """period_steps × step_s: one step by default, the period of the 'without ETM' case."""
    sc = resolve(BASE_TEXT)
    assert sc.communication.trigger.build(sc.step_s, None).period_s == 0.02
    sc = resolve_raw(modified(lambda r: r["communication"]["trigger"].__setitem__("periodic", {"period_steps": 5})))
    assert sc.communication.trigger.build(sc.step_s, None).period_s == pytest.approx(0.1)


def check_generate_rule(sc, n):
    """Slot k−1 at phase 2π(k−1)/N; the start 8° behind it, at R + 40 m, 10 m above, tangential at V."""
    o = sc.formation
    for a in sc.aircraft:
        assert a.phase_rad == pytest.approx(o.sense * 2 * math.pi * (a.index - 1) / n)
        init = a.initial
        rel = np.asarray(init.position_m) - np.asarray(o.center_m)
        assert math.hypot(rel[0], rel[1]) == pytest.approx(o.radius_m + 40.0)
        assert rel[2] == pytest.approx(10.0)
        theta = math.atan2(rel[1], rel[0])
        behind = a.phase_rad - o.sense * math.radians(8.0)
        assert math.remainder(theta - behind, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
        assert init.airspeed_mps == o.airspeed_mps and init.flight_path_rad == 0.0
        v = velocity_from_course(init.airspeed_mps, init.course_rad)
        assert np.dot(v[:2], rel[:2]) == pytest.approx(0.0, abs=1e-9)             # tangential
        assert np.sign(rel[0] * v[1] - rel[1] * v[0]) == o.sense                 # flying the orbit's way round
        assert -math.pi <= init.course_rad <= math.pi


def test_listed_aircraft_without_initial_state_follow_the_generate_rule():
    sc = resolve(BASE_TEXT)
    check_generate_rule(sc, 4)
    np.testing.assert_allclose(sc.aircraft[0].initial.position_m,
                               [540 * math.cos(math.radians(-8)), 540 * math.sin(math.radians(-8)), 160.0])


def test_aircraft_override_generates_the_missing_aircraft():
    sc = resolve(BASE_TEXT, aircraft=8)
    assert sc.ids == tuple(f"uav{k}" for k in range(1, 9))
    assert [a.model_name for a in sc.aircraft] == ["point_mass", "point_mass", "autopilot", "autopilot"] + ["point_mass"] * 4
    assert [a.mass_kg for a in sc.aircraft][4:] == [200.0] * 4
    check_generate_rule(sc, 8)
    assert sc.aircraft[4].phase_rad == pytest.approx(math.pi)


def test_clockwise_orbit_mirrors_the_slots_and_the_start():
    sc = resolve_raw(modified(lambda r: r["formation"].__setitem__("direction", "clockwise")), aircraft=6)
    assert sc.formation.sense == -1
    check_generate_rule(sc, 6)


def test_aircraft_override_smaller_than_the_list_and_duration_override():
    sc = resolve(BASE_TEXT, aircraft=2, duration_s=1.0)
    assert sc.ids == ("uav1", "uav2")
    assert sc.duration_s == 1.0 and sc.final_step == 50
    assert sc.communication.in_edges == {"uav1": (("uav2", 1.0),), "uav2": (("uav1", 1.0),)}  # ring clipped to N − 1 hops


@pytest.mark.parametrize("n", [4, 5, 8])
def test_ring_graph_with_two_in_neighbours(n):
    sc = resolve(BASE_TEXT, aircraft=n)
    ids = sc.ids
    for i, r in enumerate(ids):
        edges = sc.communication.in_edges[r]
        assert {s for s, _ in edges} == {ids[(i - 1) % n], ids[(i - 2) % n]}
        assert len(edges) == 2 and all(w == 1.0 for _, w in edges)
        assert [s for s, _ in edges] == [s for s in ids if s in {x for x, _ in edges}]  # roster order


@pytest.mark.parametrize("n, graph", [(4, {"type": "ring", "in_neighbours": 2}), (7, {"type": "ring", "in_neighbours": 3}),
                                      (5, {"type": "complete"}),
                                      (4, {"type": "explicit", "edges": [{"from": "uav1", "to": "uav2", "weight": 2.5},
                                                                          {"from": "uav3", "to": "uav2"},
                                                                          {"from": "uav2", "to": "uav4"}]})])
def test_out_neighbours_consistent_with_in_edges(n, graph):
    sc = resolve_raw(modified(lambda r: r["communication"].__setitem__("graph", graph)), aircraft=n)
    for s in sc.ids:
        outs = sc.out_neighbours(s)
        assert outs == tuple(r for r in sc.ids if s in {x for x, _ in sc.communication.in_edges[r]})
        assert s not in outs
    edges = {(s, r) for r in sc.ids for s, _ in sc.communication.in_edges[r]}
    assert sum(len(sc.out_neighbours(s)) for s in sc.ids) == len(edges)


def test_complete_and_explicit_graphs():
    complete = resolve_raw(modified(lambda r: r["communication"].__setitem__("graph", {"type": "complete"})))
    assert complete.communication.in_edges["uav3"] == (("uav1", 1.0), ("uav2", 1.0), ("uav4", 1.0))
    explicit = resolve_raw(modified(lambda r: r["communication"].__setitem__("graph", {"type": "explicit", "edges": [
        {"from": "uav4", "to": "uav1", "weight": 0.5}, {"from": "uav2", "to": "uav1"}]})))
    assert explicit.communication.in_edges == {"uav1": (("uav2", 1.0), ("uav4", 0.5)), "uav2": (), "uav3": (), "uav4": ()}
    assert explicit.communication.pinning == {a: 1.0 for a in IDS4}  # no `pinned`: everyone tracks its own reference


def test_sinusoidal_disturbance_and_explicit_initial_state():
    def edit(r):
        r["disturbance"] = {"type": "sinusoidal", "amplitude_mps2": [3, 4, 5], "frequency_radps": [0.3, 0.4, 0.5],
                            "axis_phase_deg": [0.0, 90.0, 0.0], "phase_per_index_deg": 30.0}
        r["aircraft"][1]["initial"] = {"position_m": [1, 2, 3], "airspeed_mps": 35, "course_deg": 90}
    sc = resolve_raw(modified(edit))
    # d_a(t) = A_a sin(ω_a t + i·30° + φ_a) for aircraft i = 2: d_y is a cosine
    t = 1.7
    expected = [3 * math.sin(0.3 * t + math.pi / 3), 4 * math.cos(0.4 * t + math.pi / 3), 5 * math.sin(0.5 * t + math.pi / 3)]
    np.testing.assert_allclose(sc.disturbance.at(2)(t), expected, rtol=1e-13)
    init = sc.aircraft[1].initial
    assert init.position_m == (1.0, 2.0, 3.0) and init.airspeed_mps == 35.0
    assert init.course_rad == pytest.approx(math.pi / 2) and init.flight_path_rad == 0.0


def test_spec_of_unknown_id_raises():
    with pytest.raises(ScenarioError, match="expected"):
        resolve(BASE_TEXT).spec("uav9")


# ============================================================================ invalid files

INVALID = [
    ("negative mass", set_key(["aircraft", 1, "mass_kg"], -5.0), "aircraft[1].mass_kg"),
    ("missing step_s", delete_key(["step_s"]), "step_s"),
    ("unknown top-level key", set_key(["colour"], "red"), "colour"),
    ("bad model kind", set_key(["models", "point_mass", "kind"], "rotorcraft"), "models.point_mass.kind"),
    ("duplicate id", set_key(["aircraft", 1, "id"], "uav1"), "aircraft[1].id"),
    ("id gap", set_key(["aircraft", 3, "id"], "uav5"), "aircraft"),
    ("malformed id", set_key(["aircraft", 0, "id"], "uav0"), "aircraft[0].id"),
    ("string for a number", set_key(["formation", "radius_m"], "five hundred"), "formation.radius_m"),
    ("NaN", set_key(["formation", "airspeed_mps"], float("nan")), "formation.airspeed_mps"),
    ("infinity", set_key(["safety_distance_m"], float("inf")), "safety_distance_m"),
    ("bool for a number", set_key(["step_s"], True), "step_s"),
    ("bad graph type", set_key(["communication", "graph", "type"], "star"), "communication.graph.type"),
    ("edge to unknown aircraft", set_key(["communication", "graph"], {"type": "explicit", "edges": [{"from": "uav1", "to": "uav9"}]}),
     "communication.graph.edges[0].to"),
    ("edge from unknown aircraft", set_key(["communication", "graph"], {"type": "explicit", "edges": [{"from": "uav0", "to": "uav1"}]}),
     "communication.graph.edges[0].from"),
    ("self-loop", set_key(["communication", "graph"], {"type": "explicit", "edges": [{"from": "uav2", "to": "uav2"}]}),
     "communication.graph.edges[0].to"),
    ("non-positive edge weight", set_key(["communication", "graph"], {"type": "explicit", "edges": [{"from": "uav1", "to": "uav2", "weight": 0}]}),
     "communication.graph.edges[0].weight"),
    ("ring of zero neighbours", set_key(["communication", "graph", "in_neighbours"], 0), "communication.graph.in_neighbours"),
    ("ring of 1.5 neighbours", set_key(["communication", "graph", "in_neighbours"], 1.5), "communication.graph.in_neighbours"),
    ("pinning an unknown aircraft", set_key(["communication", "graph", "pinned"], {"uav9": 1.0}), "communication.graph.pinned.uav9"),
    ("duration not a multiple of step_s", set_key(["duration_s"], 60.01), "duration_s"),
    ("bad disturbance vector", set_key(["disturbance"], {"type": "sinusoidal", "amplitude_mps2": [3, 4], "frequency_radps": [0.3, 0.4, 0.5]}),
     "disturbance.amplitude_mps2"),
    ("non-finite disturbance vector", set_key(["disturbance"], {"type": "sinusoidal", "amplitude_mps2": [3, 4, 5],
                                                             "frequency_radps": [0.3, float("nan"), 0.5]}), "disturbance.frequency_radps"),
    ("disturbance phase in radians", set_key(["disturbance"], {"type": "sinusoidal", "amplitude_mps2": [3, 4, 5],
                                                            "frequency_radps": [0.3, 0.4, 0.5], "axis_phase_rad": [0, 1.57, 0]}),
     "disturbance.axis_phase_rad"),
    ("unknown model key", set_key(["models", "autopilot", "max_bank_deg"], 30.0), "models.autopilot.max_bank_deg"),
    ("max airspeed below min", set_key(["models", "autopilot", "max_airspeed_mps"], 20.0), "models.autopilot.max_airspeed_mps"),
    ("bank beyond 90 degrees", set_key(["models", "point_mass", "max_bank_deg"], 120.0), "models.point_mass.max_bank_deg"),
    ("missing model parameter", delete_key(["models", "point_mass", "max_thrust_n"]), "models.point_mass.max_thrust_n"),
    ("unknown aircraft model", set_key(["aircraft", 2, "model"], "glider"), "aircraft[2].model"),
    ("unknown generate model", set_key(["generate", "model"], "glider"), "generate.model"),
    ("incomplete initial state", set_key(["aircraft", 0, "initial"], {"position_m": [0, 0, 150], "airspeed_mps": 40}),
     "aircraft[0].initial.course_deg"),
    ("bad estimator", set_key(["communication", "estimate"], "kalman"), "communication.estimate"),
    ("zero period", set_key(["communication", "trigger", "periodic"], {"period_steps": 0}), "communication.trigger.periodic.period_steps"),
    ("period in seconds", set_key(["communication", "trigger", "periodic"], {"period_s": 0.02}), "communication.trigger.periodic.period_s"),
    ("unknown trigger policy", set_key(["communication", "trigger", "policy"], "dynamic_etm"), "communication.trigger.policy"),
    ("negative dynamic nu", set_key(["communication", "trigger", "dynamic", "nu_per_s"], -2.0), "communication.trigger.dynamic.nu_per_s"),
    ("missing static threshold", set_key(["communication", "trigger", "static"], {"position_weight": 1.0, "velocity_weight": 1.0,
                                                                                "min_inter_event_s": 0.0}), "communication.trigger.static.threshold"),
    ("unknown trigger key", set_key(["communication", "trigger", "dynamic", "sigma"], 1.0), "communication.trigger.dynamic.sigma"),
    ("policy without parameters", lambda raw: raw["communication"].__setitem__("trigger", {"policy": "static"}),
     "communication.trigger.static"),
    ("bad orbit direction", set_key(["formation", "direction"], "sideways"), "formation.direction"),
    ("negative gain", set_key(["guidance", "position_gain_per_s"], -1.0), "guidance.position_gain_per_s"),
    ("empty name", set_key(["name"], ""), "name"),
    ("aircraft not a list", set_key(["aircraft"], {"id": "uav1"}), "aircraft"),
    ("no aircraft", set_key(["aircraft"], []), "aircraft"),
    ("no models", set_key(["models"], {}), "models"),
    ("centre not a vector", set_key(["formation", "center_m"], [0, 0]), "formation.center_m"),
    ("no safety distance without avoidance", delete_key(["safety_distance_m"]), "safety_distance_m"),
    ("a seed nothing reads", set_key(["seed"], 1), "seed"),
]


@pytest.mark.parametrize("edit, key", [(e, k) for _, e, k in INVALID], ids=[n for n, _, _ in INVALID])
def test_invalid_variant_raises_scenario_error_naming_the_key(edit, key):
    with pytest.raises(ScenarioError) as err:
        resolve_raw(modified(edit))
    message = str(err.value)
    assert err.value.key == key
    assert message.startswith(f"{key} = ")
    assert "expected" in message


def test_every_invalid_variant_is_valid_without_its_edit():
    """The table is meaningful: the unedited base resolves."""
    assert resolve_raw(copy.deepcopy(BASE)).ids == IDS4


def test_an_unknown_key_lists_the_allowed_ones():
    with pytest.raises(ScenarioError) as err:
        resolve_raw(modified(set_key(["formation", "centre_m"], [0, 0, 0])))
    assert err.value.expected == "no such key here (allowed: airspeed_mps, center_m, direction, radius_m, slots_deg, type)"


@pytest.mark.parametrize("overrides, key", [({"aircraft": 0}, "--aircraft"), ({"aircraft": 2.0}, "--aircraft"),
                                            ({"aircraft": True}, "--aircraft"), ({"duration_s": -1.0}, "--duration"),
                                            ({"duration_s": 1.001}, "duration_s"), ({"trigger": "sometimes"}, "--trigger"),
                                            ({"avoidance": "apf"}, "--avoidance"), ({"observer": "fwnn"}, "--observer")])
def test_invalid_overrides(overrides, key):
    with pytest.raises(ScenarioError, match="expected") as err:
        resolve(BASE_TEXT, **overrides)
    assert err.value.key == key


def test_trigger_override_needs_the_policys_parameters():
    sc = resolve(BASE_TEXT, trigger="dynamic")
    assert sc.communication.policy == "dynamic" and sc.communication.trigger.parameters().nu_per_s == 2.0
    without = modified(lambda r: r["communication"]["trigger"].pop("static"))
    with pytest.raises(ScenarioError) as err:
        resolve_raw(without, trigger="static")
    assert err.value.key == "communication.trigger.static"


@pytest.mark.parametrize("text", ["[1, 2, 3]", "name: x\n  bad: indent: here\n", ""])
def test_unparsable_or_non_mapping_file(text):
    with pytest.raises(ScenarioError, match="expected"):
        resolve(text)


def test_missing_file(tmp_path):
    from uav_sim_node.scenario import load

    with pytest.raises(ScenarioError, match="expected a readable file"):
        load(tmp_path / "nope.yaml")


def test_every_guidance_type_has_its_builder_and_no_other_falls_back():
    from formation_guidance.config import CircularFormationConfig, ReferenceTrackingConfig, SlidingModeConfig
    from uav_sim_node.agent import (build_circular_formation, build_formation_guidance, build_reference_tracker,
                                    guidance_builder)

    builders = {SlidingModeConfig: build_formation_guidance, CircularFormationConfig: build_circular_formation,
                ReferenceTrackingConfig: build_reference_tracker}
    for config_class, builder in builders.items():
        assert guidance_builder(config_class.model_construct()) is builder
    with pytest.raises(TypeError, match="expected a sliding_mode, circular_formation or reference_tracking"):
        guidance_builder(object())
