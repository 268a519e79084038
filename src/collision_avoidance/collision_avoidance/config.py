"""The `collision_avoidance:` and `obstacles:` sections of a scenario, and the reference correction
(Algorithm 1 around the chosen filter) built from them.

    collision_avoidance:
      method: apf_cbf                 # apf_cbf (paper 001 §3.2), apf (its baseline) or none
      aircraft_radius_m: 1.5          # r_i: r̲ = ε_min (r_i + r_j), r̄ = ε_max (r_i + r_j)
      pair_margins: {eps_min: 3.0, eps_max: 5.0}
      obstacle_margins: {eps_min: 3.0, eps_max: 30.0}
      reference_limits: {max_speed_mps: 260, min_airspeed_mps: 190, max_accel_mps2: 40}
      return_gain_per_s: 0.5          # k_r of Algorithm 1's return to p_d
      apf_cbf: {pair_delta: 0.3, obstacle_delta: 0.1, decay_rate_per_s: 1.0}
      apf: {gain_m4ps: 2.0e8}
      cone_cbf: {reference_fraction: 0.8, lag_allowance_m: 3.0}
      layered: {lag_allowance_m: 6.0}  # altitude layers over committed references (`layers`)

    collision_avoidance:              # paper 000, for guidance.type circular_formation
      method: apffcm                  # apffcm (Sub-algorithms 1-4 with (5)/(6)) or standard_apf (its Fig. 1 baseline)
      apffcm: {danger_radius_m: 100, overtake_threshold_m2: 5.0e3, repulsion_gain_m4ps: 1.0e7, path_weight: 0.5,
               speed_rule: switched}
      standard_apf: {danger_radius_m: 100, repulsion_gain_m4ps: 1.0e7, path_weight: 0.5}

Only the parameters of the method in use are required; `--avoidance` may switch to another
method whose section is given. The reference corrections of paper 001 (apf_cbf, apf, cone_cbf)
also need the aircraft radius, both margins, the reference limits and k_r; paper 000's rotational
fields (apffcm, standard_apf) need only their own section. With method `none` the radius and
margins, when given, still define r̲, which the statistics measure clearances against; without
them the file gives its `safety_distance_m`.
"""
from __future__ import annotations

from typing import Annotated, Literal, Optional, get_args

from pydantic import BaseModel, ConfigDict, Field, Strict, model_validator

from .apf import ApfFilter
from .apffcm import Apffcm, CircularAvoidanceParams, RotationalAvoidance, StandardApf
from .collision_cone import CollisionCone, ConeSettings
from .cone_correction import ConeReferenceCorrection, ReturnGains, SafetyEnvelope
from .layers import LayerSettings
from .correction import PassThroughFilter, ReferenceCorrection
from .potentials import SafetyMargins
from .safety_qp import BarrierSettings, ReferenceLimits, SafetyFilter


class Config(BaseModel):
    """A scenario-file section: numbers are numbers (no strings, no booleans), finite, and no key
    is unknown."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


Vector3 = Annotated[tuple[float, float, float], Strict(False)]
Method = Literal["apf_cbf", "apf", "cone_cbf", "layered", "apffcm", "standard_apf", "none"]
METHODS: tuple[str, ...] = get_args(Method)
REFERENCE_CORRECTIONS: tuple[str, ...] = ("apf_cbf", "apf", "cone_cbf", "layered")
"""Paper 001's family: Algorithm 1 corrects the reference the sliding-mode guidance tracks."""
CIRCULAR_METHODS: tuple[str, ...] = ("apffcm", "standard_apf")
"""Paper 000's family: course and speed on top of the circular formation's orbit following."""
CORRECTION_FIELDS = ("aircraft_radius_m", "pair_margins", "obstacle_margins", "reference_limits", "return_gain_per_s")
"""What the reference corrections need beyond their own section."""


class ObstacleConfig(Config):
    center_m: Vector3 = Field(description="centre (ENU, m)")
    radius_m: float = Field(gt=0.0, description="r_o, the body's radius (m)")


