#include "control/blf_position.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "control/scaling.hpp"

namespace blf {
namespace {

constexpr double kHalfPi = 0.5 * std::numbers::pi;

struct ObstacleGeometry {
  Vec3 r;          // x_1 - x_{o,i}
  double d;        // d_i (7b)
  double gamma;    // gamma_i (10)
  double sec2;     // sec^2(pi/2 gamma_i^2)
  double tan_arg;  // tan(pi/2 gamma_i^2)
  double gamma1;   // Gamma_{1,i} (13d)
};

ObstacleGeometry geometry(const Vec3& x1, const BarrierObstacle& o, double max_gamma_squared) {
  ObstacleGeometry g;
  g.r = x1 - o.position_m;
  g.d = g.r.norm();
  g.gamma = o.eta * o.radius_m / g.d;
  const double arg = kHalfPi * std::min(g.gamma * g.gamma, max_gamma_squared);
  const double c = std::cos(arg);
  g.sec2 = 1.0 / (c * c);
  g.tan_arg = std::tan(arg);
  const double d2 = g.d * g.d;
  g.gamma1 = o.eta * o.eta / (d2 * d2) * g.sec2;
  return g;
}

}  // namespace

double fq_hat_rate(const BlfGains& g, const Vec3& e2, double fq_hat) {
  const double n2 = e2.squaredNorm();
  return g.c2 * n2 / std::sqrt(n2 + g.alpha_d * g.alpha_d) - g.adapt_leak * fq_hat;  // (14)
}

double gamma3_double_sum(const BlfParams& p, const Vec3& x1,
                         std::span<const BarrierObstacle> obstacles) {
  double sum = 0.0;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const ObstacleGeometry gi = geometry(x1, obstacles[i], p.max_gamma_squared);
    for (std::size_t j = 0; j < obstacles.size(); ++j) {
      if (j == i) continue;
      const ObstacleGeometry gj = geometry(x1, obstacles[j], p.max_gamma_squared);
      sum -= obstacles[i].c * obstacles[j].k2 * gi.gamma1 * gj.sec2 * gi.r.dot(gj.r);  // (13f)
    }
  }
  return sum;
}

BlfTerms blf_evaluate(const BlfParams& p, const Vec3& x1, const Vec3& x2, const Vec3& z2,
                      double fq_hat, const Vec3& x_d, std::span<const BarrierObstacle> obstacles) {
  const BlfGains& g = p.gains;
  BlfTerms t;
  t.e1 = x1 - x_d;  // (7a)
  t.e2 = x2 - z2;   // (8a)
  t.gamma1.setZero();
  t.distance_ratio.reserve(obstacles.size());
  t.distance_m.reserve(obstacles.size());

  Vec3 repulsive = Vec3::Zero();  // sum_i k_{2,i} sec^2(.) (x_1 - x_{o,i}), the sum in (12b)
  double gamma1_dot_repulsive_diag = 0.0;
  double prop2_extra = 0.0;
  for (const BarrierObstacle& o : obstacles) {
    const ObstacleGeometry og = geometry(x1, o, p.max_gamma_squared);
    t.distance_m.push_back(og.d);
    t.distance_ratio.push_back(og.gamma);
    const double d2 = og.d * og.d;
    const double gamma0_i = o.eta * o.eta_rate / d2 * og.sec2;  // (13b)
    double gamma0_term = gamma0_i;
    if (p.velocity_mode == ObstacleVelocityMode::kKnown) {
      gamma0_term += og.gamma1 * og.r.dot(o.velocity_m_s);  // (13a)
    } else {
      prop2_extra += o.c * o.c * og.gamma1 * og.gamma1 * d2 / 2.0;  // second sum of (27b)
    }
    if (o.radius_rate_m_s != 0.0) {
      // Remark 10 (with the R_dot factor on both terms, docs/fixes.md): W_i enters through Gamma_0.
      const double r = o.radius_m;
      gamma0_term += o.radius_rate_m_s * (o.eta * o.eta * og.sec2 / (r * d2) -
                                          2.0 * og.tan_arg / (std::numbers::pi * r * r * r));
    }
    t.gamma0 += o.c * gamma0_term;
    t.gamma1 += o.c * og.gamma1 * og.r;  // (13c)
    repulsive += o.k2 * og.sec2 * og.r;
    gamma1_dot_repulsive_diag += o.c * og.gamma1 * o.k2 * og.sec2 * d2;
  }
  // (13f) in O(m): the double sum over j != i equals Gamma_1^T repulsive minus its diagonal.
  t.gamma3 = -(t.gamma1.dot(repulsive) - gamma1_dot_repulsive_diag) + prop2_extra;

  const Vec3 w = g.c1 * t.e1 - t.gamma1;  // c_1 e_1 - Gamma_1
  Vec3 attractive = -(g.k1 + 0.5 * g.c1) * t.e1;
  const double att_norm = attractive.norm();
  if (p.attractive_speed_limit_m_s > 0.0 && att_norm > p.attractive_speed_limit_m_s) {
    attractive *= p.attractive_speed_limit_m_s / att_norm;
    t.attractive_saturated = true;
  }
  const double wn = w.norm() + g.eps1;  // Remark 5
  const Vec3 gamma2 =
      -w / (wn * wn) *
      (t.gamma0 + g.c1 * t.e1.dot(repulsive) + g.k1 * t.gamma1.dot(t.e1) + t.gamma3);  // (13e)
  t.alpha1 = attractive + repulsive + 0.5 * t.gamma1 + gamma2;                         // (12b)
  t.x2_filter_error = z2 - t.alpha1;                                                   // (8b)

  const double e2n2 = t.e2.squaredNorm();
  const Vec3 robust = fq_hat * t.e2 / std::sqrt(e2n2 + g.alpha_d * g.alpha_d);
  const Vec3 gravity(0.0, 0.0, p.gravity_m_s2);
  // (12a) with 1/a = M and -f_1/a = K_d x_2 + M F_g.
  t.u_N = p.linear_drag_kg_s * x2 + p.mass_kg * gravity +
          p.mass_kg * (-t.x2_filter_error / g.tau2 - g.k2 * t.e2 - w / g.c2 - robust);
  return t;
}

