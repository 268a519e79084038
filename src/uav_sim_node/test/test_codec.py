"""uav_sim_node.codec against rclpy's Fast CDR serialisation, over random messages.

The oracle for "which bytes are padding" is independent of the codec: a walk over rclpy's own
type description of each message (`SLOT_TYPES`), applying the XCDR1 alignment rules; it must
account for every byte rclpy writes. rclpy leaves padding uninitialised, so its bytes and ours
are compared on the other bytes only, and ours must be zero there. Values are compared bit for
bit (floats and arrays as their IEEE bytes: −0.0, NaN payloads and subnormals included).
"""
from __future__ import annotations

import math
import struct
import sys
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pytest
from builtin_interfaces.msg import Time as RosTime
from diagnostic_msgs.msg import DiagnosticArray as RosDiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus as RosDiagnosticStatus
from diagnostic_msgs.msg import KeyValue as RosKeyValue
from geometry_msgs.msg import Vector3Stamped as RosVector3Stamped
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry as RosOdometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock as RosClock
from rosidl_parser.definition import AbstractSequence, AbstractString, Array, BasicType, NamespacedType
from std_msgs.msg import Header as RosHeader
from std_msgs.msg import MultiArrayDimension as RosMultiArrayDimension
from std_msgs.msg import UInt64MultiArray as RosUInt64MultiArray

from uav_sim_node import codec, codec_batch
from uav_sim_node.codec import (CodecError, DiagnosticArray, DiagnosticStatus, Header, KeyValue, MultiArrayDimension,
                                MultiArrayLayout, Odometry, Time, UInt64MultiArray, Vector3Stamped)

PROPERTY = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# --- the padding oracle: XCDR1 alignment over rclpy's type description -----------------------------

PRIMITIVE_BYTES = {"double": 8, "int64": 8, "uint64": 8, "float": 4, "int32": 4, "uint32": 4, "int16": 2, "uint16": 2,
                   "int8": 1, "uint8": 1, "octet": 1, "char": 1, "boolean": 1}


class MeaningfulBytes:
    """Walks a message as Fast CDR lays it out: True for each byte that carries data, False for padding."""

    def __init__(self):
        self.flags = [True] * 4  # encapsulation header

    def align(self, size: int) -> None:
        while (len(self.flags) - 4) % size:
            self.flags.append(False)

    def data(self, size: int) -> None:
        self.flags += [True] * size

    def message(self, msg) -> None:
        for name, kind in zip(type(msg).get_fields_and_field_types(), type(msg).SLOT_TYPES, strict=True):
            self.value(kind, getattr(msg, name))

    def value(self, kind, value) -> None:
        if isinstance(kind, BasicType):
            self.align(PRIMITIVE_BYTES[kind.typename])
            self.data(PRIMITIVE_BYTES[kind.typename])
        elif isinstance(kind, AbstractString):
            self.align(4)
            self.data(4 + len(value.encode()) + 1)
        elif isinstance(kind, NamespacedType):
            self.message(value)
        elif isinstance(kind, Array):
            self.elements(kind.value_type, value)
        elif isinstance(kind, AbstractSequence):
            self.align(4)
            self.data(4)
            self.elements(kind.value_type, value)
        else:
            raise TypeError(f"no CDR rule for {kind!r}")

    def elements(self, kind, values) -> None:
        if isinstance(kind, BasicType):  # aligned even when empty: Fast CDR's serialize_array aligns first
            self.align(PRIMITIVE_BYTES[kind.typename])
            self.data(PRIMITIVE_BYTES[kind.typename] * len(values))
        else:
            for value in values:
                self.value(kind, value)


def meaningful_bytes(msg) -> np.ndarray:
    walk = MeaningfulBytes()
    walk.message(msg)
    return np.array(walk.flags)


# --- bit-level comparison ---------------------------------------------------------------------------


def bits(value):
    """A value with every float replaced by its IEEE bytes, so == compares bit for bit."""
    if isinstance(value, float):
        return ("float", struct.pack("<d", value))
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, tuple):
        return (type(value).__name__, tuple(bits(v) for v in value))
    assert isinstance(value, (int, str)) and not isinstance(value, bool), repr(value)
    return (type(value).__name__, value)


# --- random messages ---------------------------------------------------------------------------------


