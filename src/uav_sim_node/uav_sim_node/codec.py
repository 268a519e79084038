"""The swarm's messages to and from their CDR bytes with struct and numpy: no rclpy, no message objects.

Bytes as `rclpy.serialization.serialize_message` (Fast CDR) writes them: little-endian plain CDR
(XCDR1; OMG DDS-XTypes 1.3 §7.4.3, after CORBA 3.3 part 2 §9.3):
- a 4-byte encapsulation header `00 01 00 00` (CDR_LE, no options; XTypes §7.6.3.1.2), then the body;
- every primitive aligned to its own size (1, 4 or 8 bytes), offsets counted from the body's start;
- a string: uint32 byte count including a NUL terminator, the UTF-8 bytes, the NUL;
- a sequence: uint32 element count, then the elements; a sequence of primitives is aligned to its
  element size even when it is empty (Fast CDR pads an empty uint64 sequence to 8 bytes);
- a nested message adds no alignment of its own: each of its members aligns itself.
We write padding as zeros; rclpy leaves it uninitialised, so a reader never looks at it.

Decoded messages are named tuples (`codec_types`) of plain Python values mirroring the ROS types (a stamp keeps
`.sec` and `.nanosec`, as `builtin_interfaces/Time` does); covariances are read-only 6×6 arrays.
Decoders take bytes or any bytes-like object, and are stricter than rclpy (which reads a string up
to its first NUL, takes a count of 0 as empty, and replaces bytes that are not UTF-8): a string
without its NUL, with a NUL inside or not UTF-8, a short or over-long message, or another
encapsulation is a `CodecError`. Up to 3 bytes after the last field are accepted: XTypes §7.6.3.1.2
lets a writer pad the payload to a 4-byte boundary (counted in the options' last two bits, which
rclpy's serialiser leaves 0 and CycloneDDS sets).
"""
from __future__ import annotations

import struct
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .codec_types import (ZERO_COVARIANCE, DiagnosticArray, DiagnosticStatus, Header, KeyValue, MultiArrayDimension,  # noqa: F401
                          MultiArrayLayout, Odometry, Time, UInt64MultiArray, Vector3Stamped)

ENCAPSULATION = b"\x00\x01\x00\x00"
"""CDR_LE representation identifier and zero options: the first 4 bytes of every message."""

ODOMETRY = "nav_msgs/msg/Odometry"

_BODY = len(ENCAPSULATION)
_END_PADDING = 4
_ZEROS = bytes(8)
_U8 = struct.Struct("<B")
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
_VECTOR3 = struct.Struct("<3d")
_DIMENSION = struct.Struct("<II")
_FLOAT64 = np.dtype("<f8")


class CodecError(ValueError):
    """Bytes that are not the message they are decoded as, or a value the message cannot carry."""


# --- strings -------------------------------------------------------------------------------------


@lru_cache(maxsize=1024)
def _text(raw: bytes, field: str) -> str:
    """A CDR string's bytes, its NUL included → str (memoised: frame ids, names and keys repeat)."""
    if raw.find(b"\0") != len(raw) - 1:
        raise CodecError(f"{field} = {raw!r}: expected UTF-8 bytes ending in the one NUL")
    try:
        return str(raw[:-1], "utf-8")
    except UnicodeDecodeError as error:
        raise CodecError(f"{field} = {raw!r}: not UTF-8 ({error.reason})") from None


def _utf8(text: str, field: str) -> bytes:
    """A str → its UTF-8 bytes, without the NUL a CDR string adds."""
    if not isinstance(text, str) or "\0" in text:
        raise CodecError(f"{field} = {text!r}: expected a str without NUL characters")
    try:
        return text.encode()
    except UnicodeEncodeError as error:
        raise CodecError(f"{field} = {text!r}: not encodable as UTF-8 ({error.reason})") from None


# --- Odometry: one struct per layout -------------------------------------------------------------


class _OdometryLayout(NamedTuple):
    """An Odometry's layout, fixed by the byte counts (NULs included) of its two frame ids.

    `fields` reads and writes the whole message in one call: encapsulation identifier, stamp,
    each frame id's count and bytes with its NUL, position, orientation, pose covariance (288
    bytes), linear and angular velocity, twist covariance; padding skipped on reading, zeros on
    writing. `motion_at` is where the 85 doubles of pose and twist start (8-aligned);
    `frame_bytes` the offsets of the encapsulation identifier and of both frame ids (counts,
    bytes, NULs): what every message of one topic shares."""

    fields: struct.Struct
    motion_at: int
    frame_bytes: np.ndarray


