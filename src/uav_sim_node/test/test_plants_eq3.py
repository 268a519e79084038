"""The eq. (3) interface of the point mass (uav_sim_node.plants.PointMassPlant): v' = B u/m − E + d
against eq. (1) by the chain rule, the forces behind u and back, signed lift down to the minimum
load factor in `command_for`, and `command_for` inverting eq. (3) wherever no limit binds."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

from uav_sim_node.plants import GRAVITY_MPS2, PointMassLimits, PointMassPlant

G = GRAVITY_MPS2
MASS = 200.0
SETTINGS = settings(max_examples=120, deadline=None)

# Paper 001's model (ros_ws/config/paper001_formation.yaml): pushes to −3 g, pulls 6 g, banks 80°.
PAPER_LIMITS = PointMassLimits(max_thrust_n=6000.0, max_load_factor=6.0, max_bank_rad=math.radians(80.0),
                               min_airspeed_mps=60.0, min_load_factor=-3.0)
NO_PUSH_LIMITS = PointMassLimits(max_thrust_n=6000.0, max_load_factor=6.0, max_bank_rad=math.radians(80.0),
                                 min_airspeed_mps=60.0, min_load_factor=0.0)


def paper_plant(limits=PAPER_LIMITS, disturbance=None) -> PointMassPlant:
    if disturbance is None:
        return PointMassPlant(MASS, limits, drag_area_m2=0.05)
    return PointMassPlant(MASS, limits, drag_area_m2=0.05, disturbance=disturbance)


def enu_velocity_rate(plant: PointMassPlant, state: np.ndarray, command: np.ndarray, t: float) -> np.ndarray:
    """d/dt [V cosγ cosψ, V cosγ sinψ, V sinγ] from derivative()'s V', γ', ψ' by the chain rule."""
    airspeed, gamma, psi = state[0], state[1], state[2]
    d_airspeed, d_gamma, d_psi = plant.derivative(t, state, command)[:3]
    cg, sg, cp, sp = math.cos(gamma), math.sin(gamma), math.cos(psi), math.sin(psi)
    return np.array([
        d_airspeed * cg * cp - airspeed * sg * cp * d_gamma - airspeed * cg * sp * d_psi,
        d_airspeed * cg * sp - airspeed * sg * sp * d_gamma + airspeed * cg * cp * d_psi,
        d_airspeed * sg + airspeed * cg * d_gamma,
    ])


def sinusoid(amplitude, frequency, phase):
    amplitude, frequency, phase = (np.asarray(v, float) for v in (amplitude, frequency, phase))
    return lambda t: amplitude * np.sin(frequency * t + phase)


states = st.tuples(st.floats(20.0, 250.0), st.floats(-0.6, 0.6), st.floats(-math.pi, math.pi),
                   st.tuples(*[st.floats(-1000.0, 1000.0)] * 3))
commands = st.tuples(st.floats(-2000.0, 6000.0), st.floats(-3 * MASS * G, 6 * MASS * G), st.floats(-5 * MASS * G, 5 * MASS * G))
triples = st.tuples(*[st.floats(-5.0, 5.0)] * 3)


def state_of(plant, s):
    airspeed, gamma, psi, position = s
    return plant.initial_state(position, airspeed, psi, gamma)


# ============================================================================ acceleration = eq. (1) by the chain rule

@SETTINGS
@given(s=states, u=commands, t=st.floats(0.0, 200.0))
def test_acceleration_is_the_rate_of_the_enu_velocity_of_eq_1_without_disturbance(s, u, t):
    plant = paper_plant()
    state = state_of(plant, s)
    expected = enu_velocity_rate(plant, state, np.array(u), t)
    scale = 1.0 + np.abs(expected).max()
    np.testing.assert_allclose(plant.acceleration(state, np.array(u), t), expected, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(plant.known_acceleration(state, np.array(u)), expected, rtol=0, atol=1e-11 * scale)


@SETTINGS
@given(s=states, u=commands, t=st.floats(0.0, 200.0), amplitude=triples, frequency=triples, phase=triples)
def test_acceleration_is_the_rate_of_the_enu_velocity_of_eq_1_with_a_disturbance(s, u, t, amplitude, frequency, phase):
    d = sinusoid(amplitude, frequency, phase)
    plant, undisturbed = paper_plant(disturbance=d), paper_plant()
    state = state_of(plant, s)
    u = np.array(u)
    expected = enu_velocity_rate(plant, state, u, t)
    scale = 1.0 + np.abs(expected).max()
    np.testing.assert_allclose(plant.acceleration(state, u, t), expected, rtol=0, atol=1e-11 * scale)
    # the known part is what the input does: eq. (1) of the same aircraft without d ...
    np.testing.assert_allclose(plant.known_acceleration(state, u), enu_velocity_rate(undisturbed, state, u, t),
                               rtol=0, atol=1e-11 * scale)
    # ... and d(t) adds to it as an ENU acceleration
    np.testing.assert_allclose(plant.acceleration(state, u, t) - plant.known_acceleration(state, u), d(t),
                               rtol=0, atol=1e-11 * scale)


def test_known_acceleration_closed_form_in_level_flight_east():
    """γ = ψ = 0: along = east, lift-up = up, left = north; v' = (u₁/m, u₃/m, u₂/m − g)."""
    plant = paper_plant()
    state = plant.initial_state((0, 0, 0), 200.0, 0.0, 0.0)
    np.testing.assert_allclose(plant.known_acceleration(state, np.array([400.0, 2 * MASS * G, -600.0])),
                               [2.0, -3.0, G], rtol=0, atol=1e-12)
    # trimmed: T = D, L = mg, wings level: no acceleration at all
    np.testing.assert_allclose(plant.known_acceleration(state, np.array([0.0, MASS * G, 0.0])), 0.0, atol=1e-12)


