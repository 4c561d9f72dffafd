#pragma once
// What the bridge shows of a flight (docs/bridge.md): the newest vehicle state, its path, each
// obstacle with the safety radius R_i(t) the controller used, the goal, the rotor speeds against
// their limit and each service's state. Pure: samples in, JSON out, no sockets and no clocks.
//  - scene_update(): Foxglove's foxglove.SceneUpdate (JSON encoding), for its 3D panel;
//  - live(): blf.LiveView, what the bridge's web page draws.
#include <array>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "messages.hpp"
#include "scenario/scenario.hpp"

namespace blf::bridge {

using P3 = std::array<double, 3>;

// Margin colours of a safety sphere: red at or inside R_i, green from kClearMargin out.
constexpr double kClearMargin_m = 1.0;

class SceneModel {
 public:
  explicit SceneModel(const Scenario& s);

  void on_state(const msg::VehicleState& m);
  void on_truth(const msg::ObstacleTruth& m);
  void on_diagnostics(const msg::ControllerDiagnostics& m);
  void on_goal(const msg::NavigationGoal& m);
  void on_status(const std::string& service, const msg::ServiceStatus& m);

  bool has_state() const { return has_state_; }
  double sim_time_s() const { return t_s_; }
  // ||p - x_o,i|| - R_i(t) [m] per obstacle, in scenario order (negative inside).
  std::vector<double> clearances_m() const;

  nlohmann::json scene_update() const;
  nlohmann::json live() const;

 private:
  struct Obstacle {
    std::uint32_t id = 0;
    P3 position_m{};
    double radius_m = 0.0;  // R_i(t): the controller's, else the scenario's nominal R_i
    bool seen = false;
  };
  std::vector<Obstacle> obstacles_;             // scenario order
  std::map<std::uint32_t, std::size_t> index_;  // obstacle id -> scenario index
  double rotor_limit_rad_s_ = 0.0;              // omega_max; 0: unlimited
  double vehicle_radius_m_ = 0.0;               // R_r (drawn at least 0.15 m)
  bool has_state_ = false;
  double t_s_ = 0.0;
  P3 p_{}, v_{}, euler_{};
  std::array<double, 4> rotors_{};
  std::vector<P3> path_;  // every 5 cm of motion, at most kPathPoints (oldest thinned)
  std::vector<P3> waypoints_;
  std::map<std::string, std::string> services_;  // name -> state word
};

}  // namespace blf::bridge
