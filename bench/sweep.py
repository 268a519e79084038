"""Benchmark (not a test): the speed-up of `uavswarm sweep` with workers on this machine.

The machine is shared: the wall time follows the CPU the sweep obtains, so each run also reports
its cases' CPU time and `cores_obtained` (their CPU over the sweep's wall time) and the load
average around it; on an idle 2-core host two workers obtain two cores.

One seeded sweep, paper 000's four 6-DOF Zagis (ros_ws/config/paper000_circular.yaml, APFfCM) in
Beard & McLain Table 4.1 light turbulence, one gust field per seed, run three times: a local pool
of 1 worker, a local pool of 2, and a dask.distributed LocalCluster of 2 worker processes on
loopback. Writes the wall times, the speed-ups and whether the three tables are identical.

    .venv/bin/python bench/sweep.py [--seeds 20] [--duration 30] [--out bench/results/sweep.json]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

from swarm_analysis.sweep import sweep

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "ros_ws" / "config" / "paper000_circular.yaml"
LIGHT_GUSTS = {"type": "wind", "turbulence": {"horizontal_sigma_mps": 1.06, "horizontal_length_m": 200.0, "vertical_sigma_mps": 0.7,
                                              "vertical_length_m": 50.0}}


def timed(label: str, axes, seeds: int, executor: str, workers, scratch: Path) -> dict:
    load_before = os.getloadavg()[0]
    out = scratch / label
    rows, facts = sweep(str(SCENARIO), axes, seeds, executor, workers, out)
    return {"label": label, "executed_on": facts["executed_on"], "wall_time_s": round(facts["wall_time_s"], 2),
            "cases_per_s": round(len(rows) / facts["wall_time_s"], 3), "case_cpu_s": round(facts["case_cpu_s"], 2),
            "cores_obtained": round(facts["cores_obtained"], 2), "failed": facts["failed"], "load_average_before": load_before,
            "load_average_after": os.getloadavg()[0],
            "table": (out / "results.csv").read_text()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--duration", type=float, default=30.0, help="simulated seconds per case")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "sweep.json")
    args = parser.parse_args()
    axes = [("disturbance", [LIGHT_GUSTS]), ("duration_s", [args.duration])]
    from distributed import LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        scratch = Path(tmp)
        sweep(str(SCENARIO), [*axes[:1], ("duration_s", [1.0])], 1, "local", 1, scratch / "warm_up")  # the pool's forkserver starts once
        runs = [timed("local_1", axes, args.seeds, "local", 1, scratch), timed("local_2", axes, args.seeds, "local", 2, scratch)]
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as cluster:
            runs.append(timed("dask_2", axes, args.seeds, f"dask://{cluster.scheduler_address.removeprefix('tcp://')}", None, scratch))
    tables = {r.pop("table") for r in runs}
    one = runs[0]["wall_time_s"]
    for r in runs:
        r["speed_up"] = round(one / r["wall_time_s"], 2)
    result = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "machine": {"python": platform.python_version(), "cpus": os.cpu_count()},
              "settings": {"scenario": "ros_ws/config/paper000_circular.yaml", "disturbance": LIGHT_GUSTS, "seeds": args.seeds,
                           "duration_s": args.duration},
              "identical_tables": len(tables) == 1, "runs": runs}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
