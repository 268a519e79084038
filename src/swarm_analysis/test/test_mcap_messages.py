"""swarm_analysis.mcap_messages against mcap's own reader: the same (topic, log time, data) in the
same order as `iter_messages(log_time_order=True)` on random files (several channels, log
times out of order with ties, payloads of odd sizes down to empty, chunks from a few records to
one, zstd, lz4 or no compression); and the reader on what a killed recorder leaves: refused with
the `recover` hint as before, then read after `recover` as mcap_ros2 decodes it."""
from __future__ import annotations

import io
import struct
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from swarm_analysis.mcap_messages import McapLayoutError, _append_messages, messages_in_log_time_order
from swarm_analysis.reader import read_recording
from uav_sim_node import wire
from uav_sim_node.recording import RecordingError, RunWriter, recover
from uav_sim_node.runner import run_facts, run_topics

from test_reader import SCENARIO, assert_same

TOPICS = ("/a", "/b", "/c")
messages_st = st.lists(st.tuples(st.sampled_from(range(len(TOPICS))), st.integers(0, 40), st.binary(max_size=300)), max_size=200)


def mcap_bytes(messages, compression: CompressionType, chunk_size: int) -> bytes:
    buffer = io.BytesIO()
    writer = Writer(buffer, chunk_size=chunk_size, compression=compression)
    writer.start()
    schema = writer.register_schema("s", "ros2msg", b"")
    channels = [writer.register_channel(topic, "cdr", schema) for topic in TOPICS]
    for sequence, (channel, log_time, data) in enumerate(messages):
        writer.add_message(channels[channel], log_time, data, log_time, sequence)
    writer.finish()
    return buffer.getvalue()


def by_mcap(stream) -> list:
    return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(stream).iter_messages(log_time_order=True)]


def by_chunks(stream) -> list:
    channels, messages = messages_in_log_time_order(stream)
    return [(channels[cid][1].topic, log_time, data) for log_time, cid, data in messages]


@settings(max_examples=60, deadline=None)
@given(messages_st, st.sampled_from([CompressionType.ZSTD, CompressionType.LZ4, CompressionType.NONE]), st.integers(64, 20_000))
def test_the_chunk_walk_gives_what_mcaps_reader_gives(messages, compression, chunk_size):
    data = mcap_bytes(messages, compression, chunk_size)
    expected = by_mcap(io.BytesIO(data))
    assert len(expected) == len(messages)
    assert by_chunks(io.BytesIO(data)) == expected


def test_a_record_running_past_its_chunk_is_refused():
    record = struct.pack("<BQHIQQ", 0x05, 22 + 10, 1, 0, 5, 5) + b"\0" * 4  # claims 10 bytes of data, holds 4
    with pytest.raises(McapLayoutError, match="runs past its chunk's end"):
        _append_messages(record, [])


def unfinished_recording(run_dir: Path) -> Path:
    """What a SIGKILLed recorder leaves: finished chunks on disk, no summary, no footer (the
    writer is never finished; its file is written through, see `recording.WrittenThrough`)."""
    writer = RunWriter(run_dir, SCENARIO.source, run_facts(SCENARIO, "inprocess"), run_topics(SCENARIO))
    for k in range(3000):  # a few chunks of 256 KiB
        for aircraft in SCENARIO.ids:
            msg = wire.odometry(aircraft, 0.02 * k, (float(k), 2.0, 100.0), (12.0, 1.0, 0.5), 0.1, 0.05, 0.3)
            writer.write(f"/{aircraft}/state", 20_000_000 * k, wire.serialize_message(msg))
    return run_dir


def test_an_unfinished_recording_is_refused_with_the_recover_hint_then_reads_once_recovered(tmp_path):
    run = unfinished_recording(tmp_path / "killed")
    with pytest.raises(RecordingError, match="uavswarm recover"):
        read_recording(run)
    recover(run)
    got = assert_same(run)
    counts = dict(got["counts"])
    assert set(counts) == {"/uav1/state", "/uav2/state"}
    assert 0 < counts["/uav2/state"] <= counts["/uav1/state"] <= counts["/uav2/state"] + 1 < 3000  # written in turns; the chunk being filled is lost
    assert [x for x, _, _ in got["tracks"]["uav1"][1]] == [float(k) for k in range(counts["/uav1/state"])]  # what was kept is a prefix