_MOTION = {"position_m": (0, 3), "orientation_xyzw": (24, 4), "pose_covariance": (56, (6, 6)),
           "linear_velocity_mps": (344, 3), "angular_velocity_radps": (368, 3), "twist_covariance": (392, (6, 6))}
"""The 85 doubles after the frame ids, 8-aligned: pose (position, orientation, covariance), then
twist (linear, angular, covariance); name → (byte offset among them, shape)."""
_MOTION_FORMAT = "3d4d288s3d3d288s"
"""The same fields as struct codes, each covariance as its 288 raw bytes. Unpacked with the frame
ids: 0 identifier, 1-2 stamp, 3-4 and 5-6 count and bytes of each frame id, 7-9 position,
10-13 orientation, 14 pose covariance, 15-17 linear, 18-20 angular, 21 twist covariance."""
_FRAME_ID_COUNT_AT = _BODY + _TIME.size


@lru_cache(maxsize=64)
def _odometry_layout(frame_id_count: int, child_frame_id_count: int) -> _OdometryLayout:
    if frame_id_count == 0 or child_frame_id_count == 0:
        raise CodecError(f"frame id byte counts {frame_id_count}, {child_frame_id_count}: expected ≥ 1 (the NUL terminator counts)")
    frame_id_end = _FRAME_ID_COUNT_AT + 4 + frame_id_count
    child_at = _aligned(frame_id_end, 4)
    child_end = child_at + 4 + child_frame_id_count
    motion_at = _aligned(child_end, 8)
    fields = struct.Struct(f"<2s2xiI I{frame_id_count}s{child_at - frame_id_end}x "
                           f"I{child_frame_id_count}s{motion_at - child_end}x {_MOTION_FORMAT}")
    frame_bytes = np.r_[0:2, _FRAME_ID_COUNT_AT:frame_id_end, child_at:child_end]
    frame_bytes.flags.writeable = False
    return _OdometryLayout(fields, motion_at, frame_bytes)


def _odometry_layout_of(data: bytes) -> _OdometryLayout:
    try:
        (frame_id_count,) = _U32.unpack_from(data, _FRAME_ID_COUNT_AT)
        (child_frame_id_count,) = _U32.unpack_from(data, _aligned(_FRAME_ID_COUNT_AT + 4 + frame_id_count, 4))
    except struct.error:
        raise CodecError(f"{len(data)} bytes end inside the frame ids") from None
    layout = _odometry_layout(frame_id_count, child_frame_id_count)
    if not 0 <= len(data) - layout.fields.size < _END_PADDING:
        raise CodecError(f"{len(data)} bytes: expected {layout.fields.size} (+ ≤ 3 of padding) "
                         f"for frame ids of {frame_id_count} and {child_frame_id_count} bytes")
    return layout


def _covariance(raw: bytes) -> np.ndarray:
    return np.ndarray((6, 6), _FLOAT64, raw)


def decode_odometry(data: bytes) -> Odometry:
    """nav_msgs/Odometry CDR bytes → stamp, frame ids, pose, twist and both covariances."""
    _check_encapsulation(data, ODOMETRY)
    try:
        v = _odometry_layout_of(data).fields.unpack_from(data)
        return Odometry(Header(Time(v[1], v[2]), _text(v[4], "header.frame_id")), _text(v[6], "child_frame_id"),
                        v[7:10], v[10:14], v[15:18], v[18:21], _covariance(v[14]), _covariance(v[21]))
    except CodecError as error:
        raise CodecError(f"{ODOMETRY}: {error}") from None


def encode_odometry(msg: Odometry) -> bytes:
    frame_id = _utf8(msg.header.frame_id, "header.frame_id")
    child_frame_id = _utf8(msg.child_frame_id, "child_frame_id")
    layout = _odometry_layout(len(frame_id) + 1, len(child_frame_id) + 1)
    try:
        return layout.fields.pack(
            ENCAPSULATION[:2], *msg.header.stamp, len(frame_id) + 1, frame_id, len(child_frame_id) + 1, child_frame_id,
            *msg.position_m, *msg.orientation_xyzw, _covariance_bytes(msg.pose_covariance, "pose_covariance"),
            *msg.linear_velocity_mps, *msg.angular_velocity_radps, _covariance_bytes(msg.twist_covariance, "twist_covariance"))
    except (struct.error, TypeError):
        _diagnose_odometry(msg)
        raise


