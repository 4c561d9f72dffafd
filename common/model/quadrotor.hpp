#pragma once
// The plant: rotor model (1) and rigid-body dynamics (2)-(3), integrated with fixed-step RK4.
// The inertia J appears only here; no controller may read QuadrotorParams::inertia.
#include "model/signal.hpp"
#include "model/types.hpp"

namespace blf {

enum class ActuatorModel {
  kRotors,  // thrust/torque from omega_k^2 >= 0 via (1); speeds clamped to [0, omega_max]
  kIdeal,   // signed squares: any (f, tau) the mixer asks for is produced (paper as printed)
};

struct RotorGeometry {
  double arm_length_m = 0.1;        // L
  double lift_coeff = 1e-5;         // k_l [N s^2/rad^2]
  double drag_torque_coeff = 1e-7;  // k_d [N m s^2/rad^2]
  double max_speed_rad_s = 0.0;     // omega_max; 0 = unlimited (the paper)
  ActuatorModel actuator = ActuatorModel::kRotors;
  // Not in the paper: first-order motors, d(omega_k)/dt = (omega_cmd,k - omega_k) / time_constant
  // (0 = instantaneous, the paper), and an idle speed below which a running motor cannot turn
  // (a command of 0 still stops it).
  double time_constant_s = 0.0;
  double min_speed_rad_s = 0.0;
};

struct QuadrotorParams {
  double mass_kg = 2.0;                          // M (known to the controllers)
  Mat3 inertia_kg_m2 = Mat3::Identity() * 1e-3;  // J (plant only)
  double linear_drag_kg_s = 0.01;                // K_d
  double angular_drag_kg_m2_s = 0.01;            // K_a
  double gravity_m_s2 = 9.81;                    // g
  RotorGeometry rotors;
};

struct Disturbance {
  Signal3 force_N;     // f_d(t), world frame
  Signal3 torque_N_m;  // tau_d(t), body frame
};

struct QuadState {
  Vec3 position_m = Vec3::Zero();       // p, world
  Vec3 velocity_m_s = Vec3::Zero();     // v, world
  Vec3 euler_rad = Vec3::Zero();        // [phi, theta, psi]
  Vec3 body_rate_rad_s = Vec3::Zero();  // omega, body
};

struct Wrench {
  double thrust_N = 0.0;           // f, along body z
  Vec3 torque_N_m = Vec3::Zero();  // tau, body
};

// The largest collective thrust 4 k_l omega_max^2 of (1) [N]; 0 when the rotors are unlimited
// (omega_max = 0, or the ideal actuator).
double rotor_thrust_limit_N(const RotorGeometry& g);

// Eq. (1): rotor speeds -> (f, tau). Applies the actuator model (clamp or signed squares).
Wrench wrench_from_rotor_speeds(const RotorGeometry& g, const Vec4& rotor_speed_rad_s);

// The 4x4 matrix of eq. (1), mapping omega_k^2 to [f, tau_b1, tau_b2, tau_b3].
Mat4 allocation_matrix(const RotorGeometry& g);

// Time derivative of the state, eq. (2), for a wrench held constant over the step.
QuadState dynamics(const QuadrotorParams& q, const QuadState& s, const Wrench& w,
                   const Vec3& force_disturbance_N, const Vec3& torque_disturbance_N_m);

// One RK4 step of (2) over [t, t + h] with the rotor speeds held (zero-order hold).
QuadState rk4_step(const QuadrotorParams& q, const Disturbance& d, const QuadState& s,
                   const Vec4& rotor_speed_rad_s, double t, double h);

// The speed a rotor command asks of the motors: clamped to [min_speed, max_speed] for real
// rotors (0 stays 0); as is for the ideal actuator.
Vec4 reachable_rotor_speeds(const RotorGeometry& g, const Vec4& command_rad_s);

// First-order motors over dt [s] from `speed` towards the reachable command, exactly:
// omega(dt) = c + (omega(0) - c) exp(-dt / time_constant). time_constant 0: the command.
Vec4 motor_speeds_after(const RotorGeometry& g, const Vec4& speed_rad_s, const Vec4& command_rad_s,
                        double dt);

// One RK4 step of (2) over [t, t + h] with first-order motors: the rotor speeds follow
// motor_speeds_after from `speed_rad_s`, sampled at the RK4 nodes. Returns the state; the speeds
// at t + h are motor_speeds_after(g, speed, command, h).
QuadState rk4_step_with_motors(const QuadrotorParams& q, const Disturbance& d, const QuadState& s,
                               const Vec4& speed_rad_s, const Vec4& command_rad_s, double t,
                               double h);

// The rotor speed of hover, sqrt(M g / (4 k_l)) [rad/s].
double hover_rotor_speed(const QuadrotorParams& q);

bool is_finite(const QuadState& s);

}  // namespace blf
