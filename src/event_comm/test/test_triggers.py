"""Static and dynamic event triggers (paper 001 eq. 25-27, Remark 2) against closed forms."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from event_comm import (BroadcastGate, ConstantVelocity, DynamicTrigger, EventCondition, StaticTrigger, TriggerFunction, ZeroOrderHold,
                        measurement_errors)

DT = 0.02
UNIT = TriggerFunction(position_weight=1.0, velocity_weight=0.0)


def drift_run(trigger, speed_error_mps=1.0, steps=500):
    """The aircraft flies at 1 m/s more than its receivers' zero-order hold assumes is zero:
    the estimation error grows as speed_error·(t − t_k) and resets at each event."""
    gate = BroadcastGate("uav1", trigger)
    times = []
    for k in range(steps):
        t = k * DT
        position = np.array([speed_error_mps * t, 0.0, 0.0])
        if gate.maybe_broadcast(t, position, np.zeros(3)) is not None:
            times.append(t)
    return times, gate


def test_trigger_function_closed_form():
    f = TriggerFunction(position_weight=2.0, velocity_weight=0.5)
    assert f(np.array([1.0, 2.0, 2.0]), np.array([0.0, 3.0, 4.0])) == pytest.approx(2.0 * 9 + 0.5 * 25)
    with pytest.raises(ValueError, match="position_weight"):
        TriggerFunction(-1.0, 0.0)


def test_measurement_errors_are_state_minus_receivers_estimate():
    from event_comm import BroadcastReport

    sent = BroadcastReport("uav1", 1, 1.0, np.array([10.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0]))
    e_p, e_v = measurement_errors(ConstantVelocity(), 3.0, np.array([15.0, 1.0, 0.0]), np.array([2.0, 1.0, 0.0]), sent)
    np.testing.assert_allclose(e_p, [15.0 - 14.0, 1.0, 0.0])
    np.testing.assert_allclose(e_v, [0.0, 1.0, 0.0])


def test_static_trigger_fires_when_the_error_crosses_its_threshold():
    # T = |E_p|² = (1 m/s · τ)² crosses 0.21² at τ = 0.21 s: an event at the first step past it,
    # every 0.22 s on the 0.02 s grid (the first one at t = 0)
    times, gate = drift_run(StaticTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), threshold=0.21**2))
    gaps = np.diff(times)
    assert times[0] == 0.0 and gaps == pytest.approx(np.full(gaps.size, 0.22), abs=1e-9)
    assert gate.counters.events == len(times) and gate.counters.suppressed == 500 - len(times)


def test_static_trigger_resets_after_each_event():
    """A trigger that never reset its error would fire at every step after the first crossing."""
    times, _ = drift_run(StaticTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), threshold=0.04))
    assert len(times) < 500 * DT / 0.2 + 2


def test_static_trigger_is_quiet_when_the_estimate_is_exact():
    times, _ = drift_run(StaticTrigger(EventCondition(ConstantVelocity(), UNIT, 0.0), threshold=1e-6), speed_error_mps=0.0)
    assert times == [0.0]


@settings(max_examples=40, deadline=None)
@given(min_interval=st.floats(0.0, 0.5), threshold=st.floats(1e-6, 0.1))
def test_no_event_comes_sooner_than_the_minimum_inter_event_time(min_interval, threshold):
    for trigger in (StaticTrigger(EventCondition(ZeroOrderHold(), UNIT, min_interval), threshold),
                    DynamicTrigger(EventCondition(ZeroOrderHold(), UNIT, min_interval), 2.0, threshold)):
        times, _ = drift_run(trigger, speed_error_mps=50.0)
        gaps = np.diff(times)
        assert gaps.size > 0 and gaps.min() >= min_interval - 1e-9 and gaps.min() > 0


def test_dynamic_variable_follows_the_exact_solution_and_stays_nonnegative():
    trigger = DynamicTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), nu_per_s=2.0, j_gain=0.2, initial=1.0)
    trigger.advance(0.0, 0.0)
    trigger.advance(0.5, 0.05)  # T held at 0.05: u = u* + (u0 − u*) e^{−ν t}, u* = (J − T)/ν
    steady = (0.2 - 0.05) / 2.0
    assert trigger.u_adp == pytest.approx(steady + (1.0 - steady) * math.exp(-1.0))
    trigger.advance(10.5, 5.0)  # a large held T would drive u below zero: kept at 0
    assert trigger.u_adp == 0.0


def test_dynamic_trigger_needs_positive_parameters():
    with pytest.raises(ValueError, match="nu_per_s"):
        DynamicTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), 0.0, 0.2)
    with pytest.raises(ValueError, match="j_gain"):
        DynamicTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), 2.0, -0.2)
    with pytest.raises(ValueError, match="min_inter_event_s"):
        StaticTrigger(EventCondition(ZeroOrderHold(), UNIT, -1.0), 0.1)


def count_dynamic(nu, j):
    times, _ = drift_run(DynamicTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), nu_per_s=nu, j_gain=j, initial=j / nu))
    return len(times)


def test_remark_2_larger_nu_means_more_triggers():
    counts = [count_dynamic(nu, 0.2) for nu in (0.5, 2.0, 8.0)]
    assert counts[0] < counts[1] < counts[2], counts


def test_remark_2_larger_j_means_fewer_triggers():
    counts = [count_dynamic(2.0, j) for j in (0.05, 0.2, 0.8)]
    assert counts[0] > counts[1] > counts[2], counts


def test_dynamic_threshold_stays_between_its_bounds():
    """Between events u_adp stays within [min(u0, J/(1+ν)), max(u0, J/ν)] (the docstring's argument)."""
    nu, j, u0 = 2.0, 0.2, 0.1
    trigger = DynamicTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), nu_per_s=nu, j_gain=j, initial=u0)
    gate = BroadcastGate("uav1", trigger)
    for k in range(2000):
        t = k * DT
        gate.maybe_broadcast(t, np.array([3.0 * math.sin(0.7 * t), 0.0, 0.0]), np.zeros(3))
        assert min(u0, j / (1 + nu)) - 1e-12 <= trigger.u_adp <= max(u0, j / nu) + 1e-12


