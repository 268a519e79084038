"""Replay: republish a recording on its original topics with its original timing.

    uavswarm replay RUN [--rate R] [--topics T ...] [--start S] [--stop S] [--wait-for-subscribers N] [--ros-args ...]

One publisher per replayed topic, of the type the recording names, with `SWARM_QOS` (the profile
every recorded topic was offered with); each message goes out as its recorded CDR bytes, untouched.

Timing: the selected messages keep their recorded log-time spacing divided by `--rate`. The first
selected message is sent as soon as the replayer is ready (wall time t0); message i is sent at
t0 + (log_time_i - log_time_first) / rate on the monotonic clock. The replayer sleeps (spinning its
executor) until about 1 ms before each deadline and busy-waits the rest. A replayer that falls behind
(a stalled machine) keeps the original schedule: late messages go out at once, without re-anchoring,
so it catches up and the total duration stays right. Messages with equal log times go out back to
back in recording order.

Selection: `--topics` names recorded topics (a name the recording does not hold is an error that
lists them, exit 2). `--start S` / `--stop S` are seconds after the recording's first message (of
any topic), both inclusive; the replay begins with the first selected message, without waiting out
the skipped span. An empty selection is an error (exit 2).

Before the first message: with `--wait-for-subscribers N` (N ≥ 1) the replayer waits until every
publisher has at least N matched subscriptions (up to WAIT_TIMEOUT_S, else exit 1 naming the topics
that lack them), then pauses SETTLE_S more, because discovery runs separately in each direction and
the subscriber may not yet know this writer. With N = 0 (the default) it does not wait for anyone,
but pauses DISCOVERY_PAUSE_S so that subscribers already running are matched (topics are VOLATILE:
anything published before a reader is matched is never delivered to it).

At the end it waits (bounded) until reliable readers acknowledged everything, then prints one
summary line on stderr: messages sent, wall duration, mean and max lateness (how long after its
deadline a message was handed to DDS). Exit status: 0 done, 1 subscribers not found in time, 2 bad
input (missing or unreadable recording, unknown topic, rate ≤ 0, bad start/stop), 130 on
SIGINT/SIGTERM (summary still printed).
"""
from __future__ import annotations

import math
import sys
import time
from typing import Iterator

from ..recording import RecordingError, mcap_path_of, read_raw
from .runtime import EXIT_INTERRUPTED, EXIT_INVALID, EXIT_OK, SWARM_QOS, Interrupted, NodeSession, flush, node_session

DISCOVERY_PAUSE_S = 1.0
"""N = 0: how long to let discovery run before the first message."""
WAIT_TIMEOUT_S = 30.0
"""N ≥ 1: how long to wait for every publisher to have N matched subscriptions."""
SETTLE_S = 0.2
"""N ≥ 1: pause after the match, for the subscribers' side of discovery to complete."""
BUSY_WAIT_S = 0.001
"""The last stretch before a deadline, busy-waited rather than slept."""
FLUSH_TIMEOUT_S = 2.0

EXIT_NO_SUBSCRIBERS = 1


class ReplayError(ValueError):
    """Bad input: reported on stderr, exit 2, nothing published."""


def recorded_topics(path) -> tuple[dict[str, str], int | None]:
    """(topic → type of every channel, first log time or None if unknown) of one .mcap file.

    From the summary section when there is one; otherwise by reading the messages."""
    from mcap.reader import make_reader

    summary = None
    try:
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
    except Exception:  # no usable summary (a file that was not closed): fall back to a scan
        summary = None
    topics: dict[str, str] = {}
    if summary is not None and summary.channels:
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            if schema is None:
                raise ReplayError(f"{path}: topic {channel.topic} has no schema: cannot tell its type")
            if topics.setdefault(channel.topic, schema.name) != schema.name:
                raise ReplayError(f"{path}: topic {channel.topic} is recorded with two types, {topics[channel.topic]} and {schema.name}")
        first = summary.statistics.message_start_time if summary.statistics and summary.statistics.message_count else None
        return topics, first
    first = None
    for topic, type_name, log_ns, _ in read_raw(path):
        first = log_ns if first is None else first
        if topics.setdefault(topic, type_name) != type_name:
            raise ReplayError(f"{path}: topic {topic} is recorded with two types, {topics[topic]} and {type_name}")
    return topics, first


def selected_messages(path, topics: set[str], start_ns: int, stop_ns: int | None) -> Iterator[tuple[str, int, bytes]]:
    """(topic, log_time_ns, cdr) of the selected messages, in log-time order (read lazily)."""
    for topic, _type, log_ns, data in read_raw(path):
        if stop_ns is not None and log_ns > stop_ns:
            return
        if log_ns >= start_ns and topic in topics:
            yield topic, log_ns, bytes(data)


def _check_args(args) -> tuple[float, float, float | None, int]:
    rate = float(args.rate)
    if not math.isfinite(rate) or rate <= 0.0:
        raise ReplayError(f"--rate must be a finite number > 0, got {args.rate}")
    start = float(args.start or 0.0)
    if not math.isfinite(start) or start < 0.0:
        raise ReplayError(f"--start must be a finite number of seconds >= 0, got {args.start}")
    stop = None if args.stop is None else float(args.stop)
    if stop is not None and (not math.isfinite(stop) or stop < start):
        raise ReplayError(f"--stop must be a finite number of seconds >= --start ({start:g}), got {args.stop}")
    wait_n = int(getattr(args, "wait_for_subscribers", 0) or 0)
    if wait_n < 0:
        raise ReplayError(f"--wait-for-subscribers must be >= 0, got {wait_n}")
    return rate, start, stop, wait_n


