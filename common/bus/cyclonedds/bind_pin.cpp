// bind(2) interposed for the Cyclone DDS backend (bind_pin.hpp). The executable's definition of
// `bind` comes before libc's in the dynamic symbol lookup, so libddsc's calls land here. Until
// pin_wildcard_binds() is called this is the plain system call.
#include "bus/cyclonedds/bind_pin.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <regex>

#include "bus/bus.hpp"

namespace {
std::atomic<std::uint32_t> g_pinned{0};  // network byte order; 0: not pinned
}  // namespace

extern "C" int bind(int fd, const struct sockaddr* addr, socklen_t len) {
  const std::uint32_t pin = g_pinned.load(std::memory_order_relaxed);
  if (pin != 0 && addr != nullptr && addr->sa_family == AF_INET && len >= sizeof(sockaddr_in)) {
    sockaddr_in a;
    std::memcpy(&a, addr, sizeof a);
    if (a.sin_addr.s_addr == htonl(INADDR_ANY)) {
      a.sin_addr.s_addr = pin;
      return static_cast<int>(syscall(SYS_bind, fd, &a, sizeof a));
    }
  }
  return static_cast<int>(syscall(SYS_bind, fd, addr, len));
}

namespace blf::bus::cyclonedds {

void pin_wildcard_binds(const std::string& ipv4) {
  in_addr a{};
  if (inet_pton(AF_INET, ipv4.c_str(), &a) != 1 || a.s_addr == htonl(INADDR_ANY))
    throw BusError("cyclonedds: cannot pin binds to '" + ipv4 + "': not an IPv4 address");
  g_pinned.store(a.s_addr, std::memory_order_relaxed);
}

std::string configured_ipv4(const std::string& config_text) {
  static const std::regex comment(R"(<!--[\s\S]*?-->)");
  const std::string text = std::regex_replace(config_text, comment, "");
  std::smatch m;
  static const std::regex iface(R"(<NetworkInterface\b[^>]*>)", std::regex::icase);
  if (!std::regex_search(text, m, iface)) return {};
  const std::string tag = m.str();
  static const std::regex address(R"re(\baddress\s*=\s*"([^"]+)")re", std::regex::icase);
  static const std::regex name(R"re(\bname\s*=\s*"([^"]+)")re", std::regex::icase);
  if (std::regex_search(tag, m, address)) return m.str(1);
  if (!std::regex_search(tag, m, name)) return {};
  const std::string wanted = m.str(1);
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) throw BusError("cyclonedds: getifaddrs failed");
  const std::unique_ptr<ifaddrs, decltype(&freeifaddrs)> hold(list, freeifaddrs);
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET || wanted != i->ifa_name)
      continue;
    char buf[INET_ADDRSTRLEN] = {};
    sockaddr_in a;
    std::memcpy(&a, i->ifa_addr, sizeof a);
    if (inet_ntop(AF_INET, &a.sin_addr, buf, sizeof buf) != nullptr) return buf;
  }
  throw BusError("cyclonedds: the configured interface '" + wanted + "' has no IPv4 address");
}

}  // namespace blf::bus::cyclonedds
