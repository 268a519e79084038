"""The safety matrix: the altitude layers (`layered`) beside the collision cone (`cone_cbf`) and
paper 001's APF-CBF (`apf_cbf`) on encounters of many aircraft at once over faulty links.

    .venv/bin/python bench/safety_matrix.py                       # the whole matrix (hours)
    .venv/bin/python bench/safety_matrix.py --methods layered --seeds 4 --workers 2
    .venv/bin/python bench/safety_matrix.py --table               # the table of what is in the results
    .venv/bin/python bench/safety_matrix.py --cost                # filter and step cost at N = 16, alone on the machine
    .venv/bin/python bench/safety_matrix.py --crossings           # the swap-sides crossings of 6 and 12 aircraft

Cases: N ∈ {4, 8, 16} × geometry (`swarm_analysis.encounters`: swap, head_on, converging,
overtaking, random; odd seeds with an obstacle on uav1's leg) × link (`encounters.LINKS`: none;
100, 200, 300 ms with jitter; 30 % loss; 30 % loss + 100 ms; 50 % Gilbert-Elliott bursts + 200 ms)
× seeds, on paper 001's settings (point mass at 200 m/s, FWNN observer, sliding-mode tracker,
dynamic trigger, disturbances on), flown in the in-process runner. Per case and method: the
closest pair over r̲_ij and the closest obstacle approach over r̲_ik (continuous between samples),
QP fallbacks, envelope exits (the layers), the largest deviation from the desired trajectory, the
broadcasts per aircraft-second (forced ones apart; the periodic policy sends 1/dt = 50), and the
compute of the aircraft's step (`AircraftAgent.decide`: guidance, filter, trigger) p50 and p99.
A case the layers refuse at start-up (their certificate) is recorded as refused, with the reason.

Results go to bench/results/safety_matrix.json, rewritten after every case: a run that is stopped
keeps what it measured, and a new run skips the cases already there.
"""
from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
import yaml

from provenance import revision  # noqa: E402  (a bench module: imported before bench/ leaves the path)

sys.path.remove(str(Path(__file__).resolve().parent))  # bench/planner.py would shadow the planner package

REPO = Path(__file__).resolve().parents[1]
BASE = REPO / "ros_ws" / "config" / "paper001_formation.yaml"
RESULTS = REPO / "bench" / "results" / "safety_matrix.json"
METHODS = ("layered", "cone_cbf", "apf_cbf")
AIRCRAFT = (4, 8, 16)
LAYERS = {"lag_allowance_m": 6.0, "vertical_lag_allowance_m": 1.0}
"""The layers' section on paper 001's base, which has none: e_h = 6 m across and e_z = 1 m up or
down (the stack on these legs, measured: 5.3 m and 0.34 m at most; the cone's e = 3 m was measured
on paper 001's east-bound formation, whose observer grid is finer)."""


def key(geometry: str, n: int, seed: int, link: str, method: str) -> str:
    return f"{geometry}|{n}|{seed}|{link}|{method}"


class Measures:
    """Step hook: deviation from the desired trajectory per aircraft (m)."""

    def __init__(self, swarm):
        self.deviation_m = np.zeros(len(swarm.agents))

    def advanced(self, k: int, swarm) -> None:
        for i, agent in enumerate(swarm.agents):
            desired = agent.guidance.reference.sample(agent.time_of(k))
            self.deviation_m[i] = max(self.deviation_m[i], float(np.linalg.norm(agent.kinematics().position_m - desired.position_m)))

    def published(self, k, t_ns, messages) -> None:
        pass


def timed(call, durations: list):
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        out = call(*args, **kwargs)
        durations.append(time.perf_counter() - start)
        return out
    return wrapper


