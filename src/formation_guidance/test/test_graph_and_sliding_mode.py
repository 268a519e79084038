"""The communication graph with pinning (paper 001 eq. 32-34) and the sliding-mode formation law
(eq. 35-40) against closed forms: L + B of a hand-built graph, the spanning-tree theorem (every
aircraft reached from a pinned one ⇔ L + B nonsingular) over random directed graphs, the stacked
consensus error ((L + B) ⊗ I₃) e, eq. 40 term by term, and the closed loop of one pinned aircraft
as a double integrator against the analytic solution of ë + (Λ + Q) ė + (H + QΛ) e = w − ŵ."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from formation_guidance import (NeighbourError, SlidingModeGains, SlidingModeTracker, consensus_errors,
                                laplacian_plus_pinning, unreached_from_pinned)

SETTINGS = settings(max_examples=150, deadline=None)


# ============================================================================ L + B

HAND_IDS = ("a", "b", "c", "d")
HAND_EDGES = {"a": (("d", 3.0),), "b": (("a", 2.0),), "c": (("a", 1.0), ("b", 0.5)), "d": ()}


def test_laplacian_plus_pinning_of_a_hand_built_graph():
    """Row i: Σ_j w_ij + b_i on the diagonal, −w_ij where i hears j."""
    matrix = laplacian_plus_pinning(HAND_IDS, HAND_EDGES, {"a": 1.5})
    np.testing.assert_array_equal(matrix, [[3.0 + 1.5, 0.0, 0.0, -3.0],
                                           [-2.0, 2.0, 0.0, 0.0],
                                           [-1.0, -0.5, 1.5, 0.0],
                                           [0.0, 0.0, 0.0, 0.0]])
    # d hears nobody and is not pinned: a → b, a → c, d → a, but nothing leads to d.
    assert unreached_from_pinned(HAND_IDS, HAND_EDGES, {"a": 1.5}) == ["d"]
    # Pinning d as well: its row gets b_d and d reaches a, b, c through a.
    pinned = {"a": 1.5, "d": 0.25}
    np.testing.assert_array_equal(laplacian_plus_pinning(HAND_IDS, HAND_EDGES, pinned)[3], [0.0, 0.0, 0.0, 0.25])
    assert unreached_from_pinned(HAND_IDS, HAND_EDGES, pinned) == []
    # Only d pinned: d → a → b, c still reaches every aircraft.
    assert unreached_from_pinned(HAND_IDS, HAND_EDGES, {"d": 1.0}) == []
    # Only c pinned: c is heard by nobody, so a, b, d are unreached (in the order of ids).
    assert unreached_from_pinned(HAND_IDS, HAND_EDGES, {"c": 1.0}) == ["a", "b", "d"]


def test_laplacian_rows_of_the_laplacian_alone_sum_to_zero():
    """L 1 = 0 without pinning; with it, (L + B) 1 = b."""
    matrix = laplacian_plus_pinning(HAND_IDS, HAND_EDGES, {})
    np.testing.assert_allclose(matrix @ np.ones(4), 0.0, atol=1e-15)
    pinned = laplacian_plus_pinning(HAND_IDS, HAND_EDGES, {"b": 2.0, "c": 0.5})
    np.testing.assert_allclose(pinned @ np.ones(4), [0.0, 2.0, 0.5, 0.0], atol=1e-15)


def test_a_pinned_aircraft_that_hears_nobody_may_be_left_out_of_the_in_edges():
    """A receiver without in-edges need not be a key of the mapping: its b_i is still on the diagonal."""
    edges = {"b": (("a", 1.0),)}  # a hears nobody and is pinned; b hears a
    matrix = laplacian_plus_pinning(("a", "b"), edges, {"a": 2.0})
    np.testing.assert_array_equal(matrix, [[2.0, 0.0], [-1.0, 1.0]])
    assert unreached_from_pinned(("a", "b"), edges, {"a": 2.0}) == []


@st.composite
def pinned_graphs(draw):
    """n ≤ 6 aircraft, each directed edge present or not (weights 0.5-2), some aircraft pinned (b 0.5-2);
    receivers without in-edges are sometimes left out of the mapping."""
    n = draw(st.integers(1, 6))
    ids = tuple(f"uav{k + 1}" for k in range(n))
    edges = {}
    for i, receiver in enumerate(ids):
        senders = [(ids[j], draw(st.floats(0.5, 2.0))) for j in range(n) if j != i and draw(st.booleans())]
        if senders or draw(st.booleans()):
            edges[receiver] = tuple(senders)
    pinning = {a: draw(st.floats(0.5, 2.0)) for a in ids if draw(st.integers(0, 3)) == 0}
    return ids, edges, pinning


def reached_by_closure(ids, edges, pinning) -> set:
    """The aircraft reached from a pinned one, by the transitive closure of the adjacency matrix."""
    n = len(ids)
    index = {a: i for i, a in enumerate(ids)}
    step = np.eye(n, dtype=bool)  # step[j, i]: j → i in one hop (or j = i)
    for receiver, senders in edges.items():
        for sender, _ in senders:
            step[index[sender], index[receiver]] = True
    closure = step.copy()
    for _ in range(n):
        closure = (closure.astype(int) @ step.astype(int)) > 0
    return {ids[i] for i in range(n) if any(closure[index[p], i] for p, b in pinning.items() if b > 0)}


@SETTINGS
@given(graph=pinned_graphs())
def test_every_aircraft_reached_from_a_pinned_one_iff_l_plus_b_is_nonsingular(graph):
    """The textbook theorem: L + B is nonsingular exactly when the graph augmented with a leader
    talking to the pinned aircraft has a spanning tree rooted at the leader."""
    ids, edges, pinning = graph
    unreached = unreached_from_pinned(ids, edges, pinning)
    assert unreached == [a for a in ids if a not in reached_by_closure(ids, edges, pinning)]
    smallest = np.linalg.svd(laplacian_plus_pinning(ids, edges, pinning), compute_uv=False).min()
    event("every aircraft reached" if not unreached else "some aircraft unreached")
    assert (unreached == []) == (smallest > 1e-9), f"unreached {unreached}, σ_min = {smallest:.3e}"


# ============================================================================ consensus errors

@SETTINGS
@given(graph=pinned_graphs(), data=st.data())
def test_consensus_errors_are_l_plus_b_kron_identity_times_the_stacked_errors(graph, data):
    ids, edges, pinning = graph
    n = len(ids)
    errors = st.lists(st.floats(-100.0, 100.0), min_size=3 * n, max_size=3 * n).map(lambda x: np.reshape(x, (n, 3)))
    e_p, e_v = data.draw(errors), data.draw(errors)
    index = {a: i for i, a in enumerate(ids)}
    stacked = np.kron(laplacian_plus_pinning(ids, edges, pinning), np.eye(3))
    expected_p, expected_v = (stacked @ e_p.ravel()).reshape(n, 3), (stacked @ e_v.ravel()).reshape(n, 3)
    for i, receiver in enumerate(ids):
        neighbours = [NeighbourError(w, e_p[index[s]], e_v[index[s]]) for s, w in edges.get(receiver, ())]
        bar_p, bar_v = consensus_errors(e_p[i], e_v[i], pinning.get(receiver, 0.0), neighbours)
        np.testing.assert_allclose(bar_p, expected_p[i], rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(bar_v, expected_v[i], rtol=1e-12, atol=1e-10)


def test_consensus_errors_of_an_isolated_unpinned_aircraft_are_zero():
    bar_p, bar_v = consensus_errors(np.array([1.0, 2.0, 3.0]), np.array([-1.0, 0.5, 4.0]), 0.0, [])
    np.testing.assert_array_equal(bar_p, np.zeros(3))
    np.testing.assert_array_equal(bar_v, np.zeros(3))


# ============================================================================ eq. 40

positive_diagonals = st.tuples(*[st.floats(0.05, 5.0)] * 3)
vectors = st.tuples(*[st.floats(-50.0, 50.0)] * 3).map(np.array)
neighbour_lists = st.lists(st.tuples(st.floats(0.1, 3.0), vectors, vectors).map(lambda n: NeighbourError(*n)), max_size=4)


@SETTINGS
@given(lam=positive_diagonals, h=positive_diagonals, q=positive_diagonals, b=st.floats(0.0, 3.0), e_p=vectors,
       e_v=vectors, a_ref=vectors, w_hat=vectors, neighbours=neighbour_lists)
def test_tracker_acceleration_is_eq_40(lam, h, q, b, e_p, e_v, a_ref, w_hat, neighbours):
    """a = a_ref − ŵ − Λ e_v − H e_p − Q S̃, S̃ = ē_v + Λ ē_p, ē = b e + Σ_j w_ij (e − ê_j)."""
    tracker = SlidingModeTracker(SlidingModeGains(lam, h, q), b)
    a = tracker.acceleration(e_p, e_v, a_ref, w_hat, neighbours)
    lam, h, q = np.array(lam), np.array(h), np.array(q)
    bar_p = b * e_p + sum((n.weight * (e_p - n.position_m) for n in neighbours), np.zeros(3))
    bar_v = b * e_v + sum((n.weight * (e_v - n.velocity_mps) for n in neighbours), np.zeros(3))
    surface = bar_v + lam * bar_p
    np.testing.assert_allclose(tracker.surface_value, surface, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(a, a_ref - w_hat - lam * e_v - h * e_p - q * surface, rtol=1e-12, atol=1e-8)


@settings(max_examples=60, deadline=None)
@given(lam=positive_diagonals, h=positive_diagonals, q=positive_diagonals, b=st.floats(0.0, 3.0), e_p=vectors,
       e_v=vectors, a_ref=vectors, w_hat=vectors, neighbours=neighbour_lists.filter(bool),
       axis=st.integers(0, 2), which=st.integers(0, 3))
def test_tracker_acceleration_term_by_term(lam, h, q, b, e_p, e_v, a_ref, w_hat, neighbours, axis, which):
    """Eq. 40 is affine: a unit change of each input changes a by its coefficient, on its own axis only.
    ∂a/∂a_ref = I, ∂a/∂ŵ = −I, ∂a/∂e_p = −(H + QΛ(b + Σw)), ∂a/∂e_v = −(Λ + Q(b + Σw)),
    ∂a/∂ê_p,j = QΛ w_j, ∂a/∂ê_v,j = Q w_j."""
    gains = SlidingModeGains(lam, h, q)
    lam, h, q = np.array(lam), np.array(h), np.array(q)
    degree = b + sum(n.weight for n in neighbours)
    unit = np.eye(3)[axis]

    def accel(e_p=e_p, e_v=e_v, a_ref=a_ref, w_hat=w_hat, neighbours=neighbours):
        return SlidingModeTracker(gains, b).acceleration(e_p, e_v, a_ref, w_hat, neighbours)

    base = accel()
    j = which % len(neighbours)
    n = neighbours[j]
    moved_p = [NeighbourError(m.weight, m.position_m + unit * (k == j), m.velocity_mps) for k, m in enumerate(neighbours)]
    moved_v = [NeighbourError(m.weight, m.position_m, m.velocity_mps + unit * (k == j)) for k, m in enumerate(neighbours)]
    cases = [(accel(a_ref=a_ref + unit), 1.0), (accel(w_hat=w_hat + unit), -1.0),
             (accel(e_p=e_p + unit), -(h + q * lam * degree)[axis]), (accel(e_v=e_v + unit), -(lam + q * degree)[axis]),
             (accel(neighbours=moved_p), (q * lam * n.weight)[axis]), (accel(neighbours=moved_v), (q * n.weight)[axis])]
    for moved, coefficient in cases:
        np.testing.assert_allclose(moved - base, coefficient * unit, rtol=0, atol=1e-9 * (1 + np.abs(base).max()))


def test_pinning_must_be_non_negative():
    gains = SlidingModeGains((1, 1, 1), (1, 1, 1), (1, 1, 1))
    for bad in (-0.1, float("nan")):
        with pytest.raises(ValueError, match="pinning"):
            SlidingModeTracker(gains, bad)
    assert SlidingModeTracker(gains, 0.0).pinning == 0.0


@pytest.mark.parametrize("field", ["surface_per_s", "position_per_s2", "reaching_per_s"])
@pytest.mark.parametrize("bad", [(0.0, 1.0, 1.0), (1.0, -1.0, 1.0), (1.0, 1.0, float("nan")), (1.0, float("inf"), 1.0),
                                 (1.0, 1.0), (1.0, 1.0, 1.0, 1.0)])
def test_gains_must_be_three_positive_finite_numbers(field, bad):
    good = {"surface_per_s": (0.5, 0.5, 0.5), "position_per_s2": (1.0, 1.0, 1.0), "reaching_per_s": (2.0, 2.0, 2.0)}
    SlidingModeGains(**good)  # the valid gains are accepted
    with pytest.raises(ValueError, match=field):
        SlidingModeGains(**{**good, field: bad})


# ============================================================================ closed loop, one pinned aircraft

# Per axis Λ, H, Q and the loop s² + c₁ s + c₀, c₁ = Λ + Q, c₀ = H + QΛ:
#   x: the paper-001 scenario's gains, c₁ = 2.5, c₀ = 2: under-damped, poles −1.25 ± 0.66j
#   y: c₁ = 4, c₀ = 4: critically damped, double pole −2
#   z: c₁ = 4.5, c₀ = 2.5: over-damped, poles −0.65 and −3.85
LOOP_GAINS = SlidingModeGains(surface_per_s=(0.5, 1.0, 0.5), position_per_s2=(1.0, 1.0, 0.5), reaching_per_s=(2.0, 3.0, 4.0))
C1 = np.add(LOOP_GAINS.surface_per_s, LOOP_GAINS.reaching_per_s)
C0 = np.add(LOOP_GAINS.position_per_s2, np.multiply(LOOP_GAINS.reaching_per_s, LOOP_GAINS.surface_per_s))


def second_order_response(t: float, e0: float, v0: float, c1: float, c0: float) -> tuple[float, float]:
    """(e, ė) of ë + c₁ ė + c₀ e = 0 from e(0) = e0, ė(0) = v0, in closed form."""
    disc = c1 * c1 - 4.0 * c0
    if disc > 1e-12:
        root = math.sqrt(disc)
        r1, r2 = (-c1 + root) / 2.0, (-c1 - root) / 2.0
        a = (v0 - r2 * e0) / (r1 - r2)
        b = e0 - a
        return a * math.exp(r1 * t) + b * math.exp(r2 * t), a * r1 * math.exp(r1 * t) + b * r2 * math.exp(r2 * t)
    if disc < -1e-12:
        sigma, omega = -c1 / 2.0, math.sqrt(-disc) / 2.0
        k = (v0 - sigma * e0) / omega
        decay = math.exp(sigma * t)
        e = decay * (e0 * math.cos(omega * t) + k * math.sin(omega * t))
        return e, sigma * e + decay * omega * (-e0 * math.sin(omega * t) + k * math.cos(omega * t))
    r = -c1 / 2.0
    k = v0 - r * e0
    return (e0 + k * t) * math.exp(r * t), (r * (e0 + k * t) + k) * math.exp(r * t)


def test_second_order_helper_solves_its_ode():
    """The oracle itself: ë + c₁ė + c₀e = 0 by central differences, and the initial conditions."""
    for c1, c0 in zip(C1, C0):
        assert second_order_response(0.0, 3.0, -2.0, c1, c0) == pytest.approx((3.0, -2.0), abs=1e-12)
        for t in (0.3, 1.0, 2.7):
            h = 1e-4
            em, _ = second_order_response(t - h, 3.0, -2.0, c1, c0)
            e, v = second_order_response(t, 3.0, -2.0, c1, c0)
            ep, _ = second_order_response(t + h, 3.0, -2.0, c1, c0)
            assert (ep - em) / (2 * h) == pytest.approx(v, abs=1e-6)
            assert (ep - 2 * e + em) / h**2 + c1 * v + c0 * e == pytest.approx(0.0, abs=1e-5)


def reference(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """p_ref, v_ref, a_ref: 200 m/s east with a slow weave and climb."""
    return (np.array([200.0 * t, 50.0 * math.sin(0.3 * t), 10.0 * math.cos(0.2 * t)]),
            np.array([200.0, 15.0 * math.cos(0.3 * t), -2.0 * math.sin(0.2 * t)]),
            np.array([0.0, -4.5 * math.sin(0.3 * t), -0.4 * math.cos(0.2 * t)]))


def paper_disturbance(t: float) -> np.ndarray:
    """Paper 001 §4, aircraft 1: d = [3 sin(0.3t + π/6), 4 cos(0.4t + π/6), 5 sin(0.5t + π/6)] m/s²."""
    return np.array([3.0 * math.sin(0.3 * t + math.pi / 6), 4.0 * math.cos(0.4 * t + math.pi / 6),
                     5.0 * math.sin(0.5 * t + math.pi / 6)])


def fly_pinned_aircraft(disturbance, estimate, position_error, velocity_error, duration_s, dt):
    """A double integrator p'' = a + w(t) under eq. 40 (b = 1, no neighbours), RK4 with the law
    evaluated at every stage; the tracking errors e = p − p_ref, ė = v − v_ref at every step."""
    tracker = SlidingModeTracker(LOOP_GAINS, pinning=1.0)

    def derivative(t, state):
        p_ref, v_ref, a_ref = reference(t)
        a = tracker.acceleration(state[:3] - p_ref, state[3:] - v_ref, a_ref, estimate(t), [])
        return np.concatenate((state[3:], a + disturbance(t)))

    p0, v0, _ = reference(0.0)
    state = np.concatenate((p0 + position_error, v0 + velocity_error))
    steps = int(round(duration_s / dt))
    times, errors, rates = [0.0], [position_error.copy()], [velocity_error.copy()]
    for k in range(steps):
        t = k * dt
        k1 = derivative(t, state)
        k2 = derivative(t + dt / 2, state + dt / 2 * k1)
        k3 = derivative(t + dt / 2, state + dt / 2 * k2)
        k4 = derivative(t + dt, state + dt * k3)
        state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        p_ref, v_ref, _ = reference((k + 1) * dt)
        times.append((k + 1) * dt)
        errors.append(state[:3] - p_ref)
        rates.append(state[3:] - v_ref)
    return np.array(times), np.array(errors), np.array(rates)


INITIAL_ERROR_M = np.array([12.0, -8.0, 5.0])
INITIAL_RATE_MPS = np.array([-3.0, 4.0, 2.0])


def test_pinned_aircraft_with_exact_disturbance_estimate_follows_the_second_order_error_loop():
    """ŵ = w cancels the disturbance exactly: ë + (Λ + Q)ė + (H + QΛ)e = 0 on every axis, whatever
    a_ref and w do. RK4 at 10 ms with |λ dt| ≤ 0.04: global error ≪ 1e-6 m."""
    times, errors, rates = fly_pinned_aircraft(paper_disturbance, paper_disturbance, INITIAL_ERROR_M, INITIAL_RATE_MPS,
                                               duration_s=12.0, dt=0.01)
    for axis in range(3):
        expected = np.array([second_order_response(t, INITIAL_ERROR_M[axis], INITIAL_RATE_MPS[axis], C1[axis], C0[axis])
                             for t in times])
        np.testing.assert_allclose(errors[:, axis], expected[:, 0], rtol=0, atol=1e-6)
        np.testing.assert_allclose(rates[:, axis], expected[:, 1], rtol=0, atol=1e-6)
    # The responses differ in kind: the under-damped x error overshoots through zero, the others do not.
    assert errors[:, 0].min() < -0.01  # the closed form: about −0.03 m near t = 5 s
    assert errors[:, 2].min() > 0.0
    assert np.abs(errors[-1]).max() < 1e-2 * np.abs(INITIAL_ERROR_M).max()


def test_constant_unestimated_disturbance_leaves_the_steady_error_w_over_h_plus_q_lambda():
    """ŵ = 0, w constant: ë + c₁ė + c₀e = w, so e → w/c₀ per axis; the whole response is
    w/c₀ plus the free response from e(0) − w/c₀."""
    w = np.array([3.0, -4.0, 5.0])
    steady = w / C0  # (1.5, −1, 2) m
    np.testing.assert_allclose(steady, [1.5, -1.0, 2.0])
    times, errors, rates = fly_pinned_aircraft(lambda t: w, lambda t: np.zeros(3), INITIAL_ERROR_M, INITIAL_RATE_MPS,
                                               duration_s=40.0, dt=0.02)
    for axis in range(3):
        expected = np.array([second_order_response(t, INITIAL_ERROR_M[axis] - steady[axis], INITIAL_RATE_MPS[axis],
                                                   C1[axis], C0[axis]) for t in times])
        np.testing.assert_allclose(errors[:, axis], steady[axis] + expected[:, 0], rtol=0, atol=1e-5)
        np.testing.assert_allclose(rates[:, axis], expected[:, 1], rtol=0, atol=1e-5)
    # after 40 s the slowest pole (−0.65/s) has left e^{−26} of the transient
    np.testing.assert_allclose(errors[-1], steady, rtol=0, atol=1e-6)
    np.testing.assert_allclose(rates[-1], 0.0, rtol=0, atol=1e-6)


# ============================================================================ Theorem 3's gain condition

def test_theorem3_with_every_aircraft_pinned_has_p_identity_and_n_the_graph():
    """b_i = 1 for all on a balanced graph: (L + I) 1 = (L + I)ᵀ 1 = 1, so v = w = 1, P = I and
    N = L + I; for the complete graph of four L + I has the eigenvalues 1 and 5 (symmetric), so
    σ̲(N) = 1 and Q = 2 gives 2 > 3/2."""
    from formation_guidance.graph import theorem3_check

    ids = ["uav1", "uav2", "uav3", "uav4"]
    complete = {r: tuple((s, 1.0) for s in ids if s != r) for r in ids}
    check = theorem3_check(ids, complete, {a: 1.0 for a in ids}, (2.0, 3.0, 2.5))
    np.testing.assert_allclose(check.weights_p, 1.0)
    assert check.sigma_n == pytest.approx(1.0) and check.sigma_q == 2.0
    assert check.holds and check.product == pytest.approx(2.0)
    assert not theorem3_check(ids, complete, {a: 1.0 for a in ids}, (1.4, 3.0, 3.0)).holds


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 7), data=st.data())
def test_theorem3_weights_make_p_times_l_plus_b_positive_definite(n, data):
    """For L + B a nonsingular M-matrix, P = diag(w/v) (v = (L + B)⁻¹ 1, w = (L + B)⁻ᵀ 1) is
    positive and P (L + B) + (L + B)ᵀ P > 0; σ̲(N) is the least singular value of P (L + B)."""
    from formation_guidance.graph import theorem3_check

    ids = [f"uav{k}" for k in range(1, n + 1)]
    chain = {ids[i]: ((ids[i - 1], 1.0),) if i else () for i in range(n)}  # a spanning chain from uav1
    extra = data.draw(st.lists(st.tuples(st.sampled_from(ids), st.sampled_from(ids), st.floats(0.1, 3.0)), max_size=8))
    in_edges = {r: dict(e) for r, e in chain.items()}
    for sender, receiver, weight in extra:
        if sender != receiver:
            in_edges[receiver][sender] = weight
    in_edges = {r: tuple(e.items()) for r, e in in_edges.items()}
    pinning = {ids[0]: data.draw(st.floats(0.2, 2.0)), **{a: data.draw(st.sampled_from([0.0, 0.5])) for a in ids[1:]}}
    check = theorem3_check(ids, in_edges, pinning, (1.0, 1.0, 1.0))
    matrix = laplacian_plus_pinning(ids, in_edges, pinning)
    p = np.diag(check.weights_p)
    assert np.all(check.weights_p > 0)
    assert np.linalg.eigvalsh(p @ matrix + matrix.T @ p).min() > 0
    assert check.sigma_n == pytest.approx(np.linalg.svd(p @ matrix, compute_uv=False).min())
