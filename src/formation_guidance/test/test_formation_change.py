"""The staged formation-change reference of paper 001 §4 (`FormationChangeReference`) against its
closed form: p_d(t) = p₀ + v t + o(t), o(t) = o_s + (o(t_s) − o_s) e^{−(t − t_s)/τ} on stage s
(o = o_0 on the first stage), continuous at every switch, with velocity and acceleration its
exact derivatives; and the paper's references p_d1..p_d4 with τ = 1 s."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_guidance import FormationChangeReference

SETTINGS = settings(max_examples=80, deadline=None)

coordinates = st.floats(-300.0, 300.0)
points = st.tuples(coordinates, coordinates, coordinates)
velocities = st.tuples(st.floats(-250.0, 250.0), st.floats(-50.0, 50.0), st.floats(-20.0, 20.0))


@st.composite
def staged_references(draw, min_stages=1, max_stages=5):
    """A random reference: 1-5 stages 0.3-20 s apart, offsets within ±300 m, τ in [0.3, 10] s."""
    count = draw(st.integers(min_stages, max_stages))
    gaps = draw(st.lists(st.floats(0.3, 20.0), min_size=count - 1, max_size=count - 1))
    times = tuple(float(t) for t in np.concatenate(([0.0], np.cumsum(gaps))))
    offsets = tuple(draw(st.lists(points, min_size=count, max_size=count)))
    return FormationChangeReference(draw(points), draw(velocities), times, offsets, draw(st.floats(0.3, 10.0)))


def expected_offset(ref: FormationChangeReference, t: float) -> np.ndarray:
    """o(t) written out stage by stage: hold o_0, then relax towards each o_s from where o was at t_s."""
    times, offsets, tau = ref.stage_times_s, [np.asarray(o, float) for o in ref.offsets_m], ref.time_constant_s
    o = offsets[0]
    for s in range(1, len(times)):
        if t < times[s]:
            break
        end = times[s + 1] if s + 1 < len(times) else math.inf
        o_at_switch = o
        o = offsets[s] + (o_at_switch - offsets[s]) * math.exp(-(min(t, end) - times[s]) / tau)
    return o


def expected_position(ref: FormationChangeReference, t: float) -> np.ndarray:
    return np.asarray(ref.start_m, float) + np.asarray(ref.velocity_mps, float) * t + expected_offset(ref, t)


def scale_of(ref: FormationChangeReference) -> float:
    """A length for tolerances: the largest coordinate the reference deals with (m)."""
    return 1.0 + max(np.abs(ref.offsets_m).max(), np.abs(ref.start_m).max(),
                     np.abs(ref.velocity_mps).max() * ref.stage_times_s[-1])


# ============================================================================ continuity at the switches

@SETTINGS
@given(ref=staged_references(min_stages=2))
def test_position_is_continuous_at_every_stage_switch(ref):
    for s, t_s in enumerate(ref.stage_times_s[1:], start=1):
        before, at = ref.sample(np.nextafter(t_s, -math.inf)), ref.sample(t_s)
        # One ulp of time moves p₀ + v t by |v|·ulp; the offset itself must not step at all.
        tolerance = 1e-9 * scale_of(ref)
        np.testing.assert_allclose(at.position_m, before.position_m, rtol=0, atol=tolerance)
        # ... and on both sides it is the closed form, so this is not continuity of a wrong curve.
        np.testing.assert_allclose(at.position_m, expected_position(ref, t_s), rtol=0, atol=tolerance)


@SETTINGS
@given(ref=staged_references(min_stages=2))
def test_velocity_steps_at_each_switch_by_the_new_transitions_initial_rate(ref):
    """o' jumps from (o_{s−1} − o(t_s))/τ (0 on the first stage) to (o_s − o(t_s))/τ: by (o_s − o_{s−1})/τ."""
    tau = ref.time_constant_s
    for s, t_s in enumerate(ref.stage_times_s[1:], start=1):
        before, at = ref.sample(np.nextafter(t_s, -math.inf)), ref.sample(t_s)
        o_switch = expected_offset(ref, t_s)
        v = np.asarray(ref.velocity_mps, float)
        rate_before = np.zeros(3) if s == 1 else (np.asarray(ref.offsets_m[s - 1], float) - o_switch) / tau
        tolerance = 1e-9 * scale_of(ref) / tau
        np.testing.assert_allclose(before.velocity_mps, v + rate_before, rtol=0, atol=tolerance)
        np.testing.assert_allclose(at.velocity_mps, v + (np.asarray(ref.offsets_m[s], float) - o_switch) / tau,
                                   rtol=0, atol=tolerance)


