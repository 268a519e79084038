# yaml-language-server: $schema=scenario.schema.json
# Paper 001 (Tang et al., Aerospace 2025, 12, 803), §4: four 3-DOF point-mass aircraft (eq. 1-3)
# track a formation that changes shape twice, avoid an obstacle and each other with the APF-CBF
# reference correction (Algorithm 1), estimate the disturbance with the finite-time FWNN observer
# (§3.1), and share their states under the dynamic event trigger (eq. 25-27).
#
# Interpretations (the OCR lost signs and some values):
# - Frame: the paper's x, y, z are taken as ENU east, north, up (REP 103). z is height above the
#   scenario's datum (there is no ground here), so the paper's z = -50 m start is 50 m below it.
# - Table 1: every aircraft starts at x = 0, y = 150/50/-50/-150 m, z = -50 m, V = 200 m/s,
#   flight-path angle gamma = 0.01 rad and heading psi = 0.01 rad from the x axis (course
#   90 deg - 0.573 deg = 89.427 deg from north).
# - References p_d1..p_d4: x = 200 t for all; (y, z) piecewise in three stages, 0-10 s, 10-40 s and
#   from 40 s, with exponential transitions o_s + (o(t_s) - o_s) e^{-(t - t_s)/tau}. The signs were
#   reconstructed so that every stage is continuous at its switch (the OCR's own constants match
#   only with these signs): a line abreast at y = 150/50/-50/-150, z = 0; then a 100 m square in
#   the y-z plane, uav1 (50, -50), uav2 (50, 50), uav3 (-50, 50), uav4 (-50, -50); then a 20 m
#   square, (10, -10), (10, 10), (-10, 10), (-10, -10). The obstacle at (6000, 50, 80), radius
#   15 m, lies 30 m above uav2's second-stage path at x = 6000 m (t = 30 s): inside its minimum
#   safe distance, so uav2 must avoid it (the paper's "obstacle-avoidance coordination stage").
# - tau: the paper's e^{-(t - t_s)} is tau = 1 s, which asks uav1 and uav4 for 100 m/s of lateral
#   speed and 10 g at the first switch. tau = 4 s keeps the formation change within 0.7 g.
# - Disturbances (§4): d_x = 3 sin(0.3t + i pi/6), d_y = 4 cos(0.4t + i pi/6),
#   d_z = 5 sin(0.5t + i pi/6) m/s^2, i the aircraft number.
# - Table 2: Lambda = diag(0.5) and nu = 2, J_i = 0.2 are legible and used. "k_i c_i 0.5 0.2" and
#   "l chi 0.2 0.8" cannot be attached to H, Q or the observer with confidence; H and Q below are
#   ours, chosen for a well-damped error loop (b_i = 1: s^2 + (Lambda + Q) s + (H + Q Lambda),
#   poles -1.25 +- 0.66j). "3 5 3 5" (r_max,ik r_min,ik r_max,ij r_min,ij) are read as
#   eps_min = 3, eps_max = 5 for pairs (eps_max > eps_min, as the paper requires).
# - Radii: the paper gives no aircraft radius; r_i = 1.5 m (a 3 m span), so a pair keeps
#   r_min = 3 (1.5 + 1.5) = 9 m and its potential starts at 15 m, below the 20 m of the final
#   formation as the paper requires (r_max < ||x_d,i - x_d,j||); the obstacle's r_min = 49.5 m.
# - Obstacle band: eps_max = 5 would start the obstacle's potential 82.5 m out, 0.4 s before
#   the obstacle at 200 m/s; no aircraft turns 20 m aside in that time. eps_max = 30 starts it
#   495 m (2.5 s) out. Even so the first-order barrier asks for its correction late and steeply
#   (it bounds the closing speed by gamma h / |grad h|, which falls fast inside the band), so on
#   some steps no velocity within the acceleration box meets it: those steps take the relaxed
#   QP (counted as qp_fallbacks in /uavK/diagnostics). The obstacle is cleared all the same.
# - delta: the safe set {h >= 0} ends where Phi = 1/delta - 1: at 10.2 m for a pair with
#   delta = 0.3, 1.2 m outside r_min, a buffer for how far an aircraft lags behind its corrected
#   reference; at 85 m for the obstacle with delta = 0.1.
# - Corrected reference limits: the QP keeps the reference within 40 m/s^2 per axis of its last
#   velocity and at 190 m/s or more along the direction of flight (the linearised minimum
#   airspeed): this aircraft decelerates by only D/m = 6 m/s^2, so a reference that brakes
#   around an obstacle would be one it cannot fly; held near its speed, the QP turns it instead.
# - Lift: push-overs down to -3 g (min_load_factor). The obstacle lies above uav2's path, so the
#   barrier's correction points mostly down; at 0 g (no negative lift) that is 1 g downwards only.
# - Communication topology (Fig. 4 is not in the text): a directed ring with two in-neighbours
#   each. Every aircraft is pinned (b_i = 1: each knows its own desired trajectory, which the
#   scenario gives all of them). Theorem 3 asks sigma_min(N) sigma_min(Q) > 3/2 with
#   N = P (L + B); with every aircraft pinned P = I and sigma_min(N) = 1, so Q = 2 satisfies it
#   (`uavswarm validate` checks it). With uav1 alone pinned sigma_min(N) = 0.19 and Q would have
#   to exceed 7.8/s: a reaching gain four times this file's, which saturates the load factor in
#   every formation change.
name: paper001_formation
description: Paper 001 formation change and obstacle avoidance, APF-CBF reference correction, FWNN observer, dynamic trigger.
duration_s: 100.0
step_s: 0.02
formation:
  type: formation_change
  start_m: [0.0, 0.0, 0.0]
  velocity_mps: [200.0, 0.0, 0.0]
  stage_times_s: [0.0, 10.0, 40.0]
  time_constant_s: 4.0
  offsets_m:
    uav1: [[0.0, 150.0, 0.0], [0.0, 50.0, -50.0], [0.0, 10.0, -10.0]]
    uav2: [[0.0, 50.0, 0.0], [0.0, 50.0, 50.0], [0.0, 10.0, 10.0]]
    uav3: [[0.0, -50.0, 0.0], [0.0, -50.0, 50.0], [0.0, -10.0, 10.0]]
    uav4: [[0.0, -150.0, 0.0], [0.0, -50.0, -50.0], [0.0, -10.0, -10.0]]
