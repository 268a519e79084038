"""The acceleration envelope of the cone filter against the point mass it stands for: every point
of `AccelerationEnvelope.point_mass` is a thrust, lift and bank the aircraft can fly (forces
recovered from eq. 1's wind-axis components independently of the envelope's own formulas), the
escape ball is the largest around a = 0, scaling and the wind axes behave as documented."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from collision_avoidance.envelope import AccelerationEnvelope, wind_axes

G_MPS2 = 9.8

aircraft = st.fixed_dictionaries({
    "mass_kg": st.floats(50.0, 2000.0),
    "thrust_to_weight": st.floats(1.0, 4.0),
    "drag_per_thrust": st.floats(0.05, 0.5),  # D/T_max: the aircraft can hold its speed up to γ = ±0.5 rad
    "max_load_factor": st.floats(2.0, 9.0),
    "max_bank_rad": st.floats(math.radians(30.0), math.radians(85.0)),
    "flight_path_rad": st.floats(-0.5, 0.5),
    "corner_fraction": st.floats(0.05, 1.0),
})
unit_vectors = st.tuples(st.floats(0.0, 2 * math.pi), st.floats(-1.0, 1.0)).map(
    lambda a: np.array([math.sqrt(1 - a[1] ** 2) * math.cos(a[0]), math.sqrt(1 - a[1] ** 2) * math.sin(a[0]), a[1]]))


def envelope_of(c) -> tuple[AccelerationEnvelope, float]:
    thrust_n = c["thrust_to_weight"] * c["mass_kg"] * G_MPS2
    drag_n = c["drag_per_thrust"] * thrust_n
    envelope = AccelerationEnvelope.point_mass(c["mass_kg"], drag_n, thrust_n, c["max_load_factor"], c["max_bank_rad"],
                                               c["flight_path_rad"], G_MPS2,
                                               corner_bank_rad=c["corner_fraction"] * c["max_bank_rad"])
    return envelope, drag_n


def forces(c, drag_n: float, wind_acceleration) -> tuple[float, float, float]:
    """(T, L, φ) that produce (a_t, a_n, a_l) in eq. 1: a_t = (T − D)/m − g sin γ, a_n = L cos φ/m − g cos γ,
    a_l = L sin φ/m."""
    a_t, a_n, a_l = wind_acceleration
    m, gamma = c["mass_kg"], c["flight_path_rad"]
    lift_up, lift_left = m * (a_n + G_MPS2 * math.cos(gamma)), m * a_l
    return (m * (a_t + G_MPS2 * math.sin(gamma)) + drag_n, math.hypot(lift_up, lift_left),
            math.atan2(abs(lift_left), lift_up) if lift_left or lift_up else 0.0)


def vertices(envelope: AccelerationEnvelope) -> list[np.ndarray]:
    """The polytope's vertices: the box corners cut by the bank wedge (the wedge's apex where the
    box reaches it) — found as the box corners and the box edges' crossings with the wedge lines,
    kept where they lie in the polytope."""
    lo, hi = envelope.box()
    candidates = [np.array([t, n, l]) for t in (lo[0], hi[0]) for n in (lo[1], hi[1]) for l in (lo[2], hi[2])]
    slope = math.tan(envelope.max_bank_rad)
    for t in (lo[0], hi[0]):
        for sign in (-1.0, 1.0):
            for n in (lo[1], hi[1]):  # wedge line a_l = ±tan φ (a_n + g cos γ) on the normal bounds
                candidates.append(np.array([t, n, sign * slope * (n + envelope.lift_gravity_mps2)]))
            for l in (lo[2], hi[2]):  # ... on the lateral bounds
                candidates.append(np.array([t, l * sign / slope - envelope.lift_gravity_mps2, l]))
    return [x for x in candidates if envelope.contains(x, 1e-9)]


@settings(max_examples=150)
@given(aircraft)
def test_every_vertex_of_the_point_mass_envelope_is_a_thrust_lift_and_bank_the_aircraft_can_fly(c):
    envelope, drag_n = envelope_of(c)
    corners = vertices(envelope)
    assert len(corners) >= 8  # a prism over a polygon of at least 4 corners
    for x in corners:
        thrust_n, lift_n, bank_rad = forces(c, drag_n, x)
        assert -1e-6 <= thrust_n <= c["thrust_to_weight"] * c["mass_kg"] * G_MPS2 + 1e-6
        assert -1e-6 <= lift_n <= c["max_load_factor"] * c["mass_kg"] * G_MPS2 * (1 + 1e-9) + 1e-6
        assert bank_rad <= c["max_bank_rad"] + 1e-9
    # convexity: the polytope is the hull of its vertices, so every point of it can be flown


@settings(max_examples=150)
@given(aircraft, unit_vectors)
def test_the_escape_ball_is_the_largest_around_zero(c, direction):
    envelope, _ = envelope_of(c)
    radius = envelope.escape_mps2()
    lo, hi = envelope.box()
    holds_its_velocity = bool(np.all(lo < 0.0) and np.all(hi > 0.0))  # a = 0 strictly inside (the wedge's apex is below it)
    assert (radius > 0.0) == holds_its_velocity
    assume(holds_its_velocity)  # else a steep dive that accelerates even at idle: no ball around a = 0
    assert envelope.contains(radius * direction, 1e-9)
    # the nearest facet: a ball 1 % larger pokes through it along its normal
    normals = [e for e in np.eye(3)] + [-e for e in np.eye(3)]
    offsets = list(hi) + list(-lo)
    wedge_normals, wedge_bounds = envelope.wedge_rows()
    normals += [-n for n in wedge_normals]
    offsets += list(-wedge_bounds)
    nearest = int(np.argmin(offsets))
    assert offsets[nearest] == pytest.approx(radius)
    assert not envelope.contains(1.01 * radius * normals[nearest])


@settings(max_examples=100)
@given(aircraft, st.floats(0.05, 1.0), unit_vectors)
def test_a_fraction_of_the_envelope_is_the_envelope_shrunk_about_zero(c, fraction, direction):
    envelope, _ = envelope_of(c)
    shrunk = envelope.scaled(fraction)
    assume(envelope.escape_mps2() > 0.0)
    assert shrunk.escape_mps2() == pytest.approx(fraction * envelope.escape_mps2())
    for x in vertices(envelope):
        assert shrunk.contains(fraction * x, 1e-9)
    boundary = envelope.escape_mps2() * direction
    assert envelope.contains(boundary, 1e-9)
    assert shrunk.contains(fraction * boundary, 1e-9)


def test_across_the_flight_path_the_disc_leaves_the_along_track_limits_out():
    envelope = AccelerationEnvelope(-2.0, 20.0, -9.0, 30.0, 25.0)  # braking at 2 m/s², no bank wedge
    assert envelope.escape_mps2() == 2.0
    assert envelope.escape_mps2(across_only=True) == 9.0
    with_wedge = AccelerationEnvelope(-2.0, 20.0, -9.8, 30.0, 25.0, math.radians(80.0), 9.8)
    assert with_wedge.escape_mps2(across_only=True) == pytest.approx(9.8 * math.sin(math.radians(80.0)))


@settings(max_examples=100)
@given(st.floats(0.0, 2 * math.pi), st.floats(-1.4, 1.4), st.floats(1.0, 300.0))
def test_wind_axes_are_the_plants_along_lift_up_and_left_axes(yaw_rad, flight_path_rad, airspeed_mps):
    """Columns of paper 001's B_i (eq. 3): along (cγ cψ, cγ sψ, sγ), lift-up (−sγ cψ, −sγ sψ, cγ), left (−sψ, cψ, 0)."""
    cg, sg, cy, sy = math.cos(flight_path_rad), math.sin(flight_path_rad), math.cos(yaw_rad), math.sin(yaw_rad)
    expected = np.array([[cg * cy, -sg * cy, -sy], [cg * sy, -sg * sy, cy], [sg, cg, 0.0]])
    axes = wind_axes(airspeed_mps * expected[:, 0])
    np.testing.assert_allclose(axes, expected, atol=1e-12)
    np.testing.assert_allclose(axes.T @ axes, np.eye(3), atol=1e-12)


