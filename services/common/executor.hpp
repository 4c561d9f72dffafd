#pragma once
// The distributed executors: they own time for one node in its own process (docs/architecture.md).
//  - lockstep: simulated time. The clock (plant_sim) advances a step only when the inputs due
//    for it are in; every other node waits for the samples of its step. Deterministic.
//  - real time: wall-clock loops with absolute-deadline sleeps and loop statistics; the latest
//    of each input is held (zero-order hold).
// Both handle readiness, the fault links, failsafe reporting, heartbeats and the end of the run
// alike for every node. A service's main() only names its node.
#include <functional>
#include <memory>

#include "common/ports.hpp"
#include "common/service.hpp"
#include "node/node.hpp"
#include "runtime/loop_stats.hpp"
#include "runtime/rate_limit.hpp"

namespace blf::svc {

class Executor {
 public:
  Executor(Service& s, node::Node& n);
  virtual ~Executor() = default;
  // Waits for every peer of the manifest to match, takes the mission inputs, reports READY; the
  // clock also waits for every expected service to be ready.
  void start();
  // The run. Lockstep nodes other than the clock then linger until the plant has finished.
  virtual void run() = 0;
  // The node's report with the loop statistics and the fault counters of its links.
  nlohmann::json stats() const;

 protected:
  bool is_clock() const { return spec().trigger == node::Trigger::kClock; }
  const node::NodeSpec& spec() const { return node_.spec(); }
  node::StepContext context(std::uint64_t step, double t_s) const;
  // Writes the outputs of a step and reports the node's failsafe state and progress.
  void publish(const node::StepContext& ctx);
  // Plant steps of the run.
  std::uint64_t steps() const;
  bool stopping();

  Service& s_;
  node::Node& node_;
  node::NodeLinks links_;
  Ports ports_;
  runtime::LoopStats loop_;
  nlohmann::json extra_ = nlohmann::json::object();  // executor-specific statistics
  std::int64_t last_progress_ns_ = 0;
  long rejections_logged_ = 0;  // refused samples already in a warning
  runtime::RateLimit rejection_log_;
};

std::unique_ptr<Executor> make_lockstep_executor(Service& s, node::Node& n);
std::unique_ptr<Executor> make_realtime_executor(Service& s, node::Node& n);

struct NodeHooks {
  // Service-specific options.
  std::function<void(CLI::App&)> add_options;
  // After the node is configured, before the run starts (e.g. open output files).
  std::function<void(Service&)> configured;
  // After the run, with the stats about to be written (with "run_wall_time_s", the wall time of
  // the run itself [s]); returns the exit code (default 0).
  std::function<int(Service&, nlohmann::json& stats)> finish;
};

// The whole life of a node's process: command line, configure, start, run, stats, exit code
// (0 done, 1 failed, 2 bad input). On an error it logs it and publishes FAILED.
int run_node(const std::string& name, node::Node& n, int argc, char** argv,
             const NodeHooks& hooks = {});

}  // namespace blf::svc
