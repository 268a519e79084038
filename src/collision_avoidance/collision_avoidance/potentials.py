"""Repulsive potentials between an aircraft and the bodies it must keep clear of.

Two potentials, both of the centre-to-centre distance d = ||p_i − c|| (m) and both with their
closed-form gradient with respect to the aircraft's own position p_i (world frame, m):

- the log-type potential Φ of paper 001 §3.2 (the APF-CBF reference correction), which lives on
  the band r̲ < d ≤ r̄ of a `Shell` and is zero beyond it;
- the FIRAS potential U of paper 000 eq. (2), used by the plain APF baseline.

Aircraft and obstacles are both spheres (`Spheres`): the paper's minimum safe distance is
r̲ = ε_min (r_i + r_j) for a pair of aircraft and r̲ = ε_min (r_i + r_o) for an aircraft and an
obstacle, and the outer boundary is r̄ = ε_max (·) with the same sum of radii (`SafetyMargins`).
Every function here is vectorised over the k bodies.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def all_finite(values: np.ndarray) -> bool:
    """Whether every entry of a float array is finite: `np.isfinite(values).all()`, read as Python
    floats (the same verdict, in a fraction of the time on the few numbers checked every step)."""
    return all(map(math.isfinite, values.ravel().tolist()))


@dataclass(frozen=True)
class Spheres:
    """k bodies to keep clear of: centres (k×3, m, world frame) and radii (k, m).

    Neighbouring aircraft (positions from their broadcasts) and obstacles alike.
    """

    centres_m: np.ndarray
    radii_m: np.ndarray

    def __post_init__(self):
        centres = np.asarray(self.centres_m, dtype=float)
        centres = centres.reshape(0, 3) if centres.size == 0 else centres
        radii = np.asarray(self.radii_m, dtype=float).reshape(-1)
        if centres.ndim != 2 or centres.shape[1] != 3:
            raise ValueError(f"sphere centres of shape {centres.shape}: expected k×3 (m)")
        if len(radii) != len(centres):
            raise ValueError(f"{len(centres)} centres but {len(radii)} radii: expected one radius per centre")
        if not all_finite(centres):
            raise ValueError("sphere centres must be finite numbers (m)")
        if not all(0.0 < r < math.inf for r in radii.tolist()):
            raise ValueError(f"sphere radii {radii}: expected finite numbers > 0 (m)")
        object.__setattr__(self, "centres_m", centres)
        object.__setattr__(self, "radii_m", radii)

    @classmethod
    def none(cls) -> Spheres:
        return cls(np.zeros((0, 3)), np.zeros(0))

    def __len__(self) -> int:
        return len(self.radii_m)


@dataclass(frozen=True)
class SafetyMargins:
    """ε_min and ε_max of paper 001 §3.2, with 1 < ε_min < ε_max.

    For a body of radius r_j and an aircraft of radius r_i, the minimum safe distance (centre to
    centre) is r̲ = ε_min (r_i + r_j) and the potential's outer boundary is r̄ = ε_max (r_i + r_j).
    The paper also asks r̄ to be smaller than the desired spacing in the formation, so that flying
    the formation does not itself trigger avoidance; that is a property of the scenario.
    """

    eps_min: float
    eps_max: float

    def __post_init__(self):
        if not 1.0 < self.eps_min < self.eps_max < np.inf:
            raise ValueError(f"eps_min = {self.eps_min}, eps_max = {self.eps_max}: expected 1 < eps_min < eps_max")

    def shells(self, own_radius_m: float, radii_m) -> tuple[np.ndarray, np.ndarray]:
        """(r̲, r̄) in m for each body of radius `radii_m` around an aircraft of `own_radius_m`."""
        reach_m = own_radius_m + np.asarray(radii_m, dtype=float)
        return self.eps_min * reach_m, self.eps_max * reach_m


def log_potential(distance_m, inner_m, outer_m):
    """Φ(d) of paper 001 §3.2 (the equations of Φ(d_i,j) and Φ(d_i,k); no number survives the OCR).

        Φ(d) = ln((d − r̲)/Δr) + (r̄ − d)/(d − r̲)   for r̲ < d ≤ r̄,   Δr = r̄ − r̲,
        Φ(d) = 0                                   for d > r̄,
        Φ(d) = +∞                                  for d ≤ r̲.

    Interpretation: the OCR kept the symbols "ln d−r̲ r̄−r̲ + r̄−d d−r̲" without operators. Read as
    above, Φ meets both conditions of the paper (Φ → +∞ as d → r̲ because (r̄ − d)/(d − r̲) beats
    the logarithm, Φ(r̄) = 0) and its derivative is exactly the paper's legible gradient
    (d − r̄)/(d − r̲)² (see `log_potential_gradient`). That derivative vanishes at r̄, so Φ is C¹
    across the outer boundary. The paper writes "0 otherwise" also for d ≤ r̲; physically a pair
    inside its minimum safe distance has infinite potential, and this function says so.
    Vectorised: the arguments broadcast against each other.
    """
    d, inner, outer = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (distance_m, inner_m, outer_m)))
    phi = np.zeros(d.shape)
    band = (d > inner) & (d < outer)
    gap_m = d[band] - inner[band]
    width_m = outer[band] - inner[band]
    phi[band] = np.log(gap_m / width_m) + (width_m - gap_m) / gap_m
    phi[d <= inner] = np.inf
    return phi[()]


def log_potential_gradient(position_m, centres_m, inner_m, outer_m) -> np.ndarray:
    """∇_{p_i} Φ(||p_i − c_k||) for k bodies (k×3, 1/m), paper 001 §3.2:

        ∇Φ = (d − r̄)/(d − r̲)² · (p_i − c)/d   for r̲ < d ≤ r̄,   0 for d > r̄.

    It points towards the body (Φ decreases away from it). The OCR shows a stray "α" in front of
    the obstacle version; with it the gradient would not be the derivative of the potential it
    belongs to, so it is read as a lost symbol and dropped. Inside the minimum safe distance
    (d ≤ r̲) Φ is infinite and has no gradient: ValueError. The safety filter does not need one
    there, it uses the barrier form (`safety_qp.pair_barriers`), which stays finite.
    """
    offsets_m, distances_m = _offsets(position_m, centres_m)
    inner, outer = np.broadcast_arrays(np.asarray(inner_m, dtype=float), np.asarray(outer_m, dtype=float))
    if np.any(distances_m <= inner):
        raise ValueError("a body is within its minimum safe distance r̲: "
                         "the potential is infinite there and has no gradient")
    slope = np.where(distances_m < outer, (distances_m - outer) / (distances_m - inner) ** 2, 0.0)
    return (slope / distances_m)[:, None] * offsets_m


def firas_potential(distance_m, gain, influence_m):
    """FIRAS potential of paper 000 eq. (2): U = ½ k (1/d − 1/d₀)² for d ≤ d₀, 0 beyond.

    d is the centre-to-centre distance (m), d₀ the radius of the "danger zone" (m); U is in
    units of k/m². Vectorised; d must be > 0.
    """
    d = np.asarray(distance_m, dtype=float)
    excess = np.where(d <= influence_m, 1.0 / d - 1.0 / influence_m, 0.0)
    return (0.5 * gain * excess ** 2)[()]


def firas_gradient(position_m, centres_m, gain, influence_m) -> np.ndarray:
    """∇_{p_i} U for k bodies (k×3, units of k/m³): −k (1/d − 1/d₀) / d² · (p_i − c)/d for d ≤ d₀.

    `influence_m` may be one d₀ or one per body. A body at the aircraft's own position (d = 0)
    has no direction to repel along: ValueError.
    """
    offsets_m, distances_m = _offsets(position_m, centres_m)
    if np.any(distances_m == 0.0):
        raise ValueError("a body sits exactly at the aircraft's position: the FIRAS gradient has no direction there")
    excess = np.where(distances_m <= influence_m, 1.0 / distances_m - 1.0 / np.asarray(influence_m, dtype=float), 0.0)
    return (-gain * excess / distances_m ** 3)[:, None] * offsets_m


def _offsets(position_m, centres_m) -> tuple[np.ndarray, np.ndarray]:
    """p_i − c_k (k×3) and their lengths (k)."""
    offsets_m = np.asarray(position_m, dtype=float) - np.asarray(centres_m, dtype=float).reshape(-1, 3)
    return offsets_m, np.sqrt(np.einsum("ij,ij->i", offsets_m, offsets_m))
