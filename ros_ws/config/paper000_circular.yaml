# yaml-language-server: $schema=scenario.schema.json
# Paper 000 (Muslimov 2025, APFfCM), §3: four Zagi flying wings (full nonlinear 6-DOF models under
# tuned autopilots) fly one circular orbit; uav1 starts behind uav2 but must end up ahead of it,
# so it overtakes uav2 with the rotational potential field APFfCM (d_o = 100 m, T_tresh = 5e3),
# while the others keep their places. `--avoidance standard_apf` flies the paper's baseline
# (its Fig. 1 and Table 1), `--avoidance none` shows why an avoidance is needed (uav1 flies
# through uav2).
#
# Interpretations (the paper gives d_o, T_tresh, the airframe and the four aircraft, nothing else):
# - Aircraft: the Zagi of Beard & McLain App. E (the paper's ref. [29]) as shipped in
#   uav_sim_node/data/zagi.yaml, with the two corrections documented in flying_wing.py; its
#   successive-loop-closure autopilot with the default design choices (autopilot_design.py):
#   gains at the 13 m/s trim, V in [10, 15] m/s, commands clamped to >= 10.57 m/s (V_min plus
#   the computed turn-dip margin), bank limit 30 deg, course loop omega_n = 0.42 rad/s.
# - Orbit: the paper's radius and speed are not in the text. rho = 150 m, clockwise (its
#   Sub-algorithms 2 and 4 are written for clockwise motion), 100 m up: the steady bank there is
#   atan(13^2/(9.81*150)) = 6.6 deg, far inside the 30 deg limit, and four aircraft 90 deg apart
#   are 212 m apart, outside d_o, so the target formation itself triggers no avoidance.
#   T_tresh = 5e3 m^2 is then reached once i leads i+1 by asin(5000/150^2) = 12.8 deg.
# - Speeds: v_0 = 13 m/s (the autopilot's design trim); the phase spacing and the speed rules
#   (5)/(6) use [v_min, v_max] = [11, 15] m/s, inside what the autopilot flies unclamped (the
#   loader checks it for every model below).
# - Overtaking case: uav1 45 deg (115 m) behind uav2 and required 90 deg ahead of it; uav3 and
#   uav4 start in their target places relative to uav2. Slots are angles along the direction of
#   flight (formation.slots_deg; larger is further ahead): uav1 leads, uav2, uav3, uav4 each
#   90 deg behind the one before. uav1 and uav3 are 180 deg apart in the target: by the paper's
#   "central angle <= pi" rule neither is ahead of the other, so a pair of them (if it ever came
#   within d_o) would repel without rotation on both sides.
#   Start (ENU, clockwise: polar angle = -phase): uav1 at polar 45 deg (course 135 deg), uav2 at
#   0 deg (course 180), uav3 at 90 deg (course 90), uav4 at 180 deg (course 0), all on the orbit,
#   tangent, at v_0, trimmed wings level.
# - Phase spacing (the paper's refs [25, 26] are not among the seeds; formation_guidance.phase_spacing
#   is our construction): v_i = sat(v_0 + k_theta rho e_i, v_min, v_max), e_i the mean phase error to
#   the neighbours; k_theta = 0.04/s (6 m/s per rad of phase error). Orbit field k_orbit = 2
#   (B&M ch. 10), the core's default; the overtaking manoeuvre is sensitive to it: with k_orbit =
#   1 the kinematic standard APF no longer turns round (bench/paper000_kinematic.py reports the
#   sensitivity to k_r/eta).
# - APFfCM gains: the course depends on k_r/eta alone (atan2 is scale-free); k_r/eta = 2e7 m^4/s
#   (k_r = 1e7, eta = 0.5): the repulsion equals the path term eta*v_0 at 72 m. Speed rule (6)
#   ("switched": v_max overtaking, v_min overtaken under Condition 1); (5) is lost in the OCR,
#   read as the field's modulus within [v_min, v_max] ("field_modulus").
# - Standard APF (Fig. 1): the same d_o, k_r and eta, the rotated repulsion on both aircraft of
#   every pair within d_o, no T_prod test; its speed is the path-following one (the paper does
#   not say; (5)/(6) belong to APFfCM).
# - Collision distance: 1.5 m, the Zagi's span (1.42 m); the paper-001 margins do not apply.
# - Communication: every aircraft hears every other (complete graph), broadcasts every step
#   (20 Hz); receivers extrapolate the last broadcast at its velocity (constant_velocity).
# - Time: guidance and broadcasts at 20 Hz (step_s = 0.05 s); the 6-DOF plant integrates and
#   its autopilot runs at 100 Hz inside each step (models.zagi.integration_step_s).
# - zagi_kinematic: the same aircraft at the autopilot level (paper 000 eq. 1), for fast runs
#   (tests, sweeps: set an aircraft's model to it): course hold tau = 1/omega_n of the 6-DOF
#   course loop (2.4 s), the coordinated turn rate at the 30 deg bank limit and 13 m/s
#   (g tan 30 deg/13 = 25 deg/s), airspeed hold tau = 1/omega_nV (3.0 s), altitude hold tau =
#   1/(2 zeta omega_nh) (1.5 s), airspeeds [10.6, 15] m/s.
# - Wind: still air here; `disturbance: {type: wind, turbulence: {...}, seed: N}` puts every
#   six_dof aircraft into one shared, seeded Dryden field (Table 4.1 light at 50 m:
#   sigma_u = sigma_v = 1.06 m/s, L = 200 m, sigma_w = 0.7 m/s, L_w = 50 m).
# - Roster: the four aircraft of the paper; --aircraft N other than 4 is rejected (every aircraft
#   needs a slot in formation.slots_deg).
name: paper000_circular
description: Paper 000 circular formation, four 6-DOF Zagi flying wings, uav1 overtakes uav2 with APFfCM.
duration_s: 150.0
step_s: 0.05
safety_distance_m: 1.5
formation:
  type: orbit
  center_m: [0.0, 0.0, 100.0]
  radius_m: 150.0
  airspeed_mps: 13.0
  direction: clockwise
  slots_deg: {uav1: 0.0, uav2: -90.0, uav3: -180.0, uav4: -270.0}
