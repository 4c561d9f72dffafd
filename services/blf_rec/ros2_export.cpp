// blf_rec export-ros2 (ros2_export.hpp).
#include "ros2_export.hpp"

#include <cmath>
#include <map>
#include <sstream>
#include <vector>

#include "cdr_codec.hpp"
#include "commands.hpp"
#include "common/ros2_types.hpp"
#include "mcap/mcap_reader.hpp"
#include "mcap/mcap_writer.hpp"
#include "scenario/scenario.hpp"

namespace blf::rec {

Ros2Export export_ros2(const std::string& in, const std::string& out, const std::string& frame) {
  // The scenario's nominal radii, by obstacle id, and its obstacle order (ControllerDiagnostics'
  // arrays follow it): from the recording's metadata, which a first pass reads.
  std::vector<std::uint32_t> order;
  std::map<std::uint32_t, double> nominal, radius;
  for (const mcap::Metadata& md : mcap::McapReader(in).scan().metadata) {
    if (md.name != "scenario" || md.metadata.count("yaml") == 0) continue;
    std::vector<std::string> overrides;
    std::istringstream lines(md.metadata.count("overrides") ? md.metadata.at("overrides") : "");
    for (std::string o; std::getline(lines, o);) {
      if (!o.empty()) overrides.push_back(o);
    }
    const Scenario s = parse_scenario(md.metadata.at("yaml"), in + " (its scenario)", overrides);
    for (const ObstacleConfig& o : s.obstacles) {
      order.push_back(static_cast<std::uint32_t>(o.id));
      nominal[static_cast<std::uint32_t>(o.id)] = o.bound.radius_m;
    }
  }
  mcap::WriterOptions wo;
  wo.compression = "zstd";
  mcap::McapWriter w(wo);
  w.open(out, "ros2", "blf_rec export-ros2");
  auto channel = [&](const std::string& topic, const std::string& type) {
    const std::uint16_t schema = w.add_schema(type, "ros2msg", ros2::definition(type));
    return w.add_channel(schema, topic, "cdr", {});
  };
  const std::uint16_t odom = channel("/blf/odom", ros2::kOdometry);
  const std::uint16_t pose_ch = channel("/blf/pose", ros2::kPoseStamped);
  const std::uint16_t markers = channel("/blf/obstacles", ros2::kMarkerArray);
  Ros2Export r;
  mcap::McapReader reader(in);
  std::map<std::uint16_t, std::string> topic_of;  // recorded channel -> its topic
  reader.scan([&](const mcap::Message& m) {
    if (topic_of.count(m.channel_id) == 0) {
      topic_of[m.channel_id] = reader.channels().at(m.channel_id).topic;
    }
    const std::string& topic = topic_of[m.channel_id];
    msg::CdrReader cdr(m.data);
    if (topic == "VehicleState") {
      msg::VehicleState v;
      msg::decode(cdr, v);
      w.write_message(odom, static_cast<std::uint32_t>(++r.odometry), m.log_time, m.publish_time,
                      ros2::encode_odometry(v, m.log_time, frame));
      w.write_message(pose_ch, static_cast<std::uint32_t>(++r.poses), m.log_time, m.publish_time,
                      ros2::encode_pose_stamped(v, m.log_time, frame));
    } else if (topic == "ControllerDiagnostics") {
      msg::ControllerDiagnostics d;
      msg::decode(cdr, d);
      for (std::size_t i = 0; i < order.size() && i < d.obstacle_count; ++i) {
        radius[order[i]] = d.safety_radius_m[i];
      }
    } else if (topic == "ObstacleTruth") {
      msg::ObstacleTruth o;
      msg::decode(cdr, o);
      double rad = 0.0;
      if (radius.count(o.obstacle_id)) {
        rad = radius[o.obstacle_id];
      } else if (nominal.count(o.obstacle_id)) {
        rad = nominal[o.obstacle_id];
        r.radii_from_scenario = true;
      }
      w.write_message(
          markers, static_cast<std::uint32_t>(++r.marker_arrays), m.log_time, m.publish_time,
          ros2::encode_spheres({{o.obstacle_id, o.position_m, rad}}, m.log_time, frame));
    }
  });
  w.close();
  return r;
}

std::string format_export_ros2(const std::string& out, const Ros2Export& r) {
  std::ostringstream s;
  s << out << ": " << r.odometry << " nav_msgs/msg/Odometry on /blf/odom, " << r.poses
    << " geometry_msgs/msg/PoseStamped on /blf/pose, " << r.marker_arrays
    << " visualization_msgs/msg/MarkerArray on /blf/obstacles"
    << (r.radii_from_scenario ? " (some R_i from the scenario, before the first diagnostics)" : "")
    << "\n";
  return s.str();
}

}  // namespace blf::rec
