#pragma once
// Files the runner writes into its output folder: trajectory.csv and metrics.json.
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "node/closed_loop.hpp"
#include "scenario/scenario.hpp"
#include "sim/report.hpp"

namespace blf {

// One row per (decimated) plant step, full precision (17 significant digits) so that runs can be
// compared bit for bit. The controller columns are written when the record carries them, and the
// safety filter's only when it is enabled (so the paper mode's file is unchanged).
//
// write() only copies the row's numbers; a thread of this object formats and writes them, a
// chunk of rows at a time, off the caller's loop (it takes a quarter of an in-process flight's
// time, docs/realtime.md). Not thread-safe: one caller.
class TrajectoryCsv {
 public:
  TrajectoryCsv(const std::filesystem::path& file, const Scenario& s, bool controller_columns);
  ~TrajectoryCsv();  // closes; an error then is lost: call close() to see it
  TrajectoryCsv(const TrajectoryCsv&) = delete;
  TrajectoryCsv& operator=(const TrajectoryCsv&) = delete;
  // Throws std::runtime_error naming the file once an earlier write has failed (a full disk).
  void write(const StepRecord& r);
  // Writes what is left, flushes and closes; throws as write() does. What was written stays.
  void close();

 private:
  class Writer;
  void hand_over();  // the filled chunk to the writer thread

  std::unique_ptr<Writer> writer_;
  std::vector<double> chunk_;  // rows being filled: each its count of numbers, then the numbers
  bool controller_columns_;
  bool filter_columns_;  // the safety filter's command, when it is enabled
};

// Writes `text` to `file` whole or not at all: into FILE.tmp, then renamed over it, so a full
// disk leaves an earlier FILE as it was. Throws std::runtime_error "cannot write FILE: why".
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

// The human summary printed at the end of a run.
void print_summary(const RunMetrics& m, double wall_time_s);

}  // namespace blf
