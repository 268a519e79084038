"""Paper 000's circular formation on four Zagi-like kinematic aircraft (circular_sim): orbit
following, phase spacing and APFfCM or the standard APF, ROS-free.

The overtaking case: uav1 starts 45° behind uav2 and must end 90° ahead of it (paper 000 §2-3),
d_o = 100 m, T_tresh = 5·10³ m². The separation floor is `apffcm.separation_floor_m`:
min(d_x − 2 v_max τ_χ, T_tresh/R), derived in collision_avoidance.apffcm's docstring."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from circular_sim import (DANGER_RADIUS_M, GAINS, IDS, ORBIT, OVERTAKING_START_PHASES_RAD, SPACING, TARGET_PHASES_RAD, avoidance_params, fly,
                          make_avoidance, on_orbit_state)
from collision_avoidance.apffcm import ordering_product, separation_floor_m
from event_comm import NO_CORRECTION, NeighbourEstimate
from formation_guidance.circular_formation import CircularFormationGuidance, Orbit
from formation_guidance.path_following import orbit_command
from formation_guidance.phase_spacing import phase_angle_rad
from kinematic_zagi import COURSE_TIME_CONSTANT_S, MAX_AIRSPEED_MPS, NOMINAL_AIRSPEED_MPS, ZAGI_KINEMATIC, BroadcastCounter
from swarm_analysis import paper000

FLIGHT_S = 150.0
STEP_S = 0.05


@pytest.fixture(scope="module")
def apffcm_flight():
    return fly(OVERTAKING_START_PHASES_RAD, "apffcm", FLIGHT_S, STEP_S)


@pytest.fixture(scope="module")
def standard_flight():
    return fly(OVERTAKING_START_PHASES_RAD, "standard_apf", FLIGHT_S, STEP_S, avoidance_params("path_following"))


def radii_m(flight) -> np.ndarray:
    return np.hypot(flight.positions_m[..., 0] - ORBIT.centre_m[0], flight.positions_m[..., 1] - ORBIT.centre_m[1])


def floor_m(flight) -> float:
    return separation_floor_m(avoidance_params(), COURSE_TIME_CONSTANT_S, float(radii_m(flight).max()))


def deviations_rad(flight) -> np.ndarray:
    return np.stack([paper000.course_deviation_rad(flight.courses_rad[:, k], flight.positions_m[:, k], ORBIT.centre_m,
                                                   ORBIT.direction) for k in range(len(flight.ids))], axis=1)


def relative_phase_errors_rad(flight, sample: int) -> np.ndarray:
    """Each aircraft's phase minus uav2's, against the target's, wrapped (uav2's own is 0)."""
    phases = np.array([phase_angle_rad(p, ORBIT.centre_m, ORBIT.direction) for p in flight.positions_m[sample]])
    targets = np.array([TARGET_PHASES_RAD[a] for a in flight.ids])
    reference = flight.index("uav2")
    error = (phases - phases[reference]) - (targets - targets[reference])
    return (error + math.pi) % (2.0 * math.pi) - math.pi


def test_without_avoidance_the_overtaking_aircraft_flies_through_the_one_ahead():
    """The case needs an avoidance: phase spacing alone drives uav1 through uav2."""
    flight = fly(OVERTAKING_START_PHASES_RAD, "none", 60.0, STEP_S)
    assert flight.min_separation_m() < 2.0  # the Zagi's span is 1.4 m


def test_apffcm_overtakes_without_coming_closer_than_the_floor(apffcm_flight):
    flight = apffcm_flight
    assert flight.min_separation_m() >= floor_m(flight)
    i, j = flight.index("uav1"), flight.index("uav2")
    t_prod = np.array([ordering_product(p[i], p[j], ORBIT.centre_m, ORBIT.direction) for p in flight.positions_m])
    assert t_prod[0] < 0.0 and t_prod[-1] > 0.0
    assert np.count_nonzero(np.diff(np.sign(t_prod))) == 1, "overtaken once, not passed back"
    assert flight.avoiding[:, [i, j]].any() and not flight.avoiding[-1].any()


def test_apffcm_ends_on_the_orbit_in_the_target_order(apffcm_flight):
    """At the end every aircraft is within the orbit field's zero-order-hold offset V dt/(2 k_orbit)
    of the orbit (path_following; ≤ 0.21 m up to v_max) and within 1° of its target phase."""
    flight = apffcm_flight
    hold_offset = MAX_AIRSPEED_MPS * STEP_S / (2.0 * GAINS.orbit_gain)
    assert np.abs(radii_m(flight)[-1] - ORBIT.radius_m).max() <= hold_offset
    assert np.abs(relative_phase_errors_rad(flight, -1)).max() <= math.radians(1.0)
    for ahead, behind in zip(IDS, IDS[1:]):
        p = flight.positions_m[-1]
        assert ordering_product(p[flight.index(ahead)], p[flight.index(behind)], ORBIT.centre_m, ORBIT.direction) > 0.0


def test_the_standard_apf_turns_round_where_apffcm_does_not(apffcm_flight, standard_flight):
    """Paper 000 Fig. 1 against Fig. 5: max |χ − χ_tangent| ≥ π (a turn-around) with the standard
    APF, < π with APFfCM; and the paper's ordering of I_course and χ_sum (Table 1)."""
    assert np.abs(deviations_rad(standard_flight)).max() >= math.pi
    assert np.abs(deviations_rad(apffcm_flight)).max() < math.pi
    i, j = apffcm_flight.index("uav1"), apffcm_flight.index("uav2")
    totals = {}
    for name, flight in (("apffcm", apffcm_flight), ("standard_apf", standard_flight)):
        deviation = deviations_rad(flight)
        error = radii_m(flight) - ORBIT.radius_m
        window = paper000.manoeuvre_window(flight.times_s, flight.avoiding[:, i] | flight.avoiding[:, j], error[:, [i, j]],
                                           deviation[:, [i, j]], 1.0, math.radians(5.0))
        k = slice(window[0], window[1] + 1)
        totals[name] = (paper000.integral_course(flight.times_s[k], deviation[k, i], deviation[k, j]),
                        paper000.chi_sum(deviation[k, i], deviation[k, j]))
    assert totals["apffcm"][0] < totals["standard_apf"][0]
    assert totals["apffcm"][1] < totals["standard_apf"][1]


