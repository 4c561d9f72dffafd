#include "scenario/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>

#include "scenario/declared_reader.hpp"
#include "scenario/faults_reader.hpp"
#include "scenario/yaml_reader.hpp"

namespace blf {

ScenarioError::ScenarioError(const std::string& file, const std::string& key,
                             const std::string& problem)
    : std::runtime_error(key.empty() ? file + ": " + problem : file + ": " + key + ": " + problem),
      key_(key) {}

namespace {

using scenario_detail::format_number;
using scenario_detail::ge;
using scenario_detail::gt;
using scenario_detail::interval;
using scenario_detail::Map;
using scenario_detail::read_auto_bool;
using scenario_detail::read_declared;
using scenario_detail::Value;

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Symmetric, and positive definite (strict) or positive semi-definite.
Mat3 checked_covariance_like(const Value& v, bool strict) {
  const Mat3 m = v.mat3();
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      if (std::abs(m(i, j) - m(j, i)) > 1e-12 * scale) {
        v.fail("must be symmetric (entry [" + std::to_string(i) + "][" + std::to_string(j) +
               "] = " + format_number(m(i, j)) + " but [" + std::to_string(j) + "][" +
               std::to_string(i) + "] = " + format_number(m(j, i)) + ")");
      }
    }
  }
  const double min_eig = Eigen::SelfAdjointEigenSolver<Mat3>(m).eigenvalues().minCoeff();
  if (strict && !(min_eig > 0.0)) {
    v.fail("must be positive definite (smallest eigenvalue " + format_number(min_eig) + ")");
  }
  if (!strict && min_eig < -1e-12 * scale) {
    v.fail("must be positive semi-definite (smallest eigenvalue " + format_number(min_eig) + ")");
  }
  return m;
}

// Signal3: {constant: [x,y,z], terms: [{omega_rad_s, sin, cos}, ...]}.
Signal3 read_signal(const Value& v) {
  const Map m = v.map({"constant", "terms"});
  Signal3 s;
  m.get("constant", s.constant);
  if (auto terms = m.find("terms")) {
    for (const Value& item : terms->list()) {
      const Map t = item.map({"omega_rad_s", "sin", "cos"});
      SinusoidTerm term;
      term.omega_rad_s = t.at("omega_rad_s").number(gt(0));
      t.get("sin", term.sin_amplitude);
      t.get("cos", term.cos_amplitude);
      s.terms.push_back(term);
    }
  }
  return s;
}

LoopRates read_rates(const Value& v) {
  LoopRates r;
  const Map m = read_declared(v, rate_params(), r);
  const auto check_divides = [&](const char* key, double& out) {
    const double ratio = r.plant_hz / out;
    if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-9 * ratio) {
      throw ScenarioError(m.self().origin(), m.self().path() + "." + key,
                          "rates.plant_hz (" + format_number(r.plant_hz) +
                              ") must be an integer multiple of this rate (got " +
                              format_number(out) + ")");
    }
  };
  check_divides("attitude_hz", r.attitude_hz);
  check_divides("position_hz", r.position_hz);
  check_divides("perception_hz", r.perception_hz);
  return r;
}

QuadrotorParams read_vehicle(const Value& v) {
  const Map m = v.map({"mass_kg", "inertia_kg_m2", "linear_drag_kg_s", "angular_drag_kg_m2_s",
                       "gravity_m_s2", "rotors"});
  QuadrotorParams q;
  q.mass_kg = m.at("mass_kg").number(gt(0));
  q.inertia_kg_m2 = checked_covariance_like(m.at("inertia_kg_m2"), true);
  m.get("linear_drag_kg_s", q.linear_drag_kg_s, ge(0));
  m.get("angular_drag_kg_m2_s", q.angular_drag_kg_m2_s, ge(0));
  m.get("gravity_m_s2", q.gravity_m_s2, gt(0));
  if (auto rv = m.find("rotors")) {
    const Map r =
        rv->map({"arm_length_m", "lift_coeff", "drag_torque_coeff", "max_speed_rad_s", "actuator"});
    r.get("arm_length_m", q.rotors.arm_length_m, gt(0));
    r.get("lift_coeff", q.rotors.lift_coeff, gt(0));
    r.get("drag_torque_coeff", q.rotors.drag_torque_coeff, gt(0));
    r.get("max_speed_rad_s", q.rotors.max_speed_rad_s, ge(0));
    if (auto a = r.find("actuator")) {
      q.rotors.actuator = a->choice({"rotors", "ideal"}) == "ideal" ? ActuatorModel::kIdeal
                                                                    : ActuatorModel::kRotors;
    }
  }
  return q;
}

