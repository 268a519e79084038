"""The recorder, node `recorder` in the swarm's namespace: subscribes to every swarm topic and
writes the run (see `recording.py`).

    uavswarm-recorder --scenario FILE --out RUN_DIR [--aircraft N] [--duration S]
                      [--mode lockstep|realtime] [--progress] [--ros-args ...]

Subscriptions are raw: the CDR bytes go straight into the MCAP, each under the topic name the
subscription resolved to (the swarm's namespace and any remapping applied); the run's facts keep
the namespace and every name that differs from the documented one (`topic_names`), so the
analysis finds each aircraft's topics. Log times are the recorder's clock: simulated time in
lockstep (the header stamp a message carries, or its step), wall time in real time (the formation
markers are logged at the run's start in both). In lockstep it acknowledges step k on
`recorder/ack` once it holds every message of step k (`lockstep.RecorderLedger`); the clock lets it
lag by a bounded window (`clock.py`).

How the run ended is recorded as what happened (`uavswarm.result`: `end`, `interrupted`): `completed`
once it holds the last step (lockstep) or every aircraft's last state and diagnostics (real time);
`signal SIGINT`/`signal SIGTERM` when one arrived first; `timeout` or `error: ...` otherwise. In
every case the file is closed cleanly.
"""
from __future__ import annotations

import json
import os
import struct
import sys
import time
from pathlib import Path

from .. import codec, wire
from ..codec import CodecError, decode_odometry
from ..lockstep import RecorderLedger, parse_tick
from ..onboard import DIAGNOSTICS_PERIOD_S
from ..recording import RecordingError, RunWriter
from ..runner import run_facts, run_topics
from ..scenario import add_arguments
from ..topics import READY_STEP, planner_topics
from .runtime import (EXIT_FAILED, EXIT_INTERRUPTED, EXIT_INVALID, LATCHED_QOS, SWARM_QOS, Interrupted, NodeSession,
                      exit_process, flush, matched, node_main)

REALTIME_SETTLE_S = 2.0
REALTIME_PATIENCE_S = 5.0
"""Real time: how long past the schedule's end (start + duration) the recorder waits for an
aircraft's final diagnostics before it takes the aircraft as gone (a process that died: nothing
of it will come) and closes without them. Under the launcher's settle time (10 s by default), so
the recorder has closed before the launcher would stop it; far above a live aircraft's lateness
on a loaded host (tens of ms)."""
START_DELAY_S = 0.5
"""Real time: how far ahead of the last readiness the common start lies, for the start message
to reach every aircraft."""
COMPLETED = "completed"
WRITTEN_HERE = ("/swarm/markers", "/clock", "/swarm/start")
"""Topics the recorder writes itself rather than hears (the clock's /clock is rebuilt from the ticks)."""


def ack_bytes(step: int) -> bytes:
    """The recorder's acknowledgement of `step` (it sends no broadcasts), as CDR bytes."""
    return codec.encode_uint64_multi_array(codec.UInt64MultiArray((step, 0)))


def cdr_stamp_ns(data: bytes) -> int:
    """The header stamp of a stamped message (every recorded aircraft topic), read in place:
    after the 4-byte CDR encapsulation header come int32 sec and uint32 nanosec (little-endian,
    as Fast DDS writes on this host)."""
    sec, nanosec = struct.unpack_from("<iI", data, 4)
    return sec * 1_000_000_000 + nanosec


