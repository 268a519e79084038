"""Paper 000's APFfCM and the standard rotational APF (collision_avoidance.apffcm) against the
paper's expanded Sub-algorithms 2 and 4, its Condition 1, its speed rules and the separation
argument of the module docstring."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from collision_avoidance.apffcm import (OVERTAKEN, OVERTAKING, Apffcm, CircularAvoidanceParams, Intruder, StandardApf,
                                        dominance_distance_m, dominance_ratio, ordering_product, rotated_quarter,
                                        separation_floor_m, triple_product)

V_MIN, V_MAX = 10.0, 17.0
PARAMS = CircularAvoidanceParams(repulsion_gain_m4ps=5.0e6, min_airspeed_mps=V_MIN, max_airspeed_mps=V_MAX, path_weight=0.5)
CENTRE = np.array([20.0, -30.0, 100.0])
RADIUS = 150.0
CLOCKWISE, COUNTER_CLOCKWISE = -1, 1
angle = st.floats(-math.pi, math.pi)


def on_orbit(polar_rad: float, radius_m: float = RADIUS) -> np.ndarray:
    return CENTRE + radius_m * np.array([math.cos(polar_rad), math.sin(polar_rad), 0.0])


def tangent_course(polar_rad: float, direction: int) -> float:
    return math.atan2(-direction * math.sin(polar_rad), direction * math.cos(polar_rad))


def firas_k(d: float, params: CircularAvoidanceParams = PARAMS) -> float:
    """K = k_r (1/d − 1/d_o)/d³ of paper 000's proof and Sub-algorithms 2 and 4."""
    return params.repulsion_gain_m4ps * (1.0 / d - 1.0 / params.danger_radius_m) / d**3


# ----------------------------------------------------------------------------- T_prod and rotation

@given(angle, st.floats(0.01, math.pi - 0.01), st.sampled_from([CLOCKWISE, COUNTER_CLOCKWISE]),
       st.floats(50.0, 300.0), st.floats(50.0, 300.0))
def test_ordering_product_is_positive_when_i_is_ahead(polar, lead, direction, r_i, r_next):
    """T_prod = |d_i||d_{i+1}| sin(θ_{i+1} − θ_i) (polar angles counter-clockwise): i ahead by the
    central angle `lead` in the direction of motion gives −s·T_prod = r_i r_{i+1} sin(lead) > 0."""
    i = on_orbit(polar, r_i)
    behind = on_orbit(polar - direction * lead, r_next)
    t_prod = triple_product(i - CENTRE, behind - CENTRE)
    assert t_prod == pytest.approx(r_i * r_next * math.sin(-direction * lead), rel=1e-9, abs=1e-9)
    assert ordering_product(i, behind, CENTRE, direction) == pytest.approx(r_i * r_next * math.sin(lead), rel=1e-9, abs=1e-9)
    assert ordering_product(behind, i, CENTRE, direction) < 0.0


def test_the_papers_clockwise_rule_is_the_plain_triple_product():
    """Paper 000 (clockwise): T_prod > 0 ⟺ i ahead of i+1."""
    i, behind = on_orbit(0.0), on_orbit(0.3)  # clockwise motion: larger polar angle is behind
    assert triple_product(i - CENTRE, behind - CENTRE) > 0.0
    assert ordering_product(i, behind, CENTRE, CLOCKWISE) == triple_product(i - CENTRE, behind - CENTRE)


def test_rotated_quarter():
    np.testing.assert_allclose(rotated_quarter((1.0, 0.0), 1), [0.0, 1.0])
    np.testing.assert_allclose(rotated_quarter((1.0, 0.0), -1), [0.0, -1.0])


# ----------------------------------------------------------------------------- sub-algorithms

pair_geometry = st.tuples(angle, st.floats(0.02, 0.3), st.floats(-20.0, 20.0), angle, angle, st.floats(V_MIN, V_MAX))