QuadState read_initial_state(const Value& v) {
  const Map m = v.map({"position_m", "velocity_m_s", "euler_deg", "body_rate_rad_s"});
  QuadState s;
  s.position_m = m.at("position_m").vec3();
  m.get("velocity_m_s", s.velocity_m_s);
  if (auto e = m.find("euler_deg")) {
    const Vec3 deg = e->vec3();
    const std::vector<Value> angles = e->list();
    // roll and pitch: the Euler-rate kinematics are singular at +-90 deg
    for (std::size_t i = 0; i < 2; ++i) angles[i].number(interval(-90, true, 90, true));
    s.euler_rad = deg * kDegToRad;
  }
  m.get("body_rate_rad_s", s.body_rate_rad_s);
  return s;
}

GoalConfig read_goal(const Value& v) {
  GoalConfig g;
  const Map m = read_declared(v, goal_params(), g, {"waypoints_m", "yaw_deg"});
  const Value wps = m.at("waypoints_m");
  for (const Value& w : wps.list()) g.waypoints_m.push_back(w.vec3());
  if (g.waypoints_m.empty()) wps.fail("must contain at least one waypoint (the last is the goal)");
  double yaw_deg = g.yaw_rad / kDegToRad;
  m.get("yaw_deg", yaw_deg);
  g.yaw_rad = yaw_deg * kDegToRad;
  return g;
}

// position_control; `defaults` receives obstacle_defaults (k2, c, exit_time_s).
void read_position_control(const Value& v, Scenario& s, ObstacleConfig& defaults) {
  BlfGains& g = s.blf;
  const Map m = read_declared(v, blf_gain_params(), g,
                              {"velocity_mode", "z2_0_m_s", "obstacle_defaults",
                               "latency_compensation", "safety_filter", "disturbance_observer"});
  m.get("latency_compensation", s.position_options.latency_compensation);
  if (auto sf = m.find("safety_filter")) {
    read_declared(*sf, safety_filter_params(), s.position_options.safety_filter);
  }
  if (auto dob = m.find("disturbance_observer")) {
    read_declared(*dob, disturbance_observer_params(), s.position_options.disturbance_observer);
  }
  if (auto mode = m.find("velocity_mode")) {
    s.velocity_mode = mode->choice({"known", "unknown"}) == "unknown"
                          ? ObstacleVelocityMode::kUnknown
                          : ObstacleVelocityMode::kKnown;
  }
  m.get("z2_0_m_s", g.z2_0);
  if (auto d = m.find("obstacle_defaults")) {
    const Map dm = d->map({"k2", "c", "exit_time_s"});
    dm.get("k2", defaults.k2, gt(0));
    dm.get("c", defaults.c, gt(0));
    dm.get("exit_time_s", defaults.exit_time_s, ge(0));
  }
}

ObstacleConfig read_obstacle(const Value& v, const ObstacleConfig& defaults) {
  const Map m =
      v.map({"id", "initial_position_m", "velocity_m_s", "safety_radius_m", "radius_variation",
             "semi_axes_m", "position_cov_m2", "k2", "c", "exit_time_s"});
  ObstacleConfig o = defaults;
  o.id = static_cast<int>(m.at("id").integer(0, std::numeric_limits<int>::max()));
  o.initial_position_m = m.at("initial_position_m").vec3();
  if (auto vel = m.find("velocity_m_s")) o.velocity_m_s = read_signal(*vel);
  o.bound.radius_m = m.at("safety_radius_m").number(gt(0));
  if (auto rv = m.find("radius_variation")) {
    const Map r = rv->map({"amplitude_m", "omega_rad_s"});
    if (auto a = r.find("amplitude_m")) {
      o.bound.amplitude_m = a->number(ge(0));
      if (o.bound.amplitude_m >= o.bound.radius_m) {
        a->fail("must be < safety_radius_m (" + format_number(o.bound.radius_m) +
                ") so that R_i(t) stays positive (got " + format_number(o.bound.amplitude_m) + ")");
      }
    }
    r.get("omega_rad_s", o.bound.omega_rad_s, ge(0));
  }
  if (auto ax = m.find("semi_axes_m")) o.semi_axes_m = ax->vec3(gt(0));
  if (auto cov = m.find("position_cov_m2")) {
    o.position_cov_m2 = checked_covariance_like(*cov, false);
  }
  m.get("k2", o.k2, gt(0));
  m.get("c", o.c, gt(0));
  m.get("exit_time_s", o.exit_time_s, ge(0));
  return o;
}