def float_of_bits(pattern: int) -> float:
    return struct.unpack("<d", struct.pack("<Q", pattern))[0]


SPECIAL_FLOATS = [0.0, -0.0, math.inf, -math.inf, math.nan, -math.nan, float_of_bits(0x7FF0000000000001),  # signalling NaN
                  float_of_bits(0x7FF8DEADBEEF0001), 5e-324, -5e-324, float_of_bits(0x000FFFFFFFFFFFFF),  # subnormals
                  sys.float_info.min, sys.float_info.max, -sys.float_info.max]
floats = st.one_of(st.integers(0, 2**64 - 1).map(float_of_bits), st.sampled_from(SPECIAL_FLOATS),
                   st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True))
texts = st.one_of(st.sampled_from(["", "world", "uav1/base_link", "é", "飞机/base_link", "🛩", "a" * 7]),
                  st.text(st.characters(codec="utf-8", exclude_characters="\0"), max_size=13))
uint32s = st.integers(0, 2**32 - 1)
times = st.builds(Time, st.integers(-2**31, 2**31 - 1), uint32s)
headers = st.builds(Header, times, texts)
vector3s = st.tuples(floats, floats, floats)
covariances = st.lists(floats, min_size=36, max_size=36).map(lambda v: np.array(v).reshape(6, 6))
odometries = st.builds(Odometry, headers, texts, vector3s, st.tuples(floats, floats, floats, floats), vector3s, vector3s,
                       covariances, covariances)
vector3_stampeds = st.builds(Vector3Stamped, headers, vector3s)
multi_array_layouts = st.builds(MultiArrayLayout, st.lists(st.builds(MultiArrayDimension, texts, uint32s, uint32s), max_size=3).map(tuple),
                                uint32s)
uint64_multi_arrays = st.builds(UInt64MultiArray, st.lists(st.integers(0, 2**64 - 1), max_size=40).map(tuple), multi_array_layouts)
statuses = st.builds(DiagnosticStatus, st.integers(0, 255), texts, texts, texts,
                     st.lists(st.builds(KeyValue, texts, texts), max_size=4).map(tuple))
diagnostic_arrays = st.builds(DiagnosticArray, headers, st.lists(statuses, max_size=4).map(tuple))


# --- the same values as rclpy messages, and back --------------------------------------------------------


def ros_time(t: Time) -> RosTime:
    return RosTime(sec=t.sec, nanosec=t.nanosec)


def ros_header(h: Header) -> RosHeader:
    return RosHeader(stamp=ros_time(h.stamp), frame_id=h.frame_id)


def ros_odometry(m: Odometry) -> RosOdometry:
    msg = RosOdometry(header=ros_header(m.header), child_frame_id=m.child_frame_id)
    pose, twist = msg.pose.pose, msg.twist.twist
    pose.position.x, pose.position.y, pose.position.z = m.position_m
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = m.orientation_xyzw
    twist.linear.x, twist.linear.y, twist.linear.z = m.linear_velocity_mps
    twist.angular.x, twist.angular.y, twist.angular.z = m.angular_velocity_radps
    msg.pose.covariance = m.pose_covariance.reshape(36)
    msg.twist.covariance = m.twist_covariance.reshape(36)
    return msg


def ros_vector3_stamped(m: Vector3Stamped) -> RosVector3Stamped:
    msg = RosVector3Stamped(header=ros_header(m.header))
    msg.vector.x, msg.vector.y, msg.vector.z = m.vector
    return msg


def ros_uint64_multi_array(m: UInt64MultiArray) -> RosUInt64MultiArray:
    msg = RosUInt64MultiArray(data=list(m.data))
    msg.layout.dim = [RosMultiArrayDimension(label=d.label, size=d.size, stride=d.stride) for d in m.layout.dim]
    msg.layout.data_offset = m.layout.data_offset
    return msg


def ros_diagnostic_array(m: DiagnosticArray) -> RosDiagnosticArray:
    return RosDiagnosticArray(header=ros_header(m.header), status=[
        RosDiagnosticStatus(level=bytes([s.level]), name=s.name, message=s.message, hardware_id=s.hardware_id,
                            values=[RosKeyValue(key=kv.key, value=kv.value) for kv in s.values]) for s in m.status])


def time_of(t: RosTime) -> Time:
    return Time(t.sec, t.nanosec)


