"""A ROS-free flight of paper 000's circular formation on `KinematicPlant` aircraft, for the tests
and bench/paper000_kinematic.py (tests only: formation_guidance itself never imports the simulator).

Every aircraft hears every other one exactly (age 0, no correction): the avoidance is tested
here, not the communication. Each step: every guidance commands from the states at t_k, then
every plant steps to t_{k+1}.

Aircraft: `kinematic_zagi.ZAGI_KINEMATIC`.
Orbit: ρ = 150 m, clockwise (paper 000's Sub-algorithms 2 and 4 are written for clockwise
  motion), at 100 m; the steady bank on it is atan(13.5²/(9.81·150)) = 7°, well inside the limit.
  Four aircraft 90° apart are 212 m apart, outside d_o = 100 m, so the target formation itself
  triggers no avoidance; T_tresh = 5·10³ m² is reached once i leads i+1 by asin(5000/150²) = 12.8°.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from collision_avoidance.apffcm import Apffcm, CircularAvoidanceParams, StandardApf
from event_comm import NO_CORRECTION, NeighbourEstimate
from formation_guidance.circular_formation import CircularFormationGuidance, Orbit
from formation_guidance.path_following import VectorFieldGains
from formation_guidance.phase_spacing import PhaseSpacing
from kinematic_zagi import MAX_AIRSPEED_MPS, MIN_AIRSPEED_MPS, NOMINAL_AIRSPEED_MPS, ZAGI_KINEMATIC, BroadcastCounter

ORBIT = Orbit((0.0, 0.0, 100.0), 150.0, -1)
IDS = ("uav1", "uav2", "uav3", "uav4")
TARGET_PHASES_RAD = {a: -k * math.pi / 2.0 for k, a in enumerate(IDS)}
"""uav1 leads, then uav2, uav3, uav4, each 90° behind the one before it."""
PHASE_GAIN_PER_S = 0.04
"""k_θ: 6 m/s of speed per radian of mean phase error, saturating beyond 0.58 rad; four aircraft
hearing each other close their relative errors at (4/3) k_θ = 0.053/s (the complete graph's
Laplacian over 3 neighbours)."""
SPACING = PhaseSpacing(NOMINAL_AIRSPEED_MPS, PHASE_GAIN_PER_S, ORBIT.radius_m, MIN_AIRSPEED_MPS, MAX_AIRSPEED_MPS)
GAINS = VectorFieldGains(orbit_gain=2.0)
"""k_orbit = 2: ζ = 1/(2√(k V τ/ρ)) ≥ 1.05 up to v_max (path_following), the course command's
zero-order-hold offset V dt/(2k) ≤ 0.21 m at dt = 0.05 s."""
DANGER_RADIUS_M = 100.0
OVERTAKE_THRESHOLD_M2 = 5.0e3
REPULSION_GAIN_M4PS, PATH_WEIGHT = 5.0e6, 0.5
"""k_r and η: the course depends on k_r/η alone (atan2 is scale-free); at k_r/η = 10⁷ m⁴/s the repulsion
equals the path term η·v_0 at 64 m and the standard APF turns its overtaken aircraft round,
as in paper 000's Fig. 1."""


def avoidance_params(speed_rule: str = "switched", repulsion_gain_m4ps: float = REPULSION_GAIN_M4PS, path_weight: float = PATH_WEIGHT):
    return CircularAvoidanceParams(repulsion_gain_m4ps=repulsion_gain_m4ps, path_weight=path_weight,
                                   min_airspeed_mps=MIN_AIRSPEED_MPS, max_airspeed_mps=MAX_AIRSPEED_MPS,
                                   danger_radius_m=DANGER_RADIUS_M, overtake_threshold_m2=OVERTAKE_THRESHOLD_M2,
                                   speed_rule=speed_rule)


def make_avoidance(method: str, params: CircularAvoidanceParams):
    return {"none": lambda: None, "apffcm": lambda: Apffcm(params), "standard_apf": lambda: StandardApf(params)}[method]()


