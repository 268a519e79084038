"""Scenario files: one loader that validates a YAML file completely and resolves it for N aircraft.

A file is a `ScenarioFile`, composed of the sections each package types for itself:
`formation:` and `guidance:` (formation_guidance), `communication:` (event_comm),
`collision_avoidance:` and `obstacles:` (collision_avoidance), `models:`, `aircraft:`,
`generate:` and `disturbance:` (this package's `config`), `planner:` (planner). This module only composes them,
resolves the roster and cross-checks what no single section can see (`scenario_checks`). An invalid file raises a
`ScenarioError` naming the key, the bad value and what was expected; nothing downstream ever
sees a half-valid scenario. `resolve(text, aircraft=N, duration_s=S, ...)` returns the frozen
`Scenario` every process and runner builds from, so that all processes of a run, given the same
file and overrides, hold the same numbers. `uavswarm validate --schema` writes the JSON Schema of
`ScenarioFile`.

Roster rule: aircraft listed under `aircraft:` keep their id, model and (optional) initial state;
with `--aircraft N` larger than the list, `uav{k}` for the missing k are generated from
`generate:` (model, mass, and the initial-state rule). Every aircraft k of N owns formation slot
k−1: for an orbit, phase 2π(k−1)/N. An aircraft without an explicit `initial:` starts
`generate.phase_lag_deg` behind its slot, `generate.radial_offset_m` outside the orbit and
`generate.altitude_offset_m` above it, flying tangentially at the formation airspeed; on a
formation change it starts on its first slot at the formation's velocity; on planned routes
(where `initial:` is refused) at its planner start pose, at its altitude and airspeed.

Planned routes (paper 002): `formation: {type: planned_routes}`, `guidance: {type:
path_following}` and a `planner:` section go together. The file is checked without planning
(fast, in every process); `Scenario.plan` plans on demand (the planner node, the in-process
runner, the analysis, `uavswarm describe`), never the aircraft, which fly the route the planner
node sends them.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Optional, Union

import yaml
from pydantic import Field, ValidationError

from collision_avoidance import METHODS, AvoidanceConfig, ObstacleConfig
from collision_avoidance.config import CIRCULAR_METHODS, REFERENCE_CORRECTIONS
from event_comm import POLICIES, Communication, CommunicationConfig
from formation_guidance.graph import theorem3_check
from formation_guidance.config import (OBSERVER_TYPES, CircularFormationConfig, Formation, FormationChangeConfig, Guidance,
                                       OrbitConfig, PlannedRoutesConfig, SlidingModeConfig, StraightLegsConfig, observer_type)
from formation_guidance.references import Reference
from planner import NoRouteError, Plan, plan_scenario
from planner.config import PlannerConfig

from .config import (AircraftConfig, Config, DisturbanceConfig, GenerateConfig, InitialStateConfig, Model,
                     NoDisturbanceConfig, SixDofModel, check_disturbance)
from .config_errors import ScenarioError, error_at, error_of, split_key
from .faults import NO_FAULTS, FaultsConfig, with_fault_overrides
from .frames import velocity_from_course, yaw_to_course
from .scenario_checks import (check_circular_formation, check_faults, check_observer_grid, check_overrides, check_planned_routes,
                              check_route_sections, check_sliding_mode)


class ScenarioFile(Config):
    """A scenario file, every section typed by the package that uses it."""

    name: str = Field(min_length=1, description="the scenario's name: recordings and run directories carry it")
    description: str = Field("", description="one line on what the scenario is")
    duration_s: float = Field(gt=0.0, description="simulated time, a whole number of steps (s; --duration overrides it)")
    step_s: float = Field(gt=0.0, description="plant, guidance and broadcast step (s)")
    safety_distance_m: Optional[float] = Field(None, gt=0.0, description="pair distance counted as a collision (m); only where "
                                                                          "collision_avoidance does not derive it, ε_min (r_i + r_j)")
    formation: Formation
    models: dict[str, Model] = Field(min_length=1, description="named aircraft models")
    aircraft: list[AircraftConfig] = Field(min_length=1, description="the listed aircraft, ids uav1..uavN without gaps")
    generate: GenerateConfig = GenerateConfig()
    guidance: Guidance
    communication: CommunicationConfig
    disturbance: DisturbanceConfig = NoDisturbanceConfig(type="none")
    obstacles: list[ObstacleConfig] = Field([], description="spheres every aircraft keeps clear of")
    collision_avoidance: Optional[AvoidanceConfig] = None
    planner: Optional[PlannerConfig] = Field(None, description="paper 002's route planner: with formation planned_routes and "
                                                               "guidance path_following")
    faults: FaultsConfig = Field(NO_FAULTS, description="fault injection: lost, late, duplicated, reordered broadcasts; "
                                                         "killed and frozen aircraft processes (`uav_sim_node.faults`)")


def json_schema() -> dict:
    """The JSON Schema of a scenario file (draft 2020-12), for editors and independent validators."""
    schema = ScenarioFile.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "uavswarm scenario"
    return schema


# ----------------------------------------------------------------------------- resolved scenario

@dataclass(frozen=True)
class InitialState:
    position_m: tuple[float, float, float]
    airspeed_mps: float
    course_rad: float
    flight_path_rad: float

    @classmethod
    def of(cls, config: InitialStateConfig) -> InitialState:
        return cls(config.position_m, config.airspeed_mps, math.radians(config.course_deg), math.radians(config.flight_path_deg))

    @property
    def velocity_mps(self):
        """ENU velocity."""
        return velocity_from_course(self.airspeed_mps * math.cos(self.flight_path_rad), self.course_rad,
                                    self.airspeed_mps * math.sin(self.flight_path_rad))


@dataclass(frozen=True)
class AircraftSpec:
    id: str
    index: int  # 1-based, the k of uavK
    model_name: str
    model: Model
    mass_kg: float
    initial: InitialState
    phase_rad: float  # formation slot


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str  # the YAML text as given, for the recording
    duration_s: float
    step_s: float
    safety_distance_m: float
    formation: Union[OrbitConfig, FormationChangeConfig, StraightLegsConfig]
    aircraft: tuple[AircraftSpec, ...]
    guidance: Guidance
    communication: Communication
    disturbance: DisturbanceConfig
    obstacles: tuple[ObstacleConfig, ...]
    avoidance: Optional[AvoidanceConfig]  # None: the file has no collision_avoidance section
    planner: Optional[PlannerConfig] = None  # None: the file has no planner section

    @property
    def flies_routes(self) -> bool:
        """The aircraft fly the planner's routes (formation planned_routes)."""
        return isinstance(self.formation, PlannedRoutesConfig)

    @cached_property
    def plan(self) -> Plan:
        """The planner's plan for the roster; a ScenarioError when some aircraft has no route."""
        if self.planner is None:
            raise ScenarioError("planner", None, "a planner section (the scenario plans no routes)")
        try:
            return plan_scenario(self.planner.problem(self.ids))
        except NoRouteError as err:
            raise ScenarioError("planner", "(no route)", f"a problem with a route for every aircraft: {err}") from None
    faults: FaultsConfig = NO_FAULTS

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(a.id for a in self.aircraft)

    @property
    def final_step(self) -> int:
        """K = duration/dt. Steps run k = 0..K: K+1 evaluations, K integration intervals."""
        return int(round(self.duration_s / self.step_s))

    @property
    def avoidance_method(self) -> str:
        return "none" if self.avoidance is None else self.avoidance.method

    @property
    def observer_type(self) -> str:
        return observer_type(self.guidance)

    def spec(self, aircraft_id: str) -> AircraftSpec:
        for a in self.aircraft:
            if a.id == aircraft_id:
                return a
        raise ScenarioError("aircraft id", aircraft_id, f"one of the roster {', '.join(self.ids)}")

    def desired_trajectory(self, aircraft_id: str) -> Reference:
        """p_d of the aircraft: its orbit slot, its slot of the formation change, or its planned
        route timed at its airspeed (`planner.TimedRoute.sample`; this plans)."""
        spec = self.spec(aircraft_id)
        if self.flies_routes:
            return self.plan.aircraft[spec.index - 1].timed
        return self.formation.desired_trajectory(aircraft_id, spec.index, len(self.aircraft))

    def out_neighbours(self, aircraft_id: str) -> tuple[str, ...]:
        return self.communication.out_neighbours(aircraft_id)


