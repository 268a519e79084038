# yaml-language-server: $schema=scenario.schema.json
# Sixteen aircraft from a circle 3 km round one point fly through it at 200 m/s, all at t = 15 s
# (headings spread round the circle, missing the point by up to 3 m), an obstacle (radius 15 m) on
# uav1's leg 6 s before it: a case of the safety matrix (swarm_analysis.encounters, swap 16 seed 1).
# Paper 001's point mass, observer (its rule grid widened to every heading), gains, trigger and
# disturbances; the altitude layers (collision_avoidance.layers), whose references every aircraft
# plans for every aircraft before take-off, so that no link fault changes the separation:
#   uavswarm sim --scenario ros_ws/config/swap16_layered.yaml --faults "delay.fixed_s=0.3,drop.model=independent,drop.probability=0.5"
#   uavswarm sim --scenario ros_ws/config/swap16_layered.yaml --avoidance cone_cbf    (the baseline)
# e_h = 6 m across, e_z = 1 m up or down: the tracking lag measured on these legs (README, "Safety on a real link").
name: swap16_layered
description: Sixteen aircraft swap through one point at 200 m/s, an obstacle on uav1's leg; altitude layers (layered).
duration_s: 23.0
step_s: 0.02
models:
  point_mass:
    kind: point_mass
    mass_kg: 200.0
    drag_area_m2: 0.05
    max_thrust_n: 6000.0
    max_load_factor: 6.0
    min_load_factor: -3.0
    max_bank_deg: 80.0
    min_airspeed_mps: 60.0
guidance:
  type: sliding_mode
  surface_per_s:
  - 0.5
  - 0.5
  - 0.5
  position_per_s2:
  - 1.0
  - 1.0
  - 1.0
  reaching_per_s:
  - 2.0
  - 2.0
  - 2.0
  observer:
    type: fwnn
    position_gain_mps: 20.0
    velocity_gain_mps2: 40.0
    exponent: 0.9
    adaptation_gain_mps3: 800.0
    leakage_per_s: 0.1
    rules_per_input: 3
    grid_lower_mps:
    - -209.79477649998597
    - -209.79477649998597
    - -60.0
    grid_upper_mps:
    - 209.79477649998597
    - 209.79477649998597
    - 60.0
collision_avoidance:
  method: layered
  aircraft_radius_m: 1.5
  pair_margins:
    eps_min: 3.0
    eps_max: 5.0
  obstacle_margins:
    eps_min: 3.0
    eps_max: 30.0
  reference_limits:
    max_speed_mps: 260.0
    min_airspeed_mps: 190.0
    max_accel_mps2: 40.0
  return_gain_per_s: 0.5
  apf_cbf:
    pair_delta: 0.3
    obstacle_delta: 0.1
    decay_rate_per_s: 1.0
  apf:
    gain_m4ps: 300000000.0
  cone_cbf:
    reference_fraction: 0.8
    lag_allowance_m: 3.0
    return_position_per_s2: 1.0
    return_velocity_per_s: 2.0
  layered:
    lag_allowance_m: 6.0
    vertical_lag_allowance_m: 1.0
communication:
  trigger:
    policy: dynamic
    static:
      threshold: 0.05
      position_weight: 1.0
      velocity_weight: 0.25
      min_inter_event_s: 0.04
    dynamic:
      nu_per_s: 2.0
      j_gain: 0.2
      initial: 0.1
      position_weight: 1.0
      velocity_weight: 0.25
      min_inter_event_s: 0.04
  graph:
    type: complete
    pinned:
      uav1: 1.0
      uav2: 1.0
      uav3: 1.0
      uav4: 1.0
      uav5: 1.0
      uav6: 1.0
      uav7: 1.0
      uav8: 1.0
      uav9: 1.0
      uav10: 1.0
      uav11: 1.0
      uav12: 1.0
      uav13: 1.0
      uav14: 1.0
      uav15: 1.0
      uav16: 1.0
  estimate: reference_offset
disturbance:
  type: sinusoidal
  amplitude_mps2:
  - 3.0
  - 4.0
  - 5.0
  frequency_radps:
  - 0.3
  - 0.4
  - 0.5
  axis_phase_deg:
  - 0.0
  - 90.0
  - 0.0
  phase_per_index_deg: 30.0