def test_vertical_flight_still_has_orthonormal_wind_axes_and_rest_has_none():
    axes = wind_axes([0.0, 0.0, -50.0])
    np.testing.assert_allclose(axes.T @ axes, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(axes[:, 0], [0.0, 0.0, -1.0])
    with pytest.raises(ValueError, match="non-zero velocity"):
        wind_axes(np.zeros(3))


def test_bad_envelopes_name_what_is_wrong():
    with pytest.raises(ValueError, match="along_min_mps2 = 3.0, along_max_mps2 = 1.0"):
        AccelerationEnvelope(3.0, 1.0, -9.8, 30.0, 20.0)
    with pytest.raises(ValueError, match="lateral_max_mps2 = -1.0"):
        AccelerationEnvelope(-3.0, 1.0, -9.8, 30.0, -1.0)
    with pytest.raises(ValueError, match="normal_min_mps2 = -20.0.*no negative lift"):
        AccelerationEnvelope(-3.0, 1.0, -20.0, 30.0, 20.0, math.radians(80.0), 9.8)
    with pytest.raises(ValueError, match="fraction = 0.0"):
        AccelerationEnvelope(-3.0, 1.0, -9.8, 30.0, 20.0).scaled(0.0)
    with pytest.raises(ValueError, match="corner_bank_rad"):
        AccelerationEnvelope.point_mass(200.0, 1000.0, 5000.0, 6.0, 0.5, 0.0, corner_bank_rad=0.6)