def fly(geometry: str, n: int, seed: int, link: str, method: str) -> dict:
    from collision_avoidance import LayerCertificateError
    from swarm_analysis.crossings import Approaches
    from swarm_analysis.encounters import LINKS, EncounterCase
    from uav_sim_node.runner import InProcessSwarm
    from uav_sim_node.scenario import resolve

    base = yaml.safe_load(BASE.read_text())
    base["collision_avoidance"]["layered"] = LAYERS
    case = EncounterCase(geometry, n, seed)
    scenario = resolve(yaml.safe_dump(case.scenario(base, LINKS[link])), avoidance=method)
    try:
        swarm = InProcessSwarm(scenario)
    except LayerCertificateError as refusal:
        return {"refused": str(refusal)}
    durations: list[float] = []
    for agent in swarm.agents:
        agent.decide = timed(agent.decide, durations)
    approaches, measures = Approaches(scenario), Measures(swarm)
    wall_s = swarm.run([approaches, measures])
    avoidance = scenario.avoidance
    pair_m, pair, at_s = approaches.closest_pair()
    obstacle = [float(approaches.obstacle_m[:, o].min() / avoidance.obstacle_minimum_m(ob.radius_m)) for o, ob in enumerate(scenario.obstacles)]
    statuses = [agent.guidance.correction.status for agent in swarm.agents]
    counters = [agent.gate.counters for agent in swarm.agents]
    aircraft_seconds = n * scenario.duration_s
    return {"pair_over_minimum": pair_m / avoidance.pair_minimum_m, "closest_pair": pair, "at_s": at_s,
            "obstacle_over_minimum": min(obstacle, default=None), "fallbacks": sum(s.fallbacks for s in statuses),
            "envelope_exits": sum(getattr(s, "envelope_exits", 0) for s in statuses),
            "max_deviation_m": float(measures.deviation_m.max()), "mean_max_deviation_m": float(measures.deviation_m.mean()),
            "broadcasts_per_aircraft_s": sum(c.events for c in counters) / aircraft_seconds,
            "forced_per_aircraft_s": sum(c.forced for c in counters) / aircraft_seconds,
            "step_p50_ms": 1e3 * float(np.percentile(durations, 50)), "step_p99_ms": 1e3 * float(np.percentile(durations, 99)),
            "wall_s": wall_s}


def cost(method: str) -> dict:
    """The filter call (`correct_for`) and the whole step (`decide`) of every aircraft of the swap of
    16 through one point over 200 ms (seed 1, with the obstacle), p50 / p99 / max in ms: run alone on
    a quiet machine, as a benchmark."""
    from swarm_analysis.encounters import LINKS, EncounterCase
    from uav_sim_node.runner import InProcessSwarm
    from uav_sim_node.scenario import resolve

    base = yaml.safe_load(BASE.read_text())
    base["collision_avoidance"]["layered"] = LAYERS
    scenario = resolve(yaml.safe_dump(EncounterCase("swap", 16, 1).scenario(base, LINKS["200 ms"])), avoidance=method)
    started = time.perf_counter()
    swarm = InProcessSwarm(scenario)
    build_s = time.perf_counter() - started
    filter_calls: list[float] = []
    steps: list[float] = []
    for agent in swarm.agents:
        agent.guidance.correction.correct_for = timed(agent.guidance.correction.correct_for, filter_calls)
        agent.decide = timed(agent.decide, steps)
    swarm.run()

    def spread(durations):
        return {"p50_ms": 1e3 * float(np.percentile(durations, 50)), "p99_ms": 1e3 * float(np.percentile(durations, 99)),
                "max_ms": 1e3 * float(np.max(durations)), "samples": len(durations)}
    return {"build_s": build_s, "filter": spread(filter_calls), "step": spread(steps)}


CROSSINGS = REPO / "ros_ws" / "config" / "crossing_swap.yaml"
CROSSING_LINKS = {"none": None, "200 ms": {"delay": {"fixed_s": 0.2}},
                  "30 % loss + 100 ms": {"drop": {"model": "independent", "probability": 0.3}, "delay": {"fixed_s": 0.1}}}


