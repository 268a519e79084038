"""Collision avoidance (ROS-free, numpy and OSQP only).

- `potentials`: the log-type potential Φ of paper 001 §3.2 and the FIRAS potential of paper 000
  eq. (2), with their gradients; `Spheres` (neighbours, obstacles) and `SafetyMargins` (ε_min, ε_max).
- `safety_qp`: the APF-CBF reference correction of paper 001 §3.2 / Algorithm 1, one
  `SafetyFilter` per aircraft around a warm-started OSQP problem (`VelocityQP`), and the
  one-row closed form used as its test oracle.
- `apf`: the plain APF baseline (`ApfFilter`) with the same `correct` call, for paper 001 Fig. 12-13.
- `correction`: Algorithm 1 around either filter: the corrected reference p_ref, v_ref, a_ref.
- `envelope`, `collision_cone`, `cone_correction`: Algorithm 1 at the acceleration level with a
  collision-cone barrier within the aircraft's acceleration envelope (`cone_cbf`), which stays
  feasible at 200 m/s where the paper's first-order barrier does not; `compared_barriers`: the
  barriers it was chosen against (C3BF, the acceleration-bounded braking barrier).
- `layers`: altitude layers over committed references (`layered`), whose safety does not read the
  link: every aircraft plans every aircraft's reference from the scenario and the plan is certified.
- `apffcm`: paper 000's rotational potential field for overtaking on a circular orbit (APFfCM) and
  its standard-APF baseline.
- `config`: the scenario's `collision_avoidance:` and `obstacles:` sections, which build Algorithm 1.
"""
from .apf import ApfFilter
from .apffcm import (AvoidanceCommand, CircularAvoidanceParams, Intruder, PairState, Apffcm, RotationalAvoidance, StandardApf,
                     dominance_distance_m, ordering_product, separation_floor_m, triple_product)
from .collision_cone import BarrierRows, CollisionCone, ConeSettings, closest_approach
from .compared_barriers import BrakingBarrier, TayalCone
from .cone_correction import AccelerationQP, ConeReferenceCorrection, MovingSpheres, ReturnGains, SafetyEnvelope
from .config import METHODS, AvoidanceConfig, ObstacleConfig, unfiltered_correction
from .correction import CorrectedReference, OwnState, PassThroughFilter, ReferenceCorrection
from .envelope import AccelerationEnvelope, wind_axes
from .layers import (DesiredTracks, LayerCertificateError, LayeredReferenceCorrection, LayerPlan, LayerSettings, LayerStatus,
                     layer_altitudes, move_times_s, plan_layers, vertical_acceleration)
from .potentials import (SafetyMargins, Spheres, firas_gradient, firas_potential, log_potential,
                         log_potential_gradient)
from .safety_qp import (BarrierSettings, FilterStatus, ReferenceLimits, SafetyFilter, VelocityQP, barrier,
                        barrier_gradient, closed_form_single_row, pair_barriers)

__all__ = [
    "AvoidanceCommand", "CircularAvoidanceParams", "Intruder", "PairState", "Apffcm", "RotationalAvoidance", "StandardApf",
    "dominance_distance_m", "ordering_product", "separation_floor_m", "triple_product",
    "BarrierRows", "CollisionCone", "ConeSettings", "closest_approach", "BrakingBarrier", "TayalCone",
    "AccelerationQP", "ConeReferenceCorrection", "MovingSpheres", "ReturnGains", "SafetyEnvelope", "OwnState",
    "AccelerationEnvelope", "wind_axes",
    "DesiredTracks", "LayerCertificateError", "LayeredReferenceCorrection", "LayerPlan", "LayerSettings", "LayerStatus",
    "layer_altitudes", "move_times_s", "plan_layers", "vertical_acceleration",
    "METHODS", "AvoidanceConfig", "ObstacleConfig", "unfiltered_correction",
    "ApfFilter", "BarrierSettings", "CorrectedReference", "PassThroughFilter", "ReferenceCorrection", "FilterStatus",
    "ReferenceLimits", "SafetyFilter", "SafetyMargins", "Spheres", "VelocityQP", "barrier", "barrier_gradient",
    "closed_form_single_row", "firas_gradient", "firas_potential", "log_potential", "log_potential_gradient", "pair_barriers",
]
