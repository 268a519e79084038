"""Scenario files: one loader that validates a YAML file completely and resolves it for N aircraft.

A file is rejected with a `ScenarioError` naming the key, the bad value and what was expected;
nothing downstream ever sees a half-valid scenario. `resolve(raw, aircraft=N, duration_s=S)`
returns the frozen `Scenario` every process and runner builds from, so that all processes of a
run, given the same file and overrides, hold the same numbers.

Roster rule: aircraft listed under `aircraft:` keep their id, model and (optional) initial state;
with `--aircraft N` larger than the list, `uav{k}` for the missing k are generated from
`generate:` (model, and the initial-state rule). Every aircraft k of N owns formation slot k−1:
for an orbit, phase 2π(k−1)/N. An aircraft without an explicit `initial:` starts
`generate.phase_lag_deg` behind its slot, `generate.radial_offset_m` outside the orbit and
`generate.altitude_offset_m` above it, flying tangentially at the formation airspeed.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

AIRCRAFT_ID = re.compile(r"^uav([1-9][0-9]*)$")
MODEL_KINDS = ("point_mass", "kinematic")
FORMATION_TYPES = ("orbit",)
GRAPH_TYPES = ("ring", "complete", "explicit")
TRIGGER_POLICIES = ("periodic", "static", "dynamic")
TRIGGER_KEYS = {  # policy → key → (requirement, default or ... for required)
    "periodic": {"period_s": ("positive", None)},
    "static": {"threshold": ("positive", ...), "position_weight": ("nonnegative", ...), "velocity_weight": ("nonnegative", ...),
               "min_inter_event_s": ("nonnegative", ...)},
    "dynamic": {"nu_per_s": ("positive", ...), "j_gain": ("positive", ...), "position_weight": ("nonnegative", ...),
                "velocity_weight": ("nonnegative", ...), "min_inter_event_s": ("nonnegative", ...), "initial": ("nonnegative", 0.0)},
}
ESTIMATORS = ("zero_order_hold", "propagate", "reference_offset")
DISTURBANCE_TYPES = ("none", "sinusoidal")
TOP_LEVEL_KEYS = {"name", "description", "duration_s", "step_s", "seed", "safety_distance_m", "formation",
                  "models", "aircraft", "generate", "guidance", "communication", "disturbance"}


class ScenarioError(ValueError):
    """An invalid scenario; `str()` names the key, the value and what was expected."""

    def __init__(self, key: str, value: Any, expected: str):
        super().__init__(f"{key} = {value!r}: expected {expected}")
        self.key, self.value, self.expected = key, value, expected


# ----------------------------------------------------------------------------- field readers

def _section(raw: Any, key: str) -> dict:
    if not isinstance(raw, dict):
        raise ScenarioError(key, raw, "a mapping")
    return raw


def _key(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _get(mapping: dict, key: str, path: str, default: Any = ...) -> Any:
    if key in mapping:
        return mapping[key]
    if default is ...:
        raise ScenarioError(_key(path, key), None, "a value (the key is missing)")
    return default


def _number(mapping, key, path, *, default=..., minimum=None, positive=False, integer=False) -> float:
    value = _get(mapping, key, path, default)
    name = _key(path, key)
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
        raise ScenarioError(name, value, kind)
    if not math.isfinite(value):
        raise ScenarioError(name, value, f"a finite {kind[2:] if integer else 'number'}")
    if positive and value <= 0:
        raise ScenarioError(name, value, f"{kind} > 0")
    if minimum is not None and value < minimum:
        raise ScenarioError(name, value, f"{kind} ≥ {minimum}")
    return int(value) if integer else float(value)


def _vector3(mapping, key, path, default=...) -> tuple[float, float, float]:
    value = _get(mapping, key, path, default)
    name = _key(path, key)
    if (not isinstance(value, (list, tuple)) or len(value) != 3
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)):
        raise ScenarioError(name, value, "a list of three finite numbers [x, y, z]")
    return tuple(float(v) for v in value)


def _choice(mapping, key, path, choices, default=...) -> str:
    value = _get(mapping, key, path, default)
    if value not in choices:
        raise ScenarioError(_key(path, key), value, f"one of {', '.join(choices)}")
    return value


def _no_unknown_keys(mapping: dict, allowed: set, path: str) -> None:
    for key in mapping:
        if key not in allowed:
            raise ScenarioError(_key(path, str(key)), mapping[key], f"no such key here (allowed: {', '.join(sorted(allowed))})")


# ----------------------------------------------------------------------------- resolved types

@dataclass(frozen=True)
class ModelSpec:
    name: str
    kind: str
    params: dict  # validated numbers, SI / radians


@dataclass(frozen=True)
class InitialState:
    position_m: tuple[float, float, float]
    airspeed_mps: float
    course_rad: float
    flight_path_rad: float


@dataclass(frozen=True)
class AircraftSpec:
    id: str
    index: int  # 1-based, the k of uavK
    model: ModelSpec
    mass_kg: float
    initial: InitialState
    phase_rad: float  # formation slot


@dataclass(frozen=True)
class Orbit:
    center_m: tuple[float, float, float]
    radius_m: float
    airspeed_mps: float
    direction: int  # +1 counter-clockwise seen from above


@dataclass(frozen=True)
class Communication:
    policy: str
    trigger: dict  # the policy's parameters (SI), see TRIGGER_KEYS
    estimator: str
    in_edges: dict  # receiver id -> tuple of (sender id, weight), roster order

    @property
    def period_s(self) -> float | None:
        return self.trigger.get("period_s")


@dataclass(frozen=True)
class Disturbance:
    kind: str
    amplitude_mps2: tuple[float, float, float]
    frequency_radps: tuple[float, float, float]
    axis_phase_rad: tuple[float, float, float]
    phase_per_index_rad: float


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str  # the YAML text as given, for the recording
    duration_s: float
    step_s: float
    seed: int
    safety_distance_m: float
    orbit: Orbit
    aircraft: tuple[AircraftSpec, ...]
    guidance: dict
    communication: Communication
    disturbance: Disturbance

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(a.id for a in self.aircraft)

    @property
    def final_step(self) -> int:
        """K = duration/dt. Steps run k = 0..K: K+1 evaluations, K integration intervals."""
        return int(round(self.duration_s / self.step_s))

    def spec(self, aircraft_id: str) -> AircraftSpec:
        for a in self.aircraft:
            if a.id == aircraft_id:
                return a
        raise ScenarioError("aircraft id", aircraft_id, f"one of the roster {', '.join(self.ids)}")

    def out_neighbours(self, aircraft_id: str) -> tuple[str, ...]:
        return tuple(r for r in self.ids if any(s == aircraft_id for s, _ in self.communication.in_edges[r]))


# ----------------------------------------------------------------------------- sections

MODEL_KEYS = {
    "point_mass": {"kind": None, "mass_kg": "positive", "drag_area_m2": "positive", "max_thrust_n": "positive",
                   "max_load_factor": "positive", "max_bank_deg": "positive", "min_airspeed_mps": "positive"},
    "kinematic": {"kind": None, "tau_course_s": "positive", "tau_airspeed_s": "positive", "tau_altitude_s": "positive",
                  "tau_climb_s": "positive", "min_airspeed_mps": "positive", "max_airspeed_mps": "positive",
                  "max_turn_rate_degps": "positive", "max_climb_rate_mps": "positive"},
}


def _models(raw) -> dict[str, ModelSpec]:
    models = _section(_get(raw, "models", ""), "models")
    if not models:
        raise ScenarioError("models", models, "at least one model")
    out = {}
    for name, body in models.items():
        path = f"models.{name}"
        body = _section(body, path)
        kind = _choice(body, "kind", path, MODEL_KINDS)
        _no_unknown_keys(body, set(MODEL_KEYS[kind]), path)
        params = {k: _number(body, k, path, positive=True) for k in MODEL_KEYS[kind] if k != "kind"}
        if kind == "kinematic" and params["max_airspeed_mps"] <= params["min_airspeed_mps"]:
            raise ScenarioError(f"{path}.max_airspeed_mps", params["max_airspeed_mps"], f"a number > min_airspeed_mps = {params['min_airspeed_mps']}")
        out[name] = ModelSpec(name, kind, params)
    return out


def _orbit(raw) -> Orbit:
    body = _section(_get(raw, "formation", ""), "formation")
    _choice(body, "type", "formation", FORMATION_TYPES)
    _no_unknown_keys(body, {"type", "center_m", "radius_m", "airspeed_mps", "direction"}, "formation")
    direction = _choice(body, "direction", "formation", ("counterclockwise", "clockwise"), "counterclockwise")
    return Orbit(_vector3(body, "center_m", "formation"), _number(body, "radius_m", "formation", positive=True),
                 _number(body, "airspeed_mps", "formation", positive=True), 1 if direction == "counterclockwise" else -1)


def _initial(body, path) -> InitialState:
    _no_unknown_keys(body, {"position_m", "airspeed_mps", "course_deg", "flight_path_deg"}, path)
    return InitialState(_vector3(body, "position_m", path), _number(body, "airspeed_mps", path, positive=True),
                        math.radians(_number(body, "course_deg", path)), math.radians(_number(body, "flight_path_deg", path, default=0.0)))


def _slot_initial(orbit: Orbit, phase: float, generate: dict) -> InitialState:
    """The generation rule of the module docstring: behind the slot, outside and above the orbit."""
    theta = phase - orbit.direction * math.radians(generate["phase_lag_deg"])
    radius = orbit.radius_m + generate["radial_offset_m"]
    cx, cy, cz = orbit.center_m
    position = (cx + radius * math.cos(theta), cy + radius * math.sin(theta), cz + generate["altitude_offset_m"])
    tangent_yaw = theta + orbit.direction * math.pi / 2.0
    course = math.pi / 2.0 - tangent_yaw
    return InitialState(position, orbit.airspeed_mps, math.atan2(math.sin(course), math.cos(course)), 0.0)


def _generate(raw, models) -> dict:
    body = _section(_get(raw, "generate", ""), "generate")
    _no_unknown_keys(body, {"model", "mass_kg", "phase_lag_deg", "radial_offset_m", "altitude_offset_m"}, "generate")
    model = _choice(body, "model", "generate", tuple(models))
    return {"model": model, "mass_kg": _number(body, "mass_kg", "generate", positive=True, default=models[model].params.get("mass_kg", 1.0)),
            "phase_lag_deg": _number(body, "phase_lag_deg", "generate", default=0.0),
            "radial_offset_m": _number(body, "radial_offset_m", "generate", default=0.0),
            "altitude_offset_m": _number(body, "altitude_offset_m", "generate", default=0.0)}


def _roster(raw, models, orbit, count) -> tuple[AircraftSpec, ...]:
    listed = _get(raw, "aircraft", "")
    if not isinstance(listed, list) or not listed:
        raise ScenarioError("aircraft", listed, "a non-empty list of aircraft")
    generate = _generate(raw, models)
    by_index = {}
    for i, body in enumerate(listed):
        path = f"aircraft[{i}]"
        body = _section(body, path)
        _no_unknown_keys(body, {"id", "model", "mass_kg", "initial"}, path)
        aircraft_id = _get(body, "id", path)
        match = AIRCRAFT_ID.match(str(aircraft_id))
        if not isinstance(aircraft_id, str) or not match:
            raise ScenarioError(f"{path}.id", aircraft_id, "an id uavK with K = 1, 2, ...")
        index = int(match.group(1))
        if index in by_index:
            raise ScenarioError(f"{path}.id", aircraft_id, "an id not used by another aircraft")
        by_index[index] = (path, body)
    if sorted(by_index) != list(range(1, len(by_index) + 1)):
        raise ScenarioError("aircraft", [f"uav{k}" for k in sorted(by_index)], "ids uav1..uavN without gaps")
    count = len(by_index) if count is None else count
    roster = []
    for index in range(1, count + 1):
        phase = _slot_phase(orbit, index, count)
        path, body = by_index.get(index, (None, {}))
        model = models[_choice(body, "model", path, tuple(models))] if path else models[generate["model"]]
        mass_default = model.params.get("mass_kg", generate["mass_kg"])
        mass = _number(body, "mass_kg", path, positive=True, default=mass_default) if path else generate["mass_kg"]
        initial = _initial(_section(body["initial"], f"{path}.initial"), f"{path}.initial") if "initial" in body else _slot_initial(orbit, phase, generate)
        roster.append(AircraftSpec(f"uav{index}", index, model, mass, initial, phase))
    return tuple(roster)


def _slot_phase(orbit: Orbit, index: int, count: int) -> float:
    return orbit.direction * 2.0 * math.pi * (index - 1) / count


def _guidance(raw) -> dict:
    body = _section(_get(raw, "guidance", ""), "guidance")
    _choice(body, "type", "guidance", ("reference_tracking",))
    keys = ("position_gain_per_s", "velocity_gain_per_s", "consensus_gain_per_s", "max_correction_mps")
    _no_unknown_keys(body, {"type", *keys}, "guidance")
    return {"type": body["type"], **{k: _number(body, k, "guidance", minimum=0.0) for k in keys}}


def _communication(raw, ids, step_s, policy_override: str | None) -> Communication:
    """`trigger:` names the policy in use; `triggers:` holds each policy's parameters (periodic
    needs none: its period defaults to one step). `policy_override` is `--trigger`."""
    body = _section(_get(raw, "communication", ""), "communication")
    _no_unknown_keys(body, {"trigger", "triggers", "graph", "estimate"}, "communication")
    policy = _choice(body, "trigger", "communication", TRIGGER_POLICIES)
    if policy_override is not None:
        policy = _choice({"--trigger": policy_override}, "--trigger", "", TRIGGER_POLICIES)
    table = _section(_get(body, "triggers", "communication", {}), "communication.triggers")
    _no_unknown_keys(table, set(TRIGGER_POLICIES), "communication.triggers")
    parameters = {name: _trigger_parameters(_section(table.get(name, {}), f"communication.triggers.{name}"), name, step_s)
                  for name in TRIGGER_POLICIES if name in table or name == "periodic"}
    if policy not in parameters:
        raise ScenarioError(f"communication.triggers.{policy}", None, f"the parameters of the '{policy}' trigger in use")
    estimator = _choice(body, "estimate", "communication", ESTIMATORS, "zero_order_hold")
    graph = _section(_get(body, "graph", "communication"), "communication.graph")
    return Communication(policy, parameters[policy], estimator, _in_edges(graph, ids))


def _trigger_parameters(body: dict, policy: str, step_s: float) -> dict:
    path = f"communication.triggers.{policy}"
    keys = TRIGGER_KEYS[policy]
    _no_unknown_keys(body, set(keys), path)
    out = {}
    for key, (requirement, default) in keys.items():
        default = step_s if (policy, key) == ("periodic", "period_s") else default
        out[key] = _number(body, key, path, default=default, positive=requirement == "positive",
                           minimum=0.0 if requirement == "nonnegative" else None)
    return out


def _in_edges(graph: dict, ids: tuple[str, ...]) -> dict:
    path = "communication.graph"
    kind = _choice(graph, "type", path, GRAPH_TYPES)
    n = len(ids)
    if kind == "ring":
        _no_unknown_keys(graph, {"type", "in_neighbours"}, path)
        hops = _number(graph, "in_neighbours", path, integer=True, minimum=1)
        hops = min(hops, n - 1)
        senders = {r: {ids[(i - h) % n] for h in range(1, hops + 1)} for i, r in enumerate(ids)}
        return {r: tuple((s, 1.0) for s in ids if s in senders[r]) for r in ids}
    if kind == "complete":
        _no_unknown_keys(graph, {"type"}, path)
        return {r: tuple((s, 1.0) for s in ids if s != r) for r in ids}
    _no_unknown_keys(graph, {"type", "edges"}, path)
    edges = _get(graph, "edges", path)
    if not isinstance(edges, list):
        raise ScenarioError(f"{path}.edges", edges, "a list of {from, to, weight} edges")
    incoming = {r: {} for r in ids}
    for i, edge in enumerate(edges):
        epath = f"{path}.edges[{i}]"
        edge = _section(edge, epath)
        _no_unknown_keys(edge, {"from", "to", "weight"}, epath)
        sender, receiver = _choice(edge, "from", epath, ids), _choice(edge, "to", epath, ids)
        if sender == receiver:
            raise ScenarioError(f"{epath}.to", receiver, "an aircraft other than 'from' (no self-loops)")
        incoming[receiver][sender] = _number(edge, "weight", epath, positive=True, default=1.0)
    return {r: tuple((s, incoming[r][s]) for s in ids if s in incoming[r]) for r in ids}


def _disturbance(raw) -> Disturbance:
    body = _section(_get(raw, "disturbance", "", {"type": "none"}), "disturbance")
    kind = _choice(body, "type", "disturbance", DISTURBANCE_TYPES)
    if kind == "none":
        _no_unknown_keys(body, {"type"}, "disturbance")
        return Disturbance("none", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0)
    _no_unknown_keys(body, {"type", "amplitude_mps2", "frequency_radps", "axis_phase_rad", "phase_per_index_rad"}, "disturbance")
    return Disturbance(kind, _vector3(body, "amplitude_mps2", "disturbance"), _vector3(body, "frequency_radps", "disturbance"),
                       _vector3(body, "axis_phase_rad", "disturbance", (0.0, 0.0, 0.0)),
                       _number(body, "phase_per_index_rad", "disturbance", default=0.0))


# ----------------------------------------------------------------------------- entry points

def load_text(path: str | Path) -> str:
    try:
        return Path(path).read_text()
    except OSError as err:
        raise ScenarioError("scenario file", str(path), f"a readable file ({err.strerror})") from None


def parse(text: str) -> dict:
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ScenarioError("scenario file", "(unparsable)", f"valid YAML ({err})") from None
    return _section(raw, "scenario file")


def resolve(text: str, aircraft: int | None = None, duration_s: float | None = None, trigger: str | None = None) -> Scenario:
    """Validate the whole file, then apply the overrides `--aircraft N`, `--duration S` and
    `--trigger POLICY`."""
    raw = parse(text)
    _no_unknown_keys(raw, TOP_LEVEL_KEYS, "")
    if aircraft is not None and (isinstance(aircraft, bool) or not isinstance(aircraft, int) or aircraft < 1):
        raise ScenarioError("--aircraft", aircraft, "an integer ≥ 1")
    if duration_s is not None:
        _number({"--duration": duration_s}, "--duration", "", positive=True)
    name = _get(raw, "name", "")
    if not isinstance(name, str) or not name:
        raise ScenarioError("name", name, "a non-empty string")
    step_s = _number(raw, "step_s", "", positive=True)
    duration = _number(raw, "duration_s", "", positive=True) if duration_s is None else float(duration_s)
    if abs(duration / step_s - round(duration / step_s)) > 1e-6:
        raise ScenarioError("duration_s", duration, f"a whole number of steps of step_s = {step_s}")
    models = _models(raw)
    orbit = _orbit(raw)
    roster = _roster(raw, models, orbit, aircraft)
    ids = tuple(a.id for a in roster)
    communication = _communication(raw, ids, step_s, trigger)
    return Scenario(name, text, duration, step_s, _number(raw, "seed", "", integer=True, default=0),
                    _number(raw, "safety_distance_m", "", positive=True), orbit, roster, _guidance(raw),
                    communication, _disturbance(raw))


def load(path: str | Path, aircraft: int | None = None, duration_s: float | None = None, trigger: str | None = None) -> Scenario:
    return resolve(load_text(path), aircraft, duration_s, trigger)


def add_arguments(parser, positional: bool = False) -> None:
    """The scenario and its overrides, as every command and process of a run takes them."""
    if positional:
        parser.add_argument("scenario", help="scenario YAML file")
    else:
        parser.add_argument("--scenario", required=True, help="scenario YAML file")
    parser.add_argument("--aircraft", type=int, help="roster size N (default: the scenario's list)")
    parser.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    parser.add_argument("--trigger", help="broadcast trigger policy: periodic, static or dynamic (default: the scenario's)")


def from_arguments(args) -> Scenario:
    return load(args.scenario, args.aircraft, args.duration, args.trigger)