def header_of(h: RosHeader) -> Header:
    return Header(time_of(h.stamp), h.frame_id)


def odometry_of(msg: RosOdometry) -> Odometry:
    pose, twist = msg.pose.pose, msg.twist.twist
    return Odometry(header_of(msg.header), msg.child_frame_id, (pose.position.x, pose.position.y, pose.position.z),
                    (pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w),
                    (twist.linear.x, twist.linear.y, twist.linear.z), (twist.angular.x, twist.angular.y, twist.angular.z),
                    np.asarray(msg.pose.covariance).reshape(6, 6), np.asarray(msg.twist.covariance).reshape(6, 6))


def vector3_stamped_of(msg: RosVector3Stamped) -> Vector3Stamped:
    return Vector3Stamped(header_of(msg.header), (msg.vector.x, msg.vector.y, msg.vector.z))


def uint64_multi_array_of(msg: RosUInt64MultiArray) -> UInt64MultiArray:
    dims = tuple(MultiArrayDimension(d.label, d.size, d.stride) for d in msg.layout.dim)
    return UInt64MultiArray(tuple(msg.data), MultiArrayLayout(dims, msg.layout.data_offset))


def diagnostic_array_of(msg: RosDiagnosticArray) -> DiagnosticArray:
    return DiagnosticArray(header_of(msg.header), tuple(
        DiagnosticStatus(s.level[0], s.name, s.message, s.hardware_id, tuple(KeyValue(kv.key, kv.value) for kv in s.values))
        for s in msg.status))


@dataclass(frozen=True)
class Case:
    """One message type: random values, their rclpy twin and back, our encoder and decoder."""

    ros_type: type
    values: st.SearchStrategy
    to_ros: Callable
    from_ros: Callable
    encode: Callable
    decode: Callable

    @property
    def name(self) -> str:
        return f"{self.ros_type.__module__.split('.')[0]}/msg/{self.ros_type.__name__}"


CASES = [
    Case(RosOdometry, odometries, ros_odometry, odometry_of, codec.encode_odometry, codec.decode_odometry),
    Case(RosVector3Stamped, vector3_stampeds, ros_vector3_stamped, vector3_stamped_of, codec.encode_vector3_stamped,
         codec.decode_vector3_stamped),
    Case(RosUInt64MultiArray, uint64_multi_arrays, ros_uint64_multi_array, uint64_multi_array_of, codec.encode_uint64_multi_array,
         codec.decode_uint64_multi_array),
    Case(RosClock, times, lambda t: RosClock(clock=ros_time(t)), lambda msg: time_of(msg.clock), codec.encode_clock, codec.decode_clock),
    Case(RosHeader, headers, ros_header, header_of, codec.encode_header, codec.decode_header),
    Case(RosDiagnosticArray, diagnostic_arrays, ros_diagnostic_array, diagnostic_array_of, codec.encode_diagnostic_array,
         codec.decode_diagnostic_array),
]
by_name = pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])


# --- properties ------------------------------------------------------------------------------------------


@by_name
@PROPERTY
@given(data=st.data())
def test_bit_exact_with_rclpy(case, data):
    value = data.draw(case.values)
    ros_msg = case.to_ros(value)
    reference = serialize_message(ros_msg)
    ours = case.encode(value)
    meaningful = meaningful_bytes(ros_msg)
    assert len(meaningful) == len(reference), "the padding oracle must account for every byte rclpy writes"
    assert len(ours) == len(reference)
    ours_bytes, reference_bytes = np.frombuffer(ours, np.uint8), np.frombuffer(reference, np.uint8)
    assert np.array_equal(ours_bytes[meaningful], reference_bytes[meaningful])
    assert not ours_bytes[~meaningful].any(), "our padding is zeros"
    assert bits(case.decode(reference)) == bits(value)
    assert bits(case.decode(bytearray(reference))) == bits(case.decode(memoryview(reference))) == bits(value)
    assert bits(case.from_ros(deserialize_message(ours, case.ros_type))) == bits(value)
    garbage = ours_bytes.copy()
    padding = int((~meaningful).sum())
    garbage[~meaningful] = np.frombuffer(data.draw(st.binary(min_size=padding, max_size=padding), "padding"), np.uint8)
    assert bits(case.decode(garbage.tobytes())) == bits(value), "padding is never read"


