# Two vehicles swap places head-on (docs/multi_vehicle.md): exactly on one line, at one height,
# with no disturbance and noiseless perception. Both run the same law, so only what is not
# mirror-symmetric between them can break the tie: the safety filter's tangential bias, and the
# vehicles' own dynamics (same yaw, opposite directions; rotor spin). They pass. The
# vehicle model and controllers are those of circle_swap_8.yaml. Schema: docs/scenario_schema.md.
name: swap_head_on_2
description: "Two vehicles swap head-on on one line, no disturbance, no noise: reciprocal avoidance must not deadlock"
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

vehicles:
  - {id: 1, radius_m: 0.3, initial_state: {position_m: [-5, 0, 5]},
     goal: {waypoints_m: [[5, 0, 5]], goal_tolerance_m: 0.3}}
  - {id: 2, radius_m: 0.3, initial_state: {position_m: [5, 0, 5]},
     goal: {waypoints_m: [[-5, 0, 5]], goal_tolerance_m: 0.3}}

obstacles: []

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

chance_constraint: {enabled: false}

output: {trajectory_decimation: 10}
