"""Path following below an autopilot: Beard & McLain's vector fields (Small Unmanned Aircraft,
2012, ch. 10) and their path manager with half-plane switching (ch. 11).

The plants (`kinematic`, `six_dof`) fly a command triple (χ_c course from north, clockwise;
V_c airspeed; h_c altitude). The fields here give χ_c and h_c as functions of the position; the
airspeed is the caller's. ENU world frame (x east, y north, z up).

Straight line (B&M ch. 10), origin r, unit direction q, χ_q = atan2(q_E, q_N):

    e_py = −sin χ_q (p_N − r_N) + cos χ_q (p_E − r_E)      cross-track error, > 0 right of the line
    χ_c  = χ_q − χ_∞ (2/π) arctan(k_path e_py)
    h_c  = r_z + s q_z/|q_h|,  s = (p − r)_h · q_h/|q_h|    the line's altitude where the aircraft is

(B&M take s unsigned, |s|; signed, h_c stays the line's altitude also before its origin.)

Orbit (B&M ch. 10), centre c, radius ρ, φ = atan2(p_E − c_E, p_N − c_N):

    χ_c  = φ + λ (π/2 + arctan(k_orbit (d − ρ)/ρ)),   d = |p − c|_h
    φ_ff = λ arctan(V²/(g ρ))                           roll feed-forward of the steady turn

B&M's λ = +1 is clockwise; here, as in the planner (`planner.route.Arc`) and
`references.OrbitReference`, `direction` = +1 is counter-clockwise seen from above, so λ = −direction.
A kinematic plant has no roll input: the feed-forward reaches it as the course rate of the
coordinated turn it stands for, χ̇_ff = g tan φ_ff / V = λ V/ρ, which the plant's `command_for`
turns into its own lead (the first-order course hold of `KinematicPlant` leads by τ_χ χ̇; the
type-2 course loop of the 6-DOF autopilot needs none).

The plants wrap χ_c − χ into [−π, π), so B&M's unwrapping of χ_q and φ near the current course
(which keeps a non-wrapping autopilot's error in range) changes nothing here and is left out:
χ_c is a function of the position alone, a true vector field.

Damping (the linearised cross-track loop with a first-order course hold of time constant τ and
the feed-forward above; e the cross-track error, V the speed):

    line:   ë + ė/τ + (2 χ_∞ k_path V/(π τ)) e = 0,   ζ = 1/(2 √(2 χ_∞ k_path V τ/π))
    orbit:  ë + ė/τ + (k_orbit V/(ρ τ)) e = 0,         ζ = 1/(2 √(k_orbit V τ/ρ))

ζ ≥ 1 (no overshoot of the path) asks k_path ≤ π/(8 χ_∞ V τ) and k_orbit ≤ ρ/(4 V τ) at the
largest speed flown. (Derivation: ė = V sin(χ − χ_path) ≈ V δ, δ̇ = (χ_c − χ)/τ with the
course-rate feed-forward cancelling the path's own turning.)

Path manager (B&M ch. 11): a path is a sequence of `LineSegment`s and `ArcSegment`s; the
aircraft flies segment k until it enters the half-plane through the segment's end point whose
normal is the end tangent, H(e_k, t_k) = {p : (p − e_k)_h · t_k,h ≥ 0} (the fillet and Dubins
managers' H(z, q) tests). An arc of more than half a turn starts inside the half-plane of its
own end (B&M's Dubins manager answers with a two-state H(z, −q), H(z, q) test); here every arc
is flown as equal pieces of at most a quarter turn, each with its own end half-plane, which
also covers helices of several turns. After the last segment the aircraft keeps flying it
(a line straight on, an arc as a full orbit).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence, Union

import numpy as np

from event_comm import NO_CORRECTION

from collision_avoidance.safety_qp import positive_finite

GRAVITY_MPS2 = 9.80665
"""Standard gravity; it cancels between φ_ff and the course rate it produces (χ̇ = g tan φ/V)."""

ARC_PIECE_MAX_SWEEP_RAD = math.pi / 2.0
"""Longest arc the manager flies against one end half-plane (see the module docstring)."""


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle to [−π, π). (formation_guidance does not import the simulator's frames.)"""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def course_of(east: float, north: float) -> float:
    """Course (from north, clockwise) of a horizontal ENU vector."""
    return math.atan2(east, north)