models:
  zagi:
    kind: six_dof
    airframe: zagi
    integration_step_s: 0.01
    autopilot:
      design_airspeed_mps: 13.0
      min_airspeed_mps: 10.0
      max_airspeed_mps: 15.0
      max_roll_deg: 30.0
  zagi_kinematic:
    kind: kinematic
    tau_course_s: 2.4
    tau_airspeed_s: 3.0
    tau_altitude_s: 1.5
    tau_climb_s: 0.5
    min_airspeed_mps: 10.6
    max_airspeed_mps: 15.0
    max_turn_rate_degps: 25.0
    max_climb_rate_mps: 3.0
aircraft:
  - id: uav1
    model: zagi
    initial: {position_m: [106.066017, 106.066017, 100.0], airspeed_mps: 13.0, course_deg: 135.0}
  - id: uav2
    model: zagi
    initial: {position_m: [150.0, 0.0, 100.0], airspeed_mps: 13.0, course_deg: 180.0}
  - id: uav3
    model: zagi
    initial: {position_m: [0.0, 150.0, 100.0], airspeed_mps: 13.0, course_deg: 90.0}
  - id: uav4
    model: zagi
    initial: {position_m: [-150.0, 0.0, 100.0], airspeed_mps: 13.0, course_deg: 0.0}
guidance:
  type: circular_formation
  orbit_gain: 2.0
  phase_gain_per_s: 0.04
  min_airspeed_mps: 11.0
  max_airspeed_mps: 15.0
collision_avoidance:
  method: apffcm                # --avoidance apffcm|standard_apf|none
  apffcm:
    danger_radius_m: 100.0      # d_o (paper §3)
    overtake_threshold_m2: 5.0e+3  # T_tresh (paper §3)
    repulsion_gain_m4ps: 1.0e+7  # k_r
    path_weight: 0.5            # eta
    speed_rule: switched        # sub-algorithm (6); field_modulus: (5)
  standard_apf:
    danger_radius_m: 100.0
    repulsion_gain_m4ps: 1.0e+7
    path_weight: 0.5
    speed_rule: path_following
communication:
  trigger:
    policy: periodic
    periodic: {period_steps: 1}
  graph: {type: complete}
  estimate: constant_velocity
disturbance:
  type: none
