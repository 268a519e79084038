"""The scenario loader's cross-checks: what no single section's own validation can see (the roster
against the graph, the models against the guidance, the planner's tasks against the path
follower's bound, the command-line overrides). Each raises a `ScenarioError` naming the key,
the value and what was expected; `scenario.resolve` calls them once the sections are valid."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from collision_avoidance import METHODS
from event_comm import POLICIES, Communication
from formation_guidance import unreached_from_pinned
from formation_guidance.config import OBSERVER_TYPES, OrbitConfig, PathFollowingConfig, PlannedRoutesConfig, SlidingModeConfig
from formation_guidance.path_following import FollowingEnvelope

from .config import KinematicModel, SixDofModel
from .config_errors import ScenarioError
from .faults import FaultsConfig

if TYPE_CHECKING:
    from .scenario import ScenarioFile


def check_faults(faults: FaultsConfig, ids: tuple[str, ...], duration_s: float) -> None:
    """Process faults and silences name aircraft of the roster, within the run."""
    for kind, entries in (("kill", faults.kill), ("freeze", faults.freeze), ("silence", faults.silence)):
        for i, entry in enumerate(entries):
            if entry.aircraft not in ids:
                raise ScenarioError(f"faults.{kind}[{i}].aircraft", entry.aircraft, f"one of the roster {', '.join(ids)}")
            if entry.at_s > duration_s:
                raise ScenarioError(f"faults.{kind}[{i}].at_s", entry.at_s, f"a time within the run, ≤ duration_s = {duration_s:g}")


def check_overrides(aircraft, duration_s, trigger, avoidance, observer) -> None:
    if aircraft is not None and (isinstance(aircraft, bool) or not isinstance(aircraft, int) or aircraft < 1):
        raise ScenarioError("--aircraft", aircraft, "an integer ≥ 1")
    if duration_s is not None and (isinstance(duration_s, bool) or not isinstance(duration_s, (int, float))
                                   or not 0.0 < duration_s < math.inf):
        raise ScenarioError("--duration", duration_s, "a finite number of seconds > 0")
    for key, value, choices in (("--trigger", trigger, POLICIES), ("--avoidance", avoidance, METHODS), ("--observer", observer, OBSERVER_TYPES)):
        if value is not None and value not in choices:
            raise ScenarioError(key, value, f"one of {', '.join(choices)}")


ROUTE_KEYS = ("formation.type", "guidance.type", "planner")


def check_route_sections(file: ScenarioFile, raw: dict) -> None:
    """Planned routes come as one: the formation, the guidance and the planner section."""
    present = (isinstance(file.formation, PlannedRoutesConfig), isinstance(file.guidance, PathFollowingConfig), file.planner is not None)
    if any(present) and not all(present):
        key = ROUTE_KEYS[present.index(False)]
        value = None if key == "planner" else raw[key.split(".")[0]].get("type")
        wanted = {"formation.type": "planned_routes", "guidance.type": "path_following", "planner": "a planner section"}[key]
        raise ScenarioError(key, value, f"{wanted}: formation planned_routes, guidance path_following and a planner section go together")


def check_planned_routes(file: ScenarioFile, roster, communication: Communication, safety_distance_m: float) -> None:
    """The planner's tasks are the roster's, the models fly them, and the routes keep the margins
    the path follower's cross-track bound asks (`FollowingEnvelope`: the bound holds with both
    loops at least critically damped and within the plant's turn-rate limit)."""
    if file.collision_avoidance is not None:
        raise ScenarioError("collision_avoidance", "(a section)", "no section with planned routes: the planner keeps them clear "
                                                                  "(the reference correction feeds the sliding-mode guidance)")
    if file.planner.deconfliction.delays:
        raise ScenarioError("planner.deconfliction.delays", True, "false with planned routes: the aircraft are airborne from t = 0 "
                                                                  "and cannot depart late (an intermediate point resolves conflicts)")
    if communication.estimator == "reference_offset":
        raise ScenarioError("communication.estimate", communication.estimator, "zero_order_hold or constant_velocity: a receiver "
                                                                             "does not hold its neighbours' routes")
    for i, entry in enumerate(file.aircraft):
        if entry.initial is not None:
            raise ScenarioError(f"aircraft[{i}].initial", "(a state)", "no value with planned routes: the aircraft starts on its "
                                                                       "route, at the planner's start pose (the follower's bound "
                                                                       "holds from on the route)")
    planner, guidance = file.planner, file.guidance
    ids = {spec.id for spec in roster}
    for aircraft_id in planner.aircraft:
        if aircraft_id not in ids:
            raise ScenarioError(f"planner.aircraft.{aircraft_id}", aircraft_id, f"one of the roster {', '.join(sorted(ids))}")
    if not planner.separation_m > safety_distance_m:
        raise ScenarioError("planner.separation_m", planner.separation_m,
                            f"a distance > safety_distance_m = {safety_distance_m:g} m (the routes must keep more than a collision)")
    for spec in roster:
        check_flyable(file, spec, planner.aircraft[spec.id], guidance)