@dataclass(frozen=True)
class VectorFieldGains:
    """k_path (1/m), χ_∞ (rad, the approach angle far from a line) and k_orbit (dimensionless)
    of B&M ch. 10's straight-line and orbit fields."""

    line_gain_per_m: float = 0.02
    approach_angle_rad: float = math.pi / 3.0
    orbit_gain: float = 2.0

    def __post_init__(self):
        positive_finite(self.line_gain_per_m, "line_gain_per_m", "a positive gain k_path (1/m)")
        positive_finite(self.orbit_gain, "orbit_gain", "a positive gain k_orbit")
        if not 0.0 < self.approach_angle_rad <= math.pi / 2.0:
            raise ValueError(f"approach_angle_rad = {self.approach_angle_rad}: expected χ_∞ in (0, π/2] "
                             "(B&M: beyond π/2 the aircraft would fly back along the line while closing on it)")

    def line_damping_ratio(self, airspeed_mps: float, course_time_constant_s: float) -> float:
        """ζ of the linearised line-following loop (module docstring)."""
        gain = 2.0 * self.approach_angle_rad * self.line_gain_per_m * airspeed_mps * course_time_constant_s / math.pi
        return 1.0 / (2.0 * math.sqrt(gain))

    def orbit_damping_ratio(self, airspeed_mps: float, radius_m: float, course_time_constant_s: float) -> float:
        """ζ of the linearised orbit-following loop (module docstring)."""
        return 1.0 / (2.0 * math.sqrt(self.orbit_gain * airspeed_mps * course_time_constant_s / radius_m))


@dataclass(frozen=True)
class FieldCommand:
    """What a vector field asks at one position.

    course_rad: χ_c in [−π, π). altitude_m: h_c, the path's altitude there. course_rate_radps:
    the path's own course rate at the aircraft's speed (feed-forward; positive clockwise, 0 on
    a line). climb_rate_mps: the path's climb rate at that speed (feed-forward for the altitude
    hold). cross_track_m: signed distance to the path, e_py (> 0 right of a line) or d − ρ
    (> 0 outside an orbit).
    """

    course_rad: float
    altitude_m: float
    course_rate_radps: float
    climb_rate_mps: float
    cross_track_m: float


def straight_line_command(position_m, origin_m, direction, speed_mps: float, gains: VectorFieldGains) -> FieldCommand:
    """The straight-line field (module docstring) for the line through `origin_m` along unit `direction` (module docstring).
    `speed_mps` is the aircraft's horizontal speed (for the climb-rate feed-forward)."""
    px, py, _ = position_m
    rx, ry, rz = origin_m
    qx, qy, qz = direction
    horizontal = math.hypot(qx, qy)
    line_course = course_of(qx, qy)
    cross_track = -math.sin(line_course) * (py - ry) + math.cos(line_course) * (px - rx)
    course = line_course - gains.approach_angle_rad * (2.0 / math.pi) * math.atan(gains.line_gain_per_m * cross_track)
    along = ((px - rx) * qx + (py - ry) * qy) / horizontal
    slope = qz / horizontal
    return FieldCommand(wrap_angle(course), rz + along * slope, 0.0, speed_mps * slope, cross_track)


def orbit_roll_feedforward_rad(speed_mps: float, radius_m: float, direction: int) -> float:
    """φ_ff = λ arctan(V²/(g ρ)), λ = −direction (B&M's λ = +1 is clockwise): the bank of the
    steady coordinated turn on the orbit, positive right (clockwise)."""
    return -direction * math.atan(speed_mps**2 / (GRAVITY_MPS2 * radius_m))


def coordinated_turn_rate_radps(roll_rad: float, speed_mps: float) -> float:
    """χ̇ = g tan φ / V (B&M ch. 9, coordinated turn, no wind): the course rate a coordinated bank gives."""
    return GRAVITY_MPS2 * math.tan(roll_rad) / speed_mps


def orbit_command(position_m, centre_m, radius_m: float, direction: int, altitude_m: float, speed_mps: float,
                  gains: VectorFieldGains) -> FieldCommand:
    """The orbit field (module docstring) for the orbit of `radius_m` about `centre_m` (horizontal components),
    `direction` +1 counter-clockwise, at `altitude_m`; the feed-forward at `speed_mps`."""
    dx, dy = position_m[0] - centre_m[0], position_m[1] - centre_m[1]
    distance = math.hypot(dx, dy)
    radial_course = course_of(dx, dy)
    clockwise = -direction
    course = radial_course + clockwise * (math.pi / 2.0 + math.atan(gains.orbit_gain * (distance - radius_m) / radius_m))
    turn_rate = coordinated_turn_rate_radps(orbit_roll_feedforward_rad(speed_mps, radius_m, direction), speed_mps)
    return FieldCommand(wrap_angle(course), altitude_m, turn_rate, 0.0, distance - radius_m)


