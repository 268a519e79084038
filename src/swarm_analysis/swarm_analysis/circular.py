"""Paper 000's numbers of a circular-formation run (Muslimov 2025, §3 and Table 1): from a
recording (`flight_of_recording`) or from the in-process runner's step hook (`FlightRecorder`),
the same `CircularFlight` and the same `paper000_stats`.

What is measured (the formulas and their interpretations are `paper000`'s):
- per pair (i, i+1), i the aircraft the target formation puts ahead (the ordering rule, central
  angle ≤ π), over its manoeuvre window: I_course, I_path, U, χ_sum, the largest course deviation
  and the closest approach; whether i started behind i+1 (the overtaking case) and ended ahead;
- whether a pair avoids at a sample is decided by the scenario's own rule (APFfCM's Condition 1,
  the standard APF's d ≤ d_o) on the recorded positions, not on the aircraft's neighbour estimates:
  with a broadcast every step those are the last step's states extrapolated at their velocity,
  so the two can differ for a step at the edges of a window;
- swarm-wide: the largest course deviation of each aircraft, the largest distance to the orbit,
  the time to re-form (every aircraft from then on within REFORM_PATH_TOLERANCE_M of the orbit and
  REFORM_PHASE_TOLERANCE_RAD of its slot's phase relative to the first aircraft) and whether the
  aircraft end in the target order.

The manoeuvre window ends at the first sample after the pair's last avoiding one from which both
stay within WINDOW_PATH_TOLERANCE_M of the orbit and WINDOW_COURSE_TOLERANCE_RAD of its tangent
course (`paper000.manoeuvre_window`). U's α_χ is each aircraft's own course-loop rate
(`course_loop_rate_per_s` of its model: 1/τ_χ kinematic, ω_nχ 6-DOF). Samples are the steps at
which every aircraft commanded (the final state, which has no command, is left out); the flown
course is that of the recorded ground velocity, the flown speed its horizontal modulus (the
airspeed in still air).
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from formation_guidance.phase_spacing import required_ahead

from . import paper000
from .reader import Recording, stamp_keys, track_arrays

WINDOW_PATH_TOLERANCE_M = 1.0
WINDOW_COURSE_TOLERANCE_RAD = math.radians(5.0)
REFORM_PATH_TOLERANCE_M = 1.0
REFORM_PHASE_TOLERANCE_RAD = math.radians(2.0)


@dataclass
class CircularFlight:
    """A run sampled at its commanded steps: times (n,), positions and ground velocities (n, k, 3),
    course and airspeed commands (n, k); aircraft in the order of `ids`."""

    ids: tuple[str, ...]
    times_s: np.ndarray
    positions_m: np.ndarray
    velocities_mps: np.ndarray
    course_cmd_rad: np.ndarray
    airspeed_cmd_mps: np.ndarray

    @property
    def courses_rad(self) -> np.ndarray:
        return np.arctan2(self.velocities_mps[..., 0], self.velocities_mps[..., 1])

    @property
    def speeds_mps(self) -> np.ndarray:
        return np.hypot(self.velocities_mps[..., 0], self.velocities_mps[..., 1])

    def index(self, aircraft_id: str) -> int:
        return self.ids.index(aircraft_id)


def flight_of_recording(recording: Recording) -> CircularFlight:
    """The recorded states and commands at the stamps every aircraft has both of."""
    ids = recording.ids
    states = {a: track_arrays(recording.tracks[a]) for a in ids}
    commands = {a: recording.commands[a].arrays() for a in ids}
    common = None
    for a in ids:
        keys = np.intersect1d(stamp_keys(states[a][0]), stamp_keys(commands[a][0]))
        common = keys if common is None else np.intersect1d(common, keys)
    positions, velocities, command = [], [], []
    for a in ids:
        state_index = np.searchsorted(stamp_keys(states[a][0]), common)
        command_index = np.searchsorted(stamp_keys(commands[a][0]), common)
        positions.append(states[a][1][state_index])
        velocities.append(states[a][2][state_index])
        command.append(commands[a][1][command_index])
    command = np.stack(command, axis=1)
    return CircularFlight(ids, common * 1e-6, np.stack(positions, axis=1), np.stack(velocities, axis=1), command[..., 0],
                          command[..., 1])


class FlightRecorder:
    """In-process step hook: every aircraft's state and command at each commanded step (after
    the aircraft decided step k, before the next advance), as a `CircularFlight`."""

    def __init__(self, ids: tuple[str, ...]):
        self.ids = ids
        self.swarm = None
        self.times, self.positions, self.velocities, self.commands = [], [], [], []

    def advanced(self, k: int, swarm) -> None:
        self.swarm = swarm  # the runner hands the swarm to hooks here only

    def published(self, k: int, t_ns: int, messages) -> None:
        if k >= self.swarm.scenario.final_step:
            return
        agents = self.swarm.agents
        kinematics = [agent.kinematics() for agent in agents]
        self.times.append(agents[0].time_of(k))
        self.positions.append([kin.position_m for kin in kinematics])
        self.velocities.append([kin.velocity_mps for kin in kinematics])
        self.commands.append([agent.command[:2] for agent in agents])

    @property
    def flight(self) -> CircularFlight:
        commands = np.array(self.commands, float)
        return CircularFlight(self.ids, np.array(self.times), np.array(self.positions, float), np.array(self.velocities, float),
                              commands[..., 0], commands[..., 1])


@dataclass
class PairStats:
    """One pair (i = `ahead`, the aircraft required ahead; i+1 = `behind`), metrics over its
    manoeuvre window (None when the pair never avoided)."""

    ahead: str
    behind: str
    started_behind: bool  # i behind i+1 at the first sample: the overtaking case
    ended_ahead: bool
    order_changes: int  # sign changes of the oriented T_prod
    avoiding_s: float  # time the pair avoided
    min_distance_m: float
    min_distance_t_s: float
    window_s: Optional[list]
    integral_course_rad_s: Optional[float] = None
    integral_path_m_s: Optional[float] = None
    control_effort: Optional[float] = None
    chi_sum_rad: Optional[float] = None
    max_course_deviation_rad: Optional[float] = None  # of either aircraft in the window
    max_command_deviation_rad: Optional[float] = None  # of the course commands, likewise: the turn asked for

    @property
    def name(self) -> str:
        return f"{self.ahead}-{self.behind}"

    @property
    def overtook(self) -> bool:
        return self.started_behind and self.ended_ahead


@dataclass
class Paper000Stats:
    orbit_center_m: list
    orbit_radius_m: float
    orbit_direction: int  # +1 counter-clockwise
    method: str
    danger_radius_m: Optional[float]
    overtake_threshold_m2: Optional[float]
    course_loop_rate_per_s: dict
    max_course_deviation_rad: dict  # per aircraft, whole run, unwrapped from the first sample
    max_path_error_m: float
    min_separation_m: float
    time_to_reform_s: Optional[float]
    in_target_order: bool  # at the last sample, every pair next to each other round the target (slots < π apart)
    pairs: list[PairStats] = field(default_factory=list)

    @property
    def overtaking_pairs(self) -> list[PairStats]:
        """The pairs of the paper's case: they started in the wrong order and avoided."""
        return [p for p in self.pairs if p.started_behind and p.window_s is not None]


