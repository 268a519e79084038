"""Benchmark (not a test): the speed-up of `uavswarm sweep` with workers on this machine.

One seeded sweep, paper 000's four 6-DOF Zagis (ros_ws/config/paper000_circular.yaml, APFfCM) in
Beard & McLain Table 4.1 light turbulence, one gust field per seed, run on a local pool of 1
worker, a local pool of 2, and a dask.distributed LocalCluster of 2 worker processes on loopback,
in interleaved rounds. Writes the wall times, the speed-ups against the 1-worker run of the same
round, their medians, and whether every table is identical.

The machine is shared: the wall time follows the CPU the sweep obtains, so each run also reports
its cases' CPU time and `cores_obtained` (their CPU over the sweep's wall time) and the load
average around it; on an idle 2-core host two workers obtain two cores.

    .venv/bin/python bench/sweep.py [--seeds 20] [--duration 30] [--rounds 1] [--out bench/results/sweep.json]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

from swarm_analysis.sweep import sweep

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "ros_ws" / "config" / "paper000_circular.yaml"
LIGHT_GUSTS = {"type": "wind", "turbulence": {"horizontal_sigma_mps": 1.06, "horizontal_length_m": 200.0, "vertical_sigma_mps": 0.7,
                                              "vertical_length_m": 50.0}}


def timed(label: str, axes, seeds: int, executor: str, workers, out: Path) -> dict:
    load_before = os.getloadavg()[0]
    rows, facts = sweep(str(SCENARIO), axes, seeds, executor, workers, out)
    return {"label": label, "executed_on": facts["executed_on"], "wall_time_s": round(facts["wall_time_s"], 2),
            "cases_per_s": round(len(rows) / facts["wall_time_s"], 3), "case_cpu_s": round(facts["case_cpu_s"], 2),
            "cores_obtained": round(facts["cores_obtained"], 2), "failed": facts["failed"], "load_average_before": load_before,
            "load_average_after": os.getloadavg()[0], "table": (out / "results.csv").read_text()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--duration", type=float, default=30.0, help="simulated seconds per case")
    parser.add_argument("--rounds", type=int, default=1, help="interleaved rounds of the three executors")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "sweep.json")
    args = parser.parse_args()
    axes = [("disturbance", [LIGHT_GUSTS]), ("duration_s", [args.duration])]
    from distributed import LocalCluster

    rounds = []
    with tempfile.TemporaryDirectory() as tmp, LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                                            dashboard_address=None) as cluster:
        scratch = Path(tmp)
        dask = f"dask://{cluster.scheduler_address.removeprefix('tcp://')}"
        for warm_up, executor, workers in (("local", "local", 1), ("dask", dask, None)):  # forkserver and dask workers import once
            sweep(str(SCENARIO), [*axes[:1], ("duration_s", [1.0])], 2, executor, workers, scratch / f"warm_up_{warm_up}")
        for k in range(args.rounds):
            runs = [timed("local_1", axes, args.seeds, "local", 1, scratch / f"{k}_local_1"),
                    timed("local_2", axes, args.seeds, "local", 2, scratch / f"{k}_local_2"),
                    timed("dask_2", axes, args.seeds, dask, None, scratch / f"{k}_dask_2")]
            for r in runs:
                r["speed_up"] = round(runs[0]["wall_time_s"] / r["wall_time_s"], 2)
            rounds.append(runs)
    tables = {r.pop("table") for runs in rounds for r in runs}
    medians = {label: {key: statistics.median(r[key] for runs in rounds for r in runs if r["label"] == label)
                       for key in ("wall_time_s", "speed_up", "cores_obtained", "case_cpu_s")}
               for label in ("local_1", "local_2", "dask_2")}
    result = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "machine": {"python": platform.python_version(), "cpus": os.cpu_count()},
              "settings": {"scenario": "ros_ws/config/paper000_circular.yaml", "disturbance": LIGHT_GUSTS, "seeds": args.seeds,
                           "duration_s": args.duration, "rounds": args.rounds},
              "identical_tables": len(tables) == 1, "medians": medians, "rounds": rounds}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({"identical_tables": result["identical_tables"], "medians": medians}, indent=2))


if __name__ == "__main__":
    main()
