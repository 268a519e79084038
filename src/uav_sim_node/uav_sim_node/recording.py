"""One run on disk: a rosbag2-layout directory holding one MCAP file and `metadata.yaml`.

The MCAP is written as rosbag2's own MCAP storage plugin writes it: `ros2` profile, `cdr`
channels, `ros2msg` schemas built from the installed `.msg` files (dependencies appended after
`====` separator lines), `offered_qos_profiles` in each channel's metadata and a `rosbag2`
metadata record. The scenario text is attached (`scenario.yaml`) and the run's facts (mode,
aircraft, domain, real-time factor) are a `uavswarm` metadata record, so a run describes itself.
`metadata.yaml` is written last, on a clean close; a run that crashed still has a readable MCAP
(chunks are small and flushed as they fill), which `rosbags` opens as a bare file.
"""
from __future__ import annotations

import os
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Iterator

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.well_known import MessageEncoding, Profile, SchemaEncoding
from mcap.writer import CompressionType, Writer

PRIMITIVE_TYPES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
                   "uint32", "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80
ROS_DISTRO = "jazzy"
QOS_PROFILE_YAML = ("- history: 1\n  depth: 500\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n"
                    "    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n"
                    "  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n"
                    "  avoid_ros_namespace_conventions: false\n")
"""`SWARM_QOS` as rosbag2 serialises offered QoS (history KEEP_LAST, reliability RELIABLE, durability VOLATILE)."""


class RecordingError(ValueError):
    pass


