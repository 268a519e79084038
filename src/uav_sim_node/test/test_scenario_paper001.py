"""The paper-001 scenario (ros_ws/config/paper001_formation.yaml) through the loader
(uav_sim_node.scenario): what it resolves to, the --avoidance and --observer overrides, each
aircraft's desired trajectory (Scenario.desired_trajectory) against the file's stage offsets in closed
form, and the invalid variants of its sections, each a ScenarioError naming its key. Values are
checked against the paper (Tables 1-2, §4), not against the file itself."""
from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from scenario_edits import edited, resolve_raw, set_key
from uav_sim_node.frames import course_to_yaw
from formation_guidance.config import FormationChangeConfig
from uav_sim_node.scenario import ScenarioError, load, resolve

REPO = Path(__file__).resolve().parents[3]
PAPER = REPO / "ros_ws" / "config" / "paper001_formation.yaml"
PAPER_TEXT = PAPER.read_text()
PAPER_RAW = yaml.safe_load(PAPER_TEXT)
DEFAULT_RAW = yaml.safe_load((REPO / "ros_ws" / "config" / "default.yaml").read_text())
IDS = ("uav1", "uav2", "uav3", "uav4")
TAU_S = float(PAPER_RAW["formation"]["time_constant_s"])  # τ of the transitions (the file's choice, see its header)


def modified(edit, base=PAPER_RAW):
    return edited(base, edit)


# ============================================================================ the file as it is

def test_paper_file_resolves_to_four_point_mass_aircraft_with_table_1_states():
    sc = load(PAPER)
    assert sc.name == "paper001_formation" and sc.source == PAPER_TEXT
    assert sc.ids == IDS
    assert [a.model.kind for a in sc.aircraft] == ["point_mass"] * 4
    assert [a.mass_kg for a in sc.aircraft] == [200.0, 203.0, 198.0, 204.0]  # Table 1
    assert (sc.duration_s, sc.step_s, sc.final_step) == (100.0, 0.02, 5000)
    # Table 1: x = 0, y = 150/50/−50/−150, z = −50, V = 200 m/s, γ = ψ = 0.01 rad (0.573°)
    for a, y in zip(sc.aircraft, (150.0, 50.0, -50.0, -150.0)):
        init = a.initial
        assert init.position_m == (0.0, y, -50.0)
        assert init.airspeed_mps == 200.0
        assert init.flight_path_rad == pytest.approx(0.01, abs=1e-6)
        assert course_to_yaw(init.course_rad) == pytest.approx(0.01, abs=1e-6)  # ENU heading from the x axis


