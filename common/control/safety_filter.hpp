#pragma once
// A safety filter beyond the paper (docs/safety_filter.md). It sits between the BLF command
// u of (12a) and the extraction (29)-(30), and returns the thrust vector nearest to u that
//   - the vehicle can produce (ThrustSet: floor, tilt limit, rotor limit), and
//   - keeps, for every obstacle, a braking-distance barrier
//       h_i = ddot_i + f(s_i),  s_i = d_i - R_i - delta_0,
//       f(s) = sqrt(a_i^2 tau^2 + 2 a_i s) - a_i tau  (s >= 0),  s / tau  (s < 0),
//     with hdot_i >= -gamma h_i under the worst force disturbance and obstacle acceleration.
//     a_i is the braking capacity along the obstacle's outward normal (it differs up, sideways
//     and down) and tau the time before a new command takes effect.
// A sphere the vehicle started in (eq. 11) gets instead an exit constraint: the outward
// acceleration that keeps d_i above eta_i(t) R_i + delta_0 until T_{s,i}.
// Pure: Eigen in, Eigen out; the caller owns time.
#include <span>
#include <vector>

#include "control/halfspace_projection.hpp"
#include "control/thrust_set.hpp"

namespace blf {

struct SafetyFilterParams {
  double mass_kg = 2.0;                    // M
  double gravity_m_s2 = 9.81;              // g
  double linear_drag_kg_s = 0.01;          // K_d of (2b)
  ThrustSet thrust;                        // what the rotors can produce, less the torque reserve
  double force_disturbance_bound_N = 1.0;  // |f_d| <= this (Assumption 1)
  double obstacle_accel_bound_m_s2 = 2.0;  // |x_ddot_{o,i}| <= this
  double standoff_m = 0.1;                 // delta_0
  double barrier_rate_1_s = 5.0;           // gamma
  double braking_fraction = 0.8;           // of the capacity, for the braking distance
  double tangential_bias_m_s2 = 1.0;       // breaks head-on deadlocks
  double velocity_sigmas = 2.0;            // closing speed: mean + this many std of the track
};

// One obstacle as the filter sees it at the time of the command, world frame.
struct FilterObstacle {
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_m_s = Vec3::Zero();
  Mat3 velocity_cov_m2_s2 = Mat3::Zero();
  double radius_m = 1.0;         // R_i(t), with Prop. 1 and any stale-track growth
  double radius_rate_m_s = 0.0;  // R_dot_i
  // A sphere the vehicle started in: exit by T_{s,i} (eq. 11) with the schedule
  // eta_i(t) = varpi(t, T_{s,i}) of (5); time_s counts from the controller's start.
  bool exiting = false;
  double time_s = 0.0;
  double exit_time_s = 0.5;
};

struct BarrierRow {
  HalfSpace constraint;  // on u [N]
  double h_m_s = 0.0;    // barrier value (exit constraint: the required outward accel, negated)
  double braking_m_s2 = 0.0;
  Vec3 tangential_velocity_m_s = Vec3::Zero();  // relative, normal to the obstacle direction
  bool exit = false;
};

// The constraint of one obstacle for the state (p, v) and lag tau [s]; the present acceleration's
// component towards the sphere, if any, is held over tau (SafetyFilter::filter).
BarrierRow barrier_row(const SafetyFilterParams& prm, const Vec3& p_m, const Vec3& v_m_s,
                       const FilterObstacle& o, double tau_s,
                       const Vec3& accel_now_m_s2 = Vec3::Zero());

// The downstream's own limiting of a command: the extraction's floor and tilt (fix 1), then the
// mixer's thrust cap. The filter judges a command by what the vehicle will produce from it.
Vec3 realised_thrust(const ThrustSet& s, const Vec3& u_N);

struct SafetyFilterResult {
  Vec3 u_N = Vec3::Zero();         // the command to extract attitude and thrust from
  bool constrained = false;        // an obstacle constraint changed the command
  bool fallback = false;           // infeasible: the least urgent rows relaxed (below)
  int relaxed_rows = 0;            // rows dropped, most slack first, before the rest was feasible
  int active = 0;                  // obstacle constraints violated by the BLF command
  double change_N = 0.0;           // |u - u_blf|
  double min_barrier_m_s = 1e300;  // min_i h_i (standard barriers)
  int solver_iterations = 0;
  // > 0: the thrust magnitude [N] to command instead of |u_N| while the body turns towards u_N
  // (the attitude still follows u_N's direction); see thrust_while_turning.
  double thrust_N = 0.0;
};

// While the attitude turns, the thrust magnitude acts along the current body axis b3: row i
// holds at once when f (a_i.b3) >= b_i. The magnitude in [floor, f_cmd] that least violates
// the worst row (the minimum of a convex piecewise-linear function, by bisection where the
// envelope of the rows more thrust helps meets the others'); f_cmd when no row is violated at
// f_cmd or nothing smaller helps.
double thrust_while_turning(std::span<const HalfSpace> rows, const Vec3& body_z_world,
                            double floor_N, double f_cmd_N);

class SafetyFilter {
 public:
  explicit SafetyFilter(SafetyFilterParams p) : p_(p) {}
  // u_blf from (12a) [N], state (p, v) predicted to when the command applies, lag tau [s],
  // the body z axis in world at that time.
  // `accel_now_m_s2` [world]: the vehicle's present acceleration; its component towards each
  // sphere is held over tau_s (zero: coast at the present velocity over tau_s).
  SafetyFilterResult filter(const Vec3& u_blf_N, const Vec3& p_m, const Vec3& v_m_s,
                            std::span<const FilterObstacle> obstacles, double tau_s,
                            const Vec3& body_z_world = Vec3::UnitZ(),
                            const Vec3& accel_now_m_s2 = Vec3::Zero());
  const SafetyFilterParams& params() const { return p_; }

 private:
  // No admissible command: drop the rows with the most slack (largest h) one at a time until
  // the rest admit one, the nearest such to `target`; with one row left and still infeasible,
  // the thrust set's support point along its normal (the hardest braking away from it).
  Vec3 relax_least_urgent(const Vec3& target, SafetyFilterResult& out);

  SafetyFilterParams p_;
  std::vector<HalfSpace> rows_;  // reused: no allocation per call once warm
  std::vector<BarrierRow> info_;
  std::vector<int> order_;
  std::vector<HalfSpace> kept_;
};

}  // namespace blf
