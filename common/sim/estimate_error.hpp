#pragma once
// How far the state estimate is from the truth (docs/estimation.md): each estimate against the
// true state at the time of the sensor sample it was computed from (its stamp), so that the
// links' latency is not counted as estimation error.
#include <cstddef>
#include <deque>

#include "model/quadrotor.hpp"

namespace blf {

struct EstimateErrorStats {
  long samples = 0;
  double position_rms_m = 0.0, position_max_m = 0.0;      // |p_hat - p|
  double velocity_rms_m_s = 0.0, velocity_max_m_s = 0.0;  // |v_hat - v|
  double attitude_rms_rad = 0.0, attitude_max_rad = 0.0;  // angle of R_hat^T R
  double body_rate_rms_rad_s = 0.0;                       // |omega_hat - omega|
};

class EstimateErrorAccumulator {
 public:
  // The true state of plant step `step`, in step order (the last `history` are kept).
  void truth(std::size_t step, const QuadState& x);
  // An estimate of the state of plant step `step`; ignored if that step's truth is gone.
  void estimate(std::size_t step, const QuadState& x_hat);
  EstimateErrorStats result() const;

 private:
  static constexpr std::size_t kHistory = 256;  // steps: beyond any link latency flown here
  std::deque<QuadState> truth_;
  std::size_t first_step_ = 0;
  long n_ = 0;
  double p2_ = 0, v2_ = 0, a2_ = 0, w2_ = 0, pmax_ = 0, vmax_ = 0, amax_ = 0;
};

}  // namespace blf