def target_phases_rad(scenario) -> dict[str, float]:
    """θ*_k of every aircraft (along the direction of flight, `phase_spacing`'s convention)."""
    orbit = scenario.formation
    return {a.id: orbit.sense * a.phase_rad for a in scenario.aircraft}


def oriented_ordering_m2(positions_ahead, positions_behind, centre_m, direction: int) -> np.ndarray:
    """−s·T_prod of (i, i+1) at every sample (`apffcm.ordering_product`, vectorised): > 0 when i is ahead."""
    a = np.asarray(positions_ahead, float)[..., :2] - np.asarray(centre_m[:2], float)
    b = np.asarray(positions_behind, float)[..., :2] - np.asarray(centre_m[:2], float)
    return -direction * (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])


def phase_errors_rad(flight: CircularFlight, scenario) -> np.ndarray:
    """(n, k): each aircraft's phase relative to the first aircraft's, minus its slot's, wrapped."""
    orbit = scenario.formation
    theta = orbit.sense * np.arctan2(flight.positions_m[..., 1] - orbit.center_m[1], flight.positions_m[..., 0] - orbit.center_m[0])
    targets = np.array([target_phases_rad(scenario)[a] for a in flight.ids])
    error = (theta - theta[:, :1]) - (targets - targets[0])
    return (error + math.pi) % (2.0 * math.pi) - math.pi


def cyclic_order(scenario) -> list[tuple[str, str]]:
    """The pairs (ahead, behind) of aircraft next to each other round the target formation whose
    slots are less than π apart (the ordering rule says nothing of a pair π apart)."""
    targets = target_phases_rad(scenario)
    start = max(targets.values())
    order = sorted(targets, key=lambda a: (start - targets[a]) % (2.0 * math.pi))
    pairs = list(zip(order, order[1:] + order[:1])) if len(order) > 2 else list(zip(order, order[1:]))
    return [(a, b) for a, b in pairs if 0.0 < (targets[a] - targets[b]) % (2.0 * math.pi) < math.pi]


