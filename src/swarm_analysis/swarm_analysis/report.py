"""`uavswarm stats` as text: the run's summary lines, the per-aircraft table and, with obstacles or
a reference correction, the avoidance and path-smoothness table; for a circular formation, paper
000's metrics."""
from __future__ import annotations

import math

from .results import RunStats
from .tables import Column, fmt, render

AVOIDANCE_NAMES = {"apf_cbf": "APF-CBF", "apf": "APF", "cone_cbf": "collision-cone CBF", "layered": "altitude layers", "apffcm": "APFfCM",
                   "standard_apf": "standard APF", "none": "no avoidance"}
OBSERVER_NAMES = {"fwnn": "FWNN", "neural": "plain NN", "none": "no observer"}

AIRCRAFT_LABEL = Column("aircraft", lambda r: r[0], width=9, left=True)
AIRCRAFT_COLUMNS = (
    AIRCRAFT_LABEL,
    Column("bcasts", lambda r: r[1].broadcasts, "d", 8),
    Column("sent", lambda r: r[1].broadcasts_sent, "d", 8),
    Column("lost", lambda r: r[1].broadcasts_lost, "d", 6),
    Column("forced", lambda r: r[1].broadcasts_forced, "d", 8),
    Column("rate Hz", lambda r: r[1].broadcast_rate_hz, ".2f", 9),
    Column("iet min s", lambda r: r[1].inter_event_min_s, ".3f", 11),
    Column("iet med s", lambda r: r[1].inter_event_median_s, ".3f", 11),
    Column("track rms m", lambda r: r[1].tracking_rms_m, ".2f", 13),
    Column("final m", lambda r: r[1].tracking_final_m, ".2f", 9),
    Column("misses", lambda r: r[1].deadline_misses, "d", 8),
)


def avoidance_columns(leading: tuple[Column, ...], with_times: bool) -> tuple[Column, ...]:
    """The avoidance table's columns after `leading`; rows give their AircraftStats as `row[-1]`.
    `with_times`: also when the aircraft was closest to an obstacle and how long its window was."""
    def of(name):
        return lambda r: getattr(r[-1], name)

    times = (Column("at t s", of("obstacle_clearance_t_s"), ".2f", 8), Column("window s", of("avoidance_window_s"), ".2f", 10))
    return (*leading,
            Column("clear m", of("obstacle_clearance_m"), ".2f", 9), Column("r_min m", of("obstacle_min_safe_m"), ".2f", 9),
            *(times if with_times else ()),
            Column("dev max m", of("avoidance_deviation_max_m"), ".2f", 11), Column("dev rms m", of("avoidance_deviation_rms_m"), ".2f", 11),
            Column("kappa max", of("max_curvature_per_m"), ".3e", 11), Column("in window", of("avoidance_max_curvature_per_m"), ".3e", 11),
            Column("jerk int", of("jerk_integral_m2ps5"), ".3e", 11), Column("in window", of("avoidance_jerk_integral_m2ps5"), ".3e", 11),
            Column("qp solves", of("qp_solves"), "d", 11), Column("fallbacks", of("qp_fallbacks"), "d", 11))


WINDOW_LEGEND = ("window: samples within the potential's reach of an obstacle or another aircraft; dev = |p - p_d| there; "
                 "kappa = |v x a|/|v|^3; jerk = integral of |j|^2 dt (m^2/s^5)")


def wants_avoidance_table(s: RunStats) -> bool:
    """Obstacles or a reference correction: paper 001's avoidance numbers (deviation from p_d and so
    on) mean nothing to a circular formation, which follows no p_d (it has its own, `format_paper000`)."""
    return bool(s.obstacles) or (s.avoidance != "none" and s.paper000 is None)


def reduction(s: RunStats) -> str:
    periodic = s.broadcasts_if_periodic
    return f"{100.0 * (1.0 - s.broadcasts_total / periodic):.1f} % fewer" if periodic else "-"


def format_stats(s: RunStats) -> str:
    lines = [
        f"run           {s.run}",
        f"scenario      {s.scenario}  ({s.mode}, {s.trigger} trigger, {s.aircraft_count} aircraft, {s.steps} steps, "
        f"{s.duration_s:g} s simulated)",
        f"wall time     {fmt(s.wall_time_s, '.2f')} s   real-time factor {fmt(s.real_time_factor, '.2f')}"
        + ("   (interrupted)" if s.interrupted else ""),
        f"separation    min {s.min_separation_m:.2f} m ({s.min_separation_pair} at t = {fmt(s.min_separation_t_s, '.2f')} s); "
        f"safety distance {s.safety_distance_m:g} m; collisions {s.collisions}",
        f"messages      broadcasts {s.broadcasts_total} ({reduction(s)} against {s.broadcasts_if_periodic} if sent every step), "
        f"infrastructure {s.infrastructure_messages} (ticks, start), "
        f"neighbour delivery {fmt(s.delivery_ratio and 100 * s.delivery_ratio, '.2f')} %",
        "",
        *render(AIRCRAFT_COLUMNS, s.aircraft.items()),
    ]
    if wants_avoidance_table(s):
        lines += ["", *format_avoidance(s)]
    if s.paper000 is not None:
        lines += ["", *format_paper000(s.paper000)]
    return "\n".join(lines)


