// The service skeleton's command line: bad input is exit code 2 with the reason, before any DDS
// participant exists.
#include "common/service.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace blf::svc {
namespace {

const std::string kS1 = std::string(BLF_SCENARIO_DIR) + "/s1_stationary.yaml";

int exit_code_of(const std::string& name, std::vector<std::string> args) {
  args.insert(args.begin(), name);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  Service s(name, static_cast<int>(argv.size()), argv.data());
  EXPECT_FALSE(s.ok());
  return s.exit_code();
}

TEST(Service, BadInputIsExitTwoBeforeAnyParticipant) {
  EXPECT_EQ(exit_code_of("mixer", {"--scenario", kS1, "--vendor", "opendds"}), 2);
  EXPECT_EQ(exit_code_of("mixer", {"--scenario", kS1, "--mode", "fast"}), 2);
  EXPECT_EQ(exit_code_of("mixer", {"--scenario", kS1, "--expect", "plant_sim,rotor_ctl"}), 2);
  EXPECT_EQ(exit_code_of("mixer", {"--scenario", kS1, "--set", "duration_s=-1"}), 2);
  EXPECT_EQ(exit_code_of("mixer", {"--scenario", "/no/such.yaml"}), 2);
  EXPECT_EQ(exit_code_of("mixer", {}), 2);                                 // --scenario required
  EXPECT_EQ(exit_code_of("rotor_ctl", {"--scenario", kS1}), 2);            // not in the manifest
  EXPECT_EQ(exit_code_of("mixer", {"--scenario", kS1, "--validate"}), 0);  // valid, not run
}

}  // namespace
}  // namespace blf::svc
