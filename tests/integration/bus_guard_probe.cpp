// Child process of the Fast DDS guard tests (bus_test.cpp). The Fast DDS participant factory is
// a process singleton that loads its XML profiles once, so every guard case needs a fresh
// process with its own environment. The probe creates one Fast DDS participant on domain 42 and
// reports the outcome:
//   exit 0  the participant started ("started" on stdout)
//   exit 3  BusError; its message on stderr
//   exit 4  any other exception
//   exit 5  --isolate was asked for but no network namespace could be made
// --isolate first moves the probe into a new, empty network namespace (not even lo is up), so
// that a broken guard could not send a single packet anywhere, let alone off the machine.
#include <sched.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string_view>

#include "bus/bus.hpp"

int main(int argc, char** argv) {
  const bool isolate = argc > 1 && std::string_view(argv[1]) == "--isolate";
  // As root CLONE_NEWNET alone suffices; otherwise a user namespace grants the capability.
  if (isolate && unshare(CLONE_NEWNET) != 0 && unshare(CLONE_NEWUSER | CLONE_NEWNET) != 0) {
    std::fprintf(stderr, "cannot isolate: %s\n", std::strerror(errno));
    return 5;
  }
  try {
    auto p = blf::bus::make_participant(blf::bus::Vendor::kFastDds, {42, "bus_guard_probe", {}},
                                        [](const blf::bus::Event&) {});
    std::printf("started\n");
    return 0;
  } catch (const blf::bus::BusError& e) {
    std::fprintf(stderr, "BusError: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 4;
  }
}