def test_dynamic_trigger_fires_less_than_a_static_one_below_its_floor():
    """So a dynamic trigger sends fewer messages than a static one whose threshold lies below
    J/(1+ν), and more than one above J/ν: where the paper's DETM < SETM comes from."""
    dynamic, _ = drift_run(DynamicTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), nu_per_s=2.0, j_gain=0.2, initial=0.1))
    below, _ = drift_run(StaticTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), threshold=0.05))
    above, _ = drift_run(StaticTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), threshold=0.12))
    assert len(above) < len(dynamic) < len(below)


# ============================================================================ eq. 26-27 as written

def test_after_an_event_u_adp_is_propagated_with_the_reset_value():
    """The event resets E to 0, so over the next interval T is held at 0 (no ŵ term): u_adp follows
    u* + (u(t_k) − u*) e^{−ν Δt} with u* = J/ν, not the value of T that fired."""
    nu, j = 2.0, 0.2
    trigger = DynamicTrigger(EventCondition(ZeroOrderHold(), UNIT, 0.0), nu_per_s=nu, j_gain=j, initial=0.1)
    gate = BroadcastGate("uav1", trigger)
    gate.maybe_broadcast(0.0, np.zeros(3), np.zeros(3))  # the first call: an event
    assert gate.maybe_broadcast(DT, np.array([1.0, 0.0, 0.0]), np.zeros(3)) is not None  # T = 1 > u: fires
    u_at_event = trigger.u_adp
    assert trigger.last_value == pytest.approx(1.0) and trigger.held_value == 0.0
    gate.maybe_broadcast(2 * DT, np.array([1.0, 0.0, 0.0]), np.zeros(3))  # E = 0 again against the new report
    steady = j / nu
    assert trigger.u_adp == pytest.approx(steady + (u_at_event - steady) * math.exp(-nu * DT), rel=1e-12)


def test_triggers_are_evaluated_only_at_their_samples():
    """sample_period 0.1 s on a 0.02 s step: events only at multiples of 0.1 s, at most one per sample."""
    condition = EventCondition(ZeroOrderHold(), UNIT, min_inter_event_s=0.1, sample_period_s=0.1)
    gate = BroadcastGate("uav1", StaticTrigger(condition, threshold=1e-6))
    fired = [k for k in range(100) if gate.maybe_broadcast(k * DT, np.array([k * 1.0, 0.0, 0.0]), np.zeros(3)) is not None]
    assert fired == list(range(0, 100, 5))


def test_the_literal_disturbance_term_fires_at_every_sample_and_the_increment_only_when_w_hat_moves():
    """½‖ŵ‖² with ŵ = 3 m/s² is 4.5, above any threshold the state terms meet: every sample fires.
    ½‖ŵ − ŵ(t_k)‖² is 0 after every event: with ŵ constant, no event after the first."""
    w_hat = np.array([3.0, 0.0, 0.0])
    for term, expected in (("literal", list(range(0, 100, 5))), ("increment", [0])):
        condition = EventCondition(ZeroOrderHold(), UNIT, 0.1, 0.1, disturbance_term=term)
        gate = BroadcastGate("uav1", DynamicTrigger(condition, nu_per_s=2.0, j_gain=0.2, initial=0.1))
        fired = [k for k in range(100) if gate.maybe_broadcast(k * DT, np.zeros(3), np.zeros(3), disturbance_mps2=w_hat) is not None]
        assert fired == expected, term


def test_watching_the_tracking_error_ignores_a_moving_reference_correction():
    """An aircraft that follows its corrected reference exactly: its position drifts from what the
    receivers estimate (its p_d plus the held offset) by the correction's change, its tracking
    error does not. Watching the estimate fires; watching the tracking error does not."""
    from types import SimpleNamespace

    from event_comm import Correction, ReferenceOffset

    class Straight:  # p_d = (200 t, 0, 0)
        def sample(self, t):
            return SimpleNamespace(position_m=np.array([200.0 * t, 0.0, 0.0]), velocity_mps=np.array([200.0, 0.0, 0.0]))

    reference = Straight()
    counts = {}
    for watch in ("estimate", "tracking_error"):
        condition = EventCondition(ReferenceOffset(reference), UNIT, 0.0, watch=watch)
        gate = BroadcastGate("uav1", StaticTrigger(condition, threshold=0.01))
        events = 0
        for k in range(100):
            t = k * DT
            offset = np.array([0.0, 5.0 * t, 0.0])  # the corrected reference slides 5 m/s sideways
            position = reference.sample(t).position_m + offset
            correction = Correction(offset, np.array([0.0, 5.0, 0.0]))
            events += gate.maybe_broadcast(t, position, np.array([200.0, 5.0, 0.0]), correction) is not None
        counts[watch] = events
    assert counts["tracking_error"] == 1 and counts["estimate"] > 10, counts