def _diagnose_odometry(msg: Odometry) -> None:
    """Raise the `CodecError` that names the field the one-call pack could not take."""
    _put_fixed(bytearray(ENCAPSULATION), _TIME, 4, msg.header.stamp, "header.stamp")
    for name, count in (("position_m", 3), ("orientation_xyzw", 4), ("linear_velocity_mps", 3), ("angular_velocity_radps", 3)):
        _put_fixed(bytearray(ENCAPSULATION), struct.Struct(f"<{count}d"), 8, getattr(msg, name), name)


_ZERO_COVARIANCE_BYTES = ZERO_COVARIANCE.tobytes()


def _covariance_bytes(covariance, field: str) -> bytes:
    """Row-major 6×6 (or its 36 floats) → 288 bytes."""
    if covariance is ZERO_COVARIANCE:  # the default: no conversion
        return _ZERO_COVARIANCE_BYTES
    try:
        values = np.asarray(covariance, dtype=_FLOAT64)
    except (TypeError, ValueError) as error:
        raise CodecError(f"{field}: {error}: expected 6×6 floats") from None
    if values.shape not in ((6, 6), (36,)):
        raise CodecError(f"{field}: shape {values.shape}: expected (6, 6) or (36,)")
    return values.tobytes()


# --- the other messages: read and written field by field ------------------------------------------
# A field's name is the path below its sequence element; each sequence prefixes its element's
# index only when an error passes through it, so a message without errors builds no names.


def _aligned(offset: int, size: int) -> int:
    """`offset` (into the message) moved up to the next multiple of `size` counted from the body's start."""
    return offset + (_BODY - offset) % size


def _fixed_at(data: bytes, offset: int, layout: struct.Struct, alignment: int, field: str) -> tuple[tuple, int]:
    """Primitives of one `alignment` (their size) laid out as `layout`, and the offset after them."""
    offset += (_BODY - offset) % alignment
    try:
        return layout.unpack_from(data, offset), offset + layout.size
    except struct.error:
        raise CodecError(f"{field}: {layout.size} bytes at offset {offset} of a {len(data)}-byte message") from None


def _string_at(data: bytes, offset: int, field: str) -> tuple[str, int]:
    """The string whose count is at (or aligns up to) `offset`, and the offset after its NUL."""
    offset += (_BODY - offset) % 4
    try:
        (count,) = _U32.unpack_from(data, offset)
    except struct.error:
        raise CodecError(f"{field}: byte count at offset {offset} of a {len(data)}-byte message") from None
    end = offset + 4 + count
    raw = data[offset + 4:end]
    if count == 0 or len(raw) < count:
        raise CodecError(f"{field}: byte count {count} at offset {offset} of a {len(data)}-byte message: "
                         "expected ≥ 1 (the NUL counts) and within the message")
    return _text(raw, field), end


def _count_at(data: bytes, offset: int, element_bytes: int, field: str) -> tuple[int, int]:
    """A sequence's element count, checked against the bytes left (each element takes ≥ `element_bytes`)."""
    (count,), offset = _fixed_at(data, offset, _U32, 4, field)
    if count * element_bytes > len(data) - offset:
        raise CodecError(f"{field}: {count} elements announced at offset {offset - 4}, only {len(data) - offset} bytes follow")
    return count, offset


def _sequence_at(data: bytes, offset: int, element_at, element_bytes: int, field: str) -> tuple[tuple, int]:
    """A sequence of messages, each read by `element_at(data, offset) -> (element, offset)`."""
    count, offset = _count_at(data, offset, element_bytes, field)
    elements = []
    for i in range(count):
        try:
            element, offset = element_at(data, offset)
        except CodecError as error:
            raise CodecError(f"{field}[{i}].{error}") from None
        elements.append(element)
    return tuple(elements), offset


def _header_at(data: bytes, offset: int) -> tuple[Header, int]:
    stamp, offset = _fixed_at(data, offset, _TIME, 4, "header.stamp")
    frame_id, offset = _string_at(data, offset, "header.frame_id")
    return Header(Time._make(stamp), frame_id), offset