# ============================================================================ derivatives

@SETTINGS
@given(ref=staged_references(), where=st.floats(0.05, 0.95), stage_index=st.integers(0, 4))
def test_velocity_and_acceleration_are_the_derivatives_of_position_away_from_the_switches(ref, where, stage_index):
    times = ref.stage_times_s
    s = stage_index % len(times)
    end = times[s + 1] if s + 1 < len(times) else times[s] + 20.0
    t = times[s] + where * (end - times[s])
    h = 1e-4  # s; where ∈ [0.05, 0.95] of a stage ≥ 0.3 s keeps t ± h inside it
    minus, here, plus = ref.sample(t - h), ref.sample(t), ref.sample(t + h)
    # Central differences: truncation h² |o'''|/6 ≤ h² · 600 m/τ³ / 6, rounding ~ 1e-16 · scale / h.
    scale, tau = scale_of(ref), ref.time_constant_s
    velocity_tolerance = h**2 * 600.0 / tau**3 + 1e-14 * scale / h
    np.testing.assert_allclose(here.velocity_mps, (plus.position_m - minus.position_m) / (2 * h),
                               rtol=0, atol=velocity_tolerance)
    accel_tolerance = h**2 * 600.0 / tau**4 + 1e-14 * (scale / tau) / h
    np.testing.assert_allclose(here.acceleration_mps2, (plus.velocity_mps - minus.velocity_mps) / (2 * h),
                               rtol=0, atol=accel_tolerance)


@SETTINGS
@given(ref=staged_references(min_stages=2), where=st.floats(0.0, 0.999), stage_index=st.integers(1, 4))
def test_offset_obeys_the_first_order_relaxation_towards_the_stage_offset(ref, where, stage_index):
    """On stage s ≥ 1: o' = (o_s − o)/τ and o'' = −o'/τ (the ODE whose solution is the closed form)."""
    times = ref.stage_times_s
    s = 1 + (stage_index - 1) % (len(times) - 1)
    end = times[s + 1] if s + 1 < len(times) else times[s] + 30.0
    t = times[s] + where * (end - times[s])
    sample = ref.sample(t)
    v, tau = np.asarray(ref.velocity_mps, float), ref.time_constant_s
    offset = sample.position_m - np.asarray(ref.start_m, float) - v * t
    rate = sample.velocity_mps - v
    tolerance = 1e-9 * scale_of(ref) / tau
    np.testing.assert_allclose(rate, (np.asarray(ref.offsets_m[s], float) - offset) / tau, rtol=0, atol=tolerance)
    np.testing.assert_allclose(sample.acceleration_mps2, -rate / tau, rtol=0, atol=tolerance / tau)


@SETTINGS
@given(ref=staged_references(), t=st.floats(0.0, 1.0))
def test_first_stage_holds_the_first_offset_at_the_formation_velocity(ref, t):
    t = t * (ref.stage_times_s[1] if len(ref.stage_times_s) > 1 else 50.0)
    if len(ref.stage_times_s) > 1 and t >= ref.stage_times_s[1]:
        t = np.nextafter(ref.stage_times_s[1], 0.0)
    sample = ref.sample(t)
    np.testing.assert_array_equal(sample.velocity_mps, np.asarray(ref.velocity_mps, float))
    np.testing.assert_array_equal(sample.acceleration_mps2, np.zeros(3))
    np.testing.assert_allclose(sample.position_m, np.add(ref.start_m, ref.offsets_m[0]) + np.multiply(ref.velocity_mps, t),
                               rtol=0, atol=1e-12 * scale_of(ref))


# ============================================================================ the closed form at chosen times

