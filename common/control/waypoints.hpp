#pragma once
// A sequence of desired positions (Remark 1): x_d advances to the next waypoint once the vehicle
// is within the tolerance of the current one. The last waypoint is held.
#include <vector>

#include "model/types.hpp"

namespace blf {

class WaypointSequence {
 public:
  WaypointSequence(std::vector<Vec3> waypoints_m, double tolerance_m);

  // Advances past every waypoint already reached; returns the current x_d.
  const Vec3& update(const Vec3& position_m);
  const Vec3& target() const { return waypoints_[index_]; }
  std::size_t index() const { return index_; }
  bool at_last() const { return index_ + 1 == waypoints_.size(); }

 private:
  std::vector<Vec3> waypoints_;
  double tolerance_m_;
  std::size_t index_ = 0;
};

}  // namespace blf