AmfcParams read_attitude_control(const Value& v, Scenario& s) {
  AmfcParams a;
  const Map m =
      read_declared(v, amfc_params(), a,
                    {"q_diag", "gamma1_diag", "gamma2_diag", "p0_diag", "thrust_projection"});
  if (auto tp = m.find("thrust_projection")) s.thrust_projection = read_auto_bool(*tp);
  m.get("q_diag", a.q_diag, gt(0));
  m.get("gamma1_diag", a.gamma1_diag, gt(0));
  m.get("gamma2_diag", a.gamma2_diag, gt(0));
  m.get("p0_diag", a.p0_diag, ge(0));
  a.euler_accel_feedforward = false;  // the runner derives it from fixes
  return a;
}

FixesConfig read_fixes(const Value& v) {
  const Map m = v.map({"thrust_floor", "torque_disturbance_scale", "zero_euler_accel_feedforward",
                       "attractive_speed_limit", "adaptive_gain_projection"});
  FixesConfig f;
  if (auto tf = m.find("thrust_floor")) {
    const Map t = tf->map({"enabled", "u3_min_fraction_of_weight", "tilt_limit_deg"});
    t.get("enabled", f.thrust_floor);
    t.get("u3_min_fraction_of_weight", f.u3_min_fraction_of_weight, interval(0, true, 1, false));
    if (auto tilt = t.find("tilt_limit_deg")) {
      f.tilt_limit_rad = tilt->number(interval(0, true, 90, true)) * kDegToRad;
    }
  }
  if (auto ts = m.find("torque_disturbance_scale")) {
    const Map t = ts->map({"enabled", "scale"});
    t.get("enabled", f.scale_torque_disturbance);
    t.get("scale", f.torque_disturbance_scale, ge(0));
  }
  if (auto ff = m.find("zero_euler_accel_feedforward")) {
    ff->map({"enabled"}).get("enabled", f.zero_euler_accel_feedforward);
  }
  if (auto sl = m.find("attractive_speed_limit")) {
    const Map t = sl->map({"enabled", "max_speed_m_s"});
    t.get("enabled", f.attractive_speed_limit);
    t.get("max_speed_m_s", f.attractive_speed_limit_m_s, gt(0));
  }
  if (auto ag = m.find("adaptive_gain_projection")) {
    const Map t = ag->map({"enabled", "v_hat_limit"});
    t.get("enabled", f.adaptive_gain_projection);
    t.get("v_hat_limit", f.v_hat_limit, gt(0));
  }
  return f;
}

ChanceConstraintConfig read_chance(const Value& v) {
  const Map m = v.map({"enabled", "delta", "vehicle_radius_m", "vehicle_position_cov_m2"});
  ChanceConstraintConfig c;
  m.get("enabled", c.enabled);
  m.get("delta", c.delta, interval(0, true, 0.5, true));
  m.get("vehicle_radius_m", c.vehicle_radius_m, ge(0));
  if (auto cov = m.find("vehicle_position_cov_m2")) {
    c.vehicle_position_cov_m2 = checked_covariance_like(*cov, false);
  }
  return c;
}

PerceptionConfig read_perception(const Value& v) {
  const Map m = v.map({"measurement_cov_m2", "accel_noise_m_s2"});
  PerceptionConfig p;
  if (auto cov = m.find("measurement_cov_m2"))
    p.measurement_cov_m2 = checked_covariance_like(*cov, false);
  m.get("accel_noise_m_s2", p.accel_noise_m_s2, gt(0));
  return p;
}

void check_name(const Value& v, const std::string& name) {
  if (name.empty()) v.fail("must not be empty");
  for (const char ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && std::strchr("_-.", ch) == nullptr) {
      v.fail("may contain only letters, digits, '_', '-' and '.' (got '" + name + "')");
    }
  }
}

