"""Safety invariant of the paper-001 stack, property-tested in the in-process runner.

Random cases derived from ros_ws/config/paper001_formation.yaml: four point-mass aircraft at
200 m/s start in random slots (at least 24 m apart, so none starts inside a pair's potential
band) and change at t = 2 s to a random permutation of those slots, jittered by up to 3 m: their
paths cross, and each pair's APF-CBF rows must keep it apart. In half the cases an obstacle sits
on one aircraft's new path, up to 20 m off it, at x = 1600 m (t ≈ 8 s). Every aircraft hears
every other (complete graph) and tracks its own reference (all pinned).

Invariant (issue: "no aircraft pair comes closer than r̲_ij and no aircraft closer to an
obstacle than r̲_ik while the QP is feasible"): in a run where no safety QP of any aircraft fell
back (every step's QP solved or passed through), every pair keeps d_ij ≥ r̲_ij and every aircraft
d_ik ≥ r̲_ik at every recorded state. Runs with fallbacks are not hidden: whenever a distance
falls below its r̲, the recording's own diagnostics must report fallbacks; each case's outcome
is a hypothesis event (`pytest --hypothesis-show-statistics` lists them).
"""
from __future__ import annotations

import itertools

import numpy as np
import yaml
from hypothesis import HealthCheck, event, given, note, settings
from hypothesis import strategies as st

from conftest import REPO
from uav_sim_node.recording import read_raw
from uav_sim_node.ros import wire
from uav_sim_node.ros.insim import run_inprocess
from uav_sim_node.scenario import resolve

PAPER001 = REPO / "ros_ws" / "config" / "paper001_formation.yaml"
IDS = ("uav1", "uav2", "uav3", "uav4")
DURATION_S = 14.0
SWITCH_S = 2.0
OBSTACLE_X_M = 1600.0

GRID_M = ((-20.0, -20.0), (-20.0, 20.0), (20.0, -20.0), (20.0, 20.0))
offsets = st.tuples(st.floats(-8.0, 8.0), st.floats(-8.0, 8.0))
slot_sets = st.tuples(st.floats(1.0, 2.0), st.lists(offsets, min_size=4, max_size=4)).map(
    lambda scaled: [(scaled[0] * (gy + dy), scaled[0] * (gz + dz)) for (gy, gz), (dy, dz) in zip(GRID_M, scaled[1])])
"""Slots in the y-z plane: a 40 m square's corners moved by up to 8 m and scaled by 1-2, so
that no two are closer than 24 m (beyond every pair's potential band)."""
jitters = st.lists(st.tuples(*[st.floats(-3.0, 3.0)] * 2), min_size=4, max_size=4)


def case_scenario(slots, permutation, jitter, obstacle) -> str:
    raw = yaml.safe_load(PAPER001.read_text())
    raw["duration_s"] = DURATION_S
    formation = raw["formation"]
    formation["stage_times_s"] = [0.0, SWITCH_S]
    formation["time_constant_s"] = 3.0
    for i, aircraft in enumerate(IDS):
        (y0, z0), (y1, z1) = slots[i], slots[permutation[i]]
        formation["offsets_m"][aircraft] = [[0.0, y0, z0], [0.0, y1 + jitter[i][0], z1 + jitter[i][1]]]
        raw["aircraft"][i]["initial"].update(position_m=[0.0, y0, z0], course_deg=90.0, flight_path_deg=0.0)
    raw["communication"]["graph"] = {"type": "complete", "pinned": {a: 1.0 for a in IDS}}
    raw["obstacles"] = []
    if obstacle is not None:
        target, offset_y, offset_z = obstacle
        y, z = slots[permutation[target]]
        raw["obstacles"] = [{"center_m": [OBSTACLE_X_M, y + offset_y, z + offset_z], "radius_m": 15.0}]
    return yaml.safe_dump(raw)


def recorded(run_dir):
    """Positions per aircraft (one per step) and each aircraft's last guidance diagnostics."""
    positions = {a: [] for a in IDS}
    guidance = {}
    for topic, type_name, _t, data in read_raw(run_dir):
        aircraft, _, leaf = topic.strip("/").partition("/")
        if leaf == "state":
            positions[aircraft].append(wire.position(wire.deserialize_message(data, wire.message_class(type_name))))
        elif leaf == "diagnostics":
            for status in wire.deserialize_message(data, wire.message_class(type_name)).status:
                if status.name.endswith("/guidance"):
                    guidance[status.name.split("/")[0]] = {kv.key: kv.value for kv in status.values}
    return {a: np.array(p) for a, p in positions.items()}, guidance


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(slots=slot_sets, permutation=st.permutations(range(4)), jitter=jitters,
       obstacle=st.none() | st.tuples(st.integers(0, 3), st.floats(-20.0, 20.0), st.floats(-20.0, 20.0)))
def test_no_pair_or_obstacle_within_its_minimum_distance_while_every_qp_is_feasible(tmp_path_factory, slots, permutation,
                                                                                  jitter, obstacle):
    scenario = resolve(case_scenario(slots, permutation, jitter, obstacle))
    run_dir = run_inprocess(scenario, tmp_path_factory.mktemp("case") / "run")
    positions, guidance = recorded(run_dir)
    assert all(len(p) == scenario.final_step + 1 for p in positions.values())
    assert set(guidance) == set(IDS)
    fallbacks = sum(int(g["qp_fallbacks"]) for g in guidance.values())

    p = scenario.avoidance.params
    pair_minimum_m = p["eps_min"] * 2.0 * p["aircraft_radius_m"]
    closest_pair_m = min(float(np.min(np.linalg.norm(positions[a] - positions[b], axis=1))) for a, b in itertools.combinations(IDS, 2))
    clearances = [(float(np.min(np.linalg.norm(positions[a] - np.asarray(o.center_m), axis=1))),
                   p["obstacle_eps_min"] * (p["aircraft_radius_m"] + o.radius_m)) for a in IDS for o in scenario.obstacles]
    violated = closest_pair_m < pair_minimum_m or any(d < minimum for d, minimum in clearances)
    note(f"closest pair {closest_pair_m:.2f} m (r_min {pair_minimum_m} m), obstacle clearances {clearances}, fallbacks {fallbacks}")
    event("QP infeasible at some step (fallback)" if fallbacks else "every QP feasible")
    if violated:
        event("minimum distance violated (with fallbacks, reported)")
    assert fallbacks > 0 or not violated, "a minimum distance was violated while every safety QP was feasible"
