"""Conversion between the core's objects and common_interfaces messages, and CDR bytes.

Both runners build and read messages only through these functions, so a broadcast that crossed
DDS and one handed over in memory carry the same floats. The per-step messages are built as
`codec` tuples (`*_fields`) and go out as the codec's CDR bytes; received broadcasts are read from
their bytes by the codec and checked as its tuples (`broadcast_rejection`). The rclpy message
builders (`odometry`, `broadcast_message`, `command_message`, `diagnostics_message`) are for
whoever calls the API with message objects: they fill a message from the same tuples, so their
messages carry the same numbers. Imports message types and rclpy's serialisation, but no node or
DDS machinery.
"""
from __future__ import annotations

import importlib
import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header, UInt64MultiArray
from visualization_msgs.msg import Marker, MarkerArray

from event_comm import BroadcastReport, Correction
from event_comm.reports import MAX_PLAUSIBLE_SPEED_MPS
from planner import Cylinder

from . import codec
from .frames import quaternion_from_euler, rotation_from_quaternion
from .plants import Kinematics

WORLD_FRAME = "world"


def stamp_of(t_s: float) -> Time:
    """Simulated seconds → builtin_interfaces/Time (nanosecond resolution, exact for t = k·dt grids in ns)."""
    return set_stamp(Time(), t_s)


def set_stamp(stamp: Time, t_s: float) -> Time:
    stamp.sec, stamp.nanosec = cdr_stamp(t_s)
    return stamp