# ----------------------------------------------------------------------------- entry points

def load_text(path: Union[str, Path]) -> str:
    try:
        return Path(path).read_text()
    except OSError as err:
        raise ScenarioError("scenario file", str(path), f"a readable file ({err.strerror})") from None


def parse(text: str) -> dict:
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ScenarioError("scenario file", "(unparsable)", f"valid YAML ({err})") from None
    if not isinstance(raw, dict):
        raise ScenarioError("scenario file", raw, "a mapping")
    return raw


def validate(raw: dict) -> ScenarioFile:
    try:
        return ScenarioFile.model_validate(raw)
    except ValidationError as err:
        raise error_of(err, raw, ScenarioFile) from None


def resolve(text: str, aircraft: Optional[int] = None, duration_s: Optional[float] = None, trigger: Optional[str] = None,
            avoidance: Optional[str] = None, observer: Optional[str] = None, faults: Optional[str] = None) -> Scenario:
    """Validate the whole file, then apply the overrides `--aircraft N`, `--duration S`,
    `--trigger POLICY`, `--avoidance METHOD`, `--observer TYPE` and `--faults KEY=VALUE,...`
    (keys of the `faults:` section, dotted: `drop.probability=0.3,delay.fixed_s=0.05`; they
    replace the file's, and the whole section is validated again)."""
    check_overrides(aircraft, duration_s, trigger, avoidance, observer)
    raw = parse(text)
    if faults:
        raw = {**raw, "faults": with_fault_overrides(raw.get("faults"), faults)}
    file = validate(raw)
    duration = file.duration_s if duration_s is None else float(duration_s)
    if abs(duration / file.step_s - round(duration / file.step_s)) > 1e-6:
        raise ScenarioError("duration_s", duration, f"a whole number of steps of step_s = {file.step_s}")
    check_route_sections(file, raw)
    roster = _roster(file, aircraft)
    ids = tuple(a.id for a in roster)
    communication = _section(raw, "communication", lambda: Communication.resolve(file.communication, ids, trigger))
    guidance = _guidance(file.guidance, observer)
    if file.planner is not None:
        check_planned_routes(file, roster, communication, _safety_distance(file, raw))
    avoidance = _avoidance(file, raw, guidance, avoidance)
    if isinstance(guidance, SlidingModeConfig):
        check_sliding_mode(roster, communication)
        check_observer_grid(roster, guidance)
    if isinstance(guidance, CircularFormationConfig):
        check_circular_formation(file, raw, roster)
    _section(raw, "disturbance", lambda: check_disturbance({a.model_name: a.model for a in roster}, file.disturbance))
    check_faults(file.faults, ids, duration)
    return Scenario(file.name, text, duration, file.step_s, _safety_distance(file, raw), file.formation, roster, guidance,
                    communication, file.disturbance, tuple(file.obstacles), avoidance, file.planner, file.faults)


