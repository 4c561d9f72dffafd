#pragma once
// Files the runner writes into its output folder: trajectory.csv and metrics.json.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "node/closed_loop.hpp"
#include "scenario/scenario.hpp"
#include "sim/report.hpp"

namespace blf {

// One row per (decimated) plant step, full precision (17 significant digits) so that runs can be
// compared bit for bit. The controller columns are written when the record carries them, and the
// safety filter's only when it is enabled (so the paper mode's file is unchanged).
class TrajectoryCsv {
 public:
  TrajectoryCsv(const std::filesystem::path& file, const Scenario& s, bool controller_columns);
  // Throws std::runtime_error naming the file once a write fails (a full disk).
  void write(const StepRecord& r);
  // Flushes and closes; throws as write() does. What was written before stays.
  void close();

 private:
  std::filesystem::path file_;
  std::ofstream out_;
  std::string row_;  // the row being formatted (kept: no allocation per row)
  bool controller_columns_;
  bool filter_columns_;  // the safety filter's command, when it is enabled
};

// Writes `text` to `file` whole or not at all: into FILE.tmp, then renamed over it, so a full
// disk leaves an earlier FILE as it was. Throws std::runtime_error "cannot write FILE: why".
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

// The human summary printed at the end of a run.
void print_summary(const RunMetrics& m, double wall_time_s);

}  // namespace blf
