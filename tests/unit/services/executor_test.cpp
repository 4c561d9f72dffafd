// The distributed executors with the test as the node's peers (as ros2_control's mock hardware):
// the mixer node runs under run_node() in a thread on real DDS (loopback, domain 43), the test
// plays attitude_control (writes ThrustTorque) and plant_sim (reads RotorCommand, ends the run).
// Run through ctest (tests/CMakeLists.txt sets the loopback configurations in the environment).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "common/executor.hpp"
#include "nodes/mixer_node.hpp"
#include "sim/stages.hpp"

namespace blf::svc {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
constexpr int kDomain = 43;
const std::string kS1 = std::string(BLF_SCENARIO_DIR) + "/s1_stationary.yaml";

struct Peers {
  explicit Peers(bus::TimingMode mode)
      : p(bus::make_participant(bus::Vendor::kCycloneDds, {kDomain, "executor_test", {}},
                                [](const bus::Event&) {})),
        tt(*p, bus::qos_for(bus::TopicId::kThrustTorque, mode, {})),
        cmd(*p, bus::qos_for(bus::TopicId::kRotorCommand, mode, {})),
        status(*p, bus::qos_for(bus::TopicId::kServiceStatus, mode, {})) {}
  bool wait_matched() {
    for (int i = 0; i < 1000 && (tt.matched_readers() < 1 || cmd.matched_writers() < 1); ++i)
      std::this_thread::sleep_for(10ms);
    return tt.matched_readers() >= 1 && cmd.matched_writers() >= 1;
  }
  bool take(msg::RotorCommand& m, std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      if (cmd.take(m)) return true;
      cmd.wait(10ms);
    }
    return false;
  }
  // The plant of this flight (same scenario digest) has finished: the node's run ends.
  void plant_finished() {
    std::ifstream f(kS1, std::ios::binary);
    const std::string text{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
    msg::ServiceStatus st{};
    st.service = Topology::standard().node("plant_sim")->id;
    st.state = static_cast<std::uint8_t>(ServiceState::kFinished);
    st.scenario_digest = scenario_digest(text, {"duration_s=0.01"});
    status.write(st);
  }
  std::unique_ptr<bus::Participant> p;
  bus::Writer<msg::ThrustTorque> tt;
  bus::Reader<msg::RotorCommand> cmd;
  bus::Writer<msg::ServiceStatus> status;
};

int run_mixer(nodes::MixerNode& node, const fs::path& out, const char* mode) {
  std::vector<std::string> args = {"mixer",
                                   "--scenario",
                                   kS1,
                                   "--set",
                                   "duration_s=0.01",
                                   "--vendor",
                                   "fastdds",
                                   "--domain",
                                   std::to_string(kDomain),
                                   "--out",
                                   out.string(),
                                   "--mode",
                                   mode,
                                   "--expect",
                                   "plant_sim,attitude_control,mixer",
                                   "--input-timeout",
                                   "10"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return run_node("mixer", node, static_cast<int>(argv.size()), argv.data());
}

msg::ThrustTorque thrust_at(std::uint64_t k) {
  msg::ThrustTorque m{};
  m.stamp = {k, static_cast<double>(k) * 1e-3, 0, k};
  m.thrust_N = 19.62 + 0.1 * static_cast<double>(k);
  return m;
}

TEST(LockstepExecutor, RunsTheNodeOnceAStepOnTheSampleOfThatStep) {
  const fs::path out = fs::temp_directory_path() / "blf_executor_lockstep";
  fs::remove_all(out);
  Peers peers(bus::TimingMode::kLockstep);
  nodes::MixerNode node;
  int rc = -1;
  std::thread t([&] { rc = run_mixer(node, out, "lockstep"); });
  ASSERT_TRUE(peers.wait_matched());
  const Scenario s = load_scenario(kS1, {"duration_s=0.01"});
  MixerStage reference(s);
  for (std::uint64_t k = 0; k < 10; ++k) {
    peers.tt.write(thrust_at(k));
    msg::RotorCommand c;
    ASSERT_TRUE(peers.take(c, 5000ms)) << "step " << k;
    EXPECT_EQ(c.stamp.sim_step, k);
    const msg::ThrustTorque in = thrust_at(k);
    const Wrench w{in.thrust_N, Vec3::Zero()};
    const MixerOutput want =
        reference.update(static_cast<double>(k) / 1000.0, &w, in.stamp.sim_time_s);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(c.rotor_speed_rad_s[i], want.rotor_speed_rad_s[i]);
  }
  peers.plant_finished();  // the node lingers until the plant has finished
  t.join();
  EXPECT_EQ(rc, 0);
  std::ifstream f(out / "mixer.json");
  const nlohmann::json stats = nlohmann::json::parse(f);
  EXPECT_EQ(stats["commands"], 10);
  EXPECT_EQ(stats["mode"], "lockstep");
  fs::remove_all(out);
}

TEST(RealTimeExecutor, TheWatchdogRunsTheFailsafeWhenTheInputStops) {
  const fs::path out = fs::temp_directory_path() / "blf_executor_realtime";
  fs::remove_all(out);
  Peers peers(bus::TimingMode::kRealTime);
  nodes::MixerNode node;
  int rc = -1;
  std::thread t([&] { rc = run_mixer(node, out, "realtime"); });
  ASSERT_TRUE(peers.wait_matched());
  std::this_thread::sleep_for(200ms);  // ready
  peers.tt.write(thrust_at(0));
  msg::RotorCommand c;
  ASSERT_TRUE(peers.take(c, 2000ms));
  EXPECT_EQ(c.stamp.sim_step, 0u);
  // No more input: the watchdog keeps commanding, and the stale input becomes hover thrust.
  int more = 0;
  const auto until = std::chrono::steady_clock::now() + 600ms;
  while (std::chrono::steady_clock::now() < until) {
    if (peers.take(c, 50ms)) ++more;
  }
  EXPECT_GE(more, 3);
  EXPECT_EQ(node.failsafe_state(), FailsafeState::kMixerHover);
  peers.plant_finished();
  t.join();
  EXPECT_EQ(rc, 0);
  fs::remove_all(out);
}

}  // namespace
}  // namespace blf::svc
