"""Benchmark (not a test): the fault table's partition row. Each case runs a lockstep swarm with
every process on a host of its own (network namespaces on one bridge, the docker/compose.yaml
commands, tests/multihost.py), cuts the last aircraft's link for PARTITION_S seconds once the run
is going, restores it, and records what the run did.

    .venv/bin/python bench/partition.py [--partition-s 10] [--cases default:4,...] [--out bench/results/partition.json]

Needs root (network namespaces); nothing leaves the machine (tests/netns.py). Per case:
  * clean_exits: every process (recorder, clock, aircraft) exited 0 by itself;
  * stall_s: the longest wall time between two ticks (the witness beside the clock) — in lockstep
    the clock cannot tick without every aircraft's ack, so the run stands still for the cut;
  * messages sent (states k+1 and broadcasts n of every aircraft, from its last ack) and recorded
    (`uavswarm stats` of the recording), and their difference;
  * min_separation_m, collisions, tracking_rms_m (mean over aircraft) from the recording;
  * max_abs_diff_inprocess: the largest difference of any recorded number from the in-process run
    of the same scenario (lockstep guarantees equality, to round-off).
"""
from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

import numpy as np  # noqa: E402

from conftest import by_topic  # noqa: E402
from multihost import Partition, run_hosted_swarm  # noqa: E402
from netns import unavailable_reason  # noqa: E402
from witness import longest_tick_gap_s, sent_counts  # noqa: E402
from uav_sim_node.scenario import load  # noqa: E402

BIN = Path(sys.executable).parent
CONFIG = REPO / "ros_ws" / "config"
CASES = {"default:4": ("default.yaml", 4, 30.0), "default:8": ("default.yaml", 8, 30.0),
         "paper001_formation:4": ("paper001_formation.yaml", 4, 40.0), "crossing_swap:6": ("crossing_swap.yaml", 6, 40.0)}
"""case → (scenario file, aircraft, simulated seconds): the paper-001 formation and the safety
issue's crossing case with their own rosters (their formations fix them), the default orbit at 4 and 8."""
CUT_AFTER_S = 2.0


def stats_of(run_dir: Path) -> dict:
    done = subprocess.run([BIN / "uavswarm", "stats", run_dir, "--json"], check=True, capture_output=True, text=True)
    return json.loads(done.stdout)


def max_difference(hosted: Path, local: Path) -> float:
    got, want = by_topic(hosted), by_topic(local)
    if sorted(got) != sorted(want) or any(len(got[t]) != len(want[t]) for t in want):
        return float("inf")
    return max(float(np.max(np.abs(a - b))) for t in want for a, b in zip(got[t], want[t]))


def run_case(name: str, partition_s: float, workdir: Path) -> dict:
    file, aircraft, duration_s = CASES[name]
    scenario_path = CONFIG / file
    scenario = load(scenario_path, aircraft, duration_s)
    victim = scenario.ids[-1]
    start = time.monotonic()
    run = run_hosted_swarm(workdir / name.replace(":", "_"), duration_s, "multicast", Partition(victim, CUT_AFTER_S, partition_s),
                           timeout_s=600.0, scenario=scenario_path, roster=list(scenario.ids))
    wall_s = time.monotonic() - start
    local = workdir / f"{name.replace(':', '_')}_inprocess"
    subprocess.run([BIN / "uavswarm", "sim", "--scenario", scenario_path, "--aircraft", str(aircraft), "--duration", str(duration_s),
                    "--out", workdir, "--name", local.name], check=True, capture_output=True)
    stats = stats_of(run.run_dir)
    sent = sent_counts(run.heard, scenario.ids)
    sent_total = sum(s["states"] + s["broadcasts"] for s in sent.values())
    recorded_total = sum(a["states"] + a["broadcasts"] for a in stats["aircraft"].values())
    return {
        "case": name, "scenario": scenario.name, "aircraft": aircraft, "avoidance": scenario.avoidance_method,
        "simulated_s": duration_s, "steps": scenario.final_step, "partition_s": partition_s, "cut_host": victim,
        "cut_after_run_start_s": CUT_AFTER_S, "clean_exits": all(code == 0 for code in run.exit_codes.values()),
        "exit_codes": run.exit_codes, "stall_s": longest_tick_gap_s(run.heard), "wall_s": wall_s,
        "messages_sent": sent_total, "messages_recorded": recorded_total, "messages_lost": sent_total - recorded_total,
        "completed": all(s["states"] == scenario.final_step + 1 for s in sent.values()),
        "collisions": stats["collisions"], "min_separation_m": stats["min_separation_m"],
        "safety_distance_m": stats["safety_distance_m"],
        "tracking_rms_m": float(np.mean([a["tracking_rms_m"] for a in stats["aircraft"].values()])),
        "max_abs_diff_inprocess": max_difference(run.run_dir, local),
    }


def markdown(rows: list[dict]) -> str:
    """The README's table of the rows."""
    lines = ["| case | avoidance | cut | stall s | clean exits | sent | recorded | collisions | min sep m (safety m) | tracking RMS m | max diff from in-process |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['avoidance']} | {r['cut_host']}, {r['partition_s']:g} s | {r['stall_s']:.1f} | "
                     f"{'yes' if r['clean_exits'] else 'no: ' + str(r['exit_codes'])} | {r['messages_sent']} | {r['messages_recorded']} | "
                     f"{r['collisions']} | {r['min_separation_m']:.1f} ({r['safety_distance_m']:g}) | {r['tracking_rms_m']:.2f} | "
                     f"{r['max_abs_diff_inprocess']:.1e} |")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--partition-s", type=float, default=10.0)
    parser.add_argument("--cases", default=",".join(CASES), help=f"comma-separated, of {', '.join(CASES)}")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "partition.json")
    args = parser.parse_args()
    reason = unavailable_reason()
    if reason:
        print(f"partition bench skipped: {reason}", file=sys.stderr)
        return 1
    rows = []
    with tempfile.TemporaryDirectory(prefix="uavswarm-partition-") as tmp:
        for name in args.cases.split(","):
            row = run_case(name, args.partition_s, Path(tmp))
            rows.append(row)
            print(json.dumps({k: row[k] for k in ("case", "clean_exits", "stall_s", "messages_sent", "messages_recorded",
                                                  "min_separation_m", "collisions", "max_abs_diff_inprocess")}), flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"host": platform.node(), "partition_s": args.partition_s, "discovery": "multicast",
                                    "transport": "UDPv4", "rows": rows}, indent=2) + "\n")
    print(markdown(rows))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