def load(path: Union[str, Path], aircraft: Optional[int] = None, duration_s: Optional[float] = None, trigger: Optional[str] = None,
         avoidance: Optional[str] = None, observer: Optional[str] = None, faults: Optional[str] = None) -> Scenario:
    return resolve(load_text(path), aircraft, duration_s, trigger, avoidance, observer, faults)


def with_values(text: str, values: dict) -> str:
    """The scenario file `text` with `values` set at key paths, as YAML text to `resolve`.

    Keys are written as a ScenarioError names them (`communication.trigger.policy`,
    `aircraft[1].mass_kg`, `formation.offsets_m.uav2`, `split_key`). A key may be new to its
    mapping (the loader then checks it is a field there), but its parent must be in the file: a
    key below a missing section, or an index past a list's end, is an error naming the key."""
    raw = parse(text)
    for key, value in values.items():
        path = split_key(key)
        if not path:
            raise ScenarioError(key, value, "a key path of the scenario file (section.key, list[index].key)")
        node = raw
        for depth, element in enumerate(path):
            present = (isinstance(node, dict) and element in node) or (
                isinstance(node, list) and isinstance(element, int) and 0 <= element < len(node))
            settable = present or (isinstance(node, dict) and isinstance(element, str) and depth == len(path) - 1)
            if not settable:
                where = ".".join(str(e) for e in path[:depth]) or "the file's top level"
                if isinstance(node, list) and isinstance(element, int):
                    why = f"{where} has {len(node)} entries, no [{element}]"
                elif isinstance(node, list):
                    why = f"{where} is a list of {len(node)} entries: index it ({where}[0].{element})"
                else:
                    why = f"{where} has no {element!r}"
                raise ScenarioError(key, value, f"a key path into the file: {why}")
            if depth == len(path) - 1:
                node[element] = copy.deepcopy(value)  # a later key below it must not edit the caller's value
            else:
                node = node[element]
    return yaml.safe_dump(raw, sort_keys=False, allow_unicode=True)


