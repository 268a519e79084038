"""Aircraft plants: pure `step(state, command, t, dt) -> state` objects, integrated with RK4.

Two models share one interface:

* `PointMassPlant` — paper 001 eq. (1)-(3): the 3-DOF fixed-wing point mass with states
  (V, γ, ψ, x, y, z) and input u = [T − D, L cos φ, L sin φ] (N).
* `KinematicPlant` — paper 000 eq. (1) below an autopilot: states (x, y, z, χ, V) with
  first-order course, airspeed and altitude responses and their limits.

Both expose `kinematics(state)` (ENU position, velocity and attitude for messages and
neighbours) and `command_for(state, velocity_des, accel_des)`, which maps a guidance demand
(desired ENU velocity and acceleration) onto the plant's own input, within its limits.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from collision_avoidance import AccelerationEnvelope

from .frames import course_to_yaw, velocity_from_course, wrap_angle, yaw_to_course

GRAVITY_MPS2 = 9.8  # paper 001, §4: g = 9.8 m/s²
GRAVITY_VECTOR_MPS2 = np.array([0.0, 0.0, GRAVITY_MPS2])
"""E_i of eq. (3), ENU (m/s²); read-only, shared by every step."""
GRAVITY_VECTOR_MPS2.flags.writeable = False

Disturbance = Callable[[float], np.ndarray]
"""Time → additive ENU acceleration disturbance d_i(t) (m/s²), paper 001 eq. (3)."""


def no_disturbance(_t: float) -> np.ndarray:
    return np.zeros(3)


def rk4_step(derivative: Callable[[float, np.ndarray], np.ndarray], t: float, state: np.ndarray, dt: float) -> np.ndarray:
    """One classical Runge-Kutta step of ẋ = f(t, x)."""
    k1 = derivative(t, state)
    k2 = derivative(t + dt / 2.0, state + dt / 2.0 * k1)
    k3 = derivative(t + dt / 2.0, state + dt / 2.0 * k2)
    k4 = derivative(t + dt, state + dt * k3)
    return state + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@dataclass(frozen=True)
class Kinematics:
    """What the world (messages, neighbours, recorder) sees of an aircraft. ENU, SI, radians."""

    position_m: np.ndarray
    velocity_mps: np.ndarray
    roll_rad: float
    pitch_rad: float
    yaw_rad: float


class Plant(Protocol):
    state_names: tuple[str, ...]

    def initial_state(self, position_m, airspeed_mps: float, yaw_rad: float, flight_path_rad: float) -> np.ndarray: ...

    def step(self, state: np.ndarray, command: np.ndarray, t: float, dt: float) -> np.ndarray: ...

    def kinematics(self, state: np.ndarray) -> Kinematics: ...

    def command_for(self, state: np.ndarray, velocity_des: np.ndarray, accel_des: np.ndarray) -> np.ndarray: ...


def wind_axes_of(cos_flight_path: float, sin_flight_path: float, cos_yaw: float, sin_yaw: float) -> np.ndarray:
    """The wind axes as the columns of a 3×3 matrix (`PointMassPlant.input_matrix`), from the
    cosines and sines of the flight-path angle γ and the ENU yaw ψ."""
    cg, sg, cy, sy = cos_flight_path, sin_flight_path, cos_yaw, sin_yaw
    return np.array((
        cg * cy, -sg * cy, -sy,
        cg * sy, -sg * sy, cy,
        sg, cg, 0.0,
    )).reshape(3, 3)  # built flat: the same C-ordered matrix in less time than from nested rows


@dataclass(frozen=True)
class PointMassLimits:
    """min_load_factor ≤ 0: the most negative lift, in g (0: lift never pulls downwards)."""

    max_thrust_n: float
    max_load_factor: float
    max_bank_rad: float
    min_airspeed_mps: float
    min_load_factor: float = 0.0


@dataclass(frozen=True)
class PointMassPlant:
    """Paper 001 eq. (1): 3-DOF point mass with thrust, lift and bank as inputs.

        V' = (T − D)/m − g sin γ
        γ' = (L cos φ − m g cos γ)/(m V)
        ψ' = L sin φ /(m V cos γ)
        x' = V cos γ cos ψ,  y' = V cos γ sin ψ,  z' = V sin γ

    The OCR swaps the names of γ and φ in the text; we follow the equations and the physics:
    γ is the flight-path angle, φ the bank angle. The disturbance is the acceleration d_i of
    eq. (3) (v' = B u − E + d), projected onto the wind axes so that (1) and (3) stay one model.
    Drag D = ½ ρ V² S C_D enters only through the thrust limit, since the input is T − D.
    Bank is an input, not a state, so `kinematics` reports roll 0.

    `drag_error_fraction` ε makes the aircraft's real drag (1 + ε) D while everything it computes
    (the input u₁ = T − D, the known acceleration of eq. 3) uses D: an unmodelled deceleration
    ε D(V)/m along the velocity, which depends on the state (∝ V²), unlike d(t).
    `unknown_acceleration` is the whole of what eq. 3's model does not know: d(t) and that term.
    """

    mass_kg: float
    limits: PointMassLimits
    drag_area_m2: float = 0.5  # S·C_D
    air_density_kgpm3: float = 1.225
    disturbance: Disturbance = no_disturbance
    drag_error_fraction: float = 0.0
    state_names: tuple[str, ...] = ("airspeed", "flight_path", "yaw", "x", "y", "z")

    def initial_state(self, position_m, airspeed_mps, yaw_rad, flight_path_rad=0.0) -> np.ndarray:
        x, y, z = position_m
        return np.array([airspeed_mps, flight_path_rad, yaw_rad, x, y, z], dtype=float)

    def acceleration_envelope(self, state: np.ndarray) -> AccelerationEnvelope:
        """The accelerations this aircraft can fly now, in the wind axes of its velocity (thrust and
        drag along it, lift up to n_max g within the bank limit across it), for the
        acceleration-level safety filter; lift is never negative there (see `AccelerationEnvelope`)."""
        return AccelerationEnvelope.point_mass(self.mass_kg, self.drag_n(state[0]), self.limits.max_thrust_n, self.limits.max_load_factor,
                                               self.limits.max_bank_rad, state[1], GRAVITY_MPS2)

    def unmodelled_drag_mps2(self, airspeed_mps: float) -> float:
        """ε D(V)/m: the deceleration the model does not know of (m/s²)."""
        return self.drag_error_fraction * self.drag_n(airspeed_mps) / self.mass_kg

    def unknown_acceleration(self, state: np.ndarray, t: float) -> np.ndarray:
        """w = d(t) − ε D(V)/m ê_v (m/s², ENU): what v' has beyond B u − E (the observer's target)."""
        gamma, yaw = state[1], state[2]
        along = np.array([math.cos(gamma) * math.cos(yaw), math.cos(gamma) * math.sin(yaw), math.sin(gamma)])
        return self.disturbance(t) - self.unmodelled_drag_mps2(state[0]) * along

    def drag_n(self, airspeed_mps: float) -> float:
        return 0.5 * self.air_density_kgpm3 * airspeed_mps**2 * self.drag_area_m2

    def input_matrix(self, flight_path_rad: float, yaw_rad: float) -> np.ndarray:
        """B_i of eq. (3) without the 1/m factor: columns are the wind axes (along the velocity,
        lift-up, and left: positive L sin φ turns counter-clockwise, increasing the ENU yaw ψ)."""
        return wind_axes_of(math.cos(flight_path_rad), math.sin(flight_path_rad), math.cos(yaw_rad), math.sin(yaw_rad))

    def known_acceleration(self, state: np.ndarray, command: np.ndarray) -> np.ndarray:
        """B_i u_i − E_i of eq. (3) (m/s², ENU): what the input does, without the disturbance.

        Eq. (3) lists the drag in E_i as well as in u₁ = T − D; with u₁ = T − D (eq. 1's form,
        and the issue's) that would count it twice, so here E_i is gravity alone."""
        return self.input_matrix(state[1], state[2]) @ np.asarray(command, float) / self.mass_kg - GRAVITY_VECTOR_MPS2

    def acceleration(self, state: np.ndarray, command: np.ndarray, t: float) -> np.ndarray:
        """v' = B_i u_i − E_i + w, eq. (3): the ENU acceleration eq. (1) produces."""
        return self.known_acceleration(state, command) + self.unknown_acceleration(state, t)

    def forces(self, state: np.ndarray, command: np.ndarray) -> tuple[float, float, float]:
        """(thrust T in N, lift L in N, bank φ in rad) behind u = [T − D, L cos φ, L sin φ], with
        |φ| ≤ 90° (a downward u₂ is negative lift, as `command_for` makes it)."""
        thrust_minus_drag, lift_cos_bank, lift_sin_bank = command
        sign = -1.0 if lift_cos_bank < 0.0 else 1.0
        return (float(thrust_minus_drag + self.drag_n(state[0])), sign * math.hypot(lift_cos_bank, lift_sin_bank),
                math.atan2(sign * lift_sin_bank, abs(lift_cos_bank)))

    def command_of(self, state: np.ndarray, thrust_n: float, lift_n: float, bank_rad: float) -> np.ndarray:
        """u = [T − D, L cos φ, L sin φ] of eq. (1)-(3) at the state's airspeed (the inverse of `forces`)."""
        return np.array([thrust_n - self.drag_n(state[0]), lift_n * math.cos(bank_rad), lift_n * math.sin(bank_rad)])

    def derivative(self, t: float, state: np.ndarray, command: np.ndarray) -> np.ndarray:
        # Python floats where numpy scalars were: the same IEEE operations, a third of the time. The
        # airspeed stays a numpy scalar, so that a zero airspeed still divides to ±inf as before.
        airspeed = state[0]
        gamma, yaw = state[1:3].tolist()
        thrust_minus_drag, lift_cos_bank, lift_sin_bank = np.asarray(command, float).tolist()
        cg, sg, cy, sy = math.cos(gamma), math.sin(gamma), math.cos(yaw), math.sin(yaw)  # each worked out once per stage
        if self.disturbance is no_disturbance:  # Bᵀ·0 is +0.0 on every axis: the same sums without building B
            d_along = d_up = d_side = 0.0
        else:
            d_along, d_up, d_side = (wind_axes_of(cg, sg, cy, sy).T @ self.disturbance(t)).tolist()
        m, g = self.mass_kg, GRAVITY_MPS2
        if self.drag_error_fraction:
            d_along = d_along - self.unmodelled_drag_mps2(airspeed)
        return np.array([
            thrust_minus_drag / m - g * sg + d_along,
            (lift_cos_bank - m * g * cg) / (m * airspeed) + d_up / airspeed,
            (lift_sin_bank / m + d_side) / (airspeed * cg),
            airspeed * cg * cy,
            airspeed * cg * sy,
            airspeed * sg,
        ])

    def step(self, state, command, t, dt):
        nxt = rk4_step(lambda tau, s: self.derivative(tau, s, command), t, state, dt)
        nxt[2] = wrap_angle(nxt[2])
        return nxt

    def kinematics(self, state) -> Kinematics:
        airspeed, gamma, yaw = state[0], state[1], state[2]
        velocity = airspeed * np.array([math.cos(gamma) * math.cos(yaw), math.cos(gamma) * math.sin(yaw), math.sin(gamma)])
        return Kinematics(state[3:6].copy(), velocity, 0.0, gamma, yaw)

    def command_for(self, state, velocity_des, accel_des):
        """Invert eq. (3): u = m B⁻¹ (a_des + E), then respect thrust, load-factor and bank limits.

        The disturbance is not compensated here: a guidance that estimates it (paper 001's
        observer, §3.1) subtracts its estimate from a_des itself (eq. 40).
        """
        airspeed, gamma, yaw = state[0], state[1], state[2]
        m, g = self.mass_kg, GRAVITY_MPS2
        wind_axes = self.input_matrix(gamma, yaw)  # orthonormal: inverse = transpose
        u = m * wind_axes.T @ (np.asarray(accel_des, float) + GRAVITY_VECTOR_MPS2)
        drag = self.drag_n(airspeed)
        u[0] = min(max(u[0], -drag), self.limits.max_thrust_n - drag)
        if airspeed < self.limits.min_airspeed_mps:
            u[0] = self.limits.max_thrust_n - drag
        # A push-over is negative lift at a small bank (L < 0, |φ| < 90°), down to the minimum
        # load factor; with none allowed it gets zero vertical lift. It is never an inverted
        # lift vector, whose bank, clamped, would become an unwanted hard turn.
        min_lift = self.limits.min_load_factor * m * g
        if u[1] >= 0.0 or min_lift == 0.0:
            vertical = max(u[1], 0.0)
            lift, bank = math.hypot(vertical, u[2]), math.atan2(u[2], vertical)
        else:
            lift, bank = -math.hypot(u[1], u[2]), math.atan2(-u[2], -u[1])
        lift = min(max(lift, min_lift), self.limits.max_load_factor * m * g)
        bank = min(max(bank, -self.limits.max_bank_rad), self.limits.max_bank_rad)
        u[1], u[2] = lift * math.cos(bank), lift * math.sin(bank)
        return u


@dataclass(frozen=True)
class KinematicPlantLimits:
    min_airspeed_mps: float
    max_airspeed_mps: float
    max_turn_rate_radps: float
    max_climb_rate_mps: float


@dataclass(frozen=True)
class KinematicPlant:
    """Paper 000 eq. (1) with an autopilot closing course, airspeed and altitude loops.

        x_E' = V sin χ + w_E,  x_N' = V cos χ + w_N           (eq. 1, ENU components, plus wind)
        χ'   = sat(wrap(χ_c − χ)/τ_χ, ±ω_max)                first-order course hold
        V'   = (sat(V_c, v_min, v_max) − V)/τ_V              first-order airspeed hold
        z'   = h',  h'' = (sat((z_c − z)/τ_h, ±h'_max) − h')/τ_climb

    The altitude hold is first order in its demand, z_c → climb rate, and the climb rate follows
    with its own short lag τ_climb, so that the vertical speed is a state the aircraft can report.
    State (x, y, z, χ, V, h'); command (χ_c rad, V_c m/s, z_c m). `wind` is a ground-velocity
    disturbance (m/s): the kinematic model has no force balance to put an acceleration in, so a
    scenario's disturbance amplitudes are read as wind speeds for it. `kinematics` reports the
    air-relative velocity (the state has no time to evaluate the wind at): with wind, positions
    are ground truth but the reported velocity is not.
    """

    tau_course_s: float
    tau_airspeed_s: float
    tau_altitude_s: float
    tau_climb_s: float
    limits: KinematicPlantLimits
    wind: Disturbance = no_disturbance
    state_names: tuple[str, ...] = ("x", "y", "z", "course", "airspeed", "climb_rate")

    def initial_state(self, position_m, airspeed_mps, yaw_rad, flight_path_rad=0.0) -> np.ndarray:
        x, y, z = position_m
        climb_rate = airspeed_mps * math.sin(flight_path_rad)
        return np.array([x, y, z, yaw_to_course(yaw_rad), airspeed_mps, climb_rate], dtype=float)

    def derivative(self, t: float, state: np.ndarray, command: np.ndarray) -> np.ndarray:
        lim = self.limits
        z, course, airspeed, climb_rate = state[2], state[3], state[4], state[5]
        course_cmd, airspeed_cmd, altitude_cmd = command
        # min(max()) on scalars: np.clip's value (NaN stays NaN), without its array machinery
        turn_rate = min(max(wrap_angle(course_cmd - course) / self.tau_course_s, -lim.max_turn_rate_radps), lim.max_turn_rate_radps)
        airspeed_target = min(max(airspeed_cmd, lim.min_airspeed_mps), lim.max_airspeed_mps)
        climb_target = min(max((altitude_cmd - z) / self.tau_altitude_s, -lim.max_climb_rate_mps), lim.max_climb_rate_mps)
        wind = self.wind(t)
        return np.array([
            airspeed * math.sin(course) + wind[0],
            airspeed * math.cos(course) + wind[1],
            climb_rate + wind[2],
            turn_rate,
            (airspeed_target - airspeed) / self.tau_airspeed_s,
            (climb_target - climb_rate) / self.tau_climb_s,
        ])

    def step(self, state, command, t, dt):
        nxt = rk4_step(lambda tau, s: self.derivative(tau, s, command), t, state, dt)
        nxt[3] = wrap_angle(nxt[3])
        return nxt

    def kinematics(self, state) -> Kinematics:
        x, y, z, course, airspeed, climb_rate = state
        velocity = velocity_from_course(airspeed, course, climb_rate)
        pitch = math.asin(max(-1.0, min(1.0, climb_rate / airspeed)))
        return Kinematics(np.array([x, y, z]), velocity, 0.0, pitch, course_to_yaw(course))

    def command_for(self, state, velocity_des, accel_des):
        """Course and airspeed of the desired horizontal velocity, altitude one lag ahead.

        The first-order course hold lags a turning demand by τ_χ·χ̇_des, so the command leads
        the desired course by that much; χ̇_des = (v_N a_E − v_E a_N)/|v_h|² is the turn rate of
        the desired velocity under the desired acceleration.
        """
        v_east, v_north, v_up = velocity_des
        a_east, a_north = accel_des[0], accel_des[1]
        speed_sq = max(v_east**2 + v_north**2, 1e-9)
        course_rate_des = (v_north * a_east - v_east * a_north) / speed_sq
        course_cmd = math.atan2(v_east, v_north) + self.tau_course_s * course_rate_des
        altitude_cmd = state[2] + v_up * self.tau_altitude_s
        return np.array([course_cmd, math.sqrt(speed_sq), altitude_cmd])
