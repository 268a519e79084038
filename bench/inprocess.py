"""Benchmark (not a test): the in-process runner's speed, this tree against an older checkout.

    .venv/bin/python bench/inprocess.py [--before SRC_ROOT] [--repeats N] [--sizes 4,16,32] [--quick]
                                        [--out bench/results/inprocess.json]

Cases: ros_ws/config/default.yaml at each N of --sizes for 10 simulated s, and
ros_ws/config/paper001_formation.yaml (its 4 aircraft, APF-CBF safety QP and FWNN observer on) for
20 s. Each case runs in a subprocess of each code tree (this one; SRC_ROOT's with --before, e.g. an
extracted checkout of the commit before), alternating between the trees on every repeat so both
see the same load on the shared cores; the figure is the median over repeats. Per case:
- `bare`: `InProcessSwarm(scenario).run()` alone (construction not timed): the step itself;
- `recorded`: `run_inprocess` into a scratch directory, what `uavswarm sim` runs (markers, MCAP
  writing, metadata; construction and planning included).
Reported: wall time, real-time factor (simulated s / wall s) and µs per aircraft-step
(wall / (N·(K+1)), K+1 steps of N aircraft); for the cases with an aim, this tree's `phases_after`:
the bare step's three loops timed apart (plants advanced, decisions and broadcasts made, broadcasts
delivered) beside the µs per aircraft-step the aim allows. Aims (issue 13): ≥ 50× real time at N=16 on the
default scenario, ≥ 20× on paper 001; read them against the machine's `load_average_1min` and
`python_loop_ms` (a fixed pure-Python loop, timed at the start, the end and before every run: the
same code's figures scale roughly with it from one machine, or one minute of a shared host, to
another).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

from provenance import revision
from uav_sim_node import numerics

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("event_comm", "collision_avoidance", "formation_guidance", "planner", "uav_sim_node", "swarm_analysis")
AIMS = {"default": 50.0, "paper001": 20.0}

CASE_TIMING = """
import json, sys, tempfile, time
from pathlib import Path
from uav_sim_node.runner import InProcessSwarm, run_inprocess
from uav_sim_node.scenario import load
path, aircraft, duration_s = sys.argv[1], int(sys.argv[2]) or None, float(sys.argv[3])
scenario = load(path, aircraft=aircraft, duration_s=duration_s)
swarm = InProcessSwarm(scenario)
bare = swarm.run()
with tempfile.TemporaryDirectory() as scratch:
    start = time.perf_counter()
    run_inprocess(scenario, Path(scratch) / "run")
    recorded = time.perf_counter() - start
print(json.dumps({"aircraft": len(scenario.ids), "steps": scenario.final_step + 1, "bare": bare, "recorded": recorded}))
"""


PHASE_TIMING = """
import json, sys, time
from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import load
path, aircraft, duration_s = sys.argv[1], int(sys.argv[2]) or None, float(sys.argv[3])
scenario = load(path, aircraft=aircraft, duration_s=duration_s)
swarm, whole = InProcessSwarm(scenario), InProcessSwarm(scenario)
walls = {"advance": 0.0, "act": 0.0, "deliver": 0.0}
broadcasts_sent = 0
for k in range(scenario.final_step + 1):  # InProcessSwarm.step without hooks, its three loops timed apart
    stacks = swarm.alive(k)
    start = time.perf_counter()
    for stack in stacks:
        stack.advance(k)
    advanced = time.perf_counter()
    broadcasts = [(stack.id, sent[1]) for stack in stacks if (sent := stack.act(k)) is not None]
    acted = time.perf_counter()
    swarm.deliver(broadcasts)
    delivered = time.perf_counter()
    walls["advance"] += advanced - start; walls["act"] += acted - advanced; walls["deliver"] += delivered - acted
    broadcasts_sent += len(broadcasts)
whole.run()
final = lambda s: [x for stack in s.stacks for x in (*stack.agent.kinematics().position_m, *stack.agent.kinematics().velocity_mps)]
if final(swarm) != final(whole):
    raise SystemExit("the phase-timed loop does not step as InProcessSwarm.step does")
aircraft_steps = len(scenario.ids) * (scenario.final_step + 1)
print(json.dumps({"us_per_aircraft_step": {name: round(w / aircraft_steps * 1e6, 1) for name, w in walls.items()},
                  "broadcasts_per_aircraft_step": round(broadcasts_sent / aircraft_steps, 3), "step_s": scenario.step_s,
                  "aircraft": len(scenario.ids)}))
"""
"""The step's three loops (plants and guidance clocks advanced; decisions and broadcasts made; the
broadcasts decoded and handed to the out-neighbours), each timed on its own in the same run, and
the run's final states checked against an untimed `InProcessSwarm.run()` bit for bit."""


