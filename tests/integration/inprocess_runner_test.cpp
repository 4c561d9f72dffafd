// The blf_inprocess executable, run as a user runs it: files written, metrics.json keys, exit
// codes, and clear errors on bad input.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "run_command.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kRunner = BLF_INPROCESS_BIN;
const std::string kDir = BLF_SCENARIO_DIR;

using blf::testing::Result;

Result run(const std::string& args) {
  return blf::testing::run_command(kRunner + " " + args);
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("blf_runner_test_" + name);
  fs::remove_all(d);
  return d;
}

TEST(InprocessRunner, WritesMetricsAndTrajectory) {
  const fs::path out = fresh_dir("s3");
  const Result r = run(kDir + "/s3_start_inside.yaml --set duration_s=5 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("safety violations = 0"), std::string::npos) << r.output;

  const nlohmann::json m = nlohmann::json::parse(std::ifstream(out / "metrics.json"));
  for (const char* key :
       {"scenario", "mode", "duration_s", "sim_steps", "wall_time_s", "final_position_error_m",
        "time_to_goal_s", "max_position_error_after_goal_m", "obstacles", "safety_violations",
        "max_rotor_speed_rad_s", "max_tilt_rad", "diverged", "diverged_reason"}) {
    EXPECT_TRUE(m.contains(key)) << key;
  }
  EXPECT_EQ(m["mode"], "inprocess");
  EXPECT_EQ(m["sim_steps"], 5001);
  ASSERT_EQ(m["obstacles"].size(), 4u);
  for (const char* key : {"id", "safety_radius_m", "min_distance_m", "min_margin_m",
                          "started_inside", "exit_time_s", "violation_steps"}) {
    EXPECT_TRUE(m["obstacles"][2].contains(key)) << key;
  }
  EXPECT_TRUE(m["obstacles"][2]["started_inside"].get<bool>());
  EXPECT_LT(m["obstacles"][2]["exit_time_s"].get<double>(), 0.5);

  std::ifstream csv(out / "trajectory.csv");
  std::string header, line;
  std::getline(csv, header);
  for (const char* col : {"t_s", "px_m", "rotor4_rad_s", "e1z_m", "fq_hat", "obs3_z_m", "gamma4"}) {
    EXPECT_NE(header.find(col), std::string::npos) << col;
  }
  long rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 501);  // decimation 10 over 5001 plant steps
}

TEST(InprocessRunner, PrintedDesignExitsOneWithTheReason) {
  const fs::path out = fresh_dir("printed");
  const Result r = run(kDir + "/s1_stationary.yaml --printed --out " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("DIVERGED"), std::string::npos) << r.output;
  const nlohmann::json m = nlohmann::json::parse(std::ifstream(out / "metrics.json"));
  EXPECT_TRUE(m["diverged"].get<bool>());
  EXPECT_FALSE(m["diverged_reason"].get<std::string>().empty());
}

TEST(InprocessRunner, BadScenarioNamesFileAndKey) {
  const fs::path out = fresh_dir("bad");
  const Result r =
      run(kDir + "/s1_stationary.yaml --set obstacles[1].safety_radius_m=-2 --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("s1_stationary.yaml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("obstacles[1].safety_radius_m"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "metrics.json"));
}

TEST(InprocessRunner, MissingScenarioFileIsAnError) {
  const Result r = run("/nonexistent/scenario.yaml");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("/nonexistent/scenario.yaml"), std::string::npos) << r.output;
}

}  // namespace
