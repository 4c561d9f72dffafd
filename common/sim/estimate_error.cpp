#include "sim/estimate_error.hpp"

#include <algorithm>
#include <cmath>

#include "model/rotation.hpp"

namespace blf {

void EstimateErrorAccumulator::truth(std::size_t step, const QuadState& x) {
  if (truth_.empty()) first_step_ = step;
  truth_.push_back(x);
  if (truth_.size() > kHistory) {
    truth_.pop_front();
    ++first_step_;
  }
}

void EstimateErrorAccumulator::estimate(std::size_t step, const QuadState& e) {
  if (truth_.empty() || step < first_step_ || step - first_step_ >= truth_.size()) return;
  const QuadState& x = truth_[step - first_step_];
  const double dp = (e.position_m - x.position_m).norm();
  const double dv = (e.velocity_m_s - x.velocity_m_s).norm();
  const Mat3 r = rotation_from_euler(e.euler_rad).transpose() * rotation_from_euler(x.euler_rad);
  const double da = std::acos(std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0));
  const double dw = (e.body_rate_rad_s - x.body_rate_rad_s).norm();
  ++n_;
  p2_ += dp * dp;
  v2_ += dv * dv;
  a2_ += da * da;
  w2_ += dw * dw;
  pmax_ = std::max(pmax_, dp);
  vmax_ = std::max(vmax_, dv);
  amax_ = std::max(amax_, da);
}

EstimateErrorStats EstimateErrorAccumulator::result() const {
  EstimateErrorStats s;
  s.samples = n_;
  if (n_ == 0) return s;
  const double n = static_cast<double>(n_);
  s.position_rms_m = std::sqrt(p2_ / n);
  s.velocity_rms_m_s = std::sqrt(v2_ / n);
  s.attitude_rms_rad = std::sqrt(a2_ / n);
  s.body_rate_rms_rad_s = std::sqrt(w2_ / n);
  s.position_max_m = pmax_;
  s.velocity_max_m_s = vmax_;
  s.attitude_max_rad = amax_;
  return s;
}

}  // namespace blf
