"""Safety of the paper's APF-CBF filter (`apf_cbf`), property-tested in the in-process runner.

Random cases derived from ros_ws/config/paper001_formation.yaml: four point-mass aircraft at
200 m/s start in random slots (at least 24 m apart, so none starts inside a pair's potential
band) and change at t = 2 s to a random permutation of those slots, jittered by up to 3 m: their
paths cross, and each pair's APF-CBF rows must keep it apart. In half the cases an obstacle sits
on one aircraft's new path, up to 20 m off it, at x = 1600 m (t ≈ 8 s). Every aircraft hears
every other (complete graph) and tracks its own reference (all pinned).

What the paper's method does and does not guarantee, checked step by step (a runner hook reads
the plants and every filter's counters at each step, so nothing rests on the diagnostics' 1 s
resolution):
- the envelope the safety property claims: every QP of the aircraft involved (one of the pair; the
  aircraft at the obstacle) solved, none fallen back, over the time the aircraft takes to catch
  up with its reference (`catch_up_s`, 3.0 s, derived from eq. 40's gains). Inside it no pair
  comes within r̲_ij and no aircraft within r̲_ik, with no exception; a distance below r̲ lies
  outside it (a fallback of an aircraft involved at the same step or within catch_up_s before),
  and then it is counted and its depth reported, as a measurement, not passed as safe;
- how deep a violation goes is not bounded by the method: once its QP has no solution the relaxed
  QP trades the barrier rows against the acceleration box, and in some crossings the aircraft
  come closer than their bodies' radii (r_i + r_j = 3 m; 1.7 m seen). The depth of each case is
  reported as a hypothesis event (`pytest --hypothesis-show-statistics`), not excused: this test
  states what the paper's filter does, and that is all it does.
"""
from __future__ import annotations

import itertools

import numpy as np
import yaml
from hypothesis import HealthCheck, event, given, note, settings
from hypothesis import strategies as st

from conftest import REPO
from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import resolve

PAPER001 = REPO / "ros_ws" / "config" / "paper001_formation.yaml"
IDS = ("uav1", "uav2", "uav3", "uav4")
DURATION_S = 14.0
SWITCH_S = 2.0
OBSTACLE_X_M = 1600.0


def catch_up_s(scenario, remaining: float = 0.05) -> float:
    """How long a fallback's effect lasts in the aircraft's flight: the relaxed QP's reference is
    what the aircraft then chases, and eq. 40's error loop ë + (Λ+Q)ė + (H+QΛ)e = 0 closes its lag
    behind the reference as (ω₀/ω_d) e^{−σt} at worst, σ = (Λ+Q)/2, ω₀² = H + QΛ, ω_d² = ω₀² − σ²
    (underdamped here: Λ = 0.5, H = 1, Q = 2 per s give σ = 1.25/s, ω₀ = 1.41, ω_d = 0.66 rad/s).
    A violation more than this after the fallback, when the lag is down to `remaining` (5 %) of
    it, is no longer the fallback's: (ln(ω₀/ω_d) + ln(1/remaining))/σ = 3.0 s. The slowest axis
    of Λ, H, Q sets it."""
    gains = scenario.guidance
    surface, position, reaching = (np.asarray(v, float) for v in (gains.surface_per_s, gains.position_per_s2, gains.reaching_per_s))
    sigma = (surface + reaching) / 2.0
    omega_0 = np.sqrt(position + reaching * surface)
    omega_d = np.sqrt(np.maximum(omega_0 ** 2 - sigma ** 2, 1e-12))
    return float(np.max((np.log(omega_0 / omega_d) + np.log(1.0 / remaining)) / sigma))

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


class Flown:
    """The step hook: every aircraft's position at each step, and its filter's fallbacks so far
    (those of the steps before: a step's QP is solved when it decides, after this hook)."""

    def __init__(self, scenario):
        steps = scenario.final_step + 1
        self.positions = {a: np.zeros((steps, 3)) for a in scenario.ids}
        self.fallbacks = {a: np.zeros(steps, int) for a in scenario.ids}

    def advanced(self, k, swarm) -> None:
        for agent in swarm.agents:
            self.positions[agent.id][k] = agent.kinematics().position_m
            self.fallbacks[agent.id][k] = agent.guidance.correction.filter.status.fallbacks

    def published(self, k, t_ns, messages) -> None:
        pass


def fell_back_before(flown: Flown, aircraft: str, step: int, excuse_steps: int) -> bool:
    """Did `aircraft` fall back at a step in [step − excuse_steps − 1, step − 1] (its QP of those
    steps shapes the reference it flies at `step`)?"""
    counts = flown.fallbacks[aircraft]
    return counts[step] > counts[max(0, step - excuse_steps - 1)]


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(slots=slot_sets, permutation=st.permutations(range(4)), jitter=jitters,
       obstacle=st.none() | st.tuples(st.integers(0, 3), st.floats(-20.0, 20.0), st.floats(-20.0, 20.0)))
def test_apf_cbf_violates_a_minimum_distance_only_after_a_fallback(slots, permutation, jitter, obstacle):
    scenario = resolve(case_scenario(slots, permutation, jitter, obstacle))
    flown = Flown(scenario)
    InProcessSwarm(scenario).run([flown])
    avoidance = scenario.avoidance
    excuse_steps = round(catch_up_s(scenario) / scenario.step_s)
    checks = []  # (what, aircraft involved, distances over the steps, minimum distance r̲, contact distance)
    for a, b in itertools.combinations(IDS, 2):
        checks.append((f"{a}-{b}", (a, b), np.linalg.norm(flown.positions[a] - flown.positions[b], axis=1),
                       avoidance.pair_minimum_m, 2.0 * avoidance.aircraft_radius_m))
    for o in scenario.obstacles:
        for a in IDS:
            checks.append((f"{a}-obstacle", (a,), np.linalg.norm(flown.positions[a] - np.asarray(o.center_m), axis=1),
                           avoidance.obstacle_minimum_m(o.radius_m), avoidance.aircraft_radius_m + o.radius_m))
    fallbacks = {a: int(c[-1]) for a, c in flown.fallbacks.items()}
    event("QP infeasible at some step (fallback)" if any(fallbacks.values()) else "every QP feasible")
    deepest = min((float(d.min() / minimum), what) for what, _, d, minimum, _ in checks)
    note(f"fallbacks {fallbacks}; deepest approach {deepest[0]:.3f} r̲ ({deepest[1]})")
    violations = 0
    for what, involved, distances, minimum_m, contact_m in checks:
        if distances.min() <= contact_m:
            event("bodies touched (d <= r_i + r_k)")
        for step in np.nonzero((distances < minimum_m) & np.concatenate([[True], distances[:-1] >= minimum_m]))[0]:
            violations += 1
            assert any(fell_back_before(flown, a, step, excuse_steps) for a in involved), \
                f"{what} came within r̲ = {minimum_m:g} m at t = {step * scenario.step_s:.2f} s with no fallback of {involved} before"
    if violations:
        event(f"{violations} crossing(s) of r̲ in the case")
        event("a minimum distance violated outside the envelope (within catch_up_s after a fallback of an aircraft involved)")
        event(f"deepest approach {np.floor(deepest[0] * 4) / 4:.2f}-{np.floor(deepest[0] * 4) / 4 + 0.25:.2f} r̲")