def paper000_stats(scenario, flight: CircularFlight) -> Paper000Stats:
    """The module docstring's numbers for a run of `scenario` (guidance.type circular_formation)."""
    orbit, guidance, avoidance = scenario.formation, scenario.guidance, scenario.avoidance
    centre, direction = orbit.center_m, orbit.sense
    rule = None if avoidance is None else avoidance.circular(guidance.min_airspeed_mps, guidance.max_airspeed_mps)
    rates = {a.id: a.model.course_loop_rate_per_s for a in scenario.aircraft}
    courses, errors = flight.courses_rad, paper000.path_error_m(flight.positions_m, centre, orbit.radius_m)
    deviations = np.stack([paper000.course_deviation_rad(courses[:, k], flight.positions_m[:, k], centre, direction)
                           for k in range(len(flight.ids))], axis=1)
    targets = target_phases_rad(scenario)
    pairs = [_pair_stats(flight, scenario, rule, rates, deviations, errors, *_ordered(a, b, targets))
             for a, b in itertools.combinations(flight.ids, 2)]
    reform = paper000.time_to_reform_s(flight.times_s, errors, phase_errors_rad(flight, scenario), REFORM_PATH_TOLERANCE_M,
                                       REFORM_PHASE_TOLERANCE_RAD, float(flight.times_s[0]))
    last = flight.positions_m[-1]
    in_order = all(oriented_ordering_m2(last[flight.index(a)], last[flight.index(b)], centre, direction) > 0.0
                   for a, b in cyclic_order(scenario))
    params = None if rule is None else rule.params
    return Paper000Stats(
        [float(c) for c in centre], orbit.radius_m, direction, scenario.avoidance_method, None if params is None else params.danger_radius_m,
        params.overtake_threshold_m2 if scenario.avoidance_method == "apffcm" else None, rates,
        {a: paper000.max_course_deviation_rad(deviations[:, k]) for k, a in enumerate(flight.ids)},
        float(np.abs(errors).max()), paper000.min_separation_m(flight.positions_m), reform, bool(in_order),
        [p for p in pairs if p.window_s is not None or p.started_behind])


def command_deviation_rad(deviation_rad, course_cmd_rad, course_rad) -> np.ndarray:
    """χ_c − χ_tangent, continuous with the flown deviation: the flown one plus the command's turn
    from the flown course, wrapped into [−π, π)."""
    turn = np.asarray(course_cmd_rad) - np.asarray(course_rad)
    return np.asarray(deviation_rad) + (turn + math.pi) % (2.0 * math.pi) - math.pi


def _ordered(a: str, b: str, targets: dict[str, float]) -> tuple[str, str]:
    """(the aircraft required ahead, the other); roster order when neither is (slots π apart)."""
    return (b, a) if required_ahead(targets[b], targets[a]) else (a, b)


def _pair_stats(flight: CircularFlight, scenario, rule, rates, deviations, errors, ahead: str, behind: str) -> PairStats:
    orbit = scenario.formation
    i, j = flight.index(ahead), flight.index(behind)
    t = flight.times_s
    distance = paper000.separation_m(flight.positions_m[:, i], flight.positions_m[:, j])
    ordering = oriented_ordering_m2(flight.positions_m[:, i], flight.positions_m[:, j], orbit.center_m, orbit.sense)
    active = np.zeros(len(t), bool) if rule is None else np.array([rule.is_active(d, o) for d, o in zip(distance, ordering)])
    closest = int(np.argmin(distance))
    stats = PairStats(ahead, behind, bool(ordering[0] < 0.0), bool(ordering[-1] > 0.0), int(np.count_nonzero(np.diff(np.sign(ordering)))),
                      float(active.sum() * scenario.step_s), float(distance[closest]), float(t[closest]), None)
    window = paper000.manoeuvre_window(t, active, errors[:, [i, j]], deviations[:, [i, j]], WINDOW_PATH_TOLERANCE_M,
                                       WINDOW_COURSE_TOLERANCE_RAD)
    if window is None:
        return stats
    k = slice(window[0], window[1] + 1)
    course, positions = flight.courses_rad[k], flight.positions_m[k]
    centre, direction = orbit.center_m, orbit.sense
    dev_i = paper000.course_deviation_rad(course[:, i], positions[:, i], centre, direction)
    dev_j = paper000.course_deviation_rad(course[:, j], positions[:, j], centre, direction)
    cmd = flight.course_cmd_rad[k]
    # U with each aircraft's own α_χ: the other's error is zeroed by passing its course as its command
    effort = (paper000.control_effort(t[k], cmd[:, i], course[:, i], course[:, j], course[:, j], rates[ahead])
              + paper000.control_effort(t[k], cmd[:, j], course[:, j], course[:, i], course[:, i], rates[behind]))
    stats.window_s = [float(t[window[0]]), float(t[window[1]])]
    stats.integral_course_rad_s = paper000.integral_course(t[k], dev_i, dev_j)
    stats.integral_path_m_s = paper000.integral_path(t[k], errors[k, i], errors[k, j])
    stats.control_effort = effort
    stats.chi_sum_rad = paper000.chi_sum(dev_i, dev_j)
    stats.max_course_deviation_rad = max(paper000.max_course_deviation_rad(dev_i), paper000.max_course_deviation_rad(dev_j))
    stats.max_command_deviation_rad = max(paper000.max_course_deviation_rad(command_deviation_rad(dev, cmd[:, n], course[:, n]))
                                          for dev, n in ((dev_i, i), (dev_j, j)))
    return stats