def _vector3_stamped_at(data: bytes, offset: int) -> tuple[Vector3Stamped, int]:
    header, offset = _header_at(data, offset)
    vector, offset = _fixed_at(data, offset, _VECTOR3, 8, "vector")
    return Vector3Stamped(header, vector), offset


def _dimension_at(data: bytes, offset: int) -> tuple[MultiArrayDimension, int]:
    label, offset = _string_at(data, offset, "label")
    (size, stride), offset = _fixed_at(data, offset, _DIMENSION, 4, "size, stride")
    return MultiArrayDimension(label, size, stride), offset


def _uint64_multi_array_at(data: bytes, offset: int) -> tuple[UInt64MultiArray, int]:
    dims, offset = _sequence_at(data, offset, _dimension_at, 16, "layout.dim")  # ≥ 16 bytes: empty label, padding, size, stride
    (data_offset,), offset = _fixed_at(data, offset, _U32, 4, "layout.data_offset")
    count, offset = _count_at(data, offset, 8, "data")
    values, offset = _fixed_at(data, offset, _uint64s(count), 8, "data")
    return UInt64MultiArray(values, MultiArrayLayout(dims, data_offset)), offset


@lru_cache(maxsize=64)
def _uint64s(count: int) -> struct.Struct:
    return struct.Struct(f"<{count}Q")


def _clock_at(data: bytes, offset: int) -> tuple[Time, int]:
    stamp, offset = _fixed_at(data, offset, _TIME, 4, "clock")
    return Time._make(stamp), offset


def _key_value_at(data: bytes, offset: int) -> tuple[KeyValue, int]:
    key, offset = _string_at(data, offset, "key")
    value, offset = _string_at(data, offset, "value")
    return KeyValue(key, value), offset


def _status_at(data: bytes, offset: int) -> tuple[DiagnosticStatus, int]:
    (level,), offset = _fixed_at(data, offset, _U8, 1, "level")
    name, offset = _string_at(data, offset, "name")
    message, offset = _string_at(data, offset, "message")
    hardware_id, offset = _string_at(data, offset, "hardware_id")
    values, offset = _sequence_at(data, offset, _key_value_at, 13, "values")  # ≥ 13 bytes: two empty strings, padding
    return DiagnosticStatus(level, name, message, hardware_id, values), offset


def _diagnostic_array_at(data: bytes, offset: int) -> tuple[DiagnosticArray, int]:
    header, offset = _header_at(data, offset)
    statuses, offset = _sequence_at(data, offset, _status_at, 29, "status")  # ≥ 29 bytes: level, 3 empty strings, padding, count
    return DiagnosticArray(header, statuses), offset


def _check_encapsulation(data: bytes, type_name: str) -> None:
    if data[:2] != ENCAPSULATION[:2]:
        raise CodecError(f"{type_name}: encapsulation {bytes(data[:4]).hex(' ')}: expected {ENCAPSULATION.hex(' ')} (little-endian plain CDR)")


def _decode(data: bytes, type_name: str, parse):
    """`parse(data, offset) -> (message, end)` over the whole of `data`, with the envelope checked."""
    data = bytes(data)  # the same object if bytes already; slices of it are then hashable bytes
    _check_encapsulation(data, type_name)
    try:
        message, end = parse(data, _BODY)
    except CodecError as error:
        raise CodecError(f"{type_name}: {error}") from None
    if len(data) - end >= _END_PADDING:
        raise CodecError(f"{type_name}: {len(data) - end} bytes after the message's end at offset {end}: expected at most 3 of padding")
    return message


def decode_vector3_stamped(data: bytes) -> Vector3Stamped:
    return _decode(data, "geometry_msgs/msg/Vector3Stamped", _vector3_stamped_at)


def decode_uint64_multi_array(data: bytes) -> UInt64MultiArray:
    return _decode(data, "std_msgs/msg/UInt64MultiArray", _uint64_multi_array_at)


def decode_clock(data: bytes) -> Time:
    """rosgraph_msgs/Clock → its one field, the clock's time."""
    return _decode(data, "rosgraph_msgs/msg/Clock", _clock_at)


def decode_header(data: bytes) -> Header:
    return _decode(data, "std_msgs/msg/Header", _header_at)


def decode_diagnostic_array(data: bytes) -> DiagnosticArray:
    return _decode(data, "diagnostic_msgs/msg/DiagnosticArray", _diagnostic_array_at)


