// blf_inprocess: flies one scenario with every component in one process, at the loop rates of the
// distributed system, and writes trajectory.csv and metrics.json into the output folder. A
// multi-vehicle scenario (vehicles:, docs/multi_vehicle.md) writes trajectory_v<ID>.csv per
// vehicle. Exit codes: 0 flown, 1 diverged (or, with vehicles, any pair or obstacle violated),
// 2 bad input.
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "common/outputs.hpp"
#include "node/multi_vehicle.hpp"

namespace {

// Progress on stderr, at most once a second, in simulated time.
class Progress {
 public:
  explicit Progress(double duration_s) : duration_s_(duration_s) {}
  void at(double t_s) {
    if ((++calls_ & 1023) != 0 || clock::now() - last_ < std::chrono::seconds(1)) return;
    last_ = clock::now();
    std::fprintf(stderr, tty_ ? "\r  t = %7.2f / %.1f s" : "  t = %.2f / %.1f s\n", t_s,
                 duration_s_);
    shown_ = true;
  }
  ~Progress() {
    if (tty_ && shown_) std::fputc('\n', stderr);
  }

 private:
  using clock = std::chrono::steady_clock;
  double duration_s_;
  bool tty_ = isatty(STDERR_FILENO) != 0;
  bool shown_ = false;
  long calls_ = 0;
  clock::time_point last_ = clock::now();
};

// vehicles: one TrajectoryCsv per vehicle, the pairs' and obstacles' metrics.
int fly_vehicles(const blf::Scenario& scenario, const std::filesystem::path& out) {
  blf::MultiVehicleSimulation sim(scenario);
  std::vector<std::unique_ptr<blf::TrajectoryCsv>> csv;
  for (std::size_t v = 0; v < sim.vehicle_count(); ++v) {
    csv.push_back(std::make_unique<blf::TrajectoryCsv>(
        out / ("trajectory_v" + std::to_string(sim.scenario(v).vehicle_id) + ".csv"),
        sim.scenario(v), true));
  }
  const long decim = scenario.output.trajectory_decimation;
  const auto start = std::chrono::steady_clock::now();
  {
    Progress progress(scenario.duration_s);
    std::vector<long> steps(sim.vehicle_count(), 0);
    sim.run([&](std::size_t v, const blf::StepRecord& r) {
      if (steps[v]++ % decim == 0) csv[v]->write(r);
      if (v == 0) progress.at(r.t_s);
    });
  }
  for (auto& c : csv) c->close();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json j = blf::multi_vehicle_metrics_json(sim);
  j["scenario"] = scenario.name;
  j["scenario_file"] = scenario.source_file.string();
  j["mode"] = "inprocess";
  j["duration_s"] = sim.metrics(0).duration_s;
  j["wall_time_s"] = wall;
  j["real_time_factor"] = wall > 0 ? sim.metrics(0).duration_s / wall : 0.0;
  blf::write_file_atomically(out / "metrics.json", j.dump(2) + "\n");
  bool diverged = false;
  for (std::size_t v = 0; v < sim.vehicle_count(); ++v) {
    const blf::RunMetrics& m = sim.metrics(v);
    diverged = diverged || m.diverged;
    std::printf("vehicle %u: final error %.3f m, %s%s\n", sim.scenario(v).vehicle_id,
                m.final_position_error_m, m.diverged ? "diverged: " : "flown",
                m.diverged ? m.diverged_reason.c_str() : "");
  }
  double closest = 1e300;
  for (const blf::PairMetrics& p : sim.pairs()) closest = std::min(closest, p.min_margin_m);
  std::printf(
      "%zu vehicles, %.1f s simulated in %.2f s wall (%.0fx): smallest pair margin %.3f m, %ld "
      "pair violation steps, %ld obstacle violation steps, %s\n",
      sim.vehicle_count(), sim.metrics(0).duration_s, wall,
      wall > 0 ? sim.metrics(0).duration_s / wall : 0.0, closest, sim.pair_violation_steps(),
      sim.obstacle_violation_steps(), sim.all_at_goal() ? "all at their goals" : "not all at goal");
  return diverged || sim.pair_violation_steps() > 0 || sim.obstacle_violation_steps() > 0 ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Fly a scenario with all components in one process (zero-order hold between loops)"};
  std::string scenario_file;
  std::string out_dir = "out/inprocess";
  std::vector<std::string> overrides;
  bool printed = false;
  int decimation = 0;
  // Checked by the loader (a missing, special or oversized file is exit 2 naming it).
  app.add_option("scenario", scenario_file, "Scenario YAML file")->required();
  app.add_option("-o,--out", out_dir, "Output folder (created)")->capture_default_str();
  app.add_option("--set", overrides, "Override a scenario key, e.g. --set duration_s=10");
  app.add_flag("--printed", printed,
               "Fly the paper as printed: all fixes of docs/fixes.md off, ideal actuator");
  app.add_option("--decimation", decimation, "Write every N-th plant step (default: scenario)")
      ->check(CLI::PositiveNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // bad arguments are exit 2, as a bad scenario file
  }

  if (printed) {
    const auto& p = blf::printed_design_overrides();
    overrides.insert(overrides.begin(), p.begin(), p.end());
  }
  blf::Scenario scenario;
  try {
    scenario = blf::load_scenario(scenario_file, overrides);
  } catch (const blf::ScenarioError& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  if (decimation > 0) scenario.output.trajectory_decimation = decimation;

  const std::filesystem::path out(out_dir);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    spdlog::error("cannot create output folder {}: {}", out.string(), ec.message());
    return 2;
  }
  spdlog::info("scenario {} ({}), {} s, output {}", scenario.name, scenario_file,
               scenario.duration_s, out.string());
  for (const std::string& w : scenario.warnings) spdlog::warn("{}: {}", scenario_file, w);

  try {
    if (!scenario.vehicles.empty()) return fly_vehicles(scenario, out);
    blf::TrajectoryCsv csv(out / "trajectory.csv", scenario, true);
    blf::ClosedLoopSimulation sim(scenario);
    const long decim = scenario.output.trajectory_decimation;
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    long step = 0;
    {
      Progress progress(scenario.duration_s);
      sim.run([&](const blf::StepRecord& r) {
        if (step++ % decim == 0) csv.write(r);
        progress.at(r.t_s);
      });
    }
    csv.close();  // the rows still queued are written within the flight's time
    const double wall = std::chrono::duration<double>(clock::now() - start).count();
    const blf::RunMetrics& m = sim.metrics();
    nlohmann::json j = metrics_to_json(scenario, m, wall, "inprocess");
    add_fault_reports(j, sim);
    if (scenario.estimator.enabled) {
      add_estimator_report(j, sim);
      const blf::EstimateErrorStats e = sim.estimate_error();
      std::printf(
          "estimate vs truth: position %.4f m rms (max %.4f), velocity %.4f m/s rms, "
          "attitude %.3f deg rms (max %.3f)\n",
          e.position_rms_m, e.position_max_m, e.velocity_rms_m_s, e.attitude_rms_rad * 180.0 / M_PI,
          e.attitude_max_rad * 180.0 / M_PI);
    }
    j["safety_filter"] = blf::safety_filter_to_json(sim.position_stage());
    if (sim.position_stage().filter_enabled()) {
      const blf::SafetyFilterStats& f = sim.position_stage().filter_stats();
      std::printf("safety filter: active %ld of %ld steps, fallback %ld, largest change %.2f N\n",
                  f.active_steps, f.steps, f.fallback_steps, f.max_change_N);
    }
    blf::write_file_atomically(out / "metrics.json", j.dump(2) + "\n");
    blf::print_summary(m, wall);
    return m.diverged ? 1 : 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
}