def format_avoidance(s: RunStats) -> list[str]:
    obstacles = "; ".join(f"obstacle at ({', '.join(f'{c:g}' for c in o.center_m)}) r {o.radius_m:g} m, "
                          f"r_min {fmt(o.min_safe_m, 'g')} m, potential from {fmt(o.potential_from_m, 'g')} m"
                          for o in s.obstacles) or "no obstacles"
    return [
        f"avoidance     {s.avoidance} reference correction, observer {s.observer}; {obstacles}",
        f"              obstacle violations {fmt(s.obstacle_violations, 'd')} (aircraft inside r_min); "
        f"pair potential from {fmt(s.pair_potential_from_m, 'g')} m; QP solves {fmt(s.qp_solves_total, 'd')}, "
        f"fallbacks {fmt(s.qp_fallbacks_total, 'd')}",
        f"              {WINDOW_LEGEND}",
        "",
        *render(avoidance_columns((AIRCRAFT_LABEL,), with_times=True), s.aircraft.items()),
    ]


def pair_metric_columns(effort_header: str, effort_width: int) -> tuple[Column, ...]:
    """Paper 000's Table 1 metrics of a pair, for any row with their fields (a run's pair, a Table 1
    line): I_course, I_path, U (under `effort_header`), χ_sum, the flown and commanded course
    deviations, the closest distance."""
    return (
        Column("I_course rad*s", lambda p: p.integral_course_rad_s, ".2f", 16),
        Column("I_path m*s", lambda p: p.integral_path_m_s, ".1f", 12),
        Column(effort_header, lambda p: p.control_effort, ".2f", effort_width),
        Column("chi_sum rad", lambda p: p.chi_sum_rad, ".2f", 13),
        Column("max|chi| rad", lambda p: p.max_course_deviation_rad, ".2f", 14),
        Column("max|chi_c| rad", lambda p: p.max_command_deviation_rad, ".2f", 16),
        Column("min d m", lambda p: p.min_distance_m, ".2f", 9),
    )


PAIR_COLUMNS = (
    Column("pair", lambda p: p.name, width=11, left=True),
    Column("start", lambda p: "behind" if p.started_behind else "ahead", width=8, left=True),
    Column("end", lambda p: "ahead" if p.ended_ahead else "behind", width=8, left=True),
    Column("swaps", lambda p: p.order_changes, "d", 7),
    Column("avoid s", lambda p: p.avoiding_s, ".2f", 9),
    Column("window s", lambda p: p.window_s and f"{p.window_s[0]:.2f}-{p.window_s[1]:.2f}", width=14),
    *pair_metric_columns("U rad*s^2", 11),
    Column("at t s", lambda p: p.min_distance_t_s, ".2f", 8),
)
PAPER000_LEGEND = ("pairs: i (required ahead by the target) - i+1; window: from the pair's first avoiding sample until both are back "
                   "within 1 m of the orbit and 5 deg of its tangent; chi: course minus the orbit's tangent course, unwrapped "
                   "(max |chi| >= pi: a turn-around; chi_c: the course command, likewise); U with alpha_chi = each aircraft's course-loop rate; "
                   "track rms above is against the slots' absolute phases, which phase spacing does not hold")


def format_paper000(p) -> list[str]:
    """Paper 000's numbers of a circular-formation run (`circular.Paper000Stats`)."""
    from .circular import REFORM_PATH_TOLERANCE_M, REFORM_PHASE_TOLERANCE_RAD

    threshold = "" if p.overtake_threshold_m2 is None else f", T_tresh {p.overtake_threshold_m2:g} m^2"
    danger = "" if p.danger_radius_m is None else f" (d_o {p.danger_radius_m:g} m{threshold})"
    reform = (f"re-formed {fmt(p.time_to_reform_s, '.2f')} s after the start (within {REFORM_PATH_TOLERANCE_M:g} m of the orbit and "
              f"{math.degrees(REFORM_PHASE_TOLERANCE_RAD):g} deg of the slots' spacing)")
    deviations = ", ".join(f"{a} {v:.2f}" for a, v in p.max_course_deviation_rad.items())
    return [
        f"paper 000     circular formation, {AVOIDANCE_NAMES.get(p.method, p.method)}{danger}; min separation {p.min_separation_m:.2f} m; "
        f"farthest from the orbit {p.max_path_error_m:.2f} m",
        f"              {reform}; in the target order at the end: {'yes' if p.in_target_order else 'no'}",
        f"              max |chi| per aircraft (rad): {deviations}",
        f"              {PAPER000_LEGEND}",
        "",
        *render(PAIR_COLUMNS, p.pairs),
    ]
