#pragma once
// ROS 2 messages from the flight's (docs/ros2.md): the message definitions, their type hashes
// and CDR encoders of nav_msgs/msg/Odometry, geometry_msgs/msg/PoseStamped and
// visualization_msgs/msg/MarkerArray, for the mirror (services/ros2_mirror) and
// `blf_rec export-ros2`. The definitions are common_interfaces' in Humble and Jazzy, which agree
// on these types. Pure: no DDS, no clocks.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "messages.hpp"

namespace blf::ros2 {

inline constexpr const char* kOdometry = "nav_msgs/msg/Odometry";
inline constexpr const char* kPoseStamped = "geometry_msgs/msg/PoseStamped";
inline constexpr const char* kMarkerArray = "visualization_msgs/msg/MarkerArray";

// The ros2msg schema text of `type` ("pkg/msg/Type", one of the three above): its definition,
// then each type it uses after a line of 80 '=' and "MSG: pkg/Type", with full type names.
const std::string& definition(const std::string& type);
// Its REP-2011 type hash ("RIHS01_<hex>"), as ROS 2 Jazzy announces it in an endpoint's
// USER_DATA ("typehash=...;"). Constants, checked against the definitions by
// tests/integration/ros2_hash.py (and, for Odometry and PoseStamped, against the values ROS 2
// itself generates).
const std::string& type_hash(const std::string& type);

struct Sphere {
  std::uint32_t id = 0;
  std::array<double, 3> position_m{};  // world
  double radius_m = 0.0;
};

// Plain CDR (XCDR1, little endian), the encapsulation header first, as a ROS 2 middleware writes
// these types. The stamp is [ns]; `frame` is the world frame's frame_id (z up).
// Odometry: the pose in `frame`, the twist in the body frame "base_link" (R^T v and the body
// rates, as Odometry wants it), zero covariances (the true state).
std::vector<std::uint8_t> encode_odometry(const msg::VehicleState& m, std::uint64_t stamp_ns,
                                          const std::string& frame);
std::vector<std::uint8_t> encode_pose_stamped(const msg::VehicleState& m, std::uint64_t stamp_ns,
                                              const std::string& frame);
// One SPHERE marker of diameter 2 R per sphere (ns "obstacles", id = the obstacle's id).
std::vector<std::uint8_t> encode_spheres(const std::vector<Sphere>& spheres, std::uint64_t stamp_ns,
                                         const std::string& frame);

}  // namespace blf::ros2