# ----------------------------------------------------------------------------- segments

@dataclass(frozen=True)
class LineSegment:
    """Straight segment from `start_m` along unit `direction` (ENU; a z component climbs) for
    `length_m`: `planner.route.Line(start, direction, length)` maps onto it field by field."""

    start_m: np.ndarray
    direction: np.ndarray
    length_m: float

    def __post_init__(self):
        start = _vector3(self.start_m, "start_m")
        direction = _vector3(self.direction, "direction")
        if not abs(float(np.linalg.norm(direction)) - 1.0) < 1e-9:
            raise ValueError(f"direction = {self.direction}: expected a unit vector")
        if not math.hypot(direction[0], direction[1]) > 1e-6:
            raise ValueError(f"direction = {self.direction}: expected a horizontal component (a vertical line has no course)")
        if not (self.length_m >= 0.0 and math.isfinite(self.length_m)):
            raise ValueError(f"length_m = {self.length_m}: expected a finite length ≥ 0 (m)")
        object.__setattr__(self, "start_m", start)
        object.__setattr__(self, "direction", direction)

    @property
    def end_m(self) -> np.ndarray:
        return self.start_m + self.length_m * self.direction

    @property
    def end_tangent(self) -> np.ndarray:
        return self.direction

    def field(self, position_m, speed_mps: float, gains: VectorFieldGains) -> FieldCommand:
        return straight_line_command(position_m, self.start_m, self.direction, speed_mps, gains)

    def pieces(self) -> tuple[LineSegment, ...]:
        return (self,)


@dataclass(frozen=True)
class ArcSegment:
    """Circular arc (a helix when `climb_m` ≠ 0) about `centre_m` (its z: the altitude where the
    arc starts) of `radius_m`, `direction` +1 counter-clockwise, from the polar angle
    `start_angle_rad` (about the centre, from east, counter-clockwise) through `sweep_rad` ≥ 0:
    the fields of `planner.route.Arc`, with its conventions."""

    centre_m: np.ndarray
    radius_m: float
    direction: int
    start_angle_rad: float
    sweep_rad: float
    climb_m: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "centre_m", _vector3(self.centre_m, "centre_m"))
        positive_finite(self.radius_m, "radius_m", "a finite radius > 0 (m)")
        if self.direction not in (1, -1):
            raise ValueError(f"direction = {self.direction}: expected +1 (counter-clockwise) or −1 (clockwise)")
        if not (self.sweep_rad >= 0.0 and math.isfinite(self.sweep_rad)):
            raise ValueError(f"sweep_rad = {self.sweep_rad}: expected a finite angle ≥ 0 (rad)")
        for name in ("start_angle_rad", "climb_m"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} = {getattr(self, name)}: expected a finite number")

    @property
    def end_angle_rad(self) -> float:
        return self.start_angle_rad + self.direction * self.sweep_rad

    @property
    def end_m(self) -> np.ndarray:
        angle = self.end_angle_rad
        return self.centre_m + np.array([self.radius_m * math.cos(angle), self.radius_m * math.sin(angle), self.climb_m])

    @property
    def end_tangent(self) -> np.ndarray:
        """Horizontal unit tangent at the end (the half-plane test is horizontal)."""
        angle = self.end_angle_rad
        return np.array([-self.direction * math.sin(angle), self.direction * math.cos(angle), 0.0])

    def altitude_at(self, position_m) -> float:
        """The helix's altitude at the polar angle of `position_m`, clamped to the arc."""
        if self.climb_m == 0.0 or self.sweep_rad == 0.0:
            return float(self.centre_m[2])
        polar = math.atan2(position_m[1] - self.centre_m[1], position_m[0] - self.centre_m[0])
        progress = (self.direction * (polar - self.start_angle_rad)) % (2.0 * math.pi)
        if progress > self.sweep_rad:  # outside the arc: clamp to the nearer of its ends
            progress = 0.0 if progress > math.pi + self.sweep_rad / 2.0 else self.sweep_rad
        return float(self.centre_m[2] + self.climb_m * progress / self.sweep_rad)

    def field(self, position_m, speed_mps: float, gains: VectorFieldGains) -> FieldCommand:
        orbit = orbit_command(position_m, self.centre_m, self.radius_m, self.direction, self.altitude_at(position_m),
                              speed_mps, gains)
        climb_rate = speed_mps * self.climb_m / (self.radius_m * self.sweep_rad) if self.sweep_rad > 0.0 else 0.0
        return FieldCommand(orbit.course_rad, orbit.altitude_m, orbit.course_rate_radps, climb_rate, orbit.cross_track_m)

    def pieces(self) -> tuple[ArcSegment, ...]:
        """Equal sub-arcs of at most `ARC_PIECE_MAX_SWEEP_RAD` each (module docstring)."""
        count = max(1, math.ceil(self.sweep_rad / ARC_PIECE_MAX_SWEEP_RAD - 1e-12))
        sweep, climb = self.sweep_rad / count, self.climb_m / count
        return tuple(ArcSegment(self.centre_m + np.array([0.0, 0.0, k * climb]), self.radius_m, self.direction,
                                self.start_angle_rad + self.direction * k * sweep, sweep, climb) for k in range(count))