class MarginsConfig(Config):
    """Paper 001 §3.2: r̲ = ε_min (r_i + r_k) is the minimum safe distance, r̄ = ε_max (r_i + r_k)
    where the potential starts."""

    eps_min: float = Field(gt=1.0, description="ε_min > 1: r̲ lies outside the bodies")
    eps_max: float = Field(description="ε_max > ε_min")

    @model_validator(mode="after")
    def _ordered(self):
        if not self.eps_max > self.eps_min:
            raise ValueError(f"eps_max = {self.eps_max}: expected a number > eps_min = {self.eps_min}")
        return self

    @property
    def margins(self) -> SafetyMargins:
        return SafetyMargins(self.eps_min, self.eps_max)


class ReferenceLimitsConfig(Config):
    max_speed_mps: float = Field(gt=0.0, description="|v_x|, |v_y|, |v_z| of the corrected reference (m/s)")
    min_airspeed_mps: float = Field(ge=0.0, description="‖v_ref‖, linearised about the direction of flight (m/s; 0: none)")
    max_accel_mps2: float = Field(gt=0.0, description="per axis and step, of the corrected reference (m/s²)")

    @model_validator(mode="after")
    def _ordered(self):
        if not self.max_speed_mps > self.min_airspeed_mps:
            raise ValueError(f"max_speed_mps = {self.max_speed_mps}: expected a speed above min_airspeed_mps = {self.min_airspeed_mps}")
        return self

    def limits(self, step_s: float) -> ReferenceLimits:
        return ReferenceLimits(self.max_speed_mps, self.min_airspeed_mps, self.max_accel_mps2, step_s)


class ApfCbfConfig(Config):
    pair_delta: float = Field(gt=0.0, lt=1.0, description="δ of h = 1/(1 + Φ) − δ for aircraft pairs")
    obstacle_delta: float = Field(gt=0.0, lt=1.0, description="δ for obstacles")
    decay_rate_per_s: float = Field(gt=0.0, description="γ of α(h) = γ h (1/s)")


class ApfConfig(Config):
    gain_m4ps: float = Field(gt=0.0, description="FIRAS gain k of U = ½ k (1/d − 1/d₀)² (m⁴/s)")


class ConeCbfConfig(Config):
    """The collision-cone barrier deciding the corrected reference's acceleration (`cone_correction`),
    within the aircraft's acceleration envelope; its safety envelope is stated in that module."""

    reference_fraction: float = Field(0.8, gt=0.0, le=1.0, description="f: the part of the acceleration envelope the reference may use")
    lag_allowance_m: float = Field(ge=0.0, description="e: how far every aircraft may lag behind its corrected reference (m)")
    sampling_allowance_m: float = Field(0.5, ge=0.0, description="b: the sampled condition's allowance (m; 0.5 covers dt ≤ 0.05 s)")
    share_tolerance_m: float = Field(0.1, ge=0.0, description="δ_p: a neighbour's reference as predicted from its broadcasts stays this close (m)")
    share_tolerance_mps: float = Field(0.02, ge=0.0, description="δ_v: and this close in velocity (m/s)")
    max_airspeed_mps: float = Field(1.0e9, gt=0.0, description="the reference's airspeed ceiling (m/s; its floor is reference_limits.min_airspeed_mps)")
    airspeed_rate_per_s: float = Field(1.0, gt=0.0, description="γ_V of the airspeed barrier conditions (1/s)")
    return_position_per_s2: float = Field(0.0625, gt=0.0, description="k_p of the return to p_d (1/s²)")
    return_velocity_per_s: float = Field(0.5, gt=0.0, description="k_v of the return to p_d (1/s)")
    keep_rate_per_s: float = Field(4.0, gt=0.0, description="γ of the barrier's keep side (1/s)")


