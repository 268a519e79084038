"""The bare rclpy lockstep ceiling (issue 13, item 7): what N processes and a clock doing nothing
but the lockstep round trip reach on this machine, to read `bench/lockstep.py`'s figures against.

    .venv/bin/python bench/bare_lockstep.py --aircraft N [--steps K] [--in-neighbours M] [--raw]
                                            [--mirror [--recorder-window W]] [--json]

What is the same as in a uavswarm lockstep run (`nodes/clock.py`, `nodes/aircraft.py`): one
process per aircraft and one clock process, each one node on an EventsExecutor driven by
`spin_once` through `nodes.runtime.node_session`, SWARM_QOS on every topic, the tick
(`/lockstep/tick`, std_msgs/UInt64MultiArray [k, n_1..n_N]) and the acks (`/uavK/ack`, the same
type, [k, broadcasts sent]), readiness announced by an ack with step 2^64−1, and the clock's
wall time from tick 0 until every aircraft acknowledged step K (steps/s = K / that time).
With --in-neighbours M ≥ 1 every aircraft also publishes one nav_msgs/Odometry on `/uavK/broadcast`
per step and hears M others', uav(K−1) ... uav(K−M) cyclically (the scenarios' `ring` graph; M =
N−1 is all to all); at tick k it waits until it holds every in-neighbour's broadcasts of steps
≤ k−1, then broadcasts for step k and acknowledges, as ours do.
Typed messages by default (rclpy serialises and deserialises each Odometry); --raw publishes
pre-serialised bytes and subscribes raw (the transport alone, no (de)serialisation).
What is left out, by design: the step itself, the state/cmd/diagnostics topics, /clock, the
recorder and its acks. --mirror puts the messages back, so that what remains between it and a
uavswarm run is the Python of the step: every aircraft also publishes an Odometry on `state` and a
Vector3Stamped on `cmd` per step and hears `/clock` (rosgraph_msgs/Clock), which the clock
publishes with every tick; and a recorder process (niced by 10, as the launcher runs ours) hears
every state, command, broadcast and tick (raw subscriptions, as ours) and counts them; the
diagnostics (one message per aircraft per 50 steps) are left out. The clock does not wait for
the recorder, unless --recorder-window W: then the recorder acknowledges step k once it has heard
(k+1) steps' worth of messages, and tick k+1 also needs its acknowledgement of step k − W (ours:
W = 10, `nodes/clock.py`).

Every process gets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a ROS_DOMAIN_ID claimed with
`python -m uav_sim_node.domain claim --owner PID` (released at the end); every process started is
stopped by its PID (SIGINT, then SIGKILL), and their Fast DDS shared-memory files removed, even
when the measurement fails. `--role clock|aircraft|recorder` runs one process of the measurement.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]  # bench/planner.py shadows planner

READY_STEP = 2**64 - 1
DISCOVERY_TIMEOUT_S = 60.0
STOP_GRACE_S = 5.0


def aircraft_ids(n: int) -> list[str]:
    return [f"uav{i}" for i in range(1, n + 1)]


def in_neighbours_of(index: int, n: int, m: int) -> list[str]:
    """uav(K−1) ... uav(K−m) of uavK (K = `index`, 1-based), cyclically."""
    return [f"uav{(index - 1 - d) % n + 1}" for d in range(1, m + 1)]


# -- the processes ----------------------------------------------------------------------------
class BareAircraft:
    """Acknowledges tick k once it holds every in-neighbour's broadcasts of steps ≤ k−1 (with
    exchange, m ≥ 1), broadcasting its own for step k first."""

    def __init__(self, session, index: int, n: int, steps: int, m: int, raw: bool, mirror: bool):
        from geometry_msgs.msg import Vector3Stamped
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import UInt64MultiArray
        from uav_sim_node.nodes.runtime import SWARM_QOS

        node, self.session = session.node, session
        aircraft_id = f"uav{index}"
        self.id, self.steps = aircraft_id, steps
        self.ack_message = UInt64MultiArray()
        self.ack = node.create_publisher(UInt64MultiArray, f"/{aircraft_id}/ack", SWARM_QOS)
        self.subscriptions = [node.create_subscription(UInt64MultiArray, "/lockstep/tick", self.on_tick, SWARM_QOS)]
        neighbours = in_neighbours_of(index, n, m)
        self.received = {j: 0 for j in neighbours}
        self.subscriptions += [node.create_subscription(Odometry, f"/{j}/broadcast", lambda _m, j=j: self.on_broadcast(j), SWARM_QOS,
                                                        raw=raw) for j in neighbours]
        self.out_degree = m
        self.broadcast = node.create_publisher(Odometry, f"/{aircraft_id}/broadcast", SWARM_QOS) if m else None
        self.odometry = Odometry()
        self.odometry.header.frame_id, self.odometry.child_frame_id = "world", f"{aircraft_id}/base_link"
        self.raw = raw
        self.mirrored = {}
        if mirror:
            self.subscriptions.append(node.create_subscription(Clock, "/clock", lambda _m: None, SWARM_QOS))
            self.mirrored = {node.create_publisher(Odometry, f"/{aircraft_id}/state", SWARM_QOS): self.odometry,
                             node.create_publisher(Vector3Stamped, f"/{aircraft_id}/cmd", SWARM_QOS): Vector3Stamped()}
        self.pending_step: int | None = None
        self.started = self.finished = False

    def matched(self) -> bool:
        from uav_sim_node.nodes.runtime import matched

        recorder = 1 if self.mirrored else 0
        publishers = {self.ack: 1, **({self.broadcast: self.out_degree + recorder} if self.broadcast else {}),
                      **{p: 1 for p in self.mirrored}}
        return matched(publishers, {s: 1 for s in self.subscriptions})

    def announce_ready(self) -> None:
        if not self.started:
            self.publish_ack(READY_STEP, 0)

    def publish_ack(self, step: int, sent: int) -> None:
        self.ack_message.data = [step, sent]
        self.ack.publish(self.ack_message)

    def on_tick(self, msg) -> None:
        self.started = True
        k = int(msg.data[0])
        if k > self.steps:
            self.finished = True
            return
        self.pending_step = k
        self.try_step()

    def on_broadcast(self, sender: str) -> None:
        self.received[sender] += 1
        self.try_step()

    def try_step(self) -> None:
        k = self.pending_step
        if k is None or any(n < k for n in self.received.values()):
            return
        self.pending_step = None
        for publisher, msg in self.mirrored.items():
            publisher.publish(msg)
        if self.broadcast is not None:
            self.publish_broadcast(k)
        self.publish_ack(k, k + 1 if self.broadcast is not None else 0)

    def publish_broadcast(self, k: int) -> None:
        from rclpy.serialization import serialize_message

        stamp = self.odometry.header.stamp
        stamp.sec, stamp.nanosec = divmod(k * 20_000_000, 1_000_000_000)
        self.odometry.pose.pose.position.x = float(k)
        self.broadcast.publish(serialize_message(self.odometry) if self.raw else self.odometry)

    def run(self) -> None:
        from uav_sim_node.nodes.runtime import flush

        if not self.session.spin_until(self.matched, DISCOVERY_TIMEOUT_S):
            raise TimeoutError(f"{self.id}: peers not discovered within {DISCOVERY_TIMEOUT_S} s")
        announcer = self.session.node.create_timer(0.2, self.announce_ready)
        self.announce_ready()
        self.session.spin_until(lambda: self.finished)
        announcer.cancel()
        flush([self.ack, *self.mirrored] + ([self.broadcast] if self.broadcast else []))


class BareRecorder:
    """--mirror: hears every state, command, broadcast and tick (raw), counts them, and ends once
    the end tick and all (K+1 of each per aircraft) are in."""

    def __init__(self, session, n: int, steps: int, m: int, window: int | None):
        from geometry_msgs.msg import Vector3Stamped
        from nav_msgs.msg import Odometry
        from std_msgs.msg import UInt64MultiArray
        from uav_sim_node.nodes.runtime import SWARM_QOS

        node, self.session = session.node, session
        self.per_step = n * (2 + (m > 0))
        self.expected = self.per_step * (steps + 1)
        self.heard, self.held, self.ended = 0, -1, False
        self.acknowledges = window is not None
        self.steps = steps
        self.ack = node.create_publisher(UInt64MultiArray, "/recorder/ack", SWARM_QOS)
        topics = [(t, f"/{a}/{leaf}") for a in aircraft_ids(n) for leaf, t in
                  (("state", Odometry), ("cmd", Vector3Stamped), *((("broadcast", Odometry),) if m else ()))]
        self.subscriptions = [node.create_subscription(t, name, self.on_message, SWARM_QOS, raw=True) for t, name in topics]
        self.subscriptions.append(node.create_subscription(UInt64MultiArray, "/lockstep/tick", self.on_tick, SWARM_QOS))
        self.ack_message = UInt64MultiArray(data=[READY_STEP, 0])
        self.started = False

    def on_message(self, _data) -> None:
        self.heard += 1
        if self.acknowledges and self.heard // self.per_step - 1 > self.held:
            self.held = self.heard // self.per_step - 1
            self.ack_message.data = [self.held, 0]
            self.ack.publish(self.ack_message)

    def on_tick(self, msg) -> None:
        self.started = True
        self.ended = int(msg.data[0]) > self.steps

    def announce_ready(self) -> None:
        if not self.started:
            self.ack.publish(self.ack_message)

    def run(self) -> None:
        from uav_sim_node.nodes.runtime import matched

        if not self.session.spin_until(lambda: matched({self.ack: 1}, {s: 1 for s in self.subscriptions}), DISCOVERY_TIMEOUT_S):
            raise TimeoutError(f"recorder: publishers not discovered within {DISCOVERY_TIMEOUT_S} s")
        announcer = self.session.node.create_timer(0.2, self.announce_ready)
        self.session.spin_until(lambda: self.ended and self.heard >= self.expected)
        announcer.cancel()


class BareClock:
    """Ticks k+1 once every aircraft acknowledged k; tick K+1 ends the run."""

    def __init__(self, session, n: int, steps: int, exchange: bool, mirror: bool, window: int | None):
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import UInt64MultiArray
        from uav_sim_node.nodes.runtime import SWARM_QOS

        node, self.session = session.node, session
        self.ids, self.steps, self.exchange = aircraft_ids(n), steps, exchange
        self.participants = (*self.ids, *(("recorder",) if mirror else ()))
        self.tick_message = UInt64MultiArray()
        self.tick_publisher = node.create_publisher(UInt64MultiArray, "/lockstep/tick", SWARM_QOS)
        self.clock_publisher = node.create_publisher(Clock, "/clock", SWARM_QOS) if mirror else None
        self.clock_message = Clock()
        self.window, self.recorded = window, -1
        self.subscriptions = [node.create_subscription(UInt64MultiArray, f"/{a}/ack", lambda m, a=a: self.on_ack(a, m), SWARM_QOS)
                              for a in self.participants]
        self.ready: set[str] = set()
        self.acked: set[str] = set()
        self.current = -1

    def on_ack(self, aircraft: str, msg) -> None:
        step = int(msg.data[0])
        if step == READY_STEP:
            self.ready.add(aircraft)
            return
        if aircraft == "recorder":
            self.recorded = step
        elif step == self.current:
            self.acked.add(aircraft)
        if len(self.acked) == len(self.ids) and (self.window is None or self.recorded >= self.current - self.window):
            self.tick(self.current + 1)

    def tick(self, k: int) -> None:
        self.current, self.acked = k, set()
        counts = k if self.exchange else 0  # every aircraft has broadcast once per step before k
        self.tick_message.data = [k, *(counts for _ in self.ids)]
        self.tick_publisher.publish(self.tick_message)
        if self.clock_publisher is not None:
            self.clock_message.clock.sec, self.clock_message.clock.nanosec = divmod(k * 20_000_000, 1_000_000_000)
            self.clock_publisher.publish(self.clock_message)

    def run(self) -> float:
        """Wall time (s) from tick 0 to the last aircraft's acknowledgement of step K."""
        from uav_sim_node.nodes.runtime import flush

        n = len(self.participants)
        if not self.session.spin_until(lambda: len(self.ready) == n and self.tick_publisher.get_subscription_count() >= n,
                                       DISCOVERY_TIMEOUT_S):
            raise TimeoutError(f"clock: not ready within {DISCOVERY_TIMEOUT_S} s: {sorted(set(self.participants) - self.ready)}")
        start = time.perf_counter()
        self.tick(0)
        self.session.spin_until(lambda: self.current > self.steps)
        wall = time.perf_counter() - start
        flush([self.tick_publisher, *([self.clock_publisher] if self.clock_publisher else [])])
        return wall


