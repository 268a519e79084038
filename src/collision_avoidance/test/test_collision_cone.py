"""The collision-cone barrier against closed forms and an independent minimiser: the miss distance
and time to go (scipy), the safe set of C3BF, ḣ = τ⟨q̂, a⟩ (finite differences along the motion),
the escape convention on exact collision courses, the rows' bounds (keep: a = 0 feasible;
recovery: at most κ s A on entry), reciprocity, and the recovery argument of the module
docstring integrated finely. The compared barriers' rows are checked against their own ḣ."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from collision_avoidance.collision_cone import CollisionCone, ConeSettings, closest_approach
from collision_avoidance.compared_barriers import BrakingBarrier, TayalCone

SETTINGS = ConeSettings()
CONE = CollisionCone(SETTINGS)

unit_vectors = st.tuples(st.floats(0.0, 2 * math.pi), st.floats(-1.0, 1.0)).map(
    lambda a: np.array([math.sqrt(1 - a[1] ** 2) * math.cos(a[0]), math.sqrt(1 - a[1] ** 2) * math.sin(a[0]), a[1]]))
offsets = st.tuples(unit_vectors, st.floats(1.0, 5000.0)).map(lambda a: a[0] * a[1])
velocities = st.tuples(unit_vectors, st.floats(1.0, 500.0)).map(lambda a: a[0] * a[1])
accelerations = st.tuples(unit_vectors, st.floats(0.0, 60.0)).map(lambda a: a[0] * a[1])


def approach(relative_velocity, tau_s, miss_vector) -> tuple[np.ndarray, np.ndarray]:
    """(p, v) closing on the body with time to go τ and miss vector q (made ⊥ v): p = q − τ v."""
    v = np.asarray(relative_velocity, float)
    q = miss_vector - (miss_vector @ v) / (v @ v) * v
    return q - tau_s * v, v


approaches = st.builds(approach, velocities, st.floats(0.01, 2.5), st.tuples(unit_vectors, st.floats(0.0, 30.0)).map(
    lambda a: a[0] * a[1]))
"""Bodies closing within 2.5 s: inside the activation region of a 9.5 m cone at s = ½, A = 4 m/s²."""


def one(x) -> np.ndarray:
    return np.asarray(x, float)[None, :]


def miss_distance(p, v) -> float:
    return float(closest_approach(one(p), one(v))[0][0])


@settings(max_examples=200)
@given(offsets, velocities)
def test_miss_distance_and_time_to_go_are_the_minimum_of_the_unforced_relative_motion(p, v):
    miss, tau, direction = (x[0] for x in closest_approach(one(p), one(v)))
    horizon_s = 2.0 * (np.linalg.norm(p) / np.linalg.norm(v) + 1.0)
    best = minimize_scalar(lambda t: np.linalg.norm(p + t * v), bounds=(0.0, horizon_s), method="bounded",
                           options={"xatol": 1e-10})
    assert miss == pytest.approx(best.fun, rel=1e-7, abs=1e-6)
    assert miss <= np.linalg.norm(p) + 1e-9  # h ≥ 0 ⇒ d ≥ r_c now, not only later
    if tau > 0.0:
        assert tau == pytest.approx(best.x, rel=1e-4, abs=1e-6 * horizon_s)
        np.testing.assert_allclose(miss * direction, p + tau * v, rtol=1e-9, atol=1e-9)
        assert abs(direction @ v) <= 1e-9 * np.linalg.norm(v)  # q ⊥ v at the closest approach
    else:
        assert miss == pytest.approx(np.linalg.norm(p), rel=1e-12)  # receding: closest now


@settings(max_examples=300)
@given(offsets, velocities, st.floats(1.0, 100.0))
def test_the_safe_set_is_c3bfs_outside_the_sphere(p, v, radius_m):
    """h = m − r ≥ 0 ⟺ ⟨p, v⟩ + ‖p‖‖v‖ cos φ ≥ 0 with cos φ = √(‖p‖² − r²)/‖p‖ (Tayal et al.)."""
    assume(np.linalg.norm(p) > radius_m * (1 + 1e-6))
    h = miss_distance(p, v) - radius_m
    h_c = p @ v + np.linalg.norm(v) * math.sqrt(p @ p - radius_m ** 2)
    assume(abs(h) > 1e-6 * radius_m and abs(h_c) > 1e-6 * np.linalg.norm(p) * np.linalg.norm(v))
    assert (h >= 0.0) == (h_c >= 0.0)


@settings(max_examples=300)
@given(offsets, velocities, accelerations, accelerations)
def test_the_barrier_moves_at_tau_times_the_relative_acceleration_along_q(p, v, a_i, a_k):
    """ḣ = τ⟨q̂, a_i − a_k⟩ along p' = v, v' = a_i − a_k while approaching: no drift term; receding,
    ḣ = ḋ whatever the acceleration (central differences)."""
    miss, tau, direction = (x[0] for x in closest_approach(one(p), one(v)))
    assume(abs(tau) > 1e-3 and miss > 1e-3)
    a = a_i - a_k
    step = 1e-5 * min(abs(tau), miss / (np.linalg.norm(v) + 1.0), (np.linalg.norm(v) + 1.0) / (np.linalg.norm(a) + 1.0))

    def h_at(t):
        return miss_distance(p + v * t + 0.5 * a * t * t, v + a * t)

    rate = (h_at(step) - h_at(-step)) / (2 * step)
    expected = tau * float(direction @ a) if tau > 0.0 else float(p @ v) / np.linalg.norm(p)  # receding: ḋ
    scale = max(abs(tau), 1.0) * (np.linalg.norm(a) + 1.0) + np.linalg.norm(v)
    assert rate == pytest.approx(expected, abs=1e-5 * scale)


def test_on_an_exact_collision_course_both_aircraft_turn_right():
    """Head-on, east- and westbound at one altitude: q̂ of each is to its right, opposite to the other's."""
    p_i, v_i, p_j, v_j = np.array([-3000.0, 0, 0]), np.array([200.0, 0, 0]), np.array([3000.0, 0, 0]), np.array([-180.0, 0, 0])
    _, _, q_i = closest_approach(one(p_i - p_j), one(v_i - v_j))
    _, _, q_j = closest_approach(one(p_j - p_i), one(v_j - v_i))
    np.testing.assert_allclose(q_i[0], [0.0, -1.0, 0.0])  # eastbound: south is right
    np.testing.assert_allclose(q_j[0], [0.0, 1.0, 0.0])  # westbound: north is right
    _, _, vertical = closest_approach(one([0.0, 0.0, -500.0]), one([0.0, 0.0, 100.0]))
    assert abs(vertical[0] @ [0.0, 0.0, 1.0]) < 1e-12 and np.linalg.norm(vertical[0]) == pytest.approx(1.0)