@by_name
@settings(max_examples=10, deadline=None)
@given(data=st.data())
def test_truncated_bytes_are_an_error(case, data):
    encoded = case.encode(data.draw(case.values))
    for length in range(len(encoded)):
        with pytest.raises(CodecError):
            case.decode(encoded[:length])


@by_name
@settings(max_examples=10, deadline=None)
@given(data=st.data())
def test_end_padding_up_to_three_bytes(case, data):
    value = data.draw(case.values)
    encoded = case.encode(value)
    for extra in range(1, 4):
        assert bits(case.decode(encoded + bytes(extra))) == bits(value)
    with pytest.raises(CodecError, match="after the message's end|expected"):
        case.decode(encoded + bytes(4))


@by_name
@settings(max_examples=5, deadline=None)
@given(data=st.data())
def test_other_encapsulations_are_an_error(case, data):
    """XTypes 1.3 §7.6.3.1.2 representation identifiers other than CDR_LE (00 01)."""
    encoded = case.encode(data.draw(case.values))
    for representation in (b"\x00\x00", b"\x00\x03", b"\x00\x07"):  # CDR_BE, PL_CDR_LE, CDR2_LE
        with pytest.raises(CodecError, match="encapsulation"):
            case.decode(representation + encoded[2:])


@by_name
def test_registries_name_the_ros_types(case):
    assert codec.DECODERS[case.name] is case.decode
    assert codec.ENCODERS[case.name] is case.encode


def test_hand_laid_out_bytes():
    """Closed-form layouts: a header's string after the stamp, the uint64s aligned to 8 after their count (also
    when there are none), a status's level right after the statuses' count."""
    assert codec.encode_header(Header(Time(1, 2), "ab")) == bytes.fromhex("00010000" "01000000" "02000000" "03000000" "616200")
    assert codec.encode_uint64_multi_array(UInt64MultiArray((7,), MultiArrayLayout((MultiArrayDimension("a", 1, 1),), 0))) == bytes.fromhex(
        "00010000" "01000000" "02000000" "6100" "0000" "01000000" "01000000" "00000000" "01000000" "00000000" "0700000000000000")
    assert codec.encode_uint64_multi_array(UInt64MultiArray(())) == bytes.fromhex("00010000" "00000000" "00000000" "00000000" "00000000")
    assert codec.encode_diagnostic_array(DiagnosticArray(Header(), (DiagnosticStatus(2, "n"),))) == bytes.fromhex(
        "00010000" "0000000000000000" "01000000" "00" "000000" "01000000" "02" "000000" "02000000" "6e00" "0000"
        "01000000" "00" "000000" "01000000" "00" "000000" "00000000")


# --- the batch decoder -------------------------------------------------------------------------------------


motions = st.tuples(times, vector3s, st.tuples(floats, floats, floats, floats), vector3s, vector3s, covariances, covariances)


@settings(max_examples=60, deadline=None)
@given(frame_id=texts, child_frame_id=texts, rows=st.lists(motions, min_size=1, max_size=8))
def test_batch_equals_the_messages_one_by_one(frame_id, child_frame_id, rows):
    sent = [Odometry(Header(stamp, frame_id), child_frame_id, *motion) for stamp, *motion in rows]
    recorded = []
    for i, m in enumerate(sent):  # padding garbled, unlike message to message
        ros_msg = ros_odometry(m)
        data = np.frombuffer(serialize_message(ros_msg), np.uint8).copy()
        data[~meaningful_bytes(ros_msg)] = i + 1
        recorded.append(data.tobytes())
    batch = codec_batch.decode_odometry_batch(recorded)
    assert (batch.frame_id, batch.child_frame_id, len(batch)) == (frame_id, child_frame_id, len(sent))
    for i, m in enumerate(sent):
        row = Odometry(Header(Time(int(batch.sec[i]), int(batch.nanosec[i])), frame_id), child_frame_id,
                       *(tuple(getattr(batch, name)[i].tolist()) for name in ("position_m", "orientation_xyzw", "linear_velocity_mps",
                                                                              "angular_velocity_radps")),
                       batch.pose_covariance[i], batch.twist_covariance[i])
        assert bits(row) == bits(m)
        assert int(batch.stamps_ns[i]) == m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        assert bits(float(batch.stamps_s[i])) == bits(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)


