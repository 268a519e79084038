"""Benchmark (not a test): lockstep steps per second against N, read against the bare rclpy
ceiling measured in the same run, and real-time load, delivery and timer jitter against N, all
through the real launcher (N aircraft processes over DDS).

    .venv/bin/python bench/lockstep.py [--quick] [--sections lockstep,realtime] [--aircraft 2,4,8,16]
                                       [--repeats R] [--profile N] [--out bench/results/lockstep.json]

Lockstep: N = 2, 4, 8, 16 on the default scenario, 10 s simulated (500 steps at 50 Hz). Each
point is measured back to back, R times in alternating order (the medians are reported): our run
through `swarm.sh`, and the bare ceiling of `bench/bare_lockstep.py` (N processes and a clock
doing only the tick/ack round trip, same QoS, executor, message types and step count): ticks
and acks only, with all-to-all Odometry exchange, with the exchange on the scenario's own graph
(a ring of 2 in-neighbours), and that with the rest of a run's messages and a recorder
(`--mirror`: what is left between it and ours is the Python of the step). Steps/s is steps / the clock's wall time from tick 0 to the
last acknowledgement in all of them (ours from the clock's log line; the recording's first-to-last
message figure is kept beside it). Each point carries its own 3 s host-stall probe and date, so
a point re-measured alone (--aircraft N) replaces only itself in the results file; a section
not run (--sections) is kept from the file. --profile N: one more lockstep run of N aircraft
with uav1 under cProfile, its top functions by own time written to the results.
Real time: N = 4, 8, 16 at 50 Hz and N = 32 at 20 Hz, 20 s each: CPU load of all aircraft
and the recorder (share of the machine's cores; per aircraft-step, with the N it allows at the
rate, `cpu_capacity`), neighbour delivery ratio (broadcasts received
over broadcasts sent to in-neighbours, from the nodes' counters), timer lateness p50/p99/max and
deadline misses per aircraft. Every run keeps discovery on localhost and gets its own domain.
First, a probe measures how often the host itself stalls an idle process (see `host_stalls`).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import pstats
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

sys.path.remove(str(Path(__file__).resolve().parent))  # bench/planner.py would shadow the planner package

from uav_sim_node.scenario import load  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SWARM_SH = REPO / "ros_ws" / "launch" / "swarm.sh"
DEFAULT = REPO / "ros_ws" / "config" / "default.yaml"
BARE = REPO / "bench" / "bare_lockstep.py"
BIN = Path(sys.executable).parent
CLOCK_LINE = re.compile(r"(\d+) steps in ([0-9.]+) s")


def scenario_at_rate(rate_hz: float, workdir: Path) -> Path:
    raw = yaml.safe_load(DEFAULT.read_text())
    raw["step_s"] = 1.0 / rate_hz
    raw["name"] = f"default_{rate_hz:g}hz"
    path = workdir / f"default_{rate_hz:g}hz.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def launch(command: list[str], env: dict, timeout_s: float, grace_s: float = 30.0) -> subprocess.CompletedProcess:
    """Run the launcher in a process group of its own. On a timeout or a Ctrl-C of the benchmark it
    is interrupted as a user would (SIGINT: it stops its processes by PID and removes their
    shared-memory files), and after `grace_s` the whole group is killed, so that no aircraft
    process outlives the benchmark (subprocess.run's timeout would kill the launcher alone)."""
    launcher = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        stdout, stderr = launcher.communicate(timeout=timeout_s)
    except BaseException:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(launcher.pid, signal.SIGINT)
        with contextlib.suppress(subprocess.TimeoutExpired):
            launcher.communicate(timeout=grace_s)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(launcher.pid, signal.SIGKILL)
        launcher.communicate()
        raise
    return subprocess.CompletedProcess(command, launcher.returncode, stdout, stderr)


def run(scenario: Path, n: int, mode: str, duration_s: float, out: Path, python: str = sys.executable) -> dict:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", UAVSWARM_PYTHON=python)
    env.pop("ROS_DOMAIN_ID", None)  # the launcher claims a free one
    name = f"{mode}_{n}_{len(list(out.glob(f'{mode}_{n}_*'))) if out.exists() else 0}"
    result = launch(["bash", str(SWARM_SH), "--scenario", str(scenario), "--aircraft", str(n), "--mode", mode,
                     "--duration", str(duration_s), "--out", str(out), "--name", name], env, timeout_s=1800)
    if result.returncode != 0:
        logs = "".join(f"--- {log.name} (last lines)\n" + "\n".join(log.read_text().splitlines()[-5:]) + "\n"
                       for log in sorted((out / name / "logs").glob("*.log"))[:4])
        raise RuntimeError(f"{mode} N={n} failed:\n{result.stderr}\n{logs}")
    stats = json.loads(subprocess.run([str(BIN / "uavswarm"), "stats", str(out / name), "--json"], check=True,
                                      capture_output=True, text=True).stdout)
    metadata_cpu = recorder_cpu(out / name)
    return {"stats": stats, "recorder_cpu_s": metadata_cpu, "run_dir": out / name}


def clock_steps_per_s(run_dir: Path) -> float:
    """The lockstep clock's own figure: steps / wall time from tick 0 to the last acknowledgement."""
    match = CLOCK_LINE.search((run_dir / "logs" / "clock.log").read_text())
    if match is None:
        raise RuntimeError(f"{run_dir}: no 'N steps in S s' line in logs/clock.log")
    return int(match[1]) / float(match[2])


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


def ring_in_degree(n: int) -> int:
    """The default scenario's in-neighbours per aircraft at N (its graph is a ring)."""
    in_edges = load(DEFAULT, n).communication.in_edges
    degrees = {len(edges) for edges in in_edges.values()}
    if len(degrees) != 1:
        raise RuntimeError(f"{DEFAULT}: in-degrees {sorted(degrees)} at N={n}: expected one ring in-degree")
    return degrees.pop()


def bare(n: int, steps: int, in_neighbours: int, mirror: bool = False) -> float:
    out = subprocess.run([sys.executable, str(BARE), "--aircraft", str(n), "--steps", str(steps), "--in-neighbours",
                          str(in_neighbours), *(["--mirror"] if mirror else []), "--json"], check=True, capture_output=True, text=True,
                         timeout=600).stdout
    return json.loads(out.strip().splitlines()[-1])["steps_per_s"]


def ours(n: int, out: Path, duration_s: float) -> dict:
    """One lockstep run; a failed one is reported and run once more (a run that fails to start
    on a loaded host says nothing about its speed; the error is kept in `retried_after`)."""
    try:
        r = run(DEFAULT, n, "lockstep", duration_s, out)
    except RuntimeError as err:
        print(f"  lockstep N={n} failed, once more: {str(err).splitlines()[1]}", flush=True)
        return {**result_of(run(DEFAULT, n, "lockstep", duration_s, out)), "retried_after": str(err)[-2000:]}
    return result_of(r)


def result_of(r: dict) -> dict:
    s = r["stats"]
    return {"steps_per_s": clock_steps_per_s(r["run_dir"]), "recorded_steps_per_s": s["steps"] / s["wall_time_s"],
            "steps": s["steps"], "broadcasts": s["broadcasts_total"], "recorder_cpu_s": r["recorder_cpu_s"]}


def lockstep_point(n: int, out: Path, duration_s: float, repeats: int) -> dict:
    """Ours and the four bare ceilings, R times in alternating order, back to back."""
    steps = load(DEFAULT, n, duration_s).final_step
    ring = ring_in_degree(n)
    measures = {"ours": lambda: ours(n, out, duration_s), "bare_ticks": lambda: bare(n, steps, 0),
                "bare_exchange_all": lambda: bare(n, steps, n - 1), "bare_exchange_ring": lambda: bare(n, steps, ring),
                "bare_mirror": lambda: bare(n, steps, ring, mirror=True)}
    host = host_stalls(3.0)
    samples: dict[str, list] = {key: [] for key in measures}
    for r in range(repeats):
        for key in (list(measures) if r % 2 == 0 else list(measures)[::-1]):
            samples[key].append(measures[key]())
    runs = samples.pop("ours")
    ours_sps = statistics.median(o["steps_per_s"] for o in runs)
    ceilings = {key: statistics.median(v) for key, v in samples.items()}
    return {"aircraft": n, "date": time.strftime("%Y-%m-%d %H:%M:%S"), "host": host, "steps": steps, "repeats": repeats,
            "ring_in_neighbours": ring, "steps_per_s": ours_sps,
            "recorded_steps_per_s": statistics.median(o["recorded_steps_per_s"] for o in runs),
            "real_time_factor": ours_sps * duration_s / steps, "broadcasts": runs[0]["broadcasts"],
            "samples": {"ours": [o["steps_per_s"] for o in runs], **samples},
            "recorder_cpu_s": [o["recorder_cpu_s"] for o in runs],
            "failed_runs_retried": [o["retried_after"] for o in runs if "retried_after" in o],
            "ceiling_steps_per_s": ceilings,
            "fraction_of_ceiling": {key: ours_sps / value for key, value in ceilings.items()}}


SPIN_ONCE, PUBLISH = "<built-in method rclpy._rclpy_pybind11.spin_once>", "<built-in method rclpy._rclpy_pybind11.publish>"
PROFILED = {"try_step (release, step, publishing, ack)": ("aircraft.py", "try_step", "cumulative"),
            "  of which OnboardStack.step": ("onboard.py", "step", "cumulative"),
            "  of which rclpy publish": ("~", PUBLISH, "cumulative"),
            "tick callbacks (incl. the steps they release)": ("aircraft.py", "on_tick", "cumulative"),
            "broadcast callbacks (incl. the steps they release)": ("aircraft.py", "on_broadcast", "cumulative"),
            "executor itself (spin_once outside callbacks)": ("~", SPIN_ONCE, "own")}
"""What the profile of one aircraft is split into: (file, function, cumulative or own CPU)."""


def cpu_capacity(aircraft_cpu_s: float, recorder_cpu_s: float, aircraft_steps: int, rate_hz: float, cores: int) -> dict:
    """CPU per aircraft-step (ms) of the aircraft processes (step, publishing, receiving, DDS
    threads) and of the recorder, and the largest N whose CPU demand at `rate_hz` fits the
    machine's cores: cores / (rate · (aircraft + recorder CPU per aircraft-step)). The estimate
    is linear in N, as the measured cost per aircraft-step is about constant in N (a ring graph:
    every aircraft hears two neighbours whatever N); a run near the bound misses deadlines
    already, since the processes' work comes in bursts at the same instants."""
    per_step_s = (aircraft_cpu_s + recorder_cpu_s) / aircraft_steps
    return {"aircraft_cpu_ms_per_aircraft_step": 1e3 * aircraft_cpu_s / aircraft_steps,
            "recorder_cpu_ms_per_aircraft_step": 1e3 * recorder_cpu_s / aircraft_steps,
            "cpu_bound_aircraft_at_rate": cores / (rate_hz * per_step_s)}


def realtime_point(n: int, rate_hz: float, out: Path, duration_s: float, workdir: Path) -> dict:
    r = run(scenario_at_rate(rate_hz, workdir), n, "realtime", duration_s, out)
    s = r["stats"]
    per = s["aircraft"].values()
    aircraft_cpu = sum(a["cpu_s"] or 0.0 for a in per)
    cpu = aircraft_cpu + (r["recorder_cpu_s"] or 0.0)
    cores = os.cpu_count() or 1
    return {"aircraft": n, "rate_hz": rate_hz, "duration_s": duration_s, "wall_time_s": s["wall_time_s"],
            "real_time_factor": s["real_time_factor"], "cpu_load_share_of_machine": cpu / s["wall_time_s"] / cores,
            **cpu_capacity(aircraft_cpu, r["recorder_cpu_s"] or 0.0, n * (s["steps"] + 1), rate_hz, cores),
            "delivery_ratio": s["delivery_ratio"], "broadcasts_lost_to_recorder": sum(a["broadcasts_lost"] or 0 for a in per),
            "deadline_misses_total": sum(a["deadline_misses"] or 0 for a in per),
            "lateness_p50_ms_median": 1e3 * sorted(a["lateness_p50_s"] for a in per)[len(s["aircraft"]) // 2],
            "lateness_p99_ms_worst": 1e3 * max(a["lateness_p99_s"] for a in per),
            "lateness_max_ms_worst": 1e3 * max(a["max_lateness_s"] for a in per)}


def profile_aircraft(n: int, out: Path, duration_s: float, workdir: Path, top: int = 25) -> dict:
    """One lockstep run with uav1's process under cProfile on its main thread's CPU time
    (`time.thread_time`: waiting is not counted, nor Fast DDS's own threads, whose CPU is the
    process's minus the main thread's), through a wrapper given to the launcher as its Python:
    uav1's CPU split (PROFILED) per step and its top functions by own CPU time. Start-up (imports,
    discovery) is in the totals only. The profiler slows the Python code, so read shares."""
    stats_file, cpu_file = workdir / "uav1.prof", workdir / "uav1.cpu.json"
    wrapper = workdir / "python-profiling-uav1"
    profiler = ("import cProfile, json, runpy, sys, time; p = cProfile.Profile(time.thread_time); sys.argv = sys.argv[2:]; p.enable()\n"
                "try: runpy.run_module(sys.argv[0], run_name='__main__', alter_sys=True)\n"
                f"finally: p.disable(); p.dump_stats({str(stats_file)!r}); open({str(cpu_file)!r}, 'w').write(json.dumps("
                "{'process_s': time.process_time(), 'main_thread_s': time.thread_time()}))")
    wrapper.write_text(f"""#!/bin/bash
case " $* " in
  *" -m uav_sim_node.nodes.aircraft "*" --id uav1 "*) exec "{sys.executable}" -c "{profiler}" "$@" ;;
esac
exec "{sys.executable}" "$@"
""")
    wrapper.chmod(0o755)
    r = run(DEFAULT, n, "lockstep", duration_s, out, python=str(wrapper))
    stats = pstats.Stats(str(stats_file))
    cumulative = {key: sum(ct if which == "cumulative" else tt for (f, _line, name), (_cc, _nc, tt, ct, _callers) in stats.stats.items()
                           if name == function and (f == "~" if module == "~" else f.endswith(f"/{module}")))
                  for key, (module, function, which) in PROFILED.items()}
    cpu = json.loads(cpu_file.read_text())
    rows = sorted(stats.stats.items(), key=lambda item: item[1][2], reverse=True)[:top]
    steps = load(DEFAULT, n, duration_s).final_step
    try_step = next(key for key in stats.stats if key[0].endswith("/aircraft.py") and key[2] == "try_step")
    callees = sorted(((key, callers[try_step][3]) for key, (_cc, _nc, _tt, _ct, callers) in stats.stats.items() if try_step in callers),
                     key=lambda item: item[1], reverse=True)
    return {"aircraft": n, "steps": steps, "steps_per_s_under_profile": clock_steps_per_s(r["run_dir"]),
            "cpu_total_s": stats.total_tt, "process_cpu_s": cpu["process_s"], "dds_threads_cpu_s": cpu["process_s"] - cpu["main_thread_s"],
            "cpu_s": cumulative, "cpu_per_step_ms": {k: 1e3 * v / steps for k, v in cumulative.items()},
            "try_step_callees_ms_per_step": {f"{Path(f).name}:{line}({name})": 1e3 * ct / steps for (f, line, name), ct in callees},
            "top_by_own_cpu": [{"function": f"{Path(f).name}:{line}({name})", "calls": nc, "own_s": tt, "cumulative_s": ct}
                               for (f, line, name), (_cc, nc, tt, ct, _callers) in rows]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(REPO / "bench" / "results" / "lockstep.json"))
    parser.add_argument("--quick", action="store_true", help="shorter runs (2 s lockstep, 5 s real time)")
    parser.add_argument("--sections", default="lockstep,realtime", help="which to measure (the others are kept from --out)")
    parser.add_argument("--aircraft", default="2,4,8,16", help="lockstep N values")
    parser.add_argument("--repeats", type=int, default=2, help="lockstep: measurements of each kind per point")
    parser.add_argument("--profile", type=int, default=0, help="lockstep: also profile uav1 in a run of this N (0: no)")
    args = parser.parse_args()
    sections = set(args.sections.split(","))
    lockstep_s, realtime_s = (2.0, 5.0) if args.quick else (10.0, 20.0)
    previous = json.loads(Path(args.out).read_text()) if Path(args.out).exists() else {}
    results = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "machine": {"cores": os.cpu_count(), "python": platform.python_version(),
                                                                        "platform": platform.platform()},
               "lockstep": [p for p in previous.get("lockstep", []) if "bare_mirror" in p.get("ceiling_steps_per_s", {})],
               "realtime": [] if "realtime" in sections else previous.get("realtime", []),
               "realtime_host": previous.get("realtime_host", previous.get("host")) if "realtime" not in sections else None,
               "realtime_date": previous.get("realtime_date", previous.get("date")) if "realtime" not in sections else time.strftime("%Y-%m-%d %H:%M:%S"),
               "lockstep_profile": previous.get("lockstep_profile")}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if "lockstep" in sections:
            lockstep_section(results, [int(n) for n in args.aircraft.split(",")], tmp, lockstep_s, args.repeats)
            if args.profile:
                results["lockstep_profile"] = profile_aircraft(args.profile, tmp / "runs", lockstep_s, tmp)
                print_profile(results["lockstep_profile"])
        if "realtime" in sections:
            results["realtime_host"] = h = host_stalls()
            print(f"host      {h['stalls_per_s']:.1f} stalls/s over 5 ms, max {h['max_stall_ms']:.0f} ms, "
                  f"{100 * h['stalled_share']:.1f} % of the time stalled", flush=True)
            realtime_section(results, tmp, realtime_s)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=2))
    print(f"wrote {args.out}")
    return 0


