#pragma once
// blf_rec export-ros2 (docs/recording.md, "ROS 2"): a recording turned into one that ROS 2 tools
// read as they read a rosbag2 MCAP file: profile "ros2", ros2msg schemas and CDR payloads
// (services/common/ros2_types.hpp) of
//   /blf/odom       nav_msgs/msg/Odometry               from VehicleState
//   /blf/pose       geometry_msgs/msg/PoseStamped       from VehicleState
//   /blf/obstacles  visualization_msgs/msg/MarkerArray  from ObstacleTruth: that obstacle's
//                   sphere of diameter 2 R_i, R_i(t) from the newest ControllerDiagnostics, else
//                   the scenario's
// Each message keeps the source message's log time (simulated time in lockstep) as its log
// time and its header stamp.
#include <cstdint>
#include <string>

namespace blf::rec {

struct Ros2Export {
  std::uint64_t odometry = 0, poses = 0, marker_arrays = 0;
  bool radii_from_scenario = false;  // some R_i came from the recording's scenario
};

// Reads `in`, writes `out` (zstd chunks); throws on a file that cannot be read or written.
Ros2Export export_ros2(const std::string& in, const std::string& out,
                       const std::string& frame = "world");
std::string format_export_ros2(const std::string& out, const Ros2Export& r);

}  // namespace blf::rec