def test_batch_needs_one_layout():
    one = Odometry(Header(Time(1, 0), "world"), "uav1/base_link", (0.0,) * 3, (0.0, 0.0, 0.0, 1.0), (0.0,) * 3, (0.0,) * 3)
    messages = [codec.encode_odometry(one)] * 3
    with pytest.raises(CodecError, match="message 2 has another encapsulation or other frame ids"):
        codec_batch.decode_odometry_batch(messages[:2] + [codec.encode_odometry(one._replace(child_frame_id="uav2/base_link"))])
    with pytest.raises(CodecError, match="message 1 has another encapsulation or other frame ids"):  # same length, other layout
        codec_batch.decode_odometry_batch(messages[:1] + [codec.encode_odometry(one._replace(child_frame_id="uav10/base_link"))])
    with pytest.raises(CodecError, match="message 1 has a length other"):
        codec_batch.decode_odometry_batch(messages[:1] + [codec.encode_odometry(one._replace(child_frame_id="uav1/base_link/imu"))])
    with pytest.raises(CodecError, match="no messages"):
        codec_batch.decode_odometry_batch([])


# --- malformed bytes and values ---------------------------------------------------------------------------


def header_bytes(frame_count: int, frame: bytes) -> bytes:
    return codec.ENCAPSULATION + bytes(8) + struct.pack("<I", frame_count) + frame


@pytest.mark.parametrize("data, complaint", [
    (header_bytes(0, b""), "byte count 0"),
    (header_bytes(2, b"ab"), "ending in the one NUL"),
    (header_bytes(4, b"a\0b\0"), "ending in the one NUL"),
    (header_bytes(3, b"\xff\xfe\0"), "not UTF-8"),
    (header_bytes(9, b"ab\0"), "byte count 9 at offset 12 of a 19-byte message"),
], ids=["count 0", "no NUL", "NUL inside", "not UTF-8", "count past the end"])
def test_malformed_strings_are_named(data, complaint):
    with pytest.raises(CodecError, match=f"^std_msgs/msg/Header: header.frame_id.*{complaint}"):
        codec.decode_header(data)


def test_an_error_inside_sequences_names_the_path():
    status = DiagnosticStatus(0, "uav1/trigger", values=(KeyValue("k", "v"), KeyValue("broadcasts", "zz")))
    data = codec.encode_diagnostic_array(DiagnosticArray(Header(), (status, status)))
    broken = data[:data.rindex(b"zz\0")] + b"z\xff\0" + data[data.rindex(b"zz\0") + 3:]
    with pytest.raises(CodecError, match=r"^diagnostic_msgs/msg/DiagnosticArray: status\[1\]\.values\[1\]\.value = .*not UTF-8"):
        codec.decode_diagnostic_array(broken)


def test_absurd_sequence_count_fails_before_reading():
    data = codec.ENCAPSULATION + struct.pack("<I", 2**32 - 1) + bytes(8)
    with pytest.raises(CodecError, match="layout.dim: 4294967295 elements announced"):
        codec.decode_uint64_multi_array(data)


def test_odometry_frame_id_without_nul_is_an_error():
    data = bytearray(codec.encode_odometry(Odometry(Header(), "ab", (0.0,) * 3, (0.0,) * 4, (0.0,) * 3, (0.0,) * 3)))
    data[data.index(b"ab\0") + 2] = ord("c")
    with pytest.raises(CodecError, match="child_frame_id"):
        codec.decode_odometry(bytes(data))


ODOMETRY = Odometry(Header(Time(1, 2), "world"), "uav1/base_link", (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0), (13.0, 0.0, 0.0), (0.0, 0.0, 0.1))


def test_covariance_as_its_36_floats():
    covariance = np.arange(36.0)
    assert codec.encode_odometry(ODOMETRY._replace(pose_covariance=covariance)) == codec.encode_odometry(
        ODOMETRY._replace(pose_covariance=covariance.reshape(6, 6)))
    assert np.array_equal(codec.decode_odometry(codec.encode_odometry(ODOMETRY._replace(twist_covariance=covariance))).twist_covariance,
                          covariance.reshape(6, 6))


