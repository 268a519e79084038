"""Paper 001 Table 3, like for like, and its sensitivity: trigger counts of the `paper001_table3`
scenario (in-process runner, 100 s) for every trigger, beside the paper's, then over a grid of the
dynamic trigger's (ν, J), of the static threshold, and of eq. 26's ŵ term (none, literal,
increment).

    .venv/bin/python bench/table3.py            # writes bench/results/table3.json, prints the tables

Counts are per aircraft (uav1..uav4); tracking is the RMS of |p − p_d| over the run (m), worst
aircraft. The paper: without ETM 1000, SETM 738/562/683/681, DETM 502/298/321/302.
"""
from __future__ import annotations

import copy
import json
import sys
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "ros_ws" / "config" / "paper001_table3.yaml"
RESULTS = REPO / "bench" / "results" / "table3.json"
PAPER = {"periodic": [1000] * 4, "static": [738, 562, 683, 681], "dynamic": [502, 298, 321, 302]}
NU_J = [(1.0, 0.1), (1.0, 0.2), (1.0, 0.4), (2.0, 0.1), (2.0, 0.2), (2.0, 0.4), (4.0, 0.1), (4.0, 0.2), (4.0, 0.4)]
THRESHOLDS = [0.0333, 0.0667, 0.1, 0.2]


class Tracking:
    """Step hook: the largest per-aircraft RMS of |p − p_d| over the run."""

    def __init__(self, scenario):
        self.references = {a: scenario.desired_trajectory(a) for a in scenario.ids}
        self.squares = {a: 0.0 for a in scenario.ids}
        self.samples = 0

    def advanced(self, k, swarm) -> None:
        self.samples += 1
        for agent in swarm.agents:
            error = agent.kinematics().position_m - self.references[agent.id].sample(agent.time_of(k)).position_m
            self.squares[agent.id] += float(error @ error)

    def published(self, k, t_ns, messages) -> None:
        pass

    @property
    def worst_rms_m(self) -> float:
        return max(np.sqrt(s / self.samples) for s in self.squares.values())


def run(raw: dict, policy: str) -> dict:
    from uav_sim_node.runner import InProcessSwarm
    from uav_sim_node.scenario import resolve

    scenario = resolve(yaml.safe_dump(raw), trigger=policy)
    swarm = InProcessSwarm(scenario)
    tracking = Tracking(scenario)
    wall = swarm.run([tracking])
    return {"counts": [s.agent.gate.counters.events for s in swarm.stacks], "tracking_rms_m": tracking.worst_rms_m, "wall_s": wall}


def with_trigger(raw: dict, policy: str, **changes) -> dict:
    out = copy.deepcopy(raw)
    out["communication"]["trigger"][policy].update(changes)
    return out


def main() -> int:
    base = yaml.safe_load(SCENARIO.read_text())
    started = time.time()
    results = {"scenario": str(SCENARIO.relative_to(REPO)), "paper": PAPER, "like_for_like": {}, "nu_j": [], "static_threshold": [],
               "disturbance_term": []}
    for policy in ("periodic", "static", "dynamic"):
        results["like_for_like"][policy] = run(base, policy)
        print(f"{policy:<9} {results['like_for_like'][policy]['counts']}  paper {PAPER[policy]}", flush=True)
    for nu, j in NU_J:
        r = run(with_trigger(base, "dynamic", nu_per_s=nu, j_gain=j), "dynamic")
        results["nu_j"].append({"nu_per_s": nu, "j_gain": j, **r})
        print(f"DETM nu {nu:g} J {j:g}: {r['counts']}", flush=True)
    for threshold in THRESHOLDS:
        r = run(with_trigger(base, "static", threshold=threshold), "static")
        results["static_threshold"].append({"threshold": threshold, **r})
        print(f"SETM threshold {threshold:g}: {r['counts']}", flush=True)
    for term in ("none", "literal"):
        for policy in ("static", "dynamic"):
            r = run(with_trigger(base, policy, disturbance_term=term), policy)
            results["disturbance_term"].append({"policy": policy, "disturbance_term": term, **r})
            print(f"{policy} with the {term} ŵ term: {r['counts']}", flush=True)
    results["when"] = time.strftime("%Y-%m-%d %H:%M:%S")
    results["bench_wall_s"] = time.time() - started
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2))
    print(f"wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
