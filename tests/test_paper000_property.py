"""Property: APFfCM keeps the circular formation apart from any placement on the orbit, in gusts,
through the whole stack. Four 6-DOF Zagis under their autopilots (ros_ws/config/paper000_circular.yaml
with its target formation, gains and communication) start anywhere on the orbit in any order,
each pair outside the other's danger zone, in Beard & McLain Table 4.1 light turbulence (one shared
Dryden field, its seed drawn too), and re-order for 100 s in the in-process runner.

Claim: no pair comes closer than APFfCM's lag-free separation floor min(d_x, T_tresh/R)
(`apffcm.separation_floor_m` with τ_χ = 0; d_x the dominance distance of the commanded fields, R
the largest distance from the centre flown), and nobody collides (the Zagi's span). The 6-DOF
course loop has no first-order τ_χ for the floor's lag term (see tests/test_paper000_e2e.py).
The core's own property test (formation_guidance/test/test_circular_formation.py) checks the lagged
floor on kinematic aircraft that hear each other exactly; this one goes through the scenario loader,
the agents, the event gate and the neighbour estimates built from CDR broadcasts. Three placements
in the default suite (about 5 s of CPU each: the 6-DOF plant in gusts is the cost); the same claim
over 20 more seeded placements is bench/paper000_placements.py (bench/results/paper000_placements.json).
"""
from __future__ import annotations

import math

import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from collision_avoidance.apffcm import separation_floor_m
from conftest import REPO
from swarm_analysis.circular import FlightRecorder, paper000_stats
from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import resolve

BASE = yaml.safe_load((REPO / "ros_ws" / "config" / "paper000_circular.yaml").read_text())
IDS = ("uav1", "uav2", "uav3", "uav4")
RADIUS_M, DANGER_RADIUS_M = BASE["formation"]["radius_m"], BASE["collision_avoidance"]["apffcm"]["danger_radius_m"]
MIN_GAP_RAD = 2.0 * math.asin(DANGER_RADIUS_M / (2.0 * RADIUS_M))
"""The central angle whose chord is d_o: neighbours on the orbit this far apart start outside each
other's danger zone (and the others, two gaps apart either way round, further)."""
LIGHT_TURBULENCE = {"horizontal_sigma_mps": 1.06, "horizontal_length_m": 200.0, "vertical_sigma_mps": 0.7, "vertical_length_m": 50.0}
DURATION_S = 100.0
"""The phase errors close at ≥ (4/3) k_θ = 0.053/s (four aircraft hearing each other) while unsaturated:
100 s covers the encounters."""


def placement(order, weights, first_phase_rad: float) -> dict[str, float]:
    """Phases along the direction of flight (rad) of the aircraft in `order` from `first_phase_rad`
    on, consecutive ones MIN_GAP_RAD apart plus the shares (`weights`, positive) of the slack
    round the orbit: every placement with consecutive aircraft at least MIN_GAP_RAD apart, drawn
    constructively (no filtering)."""
    slack = 2.0 * math.pi - len(order) * MIN_GAP_RAD
    phase, out = first_phase_rad, {}
    for aircraft, weight in zip(order, weights):
        out[aircraft] = phase
        phase += MIN_GAP_RAD + slack * weight / sum(weights)
    return out


@st.composite
def placements(draw) -> dict[str, float]:
    """Four phases in any order (`placement`)."""
    return placement(draw(st.permutations(IDS)), [draw(st.floats(0.0, 1.0)) + 1e-3 for _ in IDS], draw(st.floats(-math.pi, math.pi)))


def gusty_scenario(phases: dict[str, float], seed: int):
    """The shipped scenario from `phases`, on the orbit, tangent at v_0, in a shared gust field."""
    raw = yaml.safe_load(yaml.safe_dump(BASE))
    cx, cy, cz = BASE["formation"]["center_m"]
    speed = BASE["formation"]["airspeed_mps"]
    for entry in raw["aircraft"]:
        polar = -phases[entry["id"]]  # clockwise: polar angle = −phase
        course = math.pi / 2.0 - (polar - math.pi / 2.0)  # clockwise tangent: ENU yaw = polar − π/2
        entry["initial"] = {"position_m": [cx + RADIUS_M * math.cos(polar), cy + RADIUS_M * math.sin(polar), cz],
                            "airspeed_mps": speed, "course_deg": math.degrees(course)}
    raw["duration_s"] = DURATION_S
    raw["disturbance"] = {"type": "wind", "turbulence": LIGHT_TURBULENCE, "seed": seed}
    return resolve(yaml.safe_dump(raw, sort_keys=False))


def test_the_base_scenario_flies_clockwise_six_dof_aircraft():
    """The placement rule above assumes both."""
    scenario = gusty_scenario({a: -k * math.pi / 2.0 for k, a in enumerate(IDS)}, 0)
    assert scenario.formation.sense == -1
    assert {a.model.kind for a in scenario.aircraft} == {"six_dof"}


@settings(max_examples=3, deadline=None)
@given(placements(), st.integers(0, 2**16))
def test_apffcm_keeps_every_pair_above_the_floor_from_any_placement_in_gusts(phases, seed):
    scenario = gusty_scenario(phases, seed)
    recorder = FlightRecorder(scenario.ids)
    InProcessSwarm(scenario).run([recorder])
    stats = paper000_stats(scenario, recorder.flight)
    guidance = scenario.guidance
    params = scenario.avoidance.circular(guidance.min_airspeed_mps, guidance.max_airspeed_mps).params
    floor = separation_floor_m(params, 0.0, scenario.formation.radius_m + stats.max_path_error_m)
    assert floor > scenario.safety_distance_m
    assert stats.min_separation_m >= floor, (stats.min_separation_m, floor)