obstacles:
  - {center_m: [6000.0, 50.0, 80.0], radius_m: 15.0}
models:
  point_mass:
    kind: point_mass
    mass_kg: 200.0
    drag_area_m2: 0.05          # S*C_D, m^2: about 1.2 kN of drag at 200 m/s
    max_thrust_n: 6000.0
    max_load_factor: 6.0
    min_load_factor: -3.0       # push-overs down to -3 g (an aerobatic-category envelope)
    max_bank_deg: 80.0
    min_airspeed_mps: 60.0
aircraft:
  - {id: uav1, model: point_mass, mass_kg: 200.0, initial: {position_m: [0.0, 150.0, -50.0], airspeed_mps: 200.0, course_deg: 89.427, flight_path_deg: 0.573}}
  - {id: uav2, model: point_mass, mass_kg: 203.0, initial: {position_m: [0.0, 50.0, -50.0], airspeed_mps: 200.0, course_deg: 89.427, flight_path_deg: 0.573}}
  - {id: uav3, model: point_mass, mass_kg: 198.0, initial: {position_m: [0.0, -50.0, -50.0], airspeed_mps: 200.0, course_deg: 89.427, flight_path_deg: 0.573}}
  - {id: uav4, model: point_mass, mass_kg: 204.0, initial: {position_m: [0.0, -150.0, -50.0], airspeed_mps: 200.0, course_deg: 89.427, flight_path_deg: 0.573}}
