"""The two barriers the collision cone (`collision_cone`) was chosen against, behind its `rows` call,
so that one filter (`cone_correction.ConeReferenceCorrection`) runs all three on the same cases
(`bench/safety_cone_study.py` prints the numbers; the module docstring of `collision_cone` says why
the cone won).

Both use the relative state p = p_i − p_k, v = v_i − v_k, the radius r (m), the share s and the
escape acceleration A of `collision_cone`, and the linear class-K function α(h) = γ h:

- `TayalCone`, C3BF (Tayal, Thontepu et al.): h = ⟨p, v⟩ + ‖v‖ √(‖p‖² − r²), whose zero set is the
  collision cone. With ∇_p h = v + ‖v‖ p/√(‖p‖² − r²) and ∇_v h = p + √(‖p‖² − r²) v̂, the row is
  ∇_v h · a_i ≥ s (−γ h − ∇_p h · v). Activated like the cone (τ ≤ τ_on or d ≤ R_near, approaching),
  so that the comparison is of the barrier alone.
- `BrakingBarrier` (Wang, Ames & Egerstedt, T-RO 2017): h = √(2 ā (‖p‖ − r)) + ⟨p̂, v⟩ with the
  relative deceleration ā = A/s the pair (s = ½: both aircraft, 2A) or the aircraft alone (s = 1)
  can apply along the line of sight. ḣ = ā ḋ/√(2ā(‖p‖ − r)) + (‖v‖² − ḋ²)/‖p‖ + ⟨p̂, a_i − a_k⟩
  with ḋ = ⟨p̂, v⟩; the row is ⟨p̂, a_i⟩ ≥ s (−γ h − ā ḋ/√(·) − (‖v‖² − ḋ²)/‖p‖), active whenever
  the body approaches (ḋ < 0), as the paper's certificates are global.

Inside r, where the square roots vanish, they are held at 1e-6 (m or m/s) so that the rows stay
finite (the comparison counts what happens there, it does not need a meaning for it).
"""
from __future__ import annotations

import numpy as np

from .collision_cone import BarrierRows, CollisionCone

ROOT_FLOOR = 1e-6


def _norms(vectors: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("ij,ij->i", vectors, vectors))


class TayalCone:
    """C3BF rows (module docstring); `activation` is the cone whose activation rule they share."""

    def __init__(self, decay_rate_per_s: float, activation: CollisionCone):
        self.decay_rate_per_s = decay_rate_per_s
        self.activation = activation

    def rows(self, offsets_m, relative_velocities_mps, cone_radius_m, share, escape_mps2) -> BarrierRows:
        p = np.asarray(offsets_m, dtype=float).reshape(-1, 3)
        v = np.asarray(relative_velocities_mps, dtype=float).reshape(-1, 3)
        speed = _norms(v)
        root = np.sqrt(np.maximum(np.einsum("ij,ij->i", p, p) - np.asarray(cone_radius_m) ** 2,
                                  ROOT_FLOOR ** 2))
        along = np.einsum("ij,ij->i", p, v)
        h = along + speed * root
        gradient_v = p + (root / np.where(speed > 0.0, speed, 1.0))[:, None] * v
        drift = speed ** 2 + speed * along / root
        norms = _norms(gradient_v)
        norms = np.where(norms > 0.0, norms, 1.0)
        bounds = share * (-self.decay_rate_per_s * h - drift) / norms
        active = self.activation.rows(p, v, cone_radius_m, share, escape_mps2).active
        return BarrierRows(active, h, gradient_v / norms[:, None], bounds)


class BrakingBarrier:
    """Wang-Ames-Egerstedt rows (module docstring)."""

    def __init__(self, decay_rate_per_s: float):
        self.decay_rate_per_s = decay_rate_per_s

    def rows(self, offsets_m, relative_velocities_mps, cone_radius_m, share, escape_mps2) -> BarrierRows:
        p = np.asarray(offsets_m, dtype=float).reshape(-1, 3)
        v = np.asarray(relative_velocities_mps, dtype=float).reshape(-1, 3)
        distance = _norms(p)
        line_of_sight = p / distance[:, None]
        closing = np.einsum("ij,ij->i", line_of_sight, v)
        deceleration = np.asarray(escape_mps2, float) / np.asarray(share, float)
        root = np.sqrt(np.maximum(2.0 * deceleration * (distance - cone_radius_m), ROOT_FLOOR ** 2))
        h = root + closing
        drift = deceleration * closing / root + (np.einsum("ij,ij->i", v, v) - closing ** 2) / distance
        bounds = share * (-self.decay_rate_per_s * h - drift)
        return BarrierRows(closing < 0.0, h, line_of_sight, bounds)
