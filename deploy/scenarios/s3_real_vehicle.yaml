# Paper Scenario 3 on a real vehicle (docs/real_vehicle.md): the safety-filter file
# (s3_safety_filter.yaml) with first-order motors, MEMS sensors and a state estimator process,
# 5-7 ms of latency on every link of the chain and the cascaded attitude law. The obstacles,
# goal, disturbance and BLF gains are the paper's. Schema: docs/scenario_schema.md.
name: s3_real_vehicle
description: "Paper Scenario 3 on a real vehicle: motors with 30 ms lag and T/W 3, MEMS sensors and a state estimator, 5-7 ms on every inner link, the cascaded attitude law and the safety filter"
duration_s: 60
seed: 1
rates: {plant_hz: 1000, attitude_hz: 1000, position_hz: 200, perception_hz: 50}

vehicle:  # model (2) parameters
  mass_kg: 2.0                                  # M
  inertia_kg_m2: [1.24e-3, 1.24e-3, 2.48e-3]    # J = 1.24e-3 diag(1, 1, 2)
  linear_drag_kg_s: 0.01                        # K_d
  angular_drag_kg_m2_s: 0.01                    # K_a
  gravity_m_s2: 9.81
  rotors: {arm_length_m: 0.1, lift_coeff: 1.0e-5, drag_torque_coeff: 1.0e-7,
           max_speed_rad_s: 1213, actuator: rotors,
           time_constant_s: 0.03, min_speed_rad_s: 150}   # first-order motors, idle speed

initial_state:
  position_m: [10, 10, 10]
  velocity_m_s: [-3, 0, 1]
  euler_deg: [0, 0, 0]
  body_rate_rad_s: [0, 0, 0]

disturbance:  # as printed; fixes.torque_disturbance_scale scales tau_d
  force_N: {terms: [{omega_rad_s: 1.0, sin: [0, 0, 1]}]}       # f_d = sin(t) [0, 0, 1]
  torque_N_m: {terms: [{omega_rad_s: 1.0, sin: [1, 1, 1]}]}    # tau_d = sin(t) [1, 1, 1]

goal:
  waypoints_m: [[0, 0, 0]]
  waypoint_tolerance_m: 0.5
  goal_tolerance_m: 0.1
  yaw_deg: 0

obstacles:
  - id: 1
    initial_position_m: [-4, -2, 1]
    velocity_m_s:  # [2 sin(0.5 t), 2 cos(0.5 t), 0]
      terms: [{omega_rad_s: 0.5, sin: [2, 0, 0], cos: [0, 2, 0]}]
    safety_radius_m: 1.5
  - id: 2
    initial_position_m: [-1, -1, -7]
    velocity_m_s: {constant: [-0.9, -0.9, 0.9]}
    safety_radius_m: 2.95
  - id: 3
    initial_position_m: [9, 9, 9]
    velocity_m_s:  # [-sin(0.5 t), -cos(0.5 t), -sin(0.5 t)]
      terms: [{omega_rad_s: 0.5, sin: [-1, 0, -1], cos: [0, -1, 0]}]
    safety_radius_m: 2
  - id: 4
    initial_position_m: [3, 4, 5]
    velocity_m_s:  # [-cos(0.5 t), cos(0.5 t), sin(0.5 t)]
      terms: [{omega_rad_s: 0.5, sin: [0, 0, 1], cos: [-1, 1, 0]}]
    safety_radius_m: 2.5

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
    barrier_rate_1_s: 1.8           # gamma of hdot >= -gamma h: gamma * attitude_lag_s = 0.3, as 5 * 0.06 for the AMFC
    attitude_lag_s: 0.17            # the cascaded loop with 30 ms motors and 24 ms of inner latency: 63 % of a tilt step at 164 ms (docs/real_vehicle.md)
    predict_state: true             # predict over the state's age with the commands sent
    braking_fraction: 0.8           # of the braking capacity along each obstacle's normal
    thrust_reserve_fraction: 0.1    # of 4 k_l omega_max^2, kept for the torques
    force_disturbance_bound_N: 1.0  # |f_d| <= 1 N (the paper's f_d = sin(t) [0, 0, 1] N)
    obstacle_accel_bound_m_s2: 2.0  # |x_ddot_o| bound
    tangential_bias_m_s2: 1.0       # breaks head-on deadlocks
    velocity_sigmas: 2.0            # track velocity std added to the closing speed
    blf_max_distance_ratio: 0.99    # gamma_i of (10) capped in (12)-(13) while the filter is on
    closing_acceleration_over_lag: true   # a slow inner loop keeps accelerating into a sphere while it turns
  disturbance_observer: {enabled: auto, bandwidth_rad_s: 4.0, max_force_N: 3.0}  # auto: with the filter

