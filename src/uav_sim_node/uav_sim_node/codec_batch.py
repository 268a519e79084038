"""Many messages of one topic at once: a recorded topic's Odometry or Vector3Stamped messages
share one layout (the same frame ids, so every field sits at the same offset), so they are
joined into one buffer and read as a numpy structured array, with no per-message Python work.
The layouts and the one-message codec are `codec`'s; this module only reads rows of them."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .codec import (_BODY, _FLOAT64, _FRAME_ID_COUNT_AT, _MOTION, _U32, ODOMETRY, CodecError, _aligned, _odometry_layout_of,
                    decode_odometry, decode_vector3_stamped)


# --- many Odometry messages at once -------------------------------------------------------------


@dataclass(frozen=True)
class OdometryBatch:
    """Odometry messages of one layout as arrays, message i in row i (fields as in `Odometry`)."""

    frame_id: str
    child_frame_id: str
    sec: np.ndarray                     # (n,) int32
    nanosec: np.ndarray                 # (n,) uint32
    position_m: np.ndarray              # (n, 3)
    orientation_xyzw: np.ndarray        # (n, 4)
    linear_velocity_mps: np.ndarray     # (n, 3)
    angular_velocity_radps: np.ndarray  # (n, 3)
    pose_covariance: np.ndarray         # (n, 6, 6)
    twist_covariance: np.ndarray        # (n, 6, 6)

    def __len__(self) -> int:
        return len(self.sec)

    @property
    def stamps_ns(self) -> np.ndarray:
        """Exact int64 nanoseconds."""
        return self.sec.astype(np.int64) * 1_000_000_000 + self.nanosec

    @property
    def stamps_s(self) -> np.ndarray:
        """sec + nanosec·1e-9 in float64: the same rounding as that sum on one stamp's ints."""
        return self.sec + self.nanosec * 1e-9


def decode_odometry_batch(messages: Sequence[bytes]) -> OdometryBatch:
    """Many nav_msgs/Odometry messages with the same frame ids (one topic's, as recorded) → arrays.

    Same frame ids means the same length and every field at the same offset: the messages are
    joined into one buffer and read as a numpy structured array, no per-message Python work.
    The first message is decoded in full (its errors name the field); every other must match its
    length, encapsulation and frame-id bytes, or the error names the first that does not."""
    if len(messages) == 0:
        raise CodecError(f"{ODOMETRY} batch: no messages: expected at least one to fix the layout")
    first = decode_odometry(messages[0])
    layout = _odometry_layout_of(messages[0])
    size = len(messages[0])
    lengths = np.fromiter(map(len, messages), np.int64, len(messages))
    _check_batch(lengths != size, f"a length other than the first's {size} bytes")
    records = np.frombuffer(b"".join(messages), np.uint8).reshape(len(messages), size)
    shared = records[:, layout.frame_bytes]
    _check_batch((shared != shared[0]).any(axis=1), "another encapsulation or other frame ids than the first")
    fields = np.frombuffer(records, _odometry_dtype(layout.motion_at, size))
    return OdometryBatch(frame_id=first.header.frame_id, child_frame_id=first.child_frame_id,
                         **{name: np.ascontiguousarray(fields[name]) for name in fields.dtype.names})


def _check_batch(mismatched: np.ndarray, what: str, type_name: str = ODOMETRY) -> None:
    if mismatched.any():
        raise CodecError(f"{type_name} batch: message {int(np.argmax(mismatched))} has {what}: "
                         "expected one layout (decode each topic on its own)")


def _odometry_dtype(motion_at: int, size: int) -> np.dtype:
    """One Odometry layout as a numpy record: its 85 doubles at `motion_at`, `size` bytes in all."""
    fields = {"sec": ("<i4", _BODY), "nanosec": ("<u4", _BODY + 4)}
    fields.update({name: ((_FLOAT64, shape), motion_at + offset) for name, (offset, shape) in _MOTION.items()})
    return np.dtype({"names": list(fields), "formats": [kind for kind, _ in fields.values()],
                     "offsets": [offset for _, offset in fields.values()], "itemsize": size})


# --- many Vector3Stamped messages at once -------------------------------------------------------

VECTOR3_STAMPED = "geometry_msgs/msg/Vector3Stamped"


@dataclass(frozen=True)
class Vector3StampedBatch:
    """Vector3Stamped messages of one frame id as arrays, message i in row i."""

    frame_id: str
    sec: np.ndarray     # (n,) int32
    nanosec: np.ndarray  # (n,) uint32
    vector: np.ndarray  # (n, 3)

    def __len__(self) -> int:
        return len(self.sec)

    @property
    def stamps_s(self) -> np.ndarray:
        """sec + nanosec·1e-9 in float64: the same rounding as that sum on one stamp's ints."""
        return self.sec + self.nanosec * 1e-9


def decode_vector3_stamped_batch(messages: Sequence[bytes]) -> Vector3StampedBatch:
    """Many geometry_msgs/Vector3Stamped messages with the same frame id (one topic's, as
    recorded) → arrays, read as one numpy structured array as `decode_odometry_batch` reads its
    messages: the first decoded in full, every other checked against its length, encapsulation
    and frame-id bytes."""
    if len(messages) == 0:
        raise CodecError(f"{VECTOR3_STAMPED} batch: no messages: expected at least one to fix the layout")
    first = decode_vector3_stamped(messages[0])
    frame_id_end = _FRAME_ID_COUNT_AT + 4 + _U32.unpack_from(messages[0], _FRAME_ID_COUNT_AT)[0]
    size = len(messages[0])
    lengths = np.fromiter(map(len, messages), np.int64, len(messages))
    _check_batch(lengths != size, f"a length other than the first's {size} bytes", VECTOR3_STAMPED)
    records = np.frombuffer(b"".join(messages), np.uint8).reshape(len(messages), size)
    shared = records[:, np.r_[0:2, _FRAME_ID_COUNT_AT:frame_id_end]]
    _check_batch((shared != shared[0]).any(axis=1), "another encapsulation or another frame id than the first", VECTOR3_STAMPED)
    fields = np.frombuffer(records, np.dtype({"names": ["sec", "nanosec", "vector"], "formats": ["<i4", "<u4", (_FLOAT64, 3)],
                                              "offsets": [_BODY, _BODY + 4, _aligned(frame_id_end, 8)], "itemsize": size}))
    return Vector3StampedBatch(first.header.frame_id, *(np.ascontiguousarray(fields[name]) for name in fields.dtype.names))
