#include "scenario/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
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
using scenario_detail::Map;
using scenario_detail::open_declared;
using scenario_detail::read_declared;
using scenario_detail::read_keys;
using scenario_detail::Value;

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
  QuadrotorParams q;
  const Map m = read_declared(v, vehicle_params(), q, {"rotors"});
  if (auto r = m.find("rotors")) read_declared(*r, rotor_params(), q.rotors);
  return q;
}

// position_control; `defaults` receives obstacle_defaults (k2, c, exit_time_s).
void read_position_control(const Value& v, Scenario& s, ObstacleConfig& defaults) {
  const Map m = open_declared(v, {"obstacle_defaults", "safety_filter", "disturbance_observer"},
                              blf_gain_params(), position_option_params());
  read_keys(m, blf_gain_params(), s.blf);
  read_keys(m, position_option_params(), s);
  if (auto sf = m.find("safety_filter")) {
    read_declared(*sf, safety_filter_params(), s.position_options.safety_filter);
  }
  if (auto dob = m.find("disturbance_observer")) {
    read_declared(*dob, disturbance_observer_params(), s.position_options.disturbance_observer);
  }
  if (auto d = m.find("obstacle_defaults")) read_declared(*d, obstacle_default_params(), defaults);
}

ObstacleConfig read_obstacle(const Value& v, const ObstacleConfig& defaults) {
  ObstacleConfig o = defaults;
  const Map m = read_declared(v, obstacle_params(), o, {"radius_variation"});
  if (auto rv = m.find("radius_variation")) {
    const Map r = read_declared(*rv, radius_variation_params(), o.bound);
    if (o.bound.amplitude_m >= o.bound.radius_m) {
      r.at("amplitude_m")
          .fail("must be < safety_radius_m (" + format_number(o.bound.radius_m) +
                ") so that R_i(t) stays positive (got " + format_number(o.bound.amplitude_m) + ")");
    }
  }
  return o;
}

// vehicles: each entry's id, radius, initial_state and goal (docs/multi_vehicle.md).
std::vector<VehicleEntry> read_vehicles(const Value& v) {
  const std::vector<Value> items = v.list();
  if (items.size() < 2 || items.size() > kMaxVehicles) {
    v.fail(std::to_string(items.size()) + " vehicles; a multi-vehicle flight has 2 to " +
           std::to_string(kMaxVehicles) + " (one vehicle: leave vehicles out)");
  }
  std::vector<VehicleEntry> out;
  std::map<int, std::string> ids;
  for (const Value& item : items) {
    VehicleEntry e;
    const Map m = read_declared(item, vehicle_entry_params(), e, {"initial_state", "goal"});
    read_declared(m.at("initial_state"), initial_state_params(), e.initial_state);
    read_declared(m.at("goal"), goal_params(), e.goal);
    if (e.goal.waypoints_m.size() > kMaxWaypoints) {
      throw ScenarioError(item.origin(), item.path() + ".goal.waypoints_m",
                          std::to_string(e.goal.waypoints_m.size()) + " waypoints; at most " +
                              std::to_string(kMaxWaypoints) + " (NavigationGoal.waypoints_m)");
    }
    const auto [it, inserted] = ids.emplace(e.id, item.path());
    if (!inserted) {
      throw ScenarioError(
          item.origin(), item.path() + ".id",
          "duplicate id " + std::to_string(it->first) + " (already used by " + it->second + ")");
    }
    out.push_back(std::move(e));
  }
  return out;
}

void read_attitude_control(const Value& v, Scenario& s) {
  const Map m = open_declared(v, {"cascaded"}, amfc_params(), attitude_option_params());
  read_keys(m, amfc_params(), s.amfc);
  read_keys(m, attitude_option_params(), s);
  if (auto c = m.find("cascaded")) {
    read_declared(*c, cascaded_attitude_params(), s.attitude_options.cascaded);
  }
  s.amfc.euler_accel_feedforward = false;  // the runner derives it from fixes
}

FixesConfig read_fixes(const Value& v) {
  std::vector<std::string_view> names;
  for (const ParamSet<FixesConfig>* f : fix_params()) {
    names.push_back(f->section.substr(f->section.find('.') + 1));
  }
  const Map m = v.map(names);
  FixesConfig f;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (auto fv = m.find(names[i])) read_declared(*fv, *fix_params()[i], f);
  }
  return f;
}