Segment = Union[LineSegment, ArcSegment]


def _vector3(value, name: str) -> np.ndarray:
    vector = np.array(value, dtype=float)
    if vector.shape != (3,) or not np.isfinite(vector).all():
        raise ValueError(f"{name} = {value!r}: expected 3 finite numbers (ENU, m)")
    return vector


def segments_through_poses(poses, straight_tolerance_rad: float = 1e-9) -> list[Segment]:
    """The lines and arcs through consecutive poses (x, y, z, yaw; ENU, yaw counter-clockwise
    from east), read as circular interpolation: from each pose the path goes to the next one
    straight (equal yaws, within `straight_tolerance_rad`) or on the one arc that leaves the pose
    tangentially through the next, turning by the yaw change ψ₁ − ψ₀ (|turn| < π), of radius
    ρ = c/(2 sin(|turn|/2)) for the horizontal chord c, climbing linearly. (How a planner route
    travels as a nav_msgs/Path: `planner.route.joint_poses` writes such poses.)

    A pose pair that is not of that form — the chord's bearing is not ψ₀ + turn/2, as it is for
    any arc tangent to the first pose and for a line — is refused with the index of the pair."""
    array = np.asarray(poses, dtype=float)
    if array.ndim != 2 or array.shape[1] != 4 or len(array) < 2 or not np.isfinite(array).all():
        raise ValueError(f"poses of shape {array.shape}: expected at least two finite poses (x_m, y_m, z_m, yaw_rad)")
    segments: list[Segment] = []
    for k, ((x0, y0, z0, yaw0), (x1, y1, z1, yaw1)) in enumerate(zip(array, array[1:])):
        chord = math.hypot(x1 - x0, y1 - y0)
        if chord == 0.0:
            continue  # a repeated pose: nothing to fly between them
        turn = wrap_angle(yaw1 - yaw0)
        bearing_error = wrap_angle(math.atan2(y1 - y0, x1 - x0) - yaw0 - turn / 2.0)
        if abs(bearing_error) > CHORD_BEARING_TOLERANCE_RAD or abs(turn) >= math.pi - CHORD_BEARING_TOLERANCE_RAD:
            raise ValueError(f"poses[{k}] → poses[{k + 1}] = {array[k].tolist()} → {array[k + 1].tolist()}: expected the next pose on "
                             f"the line or arc leaving pose {k} tangentially (chord bearing ψ₀ + turn/2, off by {bearing_error:.3g} rad; "
                             "turn below π)")
        if abs(turn) <= straight_tolerance_rad:
            start, end = np.array([x0, y0, z0]), np.array([x1, y1, z1])
            length = float(np.linalg.norm(end - start))
            segments.append(LineSegment(start, (end - start) / length, length))
            continue
        direction = 1 if turn > 0.0 else -1
        radius = chord / (2.0 * math.sin(abs(turn) / 2.0))
        centre = [x0 - direction * radius * math.sin(yaw0), y0 + direction * radius * math.cos(yaw0), z0]
        segments.append(ArcSegment(centre, radius, direction, yaw0 - direction * math.pi / 2.0, abs(turn), z1 - z0))
    if not segments:
        raise ValueError(f"poses = {array.tolist()}: expected at least two distinct positions")
    return segments


