"""Swap-sides crossings in the whole stack: random cases of `swarm_analysis.crossings` on paper 001's
settings (point mass, FWNN observer, sliding-mode tracker, dynamic trigger, disturbances on), flown
in the in-process runner with the collision-cone filter (`cone_cbf`) and the paper's `apf_cbf`.

    .venv/bin/python bench/safety_swaps.py [cases]     # default 200; writes bench/results/safety_swaps.json

Per case and method: the closest pair over r̲_ij, the closest obstacle approach over r̲_ik, the
QP fallbacks, the broadcasts and those the barrier forced. tests/test_cone_stack_property.py runs
the same family (fewer cases) and requires r̲ in every one for `cone_cbf`.
"""
from __future__ import annotations

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
BASE = REPO / "ros_ws" / "config" / "paper001_formation.yaml"
RESULTS = REPO / "bench" / "results" / "safety_swaps.json"
METHODS = ("cone_cbf", "apf_cbf")


def random_case(rng: np.random.Generator):
    from swarm_analysis.crossings import SwapCase

    n = int(rng.integers(4, 9))
    slots: list[tuple[float, float]] = []
    while len(slots) < n:  # 30 m apart at least: parallel flight inside no activation region
        y, z = float(rng.uniform(-40.0 * n / 2, 40.0 * n / 2)), float(rng.uniform(-60.0, 60.0))
        if all(np.hypot(y - a, z - b) >= 30.0 for a, b in slots):
            slots.append((round(y, 1), round(z, 1)))
    switch_s, tau_s = float(rng.uniform(2.0, 4.0)), float(rng.uniform(1.0, 6.0))
    settled_s = switch_s + 4.0 * tau_s
    obstacle = None
    if rng.random() < 0.5:
        obstacle = (int(rng.integers(n)), float(rng.uniform(-20.0, 20.0)), float(rng.uniform(-20.0, 20.0)), 200.0 * (settled_s + 6.0))
    return SwapCase(tuple(slots), tuple(int(i) for i in rng.permutation(n)), round(switch_s, 2), round(tau_s, 2),
                    round(settled_s + 10.0, 1), obstacle)


def fly(case, method: str, base: dict) -> dict:
    from swarm_analysis.crossings import Approaches
    from uav_sim_node.runner import InProcessSwarm
    from uav_sim_node.scenario import resolve

    scenario = resolve(yaml.safe_dump(case.scenario(base)), avoidance=method)
    swarm = InProcessSwarm(scenario)
    approaches = Approaches(scenario)
    wall_s = swarm.run([approaches])
    avoidance = scenario.avoidance
    pair_m, pair, at_s = approaches.closest_pair()
    obstacle = [float(approaches.obstacle_m[:, o].min() / avoidance.obstacle_minimum_m(ob.radius_m))
                for o, ob in enumerate(scenario.obstacles)]
    return {"pair_over_minimum": pair_m / avoidance.pair_minimum_m, "closest_pair": pair, "at_s": at_s,
            "obstacle_over_minimum": min(obstacle, default=None),
            "fallbacks": sum(s.agent.guidance.correction.status.fallbacks for s in swarm.stacks),
            "broadcasts": sum(s.agent.gate.counters.events for s in swarm.stacks),
            "forced": sum(s.agent.gate.counters.forced for s in swarm.stacks), "wall_s": wall_s}


def run_case(args) -> dict:
    seed, base = args
    case = random_case(np.random.default_rng(seed))
    return {"seed": seed, "aircraft": len(case.slots_m), "obstacle": case.obstacle is not None,
            **{m: fly(case, m, base) for m in METHODS}}


def summary(results: list[dict]) -> dict:
    out = {}
    for m in METHODS:
        pairs = np.array([r[m]["pair_over_minimum"] for r in results])
        obstacles = np.array([r[m]["obstacle_over_minimum"] for r in results if r[m]["obstacle_over_minimum"] is not None])
        violated = (pairs < 1.0) | np.array([(r[m]["obstacle_over_minimum"] or np.inf) < 1.0 for r in results])
        out[m] = {"cases": len(results), "violating_cases": int(violated.sum()),
                  "cases_with_fallbacks": int(sum(r[m]["fallbacks"] > 0 for r in results)),
                  "closest_pair_over_minimum": float(pairs.min()),
                  "closest_obstacle_over_minimum": float(obstacles.min()) if len(obstacles) else None,
                  "broadcasts_per_case": float(np.mean([r[m]["broadcasts"] for r in results])),
                  "forced_per_case": float(np.mean([r[m]["forced"] for r in results]))}
    return out


def main(cases: int) -> None:
    base = yaml.safe_load(BASE.read_text())
    start = time.perf_counter()
    with ProcessPoolExecutor() as pool:
        results = list(pool.map(run_case, [(seed, base) for seed in range(cases)]))
    totals = summary(results)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({"cases": cases, "wall_s": time.perf_counter() - start, "summary": totals,
                                   "results": results}, indent=1))
    print(f"{'method':10s} {'cases':>6s} {'violating':>10s} {'w/ fallback':>12s} {'min pair/r':>11s} {'min obst/r':>11s} "
          f"{'bcasts':>8s} {'forced':>8s}")
    for m, s in totals.items():
        obstacle = "-" if s["closest_obstacle_over_minimum"] is None else f"{s['closest_obstacle_over_minimum']:.3f}"
        print(f"{m:10s} {s['cases']:6d} {s['violating_cases']:10d} {s['cases_with_fallbacks']:12d} "
              f"{s['closest_pair_over_minimum']:11.3f} {obstacle:>11s} {s['broadcasts_per_case']:8.0f} {s['forced_per_case']:8.0f}")
    print(f"results in {RESULTS.relative_to(REPO)}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