def _prepare(args):
    """Everything checked before any DDS participant exists."""
    rate, start, stop, wait_n = _check_args(args)
    path = mcap_path_of(args.run)
    try:
        topics, first_ns = recorded_topics(path)
    except (ReplayError, RecordingError):
        raise
    except Exception as err:
        raise ReplayError(f"{path}: cannot read the recording ({type(err).__name__}: {err})") from err
    if args.topics:
        unknown = [t for t in dict.fromkeys(args.topics) if t not in topics]
        if unknown:
            raise ReplayError(f"{path} holds no topic {', '.join(unknown)}; recorded topics: {', '.join(sorted(topics))}")
        topics = {t: topics[t] for t in dict.fromkeys(args.topics)}
    from ..wire import message_class

    classes = {}
    for topic, type_name in topics.items():
        try:
            classes[topic] = message_class(type_name)
        except (ImportError, AttributeError, ValueError) as err:
            raise ReplayError(f"topic {topic}: message type {type_name} is not installed ({err})") from err
    if first_ns is None:
        raise ReplayError(f"{path}: the recording holds no messages")
    start_ns = first_ns + round(start * 1e9)
    stop_ns = None if stop is None else first_ns + round(stop * 1e9)
    try:
        stream = selected_messages(path, set(topics), start_ns, stop_ns)
        head = next(stream, None)
    except Exception as err:
        raise ReplayError(f"{path}: cannot read the recording ({type(err).__name__}: {err})") from err
    if head is None:
        window = f"between {start:g} s and {stop:g} s" if stop is not None else f"from {start:g} s on"
        which = ", ".join(topics) if args.topics else "any topic"
        raise ReplayError(f"{path}: no messages of {which} {window} after the recording's first message")
    return rate, wait_n, classes, head, stream


class Replayer:
    def __init__(self, session: NodeSession, classes: dict, rate: float):
        self.session, self.rate = session, rate
        self.publishers = {topic: session.node.create_publisher(cls, topic, SWARM_QOS) for topic, cls in classes.items()}
        self.sent = 0
        self.lateness_sum = 0.0
        self.lateness_max = 0.0
        self.wall_first: float | None = None
        self.wall_last = 0.0

    def wait_for_subscribers(self, n: int) -> bool:
        if n <= 0:
            self.session.spin_for(DISCOVERY_PAUSE_S)
            return True
        self.session.logger.info(f"waiting up to {WAIT_TIMEOUT_S:g} s for {n} subscriber(s) on each of {len(self.publishers)} topic(s)")
        ok = self.session.spin_until(lambda: self.lacking(n) == [], WAIT_TIMEOUT_S)
        if ok:
            self.session.spin_for(SETTLE_S)
        return ok

    def lacking(self, n: int) -> list[str]:
        return [t for t, p in self.publishers.items() if p.get_subscription_count() < n]

    def wait_until(self, deadline: float) -> None:
        """Spin until ~BUSY_WAIT_S before `deadline` (monotonic), busy-wait the rest."""
        self.session.spin_for(deadline - time.monotonic() - BUSY_WAIT_S)
        while time.monotonic() < deadline:
            pass

    def play(self, head: tuple[str, int, bytes], stream: Iterator[tuple[str, int, bytes]]) -> None:
        origin_ns = head[1]
        t0 = time.monotonic()
        self.wall_first = t0
        for topic, log_ns, data in _chain(head, stream):
            deadline = t0 + (log_ns - origin_ns) * 1e-9 / self.rate
            self.wait_until(deadline)
            now = time.monotonic()
            self.publishers[topic].publish(data)
            late = now - deadline
            self.lateness_sum += late
            self.lateness_max = max(self.lateness_max, late)
            self.wall_last = now
            self.sent += 1

    def flush(self) -> None:
        flush(self.publishers.values(), FLUSH_TIMEOUT_S)

    def summary(self, interrupted: bool) -> str:
        wall = self.wall_last - self.wall_first if self.wall_first is not None and self.sent else 0.0
        mean = self.lateness_sum / self.sent if self.sent else 0.0
        text = (f"sent {self.sent} messages on {len(self.publishers)} topic(s) in {wall:.3f} s at rate {self.rate:g}; "
                f"lateness mean {mean * 1e3:.3f} ms, max {self.lateness_max * 1e3:.3f} ms")
        return text + (" (interrupted)" if interrupted else "")


def _chain(head, stream):
    yield head
    yield from stream


def main(args, ros_argv: list[str] = ()) -> int:
    """`args`: run, rate, topics, start, stop (and optionally wait_for_subscribers), as `uavswarm replay`
    parses them; `ros_argv`: the command line's `--ros-args` sections (remaps, log level)."""
    try:
        rate, wait_n, classes, head, stream = _prepare(args)
    except (ReplayError, RecordingError, FileNotFoundError) as err:
        print(f"replay: error: {err}", file=sys.stderr)
        return EXIT_INVALID
    with node_session("replay", list(ros_argv)) as session:
        session.exit_status = _replay(Replayer(session, classes, rate), wait_n, head, stream)
    return session.exit_status


def _replay(replayer: Replayer, wait_n: int, head, stream) -> int:
    logger = replayer.session.logger
    status = EXIT_OK
    try:
        if not replayer.wait_for_subscribers(wait_n):
            logger.error(f"fewer than {wait_n} subscriber(s) after {WAIT_TIMEOUT_S:g} s on "
                         f"{', '.join(replayer.lacking(wait_n))}; nothing sent")
            return EXIT_NO_SUBSCRIBERS
        replayer.play(head, stream)
        replayer.flush()
    except Interrupted:
        status = EXIT_INTERRUPTED
    logger.info(replayer.summary(status == EXIT_INTERRUPTED))
    return status
