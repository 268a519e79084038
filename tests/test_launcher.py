"""The launcher's promises: invalid input starts nothing, Ctrl-C leaves nothing behind and a
readable recording, real-time mode reports its timing."""
from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from conftest import BIN, DEFAULT_SCENARIO, SWARM_SH, descendants, only_run_dir, run_swarm
from waiting import wait_until
from uav_sim_node.recording import read_metadata

pytestmark = [pytest.mark.dds, pytest.mark.wall_clock]
DELIVERY_ALLOWANCE_S = 0.25
"""How much later than the aircraft publishes its first and last state the recorder may hear them
(shared-memory delivery is ~0.3 ms; this is for a loaded machine)."""


def node_role(pid: int) -> str | None:
    """'aircraft', 'clock' or 'recorder' for a uavswarm process, else None."""
    try:
        words = open(f"/proc/{pid}/cmdline").read().split("\0")
    except OSError:
        return None
    module = next((w for w in words if w.startswith("uav_sim_node.nodes.")), "")
    role = module.rsplit(".", 1)[-1]
    return role if role in ("aircraft", "clock", "recorder") else None


def test_invalid_scenario_starts_nothing(tmp_path, processes, dds_env):
    bad = tmp_path / "bad.yaml"
    bad.write_text(DEFAULT_SCENARIO.read_text().replace("mass_kg: 203.0", "mass_kg: -203.0"))
    out = tmp_path / "runs"
    result = run_swarm(processes, dds_env, out, "--scenario", bad)
    assert result.returncode == 2
    assert "aircraft[1].mass_kg" in result.stderr and "expected" in result.stderr
    assert not out.exists(), "no run directory may be created for an invalid scenario"


@pytest.mark.parametrize(("mode", "fits"), [("lockstep", 118), ("realtime", 119)])
def test_a_swarm_beyond_one_domains_participants_starts_nothing(tmp_path, processes, dds_env, mode, fits):
    """120 DDS participants per domain and host (ROS 2's port mapping): the aircraft plus the
    recorder (and in lockstep the clock) must fit, or the launcher refuses before it starts anything."""
    out = tmp_path / "runs"
    result = run_swarm(processes, dds_env, out, "--scenario", DEFAULT_SCENARIO, "--mode", mode, "--aircraft", str(fits + 1))
    assert result.returncode == 2, result.stderr
    assert "at most 120" in result.stderr and f"fly at most {fits} aircraft" in result.stderr, result.stderr
    assert not out.exists()


@pytest.mark.parametrize("stagger", ["soon", "-1", "0.5.1"])
def test_a_stagger_that_is_no_duration_starts_nothing(tmp_path, processes, dds_env, stagger):
    out = tmp_path / "runs"
    result = run_swarm(processes, dds_env, out, "--scenario", DEFAULT_SCENARIO, "--stagger", stagger)
    assert result.returncode == 2 and f"--stagger '{stagger}': expected a duration in seconds" in result.stderr, result.stderr
    assert not out.exists()


