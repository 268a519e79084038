# yaml-language-server: $schema=scenario.schema.json
# Paper 002 ("Model of motion route of UAV operations with obstacles avoidance"): two aircraft
# planned around obstacles, air-defence and electronic-warfare (EW) zones, then flown along
# their routes. `uavswarm plan --scenario ros_ws/config/paper002_threats.yaml --out DIR` prints
# the ranked routes and draws the map; `ros_ws/launch/swarm.sh --scenario ...` starts the planner
# node, which publishes each route on /uavK/reference, and two aircraft processes fly them.
#
# The paper gives no numbers: every value below is ours. How we read the paper:
# - Eq. 1 / 22: each aircraft's route joins a start and a goal pose with |κ| < κ_max; here the
#   routes are planar at each aircraft's altitude (eq. 22 is in (x, y, θ)) and κ_max = 1/R with
#   R = V²/(g tan φ_max): V = 25 m/s, φ_max = 30 deg, g = 9.8 m/s² give R = 110.5 m.
# - Eq. 21, O_obstacle ∩ O_safety = ∅: every obstacle is kept beyond the safety radius r_s =
#   safety_radius_m by the flight; the routes keep r_s + following_margin_m, the margin being at
#   least the path follower's derived cross-track bound (the loader checks it: 1.08 m here).
# - Obstacles "modeled in the form of polygons, the areas and coordinates of which are known":
#   a polygon (a built-up block) and a cylinder (a mast on a hill), both vertical prisms.
# - "Air defense zones should be completely excluded ... by cutting the scheme": a wall of three
#   air-defence discs across x = 1500 m with two gaps; no route enters a disc (zone_margin_m = 0).
# - EW zones suppress the control link ("switchgear") with a probability p: the short gap is held
#   by a jammer with p = 0.3 on entry; a weaker jammer (p = 0.05 per km flown inside) covers the
#   north-east. A route's total suppression probability is 1 − Π(1 − p_k); routes are ranked by it.
# - "Lance-Williams hierarchical clustering": complete linkage of the 100 m cells' (air-defence,
#   EW per km) signatures, cut at 0.1, into no-fly, impaired-control and free clusters;
#   "strong connection method": the route graph with the no-fly cells cut out must keep start
#   and goal in one strongly connected component.
# - Eq. 23's garbled constraints Ш_safety, Ш_length: the aircraft keep separation_m = 100 m at
#   equal times along their timed routes, and the shortest such routes are taken; a conflict is
#   resolved by an intermediate point or a departure delay (Fig. 3). A flown plan may not delay
#   a departure (the aircraft are airborne from t = 0): the loader says so if one would.
# - Both aircraft "are homogeneous in their physical capabilities ... same speed and curvature
#   limitations" (the paper's two-UAV example): same model, airspeed and bank limit.
#
# The aircraft are autopilot-level kinematic models (paper 000 eq. 1) with a first-order course
# hold (τ_χ = 1 s): the guidance is Beard & McLain's line and orbit vector fields with half-plane
# switching (ch. 10-11) at 20 Hz. Gains: ζ ≥ 1 of both loops asks k_path ≤ π/(8 χ_∞ V τ) = 0.015
# /m and k_orbit ≤ R/(4 V τ) = 1.105 (the loader checks both). Broadcasts: a position report
# once a second (the path follower does not use them; they keep the swarm's traffic as usual).
name: paper002_threats
description: Paper 002, two aircraft planned around obstacles, air-defence and EW zones, flown along their routes.
duration_s: 185.0
step_s: 0.05            # 20 Hz guidance and plant step
safety_distance_m: 20.0 # a pair closer than this counts as a collision
formation:
  type: planned_routes  # each aircraft flies its planned route; p_d(t) = the route at V from its departure
models:
  small_fixed_wing:
    kind: kinematic
    tau_course_s: 1.0
    tau_airspeed_s: 2.0
    tau_altitude_s: 2.0
    tau_climb_s: 0.5
    min_airspeed_mps: 15.0
    max_airspeed_mps: 35.0
    max_turn_rate_degps: 25.0   # the route's turns ask V/R = 13.0 deg/s, 13.7 with the follower's corrections
    max_climb_rate_mps: 3.0
aircraft:               # initial states: the planner's start poses, at their altitude and airspeed (no `initial:`)
  - {id: uav1, model: small_fixed_wing}
  - {id: uav2, model: small_fixed_wing}
guidance:
  type: path_following
  line_gain_per_m: 0.012        # k_path (ζ = 1.12)
  approach_angle_deg: 60.0      # χ_∞
  orbit_gain: 1.0               # k_orbit (ζ = 1.05 at R)
communication:
  trigger:
    policy: periodic
    periodic: {period_steps: 20}        # once a second
  graph: {type: complete}
  estimate: zero_order_hold
planner:
  area: {x_min_m: 0.0, x_max_m: 3000.0, y_min_m: 0.0, y_max_m: 2000.0, cell_m: 100.0}
  safety_radius_m: 30.0
  following_margin_m: 1.5
  separation_m: 150.0
  routes_per_aircraft: 3
  deconfliction: {delays: false}   # airborne from t = 0: a conflict is resolved by an intermediate point (Fig. 3)
  obstacles:
    - {type: cylinder, center_m: [800.0, 1300.0], radius_m: 120.0}
    - {type: polygon, vertices_m: [[2150.0, 1250.0], [2450.0, 1250.0], [2450.0, 1450.0], [2300.0, 1550.0], [2150.0, 1450.0]]}
  air_defence:
    - {name: SAM south, center_m: [1500.0, 100.0], radius_m: 230.0}
    - {name: SAM centre, center_m: [1500.0, 900.0], radius_m: 230.0}
    - {name: SAM north, center_m: [1500.0, 1250.0], radius_m: 230.0}
  ew_zones:
    - {name: gap jammer, center_m: [1500.0, 500.0], radius_m: 250.0, suppression_probability: 0.3, model: per_entry}
    - {name: NE jammer, center_m: [2600.0, 1900.0], radius_m: 400.0, suppression_probability: 0.05, model: per_km}
  aircraft:
    uav1:
      start: {position_m: [100.0, 500.0], yaw_deg: 0.0}    # heading east
      goal: {position_m: [2900.0, 500.0], yaw_deg: 0.0}
      airspeed_mps: 25.0
      max_bank_deg: 30.0
      altitude_m: 150.0
    uav2:
      start: {position_m: [100.0, 700.0], yaw_deg: 0.0}
      goal: {position_m: [2900.0, 300.0], yaw_deg: 0.0}
      airspeed_mps: 25.0
      max_bank_deg: 30.0
      altitude_m: 150.0
