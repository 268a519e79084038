"""Paper 001's onboard guidance of one aircraft, behind the `command(t, state, neighbours,
broadcast)` call of the skeleton's tracker (Fig. 3 of the paper):

    desired (p_d, v_d, a_d)  →  Algorithm 1 (APF-CBF or APF)  →  (p_ref, v_ref, a_ref)
    the trigger decides whether to broadcast, from the state and the correction p_ref − p_d
    (p_ref, v_ref, a_ref), ŵ, neighbours' errors  →  sliding-mode law (eq. 40)  →  a  →  u = B⁻¹(a + E)
    observer (eq. 19-20) ← measured position, known acceleration B u − E of the command flown

The neighbours are what this aircraft's table holds (their broadcasts, estimated forward by the
receivers' estimator), in roster order; the same numbers feed the safety filter (their positions)
and the consensus errors. A neighbour's error is taken, as eq. 32 takes it, against its corrected
reference: e_j = p̂_j − p_d,j(t) − (p_ref,j − p_d,j)(t_k), its correction travelling in its
broadcast. So an aircraft that avoids, and tracks its corrected reference, does not drag the
others along; and with the `reference_offset` estimator e_j is exactly the paper's event-sampled
e_j(t_k). The aircraft's own errors are against its corrected reference too: measured every step,
or (`sampled_errors`) held from its last broadcast, e_i(t_k), as eq. 40 writes them. ŵ at step k
is the observer's estimate propagated from step k−1, the latest it can have before the command of
k.
"""
from __future__ import annotations

from typing import Callable, Mapping, Optional, Sequence

import numpy as np

from collision_avoidance import CorrectedReference, MovingSpheres, OwnState, Spheres
from event_comm import Correction

from .references import Reference
from .sliding_mode import NeighbourError, SlidingModeTracker

Broadcast = Callable[[Correction, Optional[np.ndarray], bool], bool]
"""The gate's decision at this step: called once, with the reference correction, ŵ (None
without observer) and whether the report must go whatever the trigger says; True when the
aircraft broadcasts."""