HAND = FormationChangeReference(start_m=(100.0, -20.0, 300.0), velocity_mps=(30.0, 0.0, 0.0),
                                stage_times_s=(0.0, 5.0, 12.0),
                                offsets_m=((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (10.0, 20.0, -5.0)), time_constant_s=2.0)


@pytest.mark.parametrize("t", [0.0, 3.0, 4.999, 5.0, 5.5, 7.0, 11.9, 12.0, 13.0, 15.0, 40.0, 100.0])
def test_hand_built_reference_at_chosen_times(t):
    """Stage 1 (5-12 s) starts from o(5) = 0; stage 2 from o(12) = (10 − 10 e^{−3.5}, 0, 0)."""
    centre = np.array([100.0 + 30.0 * t, -20.0, 300.0])
    o12 = np.array([10.0 - 10.0 * math.exp(-3.5), 0.0, 0.0])
    if t < 5.0:
        offset, rate, accel = np.zeros(3), np.zeros(3), np.zeros(3)
    elif t < 12.0:
        decay = math.exp(-(t - 5.0) / 2.0)
        offset = np.array([10.0 - 10.0 * decay, 0.0, 0.0])
        rate = np.array([5.0 * decay, 0.0, 0.0])
        accel = np.array([-2.5 * decay, 0.0, 0.0])
    else:
        target = np.array([10.0, 20.0, -5.0])
        gap = (o12 - target) * math.exp(-(t - 12.0) / 2.0)
        offset, rate, accel = target + gap, -gap / 2.0, gap / 4.0
    sample = HAND.sample(t)
    np.testing.assert_allclose(sample.position_m, centre + offset, rtol=1e-13, atol=1e-11)
    np.testing.assert_allclose(sample.velocity_mps, np.array([30.0, 0.0, 0.0]) + rate, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(sample.acceleration_mps2, accel, rtol=1e-13, atol=1e-12)


def test_long_after_the_last_switch_the_slot_sits_on_its_last_offset():
    sample = HAND.sample(12.0 + 80.0)  # 40 τ: e^{−40} of the gap left
    np.testing.assert_allclose(sample.position_m - np.array([100.0 + 30.0 * 92.0, -20.0, 300.0]), [10.0, 20.0, -5.0],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(sample.velocity_mps, [30.0, 0.0, 0.0], rtol=0, atol=1e-15)


# ============================================================================ paper 001 §4, τ = 1 s

PAPER_OFFSETS = {  # (x, y, z) per stage: line abreast, 100 m square in y-z, 20 m square
    "uav1": ((0.0, 150.0, 0.0), (0.0, 50.0, -50.0), (0.0, 10.0, -10.0)),
    "uav2": ((0.0, 50.0, 0.0), (0.0, 50.0, 50.0), (0.0, 10.0, 10.0)),
    "uav3": ((0.0, -50.0, 0.0), (0.0, -50.0, 50.0), (0.0, -10.0, 10.0)),
    "uav4": ((0.0, -150.0, 0.0), (0.0, -50.0, -50.0), (0.0, -10.0, -10.0)),
}


def paper_reference(aircraft: str) -> FormationChangeReference:
    return FormationChangeReference((0.0, 0.0, 0.0), (200.0, 0.0, 0.0), (0.0, 10.0, 40.0), PAPER_OFFSETS[aircraft], 1.0)


@pytest.mark.parametrize("t", [0.0, 5.0, 9.99, 10.0, 10.5, 11.0, 13.0, 25.0, 39.99, 40.0, 40.5, 42.0, 60.0])
def test_paper_p_d1_with_unit_time_constant(t):
    """p_d1: x = 200 t; y = 150, z = 0 before 10 s; y = 50 + 100 e^{−(t−10)}, z = −50 + 50 e^{−(t−10)} on
    10-40 s; then from (y, z)(40) = (50 + 100 e^{−30}, −50 + 50 e^{−30}) towards (10, −10)."""
    if t < 10.0:
        y, z, vy, vz = 150.0, 0.0, 0.0, 0.0
    elif t < 40.0:
        e = math.exp(-(t - 10.0))
        y, z, vy, vz = 50.0 + 100.0 * e, -50.0 + 50.0 * e, -100.0 * e, -50.0 * e
    else:
        e, e30 = math.exp(-(t - 40.0)), math.exp(-30.0)
        y, z = 10.0 + (40.0 + 100.0 * e30) * e, -10.0 + (-40.0 + 50.0 * e30) * e
        vy, vz = -(40.0 + 100.0 * e30) * e, -(-40.0 + 50.0 * e30) * e
    sample = paper_reference("uav1").sample(t)
    np.testing.assert_allclose(sample.position_m, [200.0 * t, y, z], rtol=1e-14, atol=1e-11)
    np.testing.assert_allclose(sample.velocity_mps, [200.0, vy, vz], rtol=1e-14, atol=1e-11)
    np.testing.assert_allclose(sample.acceleration_mps2, [0.0, -vy, -vz], rtol=1e-14, atol=1e-11)  # o'' = −o'/τ, τ = 1


@pytest.mark.parametrize("aircraft, second, third", [
    # (y, z) on 10-40 s and from 40 s as the paper writes them (e^{−30} ≈ 1e-13 m dropped)
    ("uav1", lambda e: (50 + 100 * e, -50 + 50 * e), lambda e: (10 + 40 * e, -10 - 40 * e)),
    ("uav2", lambda e: (50.0, 50 - 50 * e), lambda e: (10 + 40 * e, 10 + 40 * e)),
    ("uav3", lambda e: (-50.0, 50 - 50 * e), lambda e: (-10 - 40 * e, 10 + 40 * e)),
    ("uav4", lambda e: (-50 - 100 * e, -50 + 50 * e), lambda e: (-10 - 40 * e, -10 - 40 * e)),
])
def test_paper_references_of_all_four_aircraft(aircraft, second, third):
    ref = paper_reference(aircraft)
    y0 = PAPER_OFFSETS[aircraft][0][1]
    for t in np.linspace(0.0, 70.0, 701):
        if t < 10.0:
            yz = (y0, 0.0)
        elif t < 40.0:
            yz = second(math.exp(-(t - 10.0)))
        else:
            yz = third(math.exp(-(t - 40.0)))
        np.testing.assert_allclose(ref.sample(t).position_m, [200.0 * t, *yz], rtol=0, atol=1e-9)


def test_paper_slots_settle_on_each_stages_square():
    """The final 20 m square: after 30 τ past 40 s the slots are at (±10, ±10) to within 1e-11 m."""
    corners = {a: np.array(ref[2][1:]) for a, ref in PAPER_OFFSETS.items()}
    for aircraft, corner in corners.items():
        np.testing.assert_allclose(paper_reference(aircraft).sample(70.0).position_m[1:], corner, rtol=0, atol=1e-11)
    # the second stage reaches the 100 m square (to within 100 e^{−30} m) before it is left at 40 s
    np.testing.assert_allclose(paper_reference("uav1").sample(np.nextafter(40.0, 0.0)).position_m[1:], [50.0, -50.0],
                               rtol=0, atol=1e-11)


# ============================================================================ invalid arguments

@pytest.mark.parametrize("times, offsets", [
    ((0.0, 10.0), ((0, 0, 0),)),                      # one offset short
    ((0.0,), ((0, 0, 0), (1, 1, 1))),                 # one offset too many
    ((), ()),                                         # no stage at all
    ((1.0, 10.0), ((0, 0, 0), (1, 1, 1))),            # does not start at 0
    ((0.0, 10.0, 10.0), ((0, 0, 0),) * 3),            # not strictly increasing
    ((0.0, 10.0, 5.0), ((0, 0, 0),) * 3),             # decreasing
])
def test_bad_stage_times_raise_naming_the_field(times, offsets):
    with pytest.raises(ValueError, match="stage_times_s"):
        FormationChangeReference((0, 0, 0), (10.0, 0, 0), times, offsets, 1.0)


@pytest.mark.parametrize("tau", [0.0, -1.0, float("nan")])
def test_bad_time_constant_raises_naming_the_field(tau):
    with pytest.raises(ValueError, match="time_constant_s"):
        FormationChangeReference((0, 0, 0), (10.0, 0, 0), (0.0, 10.0), ((0, 0, 0), (1, 1, 1)), tau)


def test_a_valid_reference_is_accepted():
    """The invalid cases above differ from this one only in the field they name."""
    ref = FormationChangeReference((0, 0, 0), (10.0, 0, 0), (0.0, 10.0), ((0, 0, 0), (1, 1, 1)), 1.0)
    np.testing.assert_allclose(ref.sample(10.0).velocity_mps, [11.0, 1.0, 1.0])
