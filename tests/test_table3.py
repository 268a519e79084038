"""Paper 001 Table 3 like for like (ros_ws/config/paper001_table3.yaml), in the in-process runner.

What the file promises, checked against the paper and the theory rather than against its runs:
- its trigger weights are the paper's σ expressions of eq. 26 evaluated for its graph and gains,
  and its static threshold is the stated rule J/(1 + ν);
- sampling every 0.1 s for 100 s, "without ETM" sends exactly the paper's 1000 per aircraft;
- the shape Table 3 shows, DETM < SETM < without ETM for every aircraft, with no Zeno behaviour
  (no interval below the one-sample minimum), no collision and the formation converged at the end;
- the literal ½‖ŵ‖² term fires at every sample once ŵ has converged (it alone exceeds the dynamic
  threshold, which never rises above max(u0, J/ν)).
"""
from __future__ import annotations

import numpy as np
import pytest

from conftest import REPO
from formation_guidance.graph import laplacian_plus_pinning, theorem3_check
from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import load, resolve

TABLE3 = REPO / "ros_ws" / "config" / "paper001_table3.yaml"
TRIGGERS = ("periodic", "static", "dynamic")


class Flight:
    """Step hook: positions and desired positions of every aircraft at every step."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.error = {a: [] for a in scenario.ids}
        self.positions = {a: [] for a in scenario.ids}

    def advanced(self, k, swarm) -> None:
        for agent in swarm.agents:
            position = agent.kinematics().position_m
            self.positions[agent.id].append(position)
            self.error[agent.id].append(float(np.linalg.norm(position - self.scenario.desired_trajectory(agent.id).sample(agent.time_of(k)).position_m)))

    def published(self, k, t_ns, messages) -> None:
        pass


def fly(trigger: str, duration_s=None, scenario=None):
    scenario = scenario or load(TABLE3, trigger=trigger, duration_s=duration_s)
    swarm = InProcessSwarm(scenario)
    flight = Flight(scenario)
    swarm.run([flight])
    events = {s.id: s.agent.gate.counters.events for s in swarm.stacks}
    return scenario, swarm, flight, events


@pytest.fixture(scope="module")
def flights():
    return {trigger: fly(trigger) for trigger in TRIGGERS}


def test_the_files_trigger_weights_are_the_papers_sigma_expressions():
    """w_v = σ̲(N)σ̲(Q)σ̲(A)/2 and w_p = 3σ̲(Γ)σ̲(H)σ̲(Λ)σ̲(A), with N = P(L + B) (P as Theorem 3's
    check builds it), Γ read as P and A as L + B, the matrix the measurement errors enter S̃ by."""
    scenario = load(TABLE3)
    comm, g = scenario.communication, scenario.guidance
    check = theorem3_check(scenario.ids, comm.in_edges, comm.pinning, g.reaching_per_s)
    a = laplacian_plus_pinning(scenario.ids, comm.in_edges, comm.pinning)
    sigma_a = np.linalg.svd(a, compute_uv=False).min()
    w_v = check.sigma_n * check.sigma_q * sigma_a / 2.0
    w_p = 3.0 * check.weights_p.min() * min(g.position_per_s2) * min(g.surface_per_s) * sigma_a
    for policy in ("static", "dynamic"):
        p = comm.trigger.with_policy(policy).parameters()
        assert p.velocity_weight == pytest.approx(w_v) and p.position_weight == pytest.approx(w_p), policy
        assert p.sample_steps * scenario.step_s == pytest.approx(0.1) and p.min_inter_event_s == pytest.approx(0.1)
        assert p.watch == "tracking_error" and p.disturbance_term == "increment"
    dynamic = comm.trigger.with_policy("dynamic").parameters()
    assert comm.trigger.with_policy("static").parameters().threshold == pytest.approx(dynamic.j_gain / (1.0 + dynamic.nu_per_s))
    assert check.holds and g.sampled_errors and scenario.formation.time_constant_s == 1.0


def test_without_etm_sends_one_per_sample(flights):
    _, _, _, events = flights["periodic"]
    assert events == {a: 1000 for a in events}


def test_detm_sends_less_than_setm_which_sends_less_than_without_etm_for_every_aircraft(flights):
    counts = {trigger: flights[trigger][3] for trigger in TRIGGERS}
    print("\n" + "\n".join(f"{trigger:<9}{counts[trigger]}" for trigger in TRIGGERS))
    for aircraft in counts["periodic"]:
        assert counts["dynamic"][aircraft] < counts["static"][aircraft] < counts["periodic"][aircraft], counts


def test_no_zeno_no_collision_and_the_formation_converges(flights):
    for trigger, (scenario, swarm, flight, _) in flights.items():
        for stack in swarm.stacks:
            assert stack.agent.gate.counters.shortest_inter_event_s >= 0.1 - 1e-9, (trigger, stack.id)
        ids = scenario.ids
        for i, a in enumerate(ids):
            for b in ids[i + 1:]:
                d = np.linalg.norm(np.array(flight.positions[a]) - np.array(flight.positions[b]), axis=1)
                assert d.min() > scenario.safety_distance_m, (trigger, a, b, d.min())
            assert flight.error[a][-1] < 0.5, (trigger, a, flight.error[a][-1])  # back on p_d after the last change


def test_the_literal_disturbance_term_fires_at_every_sample():
    import yaml

    raw = yaml.safe_load(TABLE3.read_text())
    raw["communication"]["trigger"]["dynamic"]["disturbance_term"] = "literal"
    scenario = resolve(yaml.safe_dump(raw), trigger="dynamic", duration_s=10.0)
    swarm = InProcessSwarm(scenario)
    samples_after_5_s = {}

    class Count:
        def advanced(self, k, swarm):
            pass

        def published(self, k, t_ns, messages):
            if k * scenario.step_s > 5.0:
                for topic, _ in messages:
                    if topic.endswith("/broadcast"):
                        samples_after_5_s[topic] = samples_after_5_s.get(topic, 0) + 1

    swarm.run([Count()])
    steps_after = [k for k in range(scenario.final_step) if k * scenario.step_s > 5.0 and k % 5 == 0]
    assert samples_after_5_s == {f"/{a}/broadcast": len(steps_after) for a in scenario.ids}