def test_validate_command_exit_codes(tmp_path):
    ok = subprocess.run([BIN / "uavswarm", "validate", DEFAULT_SCENARIO], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text(DEFAULT_SCENARIO.read_text().replace("step_s: 0.02", "step_s: fast"))
    result = subprocess.run([BIN / "uavswarm", "validate", bad], capture_output=True, text=True)
    assert result.returncode == 2
    assert "step_s = 'fast': expected a number" in result.stderr


def test_ctrl_c_stops_every_process_and_leaves_a_readable_recording(tmp_path, processes, dds_env):
    from rosbags.highlevel import AnyReader

    out = tmp_path / "runs"
    launcher = processes.start(["bash", SWARM_SH, "--scenario", DEFAULT_SCENARIO, "--duration", "600", "--out", out],
                               env=dds_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # let the run get going: discovery, then steps, until the recorder has closed chunks on disk
    wait_until(lambda: sum(p.stat().st_size for p in out.glob("*/*.mcap")) >= 300_000, 180, "300 kB of recording on disk",
               seen=lambda: [(p.name, p.stat().st_size) for p in out.glob("*/*")])
    children = descendants(launcher.pid)
    roles = sorted(role for pid in children if (role := node_role(pid)))
    assert roles == ["aircraft"] * 4 + ["clock", "recorder"], roles
    os.kill(launcher.pid, signal.SIGINT)
    stdout, stderr = launcher.communicate(timeout=60)
    assert launcher.returncode == 130, stderr
    still_alive = [pid for pid in children if os.path.exists(f"/proc/{pid}") and "zombie" not in open(f"/proc/{pid}/status").read()]
    assert not still_alive, f"processes left behind: {still_alive}"
    run_dir = only_run_dir(out)
    result = read_metadata(run_dir)["uavswarm.result"]
    assert result["interrupted"] == "true" and result["end"] == "signal SIGINT", result
    with AnyReader([run_dir]) as reader:
        states = sum(1 for c, _t, _raw in reader.messages() if c.topic == "/uav1/state")
    assert states > 10, "the recording keeps what was recorded before the interrupt"
    assert "recording:" in stdout


def process_start_s(pid: int) -> float:
    """When `pid` started, in seconds since boot (/proc/PID/stat field 22, clock ticks)."""
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return int(fields[19]) / os.sysconf("SC_CLK_TCK")


def aircraft_start_times(launcher_pid: int, seen: dict) -> None:
    """Add the start time of every aircraft process below the launcher not seen yet, by PID."""
    for pid in descendants(launcher_pid):
        if node_role(pid) == "aircraft" and pid not in seen:
            try:
                seen[pid] = process_start_s(pid)
            except OSError:
                pass


def test_stagger_starts_the_aircraft_that_far_apart_and_ctrl_c_during_it_starts_no_more(tmp_path, processes, dds_env):
    """--stagger S: aircraft process k+1 starts S after aircraft k (kernel start times, 10 ms
    ticks), and the run completes; a Ctrl-C while they are being started leaves the rest unstarted."""
    stagger_s = 1.5
    out = tmp_path / "runs"
    launcher = processes.start(["bash", SWARM_SH, "--scenario", DEFAULT_SCENARIO, "--aircraft", "3", "--duration", "2",
                                "--stagger", str(stagger_s), "--out", out], env=dds_env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    seen: dict[int, float] = {}
    while launcher.poll() is None:
        aircraft_start_times(launcher.pid, seen)
        time.sleep(0.05)
    assert launcher.returncode == 0, launcher.stderr.read()
    starts = sorted(seen.values())
    assert len(starts) == 3, seen
    assert all(later - earlier >= stagger_s - 0.02 for earlier, later in zip(starts, starts[1:])), starts
    assert "uav3" in launcher.stdout.read()

    interrupted = processes.start(["bash", SWARM_SH, "--scenario", DEFAULT_SCENARIO, "--aircraft", "4", "--duration", "600",
                                   "--stagger", "4", "--out", tmp_path / "interrupted"], env=dds_env,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen.clear()
    wait_until(lambda: aircraft_start_times(interrupted.pid, seen) or seen, 60, "the first aircraft process to start")
    os.kill(interrupted.pid, signal.SIGINT)
    _, stderr = interrupted.communicate(timeout=60)
    assert interrupted.returncode == 130, stderr
    # the launcher creates each aircraft's log as it forks it: what exists after its exit was started
    started = sorted(p.name for p in (tmp_path / "interrupted").glob("*/logs/uav*.log"))
    assert started == ["uav1.log"], f"aircraft started after the Ctrl-C: {started}"


def test_realtime_run_reports_real_time_factor_and_deadline_misses(tmp_path, processes, dds_env):
    """What real-time mode promises, on an idle or a busy machine: every step is taken (the schedule
    is absolute: a late step is still taken), every broadcast reaches the recorder and the
    neighbours (reliable, and the recorder waits for the last states), the counts of deadline
    misses agree with the lateness the aircraft report, and the run lasts its duration give or take
    the latest step's lateness (the real-time factor is 1 by construction)."""
    out = tmp_path / "runs"
    duration_s = 4.0
    result = run_swarm(processes, dds_env, out, "--scenario", DEFAULT_SCENARIO, "--mode", "realtime", "--duration", str(duration_s))
    assert result.returncode == 0, result.stderr + result.stdout
    stats = json.loads(subprocess.run([BIN / "uavswarm", "stats", only_run_dir(out), "--json"], check=True,
                                      capture_output=True, text=True).stdout)
    assert stats["mode"] == "realtime"
    step_s = stats["duration_s"] / stats["steps"]
    steps = stats["steps"]
    for aircraft, s in stats["aircraft"].items():
        assert s["states"] == steps + 1 and s["broadcasts_sent"] == steps, aircraft
        assert s["broadcasts_lost"] == 0, aircraft
        misses = s["deadline_misses"]
        assert isinstance(misses, int), aircraft
        # a miss is a step more than one period late: there is one exactly when the latest step was
        assert (misses > 0) == (s["max_lateness_s"] > step_s), (aircraft, s)
        if s["lateness_p50_s"] > step_s:
            assert misses >= (steps + 1) // 2, (aircraft, s)
        if s["lateness_p99_s"] <= step_s:
            assert misses <= math.ceil(0.01 * (steps + 1)) + 1, (aircraft, s)
    latest = max(s["max_lateness_s"] for s in stats["aircraft"].values())
    assert abs(stats["wall_time_s"] - duration_s) <= latest + DELIVERY_ALLOWANCE_S, (stats["wall_time_s"], latest)
    assert stats["delivery_ratio"] == 1.0
    assert "misses" in result.stdout


HUNG_AFTER_COMPLETING = r"""
import runpy, sys, time
from contextlib import nullcontext
import rclpy.node
from uav_sim_node.nodes import runtime
runtime.teardown_watchdog = lambda session: nullcontext()  # a hang beyond the watchdog's reach
rclpy.node.Node.destroy_node = lambda self: time.sleep(120)
sys.argv = ["uav_sim_node.nodes.aircraft", *sys.argv[1:]]
runpy.run_module("uav_sim_node.nodes.aircraft", run_name="__main__", alter_sys=True)
"""


def test_a_process_that_hangs_after_completing_its_run_does_not_fail_it(tmp_path, processes, dds_env):
    """uav2 completes its run, says so, then hangs in its teardown for good: once the others have
    ended the launcher stops it without waiting for the settle time (two minutes here, so a wait for
    it would show), says why, and the run succeeds with everything recorded; also with the ROS log
    level at warn, which silences the processes' info lines."""
    hanging = tmp_path / "hung_after_completing.py"
    hanging.write_text(HUNG_AFTER_COMPLETING)
    wrapper = tmp_path / "python"
    wrapper.write_text(f"""#!/bin/bash
case " $* " in
  *" -m uav_sim_node.nodes.aircraft "*" --id uav2 "*) shift 2; exec "{sys.executable}" "{hanging}" "$@" ;;
esac
exec "{sys.executable}" "$@"
""")
    wrapper.chmod(0o755)
    out = tmp_path / "runs"
    settle_s = 120
    started = time.monotonic()
    result = run_swarm(processes, dict(dds_env, UAVSWARM_PYTHON=str(wrapper)), out, "--scenario", DEFAULT_SCENARIO,
                       "--duration", "2", "--settle", str(settle_s), "--ros-args", "--log-level", "warn", "--")
    assert result.returncode == 0, result.stderr
    assert time.monotonic() - started < settle_s, "the launcher waited out the settle time for a completed process"
    assert re.search(r"uav2 \(pid \d+\) had completed its run but hung in its teardown: killed", result.stderr), result.stderr
    stats = json.loads(subprocess.run([BIN / "uavswarm", "stats", only_run_dir(out), "--json"], check=True,
                                      capture_output=True, text=True).stdout)
    assert all(a["states"] == stats["steps"] + 1 for a in stats["aircraft"].values()), stats


def test_a_process_that_exits_with_an_error_is_named_with_its_status(tmp_path, processes, dds_env):
    """Every aircraft is given an id outside the roster (a ROS parameter the clock and the recorder
    do not declare): each exits 2 (invalid input) at once, the launcher names each one with its
    status, stops the waiting clock and recorder, and exits 1. The settle time is the launcher's
    default (10 s): the processes start staggered on two cores (about 1.3 s of CPU each to import),
    and a shorter one once stopped the last two aircraft before they had got as far as exiting."""
    out = tmp_path / "runs"
    result = run_swarm(processes, dds_env, out, "--scenario", DEFAULT_SCENARIO, "--duration", "1",
                       "--ros-args", "-p", "id:=uav99", "--")
    assert result.returncode == 1, result.stderr
    for aircraft in ("uav1", "uav2", "uav3", "uav4"):
        assert re.search(rf"swarm\.sh: {aircraft} \(pid \d+\) exited with status 2 before the run ended", result.stderr), result.stderr
    assert "recorder (pid" not in result.stderr and "clock (pid" not in result.stderr, "stopped by the launcher, not failed"


def test_an_aircraft_that_dies_in_a_real_time_run_is_lost_and_the_others_fly_to_the_end(tmp_path, processes, dds_env):
    """uav3 SIGKILLed by hand once its real-time flight has begun: nothing waits for it (there is no
    clock), the others take every step to the end, the recorder closes the run as completed with
    all their states (it waits for uav3's final diagnostics REALTIME_PATIENCE_S past the schedule's
    end, under the launcher's settle), and the launcher exits 1 naming uav3 and its signal."""
    duration_s = 6.0
    out = tmp_path / "runs"
    launcher = processes.start(["bash", SWARM_SH, "--scenario", DEFAULT_SCENARIO, "--mode", "realtime", "--duration", str(duration_s),
                                "--out", out], env=dds_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    logs = lambda: [p.read_text() for p in out.glob("*/logs/uav3.log")]  # noqa: E731
    wait_until(lambda: any("realtime run of" in text for text in logs()), 180, "uav3 to begin its real-time flight",
               seen=lambda: [text[-300:] for text in logs()])
    victim = next(pid for pid in descendants(launcher.pid)
                  if node_role(pid) == "aircraft" and "\0uav3\0" in open(f"/proc/{pid}/cmdline").read())
    os.kill(victim, signal.SIGKILL)
    stdout, stderr = launcher.communicate(timeout=120)
    assert launcher.returncode == 1, stderr
    assert f"uav3 (pid {victim}) killed by SIGKILL (status 137) before the run ended" in stderr, stderr
    assert "ended early" not in stderr, stderr
    run_dir = only_run_dir(out)
    assert read_metadata(run_dir)["uavswarm.result"]["end"] == "completed"
    stats = json.loads(subprocess.run([BIN / "uavswarm", "stats", run_dir, "--json"], check=True, capture_output=True, text=True).stdout)
    for aircraft, s in stats["aircraft"].items():
        if aircraft == "uav3":
            assert s["states"] < stats["steps"] + 1, s
        else:
            assert s["states"] == stats["steps"] + 1, (aircraft, s)
