# Eight cars, four booths, and every car may take every booth: the
# scenario of planner.reachable_games. The cars, waves, station and robust
# model are those of eight_cars_four_booths_robust.yaml, but each car's
# options are all four booths (equal weights 15; it leans slightly towards
# the booth in front of it), so a game of two cars has 4 x 4 combinations.
# With planner.reachable_games each step a car's games have only the booths
# it can still reach (the reachability check of planner.reachable_only):
# once the station is close, a car in an outer lane keeps one or two
# options, and a pair solves a few games instead of sixteen
# (common/model.md section 4, "Options a car can still reach").

name: eight_cars_every_booth_robust
description: >-
  Eight L0 cars in two waves of four, four booths at y = 18, 12, 6 and 0,
  every booth an option of every car, the robust model, interaction groups
  of at most two cars and games over the booths each car can still reach.

# Time: forward Euler with dt for the world, the games and the planners alike;
# 220 steps = 44 s: the last cars pass the station too.
dt: 0.2
steps: 220

# Two cars closer than this (m, between their positions) count as a collision
# in summary.json.
collision_distance: 2.5

# Vehicle model (model.md section 1): kinematic model with wheelbase L and the
# control box a in [a_min, a_max] m/s^2, delta in [delta_min, delta_max] rad.
vehicle:
  wheelbase: 3.0
  a_min: -2.0
  a_max: 1.0
  delta_min: -0.1
  delta_max: 0.1

# Toll-station geometry (model.md section 2, widened to four lanes). Booths
# are numbered from 1 in this file, top to bottom: booth 1 at y = 18,
# booth 2 at y = 12, booth 3 at y = 6, booth 4 at y = 0: lanes 6 m apart.
# Between neighbouring lanes a row of station circles (radius 1.75, centres
# 1.75 m apart from x = 50 to 80) at y = 15, 9 and 3.
geometry:
  road_y_min: -1.5
  road_y_max: 19.5
  booth_y: [18.0, 12.0, 6.0, 0.0]
  obstacle_rows:
    - {x_start: 50.0, x_spacing: 1.75, x_end: 80.0, y: 15.0, radius: 1.75}
    - {x_start: 50.0, x_spacing: 1.75, x_end: 80.0, y: 9.0, radius: 1.75}
    - {x_start: 50.0, x_spacing: 1.75, x_end: 80.0, y: 3.0, radius: 1.75}
  station_x_min: 50.0
  station_x_max: 80.0
  pass_x: 85.0

# Stage cost of every player (model.md section 3). Option-independent part:
costs:
  w_heading: 1.0       # phi^2
  w_speed: 1.0         # (v - v_ref)^2
  v_ref: 3.0
  w_road: 50.0         # exp((py - edge)^2) beyond either road edge
  w_min_speed: 50.0    # exp((v - v_min)^2) below v_min
  v_min: 2.0
  w_proximity: 150.0   # per ordered car pair: min(exp(min(d - d_prox, 0)^2), cap)
  d_prox: 7.0          # REQUIRED (the experiments differ in it)
  proximity_cap: 1.0e5
  w_obstacle: 150.0    # per station circle: exp(min(dist - radius, 0)^2)
  w_steer: 10.0        # delta^2
  w_accel: 1.0         # a^2
  w_barrier: 50.0      # soft control-box barrier q1 (exp(q2 (u - u_max)) - 1) + ...
  barrier_q1: 1.0
  barrier_q2: 5.0
  # Option-dependent part c_D for a player choosing booth l:
  #   tracking: w_l (py - booth_y_l)^2 once px >= px_lb (what the authors simulated)
  #   reward:   -w_l exp(-((py - booth_y_l) / reward_width)^2) once px >= px_lb
  # Here the reward form: a LARGER weight is the PREFERRED booth (the paper's
  # reading), plus the centring term lane_centering (py - booth_y_l)^2.
  lane_form: reward
  px_lb: 30.0          # REQUIRED: the lane cost switches on once px >= px_lb
  reward_width: 12.0   # wide: the reward says which booth
  lane_centering: 0.1  # + 0.1 (py - booth_y)^2: keeps the car in its lane

