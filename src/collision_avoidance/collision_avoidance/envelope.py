"""The accelerations a fixed-wing aircraft can fly, as the acceleration-level safety filter sees them.

The filter decides the corrected reference's acceleration a_ref (m/s², ENU). What a point mass
(paper 001 eq. 1-3) can do with it depends on its velocity: along the flight path thrust and drag,
across it lift and bank. The envelope is therefore a set in the wind axes of the current velocity,

    t̂ = v/‖v‖ (along),   l̂ = ẑ × t̂/‖ẑ × t̂‖ (left, horizontal),   n̂ = t̂ × l̂ (lift-up),

the columns of the plant's input matrix B_i (eq. 3) up to 1/m. In those axes the kinematic
acceleration a = B u/m − g ẑ has the components

    a_t = (T − D)/m − g sin γ,   a_n = L cos φ/m − g cos γ,   a_l = L sin φ/m,

and the envelope is the polytope

    a_t ∈ [along_min, along_max],  a_n ∈ [normal_min, normal_max],  |a_l| ≤ lateral_max,
    |a_l| ≤ tan φ_max · (a_n + g cos γ)                         (bank wedge: |φ| ≤ φ_max),

the last pair of half-planes being "the lift vector may tilt at most φ_max from the lift-up axis".
A convex set cannot hold both negative lift and a turn (a lateral acceleration at zero lift needs a
90° bank): with the wedge, lift stays ≥ 0 (normal_min ≥ −g cos γ). `point_mass` builds the
largest such polytope of this shape that lies inside the point mass's real set; the plant knows
its numbers and fills them in (collision_avoidance does not import the plant).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

@dataclass(frozen=True)
class AccelerationEnvelope:
    """The polytope of the module docstring (all m/s², wind axes of the current velocity).

    max_bank_rad: φ_max; π/2 leaves the bank wedge out. lift_gravity_mps2: g cos γ, the normal
    acceleration of zero lift's opposite (the wedge's apex sits at a_n = −g cos γ).
    """

    along_min_mps2: float
    along_max_mps2: float
    normal_min_mps2: float
    normal_max_mps2: float
    lateral_max_mps2: float
    max_bank_rad: float = math.pi / 2
    lift_gravity_mps2: float = 0.0

    def __post_init__(self):
        for low, high in (("along_min_mps2", "along_max_mps2"), ("normal_min_mps2", "normal_max_mps2")):
            if not -np.inf < getattr(self, low) <= getattr(self, high) < np.inf:
                raise ValueError(f"{low} = {getattr(self, low)}, {high} = {getattr(self, high)}: "
                                 f"expected finite numbers with {low} ≤ {high}")
        if not 0.0 <= self.lateral_max_mps2 < np.inf:
            raise ValueError(f"lateral_max_mps2 = {self.lateral_max_mps2}: expected a finite number ≥ 0")
        if not 0.0 < self.max_bank_rad <= math.pi / 2:
            raise ValueError(f"max_bank_rad = {self.max_bank_rad}: expected 0 < φ_max ≤ π/2")
        if not 0.0 <= self.lift_gravity_mps2 < np.inf:
            raise ValueError(f"lift_gravity_mps2 = {self.lift_gravity_mps2}: expected g cos γ ≥ 0")
        if self.has_bank_wedge and self.normal_min_mps2 < -self.lift_gravity_mps2:
            raise ValueError(f"normal_min_mps2 = {self.normal_min_mps2}: expected ≥ −lift_gravity_mps2 = "
                             f"{-self.lift_gravity_mps2} with a bank limit (no negative lift while banking)")

    @classmethod
    def point_mass(cls, mass_kg: float, drag_n: float, max_thrust_n: float, max_load_factor: float,
                   max_bank_rad: float, flight_path_rad: float, gravity_mps2: float = 9.8,
                   corner_bank_rad: float = math.pi / 4) -> AccelerationEnvelope:
        """The envelope of paper 001's point mass at its current airspeed (through D = ½ρV²S C_D)
        and flight-path angle γ, for lift 0 ≤ L ≤ n_max m g at |φ| ≤ φ_max:

            a_t ∈ [−D/m − g sin γ, (T_max − D)/m − g sin γ],
            lift components (a_n + g cos γ, a_l) in [0, n_max g cos φ_c] × [−n_max g sin φ_c, n_max g sin φ_c]
            and in the bank wedge.

        φ_c (`corner_bank_rad`, ≤ φ_max) puts the box's outer corners on the load-factor circle
        ‖L‖ = n_max m g, so every point has ‖L‖ ≤ n_max m g and |φ| ≤ φ_max: the polytope lies
        inside the real set. Negative lift (the plant's min_load_factor < 0) is not used; see the
        module docstring."""
        if not 0.0 < corner_bank_rad <= max_bank_rad:
            raise ValueError(f"corner_bank_rad = {corner_bank_rad}: expected 0 < φ_c ≤ max_bank_rad = {max_bank_rad}")
        if not 0.0 < mass_kg < np.inf:
            raise ValueError(f"mass_kg = {mass_kg}: expected a positive mass (kg)")
        lift_mps2 = max_load_factor * gravity_mps2
        climb_mps2 = gravity_mps2 * math.sin(flight_path_rad)
        lift_gravity = gravity_mps2 * math.cos(flight_path_rad)
        return cls(along_min_mps2=-drag_n / mass_kg - climb_mps2,
                   along_max_mps2=(max_thrust_n - drag_n) / mass_kg - climb_mps2,
                   normal_min_mps2=-lift_gravity, normal_max_mps2=lift_mps2 * math.cos(corner_bank_rad) - lift_gravity,
                   lateral_max_mps2=lift_mps2 * math.sin(corner_bank_rad), max_bank_rad=max_bank_rad,
                   lift_gravity_mps2=lift_gravity)

    @property
    def has_bank_wedge(self) -> bool:
        return self.max_bank_rad < math.pi / 2

    def scaled(self, fraction: float) -> AccelerationEnvelope:
        """f·P = {f a : a ∈ P}: the part of the envelope the reference may use (0 < f ≤ 1). The
        wedge's apex moves with it (|a_l| ≤ tan φ_max (a_n + f g cos γ)), so f·P ⊂ P as 0 ∈ P."""
        if not 0.0 < fraction <= 1.0:
            raise ValueError(f"fraction = {fraction}: expected 0 < f ≤ 1")
        return AccelerationEnvelope(fraction * self.along_min_mps2, fraction * self.along_max_mps2,
                                    fraction * self.normal_min_mps2, fraction * self.normal_max_mps2,
                                    fraction * self.lateral_max_mps2, self.max_bank_rad, fraction * self.lift_gravity_mps2)

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) of (a_t, a_n, a_l)."""
        return (np.array([self.along_min_mps2, self.normal_min_mps2, -self.lateral_max_mps2]),
                np.array([self.along_max_mps2, self.normal_max_mps2, self.lateral_max_mps2]))

    def wedge_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """The bank wedge as rows n·(a_t, a_n, a_l) ≥ b with unit normals (none without a bank limit):
        sin φ a_n ∓ cos φ a_l ≥ −sin φ g cos γ."""
        if not self.has_bank_wedge:
            return np.zeros((0, 3)), np.zeros(0)
        s, c = math.sin(self.max_bank_rad), math.cos(self.max_bank_rad)
        bound = -s * self.lift_gravity_mps2
        return np.array([[0.0, s, -c], [0.0, s, c]]), np.array([bound, bound])

    def escape_mps2(self, across_only: bool = False) -> float:
        """The radius of the largest ball around a = 0 inside the envelope (0 if a = 0 is outside):
        the acceleration the aircraft can apply in every direction, whatever the barrier asks for.
        The facets' distances from 0 are the box's bounds and, for the wedge, g cos γ sin φ_max.
        across_only: the largest disc in the plane across the velocity (a_t = 0), for directions
        perpendicular to the flight path."""
        distances = [-self.normal_min_mps2, self.normal_max_mps2, self.lateral_max_mps2]
        if not across_only:
            distances += [-self.along_min_mps2, self.along_max_mps2]
        if self.has_bank_wedge:
            distances.append(self.lift_gravity_mps2 * math.sin(self.max_bank_rad))
        return max(0.0, min(distances))

    def contains(self, wind_acceleration_mps2, tolerance_mps2: float = 0.0) -> bool:
        """Whether (a_t, a_n, a_l) lies in the envelope, within `tolerance_mps2` on every facet."""
        x = np.asarray(wind_acceleration_mps2, dtype=float)
        lo, hi = self.box()
        normals, bounds = self.wedge_rows()
        return bool(np.all(x >= lo - tolerance_mps2) and np.all(x <= hi + tolerance_mps2)
                    and np.all(normals @ x >= bounds - tolerance_mps2))


def wind_axes(velocity_mps) -> np.ndarray:
    """R = [t̂ n̂ l̂] (3×3, columns along, lift-up, left) of a velocity; a_world = R a_wind.

    Flying vertically, where ẑ × t̂ vanishes, l̂ = north × t̂ normalised. A velocity of zero has no
    wind axes: ValueError."""
    v = np.asarray(velocity_mps, dtype=float)
    speed_mps = math.sqrt(float(v @ v))
    if not 0.0 < speed_mps < np.inf:
        raise ValueError(f"velocity_mps = {velocity_mps!r}: expected a finite, non-zero velocity (m/s)")
    tx, ty, tz = v / speed_mps
    horizontal = math.hypot(tx, ty)
    if horizontal > 1e-9:  # l̂ = ẑ × t̂/‖ẑ × t̂‖ = (−t_y, t_x, 0)/‖·‖, n̂ = t̂ × l̂
        lx, ly, lz = -ty / horizontal, tx / horizontal, 0.0
    else:  # l̂ = north × t̂/‖·‖ = (t_z, 0, −t_x)/‖·‖
        norm = math.hypot(tz, tx)
        lx, ly, lz = tz / norm, 0.0, -tx / norm
    return np.array([[tx, ty * lz - tz * ly, lx],
                     [ty, tz * lx - tx * lz, ly],
                     [tz, tx * ly - ty * lx, lz]])