def cdr_stamp(t_s: float) -> codec.Time:
    """Simulated seconds → the codec's (sec, nanosec), as `stamp_of`."""
    ns = round(t_s * 1e9)
    return codec.Time(ns // 1_000_000_000, ns % 1_000_000_000)


def seconds_of(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def nanoseconds_of(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def odometry_fields(aircraft_id: str, t_s: float, position_m, velocity_mps, roll_rad: float, pitch_rad: float, yaw_rad: float,
                    twist_covariance: np.ndarray = codec.ZERO_COVARIANCE) -> codec.Odometry:
    """An aircraft's pose and velocity as Odometry: the world frame's position and attitude, the
    velocity in the body frame (`uavK/base_link`, FLU) as Odometry's twist convention asks;
    no angular velocity, no pose covariance."""
    q = quaternion_from_euler(roll_rad, pitch_rad, yaw_rad)
    body_velocity = rotation_from_quaternion(*q).T @ np.asarray(velocity_mps, float)
    return codec.Odometry(codec.Header(cdr_stamp(t_s), WORLD_FRAME), f"{aircraft_id}/base_link", tuple(np.asarray(position_m, float).tolist()),
                          q, tuple(body_velocity.tolist()), (0.0, 0.0, 0.0), twist_covariance=twist_covariance)


def odometry(aircraft_id: str, t_s: float, position_m, velocity_mps, roll_rad: float, pitch_rad: float, yaw_rad: float,
             msg: Odometry | None = None) -> Odometry:
    """`odometry_fields` as a message: fills `msg` (a new one if None)."""
    return ros_odometry(odometry_fields(aircraft_id, t_s, position_m, velocity_mps, roll_rad, pitch_rad, yaw_rad), msg)


def ros_odometry(fields: codec.Odometry, msg: Odometry | None = None) -> Odometry:
    """A codec Odometry as the rclpy message: fills `msg` (a new one if None)."""
    msg = Odometry() if msg is None else msg
    msg.header.stamp.sec, msg.header.stamp.nanosec = fields.header.stamp
    msg.header.frame_id = fields.header.frame_id
    msg.child_frame_id = fields.child_frame_id
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z = fields.position_m
    q.x, q.y, q.z, q.w = fields.orientation_xyzw
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    lin.x, lin.y, lin.z = fields.linear_velocity_mps
    ang.x, ang.y, ang.z = fields.angular_velocity_radps
    msg.pose.covariance = fields.pose_covariance.flatten()  # a copy: the message's own, writeable
    msg.twist.covariance = fields.twist_covariance.flatten()
    return msg


def _world_velocity(orientation_xyzw, body_velocity_mps) -> np.ndarray:
    """Odometry's twist is in the child (body) frame: rotate it back to ENU."""
    return rotation_from_quaternion(*orientation_xyzw) @ np.array(body_velocity_mps)


def world_velocity(msg: Odometry) -> np.ndarray:
    """`_world_velocity` of an rclpy (or mcap_ros2) Odometry."""
    q, lin = msg.pose.pose.orientation, msg.twist.twist.linear
    return _world_velocity((q.x, q.y, q.z, q.w), [lin.x, lin.y, lin.z])


def position(msg: Odometry) -> np.ndarray:
    p = msg.pose.pose.position
    return np.array([p.x, p.y, p.z])


def state_fields(aircraft_id: str, t_s: float, kin: Kinematics) -> codec.Odometry:
    return odometry_fields(aircraft_id, t_s, kin.position_m, kin.velocity_mps, kin.roll_rad, kin.pitch_rad, kin.yaw_rad)


def state_message(aircraft_id: str, t_s: float, kin: Kinematics, msg: Odometry | None = None) -> Odometry:
    return ros_odometry(state_fields(aircraft_id, t_s, kin), msg)


CORRECTION_SLOTS = slice(0, 9)
"""Where a broadcast carries the sender's reference correction (p_ref − p_d in m, v_ref − v_d in
m/s, a_ref − a_d in m/s², ENU): the first nine entries of `twist.covariance`. The broadcast states
its velocity exactly and reports no covariance, and the 36 doubles go out either way, so this costs
no byte; the other 27 stay zero. Receivers need it for paper 001 eq. 32 (a neighbour's error
against its corrected reference) and the acceleration-level safety filter (a neighbour's
corrected reference itself)."""


RUN_TOKEN_SLOT = 9
"""`twist.covariance[9]`: the run's token, a number every writer of the run shares (0: none), so a
receiver can tell its run's broadcasts from a foreign writer's on the same topic (see
`broadcast_rejection`); exact as a double below 2^53."""
SEQUENCE_SLOT = 10
"""`twist.covariance[10]`: the sender's broadcast number n (1, 2, ...), so a receiver sees a
sequence going backwards (a duplicate or overtaken message) whatever the transport did."""
MAX_PLAUSIBLE_DISTANCE_M = 1.0e6
"""A broadcast position farther than this from the world origin (1000 km) is not one of ours."""
FUTURE_STAMP_ALLOWANCE_S = 0.5
"""How far ahead of the receiver's own time a stamp may be: in lockstep never more than one step;
in real time a neighbour may be ahead by a host stall (up to 0.4 s measured, README)."""
QUATERNION_NORM_TOLERANCE = 1e-6


def broadcast_fields(report: BroadcastReport, run_token: int = 0) -> codec.Odometry:
    """The shared state: orientation along the velocity vector (roll unknown to the receiver: 0),
    the reference correction in `twist_covariance` (CORRECTION_SLOTS of its 36 row-major floats),
    the run's token and the sequence number after it (RUN_TOKEN_SLOT, SEQUENCE_SLOT)."""
    vx, vy, vz = report.velocity_mps
    yaw = math.atan2(vy, vx)
    pitch = math.atan2(vz, math.hypot(vx, vy))
    carried = np.zeros(36)
    c = report.correction
    carried[CORRECTION_SLOTS] = np.concatenate((c.position_m, c.velocity_mps, c.acceleration_mps2))
    carried[RUN_TOKEN_SLOT] = float(run_token)
    carried[SEQUENCE_SLOT] = float(report.seq)
    return odometry_fields(report.sender, report.stamp_s, report.position_m, report.velocity_mps, 0.0, pitch, yaw, carried.reshape(6, 6))


def broadcast_message(report: BroadcastReport, msg: Odometry | None = None, run_token: int = 0) -> Odometry:
    """`broadcast_fields` as a message: fills `msg` (a new one if None)."""
    return ros_odometry(broadcast_fields(report, run_token), msg)


def report_from_broadcast(sender: str, seq: int, msg: codec.Odometry) -> BroadcastReport:
    """`seq`: the sender's broadcast number (`carried_sequence`). The report's arrays are
    read-only: the receivers of one broadcast share its report (`HeardBroadcast`)."""
    carried = np.array(msg.twist_covariance.flat[CORRECTION_SLOTS], float)
    report = BroadcastReport(sender, seq, seconds_of(msg.header.stamp), np.array(msg.position_m),
                             _world_velocity(msg.orientation_xyzw, msg.linear_velocity_mps), Correction(carried[:3], carried[3:6], carried[6:]))
    for array in (carried, report.position_m, report.velocity_mps):
        array.flags.writeable = False
    return report


class HeardBroadcast:
    """A broadcast as the codec read it (`msg`), and the report made of it once (`report`): the
    in-process runner reads each broadcast once and hands it to every out-neighbour of its sender;
    an aircraft process reads each message it receives."""

    __slots__ = ("msg", "_report")

    def __init__(self, msg: codec.Odometry):
        self.msg = msg
        self._report: BroadcastReport | None = None

    def report(self, sender: str) -> BroadcastReport:
        """The report of this broadcast heard on `sender`'s topic (after `broadcast_rejection` let it through)."""
        if self._report is None or self._report.sender != sender:
            self._report = report_from_broadcast(sender, carried_sequence(self.msg), self.msg)
        return self._report


def carried_token(msg: codec.Odometry) -> float:
    return msg.twist_covariance.flat[RUN_TOKEN_SLOT]


def carried_sequence(msg: codec.Odometry) -> int:
    """The sender's broadcast number; 0 when it is not a whole number ≥ 1 (the report's own check rejects it)."""
    n = msg.twist_covariance.flat[SEQUENCE_SLOT]
    return int(n) if math.isfinite(n) and n >= 1 and n == int(n) else 0


BROADCAST_REJECTIONS = ("malformed", "sender_mismatch", "non_finite", "foreign", "implausible_speed", "implausible_position",
                        "implausible_orientation", "future_stamp")
"""Why a received broadcast is dropped before it becomes a report, checked in this order; the
first, bytes that are not an Odometry (`codec.CodecError`), before the message can be read."""


def received_broadcast(data: bytes) -> HeardBroadcast | None:
    """A broadcast's CDR bytes as the codec reads them; None when they are not an Odometry ("malformed")."""
    try:
        return HeardBroadcast(codec.decode_odometry(data))
    except codec.CodecError:
        return None


def broadcast_rejection(sender: str, msg: codec.Odometry, now_s: float, run_token: int) -> str | None:
    """The first reason after "malformed" (BROADCAST_REJECTIONS) for which a broadcast heard on
    `sender`'s topic must not reach the guidance, None if there is none. `msg`: the codec's
    reading of its bytes (`received_broadcast`); `now_s`: the receiver's own time; `run_token`: the
    run's (0: no token check). The sender must be who the topic says (frames), every number
    finite, the token the run's, speed and position physically possible, the orientation a unit
    quaternion (it rotates the velocity back to ENU), the stamp not ahead of the receiver."""
    if msg.header.frame_id != WORLD_FRAME or msg.child_frame_id != f"{sender}/base_link":
        return "sender_mismatch"
    (px, py, pz), (qx, qy, qz, qw), (vx, vy, vz) = msg.position_m, msg.orientation_xyzw, msg.linear_velocity_mps
    if not all(map(math.isfinite, (px, py, pz, qx, qy, qz, qw, vx, vy, vz, *msg.twist_covariance.flat[:SEQUENCE_SLOT + 1].tolist()))):
        return "non_finite"
    if run_token and carried_token(msg) != float(run_token):
        return "foreign"
    if math.sqrt(vx * vx + vy * vy + vz * vz) > MAX_PLAUSIBLE_SPEED_MPS:
        return "implausible_speed"
    if math.sqrt(px * px + py * py + pz * pz) > MAX_PLAUSIBLE_DISTANCE_M:
        return "implausible_position"
    if abs(math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw) - 1.0) > QUATERNION_NORM_TOLERANCE:
        return "implausible_orientation"
    if seconds_of(msg.header.stamp) > now_s + FUTURE_STAMP_ALLOWANCE_S:
        return "future_stamp"
    return None


def command_fields(t_s: float, command) -> codec.Vector3Stamped:
    return codec.Vector3Stamped(codec.Header(cdr_stamp(t_s), WORLD_FRAME), tuple(np.asarray(command, float).tolist()))


def command_message(t_s: float, command, msg: Vector3Stamped | None = None) -> Vector3Stamped:
    """`command_fields` as a message: fills `msg` (a new one if None)."""
    fields = command_fields(t_s, command)
    msg = Vector3Stamped() if msg is None else msg
    msg.header.stamp.sec, msg.header.stamp.nanosec = fields.header.stamp
    msg.header.frame_id = fields.header.frame_id
    msg.vector.x, msg.vector.y, msg.vector.z = fields.vector
    return msg


def ack_message(step: int, broadcasts_sent: int, msg: UInt64MultiArray | None = None) -> UInt64MultiArray:
    msg = UInt64MultiArray() if msg is None else msg
    msg.data = [step, broadcasts_sent]
    return msg


def clock_message(t_s: float) -> Clock:
    return Clock(clock=stamp_of(t_s))


def diagnostics_fields(t_s: float, statuses: dict[str, dict[str, object]]) -> codec.DiagnosticArray:
    """`statuses`: status name → key/value pairs (values printed with repr for floats: lossless),
    each status OK with the aircraft as its hardware id."""
    ok = DiagnosticStatus.OK[0]
    return codec.DiagnosticArray(codec.Header(cdr_stamp(t_s), ""), tuple(
        codec.DiagnosticStatus(ok, name, "", name.split("/")[0],
                               tuple(codec.KeyValue(k, repr(v) if isinstance(v, float) else str(v)) for k, v in values.items()))
        for name, values in statuses.items()))


def diagnostics_message(t_s: float, statuses: dict[str, dict[str, object]]) -> DiagnosticArray:
    """`diagnostics_fields` as a message."""
    fields = diagnostics_fields(t_s, statuses)
    msg = DiagnosticArray()
    msg.header.stamp.sec, msg.header.stamp.nanosec = fields.header.stamp
    msg.status = [DiagnosticStatus(level=bytes([s.level]), name=s.name, message=s.message, hardware_id=s.hardware_id,
                                   values=[KeyValue(key=v.key, value=v.value) for v in s.values]) for s in fields.status]
    return msg


def start_message(start_epoch_s: float) -> Header:
    """Real-time start: every aircraft takes step 0 at this wall-clock time (system clock)."""
    msg = Header(frame_id=WORLD_FRAME)
    set_stamp(msg.stamp, start_epoch_s)
    return msg


def warm_up() -> None:
    """Load every message type's support code before the run, so no step pays for it."""
    for msg in (Odometry(), Vector3Stamped(), DiagnosticArray(), UInt64MultiArray(), Clock(), Header(), Path()):
        deserialize_message(serialize_message(msg), type(msg))


def message_class(type_name: str):
    """'nav_msgs/msg/Odometry' → the generated Python class."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)



MARKER_SAMPLES = 200


def formation_markers(scenario) -> MarkerArray:
    """Each aircraft's desired trajectory over the run as a LINE_STRIP, its start slot as a
    SPHERE of the safety distance, and every obstacle as a SPHERE of its radius, in the world
    frame. Planned routes are not drawn here: they travel as /uavK/reference, their world as
    /planner/markers (`plan_markers`)."""
    markers = []
    times = np.linspace(0.0, scenario.duration_s, MARKER_SAMPLES + 1)
    for spec in () if scenario.flies_routes else scenario.aircraft:
        reference = scenario.desired_trajectory(spec.id)
        path = _marker("desired", spec.index, Marker.LINE_STRIP, 2.0, (0.0, 1.0, 0.0, 1.0))
        path.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in (reference.sample(t).position_m for t in times)]
        start = reference.sample(0.0).position_m
        slot = _marker("slots", spec.index, Marker.SPHERE, 2.0 * scenario.safety_distance_m, (0.0, 0.0, 1.0, 0.5))
        slot.pose.position = Point(x=float(start[0]), y=float(start[1]), z=float(start[2]))
        markers += [path, slot]
    for i, obstacle in enumerate(scenario.obstacles):
        body = _marker("obstacles", i, Marker.SPHERE, 2.0 * obstacle.radius_m, (1.0, 0.0, 0.0, 0.8))
        body.pose.position = Point(x=obstacle.center_m[0], y=obstacle.center_m[1], z=obstacle.center_m[2])
        markers.append(body)
    return MarkerArray(markers=markers)


def _marker(namespace: str, marker_id: int, kind: int, scale_m: float, rgba) -> Marker:
    marker = Marker(ns=namespace, id=marker_id, type=kind, action=Marker.ADD)
    marker.header.frame_id = WORLD_FRAME
    marker.pose.orientation.w = 1.0
    marker.scale.x = marker.scale.y = marker.scale.z = scale_m
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = rgba
    return marker


# ----------------------------------------------------------------------------- planned routes

def route_message(times_s, poses) -> Path:
    """A planned route as nav_msgs/Path in the world frame, header stamp 0 (planned before the
    run): pose k at `poses[k]` (x, y, z, yaw; ENU), orientation the yaw (level), stamped with
    the time `times_s[k]` the plan has the aircraft there. The poses are circular interpolation
    (`planner.route.joint_poses`): between two poses the route is a line or the arc tangent to
    the first (`formation_guidance.path_following.segments_through_poses` rebuilds it)."""
    msg = Path()
    msg.header.frame_id = WORLD_FRAME
    for t_s, (x, y, z, yaw) in zip(times_s, poses):
        pose = PoseStamped()
        set_stamp(pose.header.stamp, float(t_s))
        pose.header.frame_id = WORLD_FRAME
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = float(x), float(y), float(z)
        qx, qy, qz, qw = quaternion_from_euler(0.0, 0.0, float(yaw))
        q = pose.pose.orientation
        q.x, q.y, q.z, q.w = qx, qy, qz, qw
        msg.poses.append(pose)
    return msg


def route_poses(msg: Path) -> tuple[np.ndarray, np.ndarray]:
    """(times (n,), poses (n, 4) x, y, z, yaw) of a route message (`route_message`)."""
    times = np.array([seconds_of(p.header.stamp) for p in msg.poses])
    poses = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z, _yaw_of(p.pose.orientation)] for p in msg.poses])
    return times, poses.reshape(-1, 4)


def _yaw_of(q) -> float:
    """ENU yaw of a quaternion (ZYX): atan2(2(wz + xy), 1 − 2(y² + z²))."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


ZONE_HEIGHT_M = 300.0
"""Height of the cylinders that show obstacles and threat zones (unbounded prisms in the planner)."""
CLUSTER_COLOURS = {"no-fly": (0.84, 0.15, 0.16, 0.25), "impaired": (1.0, 0.5, 0.05, 0.25)}


def plan_markers(plan) -> MarkerArray:
    """The plan's world for Foxglove, in the world frame: obstacles (grey cylinders, polygons as
    closed outlines) with their safety radius (dotted: a thin ring), air-defence zones (red
    cylinders), EW zones (orange, opacity growing with p), and the zone cells of the no-fly and
    impaired-control clusters (one CUBE_LIST each); every aircraft's ranked routes are in the
    /uavK/reference of the one it flies and in `uavswarm plan`'s map."""
    problem = plan.problem
    markers = []
    safety_m = problem.settings.safety_radius_m
    for i, obstacle in enumerate(problem.obstacles):
        if isinstance(obstacle, Cylinder):
            markers.append(_cylinder("obstacles", i, obstacle.centre_m, obstacle.radius_m, (0.3, 0.3, 0.3, 0.9)))
            markers.append(_cylinder("safety_radius", i, obstacle.centre_m, obstacle.radius_m + safety_m, (0.3, 0.3, 0.3, 0.15)))
        else:
            outline = _marker("obstacles", i, Marker.LINE_STRIP, 3.0, (0.3, 0.3, 0.3, 0.9))
            corners = list(obstacle.vertices_m) + [obstacle.vertices_m[0]]
            outline.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in corners]
            markers.append(outline)
    for i, zone in enumerate(problem.air_defence):
        markers.append(_cylinder("air_defence", i, zone.centre_m, zone.radius_m, (0.84, 0.15, 0.16, 0.35)))
    for i, zone in enumerate(problem.ew_zones):
        markers.append(_cylinder("ew_zones", i, zone.centre_m, zone.radius_m, (1.0, 0.5, 0.05, 0.1 + 0.5 * zone.suppression_probability)))
    cell_m = problem.area.cell_m
    for k, cluster_class in enumerate(CLUSTER_COLOURS):
        cells = _marker("clusters", k, Marker.CUBE_LIST, cell_m, CLUSTER_COLOURS[cluster_class])
        cells.scale.z = 1.0
        cells.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in plan.grid.centres_m[plan.clusters.cells_of_class(cluster_class)]]
        markers.append(cells)
    return MarkerArray(markers=markers)


def _cylinder(namespace: str, marker_id: int, centre_m, radius_m: float, rgba) -> Marker:
    marker = _marker(namespace, marker_id, Marker.CYLINDER, 2.0 * radius_m, rgba)
    marker.scale.z = ZONE_HEIGHT_M
    marker.pose.position = Point(x=float(centre_m[0]), y=float(centre_m[1]), z=ZONE_HEIGHT_M / 2.0)
    return marker


def reference_messages(plan) -> dict[str, Path]:
    """Every aircraft's flown route of `plan` as its /uavK/reference message."""
    return {aircraft.task.aircraft_id: route_message(*aircraft.route_poses()) for aircraft in plan.aircraft}