CHORD_BEARING_TOLERANCE_RAD = 1e-6
"""How far a chord's bearing may be from ψ₀ + turn/2 (round-off of poses written as floats; a
pose pair that is not circular interpolation is off by far more)."""


def run_out(segments: Sequence[Segment], length_m: float) -> LineSegment:
    """The level line from the end of the last segment along its horizontal end tangent: what the
    aircraft flies past its goal (instead of orbiting the last arc)."""
    last = segments[-1]
    heading = np.array([last.end_tangent[0], last.end_tangent[1], 0.0])
    return LineSegment(last.end_m, heading / np.linalg.norm(heading), length_m)


@dataclass(frozen=True)
class FollowingEnvelope:
    """What the fields above guarantee for a path of lines and arcs of radius ≥ `radius_m`,
    flown from on the path at `speed_mps` by a plant with a first-order course hold of time
    constant `course_time_constant_s` and a zero-order hold of the command over `step_s`.

    Derivation (the linearised loops of the module docstring; both need ζ ≥ 1: `critically_damped`):
      - on an arc the held command lags the turning field by V dt/(2ρ) on average, which the
        orbit field makes up at the offset e_lag = V dt/(2 k_orbit) (at most: the held command's
        lead and the field also move within a step; measured 0.81 e_lag on a kinematic plant);
      - a half-plane is seen up to one step late, δ ≤ V dt past the joint. The worst joint is a
        reversal of turn (arc to arc the other way): δ past it the aircraft is off the new arc
        by δ²/(2ρ) + δ²/(2ρ) = δ²/ρ with a course error of 2δ/ρ; a loop with ζ ≥ 1 turns that
        rate V·2δ/ρ into an excursion of at most V (2δ/ρ) 2ζτ/e (the peak of its response to
        an initial rate, at t = 1/ω_n = 2ζτ), and the offset and the lag's change of side
        (from e_lag inside the new arc to e_lag outside) decay without overshoot.
    So |e| ≤ V dt/(2 k_orbit) + (V dt)²/ρ + 4 ζ τ V² dt/(e ρ) (ζ of the orbit loop at ρ); a
    line-to-arc joint gives half the last two terms. No turn asks the course hold for more than
    V/ρ + 2 V dt/(ρ τ) (the feed-forward and the course error after a reversal over τ):
    `peak_turn_rate_radps`, which must stay within the plant's limit for the bound to hold."""

    speed_mps: float
    step_s: float
    radius_m: float
    course_time_constant_s: float
    gains: VectorFieldGains

    @property
    def line_damping_ratio(self) -> float:
        return self.gains.line_damping_ratio(self.speed_mps, self.course_time_constant_s)

    @property
    def orbit_damping_ratio(self) -> float:
        return self.gains.orbit_damping_ratio(self.speed_mps, self.radius_m, self.course_time_constant_s)

    @property
    def critically_damped(self) -> bool:
        return self.line_damping_ratio >= 1.0 and self.orbit_damping_ratio >= 1.0

    @property
    def cross_track_bound_m(self) -> float:
        v, dt, rho, tau = self.speed_mps, self.step_s, self.radius_m, self.course_time_constant_s
        return (v * dt / (2.0 * self.gains.orbit_gain) + (v * dt) ** 2 / rho
                + 4.0 * self.orbit_damping_ratio * tau * v * v * dt / (math.e * rho))

    @property
    def peak_turn_rate_radps(self) -> float:
        v, rho = self.speed_mps, self.radius_m
        return v / rho + 2.0 * v * self.step_s / (rho * self.course_time_constant_s)

    @property
    def max_line_gain_per_m(self) -> float:
        """k_path ≤ π/(8 χ_∞ V τ): the largest line gain with ζ ≥ 1."""
        return math.pi / (8.0 * self.gains.approach_angle_rad * self.speed_mps * self.course_time_constant_s)

    @property
    def max_orbit_gain(self) -> float:
        """k_orbit ≤ ρ/(4 V τ): the largest orbit gain with ζ ≥ 1."""
        return self.radius_m / (4.0 * self.speed_mps * self.course_time_constant_s)


# ----------------------------------------------------------------------------- path manager

@dataclass(frozen=True)
class SegmentSwitch:
    """The manager left segment `from_index` for `to_index` at `time_s`, at `position_m`."""

    time_s: float
    from_index: int
    to_index: int
    position_m: np.ndarray