@pytest.mark.parametrize("encode, value, field", [
    (codec.encode_odometry, ODOMETRY._replace(child_frame_id="uav\0"), "child_frame_id"),
    (codec.encode_odometry, ODOMETRY._replace(header=Header(Time(1, 2), b"world")), "header.frame_id"),
    (codec.encode_odometry, ODOMETRY._replace(header=Header(Time(2**31, 0), "world")), "header.stamp"),
    (codec.encode_odometry, ODOMETRY._replace(header=Header(Time(0, -1), "world")), "header.stamp"),
    (codec.encode_odometry, ODOMETRY._replace(position_m=(1.0, 2.0)), "position_m"),
    (codec.encode_odometry, ODOMETRY._replace(angular_velocity_radps=(0.0, "0", 0.0)), "angular_velocity_radps"),
    (codec.encode_odometry, ODOMETRY._replace(pose_covariance=np.zeros(35)), "pose_covariance"),
    (codec.encode_odometry, ODOMETRY._replace(twist_covariance=[["a"] * 6] * 6), "twist_covariance"),
    (codec.encode_odometry, ODOMETRY._replace(child_frame_id="\udc80"), "child_frame_id"),
    (codec.encode_uint64_multi_array, UInt64MultiArray((1, -1)), "data"),
    (codec.encode_uint64_multi_array, UInt64MultiArray((2**64,)), "data"),
    (codec.encode_uint64_multi_array, UInt64MultiArray((1.5,)), "data"),
    (codec.encode_uint64_multi_array, UInt64MultiArray((), MultiArrayLayout((MultiArrayDimension("x", 2**32, 1),))), r"layout.dim\[0\]"),
    (codec.encode_diagnostic_array, DiagnosticArray(Header(), (DiagnosticStatus(256, "n"),)), r"status\[0\].level"),
    (codec.encode_diagnostic_array, DiagnosticArray(Header(), (DiagnosticStatus(0, "n", values=(KeyValue("k", 1.0),)),)),
     r"status\[0\].values\[0\].value"),
    (codec.encode_clock, Time(1.5, 0), "clock"),
    (codec.encode_vector3_stamped, Vector3Stamped(Header(), (1.0, 2.0, 3.0, 4.0)), "vector"),
])
def test_values_a_message_cannot_carry_are_named(encode, value, field):
    with pytest.raises(CodecError, match=field):
        encode(value)


@settings(max_examples=60, deadline=None)
@given(frame_id=texts, rows=st.lists(st.tuples(times, vector3s), min_size=1, max_size=8))
def test_vector3_stamped_batch_equals_rclpy_message_by_message(frame_id, rows):
    sent = [RosVector3Stamped(header=ros_header(Header(stamp, frame_id))) for stamp, _ in rows]
    recorded = []
    for i, (msg, (_, vector)) in enumerate(zip(sent, rows)):  # padding garbled, unlike message to message
        msg.vector.x, msg.vector.y, msg.vector.z = vector
        data = np.frombuffer(serialize_message(msg), np.uint8).copy()
        data[~meaningful_bytes(msg)] = i + 1
        recorded.append(data.tobytes())
    batch = codec_batch.decode_vector3_stamped_batch(recorded)
    assert (batch.frame_id, len(batch)) == (frame_id, len(sent))
    for i, data in enumerate(recorded):
        msg = deserialize_message(data, RosVector3Stamped)
        assert (int(batch.sec[i]), int(batch.nanosec[i])) == (msg.header.stamp.sec, msg.header.stamp.nanosec)
        assert bits(tuple(batch.vector[i].tolist())) == bits((msg.vector.x, msg.vector.y, msg.vector.z))
        assert bits(float(batch.stamps_s[i])) == bits(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)


def test_vector3_stamped_batch_needs_one_layout():
    one = Vector3Stamped(Header(Time(1, 0), "world"), (1.0, 2.0, 3.0))
    messages = [codec.encode_vector3_stamped(one)] * 3
    with pytest.raises(CodecError, match="Vector3Stamped batch: message 2 has another encapsulation or another frame id"):
        codec_batch.decode_vector3_stamped_batch(messages[:2] + [codec.encode_vector3_stamped(one._replace(header=Header(Time(1, 0), "wOrld")))])
    with pytest.raises(CodecError, match="message 1 has a length other"):
        codec_batch.decode_vector3_stamped_batch(messages[:1] + [codec.encode_vector3_stamped(one._replace(header=Header(Time(1, 0), "world/abcdefgh")))])
    with pytest.raises(CodecError, match="no messages"):
        codec_batch.decode_vector3_stamped_batch([])