def run_role(args) -> int:
    """One process of the measurement; its exit status is also what a hung rclpy teardown exits
    with (`runtime.teardown_watchdog`)."""
    from uav_sim_node.nodes.runtime import node_session

    name = {"clock": "lockstep_clock", "aircraft": "aircraft", "recorder": "recorder"}[args.role]
    namespace = f"/uav{args.index}" if args.role == "aircraft" else ""
    with node_session(name, [], namespace) as session:
        session.exit_status = play_role(session, args)
    return session.exit_status


def play_role(session, args) -> int:
    from uav_sim_node.nodes.runtime import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, Interrupted

    try:
        if args.role == "clock":
            wall = BareClock(session, args.aircraft, args.steps, args.in_neighbours > 0, args.mirror, args.recorder_window).run()
            print(json.dumps({"steps": args.steps, "wall_time_s": wall}), flush=True)
        elif args.role == "recorder":
            BareRecorder(session, args.aircraft, args.steps, args.in_neighbours, args.recorder_window).run()
        else:
            BareAircraft(session, args.index, args.aircraft, args.steps, args.in_neighbours, args.raw, args.mirror).run()
    except Interrupted:
        return EXIT_INTERRUPTED
    except TimeoutError as err:
        print(err, file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


# -- one measurement --------------------------------------------------------------------------
def measure(n: int, steps: int = 500, in_neighbours: int = 0, raw: bool = False, mirror: bool = False,
            recorder_window: int | None = None, timeout_s: float = 240.0) -> dict:
    """One bare lockstep run of `n` aircraft and `steps` steps in a domain of its own, each
    aircraft hearing `in_neighbours` others' broadcasts (0: ticks and acks only), with `mirror`
    a uavswarm run's other messages and recorder too: steps/s."""
    python = sys.executable
    domain = subprocess.run([python, "-m", "uav_sim_node.domain", "claim", "--owner", str(os.getpid())], check=True,
                            capture_output=True, text=True).stdout.strip()
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=domain)
    common = [python, __file__, "--aircraft", str(n), "--steps", str(steps), "--in-neighbours", str(in_neighbours),
              *(["--raw"] if raw else []), *(["--mirror"] if mirror else []),
              *(["--recorder-window", str(recorder_window)] if recorder_window is not None else [])]
    started_at = time.time()
    processes: list[subprocess.Popen] = []
    with tempfile.TemporaryFile("w+") as errors:
        try:
            clock = subprocess.Popen([*common, "--role", "clock"], env=env, stdout=subprocess.PIPE, stderr=errors, text=True)
            processes.append(clock)
            processes += [subprocess.Popen([*common, "--role", "aircraft", "--index", str(k)], env=env, stdout=subprocess.DEVNULL,
                                           stderr=errors) for k in range(1, n + 1)]
            if mirror:
                processes.append(subprocess.Popen(["nice", "-n", "10", *common, "--role", "recorder"], env=env, stdout=subprocess.DEVNULL,
                                                  stderr=errors))
            out, _ = clock.communicate(timeout=timeout_s)
            if clock.returncode != 0:
                errors.seek(0)
                raise RuntimeError(f"bare lockstep N={n} in-neighbours={in_neighbours} raw={raw} mirror={mirror}: clock exited {clock.returncode}\n{errors.read()[-3000:]}")
            result = json.loads(out.strip().splitlines()[-1])
        finally:
            stop(processes)
            subprocess.run([python, "-m", "uav_sim_node.shm", "--since", str(started_at)], check=False)
            subprocess.run([python, "-m", "uav_sim_node.domain", "release", domain], check=False)
    return {"aircraft": n, "in_neighbours": in_neighbours, "raw": raw, "mirror": mirror, "recorder_window": recorder_window, "steps": steps, "wall_time_s": result["wall_time_s"],
            "steps_per_s": steps / result["wall_time_s"]}