def _put_fixed(out: bytearray, layout: struct.Struct, alignment: int, values, field: str) -> None:
    """Primitives of one `alignment` (their size) laid out as `layout`."""
    out += _ZEROS[:(_BODY - len(out)) % alignment]
    try:
        out += layout.pack(*values)
    except (struct.error, TypeError) as error:
        raise CodecError(f"{field} = {values!r}: expected {layout.format[1:]} in struct format ({error})") from None


def _put_string(out: bytearray, text: str, field: str) -> None:
    raw = _utf8(text, field)
    out += _ZEROS[:(_BODY - len(out)) % 4]
    out += _U32.pack(len(raw) + 1)
    out += raw
    out += b"\0"


def _put_sequence(out: bytearray, elements, put_element, field: str) -> None:
    """A sequence of messages, each written by `put_element(out, element)`."""
    _put_fixed(out, _U32, 4, (len(elements),), field)
    for i, element in enumerate(elements):
        try:
            put_element(out, element)
        except CodecError as error:
            raise CodecError(f"{field}[{i}].{error}") from None


def _put_header(out: bytearray, header: Header) -> None:
    _put_fixed(out, _TIME, 4, header.stamp, "header.stamp")
    _put_string(out, header.frame_id, "header.frame_id")


def encode_vector3_stamped(msg: Vector3Stamped) -> bytes:
    out = bytearray(ENCAPSULATION)
    _put_header(out, msg.header)
    _put_fixed(out, _VECTOR3, 8, msg.vector, "vector")
    return bytes(out)


def _put_dimension(out: bytearray, dim: MultiArrayDimension) -> None:
    _put_string(out, dim.label, "label")
    _put_fixed(out, _DIMENSION, 4, (dim.size, dim.stride), "size, stride")


def encode_uint64_multi_array(msg: UInt64MultiArray) -> bytes:
    out = bytearray(ENCAPSULATION)
    _put_sequence(out, msg.layout.dim, _put_dimension, "layout.dim")
    _put_fixed(out, _U32, 4, (msg.layout.data_offset,), "layout.data_offset")
    data = tuple(msg.data)
    _put_fixed(out, _U32, 4, (len(data),), "data count")
    _put_fixed(out, _uint64s(len(data)), 8, data, "data")
    return bytes(out)


def encode_clock(clock: Time) -> bytes:
    """The clock's time → rosgraph_msgs/Clock bytes."""
    out = bytearray(ENCAPSULATION)
    _put_fixed(out, _TIME, 4, clock, "clock")
    return bytes(out)


def encode_header(header: Header) -> bytes:
    out = bytearray(ENCAPSULATION)
    _put_header(out, header)
    return bytes(out)


def _put_key_value(out: bytearray, pair: KeyValue) -> None:
    _put_string(out, pair.key, "key")
    _put_string(out, pair.value, "value")


def _put_status(out: bytearray, status: DiagnosticStatus) -> None:
    _put_fixed(out, _U8, 1, (status.level,), "level")
    _put_string(out, status.name, "name")
    _put_string(out, status.message, "message")
    _put_string(out, status.hardware_id, "hardware_id")
    _put_sequence(out, status.values, _put_key_value, "values")


def encode_diagnostic_array(msg: DiagnosticArray) -> bytes:
    out = bytearray(ENCAPSULATION)
    _put_header(out, msg.header)
    _put_sequence(out, msg.status, _put_status, "status")
    return bytes(out)


DECODERS = {
    ODOMETRY: decode_odometry,
    "geometry_msgs/msg/Vector3Stamped": decode_vector3_stamped,
    "std_msgs/msg/UInt64MultiArray": decode_uint64_multi_array,
    "rosgraph_msgs/msg/Clock": decode_clock,
    "std_msgs/msg/Header": decode_header,
    "diagnostic_msgs/msg/DiagnosticArray": decode_diagnostic_array,
}
"""ROS type name (as an MCAP channel's schema names it) → decoder."""

ENCODERS = {
    ODOMETRY: encode_odometry,
    "geometry_msgs/msg/Vector3Stamped": encode_vector3_stamped,
    "std_msgs/msg/UInt64MultiArray": encode_uint64_multi_array,
    "rosgraph_msgs/msg/Clock": encode_clock,
    "std_msgs/msg/Header": encode_header,
    "diagnostic_msgs/msg/DiagnosticArray": encode_diagnostic_array,
}