formation:
  type: straight_legs
  legs:
    uav1:
      start_m:
      - -1139.1080576538316
      - -2775.3273072889283
      - 0.0
      velocity_mps:
      - 75.75720099028604
      - 185.09685707249977
      - 0.0
    uav2:
      start_m:
      - -136.40565387154427
      - -2996.897359800367
      - 0.0
      velocity_mps:
      - 9.057995546513455
      - 199.79477649998597
      - 0.0
    uav3:
      start_m:
      - 805.7921585712095
      - -2889.7579371298884
      - 0.0
      velocity_mps:
      - -53.63006763200677
      - 192.67541577945636
      - 0.0
    uav4:
      start_m:
      - 2029.6516763315835
      - -2209.1886122082847
      - 0.0
      velocity_mps:
      - -135.3347303122572
      - 147.25661537366875
      - 0.0
    uav5:
      start_m:
      - 2685.2093613788397
      - -1337.7782821263097
      - 0.0
      velocity_mps:
      - -179.00754140276388
      - 89.19809482796022
      - 0.0
    uav6:
      start_m:
      - 2996.5558149639264
      - 143.7400468067424
      - 0.0
      velocity_mps:
      - -199.76120294533666
      - -9.770455354384513
      - 0.0
    uav7:
      start_m:
      - 2882.428227495452
      - 831.6295696116625
      - 0.0
      velocity_mps:
      - -192.17069584768697
      - -55.41140367664209
      - 0.0
    uav8:
      start_m:
      - 2201.9571457945294
      - 2037.4968296124825
      - 0.0
      velocity_mps:
      - -146.9298029563822
      - -135.68947270587614
      - 0.0
    uav9:
      start_m:
      - 1118.2565047477956
      - 2783.7935866152206
      - 0.0
      velocity_mps:
      - -74.67932166940051
      - -185.5343604699631
      - 0.0
    uav10:
      start_m:
      - -178.27804785350492
      - 2994.6989125720115
      - 0.0
      velocity_mps:
      - 11.741857209787073
      - -199.6550244528421
      - 0.0
    uav11:
      start_m:
      - -1111.9175372395694
      - 2786.331068819427
      - 0.0
      velocity_mps:
      - 74.05365898795428
      - -185.78497137953806
      - 0.0
    uav12:
      start_m:
      - -2182.4610751472965
      - 2058.365785845132
      - 0.0
      velocity_mps:
      - 145.60984289286404
      - -137.10497311445508
      - 0.0
    uav13:
      start_m:
      - -2782.0305283112425
      - 1122.6343298472875
      - 0.0
      velocity_mps:
      - 185.43614890999476
      - -74.92285817712944
      - 0.0
    uav14:
      start_m:
      - -2993.6545723844974
      - 195.03348414515452
      - 0.0
      velocity_mps:
      - 199.5872443940663
      - -12.84258055000094
      - 0.0
    uav15:
      start_m:
      - -2833.91187568685
      - -984.3492735398917
      - 0.0
      velocity_mps:
      - 188.92980161071335
      - 65.6165380322407
      - 0.0
    uav16:
      start_m:
      - -2350.303269469648
      - -1864.4240639750274
      - 0.0
      velocity_mps:
      - 156.7529858175159
      - 124.21151893964448
      - 0.0
aircraft:
- id: uav1
  model: point_mass
- id: uav2
  model: point_mass
- id: uav3
  model: point_mass
- id: uav4
  model: point_mass
- id: uav5
  model: point_mass
- id: uav6
  model: point_mass
- id: uav7
  model: point_mass
- id: uav8
  model: point_mass
- id: uav9
  model: point_mass
- id: uav10
  model: point_mass
- id: uav11
  model: point_mass
- id: uav12
  model: point_mass
- id: uav13
  model: point_mass
- id: uav14
  model: point_mass
- id: uav15
  model: point_mass
- id: uav16
  model: point_mass
obstacles:
- center_m:
  - -462.9867273145398
  - -1107.1253433694521
  - -3.8461852829779364
  radius_m: 15.0
