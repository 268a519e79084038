"""Benchmark (not a test): large real-time swarms against N, with simple discovery and with the
launcher's Fast DDS Discovery Server (`swarm.sh --discovery simple|server`).

    .venv/bin/python bench/scale.py [--quick] [--point DISCOVERY:N@RATE ...] [--out bench/results/scale.json]

Points (default): N = 16, 32, 64 at 50 Hz and N = 128 at 10 Hz, each with both discovery modes
(128: beyond one domain's 120 participants, which the launcher refuses), N = 119 at 10 Hz with the server,
on the default scenario (ring graph, two in-neighbours each), 20 s simulated (--quick: 5 s).
`--point server:64@50` measures one point; each point's result replaces the one of the same key in
the output file, so the points can be measured one at a time (the big ones hog both cores: run
one at a time with nothing else measuring, a few minutes apiece).

Per point: start-up time (from launching swarm.sh to the moment every aircraft was ready, which
is the recorder's start stamp less its fixed START_DELAY_S lead), with how far apart the launcher
started the aircraft processes (`stagger_s`: its `--stagger`, from UAVSWARM_STAGGER_S; default 0); the real-time measures of
bench/lockstep.py (`realtime_point`: CPU load of the aircraft and recorder as a share of the
machine, neighbour delivery ratio, deadline misses, lateness, and the CPU per aircraft-step of the
aircraft processes and of the recorder with the N that CPU allows at the point's rate on this
machine, `cpu_capacity`); deadline misses as a share of all aircraft-steps; the discovery
server's CPU time; and the host-stall probe and load average taken just before, so a figure is
read against its machine. A run that fails to start is recorded with
the number of aircraft that gave up discovering their peers. The launcher's foreign-node probe
is off (UAVSWARM_PROBE_S=0): each run claims a domain of its own, and the probe's fixed 3 s
would only pad the start-up time; the settle time is raised (UAVSWARM_SETTLE_S, see SETTLE_S).
"""
from __future__ import annotations

import argparse
import json
import os
import re
import sys
import tempfile
import time
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader

from provenance import scrubbed  # before lockstep, which takes bench/ off the path
from lockstep import REPO, host_stalls, realtime_point

DEFAULT_POINTS = ("simple:16@50", "server:16@50", "simple:32@50", "server:32@50", "simple:64@50", "server:64@50",
                  "simple:128@10", "server:128@10", "server:119@10")
START_DELAY_S = 0.5
"""The recorder's lead between every aircraft being ready and the start it announces
(uav_sim_node.nodes.recorder.START_DELAY_S; not imported, which would load rclpy here)."""
HOST_PROBE_S = 5.0
SETTLE_S = 120
"""How long the launcher lets the other aircraft finish once the first has: an overloaded run's
aircraft fall behind their schedule by different amounts, and the default 10 s would stop the
laggards (a failed run) instead of measuring how late they were."""
POINT = re.compile(r"^(simple|server):(\d+)@(\d+(?:\.\d+)?)$")


def parse_point(text: str) -> tuple[str, int, float]:
    match = POINT.match(text)
    if not match:
        raise argparse.ArgumentTypeError(f"point {text!r}: expected DISCOVERY:N@RATE, e.g. server:64@50")
    return match.group(1), int(match.group(2)), float(match.group(3))


def start_epoch_s(run_dir: Path) -> float:
    """The start every aircraft was given (the recorder's /swarm/start stamp), in epoch seconds."""
    mcap_file = next(run_dir.glob("*.mcap"))
    with open(mcap_file, "rb") as f:
        for _schema, _channel, message in make_reader(f).iter_messages(topics=["/swarm/start"]):
            return message.log_time * 1e-9
    raise RuntimeError(f"{run_dir}: no /swarm/start in the recording")


def stagger_s(run_dir: Path) -> float | None:
    """How far apart the launcher started the aircraft processes (its --stagger)."""
    log = run_dir / "logs" / "launcher.log"
    found = re.search(r"aircraft \(domain \d+\), started ([0-9.]+) s apart", log.read_text()) if log.exists() else None
    return float(found.group(1)) if found else None


def server_cpu_s(run_dir: Path) -> float | None:
    found = re.search(r"^discovery server \(pid \d+\) cpu_s=([0-9.]+)$", (run_dir / "logs" / "launcher.log").read_text(), re.M)
    return float(found.group(1)) if found else None


def last_log_lines(run_dir: Path) -> dict[str, str]:
    """Each process log's last line, for a run that failed: how each process ended."""
    return {log.stem: (log.read_text().strip().splitlines() or [""])[-1][-300:] for log in sorted((run_dir / "logs").glob("*.log"))}


def failure_facts(run_dir: Path, launched: float) -> dict:
    """What a failed run still tells: whether every aircraft got the start (and when), how many
    gave up discovering their peers or finished their steps, how each process's log ended."""
    logs = {log.stem: log.read_text() for log in (run_dir / "logs").glob("uav*.log")}
    facts = {"stagger_s": stagger_s(run_dir), "aircraft_gave_up_discovery": sum("peers not discovered" in text for text in logs.values()),
             "aircraft_finished": sum("finished:" in text for text in logs.values()),
             "process_logs_ended": last_log_lines(run_dir)}
    try:
        facts.update(started=True, startup_s=start_epoch_s(run_dir) - START_DELAY_S - launched)
    except (StopIteration, RuntimeError, McapError):  # no recording, no start in it, or a recording cut short
        pass
    return facts


