#pragma once
// Cyclone DDS 0.10 binds most of its receive sockets to the wildcard address (0.0.0.0), whatever
// interface its configuration selects, and has no option to bind them to it (docs/dds.md,
// "Sockets"). A socket bound to 0.0.0.0 is reachable from every interface of the host. This
// process's bind(2) is interposed (bind_pin.cpp): once pinned, an IPv4 wildcard bind is rewritten
// to the address of the configured interface. Fast DDS binds to its whitelist already; the rest
// of the project binds nothing.
#include <string>

namespace blf::bus::cyclonedds {

// Rewrites every later IPv4 wildcard bind of this process to `ipv4` (dotted quad).
// Throws BusError if it is not an IPv4 address.
void pin_wildcard_binds(const std::string& ipv4);

// The IPv4 address of the NetworkInterface that a Cyclone configuration text selects (by
// address= or by name=, looked up with getifaddrs); empty if it names none. Throws BusError if
// the named interface has no IPv4 address.
std::string configured_ipv4(const std::string& config_text);

}  // namespace blf::bus::cyclonedds