// The largest latency a link's spec injects [s] (a normal one: mean + 4 sigma).
double max_latency_s(const fault::FaultConfig& f, const std::string& topic,
                     const std::string& reader) {
  const fault::LinkFaultSpec* l = fault::find_link(f, topic, reader);
  if (l == nullptr) return 0.0;
  const fault::LatencySpec& x = l->latency;
  switch (x.kind) {
    case fault::LatencySpec::Kind::kFixed:
      return x.fixed_s;
    case fault::LatencySpec::Kind::kUniform:
      return x.max_s;
    case fault::LatencySpec::Kind::kNormal:
      return std::max(x.floor_s, x.mean_s + 4.0 * x.stddev_s);
    case fault::LatencySpec::Kind::kNone:
      break;
  }
  return 0.0;
}

// A consumer judges an input by the age of the state it derives from (docs/faults.md), so the
// latency injected on every link upstream counts against its timeout. At or above it, the
// failsafe takes commands that are in time for stale ones.
void warn_latency_past_timeouts(Scenario& s) {
  const fault::FaultConfig& f = s.faults;
  const auto ms = [](double x) { return format_number(1e3 * x) + " ms"; };
  const bool est = s.estimator.enabled;
  const double sensed = est ? max_latency_s(f, "SensorReadings", "state_estimator") : 0.0;
  const char* state_topic = est ? "StateEstimate" : "VehicleState";
  const double to_attitude = sensed + max_latency_s(f, state_topic, "attitude_control");
  const double to_mixer = to_attitude + max_latency_s(f, "ThrustTorque", "mixer");
  if (to_mixer > 0.0 && to_mixer >= s.failsafe.mixer_input_timeout_s) {
    s.warnings.push_back("failsafe.mixer.input_timeout_s: " + ms(s.failsafe.mixer_input_timeout_s) +
                         " is not above the latency faults.links put on the chain to the mixer (" +
                         ms(to_mixer) + "): the mixer will hover on commands that are in time");
  }
  const double to_setpoint = sensed + max_latency_s(f, state_topic, "position_control") +
                             max_latency_s(f, "AttitudeSetpoint", "attitude_control") +
                             1.0 / s.rates.position_hz;
  if (to_setpoint - 1.0 / s.rates.position_hz > 0.0 &&
      to_setpoint >= s.failsafe.attitude_setpoint_timeout_s) {
    s.warnings.push_back(
        "failsafe.attitude.setpoint_timeout_s: " + ms(s.failsafe.attitude_setpoint_timeout_s) +
        " is not above the latency faults.links put on the chain to the attitude "
        "setpoint, with one position period (" +
        ms(to_setpoint) + "): attitude_control will level on setpoints in time");
  }
}