def _share_dirs() -> list[Path]:
    prefixes = [Path(sys.prefix)] + [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [p / "share" for p in prefixes]


def msg_file(type_name: str) -> Path:
    package, _, name = type_name.replace("/msg/", "/").partition("/")
    for share in _share_dirs():
        candidate = share / package / "msg" / f"{name}.msg"
        if candidate.is_file():
            return candidate
    raise RecordingError(f"no .msg definition of {type_name} under {', '.join(map(str, _share_dirs()))}")


def _field_types(text: str, package: str) -> list[str]:
    """Complex field types of a .msg text, as 'pkg/Type'."""
    out = []
    for line in text.splitlines():
        tokens = line.split("#", 1)[0].split()
        if len(tokens) < 2:
            continue
        base = tokens[0].split("[")[0].split("<=")[0]
        if base in PRIMITIVE_TYPES:
            continue  # constants (`uint8 OK=0`) are always primitive
        out.append(base if "/" in base else ("std_msgs/Header" if base == "Header" else f"{package}/{base}"))
    return out


def msgdef_text(type_name: str) -> str:
    """The ros2msg schema text rosbag2 stores: the type's .msg, then each dependency once."""
    main = msg_file(type_name).read_text()
    seen: list[str] = []

    def visit(text: str, package: str) -> None:
        for dep in _field_types(text, package):
            if dep not in seen:
                seen.append(dep)
                visit(msg_file(dep).read_text(), dep.split("/")[0])

    visit(main, type_name.split("/")[0])
    parts = [main.rstrip("\n")]
    for dep in seen:
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{msg_file(dep).read_text().rstrip()}")
    return "\n".join(parts) + "\n"


CHUNK_BYTES = 256 * 1024
"""Small chunks: what a killed recorder loses is at most the chunk it was filling (the run's file
is written through, `WrittenThrough`, so every finished chunk is in the operating system's hands)."""
MESSAGE_RECORD_BYTES = 31
"""An MCAP Message record around its data: opcode 1, length 8, channel id 2, sequence 4, log and
publish time 8 each (MCAP spec, Message (op=0x05))."""


class WrittenThrough:
    """A file whose every write reaches the operating system at once. The MCAP writer writes to
    its stream only when it finishes a record outside a chunk or a whole chunk (with its message
    index), so a finished chunk never waits in a user-space buffer that a SIGKILL would lose.
    (Not a RawIOBase: `mcap.writer.Writer` wraps those in a BufferedWriter of its own, which it
    never flushes.)"""

    def __init__(self, path: Path):
        self._file = open(path, "wb")

    def write(self, data) -> int:
        written = self._file.write(data)
        self._file.flush()
        return written

    def tell(self) -> int:
        return self._file.tell()

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def start_writer(stream, library: str) -> Writer:
    writer = Writer(stream, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
    writer.start(profile=Profile.ROS2, library=library)
    return writer


class RunWriter:
    """Writes one run. `write(topic, log_time_ns, cdr)` for every message; `close()` at the end."""

    def __init__(self, run_dir: Path, scenario_text: str, facts: dict[str, str], topics: dict[str, str]):
        """`topics`: topic name → type ('nav_msgs/msg/Odometry'), all registered up front."""
        self.run_dir = Path(run_dir)
        if self.run_dir.exists() and (any(self.run_dir.glob("*.mcap")) or (self.run_dir / "metadata.yaml").exists()):
            raise RecordingError(f"run directory {self.run_dir} already holds a recording: refusing to overwrite it")
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.run_dir / f"{self.run_dir.name}_0.mcap"
        self._file = WrittenThrough(self.mcap_path)
        self._writer = start_writer(self._file, "uavswarm")
        self._writer.add_metadata("rosbag2", {"ROS_DISTRO": ROS_DISTRO})
        self._writer.add_metadata("uavswarm", {k: str(v) for k, v in facts.items()})
        now = time.time_ns()
        self._writer.add_attachment(now, now, "scenario.yaml", "application/yaml", scenario_text.encode())
        self.types = dict(topics)
        schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        for topic, type_name in topics.items():
            if type_name not in schemas:
                schemas[type_name] = self._writer.register_schema(type_name, SchemaEncoding.ROS2, msgdef_text(type_name).encode())
            self._channels[topic] = self._writer.register_channel(
                topic, MessageEncoding.CDR, schemas[type_name],
                {"offered_qos_profiles": QOS_PROFILE_YAML, "topic_type_hash": ""})
        self.counts: Counter[str] = Counter()
        self.first_ns: int | None = None
        self.last_ns = 0
        self.closed = False

    def write(self, topic: str, log_time_ns: int, cdr: bytes) -> None:
        channel = self._channels.get(topic)
        if channel is None:
            raise RecordingError(f"topic {topic} was not registered with the recording")
        self.counts[topic] += 1
        self._writer.add_message(channel, log_time_ns, bytes(cdr), log_time_ns, self.counts[topic])
        self.first_ns = log_time_ns if self.first_ns is None else min(self.first_ns, log_time_ns)
        self.last_ns = max(self.last_ns, log_time_ns)

    def add_facts(self, name: str, facts: dict[str, str]) -> None:
        self._writer.add_metadata(name, {k: str(v) for k, v in facts.items()})

    def close(self) -> Path:
        if self.closed:
            return self.run_dir
        self._writer.finish()
        self._file.close()
        self._write_bag_metadata()
        self.closed = True
        return self.run_dir

    def _write_bag_metadata(self) -> None:
        write_bag_metadata(self.run_dir, self.mcap_path.name, self.types, self.counts, self.first_ns, self.last_ns)


def write_bag_metadata(run_dir: Path, mcap_name: str, types: dict[str, str], counts: Counter, first_ns: int | None, last_ns: int) -> None:
    """rosbag2's `metadata.yaml` (version 9, as Jazzy writes it), written atomically."""
    start = first_ns or 0
    duration = last_ns - start if first_ns is not None else 0
    total = sum(counts.values())
    info = {
        "version": 9, "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration}, "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t, "type": types[t], "serialization_format": "cdr",
                                "offered_qos_profiles": QOS_PROFILE_YAML, "type_description_hash": ""},
             "message_count": counts[t]} for t in types],
        "compression_format": "", "compression_mode": "",
        "relative_file_paths": [mcap_name],
        "files": [{"path": mcap_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": total}],
        "custom_data": {}, "ros_distro": ROS_DISTRO,
    }
    tmp = Path(run_dir) / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
    tmp.replace(Path(run_dir) / "metadata.yaml")


def recover(run: str | Path) -> Path:
    """Rewrite a recording that was not closed (its recorder was killed) into a complete one.

    Reads the damaged file record by record up to the first unreadable byte, writes what it
    read (schemas, channels, messages, attachments, metadata) to a new MCAP with an index and
    summary, plus `metadata.yaml`, and keeps the original beside it as `<name>.incomplete`.
    What the recorder had flushed to disk is kept; only the unflushed tail of the last chunk is
    lost. Returns the run directory.
    """
    from mcap.records import Attachment, Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    damaged = mcap_path_of(run)
    run_dir = damaged.parent
    kept = damaged.with_name(damaged.name + ".incomplete")
    if kept.exists():
        raise RecordingError(f"{kept} exists: an earlier recovery was interrupted; move it back to {damaged.name} to retry")
    partial = damaged.with_name(damaged.name + ".recovering")
    schemas, channels = {}, {}
    counts: Counter[str] = Counter()
    first_ns, last_ns = None, 0
    with open(damaged, "rb") as src, open(partial, "wb") as dst:
        writer = start_writer(dst, "uavswarm (recovered)")
        try:
            for record in StreamReader(src).records:
                if isinstance(record, Schema) and record.id not in schemas:
                    schemas[record.id] = (record, writer.register_schema(record.name, record.encoding, record.data))
                elif isinstance(record, Channel) and record.id not in channels:
                    channels[record.id] = (record, writer.register_channel(
                        record.topic, record.message_encoding, schemas[record.schema_id][1], record.metadata))
                elif isinstance(record, Message) and record.channel_id in channels:
                    writer.add_message(channels[record.channel_id][1], record.log_time, record.data, record.publish_time, record.sequence)
                    counts[channels[record.channel_id][0].topic] += 1
                    first_ns = record.log_time if first_ns is None else min(first_ns, record.log_time)
                    last_ns = max(last_ns, record.log_time)
                elif isinstance(record, Attachment):
                    writer.add_attachment(record.create_time, record.log_time, record.name, record.media_type, record.data)
                elif isinstance(record, Metadata):
                    writer.add_metadata(record.name, record.metadata)
        except Exception:  # noqa: BLE001 - whatever the torn tail raises (EOF, bad opcode, short struct), it ends the readable part
            pass
        writer.add_metadata("uavswarm.recovered", {"from": kept.name, "messages": str(sum(counts.values()))})
        writer.finish()
    damaged.replace(kept)
    partial.replace(damaged)
    types = {channel.topic: schemas[channel.schema_id][0].name for channel, _ in channels.values()}
    write_bag_metadata(run_dir, damaged.name, types, counts, first_ns, last_ns)
    return run_dir


def mcap_path_of(run: str | Path) -> Path:
    """A run directory or an .mcap file → the .mcap file."""
    run = Path(run)
    if run.is_file() and run.suffix == ".mcap":
        return run
    if run.is_dir():
        found = sorted(run.glob("*.mcap"))
        if found:
            return found[0]
    raise RecordingError(f"{run}: not an .mcap file nor a run directory holding one")


def read_raw(run: str | Path) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, type, log_time_ns, cdr bytes) of every message, in log-time order."""
    with open(mcap_path_of(run), "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            yield channel.topic, schema.name, message.log_time, message.data


def read_metadata(run: str | Path) -> dict[str, dict[str, str]]:
    path = mcap_path_of(run)
    try:
        with open(path, "rb") as f:
            return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    except McapError as err:
        raise RecordingError(f"{path}: unreadable MCAP ({type(err).__name__}: {err}); "
                             f"if its recorder was killed, `uavswarm recover` completes it") from None


def read_attachment(run: str | Path, name: str) -> bytes:
    with open(mcap_path_of(run), "rb") as f:
        for attachment in make_reader(f).iter_attachments():
            if attachment.name == name:
                return attachment.data
    raise RecordingError(f"{run}: no attachment {name}")
