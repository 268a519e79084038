"""Reference trajectories and the reference tracker (formation_guidance) against closed forms."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_guidance import LineReference, OrbitReference, ReferenceTracker, TrackingGains, saturate_norm
from uav_sim_node.plants import KinematicPlantLimits, KinematicPlant, PointMassLimits, PointMassPlant

SETTINGS = settings(max_examples=80, deadline=None)
DEFAULT_GAINS = TrackingGains(position_gain_per_s=0.25, velocity_gain_per_s=1.0, consensus_gain_per_s=0.1, max_correction_mps=12.0)

orbits = st.builds(
    OrbitReference,
    center_m=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(0.0, 1e3)),
    radius_m=st.floats(50.0, 2000.0),
    airspeed_mps=st.floats(10.0, 80.0),
    phase_rad=st.floats(-math.pi, math.pi),
    direction=st.sampled_from([1, -1]),
)
times = st.floats(0.0, 1000.0)


def NO_BROADCAST(_correction, _disturbance) -> bool:  # noqa: N802 - the gate's decision, never to send
    return False


# ============================================================================ OrbitReference

@SETTINGS
@given(orbit=orbits, t=times)
def test_orbit_speed_acceleration_and_position(orbit, t):
    s = orbit.sample(t)
    c = np.asarray(orbit.center_m)
    assert np.linalg.norm(s.velocity_mps) == pytest.approx(orbit.airspeed_mps, rel=1e-12)
    assert np.linalg.norm(s.acceleration_mps2) == pytest.approx(orbit.airspeed_mps**2 / orbit.radius_m, rel=1e-12)
    assert np.linalg.norm(s.position_m - c) == pytest.approx(orbit.radius_m, rel=1e-12)
    assert s.position_m[2] == c[2] and s.velocity_mps[2] == 0.0 and s.acceleration_mps2[2] == 0.0
    # centripetal: acceleration points at the centre, velocity is tangential
    radial = (s.position_m - c) / orbit.radius_m
    np.testing.assert_allclose(s.acceleration_mps2, -orbit.airspeed_mps**2 / orbit.radius_m * radial, atol=1e-9)
    assert abs(np.dot(s.velocity_mps, radial)) < 1e-9 * orbit.airspeed_mps


@SETTINGS
@given(orbit=orbits, t=times)
def test_orbit_velocity_and_acceleration_are_derivatives(orbit, t):
    h = 1e-4 * orbit.radius_m / orbit.airspeed_mps  # 1e-4 rad of arc
    before, now, after = orbit.sample(t - h), orbit.sample(t), orbit.sample(t + h)
    fd_v = (after.position_m - before.position_m) / (2 * h)
    fd_a = (after.velocity_mps - before.velocity_mps) / (2 * h)
    np.testing.assert_allclose(fd_v, now.velocity_mps, atol=1e-5 * orbit.airspeed_mps)
    np.testing.assert_allclose(fd_a, now.acceleration_mps2, atol=1e-5 * orbit.airspeed_mps**2 / orbit.radius_m)


@SETTINGS
@given(orbit=orbits, t=times)
def test_orbit_direction_sense_of_rotation(orbit, t):
    s = orbit.sample(t)
    rel = s.position_m - np.asarray(orbit.center_m)
    angular_momentum_z = rel[0] * s.velocity_mps[1] - rel[1] * s.velocity_mps[0]
    # +1: counter-clockwise seen from above (positive z of r × v), −1: clockwise
    assert angular_momentum_z == pytest.approx(orbit.direction * orbit.radius_m * orbit.airspeed_mps, rel=1e-9)
    assert orbit.angular_rate_radps == pytest.approx(orbit.direction * orbit.airspeed_mps / orbit.radius_m)


def test_orbit_closed_form_at_given_times():
    orbit = OrbitReference((10.0, -20.0, 150.0), 500.0, 40.0, math.pi / 2, 1)
    s = orbit.sample(0.0)
    np.testing.assert_allclose(s.position_m, [10.0, 480.0, 150.0], atol=1e-9)  # phase π/2: due north of the centre
    np.testing.assert_allclose(s.velocity_mps, [-40.0, 0.0, 0.0], atol=1e-12)  # counter-clockwise: heading west
    quarter = math.pi / 2 * 500.0 / 40.0
    np.testing.assert_allclose(orbit.sample(quarter).position_m, [-490.0, -20.0, 150.0], atol=1e-9)
    cw = OrbitReference((10.0, -20.0, 150.0), 500.0, 40.0, math.pi / 2, -1)
    np.testing.assert_allclose(cw.sample(0.0).velocity_mps, [40.0, 0.0, 0.0], atol=1e-12)  # clockwise: heading east
    np.testing.assert_allclose(cw.sample(quarter).position_m, [510.0, -20.0, 150.0], atol=1e-9)
    # one period later it is back
    period = 2 * math.pi * 500.0 / 40.0
    np.testing.assert_allclose(orbit.sample(period).position_m, s.position_m, atol=1e-9)


# ============================================================================ LineReference

@SETTINGS
@given(start=st.tuples(*[st.floats(-1e3, 1e3)] * 3), velocity=st.tuples(*[st.floats(-60.0, 60.0)] * 3), t=times)
def test_line_reference_closed_form(start, velocity, t):
    s = LineReference(start, velocity).sample(t)
    np.testing.assert_allclose(s.position_m, np.asarray(start) + np.asarray(velocity) * t, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(s.velocity_mps, velocity)
    np.testing.assert_array_equal(s.acceleration_mps2, np.zeros(3))


# ============================================================================ saturate_norm

# magnitudes kept clear of underflow (np.linalg.norm squares its input)
components = st.one_of(st.just(0.0), st.floats(1e-6, 1e4), st.floats(-1e4, -1e-6))
vectors = st.lists(components, min_size=3, max_size=3).map(np.array)


@SETTINGS
@given(v=vectors, limit=st.one_of(st.just(0.0), st.floats(1e-6, 1e3)))
def test_saturate_norm(v, limit):
    out = saturate_norm(v, limit)
    norm = np.linalg.norm(v)
    if norm <= limit:
        np.testing.assert_array_equal(out, v)
    else:
        assert np.linalg.norm(out) == pytest.approx(limit, rel=1e-12)
        # same direction: a non-negative multiple of v
        np.testing.assert_allclose(out * norm, v * limit, rtol=1e-12, atol=1e-12 * norm * limit)
        assert np.dot(out, v) >= 0


def test_saturate_norm_examples():
    np.testing.assert_allclose(saturate_norm(np.array([3.0, 4.0, 0.0]), 2.5), [1.5, 2.0, 0.0])
    np.testing.assert_array_equal(saturate_norm(np.array([3.0, 4.0, 0.0]), 5.0), [3.0, 4.0, 0.0])
    np.testing.assert_array_equal(saturate_norm(np.zeros(3), 0.0), np.zeros(3))


# ============================================================================ ReferenceTracker: the law itself

@dataclass(frozen=True)
class Kin:
    position_m: np.ndarray
    velocity_mps: np.ndarray


class EchoPlant:
    """A plant stub: state = [position, velocity]; command_for returns (v_des, a_des) unchanged."""

    def kinematics(self, state):
        return Kin(np.asarray(state[:3], float), np.asarray(state[3:], float))

    def command_for(self, state, velocity_des, accel_des):
        return np.concatenate([velocity_des, accel_des])


@dataclass(frozen=True)
class Estimate:
    sender: str
    position_m: np.ndarray


def test_tracker_law_closed_form_with_neighbours():
    gains = TrackingGains(0.25, 1.0, 0.1, 1e9)  # no saturation
    ref = LineReference((0.0, 0.0, 100.0), (40.0, 0.0, 0.0))
    ref_a = LineReference((0.0, 50.0, 100.0), (40.0, 0.0, 0.0))
    ref_b = OrbitReference((0.0, 0.0, 100.0), 300.0, 40.0, 0.0, 1)
    tracker = ReferenceTracker(EchoPlant(), ref, {"a": ref_a, "b": ref_b}, {"a": 2.0, "b": 0.5}, gains)
    t = 3.0
    p = np.array([125.0, 4.0, 98.0])
    v = np.array([38.0, 1.0, 0.5])
    p_a = ref_a.sample(t).position_m + np.array([1.0, -2.0, 0.0])
    p_b = ref_b.sample(t).position_m + np.array([0.0, 3.0, 1.0])
    out = tracker.command(t, np.concatenate([p, v]), [Estimate("a", p_a), Estimate("b", p_b)], NO_BROADCAST)
    delta = p - np.array([120.0, 0.0, 100.0])
    coupling = 2.0 * (delta - np.array([1.0, -2.0, 0.0])) + 0.5 * (delta - np.array([0.0, 3.0, 1.0]))
    v_des = np.array([40.0, 0.0, 0.0]) - 0.25 * delta - 0.1 * coupling
    np.testing.assert_allclose(out[:3], v_des, atol=1e-12)
    np.testing.assert_allclose(out[3:], 1.0 * (v_des - v), atol=1e-12)


def test_tracker_saturates_the_correction_and_adds_reference_acceleration():
    gains = TrackingGains(0.25, 2.0, 0.0, 12.0)
    ref = OrbitReference((0.0, 0.0, 150.0), 500.0, 40.0, 0.0, 1)
    tracker = ReferenceTracker(EchoPlant(), ref, {}, {}, gains)
    s = ref.sample(0.0)
    p = s.position_m + np.array([0.0, 0.0, 200.0])  # 200 m high: −k_p δ = −50 m/s, saturated to −12
    out = tracker.command(0.0, np.concatenate([p, s.velocity_mps]), [], NO_BROADCAST)
    np.testing.assert_allclose(out[:3], s.velocity_mps + np.array([0.0, 0.0, -12.0]), atol=1e-12)
    np.testing.assert_allclose(out[3:], s.acceleration_mps2 + 2.0 * np.array([0.0, 0.0, -12.0]), atol=1e-12)
    # on the reference: pure feed-forward
    out = tracker.command(0.0, np.concatenate([s.position_m, s.velocity_mps]), [], NO_BROADCAST)
    np.testing.assert_allclose(out, np.concatenate([s.velocity_mps, s.acceleration_mps2]), atol=1e-12)


def test_tracker_neighbour_at_the_same_deviation_adds_no_coupling():
    gains = TrackingGains(0.25, 1.0, 5.0, 1e9)
    ref = LineReference((0.0, 0.0, 0.0), (30.0, 0.0, 0.0))
    ref_n = LineReference((0.0, 100.0, 0.0), (30.0, 0.0, 0.0))
    tracker = ReferenceTracker(EchoPlant(), ref, {"n": ref_n}, {"n": 1.0}, gains)
    offset = np.array([3.0, -4.0, 2.0])
    state = np.concatenate([ref.sample(1.0).position_m + offset, [30.0, 0.0, 0.0]])
    with_n = tracker.command(1.0, state, [Estimate("n", ref_n.sample(1.0).position_m + offset)], NO_BROADCAST)
    without = tracker.command(1.0, state, [], NO_BROADCAST)
    np.testing.assert_allclose(with_n, without, atol=1e-12)


# ============================================================================ ReferenceTracker: closed loop

def point_mass_plant() -> PointMassPlant:
    """As agent.build_plant builds the default scenario's `point_mass` model, without disturbance."""
    return PointMassPlant(200.0, PointMassLimits(3000.0, 3.0, math.radians(60.0), 25.0), 0.5)


