#pragma once
// Files the runner writes into its output folder: trajectory.csv and metrics.json.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "scenario/scenario.hpp"
#include "sim/closed_loop.hpp"

namespace blf {

class TrajectoryCsv {
 public:
  TrajectoryCsv(const std::filesystem::path& file, const Scenario& s);
  void write(const StepRecord& r);

 private:
  std::ofstream out_;
};

nlohmann::json metrics_to_json(const Scenario& s, const RunMetrics& m, double wall_time_s);

}  // namespace blf