guidance:
  type: sliding_mode
  surface_per_s: [0.5, 0.5, 0.5]        # Lambda (Table 2)
  position_per_s2: [1.0, 1.0, 1.0]      # H
  reaching_per_s: [2.0, 2.0, 2.0]       # Q
  observer:                             # finite-time FWNN observer, eq. 19-20
    type: fwnn                          # --observer neural: the paper's FTNBO baseline
    position_gain_mps: 20.0             # kappa_1
    velocity_gain_mps2: 40.0            # kappa_2
    exponent: 0.9                       # xi_1 (xi_2 = 2 xi_1 - 1 = 0.8)
    adaptation_gain_mps3: 800.0         # upsilon ||theta(v_hat_0)||^2: sets upsilon
    leakage_per_s: 0.1                  # eta
    rules_per_input: 3
    grid_lower_mps: [150.0, -60.0, -60.0]
    grid_upper_mps: [250.0, 60.0, 60.0]
collision_avoidance:                    # derives the safety distance: r_min of a pair, eps_min (r_i + r_j) = 9 m
  method: apf_cbf                       # --avoidance apf: the plain-APF baseline of Fig. 12-13
  aircraft_radius_m: 1.5
  pair_margins: {eps_min: 3.0, eps_max: 5.0}        # aircraft pairs: r_min = 9 m, potential from 15 m
  obstacle_margins: {eps_min: 3.0, eps_max: 30.0}   # obstacle: r_min = 49.5 m, potential from 495 m: 2.5 s ahead at 200 m/s, see above
  reference_limits:                     # of the corrected reference, see above
    max_speed_mps: 260.0                # per axis
    min_airspeed_mps: 190.0
    max_accel_mps2: 40.0                # per axis (the plant pulls 6 g, pushes 3 g)
  return_gain_per_s: 0.5                # k_r: how fast the corrected reference returns to p_d
  apf_cbf:
    pair_delta: 0.3                     # pairs: the safe set ends at 10.2 m, 1.2 m outside r_min
    obstacle_delta: 0.1                 # obstacle: the safe set ends at 85 m
    decay_rate_per_s: 1.0               # gamma of alpha(h) = gamma h
  apf:
    gain_m4ps: 300000000.0              # FIRAS gain: the least of 1e7, 3e7, 1e8, 2e8, 3e8 that clears the obstacle
  cone_cbf:                             # --avoidance cone_cbf: the barrier that stays feasible (README, "Safety at 200 m/s")
    reference_fraction: 0.8             # f: the reference uses 80 % of the acceleration envelope, the tracker the rest
    lag_allowance_m: 3.0                # e: every aircraft within 3 m of its corrected reference (measured, see README)
    return_position_per_s2: 1.0         # k_p, k_v: the reference returns to p_d critically damped at 1 rad/s; it turns onto
    return_velocity_per_s: 2.0          # each formation change (a step in v_d) within 5 s instead of 20 s at the default 0.25 rad/s
communication:
  trigger:
    policy: dynamic
    static: {threshold: 0.05, position_weight: 1.0, velocity_weight: 0.25, min_inter_event_s: 0.04}
    dynamic: {nu_per_s: 2.0, j_gain: 0.2, initial: 0.1, position_weight: 1.0, velocity_weight: 0.25, min_inter_event_s: 0.04}
  graph:
    type: ring
    in_neighbours: 2
    pinned: {uav1: 1.0, uav2: 1.0, uav3: 1.0, uav4: 1.0}
  estimate: reference_offset
disturbance:
  type: sinusoidal
  amplitude_mps2: [3.0, 4.0, 5.0]
  frequency_radps: [0.3, 0.4, 0.5]
  axis_phase_deg: [0.0, 90.0, 0.0]       # d_y is a cosine
  phase_per_index_deg: 30.0             # i pi/6