def measure(discovery: str, n: int, rate_hz: float, duration_s: float, workdir: Path) -> dict:
    """One point, what the launcher and the processes said written with <scratch> for `workdir`."""
    return json.loads(scrubbed(json.dumps(measured_point(discovery, n, rate_hz, duration_s, workdir)), workdir))


def measured_point(discovery: str, n: int, rate_hz: float, duration_s: float, workdir: Path) -> dict:
    os.environ.update(UAVSWARM_DISCOVERY=discovery, UAVSWARM_PROBE_S="0", UAVSWARM_SETTLE_S=str(SETTLE_S))  # the launcher's defaults
    out = workdir / f"runs_{discovery}_{n}_{rate_hz:g}hz"
    run_dir = out / f"realtime_{n}_0"  # the one run `realtime_point` makes there (lockstep.run's naming)
    point = {"discovery": discovery, "aircraft": n, "rate_hz": rate_hz, "duration_s": duration_s,
             "measured_at": time.strftime("%Y-%m-%d %H:%M:%S"), "load_average_1min_before": os.getloadavg()[0],
             "host": host_stalls(HOST_PROBE_S)}
    launched = time.time()
    try:
        point.update(realtime_point(n, rate_hz, out, duration_s, workdir))
    except RuntimeError as err:
        said = [line for line in str(err).splitlines() if line.startswith("swarm.sh:")]
        point.update(started=False, failed=True, launcher_said=[line for line in said if " exited with status " not in line][:4],
                     processes_failed=sum(" exited with status " in line for line in said))
        if run_dir.exists():
            point.update(failure_facts(run_dir, launched))
        return point
    steps = round(duration_s * rate_hz) + 1
    server_cpu = server_cpu_s(run_dir)
    point.update(started=True, failed=False, startup_s=start_epoch_s(run_dir) - START_DELAY_S - launched,
                 deadline_miss_share=point["deadline_misses_total"] / (n * steps),
                 stagger_s=stagger_s(run_dir), discovery_server_cpu_s=server_cpu,
                 discovery_server_load_share_of_machine=None if server_cpu is None else server_cpu / point["wall_time_s"] / (os.cpu_count() or 1))
    return point


def describe(p: dict) -> str:
    head = f"{p['discovery']:>6}  N={p['aircraft']:>3} @ {p['rate_hz']:g} Hz:"
    if p["failed"]:
        started = f"started after {p['startup_s']:.1f} s" if p.get("started") else "did not start"
        return (f"{head} failed: {started}, {p.get('aircraft_gave_up_discovery')} aircraft gave up discovery, "
                f"{p.get('aircraft_finished')} finished; {' / '.join(p['launcher_said'])}")
    return (f"{head} start-up {p['startup_s']:5.1f} s ({p['stagger_s']:g} s apart), load {100 * p['cpu_load_share_of_machine']:5.1f} %, "
            f"RTF {p['real_time_factor']:.3f}, misses {100 * p['deadline_miss_share']:.2f} %, "
            f"delivery {100 * p['delivery_ratio']:.2f} %, lateness p99 {p['lateness_p99_ms_worst']:.0f} ms, "
            f"CPU {p['aircraft_cpu_ms_per_aircraft_step']:.2f} + {p['recorder_cpu_ms_per_aircraft_step']:.2f} ms per aircraft-step "
            f"(CPU bound N = {p['cpu_bound_aircraft_at_rate']:.0f} at {p['rate_hz']:g} Hz) "
            f"(host: {p['host']['stalls_per_s']:.1f} stalls/s, load avg {p['load_average_1min_before']:.1f})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(REPO / "bench" / "results" / "scale.json"))
    parser.add_argument("--quick", action="store_true", help="5 s runs instead of 20 s")
    parser.add_argument("--point", action="append", type=parse_point, help="DISCOVERY:N@RATE (repeat); default: all points")
    args = parser.parse_args()
    duration_s = 5.0 if args.quick else 20.0
    out = Path(args.out)
    results = json.loads(out.read_text()) if out.exists() else {"machine": {"cores": os.cpu_count()}, "points": []}
    with tempfile.TemporaryDirectory() as tmp:
        for discovery, n, rate_hz in args.point or [parse_point(p) for p in DEFAULT_POINTS]:
            point = measure(discovery, n, rate_hz, duration_s, Path(tmp))
            print(describe(point), flush=True)
            key = (discovery, n, rate_hz)
            results["points"] = [p for p in results["points"] if (p["discovery"], p["aircraft"], p["rate_hz"]) != key] + [point]
            results["points"].sort(key=lambda p: (p["rate_hz"] < 50, p["aircraft"], p["discovery"]))
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps(results, indent=2))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
