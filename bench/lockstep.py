"""Benchmark (not a test): lockstep steps per second against N, and real-time load, delivery and
timer jitter against N, all through the real launcher (N aircraft processes over DDS).

    .venv/bin/python bench/lockstep.py [--quick] [--out bench/results/lockstep.json]

Lockstep: N = 2, 4, 8, 16 on the default scenario, 10 s simulated (501 steps at 50 Hz);
steps/s = steps / wall time from the first to the last recorded message.
Real time: N = 4, 8, 16 at 50 Hz and N = 32 at 20 Hz, 20 s each: CPU load of all aircraft
and the recorder (share of the machine's cores), neighbour delivery ratio (broadcasts received
over broadcasts sent to in-neighbours, from the nodes' counters), timer lateness p50/p99/max and
deadline misses per aircraft. Every run keeps discovery on localhost and gets its own domain.
First, a probe measures how often the host itself stalls an idle process (see `host_stalls`).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
SWARM_SH = REPO / "ros_ws" / "launch" / "swarm.sh"
DEFAULT = REPO / "ros_ws" / "config" / "default.yaml"
BIN = Path(sys.executable).parent


def scenario_at_rate(rate_hz: float, workdir: Path) -> Path:
    raw = yaml.safe_load(DEFAULT.read_text())
    raw["step_s"] = 1.0 / rate_hz
    raw["name"] = f"default_{rate_hz:g}hz"
    path = workdir / f"default_{rate_hz:g}hz.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def run(scenario: Path, n: int, mode: str, duration_s: float, out: Path) -> dict:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", UAVSWARM_PYTHON=sys.executable)
    env.pop("ROS_DOMAIN_ID", None)  # the launcher claims a free one
    name = f"{mode}_{n}"
    result = subprocess.run(["bash", str(SWARM_SH), "--scenario", str(scenario), "--aircraft", str(n), "--mode", mode,
                             "--duration", str(duration_s), "--out", str(out), "--name", name],
                            env=env, capture_output=True, text=True, timeout=1800)
    if result.returncode != 0:
        raise RuntimeError(f"{mode} N={n} failed:\n{result.stderr}\n{result.stdout}")
    stats = json.loads(subprocess.run([str(BIN / "uavswarm"), "stats", str(out / name), "--json"], check=True,
                                      capture_output=True, text=True).stdout)
    metadata_cpu = recorder_cpu(out / name)
    return {"stats": stats, "recorder_cpu_s": metadata_cpu}


def recorder_cpu(run_dir: Path) -> float | None:
    from uav_sim_node.recording import read_metadata

    value = read_metadata(run_dir).get("uavswarm.result", {}).get("recorder_cpu_s")
    return float(value) if value else None


def host_stalls(duration_s: float = 10.0, threshold_s: float = 0.005) -> dict:
    """How often this machine stops a sleeping process for longer than `threshold_s`: a 1 ms
    sleep loop on an otherwise idle machine. Virtual machines here stall for tens of ms about
    once a second, which bounds what any real-time figure below can show."""
    stalls = []
    end = time.monotonic() + duration_s
    while time.monotonic() < end:
        before = time.monotonic()
        time.sleep(0.001)
        over = time.monotonic() - before - 0.001
        if over > threshold_s:
            stalls.append(over)
    return {"probe_s": duration_s, "stalls_over_5ms": len(stalls), "stalls_per_s": len(stalls) / duration_s,
            "max_stall_ms": 1e3 * max(stalls, default=0.0), "stalled_share": sum(stalls) / duration_s}


def lockstep_point(n: int, out: Path, duration_s: float) -> dict:
    r = run(DEFAULT, n, "lockstep", duration_s, out)
    s = r["stats"]
    return {"aircraft": n, "steps": s["steps"], "wall_time_s": s["wall_time_s"], "steps_per_s": s["steps"] / s["wall_time_s"],
            "real_time_factor": s["real_time_factor"], "broadcasts": s["broadcasts_total"]}


def realtime_point(n: int, rate_hz: float, out: Path, duration_s: float, workdir: Path) -> dict:
    r = run(scenario_at_rate(rate_hz, workdir), n, "realtime", duration_s, out)
    s = r["stats"]
    per = s["aircraft"].values()
    cpu = sum(a["cpu_s"] or 0.0 for a in per) + (r["recorder_cpu_s"] or 0.0)
    cores = os.cpu_count() or 1
    return {"aircraft": n, "rate_hz": rate_hz, "duration_s": duration_s, "wall_time_s": s["wall_time_s"],
            "real_time_factor": s["real_time_factor"], "cpu_load_share_of_machine": cpu / s["wall_time_s"] / cores,
            "delivery_ratio": s["delivery_ratio"], "broadcasts_lost_to_recorder": sum(a["broadcasts_lost"] or 0 for a in per),
            "deadline_misses_total": sum(a["deadline_misses"] or 0 for a in per),
            "lateness_p50_ms_median": 1e3 * sorted(a["lateness_p50_s"] for a in per)[len(s["aircraft"]) // 2],
            "lateness_p99_ms_worst": 1e3 * max(a["lateness_p99_s"] for a in per),
            "lateness_max_ms_worst": 1e3 * max(a["max_lateness_s"] for a in per)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(REPO / "bench" / "results" / "lockstep.json"))
    parser.add_argument("--quick", action="store_true", help="shorter runs (2 s lockstep, 5 s real time)")
    args = parser.parse_args()
    lockstep_s, realtime_s = (2.0, 5.0) if args.quick else (10.0, 20.0)
    results = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "machine": {"cores": os.cpu_count(), "python": platform.python_version(),
                                                                        "platform": platform.platform()},
               "host": host_stalls(), "lockstep": [], "realtime": []}
    h = results["host"]
    print(f"host      {h['stalls_per_s']:.1f} stalls/s over 5 ms, max {h['max_stall_ms']:.0f} ms, "
          f"{100 * h['stalled_share']:.1f} % of the time stalled", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for n in (2, 4, 8, 16):
            point = lockstep_point(n, tmp / "runs", lockstep_s)
            print(f"lockstep  N={n:>2}: {point['steps_per_s']:7.1f} steps/s", flush=True)
            results["lockstep"].append(point)
        for n, rate in ((4, 50.0), (8, 50.0), (16, 50.0), (32, 20.0)):
            point = realtime_point(n, rate, tmp / "runs", realtime_s, tmp)
            print(f"realtime  N={n:>2} @ {rate:g} Hz: load {100 * point['cpu_load_share_of_machine']:5.1f} %, "
                  f"delivery {100 * point['delivery_ratio']:.3f} %, RTF {point['real_time_factor']:.3f}, "
                  f"lateness p99 {point['lateness_p99_ms_worst']:.1f} ms, misses {point['deadline_misses_total']}", flush=True)
            results["realtime"].append(point)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