def _section(raw: dict, prefix: str, build):
    """Run `build`; its `key = value: expected ...` ValueError becomes a ScenarioError under `prefix`."""
    try:
        return build()
    except ValueError as err:
        raise error_at(raw, split_key(prefix), str(err)) from None


def _safety_distance(file: ScenarioFile, raw: dict) -> float:
    """r̲_ij from collision_avoidance when it gives the radius and margins, else the file's safety_distance_m."""
    derived = None if file.collision_avoidance is None else file.collision_avoidance.pair_minimum_m
    if derived is not None:
        if file.safety_distance_m is not None:
            raise ScenarioError("safety_distance_m", raw["safety_distance_m"],
                                f"no value: collision_avoidance derives it, ε_min (r_i + r_j) = {derived:g} m")
        return derived
    if file.safety_distance_m is None:
        why = ("without collision_avoidance" if file.collision_avoidance is None
               else "collision_avoidance gives no aircraft_radius_m and pair_margins, so")
        raise ScenarioError("safety_distance_m", None, f"a value (the key is missing; {why} nothing derives it)")
    return file.safety_distance_m


def _guidance(guidance, observer: Optional[str]):
    if observer is None:
        return guidance
    if not isinstance(guidance, SlidingModeConfig):
        if observer != "none":
            raise ScenarioError("--observer", observer, f"none: guidance.type {guidance.type} has no observer")
        return guidance
    try:
        return guidance.with_observer(observer)
    except ValueError as err:
        raise ScenarioError(*ScenarioError.parts_of(str(err))) from None


def _avoidance(file: ScenarioFile, raw: dict, guidance, override: Optional[str]) -> Optional[AvoidanceConfig]:
    """`collision_avoidance:` with the `--avoidance` override applied. The section's parameters are
    kept with method none too (the statistics measure clearance against r̲ with them)."""
    config = file.collision_avoidance
    if config is None:
        if override not in (None, "none"):
            raise ScenarioError("--avoidance", override, "none: the file has no collision_avoidance section")
        return None
    key = "collision_avoidance.method"
    if override is not None:
        key = "--avoidance"
        config = _section(raw, "collision_avoidance", lambda: config.with_method(override))
    if config.method in REFERENCE_CORRECTIONS and not isinstance(guidance, SlidingModeConfig):
        raise ScenarioError(key, config.method, f"none{_circular_choice(guidance)} with guidance.type {guidance.type} "
                                                "(the correction feeds the sliding-mode guidance)")
    if config.method in CIRCULAR_METHODS and not isinstance(guidance, CircularFormationConfig):
        raise ScenarioError(key, config.method, f"none or one of {', '.join(REFERENCE_CORRECTIONS)} with guidance.type {guidance.type} "
                                                "(paper 000's fields act on the circular formation's course and speed)")
    if config.method == "layered" and file.communication.stale.after_s is not None:
        raise ScenarioError("communication.stale.after_s", file.communication.stale.after_s,
                            "no value with the layered method: it protects a silent neighbour from the reference it committed "
                            "to, which does not grow stale (collision_avoidance.layers); a growing sphere would only push the "
                            "others away")
    if config.reference_limits is not None and config.reference_limits.min_airspeed_mps > file.formation.speed_mps:
        raise ScenarioError("collision_avoidance.reference_limits.min_airspeed_mps", config.reference_limits.min_airspeed_mps,
                            f"a speed the formation flies at, ≤ {file.formation.speed_mps:g} m/s (the corrected reference may not fly slower)")
    return config


