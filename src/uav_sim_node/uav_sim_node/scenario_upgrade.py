"""Scenario files of the first layout (recordings made before the typed sections), upgraded to the
current one, so that their recordings stay readable by `stats`, `compare` and `replay`.

What changed: `communication.trigger` (the policy) and `communication.triggers` (each policy's
parameters) became one `communication.trigger` section with a `policy`, the periodic period in
seconds became `period_steps`, the estimator `propagate` became `constant_velocity`;
`collision_avoidance` grouped its flat keys (margins, reference limits, per-method parameters);
the disturbance phases went from radians to degrees; `seed` (never read) went, and the safety
distance is derived where `collision_avoidance` defines it. The event triggers of that layout had
no ŵ term (now `disturbance_term`, by default the increment): upgraded, they keep none.
"""
from __future__ import annotations

import copy
import math

AVOIDANCE_GROUPS = {
    "pair_margins": {"eps_min": "eps_min", "eps_max": "eps_max"},
    "obstacle_margins": {"eps_min": "obstacle_eps_min", "eps_max": "obstacle_eps_max"},
    "reference_limits": {"max_speed_mps": "max_speed_mps", "min_airspeed_mps": "min_airspeed_mps", "max_accel_mps2": "max_accel_mps2"},
    "apf_cbf": {"pair_delta": "delta", "obstacle_delta": "obstacle_delta", "decay_rate_per_s": "decay_rate_per_s"},
    "apf": {"gain_m4ps": "apf_gain_m4ps"},
}


def is_first_layout(raw: dict) -> bool:
    communication = raw.get("communication")
    return isinstance(communication, dict) and isinstance(communication.get("trigger"), str)


def upgrade(raw: dict) -> dict:
    """A first-layout scenario mapping in the current layout (a new mapping; `raw` is unchanged)."""
    raw = copy.deepcopy(raw)
    raw.pop("seed", None)
    communication = raw["communication"]
    step_s = raw.get("step_s")
    trigger = {"policy": communication.pop("trigger"), **communication.pop("triggers", {})}
    periodic = trigger.get("periodic")
    if isinstance(periodic, dict) and "period_s" in periodic:
        trigger["periodic"] = {"period_steps": round(periodic["period_s"] / step_s)}
    for policy in ("static", "dynamic"):
        if isinstance(trigger.get(policy), dict):
            trigger[policy].setdefault("disturbance_term", "none")
    communication["trigger"] = trigger
    if communication.get("estimate") == "propagate":
        communication["estimate"] = "constant_velocity"
    avoidance = raw.get("collision_avoidance")
    if isinstance(avoidance, dict) and "pair_margins" not in avoidance:
        flat = avoidance
        raw["collision_avoidance"] = {"method": flat["method"], "aircraft_radius_m": flat["aircraft_radius_m"],
                                      "return_gain_per_s": flat["return_gain_per_s"],
                                      **{group: {new: flat[old] for new, old in keys.items()} for group, keys in AVOIDANCE_GROUPS.items()}}
        raw.pop("safety_distance_m", None)
    disturbance = raw.get("disturbance")
    if isinstance(disturbance, dict):
        if "axis_phase_rad" in disturbance:
            disturbance["axis_phase_deg"] = [math.degrees(v) for v in disturbance.pop("axis_phase_rad")]
        if "phase_per_index_rad" in disturbance:
            disturbance["phase_per_index_deg"] = math.degrees(disturbance.pop("phase_per_index_rad"))
    return raw