class Progress:
    """One status line on a terminal: simulated time of duration and real-time factor."""

    def __init__(self, duration_s: float, enabled: bool):
        self.duration_s, self.enabled = duration_s, enabled
        self.start: float | None = None  # the first step, not the process start: discovery is not simulation
        self.last = 0.0

    def update(self, sim_s: float) -> None:
        now = time.monotonic()
        self.start = now if self.start is None else self.start
        if self.enabled and now - self.last >= 0.5:
            self.last = now
            rtf = sim_s / max(now - self.start, 1e-9)
            print(f"\r  t = {sim_s:7.2f} / {self.duration_s:.2f} s   real-time factor {rtf:6.2f}", end="", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.enabled:
            print(file=sys.stderr)


def resolved_names(node, logical: dict[str, str]) -> dict[str, str]:
    """Documented topic name → the name this node resolves it to (namespace, remapping)."""
    return {topic: node.resolve_topic_name(topic if topic == "/clock" else topic.lstrip("/")) for topic in logical}


class Recorder:
    def __init__(self, session: NodeSession, scenario, mode: str, run_dir: Path, progress: Progress, run_token: int = 0):
        self.session, self.scenario, self.mode = session, scenario, mode
        self.run_token, self.foreign_broadcasts = run_token, 0
        node = session.node
        types = run_topics(scenario)
        self.names = resolved_names(node, types)
        renamed = {t: n for t, n in self.names.items() if t != n}
        facts = run_facts(scenario, mode, ros_domain_id=os.environ.get("ROS_DOMAIN_ID", "0"), namespace=node.get_namespace(),
                          topic_names=json.dumps(renamed, sort_keys=True))
        self.writer = RunWriter(run_dir, scenario.source, facts, {self.names[t]: type_name for t, type_name in types.items()})
        if mode == "lockstep":
            self.write_markers(0)
        self.progress = progress
        self.sim_s = 0.0  # the latest simulated time recorded
        self.cpu_start = time.process_time()
        diagnostics_every = max(1, round(DIAGNOSTICS_PERIOD_S / scenario.step_s))
        self.latched = {t.name for t in planner_topics(scenario.ids)} if scenario.flies_routes else set()
        """The planner's topics: published once before the run, heard with transient-local QoS, logged at its start."""
        self.ledger = RecorderLedger(scenario.ids, diagnostics_every, scenario.final_step, self.latched)
        self.next_ack = 0
        self.wall_first: float | None = None
        self.wall_last = 0.0
        self.finished_aircraft: set[str] = set()
        self.finished_at: float | None = None
        self.schedule_end_s: float | None = None  # real time: wall clock (epoch s) of the last step
        self.subscriptions = []
        for topic, type_name in types.items():
            if topic in WRITTEN_HERE or (mode == "realtime" and topic == "/lockstep/tick"):
                continue
            self.subscriptions.append(node.create_subscription(
                wire.message_class(type_name), self.names[topic], lambda data, t=topic: self.on_message(t, data),
                LATCHED_QOS if topic in self.latched else SWARM_QOS, raw=True))
        self.ack_publisher = node.create_publisher(wire.UInt64MultiArray, "recorder/ack", SWARM_QOS) if mode == "lockstep" else None
        self.start_publisher = node.create_publisher(wire.Header, self.names["/swarm/start"], SWARM_QOS) if mode == "realtime" else None
        self.ready: set[str] = set()
        if mode == "realtime":
            self.subscriptions += [node.create_subscription(wire.UInt64MultiArray, f"{a}/ack", lambda m, a=a: self.on_ready(a, m), SWARM_QOS)
                                   for a in scenario.ids]

    def write(self, topic: str, log_time_ns: int, data: bytes) -> None:
        self.writer.write(self.names[topic], log_time_ns, data)

    def write_markers(self, log_time_ns: int) -> None:
        self.write("/swarm/markers", log_time_ns, wire.serialize_message(wire.formation_markers(self.scenario)))

    def on_message(self, topic: str, data: bytes) -> None:
        now = time.monotonic()
        if self.wall_first is None and topic not in self.latched:
            self.wall_first, self.cpu_start = now, time.process_time()  # discovery (the latched routes come with it) is not recording
        if not topic.endswith("/diagnostics"):
            self.wall_last = now  # real-time aircraft send their last diagnostics after a linger
        if self.run_token and topic.endswith("/broadcast") and not self.of_this_run(data):
            self.foreign_broadcasts += 1  # neither recorded nor counted: a foreign writer may not shift the ledger
            return
        if self.mode == "realtime":
            self.write(topic, time.time_ns(), data)
            if topic.endswith("/diagnostics"):
                self.on_realtime_diagnostics(topic, data)
            return
        if topic == "/lockstep/tick":
            self.on_tick(data)
        else:
            self.write(topic, 0 if topic in self.latched else cdr_stamp_ns(data), data)
            self.ledger.on_message(topic)
        self.acknowledge()

    def of_this_run(self, data: bytes) -> bool:
        """Whether a broadcast carries the run's token (`wire.RUN_TOKEN_SLOT`), as every aircraft's do."""
        try:
            return decode_odometry(data).twist_covariance.flat[wire.RUN_TOKEN_SLOT] == self.run_token  # row-major 6×6
        except CodecError:
            return False

    def on_tick(self, data: bytes) -> None:
        """Tick k is recorded, with the /clock message of t_k that use_sim_time readers expect;
        the end tick (k = K+1) only announces the last broadcast counts."""
        k, broadcasts_sent = parse_tick(codec.decode_uint64_multi_array(data).data, self.scenario.ids)
        self.ledger.on_tick(k, broadcasts_sent)
        if k > self.scenario.final_step:
            return
        t_s = k * self.scenario.step_s
        stamp = wire.cdr_stamp(t_s)
        t_ns = wire.nanoseconds_of(stamp)
        self.write("/lockstep/tick", t_ns, data)
        self.write("/clock", t_ns, codec.encode_clock(stamp))
        self.sim_s = t_s
        self.progress.update(t_s)

    def acknowledge(self) -> None:
        while self.next_ack <= self.scenario.final_step and self.ledger.complete(self.next_ack):
            self.ack_publisher.publish(ack_bytes(self.next_ack))
            self.ledger.forget(self.next_ack)
            self.next_ack += 1

    @property
    def lockstep_complete(self) -> bool:
        return self.next_ack > self.scenario.final_step

    def on_realtime_diagnostics(self, topic: str, data: bytes) -> None:
        for status in codec.decode_diagnostic_array(data).status:
            if status.name.endswith("/timing"):
                step = int({kv.key: kv.value for kv in status.values}["step"])
                self.sim_s = max(self.sim_s, step * self.scenario.step_s)
                self.progress.update(self.sim_s)
                if step >= self.scenario.final_step:
                    self.finished_aircraft.add(topic.split("/")[1])

    def realtime_complete(self) -> bool:
        """Every aircraft's final diagnostics and all its states: they come from different
        writers, which DDS does not order, so the one does not imply the other. A state that
        never comes (lost in real time) holds the recorder up for REALTIME_SETTLE_S at most;
        the loss shows in the statistics. An aircraft silent REALTIME_PATIENCE_S past the
        schedule's end has died: the others' flight is recorded whole, and its part ends where
        it died."""
        if len(self.finished_aircraft) < len(self.scenario.ids):
            if time.time() < self.schedule_end_s + REALTIME_PATIENCE_S:
                return False
            silent = sorted(set(self.scenario.ids) - self.finished_aircraft)
            self.session.logger.warning(f"no final diagnostics from {', '.join(silent)} within {REALTIME_PATIENCE_S:g} s "
                                        "of the schedule's end: closing without them")
            self.finished_aircraft.update(silent)
        self.finished_at = self.finished_at or time.monotonic()
        states = self.writer.counts
        return (all(states[self.names[f"/{a}/state"]] >= self.scenario.final_step + 1 for a in self.scenario.ids)
                or time.monotonic() - self.finished_at > REALTIME_SETTLE_S)

    def on_ready(self, aircraft: str, msg) -> None:
        if msg.data[0] == READY_STEP:
            self.ready.add(aircraft)

    def start_realtime(self, timeout_s: float) -> None:
        """Real time: once every aircraft is ready (and hears this publisher), give them all one
        start time."""
        if not self.session.spin_until(lambda: len(self.ready) == len(self.scenario.ids), timeout_s):
            missing = sorted(set(self.scenario.ids) - self.ready)
            raise TimeoutError(f"recorder: aircraft not ready within {timeout_s} s: {', '.join(missing)}")
        start = wire.start_message(time.time() + START_DELAY_S)
        self.start_publisher.publish(start)
        start_ns = wire.nanoseconds_of(start.stamp)
        self.schedule_end_s = start_ns * 1e-9 + self.scenario.duration_s
        self.write("/swarm/start", start_ns, wire.serialize_message(start))
        self.write_markers(start_ns)

    def announce_ready(self) -> None:
        if self.next_ack == 0 and self.ack_publisher is not None:
            self.ack_publisher.publish(ack_bytes(READY_STEP))

    def run(self, discovery_timeout_s: float, realtime_timeout_s: float) -> str:
        """Record until the run is complete; returns COMPLETED, or 'timeout' when a real-time run
        outlasts `realtime_timeout_s` (SIGINT/SIGTERM raise `Interrupted`)."""
        subs = {s: 1 for s in self.subscriptions}
        n = len(self.scenario.ids)
        pubs = {self.ack_publisher: 1} if self.ack_publisher is not None else {self.start_publisher: n}
        if not self.session.spin_until(lambda: matched(pubs, subs), discovery_timeout_s):
            raise TimeoutError(f"recorder: publishers not discovered within {discovery_timeout_s} s")
        if self.mode == "realtime":
            self.start_realtime(discovery_timeout_s)
            return COMPLETED if self.session.spin_until(self.realtime_complete, realtime_timeout_s) else "timeout"
        announcer = self.session.node.create_timer(0.2, self.announce_ready)
        self.announce_ready()
        self.session.spin_until(lambda: self.lockstep_complete)
        announcer.cancel()
        flush([self.ack_publisher])
        return COMPLETED

    def close(self, end: str) -> Path:
        wall = (self.wall_last - self.wall_first) if self.wall_first is not None else 0.0
        self.writer.add_facts("uavswarm.result", {"wall_time_s": repr(wall), "end": end, "interrupted": str(end != COMPLETED).lower(),
                                                   "simulated_s": repr(self.sim_s),
                                                   "foreign_broadcasts": str(self.foreign_broadcasts),
                                                   "recorder_cpu_s": repr(time.process_time() - self.cpu_start),
                                                   "real_time_factor": repr(self.sim_s / wall) if wall > 0 else "nan"})
        self.progress.close()
        return self.writer.close()


def add_recorder_arguments(parser) -> None:
    add_arguments(parser, required=False)
    parser.add_argument("--out", help="run directory to create (parameter out)")
    parser.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep", help="parameter mode")
    parser.add_argument("--progress", action="store_true", help="show simulated time and real-time factor on stderr")
    parser.add_argument("--discovery-timeout", type=float, default=60.0, help="parameter discovery_timeout_s (s)")
    parser.add_argument("--run-token", type=int, default=0, help="parameter run_token: broadcasts without it are not the run's (0: record all)")


EXIT_OF_END = {COMPLETED: 0, "timeout": EXIT_FAILED}


def run(session: NodeSession, args, scenario) -> int:
    out = session.parameter("out", args.out or "")
    mode = session.parameter("mode", args.mode)
    timeout_s = session.parameter("discovery_timeout_s", float(args.discovery_timeout))
    run_token = session.parameter("run_token", int(args.run_token))
    if not out or mode not in ("lockstep", "realtime"):
        session.logger.error(f"invalid input: out = {out!r}, mode = {mode!r}: expected a run directory and lockstep or realtime")
        return EXIT_INVALID
    try:
        recorder = Recorder(session, scenario, mode, Path(out), Progress(scenario.duration_s, args.progress), run_token)
    except RecordingError as err:
        session.logger.error(str(err))
        return EXIT_INVALID
    end = "error: the recorder stopped unexpectedly"
    try:
        end = recorder.run(timeout_s, realtime_timeout_s=3.0 * scenario.duration_s + 60.0)
    except Interrupted as err:
        end = f"signal {err}"
    except TimeoutError as err:
        end = "timeout"
        session.logger.error(str(err))
    except Exception as err:  # noqa: BLE001 - recorded as how the run ended, then raised
        end = f"error: {type(err).__name__}: {err}"
        raise
    finally:
        run_dir = recorder.close(end)
        session.logger.info(f"wrote {run_dir} ({end})")
    return EXIT_INTERRUPTED if end.startswith("signal") else EXIT_OF_END.get(end, EXIT_FAILED)


def main(argv=None) -> int:
    return node_main("recorder", argv, add_recorder_arguments, run)


if __name__ == "__main__":
    exit_process(main())
