#include "control/scaling.hpp"

namespace blf {

double scaling(double t, double ts) {
  if (ts <= 0.0 || t >= ts) return 1.0;
  if (t <= 0.0) return 0.0;
  const double r = 1.0 - t / ts;
  return 1.0 - r * r * r;
}

double scaling_rate(double t, double ts) {
  if (ts <= 0.0 || t >= ts || t < 0.0) return 0.0;
  const double r = 1.0 - t / ts;
  return 3.0 / ts * r * r;
}

}  // namespace blf
