"""The communication graph as the formation controller sees it (paper 001 §2, eq. 32-34).

In-edges w_ij > 0 (aircraft i hears j) give the Laplacian L = D − W with D = diag(Σ_j w_ij); the
pinning gains b_i > 0 mark the aircraft that know the formation's reference directly, B = diag(b).
The consensus error ē = ((L + B) ⊗ I₃) e drives every tracking error to zero only if L + B is
nonsingular, which holds exactly when every aircraft is reached by a directed path from a pinned
aircraft: the graph augmented with a virtual leader that talks to the pinned aircraft contains a
spanning tree rooted at that leader.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

InEdges = Mapping[str, Sequence[tuple[str, float]]]
"""receiver → ((sender, weight w_ij), ...)"""


def laplacian_plus_pinning(ids: Sequence[str], in_edges: InEdges, pinning: Mapping[str, float]) -> np.ndarray:
    """L + B in the order of `ids`."""
    index = {a: i for i, a in enumerate(ids)}
    matrix = np.zeros((len(ids), len(ids)))
    for receiver, edges in in_edges.items():
        i = index[receiver]
        for sender, weight in edges:
            matrix[i, index[sender]] -= weight
            matrix[i, i] += weight
    for i, aircraft in enumerate(ids):  # B over every aircraft, also those without in-edges
        matrix[i, i] += pinning.get(aircraft, 0.0)
    return matrix


def unreached_from_pinned(ids: Sequence[str], in_edges: InEdges, pinning: Mapping[str, float]) -> list[str]:
    """The aircraft no directed path leads to from a pinned aircraft (empty: a spanning tree exists)."""
    out_edges: dict[str, list[str]] = {a: [] for a in ids}
    for receiver, edges in in_edges.items():
        for sender, _weight in edges:
            out_edges[sender].append(receiver)
    reached = {a for a in ids if pinning.get(a, 0.0) > 0.0}
    frontier = list(reached)
    while frontier:
        for receiver in out_edges[frontier.pop()]:
            if receiver not in reached:
                reached.add(receiver)
                frontier.append(receiver)
    return [a for a in ids if a not in reached]


@dataclass(frozen=True)
class Theorem3Check:
    """Paper 001 Theorem 3's gain condition σ̲(N)σ̲(Q) > 3/2, N = P (L + B).

    The proof's Lyapunov function ½ S̃ᵀ (P ⊗ I₃) S̃ needs P (positive diagonal) with P (L + B)
    positive definite in its symmetric part; the text does not give P. For a nonsingular M-matrix
    L + B the standard construction is v = (L + B)⁻¹ 1, w = (L + B)⁻ᵀ 1 (both positive) and
    P = diag(w_i / v_i), which makes P (L + B) + (L + B)ᵀ P positive definite (e.g. Qu, Cooperative
    Control of Dynamical Systems, 2009, ch. 4); taken here. With every aircraft pinned at b = 1 on
    a balanced graph (a ring, a complete graph) v = w = 1 and P = I. The theorem's other
    conditions, σ̲(Γ)σ̲(H)σ̲(Λ) > 0 and ν > 0, hold for any positive gains; condition (28) on J_i
    involves bounds of the closed loop (S_max, ẽ_max) that are not known beforehand and is not
    checked."""

    sigma_n: float
    sigma_q: float
    weights_p: np.ndarray  # the diagonal of P

    @property
    def product(self) -> float:
        return self.sigma_n * self.sigma_q

    @property
    def holds(self) -> bool:
        return self.product > 1.5

    def describe(self) -> str:
        verdict = "holds" if self.holds else f"does not hold: σ̲(Q) would have to exceed {1.5 / self.sigma_n:.3g}/s"
        return (f"Theorem 3: σ̲(N)σ̲(Q) = {self.sigma_n:.4g} · {self.sigma_q:.4g} = {self.product:.4g} against 3/2 "
                f"(N = P (L + B), P = diag(w/v), v = (L + B)⁻¹ 1, w = (L + B)⁻ᵀ 1); {verdict}")


def theorem3_check(ids: Sequence[str], in_edges: InEdges, pinning: Mapping[str, float], reaching_per_s) -> Theorem3Check:
    """The check for a graph and the diagonal of Q (1/s); L + B must be nonsingular."""
    matrix = laplacian_plus_pinning(ids, in_edges, pinning)
    ones = np.ones(len(ids))
    weights = np.linalg.solve(matrix.T, ones) / np.linalg.solve(matrix, ones)
    sigma_n = float(np.linalg.svd(np.diag(weights) @ matrix, compute_uv=False).min())
    return Theorem3Check(sigma_n, float(np.min(reaching_per_s)), weights)
