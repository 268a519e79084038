"""The typed-configuration restructure kept every number: each shipped scenario resolves to the
values the hand-written loader gave (in its own shape, rebuilt here from the typed scenario), and
a 10 s in-process run of it records bit for bit the same states, commands and broadcasts.

`data/pre_restructure_golden.json` was written by the loader and runner before the restructure
(the resolved scenario with every float as its repr, and per aircraft topic the message count and
a SHA-256 over each message's log time, stamp, frame ids and every float's bits: not over the CDR
bytes, whose alignment padding rclpy's serialiser leaves uninitialised). What changed on purpose is listed in NOT_CARRIED: `seed`
(never read: gone until something random uses it). A change that means to change a shipped
scenario's numbers must rewrite this reference and say so, or list the file in CHANGED_SINCE:
paper001_formation.yaml changed in the safety issue (every aircraft pinned for Theorem 3, the APF
gain, eq. 26's ŵ term, the dynamic trigger's reset, neighbours' errors against their corrected
references); its first-layout copy still resolves to the recorded numbers.
default.yaml's run digests were rewritten on 2026-12-25, when the venv began to pin its numerics
(uav_sim_node.numerics). The old digests match OpenBLAS's SkylakeX kernels only; a host that
exported OPENBLAS_CORETYPE=Haswell recorded other last bits in every topic, and so failed this test. With the pin, every host records the digests written now. Message counts
and the resolved numbers did not change.
"""
from __future__ import annotations

import hashlib
import json
import math
import struct

import numpy as np
import pytest

from conftest import REPO
from uav_sim_node import wire
from uav_sim_node.recording import read_raw
from uav_sim_node.runner import run_inprocess
from uav_sim_node.scenario import load

GOLDEN = json.loads((REPO / "tests" / "data" / "pre_restructure_golden.json").read_text())
NOT_CARRIED = {"seed"}
CHANGED_SINCE = {"paper001_formation"}
UNCHANGED = sorted(set(GOLDEN) - CHANGED_SINCE)
LATER_FIELDS = {"drag_model_error": 0.0, "sampled_errors": False, "sample_steps": 1, "watch": "estimate", "disturbance_term": "none"}
"""Fields added after the reference was written, with the defaults that keep the old numbers."""
LATER_SLOTS = (wire.RUN_TOKEN_SLOT, wire.SEQUENCE_SLOT)
"""Broadcast slots filled since the reference was written (run token, sequence number; zero in it)."""


def plain(value):
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, float):
        return repr(value)
    return value


def model_view(spec) -> dict:
    m = spec.model
    fields = {k: v for k, v in m.model_dump(exclude={"kind"}).items() if k not in LATER_FIELDS or v != LATER_FIELDS[k]}
    return {"kind": m.kind, "name": spec.model_name, "params": {k: float(v) for k, v in fields.items()}}


def avoidance_view(scenario) -> dict:
    a = scenario.avoidance
    if a is None:
        return {"method": "none", "params": {}}
    params = {"aircraft_radius_m": a.aircraft_radius_m, "eps_min": a.pair_margins.eps_min, "eps_max": a.pair_margins.eps_max,
              "obstacle_eps_min": a.obstacle_margins.eps_min, "obstacle_eps_max": a.obstacle_margins.eps_max,
              "delta": a.apf_cbf.pair_delta, "obstacle_delta": a.apf_cbf.obstacle_delta, "decay_rate_per_s": a.apf_cbf.decay_rate_per_s,
              "max_speed_mps": a.reference_limits.max_speed_mps, "min_airspeed_mps": a.reference_limits.min_airspeed_mps,
              "max_accel_mps2": a.reference_limits.max_accel_mps2, "return_gain_per_s": a.return_gain_per_s, "apf_gain_m4ps": a.apf.gain_m4ps}
    return {"method": a.method, "params": params}


def formation_view(f) -> dict:
    if f.type == "orbit":
        return {"center_m": f.center_m, "radius_m": f.radius_m, "airspeed_mps": f.airspeed_mps, "direction": f.sense}
    return {"start_m": f.start_m, "velocity_mps": f.velocity_mps, "stage_times_s": f.stage_times_s,
            "time_constant_s": f.time_constant_s, "offsets_m": f.offsets_m}


def guidance_view(g) -> dict:
    out = {k: v for k, v in g.model_dump().items() if k not in LATER_FIELDS or v != LATER_FIELDS[k]}
    if "observer" in out and out["observer"]["type"] == "none":
        out["observer"] = {"type": "none"}
    return out


def disturbance_view(d) -> dict:
    if d.type == "none":
        return {"kind": "none", "amplitude_mps2": (0.0,) * 3, "frequency_radps": (0.0,) * 3, "axis_phase_rad": (0.0,) * 3,
                "phase_per_index_rad": 0.0}
    return {"kind": d.type, "amplitude_mps2": d.amplitude_mps2, "frequency_radps": d.frequency_radps,
            "axis_phase_rad": tuple(math.radians(v) for v in d.axis_phase_deg), "phase_per_index_rad": math.radians(d.phase_per_index_deg)}