class LayeredConfig(Config):
    """Altitude layers over committed references (`layers`): its envelope, stated in that module,
    does not include the link; the plan is certified at start-up."""

    reference_fraction: float = Field(0.8, gt=0.0, le=1.0, description="f: the part of the acceleration envelope the reference "
                                                                         "may use (checked every step)")
    lag_allowance_m: float = Field(ge=0.0, description="e_h: how far every aircraft may be from its corrected reference across (m)")
    vertical_lag_allowance_m: float = Field(1.0, ge=0.0, description="e_z: and up or down (m)")
    sampling_allowance_m: float = Field(0.5, ge=0.0, description="b: the motion between samples (m)")
    layer_tolerance_m: float = Field(0.25, ge=0.0, description="ε_z: how close to its layer an engaged reference is (m)")
    climb_mps2: float = Field(8.0, gt=0.0, description="a_up: the vertical law's largest upward acceleration (m/s²)")
    descent_mps2: float = Field(4.0, gt=0.0, description="a_down: its largest downward acceleration (m/s²)")
    vertical_speed_mps: float = Field(30.0, gt=0.0, description="w_max: its largest vertical speed (m/s)")
    settle_per_s: float = Field(2.0, gt=0.0, description="its final approach rate ε̇ = −k ε (1/s)")
    along_accel_mps2: float = Field(8.0, gt=0.0, description="a_acc: the horizontal reference's largest along-track acceleration (m/s²)")
    along_decel_mps2: float = Field(3.0, gt=0.0, description="a_dec: its largest along-track deceleration (m/s²)")
    lateral_mps2: float = Field(15.0, gt=0.0, description="a_lat: its largest lateral acceleration (m/s²)")
    return_position_per_s2: float = Field(1.0, gt=0.0, description="k_p of the return to p_d (1/s²)")
    return_velocity_per_s: float = Field(2.0, gt=0.0, description="k_v of the return to p_d (1/s)")
    lookahead_s: Optional[float] = Field(None, gt=0.0, description="T: how long before an encounter an aircraft is on its layer "
                                                                   "(s; default: the vertical law's move time, per aircraft)")

    def settings(self) -> LayerSettings:
        return LayerSettings(**self.model_dump(exclude={"reference_fraction"}))


class StandardApfConfig(Config):
    """Paper 000's baseline (its Fig. 1, the algorithm of its ref. [20]): the rotated FIRAS repulsion
    R(λ)(−∇U) + η f^VF on both aircraft of every pair within d_o (`apffcm.StandardApf`)."""

    danger_radius_m: float = Field(100.0, gt=0.0, description="d_o, where the repulsion U = ½ k_r (1/d − 1/d_o)² starts (m)")
    repulsion_gain_m4ps: float = Field(gt=0.0, description="k_r of eq. 2: −∇U is a velocity (m⁴/s); the course depends on "
                                                           "k_r/η alone")
    path_weight: float = Field(gt=0.0, description="η, the weight of the path-following velocity f^VF against the repulsion")
    speed_rule: Literal["path_following", "switched", "field_modulus"] = Field(
        "path_following", description="path_following: fly v_VF (the paper does not say; (5)/(6) are APFfCM's); switched: (6); "
                                      "field_modulus: (5)")

    def params(self, min_airspeed_mps: float, max_airspeed_mps: float) -> CircularAvoidanceParams:
        return CircularAvoidanceParams(self.repulsion_gain_m4ps, self.path_weight, min_airspeed_mps, max_airspeed_mps,
                                       self.danger_radius_m, speed_rule=self.speed_rule)


class ApffcmConfig(StandardApfConfig):
    """Paper 000's APFfCM (Sub-algorithms 1-4, `apffcm.Apffcm`): only under Condition 1 (d ≤ d_o and
    T_prod < T_tresh) a pair avoids, the overtaking aircraft with the rotated repulsion, the
    overtaken one with the plain one; the speed by sub-algorithm (6) or (5)."""

    overtake_threshold_m2: float = Field(5.0e3, gt=0.0, description="T_tresh of Condition 1 (m²; the paper: 5·10³)")
    speed_rule: Literal["switched", "field_modulus"] = Field("switched", description="switched: (6), v_max overtaking and v_min "
                                                                                     "overtaken; field_modulus: (5), |f| within "
                                                                                     "[v_min, v_max]")

    def params(self, min_airspeed_mps: float, max_airspeed_mps: float) -> CircularAvoidanceParams:
        return CircularAvoidanceParams(self.repulsion_gain_m4ps, self.path_weight, min_airspeed_mps, max_airspeed_mps,
                                       self.danger_radius_m, self.overtake_threshold_m2, self.speed_rule)


