// The cancellation identity (17): along the closed loop of (4) with (12)-(14) and the filter (9),
// d/dt (V1 + V2 + V3) equals the right-hand side of (17). Checked by central finite differences
// of V along the flow at random states, for Theorem 1, Prop. 2 and Remark 10.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "control/blf_position.hpp"
#include "control/scaling.hpp"

namespace blf {
namespace {

constexpr double kPi = std::numbers::pi;

struct MovingObstacle {
  Vec3 p0, v;        // x_o(t) = p0 + v t
  double r0, r_amp;  // R(t) = r0 + r_amp sin(t)
  double exit_time;  // T_s; eta = varpi(t, T_s) (started inside) when > 0
  double k2, c;
  Vec3 pos(double t) const { return p0 + v * t; }
  double radius(double t) const { return r0 + r_amp * std::sin(t); }
  double radius_rate(double t) const { return r_amp * std::cos(t); }
  double eta(double t) const { return exit_time > 0 ? scaling(t, exit_time) : 1.0; }
  double eta_rate(double t) const { return exit_time > 0 ? scaling_rate(t, exit_time) : 0.0; }
};

struct State {
  Vec3 x1, x2, z2;
  double t;
};

struct Case {
  BlfParams p;
  std::vector<MovingObstacle> obs;
  State s;
  double fq_hat;
  Vec3 fq;  // disturbance f_q = a f_d
  Vec3 xd;
  double told_velocity_sign = 1.0;  // the controller is given sign * x_dot_o
};

std::vector<BarrierObstacle> barrier(const Case& c, double t) {
  std::vector<BarrierObstacle> out;
  for (const auto& o : c.obs) {
    out.push_back({o.pos(t), c.told_velocity_sign * o.v, o.radius(t), o.radius_rate(t), o.eta(t),
                   o.eta_rate(t), o.k2, o.c});
  }
  return out;
}

// V1 + V2 + V3 of (15), computed from their definitions.
double lyapunov123(const Case& c, const State& s) {
  const BlfGains& g = c.p.gains;
  double v = 0.5 * g.c1 * (s.x1 - c.xd).squaredNorm() + 0.5 * g.c2 * (s.x2 - s.z2).squaredNorm();
  for (const auto& o : c.obs) {
    const double r = o.radius(s.t);
    const double gamma = o.eta(s.t) * r / (s.x1 - o.pos(s.t)).norm();
    v += o.c * std::tan(0.5 * kPi * gamma * gamma) / (kPi * r * r);
  }
  return v;
}

State flow(const Case& c, const State& s) {
  const auto b = barrier(c, s.t);
  const BlfTerms t = blf_evaluate(c.p, s.x1, s.x2, s.z2, c.fq_hat, c.xd, b);
  const Vec3 f1 = (-c.p.linear_drag_kg_s * s.x2) / c.p.mass_kg - Vec3(0, 0, c.p.gravity_m_s2);
  return {s.x2, t.u_N / c.p.mass_kg + f1 + c.fq, (t.alpha1 - s.z2) / c.p.gains.tau2, 1.0};
}

double fd_rate(const Case& c) {
  const State d = flow(c, c.s);
  const double h = 1e-6;
  auto shifted = [&](double k) {
    return State{c.s.x1 + k * h * d.x1, c.s.x2 + k * h * d.x2, c.s.z2 + k * h * d.z2,
                 c.s.t + k * h};
  };
  return (lyapunov123(c, shifted(1)) - lyapunov123(c, shifted(-1))) / (2 * h);
}

// Right-hand side of (17), from its printed terms.
double rhs17(const Case& c) {
  const BlfGains& g = c.p.gains;
  const auto b = barrier(c, c.s.t);
  const BlfTerms t = blf_evaluate(c.p, c.s.x1, c.s.x2, c.s.z2, c.fq_hat, c.xd, b);
  const Vec3 w = g.c1 * t.e1 - t.gamma1;
  double v =
      -g.c1 * g.k1 * t.e1.squaredNorm() - g.k2 * g.c2 * t.e2.squaredNorm() +
      w.dot(t.x2_filter_error) - 0.5 * w.squaredNorm() + g.c2 * t.e2.dot(c.fq) -
      g.c2 * c.fq_hat * t.e2.squaredNorm() / std::sqrt(t.e2.squaredNorm() + g.alpha_d * g.alpha_d);
  for (const auto& o : b) {
    const double d = (c.s.x1 - o.position_m).norm();
    const double gamma = o.eta * o.radius_m / d;
    const double sec2 = 1.0 / std::pow(std::cos(0.5 * kPi * gamma * gamma), 2);
    v -= o.c * o.k2 * o.eta * o.eta / (d * d) * sec2 * sec2;
  }
  return v;
}

// The Prop. 2 design drops x_dot_o from Gamma_0 and adds sum c^2 Gamma_1i^2 d^2 / 2 to Gamma_3.
double prop2_correction(const Case& c) {
  double v = 0.0;
  for (const auto& o : barrier(c, c.s.t)) {
    const Vec3 r = c.s.x1 - o.position_m;
    const double d = r.norm();
    const double gamma = o.eta * o.radius_m / d;
    const double g1 =
        o.eta * o.eta / std::pow(d, 4) / std::pow(std::cos(0.5 * kPi * gamma * gamma), 2);
    v += o.c * g1 * r.dot(o.velocity_m_s) - 0.5 * o.c * o.c * g1 * g1 * d * d;
  }
  return v;
}

Case random_case(std::mt19937_64& rng, ObstacleVelocityMode mode, bool varying_radius) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rv = [&](double s) -> Vec3 { return Vec3(u(rng), u(rng), u(rng)) * s; };
  Case c;
  c.p.velocity_mode = mode;
  c.p.gains.eps1 = 0.0;  // (17) is exact only without the Remark 5 regulariser
  c.p.gains.k1 = 0.1 + 0.05 * u(rng);
  c.p.gains.c1 = 1.0 + 0.5 * u(rng);
  c.s = {rv(10.0), rv(3.0), rv(3.0), 0.25 + 0.2 * u(rng)};
  c.fq_hat = 0.5 + 0.4 * u(rng);
  c.fq = rv(0.5);
  c.xd = rv(1.0);
  const int m = 4;
  for (int i = 0; i < m; ++i) {
    MovingObstacle o;
    o.r0 = 1.5 + u(rng);
    o.r_amp = varying_radius ? 0.3 : 0.0;
    o.exit_time = (i == 0) ? 0.5 : 0.0;  // one obstacle uses the exit-time scaling (11)
    const double target_gamma = 0.3 + 0.25 * (u(rng) + 1.0);  // gamma in [0.3, 0.8]
    const double eta = o.exit_time > 0 ? scaling(c.s.t, o.exit_time) : 1.0;
    const double r = o.r0 + o.r_amp * std::sin(c.s.t);
    o.p0 = c.s.x1 - rv(1.0).normalized() * (eta * r / target_gamma);
    o.v = rv(1.0);
    o.p0 -= o.v * c.s.t;  // so that pos(t) is the placed point
    o.k2 = 0.001 * (1.5 + u(rng));
    o.c = 3.0 * (1.0 + 0.3 * u(rng));
    c.obs.push_back(o);
  }
  return c;
}

void expect_close(double a, double b) {
  EXPECT_NEAR(a, b, 1e-6 * (std::abs(a) + std::abs(b)) + 1e-7) << "fd " << a << " vs " << b;
}

TEST(BlfIdentity, Theorem1CancellationHolds) {
  std::mt19937_64 rng(17);
  for (int k = 0; k < 200; ++k) {
    const Case c = random_case(rng, ObstacleVelocityMode::kKnown, false);
    expect_close(fd_rate(c), rhs17(c));
  }
}

TEST(BlfIdentity, Remark10TimeVaryingRadiusKeepsCancellation) {
  std::mt19937_64 rng(10);
  for (int k = 0; k < 200; ++k) {
    const Case c = random_case(rng, ObstacleVelocityMode::kKnown, true);
    expect_close(fd_rate(c), rhs17(c));
  }
}

TEST(BlfIdentity, Prop2LeavesOnlyTheYoungBoundedObstacleTerm) {
  std::mt19937_64 rng(2);
  for (int k = 0; k < 200; ++k) {
    const Case c = random_case(rng, ObstacleVelocityMode::kUnknown, false);
    const double vdot = fd_rate(c);
    expect_close(vdot, rhs17(c) + prop2_correction(c));
    // Young's inequality: the leftover is bounded by sum ||x_dot_o||^2 / 2 (source of beta_3,
    // (28)).
    double bound = 0.0;
    for (const auto& o : c.obs) bound += 0.5 * o.v.squaredNorm();
    EXPECT_LE(vdot, rhs17(c) + bound + 1e-6 * std::abs(vdot));
  }
}

TEST(BlfIdentity, PrintedSignOfObstacleTermBreaksIt) {
  // Guard on the test itself. Reading the printed first line of V_dot_{i,o} literally, with +x_2,
  // flips the sign of the x_dot_o term in Gamma_0 relative to the true V_dot_3; the finite
  // difference must then disagree with (17).
  std::mt19937_64 rng(5);
  Case c = random_case(rng, ObstacleVelocityMode::kKnown, false);
  c.told_velocity_sign = -1.0;
  const double vdot = fd_rate(c);
  EXPECT_GT(std::abs(vdot - rhs17(c)), 1e-3 * (std::abs(vdot) + 1.0));
}

TEST(BlfGamma3, LinearFormEqualsDoubleSum) {
  std::mt19937_64 rng(3);
  for (int k = 0; k < 50; ++k) {
    Case c = random_case(rng, ObstacleVelocityMode::kKnown, false);
    const auto b = barrier(c, c.s.t);
    const BlfTerms t = blf_evaluate(c.p, c.s.x1, c.s.x2, c.s.z2, c.fq_hat, c.xd, b);
    const double ref = gamma3_double_sum(c.p, c.s.x1, b);
    EXPECT_NEAR(t.gamma3, ref, 1e-9 * (std::abs(ref) + 1e-12));
  }
}

}  // namespace
}  // namespace blf