AIMS = {"fraction_of_all_to_all_ceiling": 0.5, "steps_per_s": {4: 300.0, 16: 60.0}}


def lockstep_section(results: dict, ns: list[int], tmp: Path, lockstep_s: float, repeats: int) -> None:
    points = {p["aircraft"]: p for p in results["lockstep"]}
    print(f"lockstep (steps/s, median of {repeats})      ours | bare: ticks  all-to-all  ring  mirror | "
          "ours/ceiling: all-to-all  ring  mirror  ticks", flush=True)
    for n in ns:
        p = points[n] = lockstep_point(n, tmp / "runs", lockstep_s, repeats)
        c, f = p["ceiling_steps_per_s"], p["fraction_of_ceiling"]
        print(f"  N={n:>2} (host {p['host']['stalls_per_s']:.1f} stalls/s)  {p['steps_per_s']:7.1f} | {c['bare_ticks']:7.1f} "
              f"{c['bare_exchange_all']:9.1f} {c['bare_exchange_ring']:7.1f} {c['bare_mirror']:7.1f} | {100 * f['bare_exchange_all']:8.0f} % "
              f"{100 * f['bare_exchange_ring']:6.0f} % {100 * f['bare_mirror']:6.0f} % {100 * f['bare_ticks']:5.0f} %", flush=True)
    results["lockstep"] = [points[n] for n in sorted(points)]
    results["lockstep_aims"] = AIMS | {"met": {str(n): {"fraction": points[n]["fraction_of_ceiling"]["bare_exchange_all"] >= 0.5,
                                                        "steps_per_s": points[n]["steps_per_s"] >= AIMS["steps_per_s"][n]}
                                               for n in AIMS["steps_per_s"] if n in points}}


