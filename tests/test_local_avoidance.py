"""One aircraft's avoidance stays local: the others do not follow it (paper 001 eq. 32).

Neighbours' errors enter the consensus term against their corrected references (their
correction travels in their broadcasts), so an aircraft that avoids and tracks its corrected
reference looks, to its neighbours, like an aircraft that tracks. How far one that avoids nothing
is pulled is then bounded by the linear error loop of eq. 40 (ŵ = w, no saturation), per axis,
for aircraft i with pinning b, in-degree d and neighbours j of weight w_ij:

    ë_i + (Λ + Q(b + d)) ė_i + (H + Q(b + d)Λ) e_i = Q Σ_j w_ij (ė_j + Λ e_j),

so |e_i(t) − e_i,free(t)| ≤ Σ_j ‖g_j‖₁ sup |e_j| with g_j the impulse response of
Q w_ij (s + Λ)/(s² + (Λ + Q(b + d)) s + H + Q(b + d)Λ), e_j the neighbour's error against its
corrected reference, e_i,free the aircraft's own deviation in the same scenario without the
obstacle. Checked on the paper-001 scenario (40 s, the obstacle passed at 29-31 s) for uav4, which
never corrects its reference, against uav2 and uav3, which do.
"""
from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml
from scipy import signal

from conftest import PAPER001_SCENARIO
from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import resolve

DURATION_S = 40.0
WINDOW_S = (27.0, 36.0)


class Deviations:
    """Per aircraft and step: |p − p_d| and |p − p_ref| (its error against its corrected reference)."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.deviation = {a: [] for a in scenario.ids}
        self.error = {a: [] for a in scenario.ids}

    def advanced(self, k, swarm) -> None:
        for agent in swarm.agents:
            position = agent.kinematics().position_m
            desired = self.scenario.desired_trajectory(agent.id).sample(agent.time_of(k)).position_m
            reference = agent.guidance.last_reference
            self.deviation[agent.id].append(float(np.linalg.norm(position - desired)))
            self.error[agent.id].append(float(np.linalg.norm(position - (desired if reference is None else reference.position_m))))

    def published(self, k, t_ns, messages) -> None:
        pass


def fly(raw):
    scenario = resolve(yaml.safe_dump(raw), duration_s=DURATION_S)
    hook = Deviations(scenario)
    swarm = InProcessSwarm(scenario)
    swarm.run([hook])
    return scenario, swarm, {a: np.array(v) for a, v in hook.deviation.items()}, {a: np.array(v) for a, v in hook.error.items()}


def l1_gain(numerator, denominator) -> float:
    t = np.linspace(0.0, 60.0, 60001)
    _, g = signal.impulse(signal.lti(numerator, denominator), T=t)
    return float(np.trapezoid(np.abs(g), t))


@pytest.fixture(scope="module")
def flights():
    raw = yaml.safe_load(PAPER001_SCENARIO.read_text())
    free = copy.deepcopy(raw)
    free["obstacles"] = []
    return fly(raw), fly(free)


def test_an_aircraft_that_avoids_nothing_is_pulled_no_further_than_the_error_loop_allows(flights):
    (scenario, swarm, deviation, error), (_, _, free_deviation, _) = flights
    times = np.arange(scenario.final_step + 1) * scenario.step_s
    window = (times >= WINDOW_S[0]) & (times <= WINDOW_S[1])
    statuses = {s.id: s.agent.guidance.correction.filter.status for s in swarm.stacks}
    assert statuses["uav4"].solves == 0 and statuses["uav2"].solves > 0  # uav4 avoids nothing; uav2 avoids the obstacle
    g = scenario.guidance
    lam, h, q = g.surface_per_s[0], g.position_per_s2[0], g.reaching_per_s[0]  # equal on every axis in this file
    edges = dict(scenario.communication.in_edges["uav4"])
    degree, pinning = sum(edges.values()), scenario.communication.pinning["uav4"]
    denominator = [1.0, lam + q * (pinning + degree), h + q * (pinning + degree) * lam]
    bound = sum(l1_gain([q * w, q * w * lam], denominator) * error[j][window].max() for j, w in edges.items())
    pulled = float(np.max(deviation["uav4"][window] - free_deviation["uav4"][window]))
    print(f"\nuav4 pulled {pulled:.2f} m beyond its own deviation (bound {bound:.2f} m from neighbours' errors "
          f"{ {j: round(float(error[j][window].max()), 2) for j in edges} } m); uav2 deviates {deviation['uav2'][window].max():.1f} m")
    assert pulled <= bound
    assert deviation["uav2"][window].max() > 3.0 * bound  # the avoiding aircraft's own manoeuvre is far larger: it did not spread