class FormationGuidance:
    """neighbour_shares: the part of each pair's barrier this aircraft takes (½ when the neighbour
    hears it too, else 1). observer: None for a controller without disturbance estimate (ŵ = 0).
    sampled_errors: eq. 40 on the own errors of the last broadcast (see the module docstring).
    reads_envelope: the correction decides the acceleration: it reads the aircraft's acceleration
    envelope and the step's feed-forward from the next desired sample.
    protects_references: the correction protects the neighbours' corrected references: each is its desired
    trajectory plus the correction it last broadcast, predicted forward by the return law
    (`predicted_correction`; every aircraft of a scenario runs the same filter settings), and the
    aircraft broadcasts whenever its correction departs from that prediction by more than the
    filter's sharing tolerance (`departs_from`), whatever its trigger says."""

    def __init__(self, plant, reference: Reference, neighbour_references: Mapping[str, Reference],
                 neighbour_weights: Mapping[str, float], neighbour_shares: Mapping[str, float], neighbour_radius_m: float,
                 tracker: SlidingModeTracker, correction, obstacles: Spheres, observer, step_s: float,
                 sampled_errors: bool = False, reads_envelope: bool = False, protects_references: bool = False):
        self.plant = plant
        self.reference = reference
        self.neighbour_references = dict(neighbour_references)
        self.neighbour_weights = dict(neighbour_weights)
        self.neighbour_shares = dict(neighbour_shares)
        self.neighbour_radius_m = neighbour_radius_m
        self.tracker = tracker
        self.correction = correction
        self.obstacles = obstacles
        self.observer = observer
        self.step_s = step_s
        self.sampled_errors = sampled_errors
        self.reads_envelope = reads_envelope or protects_references
        self.protects_references = protects_references
        self.held_errors: Optional[tuple[np.ndarray, np.ndarray]] = None
        self.shared: Optional[tuple[float, Correction]] = None  # (t_k, correction) of the last broadcast
        self.last_reference: Optional[CorrectedReference] = None

    @property
    def disturbance_estimate(self) -> np.ndarray:
        return np.zeros(3) if self.observer is None else self.observer.estimate.disturbance_mps2

    def command(self, t: float, state: np.ndarray, neighbours: Sequence, broadcast: Broadcast) -> np.ndarray:
        own = self.plant.kinematics(state)
        desired = self.reference.sample(t)
        # the acceleration-level filter reads the envelope and the step's feed-forward from the next sample
        envelope, ahead = ((self.plant.acceleration_envelope(state), {"desired_next": self.reference.sample(t + self.step_s)})
                           if self.reads_envelope else (None, {}))
        reference = self.correction.correct_for(OwnState(own.position_m, own.velocity_mps, envelope), desired,
                                                self._bodies(t, neighbours), self.obstacles,
                                                [self.neighbour_shares[n.sender] for n in neighbours], **ahead)
        correction = Correction(reference.position_m - desired.position_m, reference.velocity_mps - desired.velocity_mps,
                                reference.acceleration_mps2 - desired.acceleration_mps2)
        errors = (own.position_m - reference.position_m, own.velocity_mps - reference.velocity_mps)
        fired = broadcast(correction, None if self.observer is None else self.disturbance_estimate, self._must_share(t, correction))
        if fired:
            self.shared = (t, correction)
        if fired or not self.sampled_errors or self.held_errors is None:
            self.held_errors = errors
        position_error, velocity_error = self.held_errors
        acceleration = self.tracker.acceleration(position_error, velocity_error, reference.acceleration_mps2, self.disturbance_estimate,
                                                 self._neighbour_errors(t, neighbours))
        command = self.plant.command_for(state, reference.velocity_mps, acceleration)
        if self.observer is not None:
            self.observer.step(own.position_m, self.plant.known_acceleration(state, command), self.step_s)
        self.last_reference = reference
        return command

    def _must_share(self, t: float, correction: Correction) -> bool:
        """Whether the receivers' prediction of this aircraft's corrected reference (from its last
        broadcast) is off by more than the filter's tolerance: only where references are protected."""
        if not self.protects_references:
            return False
        if self.shared is None:
            return True
        then, c = self.shared
        return self.correction.departs_from((c.position_m, c.velocity_mps, c.acceleration_mps2), round((t - then) / self.step_s),
                                            correction.position_m, correction.velocity_mps)

    def _bodies(self, t: float, neighbours: Sequence) -> MovingSpheres:
        """The neighbours the filter keeps clear of: as estimated, or their corrected references;
        a stale neighbour's sphere grows by its uncertainty radius (event_comm's `NeighbourTable`)."""
        states = [self._neighbour_reference(t, n) if self.protects_references else (n.position_m, n.velocity_mps) for n in neighbours]
        return MovingSpheres(np.array([p for p, _ in states], dtype=float).reshape(-1, 3),
                             np.array([v for _, v in states], dtype=float).reshape(-1, 3),
                             np.array([self.neighbour_radius_m + n.uncertainty_m for n in neighbours], dtype=float))

    def _neighbour_reference(self, t: float, n) -> tuple[np.ndarray, np.ndarray]:
        """(p_ref, v_ref) of a neighbour at t: p_d(t) plus its last broadcast correction, predicted
        over the report's age; p_d(t) while it corrected nothing."""
        desired = self.neighbour_references[n.sender].sample(t)
        c = n.correction
        if not c.active:
            return desired.position_m, desired.velocity_mps
        steps = round(n.age_s / self.step_s)
        c_p, c_v = self.correction.predicted_correction(c.position_m, c.velocity_mps, c.acceleration_mps2, steps)
        return desired.position_m + c_p, desired.velocity_mps + c_v

    def _neighbour_errors(self, t: float, neighbours: Sequence) -> list[NeighbourError]:
        errors = []
        for n in neighbours:
            desired = self.neighbour_references[n.sender].sample(t)
            errors.append(NeighbourError(self.neighbour_weights[n.sender], n.position_m - desired.position_m - n.correction.position_m,
                                         n.velocity_mps - desired.velocity_mps - n.correction.velocity_mps))
        return errors

    def diagnostics(self) -> dict[str, object]:
        """Reference-correction and observer state for /uavK/diagnostics."""
        status = self.correction.status
        w_hat = self.disturbance_estimate
        out = {"filter_steps": status.steps, "pass_throughs": status.pass_throughs, "qp_solves": status.solves,
               "qp_fallbacks": status.fallbacks, "filter_last": status.last, "barrier": status.barrier,
               "reference_corrected": bool(self.last_reference is not None and self.last_reference.corrected)}
        for name in ("engaged_steps", "envelope_exits"):  # the layers' own counts (`collision_avoidance.layers`)
            if hasattr(status, name):
                out[name] = getattr(status, name)
        out.update({f"disturbance_estimate_{axis}_mps2": float(v) for axis, v in zip("xyz", w_hat)})
        return out