def _circular_choice(guidance) -> str:
    return f" or one of {', '.join(CIRCULAR_METHODS)}" if isinstance(guidance, CircularFormationConfig) else ""


# ----------------------------------------------------------------------------- roster

def _roster(file: ScenarioFile, count: Optional[int]) -> tuple[AircraftSpec, ...]:
    listed = {}
    for i, entry in enumerate(file.aircraft):
        index = int(entry.id[3:])
        if index in listed:
            raise ScenarioError(f"aircraft[{i}].id", entry.id, "an id not used by another aircraft")
        if entry.model not in file.models:
            raise ScenarioError(f"aircraft[{i}].model", entry.model, f"one of the models {', '.join(file.models)}")
        listed[index] = entry
    if sorted(listed) != list(range(1, len(listed) + 1)):
        raise ScenarioError("aircraft", [f"uav{k}" for k in sorted(listed)], "ids uav1..uavN without gaps")
    generate = file.generate
    generated_model = generate.model or next(iter(file.models))
    if generated_model not in file.models:
        raise ScenarioError("generate.model", generated_model, f"one of the models {', '.join(file.models)}")
    generated_mass = generate.mass_kg or getattr(file.models[generated_model], "mass_kg", 1.0)
    count = len(listed) if count is None else count
    return tuple(_spec(file, index, count, listed.get(index), generated_model, generated_mass) for index in range(1, count + 1))


def _spec(file: ScenarioFile, index: int, count: int, entry: Optional[AircraftConfig], generated_model: str,
          generated_mass: float) -> AircraftSpec:
    aircraft_id = f"uav{index}"
    formation = file.formation
    if isinstance(formation, FormationChangeConfig) and aircraft_id not in formation.offsets_m:
        raise ScenarioError(f"formation.offsets_m.{aircraft_id}", None, f"a slot for every aircraft of the roster ({count})")
    if isinstance(formation, StraightLegsConfig) and aircraft_id not in formation.legs:
        raise ScenarioError(f"formation.legs.{aircraft_id}", None, f"a leg for every aircraft of the roster ({count})")
    if isinstance(formation, OrbitConfig) and formation.missing_slot(aircraft_id):
        raise ScenarioError(f"formation.slots_deg.{aircraft_id}", None, f"a slot for every aircraft of the roster ({count})")
    phase = formation.slot_phase_rad(index, count)
    model_name = entry.model if entry is not None else generated_model
    model = file.models[model_name]
    mass = generated_mass
    if entry is not None:
        mass = entry.mass_kg or getattr(model, "mass_kg", generated_mass)
    if isinstance(model, SixDofModel) and mass != model.mass_kg:
        key = f"aircraft[{file.aircraft.index(entry)}].mass_kg" if entry is not None and entry.mass_kg else "generate.mass_kg"
        raise ScenarioError(key, mass, f"no value: a six_dof aircraft's mass is its airframe's ({model.mass_kg:g} kg)")
    if entry is not None and entry.initial is not None:
        initial = InitialState.of(entry.initial)
    elif isinstance(formation, OrbitConfig):
        initial = _slot_initial(formation, phase, file.generate)
    elif isinstance(formation, PlannedRoutesConfig):
        initial = _route_initial(file, aircraft_id, count)
    elif isinstance(formation, StraightLegsConfig):
        leg = formation.legs[aircraft_id]
        initial = _moving_initial(tuple(leg.start_m), leg.velocity_mps)
    else:
        initial = _formation_initial(formation, aircraft_id)
    return AircraftSpec(aircraft_id, index, model_name, model, mass, initial, phase)


