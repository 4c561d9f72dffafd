#pragma once
// Files the runner writes into its output folder: trajectory.csv and metrics.json.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "scenario/scenario.hpp"
#include "sim/closed_loop.hpp"

namespace blf {

// One row per (decimated) plant step, full precision (17 significant digits) so that runs can be
// compared bit for bit. The controller columns are written when the record carries them, and the
// safety filter's only when it is enabled (so the paper mode's file is unchanged).
class TrajectoryCsv {
 public:
  TrajectoryCsv(const std::filesystem::path& file, const Scenario& s, bool controller_columns);
  void write(const StepRecord& r);

 private:
  std::ofstream out_;
  bool controller_columns_;
  bool filter_columns_;  // the safety filter's command, when it is enabled
};

// metrics.json; `mode` is "inprocess", "lockstep" or "realtime".
nlohmann::json metrics_to_json(const Scenario& s, const RunMetrics& m, double wall_time_s,
                               const std::string& mode);

// One link's injected-fault counters, as metrics.json reports them under "faults".
nlohmann::json fault_counters_to_json(const fault::FaultCounters& c);
// One consumer's failsafe history, as metrics.json reports it under "failsafe".
nlohmann::json failsafe_to_json(const FailsafeLog& log);
// The in-process run's "faults" and "failsafe" blocks.
void add_fault_reports(nlohmann::json& j, const ClosedLoopSimulation& sim);
// The safety filter's counters (docs/safety_filter.md); {"enabled": false} when it is off.
nlohmann::json safety_filter_to_json(const PositionStage& stage);

// The human summary printed at the end of a run.
void print_summary(const RunMetrics& m, double wall_time_s);

}  // namespace blf
