# yaml-language-server: $schema=scenario.schema.json
# Six aircraft swap sides of a line abreast at one altitude, with an obstacle on one path: the
# crossing case of the safety issue, our own (README, "Safety at 200 m/s"). Paper 001's point
# mass, observer, gains and disturbances (paper001_formation.yaml explains them); every aircraft
# hears every other (complete graph), so each pair's barrier is shared (s = 1/2).
#
# - Line abreast at y = 125, 75, 25, -25, -75, -125 m, 50 m apart, z = 0, 200 m/s east. At
#   t = 5 s every aircraft is asked for the mirrored slot (uavK -> -y_K) with a 5 s time
#   constant: all six paths cross y = 0 within 2.5 s of each other, at closing speeds of
#   20-100 m/s, three pairs nearly at once at the centre.
# - The obstacle (radius 15 m, r_min 49.5 m) sits 10 m above uav3's new lane (y = -25 m) at
#   x = 5000 m (t = 25 s), the lanes beside it 50 m away: uav3 goes round it below, and its
#   neighbours in the next lanes keep clear of both.
# - Results (README, "Safety at 200 m/s"): `uavswarm sim --scenario ros_ws/config/crossing_swap.yaml`
#   then `--avoidance apf_cbf`, and `uavswarm compare` of the two runs.
name: crossing_swap
description: Six aircraft swap sides of a line abreast, an obstacle on one new lane; cone_cbf collision-cone barrier.
duration_s: 40.0
step_s: 0.02
formation:
  type: formation_change
  start_m: [0.0, 0.0, 0.0]
  velocity_mps: [200.0, 0.0, 0.0]
  stage_times_s: [0.0, 5.0]
  time_constant_s: 5.0
  offsets_m:
    uav1:
    - [0.0, 125.0, 0.0]
    - [0.0, -125.0, 0.0]
    uav2:
    - [0.0, 75.0, 0.0]
    - [0.0, -75.0, 0.0]
    uav3:
    - [0.0, 25.0, 0.0]
    - [0.0, -25.0, 0.0]
    uav4:
    - [0.0, -25.0, 0.0]
    - [0.0, 25.0, 0.0]
    uav5:
    - [0.0, -75.0, 0.0]
    - [0.0, 75.0, 0.0]
    uav6:
    - [0.0, -125.0, 0.0]
    - [0.0, 125.0, 0.0]
obstacles:
- center_m: [5000.0, -25.0, 10.0]
  radius_m: 15.0
models:
  point_mass: {kind: point_mass, mass_kg: 200.0, drag_area_m2: 0.05, max_thrust_n: 6000.0, max_load_factor: 6.0, min_load_factor: -3.0,
    max_bank_deg: 80.0, min_airspeed_mps: 60.0}
aircraft:
- id: uav1
  model: point_mass
  mass_kg: 200.0
  initial:
    position_m: [0.0, 125.0, 0.0]
    airspeed_mps: 200.0
    course_deg: 90.0
    flight_path_deg: 0.0
- id: uav2
  model: point_mass
  mass_kg: 203.0
  initial:
    position_m: [0.0, 75.0, 0.0]
    airspeed_mps: 200.0
    course_deg: 90.0
    flight_path_deg: 0.0
- id: uav3
  model: point_mass
  mass_kg: 198.0
  initial:
    position_m: [0.0, 25.0, 0.0]
    airspeed_mps: 200.0
    course_deg: 90.0
    flight_path_deg: 0.0
- id: uav4
  model: point_mass
  mass_kg: 204.0
  initial:
    position_m: [0.0, -25.0, 0.0]
    airspeed_mps: 200.0
    course_deg: 90.0
    flight_path_deg: 0.0
- id: uav5
  model: point_mass
  mass_kg: 201.0
  initial:
    position_m: [0.0, -75.0, 0.0]
    airspeed_mps: 200.0
    course_deg: 90.0
    flight_path_deg: 0.0
- id: uav6
  model: point_mass
  mass_kg: 199.0
  initial:
    position_m: [0.0, -125.0, 0.0]
    airspeed_mps: 200.0
    course_deg: 90.0
    flight_path_deg: 0.0
guidance:
  type: sliding_mode
  surface_per_s: [0.5, 0.5, 0.5]
  position_per_s2: [1.0, 1.0, 1.0]
  reaching_per_s: [2.0, 2.0, 2.0]
  observer:
    type: fwnn
    position_gain_mps: 20.0
    velocity_gain_mps2: 40.0
    exponent: 0.9
    adaptation_gain_mps3: 800.0
    leakage_per_s: 0.1
    rules_per_input: 3
    grid_lower_mps: [150.0, -60.0, -60.0]
    grid_upper_mps: [250.0, 60.0, 60.0]
collision_avoidance:
  method: cone_cbf
  aircraft_radius_m: 1.5
  pair_margins: {eps_min: 3.0, eps_max: 5.0}
  obstacle_margins: {eps_min: 3.0, eps_max: 30.0}
  reference_limits: {max_speed_mps: 260.0, min_airspeed_mps: 190.0, max_accel_mps2: 40.0}
  return_gain_per_s: 0.5
  apf_cbf: {pair_delta: 0.3, obstacle_delta: 0.1, decay_rate_per_s: 1.0}
  apf: {gain_m4ps: 300000000.0}
  cone_cbf: {reference_fraction: 0.8, lag_allowance_m: 3.0, return_position_per_s2: 1.0, return_velocity_per_s: 2.0}
  layered: {lag_allowance_m: 6.0, vertical_lag_allowance_m: 1.0}   # --avoidance layered: altitude layers
communication:
  trigger:
    policy: dynamic
    static: {threshold: 0.05, position_weight: 1.0, velocity_weight: 0.25, min_inter_event_s: 0.04}
    dynamic: {nu_per_s: 2.0, j_gain: 0.2, initial: 0.1, position_weight: 1.0, velocity_weight: 0.25, min_inter_event_s: 0.04}
  graph:
    type: complete
    pinned: {uav1: 1.0, uav2: 1.0, uav3: 1.0, uav4: 1.0, uav5: 1.0, uav6: 1.0}
  estimate: reference_offset
disturbance:
  type: sinusoidal
  amplitude_mps2: [3.0, 4.0, 5.0]
  frequency_radps: [0.3, 0.4, 0.5]
  axis_phase_deg: [0.0, 90.0, 0.0]
  phase_per_index_deg: 30.0