def kinematic_plant() -> KinematicPlant:
    return KinematicPlant(1.5, 2.0, 4.0, 0.5, KinematicPlantLimits(25.0, 55.0, math.radians(20.0), 5.0))


def fly_tracker(plant, offset, seconds=60.0, dt=0.02):
    ref = OrbitReference((0.0, 0.0, 150.0), 500.0, 40.0, 0.0, 1)
    tracker = ReferenceTracker(plant, ref, {}, {}, DEFAULT_GAINS)
    start = ref.sample(0.0)
    state = plant.initial_state(start.position_m + np.asarray(offset, float), 40.0, math.pi / 2, 0.0)  # heading north, tangent
    errors = []
    for k in range(int(round(seconds / dt)) + 1):
        t = k * dt
        errors.append(float(np.linalg.norm(plant.kinematics(state).position_m - ref.sample(t).position_m)))
        state = plant.step(state, tracker.command(t, state, [], NO_BROADCAST), t, dt)
    return np.array(errors)


@pytest.mark.parametrize("offset", [(50.0, 0.0, 0.0), (-50.0, 0.0, 0.0), (0.0, -50.0, 0.0), (0.0, 0.0, 50.0)],
                         ids=["outside", "inside", "behind", "above"])
def test_tracker_point_mass_converges_from_50_m_offset_within_60_s(offset):
    errors = fly_tracker(point_mass_plant(), offset)
    assert errors[0] == pytest.approx(50.0)
    assert errors[-1] < 1.0
    assert errors[-500:].max() < 1.0  # and stays there for the last 10 s
    assert errors.max() < 80.0        # no wild excursion on the way


def test_tracker_kinematic_converges_from_50_m_offset_within_60_s():
    errors = fly_tracker(kinematic_plant(), (50.0, 0.0, 0.0))
    assert errors[-1] < 1.0