class PathManager:
    """B&M ch. 11 half-plane switching over a sequence of segments (module docstring).

    `update(t, position)` returns the segment piece to fly; `segment_index` is the index of the
    segment (as given) it belongs to; `switches` records every change of segment."""

    def __init__(self, segments: Sequence[Segment]):
        self.segments = tuple(segments)
        if not self.segments:
            raise ValueError("segments = (): expected at least one line or arc to fly")
        for k, segment in enumerate(self.segments):
            if not isinstance(segment, (LineSegment, ArcSegment)):
                raise ValueError(f"segments[{k}] = {segment!r}: expected a LineSegment or an ArcSegment")
        self._legs = [(k, piece) for k, segment in enumerate(self.segments) for piece in segment.pieces()]
        self._leg = 0
        self.switches: list[SegmentSwitch] = []

    @property
    def segment_index(self) -> int:
        return self._current[0]

    @property
    def _current(self) -> tuple[int, Segment]:
        """The leg being flown (the last one once the path is finished)."""
        return self._legs[min(self._leg, len(self._legs) - 1)]

    @property
    def finished(self) -> bool:
        """True once the aircraft has crossed the end half-plane of the last segment."""
        return self._leg == len(self._legs)

    def update(self, t: float, position_m) -> Segment:
        """Advance past every end half-plane the aircraft is in; the piece to fly now."""
        while not self.finished and self._in_end_half_plane(self._current[1], position_m):
            before = self.segment_index
            self._leg += 1
            if not self.finished and self.segment_index != before:
                self.switches.append(SegmentSwitch(t, before, self.segment_index, np.array(position_m, dtype=float)))
        return self._current[1]

    @staticmethod
    def _in_end_half_plane(piece: Segment, position_m) -> bool:
        end, tangent = piece.end_m, piece.end_tangent
        return (position_m[0] - end[0]) * tangent[0] + (position_m[1] - end[1]) * tangent[1] >= 0.0


# ----------------------------------------------------------------------------- guidance

def plant_command(plant, state: np.ndarray, position_m, field_command: FieldCommand, course_rad: float,
                  airspeed_mps: float) -> np.ndarray:
    """The (χ_c, V_c, h_c) triple for `plant`, with its own leads.

    The desired velocity is V_c along `course_rad` climbing at the field's climb rate; the desired
    acceleration turns it at the field's course rate. `plant.command_for` maps them onto the
    plant's command with the plant's leads (course and altitude); its altitude, led from the
    current one, is moved onto the path's: h_c = h_path + (h_led − z).
    """
    sin_c, cos_c = math.sin(course_rad), math.cos(course_rad)
    velocity = np.array([airspeed_mps * sin_c, airspeed_mps * cos_c, field_command.climb_rate_mps])
    turn = field_command.course_rate_radps * airspeed_mps
    acceleration = np.array([turn * cos_c, -turn * sin_c, 0.0])
    course, airspeed, led_altitude = plant.command_for(state, velocity, acceleration)
    return np.array([course, airspeed, field_command.altitude_m + (led_altitude - position_m[2])])


class PathFollowingGuidance:
    """Flies a sequence of segments at a constant airspeed, behind the project's guidance call.

    `plant` offers `kinematics(state)` and `command_for(state, velocity_des, accel_des)`."""

    def __init__(self, plant, segments: Sequence[Segment], airspeed_mps: float, gains: VectorFieldGains = VectorFieldGains()):
        self.plant = plant
        self.manager = PathManager(segments)
        self.airspeed_mps = positive_finite(airspeed_mps, "airspeed_mps", "a positive airspeed (m/s)")
        self.gains = gains
        self.last_field: FieldCommand | None = None

    def command(self, t: float, state: np.ndarray, neighbours: Sequence, broadcast) -> np.ndarray:
        """`neighbours` are not used (a single aircraft's path); `broadcast` is called once."""
        own = self.plant.kinematics(state)
        speed = math.hypot(own.velocity_mps[0], own.velocity_mps[1])
        piece = self.manager.update(t, own.position_m)
        self.last_field = piece.field(own.position_m, speed, self.gains)
        broadcast(NO_CORRECTION, None)
        return plant_command(self.plant, state, own.position_m, self.last_field, self.last_field.course_rad, self.airspeed_mps)

    def diagnostics(self) -> dict[str, object]:
        out: dict[str, object] = {"segment": self.manager.segment_index, "path_finished": self.manager.finished,
                                  "segment_switches": len(self.manager.switches)}
        if self.last_field is not None:
            out["cross_track_m"] = self.last_field.cross_track_m
        return out
