#pragma once
// Barrier-Lyapunov position controller, eqs. (7)-(14), with Prop. 2 (unknown obstacle
// velocities, eq. 27) and Remark 10 (time-varying safety bounds).
#include <span>
#include <vector>

#include "model/types.hpp"

namespace blf {

enum class ObstacleVelocityMode {
  kKnown,    // Theorem 1: Gamma_0 uses x_dot_{o,i} (13a)
  kUnknown,  // Prop. 2: Gamma_0, Gamma_3 from (27a)-(27b); x_dot_{o,i} unused
};

struct BlfGains {
  double k1 = 0.1;
  double k2 = 0.001;
  double adapt_leak = 5.0;  // k_d of the adaptive law (14)
  double c1 = 1.0;
  double c2 = 5.0;
  double alpha_d = 0.1;             // [m/s]
  double tau2 = 0.5;                // low-pass time constant of (9) [s], 0 < tau2 < 1
  double eps1 = 1e-6;               // Remark 5 regulariser of ||c1 e1 - Gamma1|| in Gamma_2
  double fq_hat0 = 0.1;             // f_q_hat(0) [m/s^2]
  Vec3 z2_0 = Vec3::Constant(0.1);  // z_2(0) [m/s]
};

struct BlfParams {
  BlfGains gains;
  ObstacleVelocityMode velocity_mode = ObstacleVelocityMode::kKnown;
  // docs/fixes.md, fix 4: saturates the attractive part -(k1 + c1/2) e1 of alpha_1 (12b) [m/s];
  // 0 disables (paper as printed).
  double attractive_speed_limit_m_s = 0.0;
  // gamma_i^2 is kept below this so that tan/sec^2 of (12)-(13) stay finite if a sampled loop
  // (or a noisy estimate) overshoots the barrier; any such sample of the truth is a safety
  // failure, reported by the metrics. With the safety filter on, the filter keeps the distance
  // and this bounds the BLF's barrier gain (docs/safety_filter.md).
  double max_gamma_squared = 1.0 - 1e-9;
  double mass_kg = 2.0;            // M (a = 1/M)
  double linear_drag_kg_s = 0.01;  // K_d in f_1(x) of (4b)
  double gravity_m_s2 = 9.81;
};

// One obstacle as the controller sees it at time t: the estimate, its safety bound and gains.
struct BarrierObstacle {
  Vec3 position_m = Vec3::Zero();    // x_{o,i}, world
  Vec3 velocity_m_s = Vec3::Zero();  // x_dot_{o,i}, world (ignored in kUnknown mode)
  double radius_m = 1.0;             // R_i(t)
  double radius_rate_m_s = 0.0;      // R_dot_i(t), Remark 10
  double eta = 1.0;                  // eta_i(t), eq. (11)
  double eta_rate = 0.0;             // eta_dot_i(t)
  double k2 = 0.001;                 // k_{2,i}
  double c = 3.0;                    // c_{i,o}
};

// Everything (12)-(13) produce at one instant; kept for diagnostics and tests.
struct BlfTerms {
  Vec3 e1, e2, x2_filter_error;        // e_1 (7a), e_2 (8a), X_2 (8b)
  Vec3 alpha1;                         // virtual control (12b) [m/s]
  Vec3 u_N;                            // control force (12a), world [N]
  Vec3 gamma1;                         // Gamma_1 (13c)
  double gamma0 = 0.0;                 // Gamma_0 (13a) or (27a), incl. Remark 10 terms
  double gamma3 = 0.0;                 // Gamma_3 (13f) or (27b)
  std::vector<double> distance_ratio;  // gamma_i (10)
  std::vector<double> distance_m;      // d_i (7b)
  bool attractive_saturated = false;
};

// Pure evaluation of (7)-(13) and (12) for given states. No internal state.
BlfTerms blf_evaluate(const BlfParams& p, const Vec3& x1, const Vec3& x2, const Vec3& z2,
                      double fq_hat, const Vec3& x_d, std::span<const BarrierObstacle> obstacles);

// Gamma_3 of (13f) as the literal O(m^2) double sum; the controller uses an O(m) identity.
double gamma3_double_sum(const BlfParams& p, const Vec3& x1,
                         std::span<const BarrierObstacle> obstacles);

// Right-hand side of the adaptive law (14).
double fq_hat_rate(const BlfGains& g, const Vec3& e2, double fq_hat);

// Stateful controller: latches d_i(0) <= R_i at its first update (eq. 11), integrates the
// filter (9) and the adaptive law (14) exactly over each period with alpha_1 held.
class BlfPositionController {
 public:
  struct ObstacleInput {
    Vec3 position_m = Vec3::Zero();
    Vec3 velocity_m_s = Vec3::Zero();
    double radius_m = 1.0;
    double radius_rate_m_s = 0.0;
    double k2 = 0.001;
    double c = 3.0;
    double exit_time_s = 0.5;  // T_{s,i}
  };

  explicit BlfPositionController(BlfParams params);

  // t: time since the controller started [s]; dt: period until the next update [s].
  const BlfTerms& update(double t, double dt, const Vec3& x1, const Vec3& x2, const Vec3& x_d,
                         std::span<const ObstacleInput> obstacles);

  const BlfParams& params() const { return params_; }
  const BlfTerms& last_terms() const { return terms_; }
  const Vec3& filter_state() const { return z2_; }
  double fq_hat() const { return fq_hat_; }
  bool started_inside(std::size_t i) const { return started_inside_.at(i); }
  void reset();
  // A controller started mid-flight (a restart) begins its filter (9) at the measured velocity
  // instead of z2_0, so that the virtual control does not kick. Call before the first update.
  void warm_start(const Vec3& z2) { z2_ = z2; }

 private:
  BlfParams params_;
  Vec3 z2_;
  double fq_hat_;
  bool initialised_ = false;
  std::vector<bool> started_inside_;
  std::vector<BarrierObstacle> scratch_;
  BlfTerms terms_;
};

}  // namespace blf