# ============================================================================ forces and command_of

@SETTINGS
@given(s=states, u=commands)
def test_command_of_inverts_forces(s, u):
    plant = paper_plant()
    state = state_of(plant, s)
    thrust, lift, bank = plant.forces(state, np.array(u))
    if math.hypot(u[1], u[2]) > 0.0:  # (zero lift has no bank: u = (·, −0.0, 0) reports φ = π)
        assert abs(bank) <= math.pi / 2  # a downward u₂ is negative lift, never an inverted bank
    assert thrust == pytest.approx(u[0] + 0.5 * 1.225 * s[0] ** 2 * 0.05, abs=1e-12 * (1 + abs(u[0])))  # T = (T − D) + ½ρV²SC_D
    assert abs(lift) == pytest.approx(math.hypot(u[1], u[2]), rel=1e-12)
    assert (lift < 0) == (u[1] < 0)
    np.testing.assert_allclose(plant.command_of(state, thrust, lift, bank), u, rtol=0, atol=1e-9 * (1 + np.abs(u).max()))


@SETTINGS
@given(s=states, thrust=st.floats(0.0, 6000.0), lift=st.one_of(st.floats(-3 * MASS * G, -1.0), st.floats(1.0, 6 * MASS * G)),
       bank=st.floats(-math.pi / 2 + 1e-6, math.pi / 2 - 1e-6))
def test_forces_inverts_command_of_including_negative_lift(s, thrust, lift, bank):
    plant = paper_plant()
    state = state_of(plant, s)
    event("negative lift" if lift < 0 else "positive lift")
    u = plant.command_of(state, thrust, lift, bank)
    np.testing.assert_allclose(u, [thrust - 0.5 * 1.225 * s[0] ** 2 * 0.05, lift * math.cos(bank), lift * math.sin(bank)],
                               rtol=1e-12, atol=1e-9)
    back = plant.forces(state, u)
    assert back[0] == pytest.approx(thrust, abs=1e-9 * (1 + thrust))
    assert back[1] == pytest.approx(lift, rel=1e-12)
    assert back[2] == pytest.approx(bank, abs=1e-9)


def test_negative_lift_at_a_small_bank_pushes_down_and_turns_the_other_way():
    """L < 0 at φ > 0: the lift vector points down and to the right (u₃ < 0): ψ' < 0 and γ' < −g cosγ/V."""
    plant = paper_plant()
    state = plant.initial_state((0, 0, 0), 200.0, 0.3, 0.0)
    u = plant.command_of(state, 1000.0, -MASS * G, math.radians(20.0))
    assert u[1] < 0 and u[2] < 0
    d = plant.derivative(0.0, state, u)
    assert d[2] < 0  # clockwise
    assert d[1] == pytest.approx(-G * (1.0 + math.cos(math.radians(20.0))) / 200.0, rel=1e-12)  # (L cos φ − m g)/(m V)


# ============================================================================ command_for with a minimum load factor

def unconstrained_input(plant, state, accel) -> np.ndarray:
    """The u with known_acceleration(state, u) = accel, by solving the affine map (not command_for)."""
    base = plant.known_acceleration(state, np.zeros(3))
    columns = np.column_stack([plant.known_acceleration(state, e) - base for e in np.eye(3)])
    return np.linalg.solve(columns, np.asarray(accel, float) - base)