def _slot_initial(orbit: OrbitConfig, phase: float, generate: GenerateConfig) -> InitialState:
    """The generation rule of the module docstring: behind the slot, outside and above the orbit."""
    theta = phase - orbit.sense * math.radians(generate.phase_lag_deg)
    radius = orbit.radius_m + generate.radial_offset_m
    cx, cy, cz = orbit.center_m
    position = (cx + radius * math.cos(theta), cy + radius * math.sin(theta), cz + generate.altitude_offset_m)
    tangent_yaw = theta + orbit.sense * math.pi / 2.0
    course = math.pi / 2.0 - tangent_yaw
    return InitialState(position, orbit.airspeed_mps, math.atan2(math.sin(course), math.cos(course)), 0.0)


def _formation_initial(formation: FormationChangeConfig, aircraft_id: str) -> InitialState:
    """On its slot at t = 0, flying the formation's velocity."""
    return _moving_initial(tuple(p + o for p, o in zip(formation.start_m, formation.offsets_m[aircraft_id][0])), formation.velocity_mps)


def _moving_initial(position_m: tuple[float, float, float], velocity_mps) -> InitialState:
    """At `position_m`, flying `velocity_mps` (ENU)."""
    vx, vy, vz = velocity_mps
    return InitialState(position_m, math.sqrt(vx * vx + vy * vy + vz * vz), math.atan2(vx, vy), math.atan2(vz, math.hypot(vx, vy)))


def _route_initial(file: ScenarioFile, aircraft_id: str, count: int) -> InitialState:
    """At the planner's start pose, at the aircraft's altitude, flying its route's airspeed level."""
    task = file.planner.task(aircraft_id)
    if task is None:
        raise ScenarioError(f"planner.aircraft.{aircraft_id}", None, f"a task for every aircraft of the roster ({count}): "
                                                                    "formation planned_routes flies the planner's routes")
    x, y = task.start.position_m
    return InitialState((x, y, task.altitude_m), task.airspeed_mps, yaw_to_course(math.radians(task.start.yaw_deg)), 0.0)


# ----------------------------------------------------------------------------- cross-checks


def warnings(scenario: Scenario) -> list[str]:
    """What a valid scenario does not guarantee: for the sliding-mode guidance, paper 001
    Theorem 3's gain condition (its UUB proof covers the run only when it holds)."""
    if not isinstance(scenario.guidance, SlidingModeConfig):
        return []
    comm = scenario.communication
    check = theorem3_check(scenario.ids, comm.in_edges, comm.pinning, scenario.guidance.reaching_per_s)
    return [] if check.holds else [check.describe()]


# ----------------------------------------------------------------------------- command line

def add_arguments(parser, positional: bool = False, required: bool = True) -> None:
    """The scenario and its overrides, as every command and process of a run takes them (a node
    also takes them as ROS parameters, so there they are not required)."""
    if positional:
        parser.add_argument("scenario", nargs="?", help="scenario YAML file")
    else:
        parser.add_argument("--scenario", required=required, help="scenario YAML file (parameter scenario)")
    parser.add_argument("--aircraft", type=int, help="roster size N (default: the scenario's list)")
    parser.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    parser.add_argument("--trigger", help=f"broadcast trigger policy: {', '.join(POLICIES)} (default: the scenario's)")
    parser.add_argument("--avoidance", help=f"reference correction: {', '.join(METHODS)} (default: the scenario's)")
    parser.add_argument("--observer", help=f"disturbance observer: {', '.join(OBSERVER_TYPES)} (default: the scenario's)")
    parser.add_argument("--faults", help="fault overrides KEY=VALUE,... of the faults: section, e.g. drop.model=independent,"
                                         "drop.probability=0.3,delay.fixed_s=0.05 (parameter faults)")


def from_arguments(args) -> Scenario:
    if args.scenario is None:
        raise ScenarioError("scenario file", None, "a scenario YAML file")
    return load(args.scenario, args.aircraft, args.duration, args.trigger, args.avoidance, args.observer, getattr(args, "faults", None))
