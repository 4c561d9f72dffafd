#include "control/waypoints.hpp"

#include <stdexcept>

namespace blf {

WaypointSequence::WaypointSequence(std::vector<Vec3> waypoints_m, double tolerance_m)
    : waypoints_(std::move(waypoints_m)), tolerance_m_(tolerance_m) {
  if (waypoints_.empty()) throw std::invalid_argument("WaypointSequence: no waypoints");
}

const Vec3& WaypointSequence::update(const Vec3& position_m) {
  while (!at_last() && (position_m - waypoints_[index_]).norm() < tolerance_m_) ++index_;
  return waypoints_[index_];
}

}  // namespace blf