def binds(plant, state, accel, margin=1e-3) -> str | None:
    """Which limit the exact inverse of eq. (3) would break, with a relative margin (None: none)."""
    lim = plant.limits
    u = unconstrained_input(plant, state, accel)
    drag, mg = plant.drag_n(state[0]), MASS * G
    if state[0] < lim.min_airspeed_mps:
        return "airspeed"
    if not -drag * (1 - margin) < u[0] < (lim.max_thrust_n - drag) * (1 - margin):
        return "thrust"
    magnitude = math.hypot(u[1], u[2])
    if u[1] >= 0.0:
        if magnitude > lim.max_load_factor * mg * (1 - margin):
            return "load factor"
        bank = math.atan2(abs(u[2]), u[1])
    else:  # a push-over: negative lift, bank measured from the downward lift vector
        if lim.min_load_factor == 0.0 or magnitude > -lim.min_load_factor * mg * (1 - margin):
            return "negative load factor"
        bank = math.atan2(abs(u[2]), -u[1])
    return "bank" if bank > lim.max_bank_rad * (1 - margin) else None


def wind_axes(gamma: float, psi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Along-track, lift-up (in the vertical plane) and left unit vectors, written out by hand."""
    along = np.array([math.cos(gamma) * math.cos(psi), math.cos(gamma) * math.sin(psi), math.sin(gamma)])
    up = np.array([-math.sin(gamma) * math.cos(psi), -math.sin(gamma) * math.sin(psi), math.cos(gamma)])
    left = np.array([-math.sin(psi), math.cos(psi), 0.0])
    return along, up, left


moderate_states = st.tuples(st.floats(80.0, 250.0), st.floats(-0.3, 0.3), st.floats(-math.pi, math.pi),
                            st.just((0.0, 0.0, 100.0)))
# ENU demands built from wind-axis components (along, up, left), so that most of them fit the envelope;
# `binds` decides which do.
moderate_demands = st.tuples(st.floats(-4.0, 15.0), st.floats(-35.0, 40.0), st.floats(-40.0, 40.0))
push_over_demands = st.tuples(st.floats(-4.0, 15.0), st.floats(-60.0, -10.0), st.floats(-60.0, 60.0))  # up < −g cos γ


def enu_demand(state, components) -> np.ndarray:
    along, up, left = wind_axes(state[1], state[2])
    return components[0] * along + components[1] * up + components[2] * left


@settings(max_examples=200, deadline=None)
@given(s=moderate_states, accel=moderate_demands, limits=st.sampled_from([PAPER_LIMITS, NO_PUSH_LIMITS]))
def test_command_for_acceleration_is_the_demand_where_no_limit_binds(s, accel, limits):
    plant = paper_plant(limits)
    state = state_of(plant, s)
    accel = enu_demand(state, accel)
    reason = binds(plant, state, accel)
    event(f"binds: {reason}")
    assume(reason is None)
    event("push-over" if unconstrained_input(plant, state, accel)[1] < 0 else "pull")
    u = plant.command_for(state, plant.kinematics(state).velocity_mps, np.array(accel))
    np.testing.assert_allclose(plant.acceleration(state, u, 0.0), accel, rtol=0, atol=1e-9)
    np.testing.assert_allclose(enu_velocity_rate(plant, state, u, 0.0), accel, rtol=0, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(s=moderate_states, accel=moderate_demands, t=st.floats(0.0, 100.0))
def test_command_for_does_not_compensate_the_disturbance(s, accel, t):
    """The disturbance is not known to command_for: the known part is the demand, d(t) comes on top."""
    d = sinusoid((3.0, 4.0, 5.0), (0.3, 0.4, 0.5), (0.0, math.pi / 2, 0.0))
    plant = paper_plant(disturbance=d)
    state = state_of(plant, s)
    accel = enu_demand(state, accel)
    assume(binds(plant, state, accel) is None)
    u = plant.command_for(state, None, np.array(accel))
    np.testing.assert_allclose(plant.known_acceleration(state, u), accel, rtol=0, atol=1e-9)
    np.testing.assert_allclose(plant.acceleration(state, u, t), np.array(accel) + d(t), rtol=0, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(s=moderate_states, accel=push_over_demands)
def test_push_over_gives_negative_lift_within_the_minimum_load_factor_and_the_bank_limit(s, accel):
    plant = paper_plant()
    state = state_of(plant, s)
    accel = enu_demand(state, accel)
    reason = binds(plant, state, accel)
    event(f"binds: {reason}")
    assert unconstrained_input(plant, state, accel)[1] < 0.0  # the demand needs the lift vector pointing down
    u = plant.command_for(state, None, np.array(accel))
    thrust, lift, bank = plant.forces(state, u)
    assert lift < 0.0
    assert lift >= PAPER_LIMITS.min_load_factor * MASS * G * (1 + 1e-12)
    assert abs(bank) <= PAPER_LIMITS.max_bank_rad + 1e-12
    assert u[1] < 0.0  # vertical lift downwards
    if reason is None:  # inside the envelope the push-over is flown exactly
        np.testing.assert_allclose(plant.acceleration(state, u, 0.0), accel, rtol=0, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(s=moderate_states, accel=push_over_demands)
def test_without_a_negative_load_factor_a_push_over_gets_no_downward_lift(s, accel):
    """min_load_factor = 0, the model before paper 001: u₂ = L cos φ ≥ 0 and L ≥ 0, whatever the demand."""
    plant = paper_plant(NO_PUSH_LIMITS)
    state = state_of(plant, s)
    accel = enu_demand(state, accel)
    u = plant.command_for(state, None, np.array(accel))
    thrust, lift, bank = plant.forces(state, u)
    assert u[1] >= 0.0 and lift >= 0.0
    # |φ| ≤ φ_max as |u₃| ≤ tan φ_max · u₂: also meaningful when the lift left is zero (a pure push-over)
    assert abs(u[2]) <= math.tan(NO_PUSH_LIMITS.max_bank_rad) * u[1] * (1 + 1e-12) + 1e-9
    assert lift <= NO_PUSH_LIMITS.max_load_factor * MASS * G * (1 + 1e-12)


def test_push_over_beyond_the_envelope_saturates_at_the_minimum_load_factor():
    """Level flight east, a −10 g vertical demand: L = −3 mg exactly, wings level; v'_z = −3g − g = −4g."""
    plant = paper_plant()
    state = plant.initial_state((0, 0, 100), 200.0, 0.0, 0.0)
    u = plant.command_for(state, None, np.array([0.0, 0.0, -10 * G]))
    thrust, lift, bank = plant.forces(state, u)
    assert lift == pytest.approx(-3 * MASS * G, rel=1e-12)
    assert bank == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(plant.acceleration(state, u, 0.0), [0.0, 0.0, -4 * G], atol=1e-9)
    # the same demand without negative lift: zero lift, free fall
    no_push = paper_plant(NO_PUSH_LIMITS)
    u = no_push.command_for(state, None, np.array([0.0, 0.0, -10 * G]))
    np.testing.assert_allclose(u[1:], 0.0, atol=1e-12)
    np.testing.assert_allclose(no_push.acceleration(state, u, 0.0), [0.0, 0.0, -G], atol=1e-9)


def test_push_over_with_a_turn_inside_the_envelope_is_exact_and_a_harder_one_clamps_the_bank():
    """Level flight east (along = E, up = U, left = N): u = m (a_E, a_U + g, a_N).
    Down 2 g and 20 m/s² north: u₂ = −m g, u₃ = 20 m; L = −m √(g² + 20²) (2.27 g, inside −3 g) at
    φ = atan2(−u₃, −u₂) = −64°, and the demand is met exactly.
    Down (g + 1) and 10 m/s² north: u₂ = −m, u₃ = 10 m; |L| = 1.03 m g but φ = −84° is beyond 80°:
    the bank is clamped to −80° on the same side, the lift kept."""
    plant = paper_plant()
    state = plant.initial_state((0, 0, 100), 200.0, 0.0, 0.0)
    accel = np.array([0.0, 20.0, -2 * G])
    u = plant.command_for(state, None, accel)
    np.testing.assert_allclose(plant.acceleration(state, u, 0.0), accel, atol=1e-9)
    thrust, lift, bank = plant.forces(state, u)
    assert lift == pytest.approx(-MASS * math.hypot(G, 20.0), rel=1e-12)
    assert bank == pytest.approx(-math.atan2(20.0, G), abs=1e-12)
    u = plant.command_for(state, None, np.array([0.0, 10.0, -G - 1.0]))
    thrust, lift, bank = plant.forces(state, u)
    assert lift == pytest.approx(-MASS * math.hypot(1.0, 10.0), rel=1e-12)
    assert bank == pytest.approx(-PAPER_LIMITS.max_bank_rad, abs=1e-12)
    assert u[2] > 0.0  # the lateral force still points north, the way the demand asked