def crossing(aircraft: int) -> dict:
    """The swap-sides crossing of `crossing_swap.yaml` (6 aircraft line abreast 50 m apart, each to its
    mirrored slot, an obstacle 10 m above uav3's new lane), or the same with 12 lanes."""
    raw = yaml.safe_load(CROSSINGS.read_text())
    if aircraft == 6:
        return raw
    lanes = [25.0 * (aircraft - 1) - 50.0 * k for k in range(aircraft)]
    template = raw["aircraft"][0]
    raw["formation"]["offsets_m"] = {f"uav{k + 1}": [[0.0, y, 0.0], [0.0, -y, 0.0]] for k, y in enumerate(lanes)}
    raw["aircraft"] = [{**template, "id": f"uav{k + 1}", "initial": {**template["initial"], "position_m": [0.0, y, 0.0]}}
                       for k, y in enumerate(lanes)]
    raw["communication"]["graph"]["pinned"] = {f"uav{k + 1}": 1.0 for k in range(aircraft)}
    raw["obstacles"] = [{"center_m": [5000.0, -lanes[2], 10.0], "radius_m": 15.0}]
    return raw


def fly_crossing(aircraft: int, link: str, method: str) -> dict:
    from swarm_analysis.crossings import Approaches
    from uav_sim_node.runner import InProcessSwarm
    from uav_sim_node.scenario import resolve

    raw = crossing(aircraft)
    if CROSSING_LINKS[link]:
        raw["faults"] = {"seed": 1, **CROSSING_LINKS[link]}
    scenario = resolve(yaml.safe_dump(raw), avoidance=method)
    swarm = InProcessSwarm(scenario)
    approaches = Approaches(scenario)
    swarm.run([approaches])
    pair_m, pair, at_s = approaches.closest_pair()
    return {"closest_pair_m": pair_m, "pair": pair, "at_s": at_s, "closest_obstacle_m": float(approaches.obstacle_m.min()),
            "fallbacks": sum(agent.guidance.correction.status.fallbacks for agent in swarm.agents)}


def run_case(args) -> tuple[str, dict]:
    return key(*args), fly(*args)


def violated(result: dict) -> bool:
    return result["pair_over_minimum"] < 1.0 or (result["obstacle_over_minimum"] or np.inf) < 1.0


