"""Benchmark (not a test): the claim of tests/test_paper000_property.py over more placements. Four
6-DOF Zagis under their autopilots (ros_ws/config/paper000_circular.yaml, APFfCM) start anywhere on
the orbit in any order, consecutive ones a chord d_o apart at least, in Beard & McLain Table 4.1
light turbulence (one shared Dryden field, its seed drawn too), for 100 s in the in-process runner.

    .venv/bin/python bench/paper000_placements.py [--placements 20] [--seed 0] [--out bench/results/paper000_placements.json]

Per placement: the smallest separation of any pair against APFfCM's lag-free separation floor
min(d_x, T_tresh/R) (`apffcm.separation_floor_m` with τ_χ = 0, R the largest distance from the
centre flown), the largest distance from the orbit, whether the aircraft end in the target order
and the time to re-form; over all: the smallest margin above the floor and the violations.
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

from collision_avoidance.apffcm import separation_floor_m  # noqa: E402
from swarm_analysis.circular import FlightRecorder, paper000_stats  # noqa: E402
from test_paper000_property import DURATION_S, IDS, LIGHT_TURBULENCE, gusty_scenario, placement  # noqa: E402
from uav_sim_node.runner import InProcessSwarm  # noqa: E402


def fly(phases: dict[str, float], seed: int) -> dict:
    scenario = gusty_scenario(phases, seed)
    recorder = FlightRecorder(scenario.ids)
    start = time.perf_counter()
    InProcessSwarm(scenario).run([recorder])
    wall = time.perf_counter() - start
    stats = paper000_stats(scenario, recorder.flight)
    guidance = scenario.guidance
    params = scenario.avoidance.circular(guidance.min_airspeed_mps, guidance.max_airspeed_mps).params
    floor = separation_floor_m(params, 0.0, scenario.formation.radius_m + stats.max_path_error_m)
    return {"phases_deg": {a: round(math.degrees(p), 3) for a, p in phases.items()}, "gust_seed": seed,
            "min_separation_m": round(stats.min_separation_m, 3), "separation_floor_m": round(floor, 3),
            "margin_m": round(stats.min_separation_m - floor, 3), "max_path_error_m": round(stats.max_path_error_m, 3),
            "in_target_order": stats.in_target_order, "time_to_reform_s": stats.time_to_reform_s,
            "overtaking_pairs": [p.name for p in stats.overtaking_pairs], "wall_s": round(wall, 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--placements", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "paper000_placements.json")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    cases = []
    for n in range(args.placements):
        phases = placement(list(rng.permutation(IDS)), list(rng.uniform(0.0, 1.0, len(IDS)) + 1e-3), float(rng.uniform(-math.pi, math.pi)))
        case = fly(phases, int(rng.integers(0, 2**16)))
        cases.append(case)
        print(f"{n:2d}: min separation {case['min_separation_m']:7.2f} m, floor {case['separation_floor_m']:6.2f} m, "
              f"farthest from the orbit {case['max_path_error_m']:6.2f} m, target order {case['in_target_order']}, "
              f"re-formed {case['time_to_reform_s']} s ({case['wall_s']} s)")
    margins = [c["margin_m"] for c in cases]
    summary = {"placements": len(cases), "violations": sum(m < 0.0 for m in margins), "smallest_margin_m": min(margins),
               "smallest_separation_m": min(c["min_separation_m"] for c in cases),
               "ended_in_target_order": sum(c["in_target_order"] for c in cases),
               "re_formed_within_the_run": sum(c["time_to_reform_s"] is not None for c in cases)}
    result = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "machine": {"python": platform.python_version(), "processor": platform.machine()},
              "settings": {"duration_s": DURATION_S, "turbulence": LIGHT_TURBULENCE, "seed": args.seed}, "summary": summary, "cases": cases}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
