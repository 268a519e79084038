"""Safety of the collision-cone filter (`cone_cbf`) in the whole stack, property-tested.

Random swap-sides crossings (`swarm_analysis.crossings`) on paper 001's settings: the point mass
with its disturbances on (3, 4, 5 m/s² sinusoids), the FWNN observer, the sliding-mode tracker,
the dynamic trigger, and each aircraft knowing the others only from their broadcasts (the barrier
forcing a broadcast on every step it acts, the receivers predicting the return law in between).

The envelope this test claims, checked on the case before it flies (never on the outcome):
- 4-6 aircraft in slots of the y-z plane (|y| ≤ 125 m, |z| ≤ 45 m), every two at least 30 m
  apart at the start (parallel flight: no row active), at 200 m/s; at 1-2 s each is sent to the
  slot of a random permutation through the formation change's exponential with τ = 1-4.5 s
  (τ = 1 s is paper 001's text, 4 s its file; the desired lateral speed then jumps by up to
  240 m/s, which the reference does not follow), flown until 92 % of every change is done
  (2.5 τ + 1 s). The returns to the new slots accelerate references towards each other; the
  time-to-go rows (`collision_cone.CollisionCone.pace_rows`) hold that to what the recovery can
  turn (before them, 3 of 36 cases with τ < 2.3 s came to 0.75-0.94 r̲_ij);
- in half the cases one obstacle (radius 15 m, r̲_ik = 49.5 m) on an aircraft's new path, up
  to 20 m off it, reached 8-10 s into the run (every encounter starts outside its activation
  region: the obstacle's reaches 1.24 km ahead at 200 m/s);
- paper 001's cone settings (f = 0.8, e = 3 m, b = 0.5 m), dt = 0.02 s.
Inside it: every pair at least r̲_ij = 9 m apart and every aircraft at least r̲_ik from the
obstacle's centre, continuously between the samples, in every case. The relaxed QP may run (a
squeezed middle aircraft of a line, two encounters at once: `collision_cone` (iii)); it is no
excuse: the distances are required all the same, and how often it ran is reported as an event.
bench/safety_swaps.py flies 100 or more cases of the wider family (4-8 aircraft, τ 1-6 s) beside the
paper's `apf_cbf`.
"""
from __future__ import annotations

import numpy as np
import yaml
from hypothesis import HealthCheck, event, given, note, settings
from hypothesis import strategies as st

from conftest import PAPER001_SCENARIO
from swarm_analysis.crossings import Approaches, SwapCase
from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import resolve

BASE = yaml.safe_load(PAPER001_SCENARIO.read_text())
SPEED_MPS = 200.0
CELL_M, JITTER_M = 40.0, 5.0
CELLS_M = [(CELL_M * y, CELL_M * z) for y in range(-3, 4) for z in range(-1, 2)]
"""Slots: distinct cells of a 7 × 3 grid 40 m apart (y, z), each moved by up to 5 m: every two at
least 30 m apart, drawn constructively (no filtering)."""
OBSTACLE_FROM_S = 8.0
"""An obstacle is reached 8-10 s into the run: 1.6 km out, beyond its activation range at 200 m/s
(τ_on = 6.2 s with paper 001's envelope, 1.24 km: `collision_cone`)."""


@st.composite
def swap_cases(draw) -> SwapCase:
    n = draw(st.integers(4, 6))
    cells = draw(st.permutations(range(len(CELLS_M))))[:n]
    slots = [(y + draw(st.floats(-JITTER_M, JITTER_M)), z + draw(st.floats(-JITTER_M, JITTER_M))) for y, z in (CELLS_M[c] for c in cells)]
    switch_s = draw(st.integers(50, 100)) * 0.02  # on a step
    tau_s = draw(st.floats(1.0, 4.5))
    obstacle = draw(st.none() | st.tuples(st.integers(0, n - 1), st.floats(-20.0, 20.0), st.floats(-20.0, 20.0),
                                          st.integers(0, 100).map(lambda k: OBSTACLE_FROM_S + 0.02 * k)))
    crossed_s = switch_s + round(2.5 * tau_s + 1.0, 1)  # 92 % of every slot change flown
    duration_s = round(crossed_s if obstacle is None else max(crossed_s, obstacle[3] + 2.0), 2)
    if obstacle is not None:
        obstacle = (*obstacle[:3], SPEED_MPS * obstacle[3])
    return SwapCase(tuple(slots), tuple(draw(st.permutations(range(n)))), switch_s, tau_s, duration_s, obstacle)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(swap_cases())
def test_inside_its_envelope_the_cone_filter_keeps_every_pair_and_obstacle_beyond_its_minimum(case):
    scenario = resolve(yaml.safe_dump(case.scenario(BASE)), avoidance="cone_cbf")
    swarm = InProcessSwarm(scenario)
    approaches = Approaches(scenario)
    swarm.run([approaches])
    avoidance = scenario.avoidance
    fallbacks = sum(s.agent.guidance.correction.status.fallbacks for s in swarm.stacks)
    event("relaxed QP ran" if fallbacks else "every QP feasible")
    pair_m, pair, at_s = approaches.closest_pair()
    note(f"closest pair {pair} {pair_m:.2f} m at {at_s:.2f} s; fallbacks {fallbacks}")
    assert pair_m >= avoidance.pair_minimum_m, f"{pair} came to {pair_m:.2f} m < r̲_ij = {avoidance.pair_minimum_m} m at {at_s:.2f} s"
    for o, obstacle in enumerate(scenario.obstacles):
        minimum_m = avoidance.obstacle_minimum_m(obstacle.radius_m)
        closest = approaches.obstacle_m[:, o]
        note(f"obstacle clearance {closest.min():.2f} m (r̲_ik {minimum_m} m)")
        assert closest.min() >= minimum_m, f"{scenario.ids[int(closest.argmin())]} came to {closest.min():.2f} m of the obstacle"