def table(results: dict, methods=METHODS) -> str:
    """Per method and link: cases, cases with a violation, refusals, the closest pair and obstacle
    over their minimum, cases with fallbacks, broadcasts and forced broadcasts per aircraft-second,
    the step's median compute (the matrix runs in parallel: its p99 measures the machine's load,
    which `--cost` leaves out)."""
    from swarm_analysis.encounters import LINKS

    rows = [f"| method | link | cases | violating | refused | min pair/r̲ | min obstacle/r̲ | w/ fallbacks | bcast/aircraft-s "
            f"(forced) | step p50 ms |", "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for method, link in itertools.product(methods, LINKS):
        cell = [r for k, r in results.items() if k.split("|")[3] == link and k.split("|")[4] == method]
        flown = [r for r in cell if "refused" not in r]
        if not cell:
            continue
        obstacles = [r["obstacle_over_minimum"] for r in flown if r["obstacle_over_minimum"] is not None]
        rows.append(f"| {method} | {link} | {len(cell)} | {sum(violated(r) for r in flown)} | {len(cell) - len(flown)} | "
                    f"{min((r['pair_over_minimum'] for r in flown), default=float('nan')):.2f} | "
                    f"{f'{min(obstacles):.2f}' if obstacles else '–'} | {sum(r['fallbacks'] > 0 for r in flown)} | "
                    f"{np.mean([r['broadcasts_per_aircraft_s'] for r in flown]):.1f} "
                    f"({np.mean([r['forced_per_aircraft_s'] for r in flown]):.1f}) | "
                    f"{np.median([r['step_p50_ms'] for r in flown]):.2f} |")
    return "\n".join(rows)


def save(results: dict, meta: dict, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    temporary = out.with_suffix(".json.part")
    temporary.write_text(json.dumps({**meta, "cases_done": len(results), "results": dict(sorted(results.items()))}, indent=1) + "\n")
    os.replace(temporary, out)


def main() -> None:
    from swarm_analysis.encounters import GEOMETRIES, LINKS

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--aircraft", nargs="+", type=int, default=list(AIRCRAFT))
    parser.add_argument("--geometries", nargs="+", default=list(GEOMETRIES), choices=GEOMETRIES)
    parser.add_argument("--links", nargs="+", default=list(LINKS), choices=list(LINKS))
    parser.add_argument("--seeds", type=int, default=4, help="seeds 0..S-1 per cell (default 4: 420 cases per method)")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--out", type=Path, default=RESULTS, help="the results file (one per concurrent run: each rewrites its own)")
    parser.add_argument("--table", action="store_true", help="print the table of the results so far and stop")
    parser.add_argument("--cost", action="store_true", help="time the filter and the step of each method at N = 16 "
                                                             "(bench/results/safety_cost.json) and stop")
    parser.add_argument("--crossings", action="store_true", help="fly the swap-sides crossings of 6 and 12 aircraft "
                                                                  "(bench/results/safety_crossings.json) and stop")
    args = parser.parse_args()
    if args.crossings:
        cases = list(itertools.product((6, 12), CROSSING_LINKS, args.methods))
        with ProcessPoolExecutor(args.workers) as pool:
            flown = dict(zip(cases, pool.map(fly_crossing, *zip(*cases))))
        (RESULTS.parent / "safety_crossings.json").write_text(json.dumps(
            {"commit": revision(REPO), "r_min_pair_m": 9.0, "r_min_obstacle_m": 49.5,
             "results": {f"{n}|{link}|{m}": r for (n, link, m), r in flown.items()}}, indent=1) + "\n")
        for (n, link, m), r in flown.items():
            print(f"{n:2d} aircraft  {link:20s} {m:9s} closest pair {r['closest_pair_m']:6.2f} m ({r['pair']} at {r['at_s']:.1f} s)  "
                  f"obstacle {r['closest_obstacle_m']:6.2f} m  fallbacks {r['fallbacks']}")
        return
    if args.cost:
        costs = {"commit": revision(REPO), "case": "swap|16|1|200 ms", **{m: cost(m) for m in args.methods}}
        (RESULTS.parent / "safety_cost.json").write_text(json.dumps(costs, indent=1) + "\n")
        for m in args.methods:
            f, st = costs[m]["filter"], costs[m]["step"]
            print(f"{m:9s} filter p50 {f['p50_ms']:.3f} p99 {f['p99_ms']:.3f} max {f['max_ms']:.2f} ms; "
                  f"step p50 {st['p50_ms']:.3f} p99 {st['p99_ms']:.3f} ms; build {costs[m]['build_s']:.2f} s")
        return
    previous = json.loads(args.out.read_text()) if args.out.exists() else {}
    results = previous.get("results", {})
    if args.table:
        print(table(results))
        return
    meta = {"commit": revision(REPO), "command": " ".join(["bench/safety_matrix.py", *sys.argv[1:]]), "base": str(BASE.relative_to(REPO)),
            "layered": LAYERS}
    todo = [c for c in itertools.product(args.geometries, args.aircraft, range(args.seeds), args.links, args.methods)
            if key(*c) not in results]
    todo.sort(key=lambda c: (c[4] != "layered", c[1]))  # the new layer first, small swarms first
    print(f"{len(todo)} cases to fly ({len(results)} already in {args.out})", flush=True)
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [pool.submit(run_case, c) for c in todo]
        for done, future in enumerate(as_completed(futures), 1):
            name, result = future.result()
            results[name] = result
            save(results, meta, args.out)
            outcome = result.get("refused") or f"pair/r̲ {result['pair_over_minimum']:.2f}{' VIOLATED' if violated(result) else ''}"
            print(f"[{done}/{len(todo)}] {name}: {outcome}", flush=True)
    print(table(results))


if __name__ == "__main__":
    main()
