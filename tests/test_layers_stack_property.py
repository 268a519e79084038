"""Safety of the altitude layers (`layered`) in the whole stack over faulty links, on random cases.

56 cases of `swarm_analysis.encounters` (all five geometries: swap through one point, head-on
groups, converging, overtaking, random; 3-6 aircraft meeting at once at 200 m/s, odd seeds with an
obstacle on uav1's leg) on paper 001's settings (point mass, disturbances on, FWNN observer,
sliding-mode tracker, dynamic trigger), seven on each link of `encounters.LINKS`: none; 100,
200, 300 ms with jitter; 30 % loss; 30 % loss + 100 ms; 50 % Gilbert-Elliott bursts + 200 ms;
uav1's radio silent for good from 5 s on, over 200 ms.

The envelope (`collision_avoidance.layers`), checked on the case, never on the outcome: the legs
meet 10 s in, after the move time of the layers 3-6 aircraft need (5.8 s at most: 40 m of travel,
`move_times_s`), no two random legs within 20 m before 6 s (`EncounterCase`); e_h = 6 m across and
e_z = 1 m up or down, which the tracking controller must keep (asserted: it is the tracker's part
of the envelope; measured on these cases: 5.3 m and 0.34 m at most, the FWNN observer's rule grid
widened to every heading). Inside it,
with no excuse clause: every pair ≥ r̲_ij = 9 m and every aircraft ≥ r̲_ik from the obstacle's
centre, continuously between the samples; the plan certified (no refusal); no step outside the
usable envelope; and no broadcast forced (the layers read no broadcast).
"""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from conftest import PAPER001_SCENARIO
from swarm_analysis.crossings import Approaches
from swarm_analysis.encounters import GEOMETRIES, LINKS, EncounterCase
from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import ScenarioError, resolve

BASE = yaml.safe_load(PAPER001_SCENARIO.read_text())
LAYERS = {"lag_allowance_m": 6.0, "vertical_lag_allowance_m": 1.0}
BASE["collision_avoidance"]["layered"] = LAYERS
CASES = [(GEOMETRIES[i % len(GEOMETRIES)], 3 + i % 4, seed, link) for i, (seed, link) in enumerate(
    (seed, link) for link in LINKS for seed in range(7))]


class TrackingLag:
    """Step hook: the largest distance of any aircraft from its corrected reference across and up
    or down (m)."""

    def __init__(self):
        self.across_m = self.up_m = 0.0

    def advanced(self, k, swarm) -> None:
        for agent in swarm.agents:
            if agent.guidance.last_reference is not None and agent.next_step == k + 1:
                lag = agent.kinematics().position_m - agent.guidance.last_reference.position_m
                self.across_m, self.up_m = max(self.across_m, float(np.hypot(lag[0], lag[1]))), max(self.up_m, abs(float(lag[2])))

    def published(self, k, t_ns, messages) -> None:
        pass


@pytest.mark.parametrize("geometry,aircraft,seed,link", CASES, ids=[f"{g}-{n}-{s}-{l}" for g, n, s, l in CASES])
def test_layers_keep_every_pair_and_obstacle_clear_on_a_faulty_link(geometry, aircraft, seed, link):
    case = EncounterCase(geometry, aircraft, seed, meet_s=10.0, after_s=4.0)
    scenario = resolve(yaml.safe_dump(case.scenario(BASE, LINKS[link])), avoidance="layered")
    swarm = InProcessSwarm(scenario)
    approaches, lag = Approaches(scenario), TrackingLag()
    swarm.run([approaches, lag])
    assert lag.across_m <= LAYERS["lag_allowance_m"] and lag.up_m <= LAYERS["vertical_lag_allowance_m"], (
        f"an aircraft {lag.across_m:.2f} m across, {lag.up_m:.2f} m up or down from its reference: the tracker left the envelope")
    pair_m, pair, at_s = approaches.closest_pair()
    assert pair_m >= scenario.avoidance.pair_minimum_m, f"{pair} {pair_m:.2f} m apart at {at_s:.2f} s"
    for o, obstacle in enumerate(scenario.obstacles):
        closest = float(approaches.obstacle_m[:, o].min())
        assert closest >= scenario.avoidance.obstacle_minimum_m(obstacle.radius_m), f"{closest:.2f} m from obstacle {o + 1}"
    statuses = [agent.guidance.correction.status for agent in swarm.agents]
    assert sum(s.envelope_exits for s in statuses) == 0
    assert sum(agent.gate.counters.forced for agent in swarm.agents) == 0


def test_the_layers_refuse_a_stale_neighbour_rule():
    """A silent neighbour flies its committed reference: there is nothing to grow stale."""
    raw = EncounterCase("swap", 3, 0, meet_s=10.0, after_s=4.0).scenario(BASE)
    raw["communication"]["stale"] = {"after_s": 1.0}
    with pytest.raises(ScenarioError) as err:
        resolve(yaml.safe_dump(raw), avoidance="layered")
    assert err.value.key == "communication.stale.after_s"