def stop(processes: list[subprocess.Popen]) -> None:
    """SIGINT to those still running, SIGKILL to those still running STOP_GRACE_S later, by PID."""
    for p in processes:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    deadline = time.monotonic() + STOP_GRACE_S
    for p in processes:
        try:
            p.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--aircraft", type=int, required=True, help="N, the number of aircraft processes")
    parser.add_argument("--steps", type=int, default=500, help="K, the last step (ticks 0..K)")
    parser.add_argument("--in-neighbours", type=int, default=0, help="M, the broadcasts each aircraft hears per step "
                        "(ring graph; N-1: all to all; 0: no exchange)")
    parser.add_argument("--raw", action="store_true", help="exchange serialised bytes (no rclpy (de)serialisation)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--mirror", action="store_true", help="also the state/cmd/clock messages and a recorder, as a uavswarm run")
    parser.add_argument("--recorder-window", type=int, help="with --mirror: the clock waits for the recorder's ack of step k - W")
    parser.add_argument("--role", choices=("clock", "aircraft", "recorder"), help=argparse.SUPPRESS)
    parser.add_argument("--index", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.aircraft < 1 or args.steps < 1:
        parser.error(f"--aircraft = {args.aircraft}, --steps = {args.steps}: expected both ≥ 1")
    if not 0 <= args.in_neighbours < args.aircraft:
        parser.error(f"--in-neighbours = {args.in_neighbours}: expected 0 .. {args.aircraft - 1} (N − 1)")
    if args.recorder_window is not None and (not args.mirror or args.recorder_window < 0):
        parser.error(f"--recorder-window = {args.recorder_window}: expected an integer ≥ 0, with --mirror")
    if args.role:
        return run_role(args)
    result = measure(args.aircraft, args.steps, args.in_neighbours, args.raw, args.mirror, args.recorder_window)
    print(json.dumps(result) if args.json else f"bare lockstep N={args.aircraft} in-neighbours={args.in_neighbours} raw={args.raw} "
          f"mirror={args.mirror} recorder-window={args.recorder_window}: "
          f"{result['steps_per_s']:.1f} steps/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