def timed_case(src_root: Path, scenario: Path, aircraft: int, duration_s: float) -> dict:
    """One case in a subprocess running the code under `src_root`: wall times (s) of both runs."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(str(src_root / "src" / p) for p in PACKAGES))
    out = subprocess.run([sys.executable, "-c", CASE_TIMING, str(scenario), str(aircraft), str(duration_s)], env=env, check=True,
                         capture_output=True, text=True, cwd=src_root).stdout
    return json.loads(out)


def phases(scenario: Path, aircraft: int, duration_s: float, aim_real_time_factor: float, repeats: int) -> dict:
    """Where an aircraft-step's time goes in this tree (medians over repeats, µs), beside the
    budget the aim leaves: at a real-time factor F every aircraft-step may take step_s / (F·N)."""
    runs = [json.loads(subprocess.run([sys.executable, "-c", PHASE_TIMING, str(scenario), str(aircraft), str(duration_s)],
                                      check=True, capture_output=True, text=True, cwd=REPO).stdout) for _ in range(repeats)]
    first = runs[0]
    return {"us_per_aircraft_step": {name: statistics.median(r["us_per_aircraft_step"][name] for r in runs) for name in first["us_per_aircraft_step"]},
            "broadcasts_per_aircraft_step": first["broadcasts_per_aircraft_step"],
            "budget_us_per_aircraft_step_at_aim": round(first["step_s"] / (aim_real_time_factor * first["aircraft"]) * 1e6, 1)}


def interpreter_speed_ms(repeats: int = 7) -> float:
    """The machine's speed at what the step is made of, one figure to read the others against
    across machines: the median wall time (ms) of a fixed pure-Python loop of float arithmetic
    and calls. On the same code, the cases' times scale roughly with it."""
    def loop() -> float:
        start, x = time.perf_counter(), 0.0
        for i in range(200_000):
            x = abs(x * 0.5 + float(i))
        return time.perf_counter() - start
    return round(statistics.median(loop() for _ in range(repeats)) * 1e3, 2)


def summary(runs: list[dict], kind: str, duration_s: float) -> dict:
    wall = statistics.median(r[kind] for r in runs)
    aircraft_steps = runs[0]["aircraft"] * runs[0]["steps"]
    return {"median_wall_s": round(wall, 4), "min_wall_s": round(min(r[kind] for r in runs), 4),
            "python_loop_ms_median": round(statistics.median(r["python_loop_ms"] for r in runs), 2),
            "real_time_factor": round(duration_s / wall, 2), "us_per_aircraft_step": round(wall / aircraft_steps * 1e6, 1)}


def cases(sizes: list[int]) -> list[tuple[str, str, Path, int, float]]:
    """(name, family, scenario, N (0: the scenario's roster), simulated s)."""
    config = REPO / "ros_ws" / "config"
    return ([(f"default_n{n}", "default", config / "default.yaml", n, 10.0) for n in sizes]
            + [("paper001_n4", "paper001", config / "paper001_formation.yaml", 0, 20.0)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, help="root of a checkout of older code, measured the same way")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sizes", default="4,16,32", help="roster sizes N of the default scenario")
    parser.add_argument("--quick", action="store_true", help="one repeat, N = 4 and 16")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "inprocess.json")
    args = parser.parse_args()
    repeats, sizes = (1, [4, 16]) if args.quick else (args.repeats, [int(n) for n in args.sizes.split(",")])
    trees = {"after": REPO, **({"before": args.before.resolve()} if args.before else {})}
    load_before, speed_before = os.getloadavg()[0], interpreter_speed_ms()
    results = {}
    for name, family, scenario, aircraft, duration_s in cases(sizes):
        runs = {tree: [] for tree in trees}
        for _ in range(repeats):
            for tree, root in trees.items():
                speed = interpreter_speed_ms(3)  # this host's speed varies over minutes: taken beside every run
                runs[tree].append({**timed_case(root, scenario.relative_to(REPO), aircraft, duration_s), "python_loop_ms": speed})
        case = {"scenario": str(scenario.relative_to(REPO)), "aircraft": runs["after"][0]["aircraft"], "duration_s": duration_s,
                "aim_real_time_factor": AIMS[family] if aircraft in (0, 16) else None,
                **{tree: {kind: summary(r, kind, duration_s) for kind in ("bare", "recorded")} for tree, r in runs.items()}}
        if case["aim_real_time_factor"]:
            case["phases_after"] = phases(scenario.relative_to(REPO), aircraft, duration_s, case["aim_real_time_factor"], repeats)
        if args.before:
            case["speedup"] = {kind: round(case["before"][kind]["median_wall_s"] / case["after"][kind]["median_wall_s"], 2)
                               for kind in ("bare", "recorded")}
        results[name] = case
        print_row(name, case)
    result = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "repeats": repeats,
              "machine": {"cores": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
                          "load_average_1min_start": round(load_before, 2), "load_average_1min_end": round(os.getloadavg()[0], 2),
                          "python_loop_ms_start": speed_before, "python_loop_ms_end": interpreter_speed_ms(),
                          "numerics": numerics.in_effect()},
              "trees": {tree: revision(root) for tree, root in trees.items()}, "cases": results}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"written {args.out}")


def print_row(name: str, case: dict) -> None:
    for tree in ("before", "after"):
        if tree in case:
            bare, recorded = case[tree]["bare"], case[tree]["recorded"]
            print(f"{name:<13} {tree:<6} bare {bare['real_time_factor']:7.2f}x RT {bare['us_per_aircraft_step']:7.1f} us/aircraft-step   "
                  f"recorded {recorded['real_time_factor']:7.2f}x RT {recorded['us_per_aircraft_step']:7.1f} us/aircraft-step", flush=True)
    if "phases_after" in case:
        p = case["phases_after"]
        print(f"{name:<13} after  per aircraft-step: " + ", ".join(f"{k} {v:.1f} us" for k, v in p["us_per_aircraft_step"].items())
              + f"; the aim leaves {p['budget_us_per_aircraft_step_at_aim']:.1f} us", flush=True)
    if "speedup" in case:
        print(f"{name:<13} speed-up bare {case['speedup']['bare']}x, recorded {case['speedup']['recorded']}x", flush=True)


if __name__ == "__main__":
    main()