@settings(max_examples=100, deadline=None)
@given(pair_geometry)
def test_sub_algorithm_2_expanded_for_the_overtaking_aircraft(geometry):
    """Clockwise formation: v_E = η v sin χ_c − K (p_i^N − p_{i+1}^N), v_N = η v cos χ_c + K (p_i^E − p_{i+1}^E),
    χ = atan2(v_E, v_N), written out as the paper prints it (the path velocity with v = v_VF)."""
    polar, gap, offset, course_i, _, speed = geometry
    i = on_orbit(polar + gap, RADIUS + offset)  # behind: clockwise motion runs to smaller polar angles
    ahead = on_orbit(polar)
    d = math.hypot(*(i - ahead)[:2])
    assume(d < PARAMS.danger_radius_m)
    out = Apffcm(PARAMS).adjust(i, CENTRE, CLOCKWISE, course_i, speed, [Intruder("uav2", ahead, required_ahead=True)])
    k = firas_k(d)
    v_e = PARAMS.path_weight * speed * math.sin(course_i) - k * (i[1] - ahead[1])
    v_n = PARAMS.path_weight * speed * math.cos(course_i) + k * (i[0] - ahead[0])
    assert out.active and out.pairs[0].role == OVERTAKING
    assert out.course_rad == pytest.approx(math.atan2(v_e, v_n), abs=1e-9)
    np.testing.assert_allclose(out.field_mps, [v_e, v_n], rtol=1e-9, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(pair_geometry)
def test_sub_algorithm_4_expanded_for_the_overtaken_aircraft(geometry):
    """v_E = η v sin χ_c + K (p_{i+1}^E − p_i^E), v_N = η v cos χ_c + K (p_{i+1}^N − p_i^N): plain repulsion."""
    polar, gap, offset, _, course_next, speed = geometry
    behind = on_orbit(polar + gap, RADIUS + offset)
    me = on_orbit(polar)
    d = math.hypot(*(me - behind)[:2])
    assume(d < PARAMS.danger_radius_m)
    out = Apffcm(PARAMS).adjust(me, CENTRE, CLOCKWISE, course_next, speed, [Intruder("uav1", behind, required_ahead=False)])
    k = firas_k(d)
    v_e = PARAMS.path_weight * speed * math.sin(course_next) + k * (me[0] - behind[0])
    v_n = PARAMS.path_weight * speed * math.cos(course_next) + k * (me[1] - behind[1])
    assert out.active and out.pairs[0].role == OVERTAKEN
    assert out.course_rad == pytest.approx(math.atan2(v_e, v_n), abs=1e-9)


@pytest.mark.parametrize("direction", [CLOCKWISE, COUNTER_CLOCKWISE])
def test_the_overtaking_aircraft_turns_inside_the_orbit_and_the_overtaken_one_keeps_its_course(direction):
    """Paper 000 §2: i, directly behind, evades round the inner side; i+1 is pushed along its path."""
    polar = 0.7
    ahead, behind = on_orbit(polar), on_orbit(polar - direction * 0.25)
    course_behind, course_ahead = tangent_course(polar - direction * 0.25, direction), tangent_course(polar, direction)
    overtaking = Apffcm(PARAMS).adjust(behind, CENTRE, direction, course_behind, 13.5, [Intruder("b", ahead, True)])
    overtaken = Apffcm(PARAMS).adjust(ahead, CENTRE, direction, course_ahead, 13.5, [Intruder("a", behind, False)])
    inward = (CENTRE - behind)[:2]
    heading = np.array([math.sin(overtaking.course_rad), math.cos(overtaking.course_rad)])
    assert float(np.dot(heading, inward)) > 0.0
    # i+1's field adds its path velocity and the repulsion along the chord from i, which is half the
    # central angle (0.125 rad) off its tangent: its course lies between the two.
    assert abs(math.remainder(overtaken.course_rad - course_ahead, 2.0 * math.pi)) <= 0.125 + 1e-12


def test_condition_1_and_condition_2():
    """Outside d_o, or inside with T_prod ≥ T_tresh: the path command passes unchanged."""
    avoid = Apffcm(PARAMS)
    me = on_orbit(0.0)
    far = on_orbit(0.0 + 2.0 * math.asin(0.5 * 101.0 / RADIUS))
    out = avoid.adjust(me, CENTRE, CLOCKWISE, 0.3, 12.0, [Intruder("x", far, True)])
    assert not out.active and (out.course_rad, out.airspeed_mps) == (0.3, 12.0)
    # i ahead of i+1 (clockwise: i at a smaller polar angle) with T_prod just above T_tresh, well inside d_o.
    lead = math.asin(PARAMS.overtake_threshold_m2 / RADIUS**2) + 1e-3
    behind = on_orbit(lead)
    out = avoid.adjust(me, CENTRE, CLOCKWISE, 0.3, 12.0, [Intruder("y", behind, True)])
    assert out.pairs[0].distance_m < PARAMS.danger_radius_m and out.pairs[0].ordering_product_m2 >= PARAMS.overtake_threshold_m2
    assert not out.active and (out.course_rad, out.airspeed_mps) == (0.3, 12.0)
    # Just below T_tresh: active.
    behind = on_orbit(lead - 2e-3)
    assert avoid.adjust(me, CENTRE, CLOCKWISE, 0.3, 12.0, [Intruder("y", behind, True)]).active


def test_the_standard_apf_rotates_both_and_ignores_t_prod():
    standard = StandardApf(PARAMS)
    me, other = on_orbit(0.0), on_orbit(0.2)
    course = tangent_course(0.0, CLOCKWISE)
    out = standard.adjust(me, CENTRE, CLOCKWISE, course, 13.0, [Intruder("x", other, False)])
    d = math.hypot(*(me - other)[:2])
    k = firas_k(d)
    push = k * (me - other)[:2]
    expected = PARAMS.path_weight * 13.0 * np.array([math.sin(course), math.cos(course)]) + rotated_quarter(push, 1)
    np.testing.assert_allclose(out.field_mps, expected, rtol=1e-9)
    # Ahead by far more than T_tresh and still within d_o: APFfCM lets go, the standard APF does not.
    ahead_far = on_orbit(-0.5)
    assert math.hypot(*(me - ahead_far)[:2]) < PARAMS.danger_radius_m
    assert standard.adjust(ahead_far, CENTRE, CLOCKWISE, course, 13.0, [Intruder("x", me, True)]).active
    assert not Apffcm(PARAMS).adjust(ahead_far, CENTRE, CLOCKWISE, course, 13.0, [Intruder("x", me, True)]).active


# ----------------------------------------------------------------------------- speed rules

def rule(name: str) -> CircularAvoidanceParams:
    return CircularAvoidanceParams(PARAMS.repulsion_gain_m4ps, PARAMS.path_weight, V_MIN, V_MAX, speed_rule=name)


def test_speed_rule_6_switches_to_the_limits_under_condition_1():
    me, behind, ahead = on_orbit(0.0), on_orbit(0.2), on_orbit(-0.2)
    switched = Apffcm(rule("switched"))
    assert switched.adjust(behind, CENTRE, CLOCKWISE, 0.0, 12.0, [Intruder("a", me, True)]).airspeed_mps == V_MAX
    assert switched.adjust(me, CENTRE, CLOCKWISE, 0.0, 12.0, [Intruder("b", behind, False)]).airspeed_mps == V_MIN
    both = switched.adjust(me, CENTRE, CLOCKWISE, 0.0, 12.0, [Intruder("b", behind, False), Intruder("c", ahead, True)])
    assert both.active and both.airspeed_mps == 12.0, "overtaking and overtaken at once: keep v_VF"


@settings(max_examples=60, deadline=None)
@given(pair_geometry)
def test_speed_rule_5_flies_the_field_modulus_within_the_limits(geometry):
    polar, gap, offset, course, _, speed = geometry
    me, behind = on_orbit(polar), on_orbit(polar + gap, RADIUS + offset)
    assume(math.hypot(*(me - behind)[:2]) < PARAMS.danger_radius_m)
    out = Apffcm(rule("field_modulus")).adjust(me, CENTRE, CLOCKWISE, course, speed, [Intruder("a", behind, False)])
    assert out.airspeed_mps == pytest.approx(min(max(float(np.hypot(*out.field_mps)), V_MIN), V_MAX))
    path_only = Apffcm(rule("path_following")).adjust(me, CENTRE, CLOCKWISE, course, speed, [Intruder("a", behind, False)])
    assert path_only.airspeed_mps == speed and path_only.course_rad == pytest.approx(out.course_rad)


# ----------------------------------------------------------------------------- the separation argument

def test_dominance_distance_solves_its_equation():
    x = dominance_ratio(PARAMS)
    assert V_MIN * (x - 1.0) ** 2 == pytest.approx(V_MAX * (x + 1.0)) and x > 1.0
    d = dominance_distance_m(PARAMS)
    assert firas_k(d) * d == pytest.approx(x * PARAMS.path_weight * V_MAX)
    assert separation_floor_m(PARAMS, 1.0, 200.0) == pytest.approx(min(d - 2.0 * V_MAX, PARAMS.overtake_threshold_m2 / 200.0))


@settings(max_examples=300, deadline=None)
@given(st.floats(0.5, 0.999), angle, st.floats(-math.pi, math.pi), angle, angle,
       st.floats(V_MIN, V_MAX), st.floats(V_MIN, V_MAX), st.floats(V_MIN, V_MAX), st.floats(V_MIN, V_MAX))
def test_inside_the_dominance_distance_a_pair_flying_its_commands_separates(fraction, bearing, polar, course_i, course_next,
                                                                          v_vf_i, v_vf_next, v_i, v_next):
    """On paper 000's model (1) (course = command), any geometry, path courses and speeds in
    [v_min, v_max]: a pair in Condition 1 closer than d_x has ḋ > 0."""
    d = fraction * dominance_distance_m(PARAMS)
    me = on_orbit(polar)
    other = me + d * np.array([math.cos(bearing), math.sin(bearing), 0.0])
    i = Apffcm(PARAMS).adjust(me, CENTRE, CLOCKWISE, course_i, v_vf_i, [Intruder("n", other, True)])
    nxt = Apffcm(PARAMS).adjust(other, CENTRE, CLOCKWISE, course_next, v_vf_next, [Intruder("i", me, False)])
    assume(i.active and nxt.active)
    velocity_i = v_i * np.array([math.sin(i.course_rad), math.cos(i.course_rad)])
    velocity_next = v_next * np.array([math.sin(nxt.course_rad), math.cos(nxt.course_rad)])
    g = (me - other)[:2] / d
    assert float(np.dot(g, velocity_i - velocity_next)) > 0.0


@pytest.mark.parametrize("kwargs, message", [
    ({"repulsion_gain_m4ps": 0.0}, "repulsion_gain_m4ps = 0.0"),
    ({"max_airspeed_mps": 9.0}, "max_airspeed_mps = 9.0"),
    ({"danger_radius_m": -1.0}, "danger_radius_m = -1.0"),
    ({"overtake_threshold_m2": 0.0}, "overtake_threshold_m2 = 0.0"),
    ({"path_weight": math.inf}, "path_weight = inf"),
    ({"speed_rule": "fast"}, "speed_rule = 'fast'"),
])
def test_bad_parameters_are_named(kwargs, message):
    base = {"repulsion_gain_m4ps": 1e6, "path_weight": 0.5, "min_airspeed_mps": V_MIN, "max_airspeed_mps": V_MAX}
    with pytest.raises(ValueError, match=message):
        CircularAvoidanceParams(**{**base, **kwargs})
