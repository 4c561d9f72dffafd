// The blf_inprocess executable, run as a user runs it: files written, metrics.json keys, exit
// codes, and clear errors on bad input.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("/nonexistent/scenario.yaml"), std::string::npos) << r.output;
}

// Each once crashed, hung, flew nothing with exit 0, or left CLI11's own code: now exit 2 with
// the file and the key, quickly (`timeout` turns a hang into 124).
TEST(InprocessRunner, EveryBadInputIsExitTwoWithTheFileAndKey) {
  const fs::path out = fresh_dir("cli");
  const std::string s1 = kDir + "/s1_stationary.yaml";
  const fs::path fifo = fs::temp_directory_path() / "blf_runner_test_fifo";
  fs::remove(fifo);
  ASSERT_EQ(std::system(("mkfifo " + fifo.string()).c_str()), 0);
  std::string many = "obstacles=[";
  for (int i = 1; i <= 33; ++i) {
    many += (i > 1 ? ", " : "") + std::string("{id: ") + std::to_string(i) +
            ", initial_position_m: [" + std::to_string(3 * i) + ", -20, 0], safety_radius_m: 1}";
  }
  many += "]";
  std::string waypoints = "goal.waypoints_m=[";
  for (int i = 0; i < 17; ++i)
    waypoints += (i > 0 ? ", " : "") + std::string("[0, 0, ") + std::to_string(i) + "]";
  waypoints += "]";
  struct Case {
    std::string args, file, key;
  };
  const std::vector<Case> cases = {
      {s1 + " --set rates.plant_hz=4294967296", "s1_stationary.yaml", "rates.plant_hz"},
      {s1 + " --set duration_s=1e300", "s1_stationary.yaml", "duration_s"},
      {s1 + " --set rates.plant_hz=100000 --set duration_s=20000", "s1_stationary.yaml",
       "duration_s"},
      {s1 + " --set '" + many + "'", "s1_stationary.yaml", "obstacles: 33 obstacles"},
      {s1 + " --set '" + waypoints + "'", "s1_stationary.yaml", "goal.waypoints_m: 17"},
      {fs::temp_directory_path().string(), fs::temp_directory_path().string(), "a directory"},
      {"/dev/zero", "/dev/zero", "not a regular file"},
      {fifo.string(), fifo.string(), "not a regular file"},
      {s1 + " --decimation -3", "--decimation", ""},
  };
  for (const Case& c : cases) {
    const Result r = blf::testing::run_command("timeout 20 " + kRunner + " " + c.args + " --out " +
                                               out.string());
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.file), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.key), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out / "metrics.json")) << c.args;
  }
  fs::remove(fifo);
}

}  // namespace
