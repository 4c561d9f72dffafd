// plant_sim: the quadrotor (1)-(3) and the obstacles, as the clock node of
// common/nodes/plant_node.hpp. At the end it writes trajectory.csv and plant_metrics.json, the
// same metrics as the in-process runner, from the true state at every plant step.
#include <fstream>
#include <optional>

#include "common/executor.hpp"
#include "common/outputs.hpp"
#include "nodes/plant_node.hpp"

using namespace blf;

int main(int argc, char** argv) {
  std::optional<TrajectoryCsv> csv;
  long decimation = 1, observed = 0;
  nodes::PlantNode node([&](StepRecord& r) {
    if (observed++ % decimation == 0) csv->write(r);
  });
  svc::NodeHooks hooks;
  hooks.configured = [&](svc::Service& s) {
    csv.emplace(s.out_dir() / "trajectory.csv", s.scenario(), false);
    decimation = s.scenario().output.trajectory_decimation;
  };
  hooks.finish = [&](svc::Service& s, nlohmann::json& stats) {
    const RunMetrics& m = node.metrics();
    const double wall = stats["run_wall_time_s"];
    nlohmann::json j =
        metrics_to_json(s.scenario(), m, wall, s.lockstep() ? "lockstep" : "realtime");
    j["vendor"] = bus::vendor_name(s.vendor());
    if (!s.lockstep()) {
      j["state_to_rotor_command_latency_ms"] = stats["state_to_rotor_command_latency_ms"];
      j["state_to_rotor_command_latency_quantiles_ms"] =
          stats["state_to_rotor_command_latency_quantiles_ms"];
      j["steps_on_held_command"] = stats["steps_on_held_command"];
    }
    if (csv) csv->close();
    write_file_atomically(s.out_dir() / "plant_metrics.json", j.dump(2) + "\n");
    print_summary(m, wall);
    return m.diverged ? 1 : 0;
  };
  return svc::run_node("plant_sim", node, argc, argv, hooks);
}