@settings(max_examples=200)
@given(approaches)
def test_the_pair_rows_are_reciprocal(approaching):
    """i sees (p, v), j sees (−p, −v): opposite normals and equal bounds with s = ½, which add up
    to the whole pair's condition (s = 1, both escape accelerations) for a_i − a_j."""
    p, v = approaching
    radius, escape = np.array([9.5]), np.array([4.0])
    mine = CONE.rows(one(p), one(v), radius, np.array([0.5]), escape)
    theirs = CONE.rows(one(-p), one(-v), radius, np.array([0.5]), escape)
    whole = CONE.rows(one(p), one(v), radius, np.array([1.0]), 2 * escape)
    np.testing.assert_allclose(theirs.normals, -mine.normals, atol=1e-12)
    assert theirs.bounds[0] == pytest.approx(mine.bounds[0], rel=1e-12, abs=1e-12)
    assert mine.bounds[0] + theirs.bounds[0] == pytest.approx(whole.bounds[0], rel=1e-12, abs=1e-12)
    assert mine.active[0] and theirs.active[0]


@settings(max_examples=300)
@given(st.one_of(approaches, st.tuples(offsets, velocities)), st.floats(5.0, 100.0), st.sampled_from([0.5, 1.0]),
       st.floats(0.5, 20.0))
def test_keep_rows_admit_straight_flight_and_no_row_enters_asking_more_than_kappa_a(bodies, radius_m, share, escape):
    p, v = bodies
    rows = CONE.rows(one(p), one(v), np.array([radius_m]), np.array([share]), np.array([escape]))
    h, bound = rows.barrier[0], rows.bounds[0]
    miss, tau, _ = (x[0] for x in closest_approach(one(p), one(v)))
    tau_on = math.sqrt(SETTINGS.recovery_exponent * share * radius_m / (SETTINGS.demand_fraction * escape))
    assert CONE.activation_time_s(radius_m, share, escape) == pytest.approx(tau_on)
    assert rows.active[0] == (tau > 0.0 and (tau <= tau_on or np.linalg.norm(p) <= SETTINGS.near_range_factor * radius_m))
    if not rows.active[0]:
        return
    if h >= 0.0:
        assert bound <= 0.0  # a_i = 0 meets it
    else:
        assert bound == pytest.approx(min(share * SETTINGS.recovery_exponent * -h / tau ** 2,
                                          0.5 * (1 + SETTINGS.demand_fraction) * escape))
        if tau >= tau_on:  # entering through the range rule, or at τ_on
            assert bound <= SETTINGS.demand_fraction * escape * (1 + 1e-12)


def test_without_escape_acceleration_every_approaching_body_is_active():
    assert CONE.activation_time_s(10.0, 0.5, 0.0) == np.inf
    rows = CONE.rows(one([-1e5, 0, 0]), one([10.0, 0, 0]), np.array([10.0]), np.array([0.5]), np.array([0.0]))
    assert rows.active[0] and rows.bounds[0] == 0.0  # capped at ½(1 + κ) A = 0: nothing can be asked


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.0, 0.999), st.floats(1.0, 3.0), st.floats(5.0, 100.0),
       st.floats(0.5, 20.0), unit_vectors)