def test_paper_file_formation_obstacle_and_sections():
    sc = load(PAPER)
    f = sc.formation
    assert isinstance(f, FormationChangeConfig)
    # §4: x = 200 t for every aircraft, stages switching at 10 s and 40 s
    assert (f.start_m, f.velocity_mps, f.stage_times_s) == ((0.0, 0.0, 0.0), (200.0, 0.0, 0.0), [0.0, 10.0, 40.0])
    assert f.offsets_m["uav2"] == [(0.0, 50.0, 0.0), (0.0, 50.0, 50.0), (0.0, 10.0, 10.0)]
    assert [(o.center_m, o.radius_m) for o in sc.obstacles] == [((6000.0, 50.0, 80.0), 15.0)]
    a = sc.avoidance
    assert a.method == "apf_cbf"
    # r_i = 1.5 m (our choice, see the file) and Table 2's ε_min = 3, ε_max = 5 for pairs: r̲_ij = 9 m, r̄_ij = 15 m
    assert (a.aircraft_radius_m, a.pair_margins.eps_min, a.pair_margins.eps_max) == (1.5, 3.0, 5.0)
    assert sc.safety_distance_m == a.pair_minimum_m == 9.0  # derived, not typed in
    assert a.obstacle_minimum_m(15.0) == pytest.approx(49.5)
    g = sc.guidance
    assert g.type == "sliding_mode"
    assert g.surface_per_s == (0.5, 0.5, 0.5)  # Λ of Table 2
    o = g.observer
    assert o.type == "fwnn" and 0.5 < o.exponent < 1.0  # Theorem 2
    c = sc.communication
    assert (c.policy, c.estimator) == ("dynamic", "reference_offset")
    dynamic = c.trigger.parameters()
    assert (dynamic.nu_per_s, dynamic.j_gain) == (2.0, 0.2)  # ν, J_i of Table 2
    assert c.pinning == {a: 1.0 for a in IDS}  # every aircraft pinned: Theorem 3 holds (see the file's header)
    # the directed ring with two in-neighbours: uavK hears uav(K−1) and uav(K−2), cyclically
    assert {r: {s for s, _ in e} for r, e in c.in_edges.items()} == {
        "uav1": {"uav4", "uav3"}, "uav2": {"uav1", "uav4"}, "uav3": {"uav2", "uav1"}, "uav4": {"uav3", "uav2"}}
    # §4: d_x = 3 sin(0.3t + iπ/6), d_y = 4 cos(0.4t + iπ/6), d_z = 5 sin(0.5t + iπ/6)
    for i in (1, 4):
        for t in (0.0, 12.3):
            phase = i * math.pi / 6
            np.testing.assert_allclose(sc.disturbance.at(i)(t), [3 * math.sin(0.3 * t + phase), 4 * math.cos(0.4 * t + phase),
                                                                 5 * math.sin(0.5 * t + phase)], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("method", ["apf", "none", "apf_cbf"])
def test_avoidance_override(method):
    sc = load(PAPER, avoidance=method)
    assert sc.avoidance.method == method
    assert sc.avoidance.model_dump(exclude={"method"}) == load(PAPER).avoidance.model_dump(exclude={"method"})  # the same numbers
    assert sc.guidance == load(PAPER).guidance  # nothing else changes


@pytest.mark.parametrize("observer", ["neural", "none", "fwnn"])
def test_observer_override(observer):
    sc = load(PAPER, observer=observer)
    assert sc.observer_type == observer
    if observer != "none":
        base = load(PAPER).guidance.observer.model_dump(exclude={"type"})
        assert sc.guidance.observer.model_dump(exclude={"type"}) == base
    assert sc.avoidance == load(PAPER).avoidance


@pytest.mark.parametrize("overrides, key", [({"avoidance": "cbf"}, "--avoidance"), ({"observer": "kalman"}, "--observer")])
def test_unknown_override_values_are_rejected(overrides, key):
    with pytest.raises(ScenarioError) as err:
        load(PAPER, **overrides)
    assert err.value.key == key


# ============================================================================ slot references against the file

def file_offset(aircraft: str, t: float) -> np.ndarray:
    """o(t) from the file's numbers: o_0 before t_1; o_s + (o(t_s) − o_s) e^{−(t − t_s)/τ} from t_s."""
    f = PAPER_RAW["formation"]
    times, tau = f["stage_times_s"], f["time_constant_s"]
    stages = [np.array(o, float) for o in f["offsets_m"][aircraft]]
    o = stages[0]
    for s in range(1, len(times)):
        if t < times[s]:
            break
        end = times[s + 1] if s + 1 < len(times) else math.inf
        o = stages[s] + (o - stages[s]) * math.exp(-(min(t, end) - times[s]) / tau)
    return o


@pytest.mark.parametrize("aircraft", IDS)
def test_desired_trajectory_is_the_files_stage_offsets_in_closed_form(aircraft):
    sc = load(PAPER)
    ref = sc.desired_trajectory(aircraft)
    stages = [np.array(o, float) for o in PAPER_RAW["formation"]["offsets_m"][aircraft]]
    centre = lambda t: np.array([200.0 * t, 0.0, 0.0])  # noqa: E731 — start (0, 0, 0), 200 m/s east
    tau = TAU_S
    # t = 0: on the first offset, flying the formation velocity
    np.testing.assert_allclose(ref.sample(0.0).position_m, stages[0], atol=1e-12)
    np.testing.assert_allclose(ref.sample(0.0).velocity_mps, [200.0, 0.0, 0.0], atol=1e-12)
    # just after 10 s: still at o_0 (continuous), heading for o_1 at (o_1 − o_0)/τ
    for dt in (0.0, 1e-9, 2.0, 29.0):
        t = 10.0 + dt
        expected = stages[1] + (stages[0] - stages[1]) * math.exp(-dt / tau)
        np.testing.assert_allclose(ref.sample(t).position_m, centre(t) + expected, rtol=0, atol=1e-9)
        np.testing.assert_allclose(ref.sample(t).position_m, centre(t) + file_offset(aircraft, t), rtol=0, atol=1e-9)
    np.testing.assert_allclose(ref.sample(10.0).velocity_mps - [200.0, 0.0, 0.0], (stages[1] - stages[0]) / tau, atol=1e-12)
    # just after 40 s: from o(40) = o_1 + (o_0 − o_1) e^{−30/τ} towards o_2
    o40 = stages[1] + (stages[0] - stages[1]) * math.exp(-30.0 / tau)
    for dt in (0.0, 1e-9, 3.0, 60.0):
        t = 40.0 + dt
        expected = stages[2] + (o40 - stages[2]) * math.exp(-dt / tau)
        np.testing.assert_allclose(ref.sample(t).position_m, centre(t) + expected, rtol=0, atol=1e-9)
        np.testing.assert_allclose(ref.sample(t).position_m, centre(t) + file_offset(aircraft, t), rtol=0, atol=1e-9)
    np.testing.assert_allclose(ref.sample(40.0).velocity_mps - [200.0, 0.0, 0.0], (stages[2] - o40) / tau, atol=1e-12)
    # and each aircraft starts on its slot: the Table 1 position is p_d(0) 50 m below the datum
    np.testing.assert_allclose(sc.spec(aircraft).initial.position_m, ref.sample(0.0).position_m + [0.0, 0.0, -50.0])


def test_slots_form_the_papers_squares():
    """After the transitions: the 100 m square of stage 2 just before 40 s (to within 100 e^{−30/τ} m), the
    20 m square long after 40 s (to within 40 e^{−60/τ} m)."""
    sc = load(PAPER)
    refs = {a: sc.desired_trajectory(a) for a in IDS}
    late = np.array([refs[a].sample(100.0).position_m[1:] for a in IDS])
    np.testing.assert_allclose(late, [[10, -10], [10, 10], [-10, 10], [-10, -10]], rtol=0,
                               atol=(40 + 100 * math.exp(-30 / TAU_S)) * math.exp(-60 / TAU_S) + 1e-9)
    square = np.array([refs[a].sample(np.nextafter(40.0, 0.0)).position_m[1:] for a in IDS])
    np.testing.assert_allclose(square, [[50, -50], [50, 50], [-50, 50], [-50, -50]], rtol=0, atol=100 * math.exp(-30 / TAU_S) + 1e-9)


# ============================================================================ invalid variants

def _explicit(*edges):
    return set_key(["communication", "graph"], {"type": "explicit", "pinned": {"uav1": 1.0},
                                             "edges": [{"from": a, "to": b} for a, b in edges]})


def _kinematic_aircraft(raw):
    raw["models"]["autopilot"] = copy.deepcopy(DEFAULT_RAW["models"]["autopilot"])
    raw["aircraft"][2]["model"] = "autopilot"


INVALID = [
    # a chain uav1 → uav2 → uav3 that never reaches uav4
    ("uav4 unreached", _explicit(("uav1", "uav2"), ("uav2", "uav3"), ("uav4", "uav3")), "communication.graph", ["uav4"]),
    # edges only into the pinned aircraft: it reaches nobody
    ("pinned reaches nobody", _explicit(("uav2", "uav1"), ("uav3", "uav1"), ("uav4", "uav1")), "communication.graph",
     ["uav2", "uav3", "uav4"]),
    ("nobody pinned", set_key(["communication", "graph", "pinned"], {"uav1": 0.0}), "communication.graph.pinned", []),
    ("empty pinning", set_key(["communication", "graph", "pinned"], {}), "communication.graph.pinned", []),
    ("negative pinning", set_key(["communication", "graph", "pinned"], {"uav1": 1.0, "uav2": -1.0}),
     "communication.graph.pinned.uav2", []),
    ("kinematic model under sliding mode", _kinematic_aircraft, "uav3.model", []),
    ("eps_min = eps_max", set_key(["collision_avoidance", "pair_margins", "eps_min"], 5.0), "collision_avoidance.pair_margins.eps_max", []),
    ("eps_min > eps_max", set_key(["collision_avoidance", "pair_margins", "eps_min"], 6.0), "collision_avoidance.pair_margins.eps_max", []),
    ("obstacle eps_min ≥ eps_max", set_key(["collision_avoidance", "obstacle_margins", "eps_max"], 3.0), "collision_avoidance.obstacle_margins.eps_max", []),
    ("eps_min not above 1", set_key(["collision_avoidance", "pair_margins", "eps_min"], 1.0), "collision_avoidance.pair_margins.eps_min", []),
    ("minimum airspeed above the formation's speed", set_key(["collision_avoidance", "reference_limits", "min_airspeed_mps"], 210.0),
     "collision_avoidance.reference_limits.min_airspeed_mps", []),
    ("the method in use without its section", lambda raw: raw["collision_avoidance"].pop("apf_cbf"), "collision_avoidance.apf_cbf", []),
    ("a safety distance avoidance derives", set_key(["safety_distance_m"], 9.0), "safety_distance_m", []),
    ("unknown avoidance key with method none", lambda raw: raw["collision_avoidance"].update(method="none", bogus_key=1),
     "collision_avoidance.bogus_key", []),
    ("observer grid missing the initial velocity", set_key(["guidance", "observer", "grid_lower_mps"], [205.0, -60.0, -60.0]),
     "guidance.observer.grid_lower_mps", ["uav1"]),
    ("formation offsets under a bad id", set_key(["formation", "offsets_m", "plane7"], [[0.0, 0.0, 0.0]] * 3), "formation.offsets_m.plane7", []),
    ("obstacle eps_min not above 1", set_key(["collision_avoidance", "obstacle_margins", "eps_min"], 0.5), "collision_avoidance.obstacle_margins.eps_min", []),
    ("obstacle radius 0", set_key(["obstacles", 0, "radius_m"], 0.0), "obstacles[0].radius_m", []),
    ("negative obstacle radius", set_key(["obstacles", 0, "radius_m"], -15.0), "obstacles[0].radius_m", []),
    ("stage times decreasing", set_key(["formation", "stage_times_s"], [0.0, 40.0, 10.0]), "formation.stage_times_s", []),
    ("stage times repeated", set_key(["formation", "stage_times_s"], [0.0, 10.0, 10.0]), "formation.stage_times_s", []),
    ("stage times not from 0", set_key(["formation", "stage_times_s"], [1.0, 10.0, 40.0]), "formation.stage_times_s", []),
    ("offsets one stage short", set_key(["formation", "offsets_m", "uav2"], [[0.0, 50.0, 0.0], [0.0, 50.0, 50.0]]),
     "formation.offsets_m.uav2", []),
    ("offsets one stage long", set_key(["formation", "offsets_m", "uav3"], [[0.0, 0.0, 0.0]] * 4), "formation.offsets_m.uav3", []),
    ("offset not a vector", set_key(["formation", "offsets_m", "uav1", 1], [0.0, 50.0]), "formation.offsets_m.uav1[1]", []),
    ("observer exponent 0.5", set_key(["guidance", "observer", "exponent"], 0.5), "guidance.observer.exponent", []),
    ("observer exponent 1", set_key(["guidance", "observer", "exponent"], 1.0), "guidance.observer.exponent", []),
    ("observer exponent 1.2", set_key(["guidance", "observer", "exponent"], 1.2), "guidance.observer.exponent", []),
    ("positive min load factor", set_key(["models", "point_mass", "min_load_factor"], 0.5),
     "models.point_mass.min_load_factor", []),
    ("non-positive sliding gain", set_key(["guidance", "reaching_per_s"], [2.0, 0.0, 2.0]), "guidance.reaching_per_s", []),
    ("unknown avoidance method", set_key(["collision_avoidance", "method"], "cbf"), "collision_avoidance.method", []),
    ("zero formation velocity", set_key(["formation", "velocity_mps"], [0.0, 0.0, 0.0]), "formation.velocity_mps", []),
]


@pytest.mark.parametrize("edit, key, named", [(e, k, n) for _, e, k, n in INVALID], ids=[n for n, *_ in INVALID])
def test_invalid_variant_raises_scenario_error_naming_the_key(edit, key, named):
    with pytest.raises(ScenarioError) as err:
        resolve_raw(modified(edit))
    message = str(err.value)
    assert err.value.key == key
    assert message.startswith(f"{key} = ") and "expected" in message
    for aircraft in named:  # the unreached aircraft are named
        assert aircraft in err.value.expected
    if named:
        assert [a for a in IDS if a in err.value.expected.split("reaches")[-1]] == named


def test_the_unedited_paper_file_and_a_reaching_explicit_graph_resolve():
    """The table is meaningful: the file resolves, and so does an explicit chain uav1 → uav2 → uav3 → uav4."""
    assert resolve_raw(copy.deepcopy(PAPER_RAW)).ids == IDS
    sc = resolve_raw(modified(_explicit(("uav1", "uav2"), ("uav2", "uav3"), ("uav3", "uav4"))))
    assert sc.communication.in_edges == {"uav1": (), "uav2": (("uav1", 1.0),), "uav3": (("uav2", 1.0),),
                                         "uav4": (("uav3", 1.0),)}
    assert sc.communication.pinning == {"uav1": 1.0, "uav2": 0.0, "uav3": 0.0, "uav4": 0.0}
    # pinning another aircraft as well that reaches nobody new is fine too
    sc = resolve_raw(modified(lambda r: r["communication"]["graph"].__setitem__("pinned", {"uav1": 1.0, "uav3": 0.5})))
    assert sc.communication.pinning == {"uav1": 1.0, "uav2": 0.0, "uav3": 0.5, "uav4": 0.0}


def test_fifth_aircraft_without_a_formation_slot_is_rejected():
    with pytest.raises(ScenarioError) as err:
        load(PAPER, aircraft=5)
    assert err.value.key == "formation.offsets_m.uav5"
    # with a slot for it, the fifth aircraft is generated on it
    def add_slot(raw):
        raw["formation"]["offsets_m"]["uav5"] = [[-30.0, 0.0, 0.0], [-30.0, 0.0, 0.0], [-30.0, 0.0, 0.0]]
    sc = resolve_raw(modified(add_slot), aircraft=5)
    assert sc.ids == IDS + ("uav5",)
    assert sc.spec("uav5").initial.position_m == (-30.0, 0.0, 0.0)
    assert sc.spec("uav5").initial.airspeed_mps == 200.0
    assert sc.spec("uav5").model.kind == "point_mass"


def test_apf_cbf_avoidance_needs_the_sliding_mode_guidance():
    """The default scenario (reference_tracking guidance) with the paper's collision_avoidance section."""
    def add_avoidance(raw):
        raw["collision_avoidance"] = copy.deepcopy(PAPER_RAW["collision_avoidance"])
        raw["collision_avoidance"]["reference_limits"]["min_airspeed_mps"] = 30.0  # below the default formation's 40 m/s
        del raw["safety_distance_m"]
    with pytest.raises(ScenarioError) as err:
        resolve_raw(modified(add_avoidance, base=DEFAULT_RAW))
    assert err.value.key == "collision_avoidance.method"
    assert "reference_tracking" in err.value.expected
    # the plain APF as well, the error naming the override; with --avoidance none the same file is fine
    with pytest.raises(ScenarioError) as err:
        resolve_raw(modified(add_avoidance, base=DEFAULT_RAW), avoidance="apf")
    assert err.value.key == "--avoidance"
    assert resolve_raw(modified(add_avoidance, base=DEFAULT_RAW), avoidance="none").avoidance.method == "none"


def test_observer_none_in_the_file_takes_the_none_override_and_refuses_another():
    """A recording of a scenario without observer carries `observer: none` in its facts and is
    resolved again with that override (stats, compare): it must resolve; an observer the file
    does not configure cannot be asked for."""
    def no_observer(raw):
        raw["guidance"]["observer"] = {"type": "none"}
    assert resolve_raw(modified(no_observer), observer="none").observer_type == "none"
    with pytest.raises(ScenarioError) as err:
        resolve_raw(modified(no_observer), observer="fwnn")
    assert err.value.key == "--observer"


def test_observer_override_on_guidance_without_observer():
    assert resolve_raw(DEFAULT_RAW, observer="none").observer_type == "none"
    with pytest.raises(ScenarioError) as err:
        resolve_raw(DEFAULT_RAW, observer="fwnn")
    assert err.value.key == "--observer" and "reference_tracking" in err.value.expected
