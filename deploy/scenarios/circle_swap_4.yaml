# Four vehicles swap through a circle (docs/multi_vehicle.md): circle_swap_8.yaml with every
# other vehicle, the one the distributed tests fly on each vendor. Each starts on a circle of 6 m
# radius at 5 m height and flies to the opposite point, through 4 shared static obstacles set
# about the centre. Every vehicle sees the other three as obstacles of radius r_i + r_j, tracked
# from their VehicleState with its own measurement noise, with Prop. 1 radii. The vehicle model,
# controllers and fixes are those of s1_safety_filter.yaml (rotors at T/W 3, safety filter on).
# Schema: docs/scenario_schema.md.
name: circle_swap_4
description: "Four vehicles swap through a circle with four shared obstacles: reciprocal avoidance, Prop. 1 radii, safety filter"
duration_s: 20
seed: 1
rates: {plant_hz: 1000, attitude_hz: 1000, position_hz: 200, perception_hz: 50}

vehicle:  # model (2) parameters
  mass_kg: 2.0                                  # M
  inertia_kg_m2: [1.24e-3, 1.24e-3, 2.48e-3]    # J = 1.24e-3 diag(1, 1, 2)
  linear_drag_kg_s: 0.01                        # K_d
  angular_drag_kg_m2_s: 0.01                    # K_a
  gravity_m_s2: 9.81
  rotors: {arm_length_m: 0.1, lift_coeff: 1.0e-5, drag_torque_coeff: 1.0e-7,
           max_speed_rad_s: 1213, actuator: rotors}

disturbance:  # as printed; fixes.torque_disturbance_scale scales tau_d
  force_N: {terms: [{omega_rad_s: 1.0, sin: [0, 0, 1]}]}       # f_d = sin(t) [0, 0, 1]
  torque_N_m: {terms: [{omega_rad_s: 1.0, sin: [1, 1, 1]}]}    # tau_d = sin(t) [1, 1, 1]

# Vehicle k (1, 3, 5, 7) starts at angle 45 (k - 1) deg and flies to the opposite point; r_i = 0.3 m each. At
# its goal each vehicle settles about 0.15 m outward of it (the BLF's repulsion from the ring of
# the others, against the weak attraction k1 = 0.1) and f_d swings it +-0.2 m vertically: hence
# a goal tolerance of 0.3 m (docs/multi_vehicle.md).
vehicles:
  - {id: 1, radius_m: 0.3, initial_state: {position_m: [6, 0, 5]},
     goal: {waypoints_m: [[-6, 0, 5]], goal_tolerance_m: 0.3}}
  - {id: 3, radius_m: 0.3, initial_state: {position_m: [0, 6, 5]},
     goal: {waypoints_m: [[0, -6, 5]], goal_tolerance_m: 0.3}}
  - {id: 5, radius_m: 0.3, initial_state: {position_m: [-6, 0, 5]},
     goal: {waypoints_m: [[6, 0, 5]], goal_tolerance_m: 0.3}}
  - {id: 7, radius_m: 0.3, initial_state: {position_m: [0, -6, 5]},
     goal: {waypoints_m: [[0, 6, 5]], goal_tolerance_m: 0.3}}

obstacles:  # shared by all, static; x_dot_{o,i} = 0
  - {id: 1, initial_position_m: [2.5, 1.2, 5], safety_radius_m: 0.8, semi_axes_m: [0.5, 0.5, 0.5]}
  - {id: 2, initial_position_m: [-1.2, 2.5, 5], safety_radius_m: 0.8, semi_axes_m: [0.5, 0.5, 0.5]}
  - {id: 3, initial_position_m: [-2.5, -1.2, 5], safety_radius_m: 0.8, semi_axes_m: [0.5, 0.5, 0.5]}
  - {id: 4, initial_position_m: [1.2, -2.5, 5], safety_radius_m: 0.8, semi_axes_m: [0.5, 0.5, 0.5]}

position_control:  # (12)-(14), Theorem 1
  velocity_mode: known
  k1: 0.1
  k2: 0.001
  adapt_leak: 5.0          # k_d of (14)
  c1: 1.0
  c2: 5.0
  alpha_d_m_s: 0.1
  tau2_s: 0.5
  eps1: 1.0e-6
  fq_hat0: 0.1
  z2_0_m_s: [0.1, 0.1, 0.1]
  obstacle_defaults: {k2: 0.001, c: 3.0, exit_time_s: 0.5}   # k_{2,i}, c_{i,o}, T_{s,i}
  safety_filter:  # beyond the paper, between (12a) and (29)-(30): docs/safety_filter.md
    enabled: true
    standoff_m: 0.1                 # delta_0 kept beyond R_i
    barrier_rate_1_s: 5.0           # gamma of hdot >= -gamma h
    attitude_lag_s: 0.06            # the attitude loop's response lag (measured, docs/safety_filter.md)
    predict_state: true             # predict over the state's age with the commands sent
    braking_fraction: 0.8           # of the braking capacity along each obstacle's normal
    thrust_reserve_fraction: 0.1    # of 4 k_l omega_max^2, kept for the torques
    force_disturbance_bound_N: 1.0  # |f_d| <= 1 N (the paper's f_d = sin(t) [0, 0, 1] N)
    obstacle_accel_bound_m_s2: 4.0  # |x_ddot_o| bound: the other vehicles brake and turn
    tangential_bias_m_s2: 1.0       # breaks head-on deadlocks: the same hand for every vehicle
    velocity_sigmas: 2.0            # track velocity std added to the closing speed
    blf_max_distance_ratio: 0.99    # gamma_i of (10) capped in (12)-(13) while the filter is on
  disturbance_observer: {enabled: auto, bandwidth_rad_s: 4.0, max_force_N: 3.0}  # auto: with the filter

attitude_control:  # AMFC (33)
  q_diag: [0.01, 0.01, 0.01]
  gamma1_diag: [1000, 1000, 1000]
  gamma2_diag: [1, 1, 1]
  beta1: 1.0
  beta2: 1.0
  euler_p_gain_1_s: 20.0
  p0_diag: [0, 0, 0]
  thrust_projection: auto   # f_sp (b3 . b3_sp) while the attitude turns; auto: with the filter

fixes:  # docs/fixes.md
  thrust_floor: {enabled: true, u3_min_fraction_of_weight: 0.2, tilt_limit_deg: 60}
  torque_disturbance_scale: {enabled: true, scale: 1.0e-3}
  zero_euler_accel_feedforward: {enabled: true}
  attractive_speed_limit: {enabled: true, max_speed_m_s: 2.0}
  adaptive_gain_projection: {enabled: true, v_hat_limit: 1.0}   # fix 5, docs/fixes.md

# Each vehicle measures the others (and the obstacles) with 5 cm of noise per axis, through a
# constant-velocity Kalman filter; Prop. 1 inflates every radius by the track's covariance.
perception:
  measurement_cov_m2: [0.0025, 0.0025, 0.0025]
  accel_noise_m_s2: 2.0
chance_constraint: {enabled: true, delta: 0.05}

output: {trajectory_decimation: 10}
