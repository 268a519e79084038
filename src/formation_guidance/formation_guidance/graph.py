"""The communication graph as the formation controller sees it (paper 001 §2, eq. 32-34).

In-edges w_ij > 0 (aircraft i hears j) give the Laplacian L = D − W with D = diag(Σ_j w_ij); the
pinning gains b_i > 0 mark the aircraft that know the formation's reference directly, B = diag(b).
The consensus error ē = ((L + B) ⊗ I₃) e drives every tracking error to zero only if L + B is
nonsingular, which holds exactly when every aircraft is reached by a directed path from a pinned
aircraft: the graph augmented with a virtual leader that talks to the pinned aircraft contains a
spanning tree rooted at that leader.
"""
from __future__ import annotations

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
