// blf_inprocess: flies one scenario with every component in one process, at the loop rates of the
// distributed system, and writes trajectory.csv and metrics.json into the output folder.
// Exit codes: 0 flown, 1 diverged, 2 bad input.
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "common/outputs.hpp"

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
    blf::TrajectoryCsv csv(out / "trajectory.csv", scenario, true);
    blf::ClosedLoopSimulation sim(scenario);
    const long decim = scenario.output.trajectory_decimation;
    const bool tty = isatty(STDERR_FILENO) != 0;
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    auto last_report = start;
    long step = 0;
    sim.run([&](const blf::StepRecord& r) {
      if (step++ % decim == 0) csv.write(r);
      if ((step & 1023) == 0 && clock::now() - last_report > std::chrono::seconds(1)) {
        last_report = clock::now();
        std::fprintf(stderr, tty ? "\r  t = %7.2f / %.1f s" : "  t = %.2f / %.1f s\n", r.t_s,
                     scenario.duration_s);
      }
    });
    if (tty && last_report != start) std::fputc('\n', stderr);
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