def legacy_view(scenario) -> dict:
    """The resolved scenario in the pre-restructure `Scenario` shape."""
    c = scenario.communication
    trigger = {k: v for k, v in c.trigger.parameters().model_dump().items() if k not in LATER_FIELDS or v != LATER_FIELDS[k]}
    if c.policy == "periodic":
        trigger = {"period_s": trigger["period_steps"] * scenario.step_s}
    return plain({
        "name": scenario.name, "duration_s": scenario.duration_s, "step_s": scenario.step_s,
        "safety_distance_m": scenario.safety_distance_m, "formation": formation_view(scenario.formation),
        "aircraft": [{"id": a.id, "index": a.index, "model": model_view(a), "mass_kg": a.mass_kg,
                      "initial": {"position_m": a.initial.position_m, "airspeed_mps": a.initial.airspeed_mps,
                                  "course_rad": a.initial.course_rad, "flight_path_rad": a.initial.flight_path_rad},
                      "phase_rad": a.phase_rad} for a in scenario.aircraft],
        "guidance": guidance_view(scenario.guidance),
        "communication": {"policy": c.policy, "trigger": trigger, "estimator": c.estimator, "in_edges": c.in_edges, "pinning": c.pinning},
        "disturbance": disturbance_view(scenario.disturbance),
        "obstacles": [{"center_m": o.center_m, "radius_m": o.radius_m} for o in scenario.obstacles],
        "avoidance": avoidance_view(scenario),
    })


def message_numbers(type_name: str, data: bytes) -> tuple[tuple, tuple]:
    """(stamp and frame ids, every float) of a state or broadcast (Odometry) or command (Vector3Stamped)."""
    msg = wire.deserialize_message(data, wire.message_class(type_name))
    if type_name == "nav_msgs/msg/Odometry":
        p, q, v, w = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear, msg.twist.twist.angular
        for slot in LATER_SLOTS:
            msg.twist.covariance[slot] = 0.0
        return ((msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id, msg.child_frame_id),
                (p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z, *msg.pose.covariance, *msg.twist.covariance))
    return (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id), (msg.vector.x, msg.vector.y, msg.vector.z)


@pytest.mark.parametrize("name", UNCHANGED)
def test_shipped_scenario_resolves_to_the_same_numbers(name):
    before = {k: v for k, v in GOLDEN[name]["resolved"].items() if k not in NOT_CARRIED}
    assert legacy_view(load(REPO / "ros_ws" / "config" / f"{name}.yaml")) == before


@pytest.mark.parametrize("name", UNCHANGED)
def test_ten_seconds_of_each_shipped_scenario_record_the_same_bytes(name, tmp_path):
    run = run_inprocess(load(REPO / "ros_ws" / "config" / f"{name}.yaml", duration_s=10.0), tmp_path / "run")
    digests, counts = {}, {}
    for topic, type_name, t_ns, data in read_raw(run):
        if topic.rsplit("/", 1)[-1] in ("state", "cmd", "broadcast"):
            head, values = message_numbers(type_name, data)
            h = digests.setdefault(topic, hashlib.sha256())
            h.update(repr((t_ns, head)).encode())
            h.update(struct.pack(f"<{len(values)}d", *values))
            counts[topic] = counts.get(topic, 0) + 1
    after = {t: {"messages": counts[t], "sha256": h.hexdigest()} for t, h in sorted(digests.items())}
    assert after == GOLDEN[name]["run_10s"]


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_a_first_layout_scenario_upgrades_to_the_same_numbers(name):
    """Recordings carry their scenario file: those of the first layout (tests/data/first_layout/, the
    shipped files as they were) are read through `scenario_upgrade` and resolve to the numbers they
    ran with; the disturbance phases pass through degrees and back, exact to round-off."""
    import yaml

    from uav_sim_node.scenario import resolve
    from uav_sim_node.scenario_upgrade import is_first_layout, upgrade

    raw = yaml.safe_load((REPO / "tests" / "data" / "first_layout" / f"{name}.yaml").read_text())
    assert is_first_layout(raw)
    upgraded = legacy_view(resolve(yaml.safe_dump(upgrade(raw))))
    before = {k: v for k, v in GOLDEN[name]["resolved"].items() if k not in NOT_CARRIED}
    phases = ("axis_phase_rad", "phase_per_index_rad")
    for key in phases:
        assert np.allclose(np.asarray(upgraded["disturbance"].pop(key), float), np.asarray(before["disturbance"][key], float),
                           rtol=1e-15, atol=0.0)
    assert upgraded == {**before, "disturbance": {k: v for k, v in before["disturbance"].items() if k not in phases}}
