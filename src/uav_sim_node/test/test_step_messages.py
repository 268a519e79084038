"""The per-step messages on the codec (`wire.*_fields`, `OnboardStack`), against rclpy.

Both runners send what `OnboardStack.decide` returns, the codec's bytes of `wire`'s tuples; a user
of the API builds rclpy messages with `wire.odometry`, `broadcast_message`, `command_message`,
`diagnostics_message`. The oracle is rclpy: its deserialisation of our bytes must equal the message
the rclpy builder makes (every field, floats bit for bit), and the codec's reading of rclpy's bytes
must be what the receiving side checks. Received bytes that are not an Odometry are "malformed".
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from event_comm import BroadcastReport, Correction
from uav_sim_node import codec, wire
from uav_sim_node.agent import build_agent
from uav_sim_node.onboard import OnboardStack
from uav_sim_node.scenario import load

DEFAULT = Path(__file__).resolve().parents[3] / "ros_ws" / "config" / "default.yaml"
PROPERTY = settings(max_examples=80, deadline=None)

finite = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)
vectors = st.tuples(finite, finite, finite).map(lambda v: np.array(v, float))
reports = st.builds(lambda seq, t, p, v, c: BroadcastReport("uav3", seq, t, p, v, Correction(c, c * 2.0, c * -0.5)),
                    st.integers(1, 2**40), st.floats(0.0, 1e5), vectors, vectors, vectors)


def same_floats(a, b) -> bool:
    return np.asarray(a, float).tobytes() == np.asarray(b, float).tobytes()


@PROPERTY
@given(report=reports, token=st.integers(0, 2**53 - 1))
def test_broadcast_bytes_are_the_rclpy_builders_message(report, token):
    ours = wire.deserialize_message(codec.encode_odometry(wire.broadcast_fields(report, token)), wire.Odometry)
    theirs = wire.broadcast_message(report, None, token)
    assert ours == theirs
    assert same_floats(ours.twist.covariance, theirs.twist.covariance)
    heard = codec.decode_odometry(wire.serialize_message(theirs))
    assert wire.carried_token(heard) == float(token) and wire.carried_sequence(heard) == report.seq
    back = wire.report_from_broadcast("uav3", report.seq, heard)
    assert same_floats(back.position_m, report.position_m)
    assert same_floats(back.correction.velocity_mps, report.correction.velocity_mps)
    # the velocity went to the body frame and back: a rotation, so equal to round-off
    assert np.allclose(back.velocity_mps, report.velocity_mps, rtol=0.0, atol=1e-9 * (1.0 + np.abs(report.velocity_mps).max()))


@PROPERTY
@given(t=st.floats(0.0, 1e5), command=vectors)
def test_command_bytes_are_the_rclpy_builders_message(t, command):
    assert wire.deserialize_message(codec.encode_vector3_stamped(wire.command_fields(t, command)), wire.Vector3Stamped) \
        == wire.command_message(t, command)


def test_diagnostics_bytes_are_the_rclpy_builders_message():
    statuses = {"uav2/event_comm": {"events": 3, "last_inter_event_s": 0.02, "stale_neighbours": "uav1,uav3"},
                "uav2/timing": {"step": 7}}
    ours = wire.deserialize_message(codec.encode_diagnostic_array(wire.diagnostics_fields(1.5, statuses)), wire.DiagnosticArray)
    assert ours == wire.diagnostics_message(1.5, statuses)
    assert ours.status[0].values[1].value == repr(0.02) and ours.status[0].hardware_id == "uav2"


def test_a_step_emits_bytes_rclpy_reads_as_the_state_it_flies():
    scenario = load(DEFAULT, duration_s=1.0)
    stack = OnboardStack(build_agent(scenario, "uav1"), scenario.final_step, scenario.faults, run_token=7)
    out = dict(stack.step(0))
    assert set(out) == {f"/uav1/{leaf}" for leaf in ("broadcast", "ack", "state", "cmd", "diagnostics")}
    kin = stack.agent.kinematics()
    state = wire.deserialize_message(out["/uav1/state"], wire.Odometry)
    assert state == wire.state_message("uav1", 0.0, kin)
    assert list(wire.deserialize_message(out["/uav1/ack"], wire.UInt64MultiArray).data) == [0, 1]
    broadcast = codec.decode_odometry(out["/uav1/broadcast"])
    assert wire.broadcast_rejection("uav1", broadcast, 0.0, 7) is None and wire.carried_sequence(broadcast) == 1


@settings(max_examples=40, deadline=None)
@given(cut=st.integers(1, 700), extra=st.binary(min_size=4, max_size=12))
def test_bytes_that_are_not_an_odometry_are_counted_malformed(cut, extra):
    scenario = load(DEFAULT, duration_s=1.0)
    stack = OnboardStack(build_agent(scenario, "uav2"), scenario.final_step, scenario.faults)
    data = wire.serialize_message(wire.broadcast_message(BroadcastReport("uav1", 1, 0.0, np.zeros(3), np.array([0.0, 40.0, 0.0]))))
    for bad in (data[:min(cut, len(data) - 1)], data + extra):
        assert stack.read_broadcast(bad) is None
    assert stack.rejected["malformed"] == 2 and sum(stack.received.values()) == 0
    assert stack.read_broadcast(data) is not None and stack.rejected["malformed"] == 2
