"""The swarm's messages as `codec` decodes them: named tuples of plain Python values mirroring the
ROS types field by field (a stamp keeps `.sec` and `.nanosec`, as builtin_interfaces/Time does;
covariances are read-only 6×6 arrays). `codec` re-exports them, so `codec.Odometry` is this one."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Time(NamedTuple):
    """builtin_interfaces/Time: seconds (int32) and nanoseconds (uint32) since an epoch."""

    sec: int = 0
    nanosec: int = 0


class Header(NamedTuple):
    """std_msgs/Header."""

    stamp: Time = Time()
    frame_id: str = ""


ZERO_COVARIANCE = np.zeros((6, 6))
"""An Odometry's covariances when none is given (as in a default-constructed ROS message)."""
ZERO_COVARIANCE.flags.writeable = False


class Odometry(NamedTuple):
    """nav_msgs/Odometry, flattened: pose in `header.frame_id`, twist in `child_frame_id` (REP 105).

    `orientation_xyzw` is the quaternion (x, y, z, w); covariances are row-major 6×6 over
    (x, y, z, rotation about x, y, z), as ROS orders its 36 floats."""

    header: Header
    child_frame_id: str
    position_m: tuple[float, float, float]
    orientation_xyzw: tuple[float, float, float, float]
    linear_velocity_mps: tuple[float, float, float]
    angular_velocity_radps: tuple[float, float, float]
    pose_covariance: np.ndarray = ZERO_COVARIANCE
    twist_covariance: np.ndarray = ZERO_COVARIANCE


class Vector3Stamped(NamedTuple):
    """geometry_msgs/Vector3Stamped."""

    header: Header
    vector: tuple[float, float, float]


class MultiArrayDimension(NamedTuple):
    """std_msgs/MultiArrayDimension: `size` and `stride` are uint32."""

    label: str
    size: int
    stride: int


class MultiArrayLayout(NamedTuple):
    """std_msgs/MultiArrayLayout."""

    dim: tuple[MultiArrayDimension, ...] = ()
    data_offset: int = 0


class UInt64MultiArray(NamedTuple):
    """std_msgs/UInt64MultiArray: `data` as Python ints (exact over the whole uint64 range)."""

    data: tuple[int, ...]
    layout: MultiArrayLayout = MultiArrayLayout()


class KeyValue(NamedTuple):
    """diagnostic_msgs/KeyValue."""

    key: str
    value: str


class DiagnosticStatus(NamedTuple):
    """diagnostic_msgs/DiagnosticStatus; `level` is the octet as an int (0 OK, 1 WARN, 2 ERROR, 3 STALE)."""

    level: int
    name: str
    message: str = ""
    hardware_id: str = ""
    values: tuple[KeyValue, ...] = ()


class DiagnosticArray(NamedTuple):
    """diagnostic_msgs/DiagnosticArray."""

    header: Header
    status: tuple[DiagnosticStatus, ...] = ()