MIN_GAP_RAD = 2.0 * math.asin(DANGER_RADIUS_M / (2.0 * ORBIT.radius_m))
"""The central angle whose chord is d_o: neighbours on the orbit this far apart start outside each
other's danger zone (and the others, two gaps apart either way round, further)."""


@st.composite
def placements(draw) -> dict[str, float]:
    """Four aircraft on the orbit in any order, consecutive ones at least MIN_GAP_RAD apart."""
    order = draw(st.permutations(IDS))
    weights = [draw(st.floats(0.0, 1.0)) + 1e-3 for _ in IDS]
    slack = 2.0 * math.pi - len(IDS) * MIN_GAP_RAD
    phase = draw(st.floats(-math.pi, math.pi))
    out = {}
    for aircraft, weight in zip(order, weights):
        out[aircraft] = phase
        phase += MIN_GAP_RAD + slack * weight / sum(weights)
    return out


@settings(max_examples=8, deadline=None)
@given(placements())
def test_apffcm_keeps_every_pair_above_the_floor_from_any_placement_on_the_orbit(start_phases):
    """Four aircraft anywhere on the orbit, in any order, each pair outside the other's danger
    zone at the start, all in the same target formation: they re-order with APFfCM and no pair
    comes closer than the floor. 100 s covers the encounters (the phase errors close at
    ≥ 0.053/s)."""
    flight = fly(start_phases, "apffcm", 100.0, STEP_S)
    assert flight.min_separation_m() >= floor_m(flight)


def test_alone_on_the_orbit_the_command_is_the_orbit_field_with_the_plant_lead():
    """No neighbour: v_VF = v_0 and χ_c is the orbit field, led by τ_χ·χ̇_ff = −τ_χ s V/ρ by the
    kinematic plant's command_for; h_c is the orbit's altitude."""
    guidance = CircularFormationGuidance(ZAGI_KINEMATIC, "uav1", ORBIT, TARGET_PHASES_RAD, SPACING, GAINS,
                                         make_avoidance("apffcm", avoidance_params()))
    state = on_orbit_state(0.3, radial_offset_m=12.0)
    broadcast = BroadcastCounter()
    command = guidance.command(0.0, state, [], broadcast)
    field = orbit_command(state[:3], ORBIT.centre_m, ORBIT.radius_m, ORBIT.direction, ORBIT.altitude_m, NOMINAL_AIRSPEED_MPS,
                          GAINS)
    lead = COURSE_TIME_CONSTANT_S * (-ORBIT.direction) * NOMINAL_AIRSPEED_MPS / ORBIT.radius_m
    assert broadcast.calls == 1
    assert command[0] == pytest.approx(field.course_rad + lead, abs=1e-12)
    assert command[1] == pytest.approx(NOMINAL_AIRSPEED_MPS) and command[2] == pytest.approx(ORBIT.altitude_m)
    assert guidance.diagnostics()["avoiding"] is False


def test_a_neighbour_outside_the_formation_is_named():
    guidance = CircularFormationGuidance(ZAGI_KINEMATIC, "uav1", ORBIT, TARGET_PHASES_RAD, SPACING)
    stranger = NeighbourEstimate("uav7", np.zeros(3), np.zeros(3), 0.0, NO_CORRECTION)
    with pytest.raises(ValueError, match="neighbour 'uav7'"):
        guidance.command(0.0, on_orbit_state(0.0), [stranger], BroadcastCounter())


@pytest.mark.parametrize("build, message", [
    (lambda: Orbit((0.0, 0.0, 0.0), 150.0, 0), "direction = 0"),
    (lambda: Orbit((0.0, 0.0, 0.0), -1.0, 1), "radius_m = -1.0"),
    (lambda: CircularFormationGuidance(ZAGI_KINEMATIC, "uav9", ORBIT, TARGET_PHASES_RAD, SPACING), "aircraft_id = 'uav9'"),
    (lambda: CircularFormationGuidance(ZAGI_KINEMATIC, "uav1", Orbit((0.0, 0.0, 0.0), 100.0, 1), TARGET_PHASES_RAD, SPACING),
     "spacing.radius_m = 150.0"),
])
def test_bad_input_is_named(build, message):
    with pytest.raises(ValueError, match=message):
        build()