# The eight cars: wave 1 at x = 0 to 6, wave 2 30 m behind it; each car a
# little off its lane's centre. Booth numbers are 1-based; z0 has one entry
# per option, in the order of the options.
vehicles:
  - name: car1
    x0: [0.0, 17.25, 0.0, 3.0]
    options:         # every booth
      - {booth: 1, weight: 15.0}
      - {booth: 2, weight: 15.0}
      - {booth: 3, weight: 15.0}
      - {booth: 4, weight: 15.0}
    z0: [0.01, 0.0, 0.0, 0.0]   # leaning towards booth 1, in front of it
    policy: L0
  - name: car2
    x0: [2.0, 11.50, 0.0, 3.0]
    options:         # every booth
      - {booth: 1, weight: 15.0}
      - {booth: 2, weight: 15.0}
      - {booth: 3, weight: 15.0}
      - {booth: 4, weight: 15.0}
    z0: [0.0, 0.01, 0.0, 0.0]   # leaning towards booth 2, in front of it
    policy: L0
  - name: car3
    x0: [4.0, 6.50, 0.0, 3.0]
    options:         # every booth
      - {booth: 1, weight: 15.0}
      - {booth: 2, weight: 15.0}
      - {booth: 3, weight: 15.0}
      - {booth: 4, weight: 15.0}
    z0: [0.0, 0.0, 0.01, 0.0]   # leaning towards booth 3, in front of it
    policy: L0
  - name: car4
    x0: [6.0, 0.75, 0.0, 3.0]
    options:         # every booth
      - {booth: 1, weight: 15.0}
      - {booth: 2, weight: 15.0}
      - {booth: 3, weight: 15.0}
      - {booth: 4, weight: 15.0}
    z0: [0.0, 0.0, 0.0, 0.01]   # leaning towards booth 4, in front of it
    policy: L0
  - name: car5
    x0: [-30.0, 17.25, 0.0, 3.0]
    options:         # every booth
      - {booth: 1, weight: 15.0}
      - {booth: 2, weight: 15.0}
      - {booth: 3, weight: 15.0}
      - {booth: 4, weight: 15.0}
    z0: [0.01, 0.0, 0.0, 0.0]   # leaning towards booth 1, in front of it
    policy: L0
  - name: car6
    x0: [-28.0, 11.50, 0.0, 3.0]
    options:         # every booth
      - {booth: 1, weight: 15.0}
      - {booth: 2, weight: 15.0}
      - {booth: 3, weight: 15.0}
      - {booth: 4, weight: 15.0}
    z0: [0.0, 0.01, 0.0, 0.0]   # leaning towards booth 2, in front of it
    policy: L0
  - name: car7
    x0: [-26.0, 6.50, 0.0, 3.0]
    options:         # every booth
      - {booth: 1, weight: 15.0}
      - {booth: 2, weight: 15.0}
      - {booth: 3, weight: 15.0}
      - {booth: 4, weight: 15.0}
    z0: [0.0, 0.0, 0.01, 0.0]   # leaning towards booth 3, in front of it
    policy: L0
  - name: car8
    x0: [-24.0, 0.75, 0.0, 3.0]
    options:         # every booth
      - {booth: 1, weight: 15.0}
      - {booth: 2, weight: 15.0}
      - {booth: 3, weight: 15.0}
      - {booth: 4, weight: 15.0}
    z0: [0.0, 0.0, 0.0, 0.01]   # leaning towards booth 4, in front of it
    policy: L0

# iLQ feedback-Nash solver of every subgame (model.md section 4): horizon
# 15 steps (3 s), 36 iterations without early stop, line search over the
# step scalings keeping the lowest social cost, cold start every step.
solver:
  horizon: 15
  iterations: 36
  step_scalings: [0.01, 0.5075, 1.005, 1.5025, 2.0]
  stop_tolerance: 0.0
  warm_start: false
  # interaction groups: at most two cars per game (at most 4 x 4 games a
  # pair, fewer once planner.reachable_games drops booths out of reach);
  # cars more than 20 m apart (in driving order) never share one
  max_players: 2
  group_gap: 20.0

# Opinion dynamics (model.md section 5): the authors' operational GiNOD and
# Price of Indecision, look-ahead L = 5, damping d = 0.1, bias b = 0,
# attention lambda' = -m lambda + rho (PoI - 1) with m = 0.5, rho = 0.8.
ginod:
  form: operational
  poi_form: operational
  lookahead: 5
  damping: 0.1
  bias: 0.0
  std_epsilon: 1.0e-5
  attention_decay: 0.5
  attention_gain: 0.8
  lambda0: 0.0
  poi_cap: 10.0
  poi_opinion_norm_cutoff: 10.0
  formed_threshold: 0.9   # summary: opinion formed once max softmax(z) > 0.9
  # robust value bias (value_bias 1 by default): each own booth's expected value
  # against the best other booth, not against the mean of all three
  value_bias_form: best_rival

# Model options (model.md section 8): the textbook mathematics.
options:
  keep_control_gradient: true
  value_half: true
  swap_nominal_index: false
  l1_opinion_step: ginod

# Explicit symmetry breaking: off, z0 is already asymmetric.
symmetry:
  seed: 0
  sigma: 0.0

# QMDP planners (model.md section 6): W = diag(w_a, w_delta); NLopt budget;
# the safe fallback control when a solve fails.
planner:
  w_a: 5.0
  w_delta: 5.0
  max_evaluations: 200
  tolerance: 1.0e-10
  fallback_accel: -1.0
  fallback_heading_gain: 0.5
  # each step a car's games have only the booths it can still reach
  # (false: all four in every game)
  reachable_games: true
