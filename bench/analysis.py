"""Benchmark (not a test): how fast `uavswarm stats` reads a recording, before and after a change of the reader.

    .venv/bin/python bench/analysis.py [--run RUN_DIR] [--before SRC_ROOT] [--repeats N] [--out bench/results/analysis.json]

The recording: RUN_DIR, or a fresh in-process run of ros_ws/config/default.yaml with 16 aircraft for
10 s (25,195 messages, as the issue's profile). Measured, each figure the median over repeats whose
order alternates between the two code trees, so both see the same load on the two shared cores:
- `stats` wall time: `python -m swarm_analysis.cli stats RUN` as a subprocess, interpreter start and
  imports included, for this tree and SRC_ROOT's (a checkout of the code before the change, e.g.
  a worktree at the commit before, or main; without --before only this tree is timed). The two
  outputs must be byte-identical;
- `run_stats(RUN)` alone, timed inside a subprocess of each tree after its imports (and one warm-up
  call): messages/s = the recording's messages over that wall time;
- in this process: `read_recording`, the reader's message pass alone (`mcap_messages`: chunks
  walked with struct), mcap's bare `iter_messages` pass in log-time order (what the same pass
  costs with mcap's reader, as the reader did before), and the pure-Python `mcap_ros2` decoding
  pass the reader made before the codec.
Aim (issue 13): `stats` ≥ 200,000 messages/s.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from provenance import revision  # noqa: E402  (a bench module: imported before bench/ leaves the path)

sys.path.remove(str(Path(__file__).resolve().parent))  # bench/planner.py would shadow the planner package

import numpy as np  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402

from swarm_analysis.mcap_messages import messages_in_log_time_order  # noqa: E402
from swarm_analysis.reader import read_recording  # noqa: E402
from uav_sim_node.recording import mcap_path_of  # noqa: E402
from uav_sim_node.runner import run_inprocess  # noqa: E402
from uav_sim_node.scenario import load  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("event_comm", "collision_avoidance", "formation_guidance", "planner", "uav_sim_node", "swarm_analysis")
AIM_MESSAGES_PER_S = 200_000


def message_count(run) -> int:
    with open(mcap_path_of(run), "rb") as f:
        return make_reader(f).get_summary().statistics.message_count


def timed(call) -> float:
    start = time.perf_counter()
    call()
    return time.perf_counter() - start


def cli_stats(src_root: Path, run) -> tuple[float, str]:
    """Wall time and output of `stats RUN` run from the code under `src_root`."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(str(src_root / "src" / p) for p in PACKAGES))
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "swarm_analysis.cli", "stats", str(run)], env=env, check=True,
                         capture_output=True, text=True).stdout
    return time.perf_counter() - start, out


RUN_STATS_TIMING = """
import json, sys, time
from swarm_analysis.results import run_stats
run_stats(sys.argv[1])
start = time.perf_counter()
run_stats(sys.argv[1])
print(json.dumps(time.perf_counter() - start))
"""


def run_stats_wall(src_root: Path, run) -> float:
    """Wall time of one warm `run_stats(RUN)` in a subprocess running the code under `src_root`."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(str(src_root / "src" / p) for p in PACKAGES))
    out = subprocess.run([sys.executable, "-c", RUN_STATS_TIMING, str(run)], env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def iterate(run) -> None:
    with open(mcap_path_of(run), "rb") as f:
        for _ in make_reader(f).iter_messages(log_time_order=True):
            pass


def walk_chunks(run) -> None:
    with open(mcap_path_of(run), "rb") as f:
        messages_in_log_time_order(f)


def mcap_ros2_decode(run) -> None:
    with open(mcap_path_of(run), "rb") as f:
        for _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(log_time_order=True):
            pass


def summary(walls: list[float], messages: int) -> dict:
    median = statistics.median(walls)
    return {"median_wall_s": round(median, 4), "min_wall_s": round(min(walls), 4), "messages_per_s": round(messages / median)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, help="a recording (default: a fresh 16-aircraft 10 s default run)")
    parser.add_argument("--before", type=Path, help="root of a checkout of the code before the change (e.g. a worktree at the commit before)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "analysis.json")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        run = args.run or run_inprocess(load(REPO / "ros_ws/config/default.yaml", aircraft=16, duration_s=10.0), Path(scratch) / "default16")
        messages = message_count(run)
        read_recording(run)  # warm: imports, caches
        trees = {"after": REPO, **({"before": args.before} if args.before else {})}
        cli, analysis = {name: [] for name in trees}, {name: [] for name in trees}
        outputs = {}
        in_process = {"read_recording": [], "mcap_messages_pass": [], "mcap_iter_messages": []}
        for _ in range(args.repeats):
            for name, root in trees.items():
                wall, outputs[name] = cli_stats(root, run)
                cli[name].append(wall)
                analysis[name].append(run_stats_wall(root, run))
            in_process["read_recording"].append(timed(lambda: read_recording(run)))
            in_process["mcap_messages_pass"].append(timed(lambda: walk_chunks(run)))
            in_process["mcap_iter_messages"].append(timed(lambda: iterate(run)))
        if args.before and outputs["before"] != outputs["after"]:
            raise SystemExit("stats output differs between the two trees")
        decode_walls = [timed(lambda: mcap_ros2_decode(run)) for _ in range(max(1, args.repeats // 2))]
    result = {
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "machine": {"cores": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
                    "numpy": np.__version__, "load_average_1min": round(os.getloadavg()[0], 2)},
        "trees": {name: revision(root) for name, root in trees.items()},
        "recording": {"path": args.run.name if args.run else "default.yaml, 16 aircraft, 10 s, in-process", "messages": messages},
        "stats_cli": {name: summary(walls, messages) for name, walls in cli.items()},
        "run_stats": {name: summary(walls, messages) for name, walls in analysis.items()},
        "in_process": {**{name: summary(walls, messages) for name, walls in in_process.items()},
                       "mcap_ros2_decoding_pass": summary(decode_walls, messages)},
    }
    if args.before:
        for key in ("stats_cli", "run_stats"):
            result[key]["speedup"] = round(result[key]["before"]["median_wall_s"] / result[key]["after"]["median_wall_s"], 2)
        result["stats_cli"]["outputs_identical"] = True
    rate = result["run_stats"]["after"]["messages_per_s"]
    result["aims"] = {"stats_ge_200k_messages_per_s": {"measured_run_stats_messages_per_s": rate, "met": rate >= AIM_MESSAGES_PER_S}}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: result[k] for k in ("stats_cli", "run_stats", "in_process", "aims")}, indent=2))


if __name__ == "__main__":
    main()