def test_a_row_that_enters_from_outside_its_activation_region_recovers_before_the_closest_approach(
        speed_fraction, miss_fraction, lead, radius_m, escape, across):
    """The argument (ii) of the module docstring, integrated finely: an obstacle-like body (s = 1)
    on a course that misses it by m₀ < r_c, starting at τ₀ = lead·τ_on (outside the activation
    region unless within R_near) and at d₀ ≥ √2 r_c, flown with exactly the row's demand along q̂
    (the QP's answer with nothing else to satisfy), at a relative speed of at least
    v_slow = √(r_c κ A/(p/2 − 1)), above which turning does not hasten the closest approach by
    more than ε_τ = p/2 − 1: the demand on entry is at most κ A (to the step), it never grows,
    d stays ≥ r_c and the miss distance reaches r_c."""
    s = SETTINGS
    slowest = math.sqrt(radius_m * s.demand_fraction * escape / (s.recovery_exponent / 2 - 1))
    speed_mps = slowest + speed_fraction * (500.0 - slowest)
    tau_on = CONE.activation_time_s(radius_m, 1.0, escape)
    along = np.array([1.0, 0.0, 0.0])
    side = across - (across @ along) * along
    assume(np.linalg.norm(side) > 0.1)
    side /= np.linalg.norm(side)
    p = miss_fraction * radius_m * side - lead * tau_on * speed_mps * along
    assume(np.linalg.norm(p) >= math.sqrt(2.0) * radius_m)
    v = speed_mps * along
    steps = 2000
    dt = lead * tau_on / steps
    demands, distances = [], []
    for _ in range(steps):
        rows = CONE.rows(one(p), one(v), np.array([radius_m]), np.array([1.0]), np.array([escape]))
        a = max(rows.bounds[0], 0.0) * rows.normals[0] if rows.active[0] else np.zeros(3)
        if rows.active[0]:
            demands.append(max(rows.bounds[0], 0.0))
        p, v = p + v * dt + 0.5 * a * dt * dt, v + a * dt
        distances.append(np.linalg.norm(p))
    entry_tau = tau_on - dt  # the first active step is within one step of τ_on (or later, at R_near)
    assert demands[0] <= SETTINGS.demand_fraction * escape * (tau_on / entry_tau) ** 2 * (1 + 1e-9)
    assert max(demands) <= demands[0] * (1 + 1e-3) + 1e-12
    assert min(distances) >= radius_m * (1 - 1e-3)
    assert miss_distance(p, v) >= radius_m * (1 - 1e-3)


# --- the compared barriers' rows are their own ḣ ------------------------------------------------

@settings(max_examples=150)
@given(offsets, velocities, accelerations, st.sampled_from(["tayal", "braking"]))
def test_compared_rows_are_the_derivative_of_their_barrier(p, v, a, kind):
    """n·a − b/s_row (the row's normal and bound undone) is ḣ + γ h along p' = v, v' = a (s = 1)."""
    radius = 9.5
    assume(np.linalg.norm(p) > 2 * radius)
    barrier = TayalCone(1.0, CONE) if kind == "tayal" else BrakingBarrier(1.0)
    rows = barrier.rows(one(p), one(v), np.array([radius]), np.array([1.0]), np.array([5.0]))
    step = 1e-6 * min(np.linalg.norm(p) / (np.linalg.norm(v) + 1.0), (np.linalg.norm(v) + 1.0) / (np.linalg.norm(a) + 1.0))

    def h_at(t):
        return barrier.rows(one(p + v * t + 0.5 * a * t * t), one(v + a * t), np.array([radius]), np.array([1.0]),
                            np.array([5.0])).barrier[0]

    rate = (h_at(step) - h_at(-step)) / (2 * step)
    h = rows.barrier[0]
    # the row n·a ≥ b is (∇_v h·a ≥ −γh − ∇_p h·v)/‖∇_v h‖ for C3BF, and unscaled for the braking barrier
    scale = 1.0 if kind == "braking" else np.linalg.norm(p + math.sqrt(p @ p - radius ** 2) * v / np.linalg.norm(v))
    assert scale * (rows.normals[0] @ a - rows.bounds[0]) == pytest.approx(rate + h, rel=1e-5,
                                                                           abs=1e-6 * (abs(rate) + abs(h) + 1.0))


def test_cone_settings_name_what_is_wrong():
    with pytest.raises(ValueError, match="recovery_exponent = 1.5"):
        ConeSettings(recovery_exponent=1.5)
    with pytest.raises(ValueError, match="demand_fraction = 0.0"):
        ConeSettings(demand_fraction=0.0)
    with pytest.raises(ValueError, match="near_range_factor = 1.2"):
        ConeSettings(near_range_factor=1.2)
    with pytest.raises(ValueError, match="keep_rate_per_s = -1"):
        ConeSettings(keep_rate_per_s=-1.0)