def on_orbit_state(phase_rad: float, airspeed_mps: float = NOMINAL_AIRSPEED_MPS, radial_offset_m: float = 0.0) -> np.ndarray:
    """A kinematic state at phase θ (`phase_spacing` convention) on the orbit, flying its tangent."""
    polar = ORBIT.direction * phase_rad
    radius = ORBIT.radius_m + radial_offset_m
    position = (ORBIT.centre_m[0] + radius * math.cos(polar), ORBIT.centre_m[1] + radius * math.sin(polar), ORBIT.altitude_m)
    yaw = polar + ORBIT.direction * math.pi / 2.0
    return ZAGI_KINEMATIC.initial_state(position, airspeed_mps, yaw)


OVERTAKING_START_PHASES_RAD = {"uav1": -math.pi / 4.0, "uav2": 0.0, "uav3": -math.pi / 2.0, "uav4": -math.pi}
"""Paper 000's overtaking case: uav1 45° (115 m) behind uav2 and required 90° ahead of it; the
others in their target places relative to uav2."""


@dataclass
class Flight:
    """Sampled at every step k (t_k): positions (n, 4, 3), courses and airspeeds flown (n, 4), the
    plant commands (n, 4, 3), the guidance's course commands before the plant's lead (n, 4), and
    whether each aircraft avoided (n, 4). Aircraft in the order of `ids`."""

    ids: tuple[str, ...]
    times_s: np.ndarray
    positions_m: np.ndarray
    courses_rad: np.ndarray
    airspeeds_mps: np.ndarray
    commands: np.ndarray
    guidance_courses_rad: np.ndarray
    avoiding: np.ndarray

    def index(self, aircraft_id: str) -> int:
        return self.ids.index(aircraft_id)

    def pair_distances_m(self) -> dict[tuple[str, str], np.ndarray]:
        return {(a, b): np.linalg.norm(self.positions_m[:, i, :2] - self.positions_m[:, j, :2], axis=1)
                for i, a in enumerate(self.ids) for j, b in enumerate(self.ids) if i < j}

    def min_separation_m(self) -> float:
        return min(float(d.min()) for d in self.pair_distances_m().values())


def fly(start_phases_rad: dict[str, float], method: str, duration_s: float, step_s: float = 0.05,
        params: CircularAvoidanceParams | None = None) -> Flight:
    params = avoidance_params() if params is None else params
    ids = tuple(start_phases_rad)
    guidances = {a: CircularFormationGuidance(ZAGI_KINEMATIC, a, ORBIT, TARGET_PHASES_RAD, SPACING, GAINS,
                                              make_avoidance(method, params)) for a in ids}
    states = {a: on_orbit_state(start_phases_rad[a]) for a in ids}
    steps = int(round(duration_s / step_s))
    shape = (steps, len(ids))
    positions, commands = np.zeros(shape + (3,)), np.zeros(shape + (3,))
    courses, airspeeds, guidance_courses, avoiding = np.zeros(shape), np.zeros(shape), np.zeros(shape), np.zeros(shape, bool)
    for k in range(steps):
        t = k * step_s
        estimates = {a: NeighbourEstimate(a, states[a][:3].copy(), ZAGI_KINEMATIC.kinematics(states[a]).velocity_mps, 0.0,
                                          NO_CORRECTION) for a in ids}
        for i, a in enumerate(ids):
            neighbours = [estimates[b] for b in ids if b != a]
            broadcast = BroadcastCounter()
            commands[k, i] = guidances[a].command(t, states[a], neighbours, broadcast)
            assert broadcast.calls == 1, f"{a} at t = {t} s broadcast {broadcast.calls} times: expected once a step"
            step = guidances[a].last_step
            positions[k, i], courses[k, i], airspeeds[k, i] = states[a][:3], states[a][3], states[a][4]
            guidance_courses[k, i] = step.course_cmd_rad
            avoiding[k, i] = step.avoidance is not None and step.avoidance.active
        for i, a in enumerate(ids):
            states[a] = ZAGI_KINEMATIC.step(states[a], commands[k, i], t, step_s)
    return Flight(ids, np.arange(steps) * step_s, positions, courses, airspeeds, commands, guidance_courses, avoiding)
