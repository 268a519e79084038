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

from formation_guidance import FormationChangeReference, OrbitReference, Reference, unreached_from_pinned

from .frames import velocity_from_course

AIRCRAFT_ID = re.compile(r"^uav([1-9][0-9]*)$")
MODEL_KINDS = ("point_mass", "kinematic")
FORMATION_TYPES = ("orbit", "formation_change")
GUIDANCE_TYPES = ("reference_tracking", "sliding_mode")
AVOIDANCE_METHODS = ("apf_cbf", "apf", "none")
OBSERVER_TYPES = ("fwnn", "neural", "none")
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
                  "models", "aircraft", "generate", "guidance", "communication", "disturbance", "obstacles",
                  "collision_avoidance"}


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
class FormationChange:
    """Paper 001 §4: a formation flying at constant velocity whose slots move in stages."""

    start_m: tuple[float, float, float]  # formation centre at t = 0
    velocity_mps: tuple[float, float, float]
    stage_times_s: tuple[float, ...]
    time_constant_s: float
    offsets_m: dict  # aircraft id -> tuple of one slot offset (x, y, z) per stage


@dataclass(frozen=True)
class Obstacle:
    center_m: tuple[float, float, float]
    radius_m: float


@dataclass(frozen=True)
class Avoidance:
    """The reference correction of paper 001 §3.2 (`method` none: the desired trajectory as is)."""

    method: str
    params: dict  # validated numbers, see AVOIDANCE_KEYS


@dataclass(frozen=True)
class Communication:
    policy: str
    trigger: dict  # the policy's parameters (SI), see TRIGGER_KEYS
    estimator: str
    in_edges: dict  # receiver id -> tuple of (sender id, weight), roster order
    pinning: dict  # aircraft id -> b_i ≥ 0: how strongly it tracks its own desired trajectory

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
    formation: Orbit | FormationChange
    aircraft: tuple[AircraftSpec, ...]
    guidance: dict
    communication: Communication
    disturbance: Disturbance
    obstacles: tuple[Obstacle, ...]
    avoidance: Avoidance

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

    def desired_trajectory(self, aircraft_id: str) -> Reference:
        """p_d of the aircraft: its orbit slot, or its slot of the formation change."""
        spec, f = self.spec(aircraft_id), self.formation
        if isinstance(f, Orbit):
            return OrbitReference(f.center_m, f.radius_m, f.airspeed_mps, spec.phase_rad, f.direction)
        return FormationChangeReference(f.start_m, f.velocity_mps, f.stage_times_s, f.offsets_m[aircraft_id], f.time_constant_s)

    @property
    def observer_type(self) -> str:
        """fwnn, neural or none (none also for guidance without an observer)."""
        return self.guidance.get("observer", {}).get("type", "none")

    def out_neighbours(self, aircraft_id: str) -> tuple[str, ...]:
        return tuple(r for r in self.ids if any(s == aircraft_id for s, _ in self.communication.in_edges[r]))


# ----------------------------------------------------------------------------- sections

