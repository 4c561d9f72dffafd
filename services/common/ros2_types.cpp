// ROS 2 message definitions, hashes and encoders (ros2_types.hpp).
#include "ros2_types.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <sstream>

#include "cdr_writer.hpp"
#include "model/rotation.hpp"

namespace blf::ros2 {

namespace {

// The message definitions (common_interfaces, Humble and Jazzy alike), with full type names so
// that a reader needs no package context. Constants are left out: they take no bytes.
const std::map<std::string, std::string> kMsg = {
    {"builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"},
    {"builtin_interfaces/Duration", "int32 sec\nuint32 nanosec\n"},
    {"std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"},
    {"std_msgs/ColorRGBA", "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"},
    {"geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"},
    {"geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"},
    {"geometry_msgs/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"},
    {"geometry_msgs/Pose", "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"},
    {"geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose pose\nfloat64[36] covariance\n"},
    {"geometry_msgs/Twist", "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n"},
    {"geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist twist\nfloat64[36] covariance\n"},
    {"geometry_msgs/PoseStamped", "std_msgs/Header header\ngeometry_msgs/Pose pose\n"},
    {"nav_msgs/Odometry",
     "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
     "geometry_msgs/TwistWithCovariance twist\n"},
    {"sensor_msgs/CompressedImage", "std_msgs/Header header\nstring format\nuint8[] data\n"},
    {"visualization_msgs/UVCoordinate", "float32 u\nfloat32 v\n"},
    {"visualization_msgs/MeshFile", "string filename\nuint8[] data\n"},
    {"visualization_msgs/Marker",
     "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n"
     "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n"
     "builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n"
     "std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n"
     "visualization_msgs/UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n"
     "visualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials\n"},
    {"visualization_msgs/MarkerArray", "visualization_msgs/Marker[] markers\n"},
};

// "pkg/Type" of every field type of `type`'s definition that is itself a message, depth first.
void dependencies(const std::string& type, std::vector<std::string>& out) {
  std::istringstream in(kMsg.at(type));
  for (std::string line; std::getline(in, line);) {
    std::string t = line.substr(0, line.find(' '));
    t = t.substr(0, t.find('['));
    if (kMsg.count(t) == 0) continue;  // a primitive
    if (std::find(out.begin(), out.end(), t) != out.end()) continue;
    out.push_back(t);
    dependencies(t, out);
  }
}

void header(msg::CdrWriter& w, std::uint64_t stamp_ns, const std::string& frame) {
  w.write(static_cast<std::int32_t>(stamp_ns / 1'000'000'000));
  w.write(static_cast<std::uint32_t>(stamp_ns % 1'000'000'000));
  w.write_string(frame);
}

void pose(msg::CdrWriter& w, const msg::VehicleState& m) {
  for (double v : m.position_m) w.write(v);
  // R = Rz Ry Rx from [phi, theta, psi] (docs/fixes.md), as the plant integrates it.
  const Eigen::Quaterniond q(
      rotation_from_euler(Vec3(m.euler_rad[0], m.euler_rad[1], m.euler_rad[2])));
  for (double v : {q.x(), q.y(), q.z(), q.w()}) w.write(v);
}

void zero_covariance(msg::CdrWriter& w) {  // the true state: no uncertainty to report
  for (int i = 0; i < 36; ++i) w.write(0.0);
}

}  // namespace

const std::string& definition(const std::string& type) {
  static std::map<std::string, std::string> cache;
  auto it = cache.find(type);
  if (it != cache.end()) return it->second;
  std::string short_name = type;  // "nav_msgs/msg/Odometry" -> "nav_msgs/Odometry"
  const auto at = short_name.find("/msg/");
  if (at != std::string::npos) short_name.erase(at, 4);
  std::string text = kMsg.at(short_name);
  std::vector<std::string> deps;
  dependencies(short_name, deps);
  for (const std::string& d : deps) {
    text += std::string(80, '=') + "\nMSG: " + d + "\n" + kMsg.at(d);
  }
  return cache.emplace(type, text).first->second;
}

std::vector<std::uint8_t> encode_odometry(const msg::VehicleState& m, std::uint64_t stamp_ns,
                                          const std::string& frame) {
  msg::CdrWriter w;
  header(w, stamp_ns, frame);
  w.write_string("base_link");
  pose(w, m);
  zero_covariance(w);
  // nav_msgs/Odometry: the twist is in the child frame, the body.
  const Mat3 r = rotation_from_euler(Vec3(m.euler_rad[0], m.euler_rad[1], m.euler_rad[2]));
  const Vec3 v_body = r.transpose() * Vec3(m.velocity_m_s[0], m.velocity_m_s[1], m.velocity_m_s[2]);
  for (double v : {v_body.x(), v_body.y(), v_body.z()}) w.write(v);
  for (double v : m.body_rate_rad_s) w.write(v);
  zero_covariance(w);
  return w.bytes();
}

std::vector<std::uint8_t> encode_pose_stamped(const msg::VehicleState& m, std::uint64_t stamp_ns,
                                              const std::string& frame) {
  msg::CdrWriter w;
  header(w, stamp_ns, frame);
  pose(w, m);
  return w.bytes();
}

std::vector<std::uint8_t> encode_spheres(const std::vector<Sphere>& spheres, std::uint64_t stamp_ns,
                                         const std::string& frame) {
  msg::CdrWriter w;
  w.write(static_cast<std::uint32_t>(spheres.size()));  // markers
  for (const Sphere& s : spheres) {
    header(w, stamp_ns, frame);
    w.write_string("obstacles");
    w.write(static_cast<std::int32_t>(s.id));
    w.write(std::int32_t{2});  // SPHERE
    w.write(std::int32_t{0});  // ADD
    for (double v : s.position_m) w.write(v);
    for (double v : {0.0, 0.0, 0.0, 1.0}) w.write(v);
    for (int i = 0; i < 3; ++i) w.write(2.0 * s.radius_m);  // scale: the sphere's diameters
    for (float v : {1.0f, 0.3f, 0.1f, 0.35f}) w.write(v);
    w.write(std::int32_t{0});  // lifetime: forever
    w.write(std::uint32_t{0});
    w.write(false);             // frame_locked
    w.write(std::uint32_t{0});  // points
    w.write(std::uint32_t{0});  // colors
    w.write_string("");         // texture_resource
    header(w, 0, "");           // texture: an empty CompressedImage
    w.write_string("");
    w.write(std::uint32_t{0});
    w.write(std::uint32_t{0});                           // uv_coordinates
    w.write_string("obstacle " + std::to_string(s.id));  // text
    w.write_string("");                                  // mesh_resource
    w.write_string("");                                  // mesh_file: filename, data
    w.write(std::uint32_t{0});
    w.write(false);  // mesh_use_embedded_materials
  }
  return w.bytes();
}

const std::string& type_hash(const std::string& type) {
  // REP-2011 (RIHS01) over the definitions above; tests/integration/ros2_hash.py recomputes them.
  static const std::map<std::string, std::string> kHash = {
      {kOdometry, "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0"},
      {kPoseStamped, "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8"},
      {kMarkerArray, "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf"},
  };
  return kHash.at(type);
}

}  // namespace blf::ros2
