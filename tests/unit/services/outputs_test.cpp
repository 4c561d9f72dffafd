// trajectory.csv (services/common/outputs.hpp): the rows a thread formats are printf's %.17g of
// the numbers handed in, in order, across chunk boundaries; a failed write is an error that names
// the file.
#include "common/outputs.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "scenario/scenario.hpp"

namespace blf {
namespace {

const std::string kS1 = std::string(BLF_SCENARIO_DIR) + "/s1_stationary.yaml";

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("blf_outputs_test_" + std::to_string(getpid()) + "_" + name);
}

// Fills a record whose every number depends on the row k, some of them awkward to print.
struct Row {
  QuadState x;
  BlfTerms terms;
  AttitudeSetpoint sp;
  StepRecord r;

  Row(long k, std::size_t obstacles) {
    const double a = static_cast<double>(k);
    x.position_m = Vec3(0.1 * a, -0.0, 1e-300 * a);
    x.velocity_m_s = Vec3(1.0 / 3.0 + a, -2.5e17, std::numeric_limits<double>::denorm_min());
    x.euler_rad = Vec3(std::sin(a), std::cos(a), -std::sin(a));
    x.body_rate_rad_s = Vec3(a * 1e-7, 123456789.123456789, -a);
    terms.e1 = Vec3(a, a + 0.5, a - 0.25);
    terms.distance_ratio.assign(obstacles, 0.1 * a);
    sp.thrust_N = 19.62 + a;
    sp.euler_rad = Vec3(-0.3, 0.7 * a, 0.0);
    r.t_s = 0.001 * a;
    r.state = &x;
    r.rotor_speed_rad_s = Vec4(700.0 + a, 1e5, 0.0, 2.0 / 7.0);
    r.obstacle_position_m.assign(obstacles, Vec3(a, 2.0 * a, -a));
    r.position_terms = &terms;
    r.fq_hat = -a / 9.0;
    r.setpoint = &sp;
  }

  // The row as the stream with precision(17) printed it.
  std::string expected() const {
    std::string s = g17(r.t_s);
    auto add = [&](double v) {
      s += ',';
      s += g17(v);
    };
    auto add3 = [&](const Vec3& v) {
      for (int i = 0; i < 3; ++i) add(v[i]);
    };
    add3(x.position_m);
    add3(x.velocity_m_s);
    add3(x.euler_rad);
    add3(x.body_rate_rad_s);
    for (int i = 0; i < 4; ++i) add(r.rotor_speed_rad_s[i]);
    for (const Vec3& p : r.obstacle_position_m) add3(p);
    add3(terms.e1);
    add(r.fq_hat);
    add(sp.thrust_N);
    add(sp.euler_rad[0]);
    add(sp.euler_rad[1]);
    for (double g : terms.distance_ratio) add(g);
    return s;
  }
};

TEST(TrajectoryCsv, RowsAreTheNumbersAtSeventeenDigitsInOrderAcrossChunks) {
  const Scenario s = load_scenario(kS1);
  const std::filesystem::path file = temp_file("rows.csv");
  constexpr long kRows = 1700;  // several of the writer's chunks, the last one partial
  std::vector<std::string> want;
  {
    TrajectoryCsv csv(file, s, true);
    for (long k = 0; k < kRows; ++k) {
      const Row row(k, s.obstacles.size());
      csv.write(row.r);
      want.push_back(row.expected());
    }
    csv.close();
  }
  std::ifstream in(file);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line.rfind("t_s,px_m,py_m,pz_m,", 0), 0u);
  EXPECT_NE(line.find(",gamma4"), std::string::npos);
  for (long k = 0; k < kRows; ++k) {
    ASSERT_TRUE(std::getline(in, line)) << "row " << k << " missing";
    ASSERT_EQ(line, want[static_cast<std::size_t>(k)]) << "row " << k;
  }
  EXPECT_FALSE(std::getline(in, line)) << "a row too many: " << line;
  std::filesystem::remove(file);
}

TEST(TrajectoryCsv, AFullDiskIsAnErrorNamingTheFile) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const Scenario s = load_scenario(kS1);
  TrajectoryCsv csv("/dev/full", s, true);
  const Row row(1, s.obstacles.size());
  try {
    for (int k = 0; k < 100000; ++k) csv.write(row.r);  // fails once a chunk has been written
    csv.close();
    FAIL() << "no error on a full disk";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot write /dev/full"), std::string::npos) << e.what();
  }
}

TEST(TrajectoryCsv, AnUnwritableFileIsAnErrorAtOnce) {
  const Scenario s = load_scenario(kS1);
  EXPECT_THROW(TrajectoryCsv("/no/such/folder/trajectory.csv", s, true), std::runtime_error);
}

}  // namespace
}  // namespace blf