MODEL_KEYS = {
    "point_mass": {"kind": None, "mass_kg": "positive", "drag_area_m2": "positive", "max_thrust_n": "positive",
                   "max_load_factor": "positive", "max_bank_deg": "positive", "min_airspeed_mps": "positive",
                   "min_load_factor": "nonpositive"},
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
        params = {k: _number(body, k, path, positive=True) for k, need in MODEL_KEYS[kind].items() if need == "positive"}
        if kind == "point_mass":
            params["min_load_factor"] = _number(body, "min_load_factor", path, default=0.0)
            if params["min_load_factor"] > 0.0:
                raise ScenarioError(f"{path}.min_load_factor", params["min_load_factor"], "a load factor ≤ 0 (g): the most negative lift")
        if kind == "kinematic" and params["max_airspeed_mps"] <= params["min_airspeed_mps"]:
            raise ScenarioError(f"{path}.max_airspeed_mps", params["max_airspeed_mps"], f"a number > min_airspeed_mps = {params['min_airspeed_mps']}")
        out[name] = ModelSpec(name, kind, params)
    return out


def _formation(raw) -> Orbit | FormationChange:
    body = _section(_get(raw, "formation", ""), "formation")
    if _choice(body, "type", "formation", FORMATION_TYPES) == "formation_change":
        return _formation_change(body)
    _no_unknown_keys(body, {"type", "center_m", "radius_m", "airspeed_mps", "direction"}, "formation")
    direction = _choice(body, "direction", "formation", ("counterclockwise", "clockwise"), "counterclockwise")
    return Orbit(_vector3(body, "center_m", "formation"), _number(body, "radius_m", "formation", positive=True),
                 _number(body, "airspeed_mps", "formation", positive=True), 1 if direction == "counterclockwise" else -1)


def _formation_change(body) -> FormationChange:
    path = "formation"
    _no_unknown_keys(body, {"type", "start_m", "velocity_mps", "stage_times_s", "time_constant_s", "offsets_m"}, path)
    times = _get(body, "stage_times_s", path)
    if (not isinstance(times, list) or not times or times[0] != 0
            or not all(isinstance(t, (int, float)) and not isinstance(t, bool) and math.isfinite(t) for t in times)
            or any(b <= a for a, b in zip(times, times[1:]))):
        raise ScenarioError(f"{path}.stage_times_s", times, "increasing stage start times [0, t_1, ...] (s)")
    velocity = _vector3(body, "velocity_mps", path)
    if math.hypot(*velocity) == 0.0:
        raise ScenarioError(f"{path}.velocity_mps", list(velocity), "a non-zero formation velocity (a fixed-wing cannot hover)")
    table = _section(_get(body, "offsets_m", path), f"{path}.offsets_m")
    offsets = {}
    for aircraft_id, stages in table.items():
        key = f"{path}.offsets_m.{aircraft_id}"
        if not AIRCRAFT_ID.match(str(aircraft_id)):
            raise ScenarioError(key, stages, "offsets under an aircraft id uavK")
        if not isinstance(stages, list) or len(stages) != len(times):
            raise ScenarioError(key, stages, f"one offset [x, y, z] per stage ({len(times)})")
        offsets[aircraft_id] = tuple(_vector3({"offset": o}, "offset", f"{key}[{i}]") for i, o in enumerate(stages))
    return FormationChange(_vector3(body, "start_m", path, (0.0, 0.0, 0.0)), velocity, tuple(float(t) for t in times),
                           _number(body, "time_constant_s", path, positive=True), offsets)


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


def _formation_initial(formation: FormationChange, aircraft_id: str) -> InitialState:
    """On its slot at t = 0, flying the formation's velocity."""
    position = tuple(p + o for p, o in zip(formation.start_m, formation.offsets_m[aircraft_id][0]))
    vx, vy, vz = formation.velocity_mps
    return InitialState(position, math.sqrt(vx * vx + vy * vy + vz * vz), math.atan2(vx, vy), math.atan2(vz, math.hypot(vx, vy)))


def _generate(raw, models) -> dict:
    body = _section(_get(raw, "generate", "", {}), "generate")
    _no_unknown_keys(body, {"model", "mass_kg", "phase_lag_deg", "radial_offset_m", "altitude_offset_m"}, "generate")
    model = _choice(body, "model", "generate", tuple(models), next(iter(models)))
    return {"model": model, "mass_kg": _number(body, "mass_kg", "generate", positive=True, default=models[model].params.get("mass_kg", 1.0)),
            "phase_lag_deg": _number(body, "phase_lag_deg", "generate", default=0.0),
            "radial_offset_m": _number(body, "radial_offset_m", "generate", default=0.0),
            "altitude_offset_m": _number(body, "altitude_offset_m", "generate", default=0.0)}


def _roster(raw, models, formation, count) -> tuple[AircraftSpec, ...]:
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
        aircraft_id = f"uav{index}"
        if isinstance(formation, FormationChange) and aircraft_id not in formation.offsets_m:
            raise ScenarioError(f"formation.offsets_m.{aircraft_id}", None, f"a slot for every aircraft of the roster ({count})")
        phase = _slot_phase(formation, index, count) if isinstance(formation, Orbit) else 0.0
        path, body = by_index.get(index, (None, {}))
        model = models[_choice(body, "model", path, tuple(models))] if path else models[generate["model"]]
        mass_default = model.params.get("mass_kg", generate["mass_kg"])
        mass = _number(body, "mass_kg", path, positive=True, default=mass_default) if path else generate["mass_kg"]
        if "initial" in body:
            initial = _initial(_section(body["initial"], f"{path}.initial"), f"{path}.initial")
        elif isinstance(formation, Orbit):
            initial = _slot_initial(formation, phase, generate)
        else:
            initial = _formation_initial(formation, aircraft_id)
        roster.append(AircraftSpec(aircraft_id, index, model, mass, initial, phase))
    return tuple(roster)


def _slot_phase(orbit: Orbit, index: int, count: int) -> float:
    return orbit.direction * 2.0 * math.pi * (index - 1) / count


TRACKING_KEYS = ("position_gain_per_s", "velocity_gain_per_s", "consensus_gain_per_s", "max_correction_mps")
SLIDING_MODE_KEYS = ("surface_per_s", "position_per_s2", "reaching_per_s")
OBSERVER_GAINS = ("position_gain_mps", "velocity_gain_mps2", "exponent", "adaptation_gain_mps3", "leakage_per_s")
OBSERVER_GRID = ("rules_per_input", "grid_lower_mps", "grid_upper_mps")
AVOIDANCE_KEYS = ("aircraft_radius_m", "eps_min", "eps_max", "obstacle_eps_min", "obstacle_eps_max", "delta", "obstacle_delta", "decay_rate_per_s", "max_speed_mps",
                  "min_airspeed_mps", "max_accel_mps2", "return_gain_per_s", "apf_gain_m4ps")


def _guidance(raw, observer_override: str | None) -> dict:
    body = _section(_get(raw, "guidance", ""), "guidance")
    kind = _choice(body, "type", "guidance", GUIDANCE_TYPES)
    if kind == "reference_tracking":
        _no_unknown_keys(body, {"type", *TRACKING_KEYS}, "guidance")
        if observer_override not in (None, "none"):
            raise ScenarioError("--observer", observer_override, "none: guidance.type reference_tracking has no observer")
        return {"type": kind, **{k: _number(body, k, "guidance", minimum=0.0) for k in TRACKING_KEYS}}
    _no_unknown_keys(body, {"type", "observer", *SLIDING_MODE_KEYS}, "guidance")
    gains = {k: _positive_vector3(body, k, "guidance") for k in SLIDING_MODE_KEYS}
    return {"type": kind, **gains, "observer": _observer(_section(_get(body, "observer", "guidance", {"type": "none"}), "guidance.observer"),
                                                         observer_override)}


def _positive_vector3(body, key, path) -> tuple[float, float, float]:
    value = _vector3(body, key, path)
    if min(value) <= 0.0:
        raise ScenarioError(_key(path, key), list(value), "three numbers > 0 (a positive diagonal gain)")
    return value


def _observer(body, override: str | None) -> dict:
    """Paper 001 §3.1: eq. 19-20 gains with Theorem 2's constraints, and the network's rule grid
    over v̂. The file's section is validated whatever `--observer` asks; an observer the file
    does not configure (type none) cannot be asked for."""
    path = "guidance.observer"
    kind = _choice(body, "type", path, OBSERVER_TYPES)
    if kind == "none":
        _no_unknown_keys(body, {"type"}, path)
        gains = {}
    else:
        gains = _observer_gains(body, path)
    if override is not None:
        kind = _choice({"--observer": override}, "--observer", "", OBSERVER_TYPES)
        if kind != "none" and not gains:
            raise ScenarioError("--observer", override, f"none: {path} configures no observer (type none)")
    return {"type": kind, **gains} if kind != "none" else {"type": "none"}


def _observer_gains(body, path) -> dict:
    _no_unknown_keys(body, {"type", *OBSERVER_GAINS, *OBSERVER_GRID}, path)
    out = {**{k: _number(body, k, path, positive=True) for k in OBSERVER_GAINS},
           "rules_per_input": _number(body, "rules_per_input", path, integer=True, minimum=2),
           "grid_lower_mps": _vector3(body, "grid_lower_mps", path), "grid_upper_mps": _vector3(body, "grid_upper_mps", path)}
    if not 0.5 < out["exponent"] < 1.0:
        raise ScenarioError(f"{path}.exponent", out["exponent"], "ξ₁ in (0.5, 1) (Theorem 2)")
    if not all(u > lo for lo, u in zip(out["grid_lower_mps"], out["grid_upper_mps"])):
        raise ScenarioError(f"{path}.grid_upper_mps", list(out["grid_upper_mps"]), "a bound above grid_lower_mps on every axis")
    return out


def _check_observer_grid(roster, observer: dict) -> None:
    """The learning rate is set from the basis at the initial velocity (agent.build_observer): the
    rule grid must cover it, or the basis vanishes there."""
    if observer["type"] == "none":
        return
    lower, upper = observer["grid_lower_mps"], observer["grid_upper_mps"]
    for spec in roster:
        velocity = velocity_from_course(spec.initial.airspeed_mps * math.cos(spec.initial.flight_path_rad), spec.initial.course_rad,
                                        spec.initial.airspeed_mps * math.sin(spec.initial.flight_path_rad))
        if not all(lo <= v <= hi for lo, v, hi in zip(lower, velocity, upper)):
            raise ScenarioError("guidance.observer.grid_lower_mps", [list(lower), list(upper)],
                                f"a rule grid that covers {spec.id}'s initial velocity {[round(float(v), 2) for v in velocity]} m/s")


def _obstacles(raw) -> tuple[Obstacle, ...]:
    listed = _get(raw, "obstacles", "", [])
    if not isinstance(listed, list):
        raise ScenarioError("obstacles", listed, "a list of {center_m, radius_m}")
    out = []
    for i, body in enumerate(listed):
        path = f"obstacles[{i}]"
        body = _section(body, path)
        _no_unknown_keys(body, {"center_m", "radius_m"}, path)
        out.append(Obstacle(_vector3(body, "center_m", path), _number(body, "radius_m", path, positive=True)))
    return tuple(out)


def _avoidance(raw, guidance: dict, formation, override: str | None) -> Avoidance:
    """`collision_avoidance:` (absent: method none, no parameters); `override` is `--avoidance`.
    The section is validated whatever the method, and its parameters are kept with method none
    too (the statistics measure clearance against r̲ with them)."""
    path = "collision_avoidance"
    if path not in raw and override in (None, "none"):
        return Avoidance("none", {})
    body = _section(_get(raw, path, ""), path)
    method = _choice(body, "method", path, AVOIDANCE_METHODS)
    key = path + ".method"
    if override is not None:
        method, key = _choice({"--avoidance": override}, "--avoidance", "", AVOIDANCE_METHODS), "--avoidance"
    if method != "none" and guidance["type"] != "sliding_mode":
        raise ScenarioError(key, method, "none with guidance.type reference_tracking (the correction feeds the sliding-mode guidance)")
    return Avoidance(method, _avoidance_parameters(body, path, formation))


def _avoidance_parameters(body, path, formation) -> dict:
    _no_unknown_keys(body, {"method", *AVOIDANCE_KEYS}, path)
    p = {k: _number(body, k, path, positive=True) for k in AVOIDANCE_KEYS if k != "min_airspeed_mps"}
    p["min_airspeed_mps"] = _number(body, "min_airspeed_mps", path, minimum=0.0)
    for prefix in ("", "obstacle_"):
        low, high = f"{prefix}eps_min", f"{prefix}eps_max"
        if not p[low] > 1.0:
            raise ScenarioError(f"{path}.{low}", p[low], "a number > 1 (r_min lies outside the bodies)")
        if not p[high] > p[low]:
            raise ScenarioError(f"{path}.{high}", p[high], f"a number > {low} = {p[low]}")
    for key in ("delta", "obstacle_delta"):
        if not p[key] < 1.0:
            raise ScenarioError(f"{path}.{key}", p[key], "0 < δ < 1")
    speed = formation.airspeed_mps if isinstance(formation, Orbit) else math.hypot(*formation.velocity_mps)
    if not p["min_airspeed_mps"] <= speed:
        raise ScenarioError(f"{path}.min_airspeed_mps", p["min_airspeed_mps"],
                            f"a speed the formation flies at, ≤ {speed:g} m/s (the corrected reference may not fly slower)")
    if not p["max_speed_mps"] > p["min_airspeed_mps"]:
        raise ScenarioError(f"{path}.max_speed_mps", p["max_speed_mps"], f"a speed above min_airspeed_mps = {p['min_airspeed_mps']}")
    return p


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
    graph = dict(_section(_get(body, "graph", "communication"), "communication.graph"))
    pinning = _pinning(graph.pop("pinned", None), ids)
    return Communication(policy, parameters[policy], estimator, _in_edges(graph, ids), pinning)


def _pinning(table, ids: tuple[str, ...]) -> dict:
    """b_i per aircraft: `pinned: {uavK: b}` lists the pinned aircraft (absent: every aircraft, b = 1)."""
    path = "communication.graph.pinned"
    if table is None:
        return {a: 1.0 for a in ids}
    table = _section(table, path)
    for key in table:
        _choice({"id": key}, "id", path, ids)
    pinning = {a: _number(table, a, path, minimum=0.0, default=0.0) for a in ids}
    if not any(pinning.values()):
        raise ScenarioError(path, table, "at least one pinned aircraft with b > 0")
    return pinning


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


def resolve(text: str, aircraft: int | None = None, duration_s: float | None = None, trigger: str | None = None,
            avoidance: str | None = None, observer: str | None = None) -> Scenario:
    """Validate the whole file, then apply the overrides `--aircraft N`, `--duration S`,
    `--trigger POLICY`, `--avoidance METHOD` and `--observer TYPE`."""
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
    formation = _formation(raw)
    roster = _roster(raw, models, formation, aircraft)
    ids = tuple(a.id for a in roster)
    communication = _communication(raw, ids, step_s, trigger)
    guidance = _guidance(raw, observer)
    if guidance["type"] == "sliding_mode":
        _check_sliding_mode(roster, communication)
        _check_observer_grid(roster, guidance["observer"])
    return Scenario(name, text, duration, step_s, _number(raw, "seed", "", integer=True, default=0),
                    _number(raw, "safety_distance_m", "", positive=True), formation, roster, guidance,
                    communication, _disturbance(raw), _obstacles(raw), _avoidance(raw, guidance, formation, avoidance))


def _check_sliding_mode(roster, communication: Communication) -> None:
    """Eq. 40 inverts the point mass's B_i; eq. 32-34 need a spanning tree from the pinned aircraft."""
    for spec in roster:
        if spec.model.kind != "point_mass":
            raise ScenarioError(f"{spec.id}.model", spec.model.name, "a point_mass model (guidance.type sliding_mode inverts eq. 3)")
    unreached = unreached_from_pinned([a.id for a in roster], communication.in_edges, communication.pinning)
    if unreached:
        raise ScenarioError("communication.graph", f"pinned {[a for a, b in communication.pinning.items() if b > 0]}",
                            f"a graph in which a directed path leads from a pinned aircraft to every aircraft "
                            f"(L + B nonsingular); none reaches {', '.join(unreached)}")


def load(path: str | Path, aircraft: int | None = None, duration_s: float | None = None, trigger: str | None = None,
         avoidance: str | None = None, observer: str | None = None) -> Scenario:
    return resolve(load_text(path), aircraft, duration_s, trigger, avoidance, observer)


def add_arguments(parser, positional: bool = False) -> None:
    """The scenario and its overrides, as every command and process of a run takes them."""
    if positional:
        parser.add_argument("scenario", help="scenario YAML file")
    else:
        parser.add_argument("--scenario", required=True, help="scenario YAML file")
    parser.add_argument("--aircraft", type=int, help="roster size N (default: the scenario's list)")
    parser.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    parser.add_argument("--trigger", help="broadcast trigger policy: periodic, static or dynamic (default: the scenario's)")
    parser.add_argument("--avoidance", help="reference correction: apf_cbf, apf or none (default: the scenario's)")
    parser.add_argument("--observer", help="disturbance observer: fwnn, neural or none (default: the scenario's)")


def from_arguments(args) -> Scenario:
    return load(args.scenario, args.aircraft, args.duration, args.trigger, args.avoidance, args.observer)