Scenario build(const YAML::Node& doc, const std::string& origin) {
  const Map root =
      Value(doc, "", origin)
          .map({"name", "description", "duration_s", "seed", "rates", "vehicle", "initial_state",
                "disturbance", "goal", "obstacles", "position_control", "attitude_control", "fixes",
                "chance_constraint", "perception", "faults", "failsafe", "output"});
  Scenario s;
  const Value name = root.at("name");
  s.name = name.string();
  check_name(name, s.name);
  if (auto d = root.find("description")) d->string();  // documentation only
  s.duration_s = root.at("duration_s").number(gt(0));
  if (auto seed = root.find("seed")) s.seed = seed->unsigned_integer();
  if (auto r = root.find("rates")) s.rates = read_rates(*r);
  s.vehicle = read_vehicle(root.at("vehicle"));
  s.initial_state = read_initial_state(root.at("initial_state"));
  if (auto d = root.find("disturbance")) {
    const Map dm = d->map({"force_N", "torque_N_m"});
    if (auto f = dm.find("force_N")) s.disturbance.force_N = read_signal(*f);
    if (auto t = dm.find("torque_N_m")) s.disturbance.torque_N_m = read_signal(*t);
  }
  s.goal = read_goal(root.at("goal"));

  ObstacleConfig defaults;
  if (auto pc = root.find("position_control")) read_position_control(*pc, s, defaults);
  std::map<int, std::string> ids;  // id -> path of its first use
  for (const Value& item : root.at("obstacles").list()) {
    s.obstacles.push_back(read_obstacle(item, defaults));
    const auto [it, inserted] = ids.emplace(s.obstacles.back().id, item.path());
    if (!inserted) {
      throw ScenarioError(
          origin, item.path() + ".id",
          "duplicate id " + std::to_string(it->first) + " (already used by " + it->second + ")");
    }
  }
  if (auto ac = root.find("attitude_control")) s.amfc = read_attitude_control(*ac, s);
  if (auto fx = root.find("fixes")) s.fixes = read_fixes(*fx);
  if (auto cc = root.find("chance_constraint")) s.chance = read_chance(*cc);
  if (auto pe = root.find("perception")) s.perception = read_perception(*pe);
  if (auto fa = root.find("faults")) s.faults = scenario_detail::read_faults(*fa);
  if (s.faults.seed == 0) s.faults.seed = s.seed;
  if (auto fs = root.find("failsafe")) s.failsafe = scenario_detail::read_failsafe(*fs);
  const SafetyFilterConfig& sf = s.position_options.safety_filter;
  const double limit = rotor_thrust_limit_N(s.vehicle.rotors);
  if (sf.enabled && limit > 0.0) {
    const double usable = (1.0 - sf.thrust_reserve_fraction) * limit;
    const double weight = s.vehicle.mass_kg * s.vehicle.gravity_m_s2;
    if (!(usable > 1.05 * weight)) {
      throw ScenarioError(origin, "vehicle.rotors.max_speed_rad_s",
                          "the safety filter needs a usable thrust (" + format_number(usable) +
                              " N after position_control.safety_filter.thrust_reserve_fraction) "
                              "above 1.05 times the weight (" +
                              format_number(weight) + " N)");
    }
  }
  if (s.chance.enabled) {
    for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
      if (!s.obstacles[i].semi_axes_m) {
        throw ScenarioError(origin, "obstacles[" + std::to_string(i) + "].semi_axes_m",
                            "required when chance_constraint.enabled is true");
      }
    }
  }
  if (auto out = root.find("output")) {
    const Map om = out->map({"trajectory_decimation"});
    if (auto dec = om.find("trajectory_decimation")) {
      s.output.trajectory_decimation =
          static_cast<int>(dec->integer(1, std::numeric_limits<int>::max()));
    }
  }
  return s;
}

}  // namespace

Scenario parse_scenario(const std::string& yaml_text, const std::string& origin,
                        const std::vector<std::string>& overrides) {
  YAML::Node doc;
  try {
    const std::vector<YAML::Node> docs = YAML::LoadAll(yaml_text);
    if (docs.size() > 1) {
      throw ScenarioError(
          origin, "", "contains " + std::to_string(docs.size()) + " YAML documents; expected one");
    }
    if (!docs.empty()) doc = docs.front();
  } catch (const YAML::Exception& e) {
    const std::string where = e.mark.is_null()
                                  ? ""
                                  : " at line " + std::to_string(e.mark.line + 1) + ", column " +
                                        std::to_string(e.mark.column + 1);
    throw ScenarioError(origin, "", "YAML syntax error" + where + ": " + e.msg);
  }
  try {
    for (const std::string& o : overrides) scenario_detail::apply_override(doc, o, origin);
    return build(doc, origin);
  } catch (const YAML::Exception& e) {  // not expected: the reader checks node types first
    throw ScenarioError(origin, "", std::string("unexpected YAML error: ") + e.what());
  }
}

Scenario load_scenario(const std::filesystem::path& file,
                       const std::vector<std::string>& overrides) {
  const std::string origin = file.string();
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    throw ScenarioError(origin, "", "cannot open scenario file: it is a directory");
  }
  errno = 0;
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    const int err = errno != 0 ? errno : ENOENT;
    throw ScenarioError(origin, "",
                        "cannot open scenario file: " + std::string(std::strerror(err)));
  }
  std::ostringstream text;
  text << in.rdbuf();
  Scenario s = parse_scenario(text.str(), origin, overrides);
  s.source_file = file;
  return s;
}

const std::vector<std::string>& printed_design_overrides() {
  static const std::vector<std::string> kOverrides = {
      "fixes.thrust_floor.enabled=false",
      "fixes.torque_disturbance_scale.enabled=false",
      "fixes.zero_euler_accel_feedforward.enabled=false",
      "fixes.attractive_speed_limit.enabled=false",
      "fixes.adaptive_gain_projection.enabled=false",
      "vehicle.rotors.actuator=ideal"};
  return kOverrides;
}

}  // namespace blf
