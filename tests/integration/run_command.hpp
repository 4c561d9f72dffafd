#pragma once
// Runs a shell command line as a user would, for the integration tests of the executables.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace blf::testing {

struct Result {
  int exit_code;       // -1 if it did not exit normally
  std::string output;  // stdout and stderr
};

inline Result run_command(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p != nullptr && std::fgets(buf.data(), buf.size(), p) != nullptr) out += buf.data();
  const int status = p != nullptr ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace blf::testing
