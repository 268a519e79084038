"""Algorithm 1 of paper 001: the corrected reference (p_ref, v_ref, a_ref) of one aircraft.

Each step, with the desired trajectory (p_d, v_d, a_d) at t_k and a velocity filter (the APF-CBF
`SafetyFilter` or the plain `ApfFilter`, which share one call):

    v_des     = v_d + k_r (p_d − p_ref)              pull the corrected reference back to p_d
    v_ref     = filter(p_i, v_des, neighbours, obstacles)
    a_ref     = (v_ref(t_k) − v_ref(t_{k−1}))/dt      differentiation
    p_ref    += v_ref dt                              integration, for t_{k+1}

Algorithm 1's first branch (every potential zero: p_ref = p_d, v_ref = v_d, a_ref = a_d) would
make p_ref jump back onto p_d the moment the aircraft leaves the last potential's band, a step
of the size of the avoidance manoeuvre in the tracking error. Here the reference returns to p_d
at the rate k_r (1/s) instead, through the same filter, and is p_d again, exactly, once it is
back within `rejoin_m` with the filter passing through: from then on (and from the start)
Algorithm 1's first branch holds to the bit. The filter sees the aircraft's own measured
position p_i (Algorithm 1's input) and the neighbours as this aircraft knows them.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .potentials import Spheres
from .safety_qp import PASS_THROUGH, FilterStatus, positive_finite

if TYPE_CHECKING:
    from .cone_correction import MovingSpheres


@dataclass(frozen=True)
class OwnState:
    """What Algorithm 1 may need of the aircraft it corrects the reference of: its measured position
    and velocity (m, m/s, ENU) and, for a filter that decides the acceleration, its acceleration
    envelope now (`envelope.AccelerationEnvelope`, from the plant; None where no filter reads it)."""

    position_m: np.ndarray
    velocity_mps: np.ndarray
    envelope: object = None


@dataclass(frozen=True)
class CorrectedReference:
    position_m: np.ndarray
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray
    corrected: bool  # False: the desired trajectory itself (Algorithm 1's first branch)


class PassThroughFilter:
    """The velocity filter of no collision avoidance: the desired velocity as it is, counted as
    pass-throughs, so Algorithm 1 without avoidance returns the desired trajectory itself."""

    def __init__(self):
        self.status = FilterStatus()

    def correct(self, _position_m, desired_velocity_mps, _neighbours, _obstacles, _neighbour_shares=None) -> np.ndarray:
        self.status.steps += 1
        self.status.pass_throughs += 1
        self.status.last = PASS_THROUGH
        return np.asarray(desired_velocity_mps, float)


class ReferenceCorrection:
    """`velocity_filter` has `correct(position_m, desired_velocity_mps, neighbours, obstacles,
    neighbour_shares)` and a `status.last` outcome. step_s: dt (s). return_gain_per_s: k_r. rejoin_m: see the module."""

    def __init__(self, velocity_filter, step_s: float, return_gain_per_s: float, rejoin_m: float = 1e-3):
        self.filter = velocity_filter
        self.step_s = positive_finite(step_s, "step_s", "a positive step (s)")
        self.return_gain_per_s = positive_finite(return_gain_per_s, "return_gain_per_s", "a positive rate (1/s)")
        self.rejoin_m = positive_finite(rejoin_m, "rejoin_m", "a positive distance (m)")
        self._position_m: np.ndarray | None = None  # p_ref(t_k) while corrected, else None (on p_d)
        self._velocity_mps: np.ndarray | None = None  # v_ref of the previous call (v_d there while on p_d)

    @property
    def status(self):
        return self.filter.status

    def correct_for(self, own: OwnState, desired, neighbours: MovingSpheres, obstacles: Spheres, neighbour_shares=None) -> CorrectedReference:
        """Algorithm 1's common call (see `cone_correction.ConeReferenceCorrection.correct_for`); the
        velocity filters read the neighbours' positions only."""
        return self.correct(own.position_m, desired, neighbours.spheres, obstacles, neighbour_shares)

    def correct(self, position_m, desired, neighbours: Spheres, obstacles: Spheres, neighbour_shares=None) -> CorrectedReference:
        """`desired`: the desired trajectory's sample at t_k (position_m, velocity_mps, acceleration_mps2);
        the bodies and shares as `SafetyFilter.correct` takes them."""
        p_d, v_d, a_d = (np.asarray(x, float) for x in (desired.position_m, desired.velocity_mps, desired.acceleration_mps2))
        on_desired = self._position_m is None
        p_ref = p_d if on_desired else self._position_m
        v_des = v_d + self.return_gain_per_s * (p_d - p_ref)
        v_ref = self.filter.correct(position_m, v_des, neighbours, obstacles, neighbour_shares)
        passed = self.filter.status.last == PASS_THROUGH
        if passed and (on_desired or np.linalg.norm(p_d - p_ref) < self.rejoin_m):
            self._position_m, self._velocity_mps = None, v_d
            return CorrectedReference(p_d, v_d, a_d, False)
        v_prev = v_d if self._velocity_mps is None else self._velocity_mps
        a_ref = (v_ref - v_prev) / self.step_s
        self._position_m, self._velocity_mps = p_ref + v_ref * self.step_s, v_ref
        return CorrectedReference(p_ref, v_ref, a_ref, True)
