# yaml-language-server: $schema=scenario.schema.json
# Paper 001 Table 3, like for like: the paper-001 scenario (paper001_formation.yaml, whose header
# documents every other value) with the trigger-rate comparison set up as the paper's §3.3 and §4
# describe it, so that `uavswarm compare` of its periodic, static and dynamic runs sits beside the
# paper's counts (none 1000; SETM 738/562/683/681; DETM 502/298/321/302 per aircraft):
# - samples every 0.1 s: the paper's 1000 samples per 100 s. The plant and guidance still step at
#   50 Hz; the triggers are evaluated every fifth step and fire at most once per sample.
# - the controller on event-sampled errors as eq. 40 writes it (own e_i(t_k) and neighbours'
#   e_j(t_k)), errors against the corrected reference as eq. 32 takes them;
# - tau = 1 s, as e^{-(t - t_s)} reads: the change asks for 100 m/s of lateral speed, which the
#   thrust, load-factor and bank limits of the point mass saturate;
# - trigger weights from the sigma expressions of eq. 26, the static threshold by the stated rule
#   (see `communication` below).
name: paper001_table3
description: Paper 001 Table 3 like for like - triggers sampled every 0.1 s, the controller on event-sampled errors, tau = 1 s.
duration_s: 100.0
step_s: 0.02
formation:
  type: formation_change
  start_m: [0.0, 0.0, 0.0]
  velocity_mps: [200.0, 0.0, 0.0]
  stage_times_s: [0.0, 10.0, 40.0]
  time_constant_s: 1.0                 # as the paper writes e^{-(t - t_s)}; the plant's limits saturate the change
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
  sampled_errors: true                  # eq. 40 on e_i(t_k), the own errors of the last broadcast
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
communication:
  trigger:
    policy: dynamic
    periodic: {period_steps: 5}         # "without ETM": every sample, 1000 per aircraft in 100 s
    # Both event triggers as eq. 25-27 write them: sampled every 0.1 s, at most one event per
    # sample, watching the tracking error against the corrected reference, with the ŵ term as its
    # increment since the last event (the literal 1/2 |w_hat|^2 fires at every sample here).
    # Weights from the paper's sigma expressions (every aircraft pinned: P = I, N = A = L + B):
    #   w_v = s(N) s(Q) s(A) / 2 = 1 * 2 * 1 / 2 = 1.0,   w_p = 3 s(P) s(H) s(Lambda) s(A) = 3 * 1 * 1 * 0.5 * 1 = 1.5
    # (s: the least singular value; tests/test_table3.py recomputes them). The static threshold is
    # J/(1 + nu) = 0.0667, the least the dynamic threshold settles to while it fires: SETM then
    # fires wherever DETM could at its tightest.
    static: {threshold: 0.06666666666666667, position_weight: 1.5, velocity_weight: 1.0, min_inter_event_s: 0.1, sample_steps: 5,
             watch: tracking_error, disturbance_term: increment}
    dynamic: {nu_per_s: 2.0, j_gain: 0.2, initial: 0.1, position_weight: 1.5, velocity_weight: 1.0, min_inter_event_s: 0.1,
              sample_steps: 5, watch: tracking_error, disturbance_term: increment}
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
