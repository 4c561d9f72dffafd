// ROS 2 messages from the flight's (services/common/ros2_types.hpp): the definitions and the
// byte layout of the encoders. The payloads are also decoded by ROS tools' own readers in
// tests/integration (test_mcap_npm.py, test_ros2_mirror.py).
#include "common/ros2_types.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "cdr_reader.hpp"

namespace blf::ros2 {
namespace {

double f64_at(const std::vector<std::uint8_t>& b, std::size_t at) {
  double v;
  std::memcpy(&v, b.data() + at, 8);
  return v;
}

TEST(Ros2Types, DefinitionsCarryEveryTypeTheyUseOnce) {
  const std::string& d = definition(kMarkerArray);
  EXPECT_EQ(d.rfind("visualization_msgs/Marker[] markers\n", 0), 0u);
  for (const char* t : {"visualization_msgs/Marker", "std_msgs/Header", "builtin_interfaces/Time",
                        "sensor_msgs/CompressedImage", "visualization_msgs/MeshFile"}) {
    const std::string section = "\nMSG: " + std::string(t) + "\n";
    ASSERT_NE(d.find(section), std::string::npos) << t;
    EXPECT_EQ(d.find(section), d.rfind(section)) << t;
  }
  EXPECT_THROW(type_hash("std_msgs/msg/String"), std::out_of_range);
}

TEST(Ros2Types, OdometryLayoutIsPlainCdr) {
  msg::VehicleState m{};
  m.position_m = {1.0, 2.0, 3.0};
  m.velocity_m_s = {0.5, 0.0, 0.0};  // level, facing x: the body velocity is the same
  m.body_rate_rad_s = {0.1, 0.2, 0.3};
  const auto b = encode_odometry(m, 3'250'000'000ull, "world");
  ASSERT_EQ(b[0], 0x00);
  ASSERT_EQ(b[1], 0x01);  // CDR_LE
  std::int32_t sec;
  std::uint32_t nsec, len;
  std::memcpy(&sec, b.data() + 4, 4);
  std::memcpy(&nsec, b.data() + 8, 4);
  std::memcpy(&len, b.data() + 12, 4);
  EXPECT_EQ(sec, 3);
  EXPECT_EQ(nsec, 250'000'000u);
  EXPECT_EQ(len, 6u);  // "world" and its NUL
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b.data() + 16)), "world");
  // child_frame_id "base_link" at 22 (4-aligned: 24), then the position at 8-alignment.
  std::memcpy(&len, b.data() + 24, 4);
  EXPECT_EQ(len, 10u);
  const std::size_t pos = 4 + 40;  // 28 + 10 = 38 -> 40 relative to the header
  EXPECT_EQ(f64_at(b, pos), 1.0);
  EXPECT_EQ(f64_at(b, pos + 16), 3.0);
  EXPECT_EQ(f64_at(b, pos + 48), 1.0);  // orientation w of a level, unturned vehicle
  // pose (7) + covariance (36), then the twist: linear, angular.
  const std::size_t twist = pos + 8 * (7 + 36);
  EXPECT_EQ(f64_at(b, twist), 0.5);
  EXPECT_EQ(f64_at(b, twist + 24), 0.1);
  EXPECT_EQ(f64_at(b, twist + 40), 0.3);
  EXPECT_EQ(b.size(), twist + 8 * (6 + 36));
}

TEST(Ros2Types, OneMarkerPerSphere) {
  const auto none = encode_spheres({}, 0, "world");
  EXPECT_EQ(none.size(), 8u);  // header and a zero count
  const auto two = encode_spheres({{1, {0, 0, 0}, 1.5}, {7, {1, 2, 3}, 4.0}}, 0, "world");
  std::uint32_t count;
  std::memcpy(&count, two.data() + 4, 4);
  EXPECT_EQ(count, 2u);
  const auto one = encode_spheres({{1, {0, 0, 0}, 1.5}}, 0, "world");
  EXPECT_GT(two.size(), one.size());
}

}  // namespace
}  // namespace blf::ros2
