"""Every message of an MCAP file in mcap's log-time order, fast: the chunks found through the
file's summary, read with mcap's own record parser (`Chunk.read`), decompressed as mcap does,
and their Message records cut out with `struct`.

Why not `McapReader.iter_messages`: it builds a `Message` dataclass per record through a
`ReadDataStream` that reads each field with its own `read` and `struct.unpack` call (and a heap
entry per message in log-time order); on a 16-aircraft recording that is most of `stats`' time.
mcap's Python package has no faster public path to the records inside a chunk (`breakup_chunk`
and `StreamReader` parse the same way), so the records of a chunk are walked here.

The layout, from the MCAP specification (https://mcap.dev/spec, "Records"): a record is an opcode
(uint8) and a length (uint64) followed by that many bytes; a Message record (op 0x05) holds
channel_id uint16, sequence uint32, log_time uint64, publish_time uint64, then its data to the
record's end; a Chunk's `records` are such records (Schema, Channel and Message; readers skip
opcodes they do not know), compressed as its `compression` names: "zstd", "lz4" (an LZ4 frame)
or "" (none). All integers little-endian. CRCs are not checked (mcap's reader does not by default).

Order: mcap's log-time order is by log time, ties by the chunk's offset in the file and then by
place in the chunk (`mcap._message_queue`); reading chunks by offset and sorting stably by log
time gives exactly that. A file without chunk indexes in a summary (one not closed, or not
chunked) is left to `iter_messages`, which reads it linearly as before.
"""
from __future__ import annotations

import io
import struct
from operator import itemgetter
from typing import IO, Optional

from mcap.data_stream import ReadDataStream
from mcap.exceptions import UnsupportedCompressionError
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Schema

MESSAGE_OPCODE = 0x05
RECORD_PREFIX = struct.Struct("<BQ")  # opcode, length
MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel_id, sequence, log_time, publish_time
CHUNK_RECORD_OFFSET = RECORD_PREFIX.size  # a chunk index points at the chunk's opcode; its fields follow the prefix
_log_time = itemgetter(0)


class McapLayoutError(ValueError):
    """A chunk whose records do not add up to its size, or a message on a channel the summary lacks."""


def messages_in_log_time_order(stream: IO[bytes]) -> tuple[dict[int, tuple[Optional[Schema], Channel]], list[tuple[int, int, bytes]]]:
    """(channel id → (schema, channel), [(log_time, channel id, data)] in mcap's log-time order)."""
    reader = make_reader(stream)
    summary = reader.get_summary()
    if summary is None or not summary.chunk_indexes:
        return _linear(reader)
    channels = {cid: (summary.schemas.get(c.schema_id), c) for cid, c in summary.channels.items()}
    messages: list[tuple[int, int, bytes]] = []
    for index in sorted(summary.chunk_indexes, key=lambda i: i.chunk_start_offset):
        stream.seek(index.chunk_start_offset + CHUNK_RECORD_OFFSET, io.SEEK_SET)
        _append_messages(chunk_records(Chunk.read(ReadDataStream(stream))), messages)
    unknown = {cid for _, cid, _ in messages} - channels.keys()
    if unknown:
        raise McapLayoutError(f"messages on channel(s) {sorted(unknown)}, which the summary does not list")
    messages.sort(key=_log_time)
    return channels, messages


def chunk_records(chunk: Chunk) -> bytes:
    """A chunk's records, decompressed as mcap's `get_chunk_data_stream` does."""
    if chunk.compression == "zstd":
        import zstandard

        data = zstandard.decompress(chunk.data, chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        import lz4.frame

        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise UnsupportedCompressionError(chunk.compression)
    if len(data) != chunk.uncompressed_size:
        raise McapLayoutError(f"chunk of {len(data)} bytes decompressed, its header says {chunk.uncompressed_size}")
    return data


def _append_messages(records: bytes, out: list) -> None:
    """The Message records of `records` as (log_time, channel id, data), in order, onto `out`."""
    unpack_prefix, unpack_message, head = RECORD_PREFIX.unpack_from, MESSAGE_HEAD.unpack_from, MESSAGE_HEAD.size
    offset, end = 0, len(records)
    while offset < end:
        if end - offset < RECORD_PREFIX.size:
            raise McapLayoutError(f"{end - offset} stray bytes at the end of a chunk's records")
        opcode, length = unpack_prefix(records, offset)
        stop = offset + RECORD_PREFIX.size + length
        if stop > end:
            raise McapLayoutError(f"a record (opcode {opcode:#04x}) of {length} bytes runs past its chunk's end")
        if opcode == MESSAGE_OPCODE:
            if stop - offset < head:
                raise McapLayoutError(f"a Message record of {length} bytes: shorter than its fixed fields")
            _, _, channel_id, _, log_time, _ = unpack_message(records, offset)
            out.append((log_time, channel_id, records[offset + head:stop]))
        offset = stop


def _linear(reader) -> tuple[dict, list]:
    channels, messages = {}, []
    for schema, channel, message in reader.iter_messages(log_time_order=True):
        channels.setdefault(channel.id, (schema, channel))
        messages.append((message.log_time, channel.id, message.data))
    return channels, messages
