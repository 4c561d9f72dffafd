// The bridge's view of a flight (scene.hpp).
#include "scene.hpp"

#include <algorithm>
#include <cmath>

namespace blf::bridge {

namespace {

constexpr std::size_t kPathPoints = 1000;
constexpr double kPathStep_m = 0.05;

nlohmann::json xyz(const P3& p) {
  return {{"x", p[0]}, {"y", p[1]}, {"z", p[2]}};
}

nlohmann::json rgba(double r, double g, double b, double a) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}

// Red inside R_i, through yellow, to green at kClearMargin_m and beyond.
nlohmann::json margin_colour(double clearance_m, double alpha) {
  const double s = std::clamp(clearance_m / kClearMargin_m, 0.0, 1.0);
  return rgba(s < 0.5 ? 1.0 : 2.0 * (1.0 - s), s < 0.5 ? 2.0 * s : 1.0, 0.1, alpha);
}

// The body attitude [phi, theta, psi] with R = Rz Ry Rx (docs/fixes.md) as a unit quaternion.
nlohmann::json quaternion(const P3& e) {
  const double cr = std::cos(e[0] / 2), sr = std::sin(e[0] / 2);
  const double cp = std::cos(e[1] / 2), sp = std::sin(e[1] / 2);
  const double cy = std::cos(e[2] / 2), sy = std::sin(e[2] / 2);
  return {{"x", sr * cp * cy - cr * sp * sy},
          {"y", cr * sp * cy + sr * cp * sy},
          {"z", cr * cp * sy - sr * sp * cy},
          {"w", cr * cp * cy + sr * sp * sy}};
}

nlohmann::json pose(const P3& p, const nlohmann::json& q) {
  return {{"position", xyz(p)}, {"orientation", q}};
}

const nlohmann::json kIdentity = {{"x", 0}, {"y", 0}, {"z", 0}, {"w", 1}};

nlohmann::json entity(const std::string& id, double t_s) {
  const double sec = std::floor(t_s);
  nlohmann::json e = {{"timestamp",
                       {{"sec", static_cast<std::int64_t>(sec)},
                        {"nsec", static_cast<std::int64_t>((t_s - sec) * 1e9)}}},
                      {"frame_id", "world"},
                      {"id", id},
                      {"lifetime", {{"sec", 0}, {"nsec", 0}}},
                      {"frame_locked", false},
                      {"metadata", nlohmann::json::array()}};
  for (const char* k :
       {"arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"}) {
    e[k] = nlohmann::json::array();
  }
  return e;
}

double distance(const P3& a, const P3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

}  // namespace

SceneModel::SceneModel(const Scenario& s)
    : rotor_limit_rad_s_(s.vehicle.rotors.actuator == ActuatorModel::kIdeal
                             ? 0.0
                             : s.vehicle.rotors.max_speed_rad_s),
      vehicle_radius_m_(s.chance.vehicle_radius_m) {
  for (const ObstacleConfig& o : s.obstacles) {
    index_[static_cast<std::uint32_t>(o.id)] = obstacles_.size();
    Obstacle ob;
    ob.id = static_cast<std::uint32_t>(o.id);
    ob.position_m = {o.initial_position_m.x(), o.initial_position_m.y(), o.initial_position_m.z()};
    ob.radius_m = o.bound.radius_m;
    obstacles_.push_back(ob);
  }
  for (const Vec3& w : s.goal.waypoints_m) waypoints_.push_back({w.x(), w.y(), w.z()});
}

void SceneModel::on_state(const msg::VehicleState& m) {
  if (has_state_ && m.stamp.sim_time_s < t_s_) return;  // an older sample: keep the newest
  has_state_ = true;
  t_s_ = m.stamp.sim_time_s;
  p_ = m.position_m;
  v_ = m.velocity_m_s;
  euler_ = m.euler_rad;
  rotors_ = m.rotor_speed_rad_s;
  if (path_.empty() || distance(path_.back(), p_) >= kPathStep_m) {
    if (path_.size() >= kPathPoints) {  // keep every other point of the older half
      std::vector<P3> thinned;
      for (std::size_t i = 0; i < path_.size(); ++i) {
        if (i >= path_.size() / 2 || i % 2 == 0) thinned.push_back(path_[i]);
      }
      path_.swap(thinned);
    }
    path_.push_back(p_);
  }
}

void SceneModel::on_truth(const msg::ObstacleTruth& m) {
  const auto it = index_.find(m.obstacle_id);
  if (it == index_.end()) return;
  obstacles_[it->second].position_m = m.position_m;
  obstacles_[it->second].seen = true;
}

void SceneModel::on_diagnostics(const msg::ControllerDiagnostics& m) {
  const std::size_t n = std::min<std::size_t>(m.obstacle_count, obstacles_.size());
  for (std::size_t i = 0; i < n; ++i) obstacles_[i].radius_m = m.safety_radius_m[i];
}

void SceneModel::on_goal(const msg::NavigationGoal& m) {
  waypoints_.clear();
  const std::size_t n = std::min<std::size_t>(m.waypoint_count, m.waypoints_m.size() / 3);
  for (std::size_t k = 0; k < n; ++k) {
    waypoints_.push_back(
        {m.waypoints_m[3 * k], m.waypoints_m[3 * k + 1], m.waypoints_m[3 * k + 2]});
  }
}

void SceneModel::on_status(const std::string& service, const msg::ServiceStatus& m) {
  static const char* names[] = {"starting", "ready", "running", "finished", "failed"};
  services_[service] = m.state < 5 ? names[m.state] : "unknown";
}

std::vector<double> SceneModel::clearances_m() const {
  std::vector<double> c;
  for (const Obstacle& o : obstacles_) c.push_back(distance(p_, o.position_m) - o.radius_m);
  return c;
}

nlohmann::json SceneModel::scene_update() const {
  nlohmann::json entities = nlohmann::json::array();
  const std::vector<double> clear = clearances_m();
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const Obstacle& o = obstacles_[i];
    nlohmann::json e = entity("obstacle_" + std::to_string(o.id), t_s_);
    const double d = 2.0 * o.radius_m;
    e["spheres"].push_back({{"pose", pose(o.position_m, kIdentity)},
                            {"size", xyz({d, d, d})},
                            {"color", margin_colour(clear[i], 0.35)}});
    e["texts"].push_back(
        {{"pose",
          pose({o.position_m[0], o.position_m[1], o.position_m[2] + o.radius_m + 0.2}, kIdentity)},
         {"billboard", true},
         {"font_size", 14.0},
         {"scale_invariant", true},
         {"color", rgba(1, 1, 1, 1)},
         {"text", "obstacle " + std::to_string(o.id)}});
    entities.push_back(e);
  }
  nlohmann::json vehicle = entity("vehicle", t_s_);
  const double r = std::max(vehicle_radius_m_, 0.15);
  vehicle["cubes"].push_back({{"pose", pose(p_, quaternion(euler_))},
                              {"size", xyz({2 * r, 2 * r, 0.3 * r})},
                              {"color", rgba(0.2, 0.6, 1.0, 1.0)}});
  entities.push_back(vehicle);
  nlohmann::json path = entity("path", t_s_);
  nlohmann::json points = nlohmann::json::array();
  for (const P3& q : path_) points.push_back(xyz(q));
  path["lines"].push_back({{"type", 0},  // LINE_STRIP
                           {"pose", pose({0, 0, 0}, kIdentity)},
                           {"thickness", 0.03},
                           {"scale_invariant", false},
                           {"points", points},
                           {"color", rgba(0.2, 0.6, 1.0, 0.8)},
                           {"colors", nlohmann::json::array()},
                           {"indices", nlohmann::json::array()}});
  entities.push_back(path);
  nlohmann::json goal = entity("goal", t_s_);
  for (const P3& w : waypoints_) {
    goal["spheres"].push_back({{"pose", pose(w, kIdentity)},
                               {"size", xyz({0.2, 0.2, 0.2})},
                               {"color", rgba(1.0, 0.85, 0.0, 1.0)}});
  }
  entities.push_back(goal);
  return {{"deletions", nlohmann::json::array()}, {"entities", entities}};
}

nlohmann::json SceneModel::live() const {
  nlohmann::json obstacles = nlohmann::json::array();
  const std::vector<double> clear = clearances_m();
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    obstacles.push_back({{"id", obstacles_[i].id},
                         {"position_m", obstacles_[i].position_m},
                         {"radius_m", obstacles_[i].radius_m},
                         {"clearance_m", clear[i]}});
  }
  nlohmann::json waypoints = nlohmann::json::array();
  for (const P3& w : waypoints_) waypoints.push_back(w);
  return {{"sim_time_s", t_s_},           {"position_m", p_},
          {"velocity_m_s", v_},           {"euler_rad", euler_},
          {"rotor_speed_rad_s", rotors_}, {"rotor_limit_rad_s", rotor_limit_rad_s_},
          {"obstacles", obstacles},       {"waypoints_m", waypoints},
          {"services", services_}};
}

}  // namespace blf::bridge