def print_profile(profile: dict) -> None:
    print(f"uav1 under cProfile (CPU time) in a lockstep run of N={profile['aircraft']} "
          f"({profile['steps_per_s_under_profile']:.1f} steps/s under the profiler), {profile['process_cpu_s']:.2f} s CPU in all, "
          f"{profile['dds_threads_cpu_s']:.2f} s of it in threads other than the main one:")
    for key, ms in profile["cpu_per_step_ms"].items():
        print(f"  {ms:6.3f} ms per step  {key}")
    print("  try_step's callees:")
    for function, ms in profile["try_step_callees_ms_per_step"].items():
        print(f"  {ms:6.3f} ms per step  {function}")
    print("  top by own CPU time:")
    for row in profile["top_by_own_cpu"][:15]:
        print(f"  {row['own_s']:7.3f} s own {row['cumulative_s']:7.3f} s cum {row['calls']:>8}  {row['function']}")


def realtime_section(results: dict, tmp: Path, realtime_s: float) -> None:
    for n, rate in ((4, 50.0), (8, 50.0), (16, 50.0), (32, 20.0)):
        point = realtime_point(n, rate, tmp / "runs", realtime_s, tmp)
        print(f"realtime  N={n:>2} @ {rate:g} Hz: load {100 * point['cpu_load_share_of_machine']:5.1f} %, "
              f"delivery {100 * point['delivery_ratio']:.3f} %, RTF {point['real_time_factor']:.3f}, "
              f"lateness p99 {point['lateness_p99_ms_worst']:.1f} ms, misses {point['deadline_misses_total']}", flush=True)
        results["realtime"].append(point)


if __name__ == "__main__":
    sys.exit(main())