Scenario build(const YAML::Node& doc, const std::string& origin) {
  Scenario s;
  const Map root = open_declared(
      Value(doc, "", origin),
      {"rates", "vehicle", "initial_state", "disturbance", "goal", "obstacles", "vehicles",
       "position_control", "attitude_control", "fixes", "chance_constraint", "perception",
       "sensors", "estimator", "faults", "failsafe", "output"},
      top_level_params());
  read_keys(root, top_level_params(), s);
  if (auto r = root.find("rates")) s.rates = read_rates(*r);
  s.vehicle = read_vehicle(root.at("vehicle"));
  // With vehicles:, each has its own start and goal; the top-level ones, if given, are unused.
  if (auto vs = root.find("vehicles")) s.vehicles = read_vehicles(*vs);
  if (s.vehicles.empty() || root.has("initial_state")) {
    read_declared(root.at("initial_state"), initial_state_params(), s.initial_state);
  } else {
    s.initial_state = s.vehicles.front().initial_state;
  }
  if (auto d = root.find("disturbance")) read_declared(*d, disturbance_params(), s.disturbance);
  if (s.vehicles.empty() || root.has("goal")) {
    read_declared(root.at("goal"), goal_params(), s.goal);
  } else {
    s.goal = s.vehicles.front().goal;
  }
  if (!s.vehicles.empty() && (root.has("initial_state") || root.has("goal"))) {
    s.warnings.push_back("initial_state, goal: unused with vehicles: (each vehicle has its own)");
  }

  ObstacleConfig defaults;
  if (auto pc = root.find("position_control")) read_position_control(*pc, s, defaults);
  s.obstacle_defaults = defaults;
  if (s.vehicle.rotors.max_speed_rad_s > 0.0 &&
      s.vehicle.rotors.min_speed_rad_s >= s.vehicle.rotors.max_speed_rad_s) {
    throw ScenarioError(
        origin, "vehicle.rotors.min_speed_rad_s",
        "must be < max_speed_rad_s (" + format_number(s.vehicle.rotors.max_speed_rad_s) + ")");
  }
  // The messages' fixed arrays bound the counts (idl/blf_msgs.idl): check them here, not when a
  // service starts.
  if (s.goal.waypoints_m.size() > kMaxWaypoints) {
    throw ScenarioError(origin, "goal.waypoints_m",
                        std::to_string(s.goal.waypoints_m.size()) + " waypoints; at most " +
                            std::to_string(kMaxWaypoints) + " (NavigationGoal.waypoints_m)");
  }
  const std::vector<Value> obstacle_items = root.at("obstacles").list();
  // Each vehicle sees the others as obstacles too.
  const std::size_t seen = obstacle_items.size() + (s.vehicles.empty() ? 0 : s.vehicles.size() - 1);
  if (seen > kMaxObstacles) {
    throw ScenarioError(origin, "obstacles",
                        std::to_string(obstacle_items.size()) + " obstacles" +
                            (s.vehicles.empty() ? std::string()
                                                : " and " + std::to_string(s.vehicles.size() - 1) +
                                                      " other vehicles") +
                            "; at most " + std::to_string(kMaxObstacles) +
                            " (ControllerDiagnostics.distance_ratio)");
  }
  const double steps = s.duration_s * s.rates.plant_hz;
  if (!(steps <= kMaxSteps)) {
    throw ScenarioError(origin, "duration_s",
                        format_number(s.duration_s) + " s at rates.plant_hz " +
                            format_number(s.rates.plant_hz) + " is " + format_number(steps) +
                            " plant steps; at most " + format_number(kMaxSteps));
  }
  std::map<int, std::string> ids;  // id -> path of its first use
  for (const Value& item : obstacle_items) {
    s.obstacles.push_back(read_obstacle(item, defaults));
    if (!s.vehicles.empty() && s.obstacles.back().id >= kVehicleObstacleIdBase) {
      throw ScenarioError(origin, item.path() + ".id",
                          "must be < " + std::to_string(kVehicleObstacleIdBase) +
                              " with vehicles: (the other vehicles, as obstacles, take " +
                              std::to_string(kVehicleObstacleIdBase) + " + their id)");
    }
    const auto [it, inserted] = ids.emplace(s.obstacles.back().id, item.path());
    if (!inserted) {
      throw ScenarioError(
          origin, item.path() + ".id",
          "duplicate id " + std::to_string(it->first) + " (already used by " + it->second + ")");
    }
  }
  if (auto ac = root.find("attitude_control")) read_attitude_control(*ac, s);
  if (auto fx = root.find("fixes")) s.fixes = read_fixes(*fx);
  if (auto cc = root.find("chance_constraint")) read_declared(*cc, chance_params(), s.chance);
  if (auto pe = root.find("perception")) read_declared(*pe, perception_params(), s.perception);
  if (auto se = root.find("sensors")) read_declared(*se, sensor_params(), s.sensors);
  if (auto es = root.find("estimator")) read_declared(*es, estimator_params(), s.estimator);
  if (s.estimator.enabled) {
    const double ratio = s.rates.plant_hz / s.sensors.fix_hz;
    if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-9 * ratio) {
      throw ScenarioError(origin, "sensors.fix_hz",
                          "rates.plant_hz (" + format_number(s.rates.plant_hz) +
                              ") must be an integer multiple of this rate (got " +
                              format_number(s.sensors.fix_hz) + ")");
    }
  }
  if (auto fa = root.find("faults")) s.faults = scenario_detail::read_faults(*fa);
  if (s.faults.seed == 0) s.faults.seed = s.seed;
  if (auto fs = root.find("failsafe")) s.failsafe = scenario_detail::read_failsafe(*fs);
  if (s.estimator.enabled) {
    for (std::size_t i = 0; i < s.faults.links.size(); ++i) {
      const fault::LinkFaultSpec& l = s.faults.links[i];
      if (l.topic == "VehicleState") {
        throw ScenarioError(origin, "faults.links[" + std::to_string(i) + "].topic",
                            "with estimator.enabled the controllers read StateEstimate, not "
                            "VehicleState (a fault there would act on nothing; put it on "
                            "SensorReadings or StateEstimate)");
      }
    }
  }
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
  if (auto out = root.find("output")) read_declared(*out, output_params(), s.output);
  warn_latency_past_timeouts(s);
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
  const std::filesystem::file_status st = std::filesystem::status(file, ec);
  if (std::filesystem::is_directory(st)) {
    throw ScenarioError(origin, "", "cannot open scenario file: it is a directory");
  }
  // Not a FIFO (a read would wait for a writer), a device (/dev/zero never ends) or a socket.
  if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st)) {
    throw ScenarioError(origin, "", "cannot open scenario file: not a regular file");
  }
  if (std::filesystem::exists(st) && std::filesystem::file_size(file, ec) > kMaxFileBytes) {
    throw ScenarioError(origin, "",
                        "cannot open scenario file: larger than " +
                            std::to_string(kMaxFileBytes >> 20) + " MiB, not a scenario");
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