def check_flyable(file: ScenarioFile, spec, task, guidance: PathFollowingConfig) -> None:
    key = f"planner.aircraft.{spec.id}"
    model = spec.model
    if model.kind != "kinematic":
        raise ScenarioError(f"{spec.id}.model", spec.model_name, "a kinematic model (path_following's bound is derived for its "
                                                                 "first-order course hold)")
    if not model.min_airspeed_mps <= task.airspeed_mps <= model.max_airspeed_mps:
        raise ScenarioError(f"{key}.airspeed_mps", task.airspeed_mps, f"a speed {spec.model_name} flies, in [{model.min_airspeed_mps:g}, "
                                                                      f"{model.max_airspeed_mps:g}] m/s")
    envelope = FollowingEnvelope(task.airspeed_mps, file.step_s, task.turn_radius_m, model.tau_course_s, guidance.gains)
    if guidance.line_gain_per_m > envelope.max_line_gain_per_m:
        raise ScenarioError("guidance.line_gain_per_m", guidance.line_gain_per_m,
                            f"at most π/(8 χ_∞ V τ) = {envelope.max_line_gain_per_m:.4g} /m for {spec.id} (ζ ≥ 1 of the line loop)")
    if guidance.orbit_gain > envelope.max_orbit_gain:
        raise ScenarioError("guidance.orbit_gain", guidance.orbit_gain,
                            f"at most R/(4 V τ) = {envelope.max_orbit_gain:.4g} for {spec.id} (ζ ≥ 1 of the orbit loop at R = "
                            f"{task.turn_radius_m:.1f} m)")
    limit = math.radians(model.max_turn_rate_degps)
    if envelope.peak_turn_rate_radps > limit:
        raise ScenarioError(f"{key}.max_bank_deg", task.max_bank_deg,
                            f"a bank whose turns {spec.model_name} can follow: V/R + 2 V dt/(R τ) = "
                            f"{math.degrees(envelope.peak_turn_rate_radps):.2f} deg/s exceeds max_turn_rate_degps = {model.max_turn_rate_degps:g}")
    bound = envelope.cross_track_bound_m
    if file.planner.following_margin_m < bound:
        raise ScenarioError("planner.following_margin_m", file.planner.following_margin_m,
                            f"at least {spec.id}'s cross-track bound {bound:.3f} m (V dt/(2 k_orbit) + (V dt)²/R + 4ζτV²dt/(e R)), "
                            "so that the flight keeps safety_radius_m and zone_margin_m")


def check_sliding_mode(roster, communication: Communication) -> None:
    """Eq. 40 inverts the point mass's B_i; eq. 32-34 need a spanning tree from the pinned aircraft."""
    for spec in roster:
        if spec.model.kind != "point_mass":
            raise ScenarioError(f"{spec.id}.model", spec.model_name, "a point_mass model (guidance.type sliding_mode inverts eq. 3)")
    unreached = unreached_from_pinned([a.id for a in roster], communication.in_edges, communication.pinning)
    if unreached:
        raise ScenarioError("communication.graph", f"pinned {[a for a, b in communication.pinning.items() if b > 0]}",
                            f"a graph in which a directed path leads from a pinned aircraft to every aircraft "
                            f"(L + B nonsingular); none reaches {', '.join(unreached)}")


def check_circular_formation(file: ScenarioFile, raw: dict, roster) -> None:
    """Paper 000's guidance flies an orbit by course, airspeed and altitude commands, with speeds
    every aircraft flies unclamped; it avoids aircraft, not obstacles."""
    guidance, formation = file.guidance, file.formation
    if not isinstance(formation, OrbitConfig):
        raise ScenarioError("formation.type", formation.type, "orbit (guidance.type circular_formation flies a circular orbit)")
    if not guidance.min_airspeed_mps <= formation.airspeed_mps <= guidance.max_airspeed_mps:
        raise ScenarioError("formation.airspeed_mps", formation.airspeed_mps,
                            f"a speed within the guidance's [{guidance.min_airspeed_mps:g}, {guidance.max_airspeed_mps:g}] m/s (v_0 of the phase spacing)")
    if file.obstacles:
        raise ScenarioError("obstacles", raw["obstacles"], "none: guidance.type circular_formation avoids no obstacles")
    for spec in roster:
        if not isinstance(spec.model, (KinematicModel, SixDofModel)):
            raise ScenarioError(f"{spec.id}.model", spec.model_name, "a kinematic or six_dof model (guidance.type circular_formation "
                                                                     "commands course, airspeed and altitude)")
        low, high = spec.model.airspeed_range_mps
        if guidance.min_airspeed_mps < low or guidance.max_airspeed_mps > high:
            key = "guidance.min_airspeed_mps" if guidance.min_airspeed_mps < low else "guidance.max_airspeed_mps"
            value = guidance.min_airspeed_mps if guidance.min_airspeed_mps < low else guidance.max_airspeed_mps
            raise ScenarioError(key, value, f"speeds {spec.id}'s model {spec.model_name} flies unclamped, within [{low:.4g}, {high:.4g}] m/s")


def check_observer_grid(roster, guidance: SlidingModeConfig) -> None:
    """The learning rate is set from the basis at the initial velocity (`NetworkObserverConfig.build`):
    the rule grid must cover it, or the basis vanishes there."""
    observer = guidance.observer
    if observer.type == "none":
        return
    for spec in roster:
        velocity = spec.initial.velocity_mps
        if not observer.covers(velocity):
            raise ScenarioError("guidance.observer.grid_lower_mps", [list(observer.grid_lower_mps), list(observer.grid_upper_mps)],
                                f"a rule grid that covers {spec.id}'s initial velocity {[round(float(v), 2) for v in velocity]} m/s")
