"""The Zagi-like kinematic aircraft the tests fly (tests only: formation_guidance never imports
the simulator). `uav_sim_node.plants.KinematicPlant` tuned for a small flying wing:

  airspeed 10-17 m/s (v_min, v_max; Beard & McLain's Zagi trims over about that range), nominal
  13.5 m/s; course hold τ_χ = 1 s, turn-rate limit 35°/s (the coordinated turn at 40° bank and
  13.5 m/s: g tan 40°/13.5 = 0.61 rad/s, a 22 m turn radius); airspeed hold τ_V = 2 s; altitude
  hold τ_h = 2 s with a 0.5 s climb lag and a 3 m/s climb limit.
"""
from __future__ import annotations

import math

from uav_sim_node.plants import KinematicPlant, KinematicPlantLimits

MIN_AIRSPEED_MPS, MAX_AIRSPEED_MPS, NOMINAL_AIRSPEED_MPS = 10.0, 17.0, 13.5
COURSE_TIME_CONSTANT_S = 1.0
ALTITUDE_TIME_CONSTANT_S = 2.0
MAX_TURN_RATE_RADPS = math.radians(35.0)
ZAGI_KINEMATIC = KinematicPlant(tau_course_s=COURSE_TIME_CONSTANT_S, tau_airspeed_s=2.0, tau_altitude_s=ALTITUDE_TIME_CONSTANT_S,
                                tau_climb_s=0.5,
                                limits=KinematicPlantLimits(MIN_AIRSPEED_MPS, MAX_AIRSPEED_MPS, MAX_TURN_RATE_RADPS, 3.0))


class BroadcastCounter:
    """The `broadcast` callback of the guidance call: counts the calls of each step."""

    def __init__(self):
        self.calls = 0

    def __call__(self, correction, disturbance) -> None:
        self.calls += 1