class AvoidanceConfig(Config):
    method: Method = Field(description="the collision avoidance in use (--avoidance overrides it)")
    aircraft_radius_m: Optional[float] = Field(None, gt=0.0, description="r_i of every aircraft (m)")
    pair_margins: Optional[MarginsConfig] = Field(None, description="ε_min, ε_max of aircraft pairs: r̲_ij, r̄_ij")
    obstacle_margins: Optional[MarginsConfig] = Field(None, description="ε_min, ε_max of obstacles: r̲_ik, r̄_ik")
    reference_limits: Optional[ReferenceLimitsConfig] = Field(None, description="the corrected reference's limits")
    return_gain_per_s: Optional[float] = Field(None, gt=0.0, description="k_r: how fast the corrected reference returns to p_d (1/s)")
    apf_cbf: Optional[ApfCbfConfig] = Field(None, description="the APF-CBF safety QP of paper 001 §3.2")
    apf: Optional[ApfConfig] = Field(None, description="the plain APF baseline of paper 001 Fig. 12-13")
    cone_cbf: Optional[ConeCbfConfig] = Field(None, description="the collision-cone barrier on the reference's acceleration")
    layered: Optional[LayeredConfig] = Field(None, description="altitude layers over committed references")
    apffcm: Optional[ApffcmConfig] = Field(None, description="paper 000's APFfCM for the circular formation")
    standard_apf: Optional[StandardApfConfig] = Field(None, description="paper 000's standard rotational APF (its Fig. 1)")

    @model_validator(mode="after")
    def _method_has_parameters(self):
        self.check()
        return self

    def check(self) -> None:
        """The method in use has its section and, a reference correction, what Algorithm 1 needs;
        ValueError naming what is missing."""
        self.parameters()
        if self.method in REFERENCE_CORRECTIONS:
            for name in CORRECTION_FIELDS:
                if getattr(self, name) is None:
                    raise ValueError(f"{name} = None: expected a value (the '{self.method}' reference correction uses it)")
        if (self.aircraft_radius_m is None) != (self.pair_margins is None):
            missing = "pair_margins" if self.pair_margins is None else "aircraft_radius_m"
            raise ValueError(f"{missing} = None: expected a value beside "
                             f"{'aircraft_radius_m' if missing == 'pair_margins' else 'pair_margins'} (together they give r̲_ij)")

    def parameters(self):
        """The section of the method in use (None for `none`); ValueError when the file gives none."""
        if self.method == "none":
            return None
        parameters = getattr(self, self.method)
        if parameters is None:
            raise ValueError(f"{self.method} = None: expected the parameters of the '{self.method}' method in use")
        return parameters

    def with_method(self, method: str) -> AvoidanceConfig:
        chosen = self.model_copy(update={"method": method})
        chosen.check()
        return chosen

    @property
    def pair_minimum_m(self) -> Optional[float]:
        """r̲_ij = ε_min (r_i + r_j) of two aircraft (None when the file gives no radius and margins)."""
        if self.pair_margins is None:
            return None
        return self.pair_margins.eps_min * 2.0 * self.aircraft_radius_m

    def obstacle_minimum_m(self, obstacle_radius_m: float) -> Optional[float]:
        """r̲_ik = ε_min (r_i + r_o) (None without obstacle margins)."""
        if self.obstacle_margins is None or self.aircraft_radius_m is None:
            return None
        return self.obstacle_margins.eps_min * (self.aircraft_radius_m + obstacle_radius_m)

    def obstacle_reach_m(self, obstacle_radius_m: float) -> Optional[float]:
        """r̄_ik = ε_max (r_i + r_o): where the obstacle's potential starts (None without obstacle margins)."""
        if self.obstacle_margins is None or self.aircraft_radius_m is None:
            return None
        return self.obstacle_margins.eps_max * (self.aircraft_radius_m + obstacle_radius_m)

    @property
    def pair_reach_m(self) -> Optional[float]:
        """Where the pair potential starts: d_o for paper 000's fields, else r̄_ij = ε_max (r_i + r_j)
        (None when the file gives neither)."""
        if self.method in CIRCULAR_METHODS:
            return self.parameters().danger_radius_m
        if self.pair_margins is None:
            return None
        return self.pair_margins.eps_max * 2.0 * self.aircraft_radius_m

    def circular(self, min_airspeed_mps: float, max_airspeed_mps: float) -> Optional[RotationalAvoidance]:
        """Paper 000's avoidance of the method in use (None for `none`), with the circular formation's
        speed range [v_min, v_max]."""
        if self.method == "none":
            return None
        if self.method not in CIRCULAR_METHODS:
            raise ValueError(f"method = {self.method!r}: expected one of {', '.join(CIRCULAR_METHODS)} or none for the circular formation")
        avoidance_class = Apffcm if self.method == "apffcm" else StandardApf
        return avoidance_class(self.parameters().params(min_airspeed_mps, max_airspeed_mps))

    @property
    def decides_acceleration(self) -> bool:
        """The method corrects the reference at the acceleration level: it reads the aircraft's
        acceleration envelope and the next desired sample."""
        return self.method in ("cone_cbf", "layered")

    @property
    def shares_references(self) -> bool:
        """The method protects its neighbours' corrected references as predicted from their
        broadcasts: they must be shared exactly while corrected (the layers compute them instead)."""
        return self.method == "cone_cbf"

    def build(self, step_s: float, initial_velocity_mps, neighbour_count: int, obstacle_count: int):
        """Algorithm 1 around the filter of the method in use (a reference correction, or none)."""
        if self.method == "none":
            return unfiltered_correction(step_s)
        if self.method not in REFERENCE_CORRECTIONS:
            raise ValueError(f"method = {self.method!r}: expected a reference correction ({', '.join(REFERENCE_CORRECTIONS)}) or none "
                             "for Algorithm 1")
        if self.method == "cone_cbf":
            return self._cone(step_s, neighbour_count + obstacle_count)
        if self.method == "layered":
            raise ValueError("method = 'layered': its references are planned for the whole scenario at once "
                             "(uav_sim_node.agent.layer_plan), not built per aircraft")
        limits = self.reference_limits.limits(step_s)
        if self.method == "apf_cbf":
            p = self.apf_cbf
            settings = BarrierSettings(self.pair_margins.margins, p.pair_delta, p.decay_rate_per_s,
                                       obstacle_margins=self.obstacle_margins.margins, obstacle_delta=p.obstacle_delta)
            velocity_filter = SafetyFilter(self.aircraft_radius_m, limits, settings, neighbour_count + obstacle_count, initial_velocity_mps)
        else:
            velocity_filter = ApfFilter(self.aircraft_radius_m, limits, self.pair_margins.margins, self.apf.gain_m4ps,
                                        initial_velocity_mps, self.obstacle_margins.margins)
        return ReferenceCorrection(velocity_filter, step_s, self.return_gain_per_s)


    def _cone(self, step_s: float, max_rows: int) -> ConeReferenceCorrection:
        p = self.cone_cbf
        envelope = SafetyEnvelope(self.pair_margins.eps_min, self.obstacle_margins.eps_min, p.reference_fraction, p.lag_allowance_m,
                                  p.sampling_allowance_m, p.share_tolerance_m, p.share_tolerance_mps,
                                  self.reference_limits.min_airspeed_mps, p.max_airspeed_mps, p.airspeed_rate_per_s)
        return ConeReferenceCorrection(self.aircraft_radius_m, envelope, step_s, max_rows,
                                       CollisionCone(ConeSettings(keep_rate_per_s=p.keep_rate_per_s)),
                                       ReturnGains(p.return_position_per_s2, p.return_velocity_per_s))


UNFILTERED_RETURN_PER_S = 1.0
"""Without avoidance the reference never leaves p_d, so its return rate never acts; any valid one."""


def unfiltered_correction(step_s: float) -> ReferenceCorrection:
    """Algorithm 1 without avoidance: the desired trajectory itself."""
    return ReferenceCorrection(PassThroughFilter(), step_s, UNFILTERED_RETURN_PER_S)