BlfPositionController::BlfPositionController(BlfParams params) : params_(std::move(params)) {
  if (!(params_.gains.tau2 > 0.0 && params_.gains.tau2 < 1.0)) {
    throw std::invalid_argument("BLF: tau2 must be in (0, 1)");
  }
  reset();
}

void BlfPositionController::reset() {
  z2_ = params_.gains.z2_0;
  fq_hat_ = params_.gains.fq_hat0;
  initialised_ = false;
  started_inside_.clear();
}

const BlfTerms& BlfPositionController::update(double t, double dt, const Vec3& x1, const Vec3& x2,
                                              const Vec3& x_d,
                                              std::span<const ObstacleInput> obstacles) {
  if (!initialised_) {
    started_inside_.resize(obstacles.size());
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      started_inside_[i] = (x1 - obstacles[i].position_m).norm() <= obstacles[i].radius_m;  // (11)
    }
    initialised_ = true;
  } else if (obstacles.size() != started_inside_.size()) {
    throw std::invalid_argument("BLF: the number of obstacles changed after the first update");
  }
  scratch_.resize(obstacles.size());
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const ObstacleInput& in = obstacles[i];
    BarrierObstacle& o = scratch_[i];
    o.position_m = in.position_m;
    o.velocity_m_s = in.velocity_m_s;
    o.radius_m = in.radius_m;
    o.radius_rate_m_s = in.radius_rate_m_s;
    o.k2 = in.k2;
    o.c = in.c;
    o.eta = started_inside_[i] ? scaling(t, in.exit_time_s) : 1.0;  // (11)
    o.eta_rate = started_inside_[i] ? scaling_rate(t, in.exit_time_s) : 0.0;
  }
  terms_ = blf_evaluate(params_, x1, x2, z2_, fq_hat_, x_d, scratch_);

  // Exact integration over dt with alpha_1 and the input of (14) held (zero-order hold).
  const BlfGains& g = params_.gains;
  z2_ = terms_.alpha1 + (z2_ - terms_.alpha1) * std::exp(-dt / g.tau2);  // (9)
  const double e2n2 = terms_.e2.squaredNorm();
  const double drive = g.c2 * e2n2 / std::sqrt(e2n2 + g.alpha_d * g.alpha_d);
  const double decay = std::exp(-g.adapt_leak * dt);
  fq_hat_ = fq_hat_ * decay + drive / g.adapt_leak * (1.0 - decay);  // (14)
  return terms_;
}

}  // namespace blf