attitude_control:  # the cascaded SO(3) law (docs/attitude_control.md); the AMFC numbers stay for law: amfc
  law: cascaded
  latency_compensation: true  # predict the attitude over the state's age
  cascaded:
    attitude_gain_1_s: [7, 7, 4]         # K_R
    rate_p_gain_1_s: [20, 20, 12]        # K_w
    rate_i_gain_1_s2: [8, 8, 2]          # K_i
    rate_d_gain: [0, 0, 0]
    max_rate_rad_s: [4, 4, 2]
    rate_integral_limit_rad: 0.3
    inertia_kg_m2: [1.24e-3, 1.24e-3, 2.48e-3]   # J_hat: identified (here: the true J)
  q_diag: [0.01, 0.01, 0.01]
  gamma1_diag: [1000, 1000, 1000]
  gamma2_diag: [1, 1, 1]
  beta1: 1.0
  beta2: 1.0
  euler_p_gain_1_s: 20.0
  p0_diag: [0, 0, 0]
  thrust_projection: auto   # f_sp (b3 . b3_sp) while the attitude turns; auto: with the filter

fixes:  # docs/fixes.md; all enabled: false = the paper as printed
  thrust_floor: {enabled: true, u3_min_fraction_of_weight: 0.2, tilt_limit_deg: 60}
  torque_disturbance_scale: {enabled: true, scale: 1.0e-3}
  zero_euler_accel_feedforward: {enabled: true}
  attractive_speed_limit: {enabled: true, max_speed_m_s: 2.0}
  adaptive_gain_projection: {enabled: true, v_hat_limit: 1.0}   # fix 5, docs/fixes.md

# Not in the paper: what the vehicle senses and the estimator that flies on it (docs/estimation.md).
# A BMI088-class IMU at 1 kHz and motion-capture pose fixes at 100 Hz.
sensors:
  gyro_noise_rad_s: 0.005             # per sample (0.014 deg/s/sqrt(Hz) at 500 Hz bandwidth)
  gyro_bias_rad_s: [0.01, -0.01, 0.005]
  accel_noise_m_s2: 0.04              # per sample (175 ug/sqrt(Hz) at 500 Hz bandwidth)
  accel_bias_m_s2: [0.02, -0.02, 0.03]
  position_noise_m: 0.005
  velocity_noise_m_s: 0.05
  attitude_noise_rad: 0.01            # 0.57 deg
  fix_hz: 100
estimator:
  enabled: true
  attitude_gain_1_s: 2.0              # k_P of the complementary filter
  gyro_bias_gain_1_s2: 0.5            # k_I
  max_gyro_bias_rad_s: 0.2
  accel_noise_m_s2: 0.1
  position_noise_m: 0.005
  velocity_noise_m_s: 0.05

# The mixer judges a ThrustTorque by the age of the state it derives from: three links of 5-7 ms
# make that up to 24 ms, so the default 20 ms timeout would hover on commands that are in time.
# In real time the plant's actuator watchdog waits 50 command periods, not 3: the RotorCommand
# link's jitter and two loaded cores leave gaps between arrivals (up to 23 ms measured).
failsafe:
  mixer: {input_timeout_s: 0.05}
  plant: {command_timeout_periods: 50}

# 5 ms plus 0-2 ms uniform jitter on every link of the chain (docs/faults.md).
faults:
  links:
    - {topic: SensorReadings, latency_ms: {uniform: [5, 7]}}
    - {topic: StateEstimate, reader: position_control, latency_ms: {uniform: [5, 7]}}
    - {topic: StateEstimate, reader: attitude_control, latency_ms: {uniform: [5, 7]}}
    - {topic: AttitudeSetpoint, latency_ms: {uniform: [5, 7]}}
    - {topic: ThrustTorque, latency_ms: {uniform: [5, 7]}}
    - {topic: RotorCommand, latency_ms: {uniform: [5, 7]}}

chance_constraint: {enabled: false}

output: {trajectory_decimation: 10}
