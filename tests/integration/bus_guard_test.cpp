// The Fast DDS guard (docs/dds.md, "The guard"): a Fast DDS participant must refuse to start unless the
// loopback profile took effect. The participant factory is a process singleton that loads its
// XML once, so each case runs bus_guard_probe in a fresh process (posix_spawn) with its own
// environment, and checks the exit code and the message. Part of bus_tests.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

extern char** environ;

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct ProbeResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Runs the probe (fork+exec via posix_spawn) with this environment, FASTRTPS_DEFAULT_PROFILES_FILE
// replaced by `profiles`, or removed if nullopt.
ProbeResult run_probe(std::optional<std::string> profiles, bool isolate) {
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e)
    if (std::string_view(*e).rfind("FASTRTPS_DEFAULT_PROFILES_FILE=", 0) != 0) env.emplace_back(*e);
  if (profiles) env.push_back("FASTRTPS_DEFAULT_PROFILES_FILE=" + *profiles);
  std::vector<char*> envp;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string bin = BLF_GUARD_PROBE_BIN, flag = "--isolate";
  char* argv[] = {bin.data(), isolate ? flag.data() : nullptr, nullptr};

  ProbeResult res;
  int fds[2];
  if (pipe(fds) != 0) return res;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, bin.c_str(), &fa, nullptr, argv, envp.data());
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    return res;
  }
  const auto end = Clock::now() + 20s;
  char buf[4096];
  for (pollfd pfd{fds[0], POLLIN, 0};;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
    if (left.count() <= 0) {
      kill(pid, SIGKILL);  // our own child, by PID
      res.output += "\n[probe timed out]";
      break;
    }
    if (poll(&pfd, 1, static_cast<int>(left.count())) <= 0) continue;
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n <= 0) break;
    res.output.append(buf, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  res.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return res;
}

// Runs the isolated probe on a profile file with `xml` as its content.
ProbeResult run_probe_on(const std::string& xml) {
  const std::string path = ::testing::TempDir() + "blf_guard_" + std::to_string(getpid()) + ".xml";
  std::ofstream(path) << xml;
  auto r = run_probe(path, true);
  std::remove(path.c_str());
  return r;
}

void expect_refused(const ProbeResult& r, const char* why) {
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("BusError: Fast DDS"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(why), std::string::npos) << r.output;
}

// The positive control: the same probe starts with the shipped profile (so the refusals below
// are the guard's doing). Not isolated: it needs lo, and the profile pins it there.
TEST(FastDdsGuard, StartsWithTheLoopbackProfile) {
  const auto r = run_probe(BLF_FASTDDS_PROFILE, false);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("started"), std::string::npos) << r.output;
}

// The refusals run isolated (empty network namespace): a broken guard could send nothing.
TEST(FastDdsGuard, RefusesWhenTheVariableIsUnset) {
  expect_refused(run_probe(std::nullopt, true), "FASTRTPS_DEFAULT_PROFILES_FILE is not set");
}

TEST(FastDdsGuard, RefusesWhenTheFileIsMissing) {
  expect_refused(run_probe("/nonexistent/fastdds_loopback.xml", true),
                 "FASTRTPS_DEFAULT_PROFILES_FILE='/nonexistent/fastdds_loopback.xml' does not "
                 "name an existing file");
}

// A default participant profile with every locator pinned to 127.0.0.1 (a second line of
// defence beside the isolation): the builtin transports, or one UDPv4 transport with `udp`.
std::string profile(bool builtin, const std::string& udp = "") {
  const std::string lo = "<locator><udpv4><address>127.0.0.1</address></udpv4></locator>";
  std::string x =
      "<?xml version=\"1.0\"?>\n<dds xmlns=\"http://www.eprosima.com/XMLSchemas/"
      "fastRTPS_Profiles\"><profiles>";
  if (!builtin)
    x += "<transport_descriptors><transport_descriptor><transport_id>t</transport_id><type>UDPv4"
         "</type>" +
         udp + "</transport_descriptor></transport_descriptors>";
  x += "<participant profile_name=\"p\" is_default_profile=\"true\"><rtps>";
  x += builtin ? "<useBuiltinTransports>true</useBuiltinTransports>"
               : "<useBuiltinTransports>false</useBuiltinTransports>"
                 "<userTransports><transport_id>t</transport_id></userTransports>";
  x += "<builtin><metatrafficUnicastLocatorList>" + lo + "</metatrafficUnicastLocatorList>" +
       "<initialPeersList>" + lo + "</initialPeersList></builtin><defaultUnicastLocatorList>" + lo +
       "</defaultUnicastLocatorList></rtps></participant></profiles></dds>\n";
  return x;
}

struct GuardCase {
  const char* name;
  std::string xml;
  const char* why;  // expected in the refusal
};
void PrintTo(const GuardCase& c, std::ostream* os) {
  *os << c.name;
}

class FastDdsGuardProfile : public ::testing::TestWithParam<GuardCase> {};

TEST_P(FastDdsGuardProfile, IsRefused) {
  expect_refused(run_probe_on(GetParam().xml), GetParam().why);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, FastDdsGuardProfile,
    ::testing::Values(
        // Parses, but leaves the builtin transports on.
        GuardCase{"BuiltinTransports", profile(true), "still uses the builtin transports"},
        // Misspelled, unparsable: Fast DDS only logs an error and keeps its defaults.
        GuardCase{"Unparsable", "<dds><profiles><participant is_default_profile=\"true\"",
                  "still uses the builtin transports"},
        // Builtin transports off, but the UDP transport is on every interface.
        GuardCase{"NoWhitelist", profile(false), "has no interfaceWhiteList"},
        GuardCase{"OtherWhitelist",
                  profile(false,
                          "<interfaceWhiteList><address>192.0.2.2</address>"
                          "</interfaceWhiteList>"),
                  "whitelists '192.0.2.2'"}),
    [](const auto& i) { return std::string(i.param.name); });

}  // namespace
