"""The layers' certificate (`layers.plan_layers`): every pair of committed references and every
reference-obstacle pair measured continuously between samples over the whole run, before anything
flies; a plan that falls short is refused naming the pair, the time and the likely reason."""
from __future__ import annotations

import numpy as np

from .potentials import Spheres


class LayerCertificateError(ValueError):
    """The layers cannot keep a pair or an obstacle clear in this scenario (`plan_layers`)."""



def segment_minimum(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """min over s ∈ [0, 1] of ‖start + s (end − start)‖, row by row."""
    step = end - start
    squared = np.einsum("ij,ij->i", step, step)
    s = np.clip(-np.einsum("ij,ij->i", start, step) / np.where(squared > 0.0, squared, 1.0), 0.0, 1.0)
    return np.linalg.norm(start + s[:, None] * step, axis=1)


def separation_margins(positions_m: np.ndarray, ids, horizontal_m: float, vertical_m: float, step_s: float) -> np.ndarray:
    """The smallest separation margin of each aircraft's reference per step (N×(K+1), m): over its
    pairs and the two steps beside it, the larger of (horizontal distance − `horizontal_m`) and
    (vertical distance − `vertical_m`), each the least over the step (continuous between
    samples); LayerCertificateError at the first pair with a negative margin."""
    n, samples = positions_m.shape[:2]
    smallest = np.full((n, samples), np.inf)
    for i, j in zip(*np.triu_indices(n, 1)):
        offsets = positions_m[i] - positions_m[j]
        across = segment_minimum(offsets[:-1, :2], offsets[1:, :2]) - horizontal_m
        up, later = offsets[:-1, 2], offsets[1:, 2]
        vertical = np.where(up * later <= 0.0, 0.0, np.minimum(np.abs(up), np.abs(later))) - vertical_m
        margin = np.maximum(across, vertical)
        short = np.flatnonzero(margin < 0.0)
        if len(short):
            k = int(short[0])
            raise LayerCertificateError(
                f"the layers cannot keep {ids[i]} and {ids[j]} apart: at t = {k * step_s:.2f} s their references are "
                f"{across[k] + horizontal_m:.2f} m apart across and {vertical[k] + vertical_m:.2f} m up and down (required "
                f"{horizontal_m:.2f} m or {vertical_m:.2f} m); an encounter before the move time, more aircraft than the layers "
                f"hold, or an obstacle manoeuvre into a neighbour's lane")
        per_step = np.minimum(np.append(margin, np.inf), np.append(np.inf, margin))
        smallest[i], smallest[j] = np.minimum(smallest[i], per_step), np.minimum(smallest[j], per_step)
    return smallest


def certify_obstacles(horizontal_m: np.ndarray, obstacles: Spheres, required_m: np.ndarray, ids, step_s: float) -> None:
    for o in range(len(obstacles)):
        for i in range(len(horizontal_m)):
            offsets = horizontal_m[i] - obstacles.centres_m[o, :2]
            d = segment_minimum(offsets[:-1], offsets[1:])
            short = np.flatnonzero(d < required_m[o])
            if len(short):
                k = int(short[0])
                raise LayerCertificateError(
                    f"the layers cannot keep {ids[i]} clear of obstacle {o + 1}: its reference comes {d[k]:.2f} m from the "
                    f"obstacle's axis at t = {k * step_s:.2f} s (required {required_m[o]:.2f} m); a gate narrower than two cones, "
                    f"or two obstacles at once")
