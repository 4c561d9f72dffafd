#include "control/state_predictor.hpp"

#include <algorithm>
#include <cmath>

namespace blf {

const CommandSample* command_in_force(std::span<const CommandSample> sent, double t) {
  const auto it = std::upper_bound(sent.begin(), sent.end(), t,
                                   [](double x, const CommandSample& c) { return x < c.t_s; });
  return it == sent.begin() ? nullptr : &*std::prev(it);
}

TranslationalState predict_translation(const PredictorParams& prm, const TranslationalState& x0,
                                       const Vec3& body_z, double t_from, double t_to,
                                       std::span<const CommandSample> sent,
                                       const Vec3& disturbance_N) {
  TranslationalState x = x0;
  x.body_z = body_z.normalized();
  const double age = t_to - t_from;
  if (!(age > 0.0)) return x;
  if (sent.empty() || sent.front().t_s > t_to) {
    x.position_m += x.velocity_m_s * age;
    return x;
  }
  const int n = std::max(1, static_cast<int>(std::ceil(age / prm.step_s - 1e-9)));
  const double h = age / n;
  const double decay = 1.0 - std::exp(-h / std::max(prm.attitude_lag_s, 1e-6));
  Vec3 dir = body_z.normalized();
  const Vec3 g(0.0, 0.0, prm.gravity_m_s2);
  for (int i = 0; i < n; ++i) {
    const double t = t_from + i * h;
    const CommandSample* c = command_in_force(sent, t);
    Vec3 a = Vec3::Zero();  // before the first command: no thrust model, no acceleration
    if (c != nullptr && c->u_N.norm() > 0.0) {
      dir = (dir + decay * (c->u_N.normalized() - dir)).normalized();
      a = c->u_N.norm() / prm.mass_kg * dir - g + disturbance_N / prm.mass_kg -
          prm.linear_drag_kg_s / prm.mass_kg * x.velocity_m_s;
    }
    // Semi-implicit: the position uses the mean velocity of the step.
    const Vec3 v_next = x.velocity_m_s + h * a;
    x.position_m += 0.5 * h * (x.velocity_m_s + v_next);
    x.velocity_m_s = v_next;
  }
  x.body_z = dir;
  return x;
}

}  // namespace blf
