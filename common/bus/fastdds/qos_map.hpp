#pragma once
// Fast DDS backend: QosProfile -> DataWriterQos / DataReaderQos, and the check that the loaded
// participant profile keeps traffic on loopback. Included by participant.cpp only.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "bus/bus.hpp"

namespace blf::bus::fastdds_impl {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;
using eprosima::fastrtps::Duration_t;

// Upper bound on instances per endpoint (keyed topics: vehicles x obstacles, vehicles x
// services). Fast DDS defaults to 10, which would reject the eleventh obstacle track.
inline constexpr int kMaxInstances = 256;
// Reliable writers: a sample lost on the wire is repaired on the next heartbeat. The 3 s default
// would stall a lockstep consumer for seconds; on loopback a 100 ms heartbeat costs nothing.
inline constexpr int kHeartbeatPeriodMs = 100;

inline Duration_t to_duration(std::chrono::nanoseconds ns) {
  if (ns.count() <= 0) return Duration_t(0, 0);
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(ns);
  return Duration_t(static_cast<std::int32_t>(s.count()),
                    static_cast<std::uint32_t>((ns - s).count()));
}

// True when this process runs in a network namespace made by `ip netns add` (listed in
// /run/netns), such as the two tests/netns creates: only lo and a veth to each other, no route
// off the machine. (PID 1's namespace is not always readable, even as root, so the host's
// namespace is recognised by not being listed.)
inline bool in_named_network_namespace() {
  struct stat self {};
  if (stat("/proc/self/ns/net", &self) != 0) return false;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/run/netns", ec)) {
    struct stat ns {};
    if (stat(e.path().c_str(), &ns) == 0 && ns.st_dev == self.st_dev && ns.st_ino == self.st_ino)
      return true;
  }
  return false;
}

// Why a whitelisted address other than loopback cannot leave the machine, or what is wrong: ""
// when this process runs in such a namespace, the address is one of its own interfaces', and
// the namespace has no default route (the isolated namespaces of tests/netns; a real host's
// addresses need a deliberate edit here, docs/multi_vehicle.md).
inline std::string off_loopback_problem(const std::string& address) {
  if (!in_named_network_namespace()) return "other addresses only inside an `ip netns` namespace";
  bool own = false;
  ifaddrs* all = nullptr;
  if (getifaddrs(&all) == 0) {
    for (const ifaddrs* i = all; i != nullptr; i = i->ifa_next) {
      if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
      char text[INET_ADDRSTRLEN] = {};
      const auto* in = reinterpret_cast<const sockaddr_in*>(i->ifa_addr);
      if (inet_ntop(AF_INET, &in->sin_addr, text, sizeof text) != nullptr && address == text)
        own = true;
    }
    freeifaddrs(all);
  }
  if (!own) return "not an address of this namespace's interfaces";
  std::ifstream routes("/proc/self/net/route");  // this namespace's IPv4 routes
  std::string line, iface, destination;
  std::getline(routes, line);  // the header
  while (std::getline(routes, line)) {
    std::istringstream fields(line);
    if (fields >> iface >> destination && destination == "00000000")
      return "this namespace has a default route (off the machine)";
  }
  return {};
}

// Refuses a default participant QoS that could put traffic off the machine; "" when pinned.
// A whitelist address other than loopback is accepted only as off_loopback_problem() allows.
inline std::string loopback_problem(const dds::DomainParticipantQos& q) {
  if (q.transport().use_builtin_transports)
    return "its default participant profile still uses the builtin transports (every interface "
           "plus multicast); it needs useBuiltinTransports=false and a UDPv4 transport with "
           "interfaceWhiteList 127.0.0.1";
  if (q.transport().user_transports.empty()) return "its default participant has no transport";
  for (const auto& t : q.transport().user_transports) {
    if (dynamic_cast<const rtps::SharedMemTransportDescriptor*>(t.get()) != nullptr) continue;
    const auto* udp = dynamic_cast<const rtps::UDPv4TransportDescriptor*>(t.get());
    if (udp == nullptr) return "it declares a transport other than UDPv4 or SHM";
    if (udp->interfaceWhiteList.empty()) return "a UDPv4 transport has no interfaceWhiteList";
    for (const auto& iface : udp->interfaceWhiteList) {
      if (iface == "127.0.0.1" || iface == "lo") continue;
      if (const std::string why = off_loopback_problem(iface); !why.empty())
        return "a UDPv4 transport whitelists '" + iface + "', not 127.0.0.1 (" + why + ")";
    }
  }
  return {};
}

// QoS shared by readers and writers (DataReaderQos and DataWriterQos have the same accessors).
template <class Q>
void map_common(const QosProfile& p, Q& q) {
  if (p.history_depth < 1) throw BusError("history_depth must be >= 1");
  q.reliability().kind =
      p.reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = p.history_depth;
  q.resource_limits().max_samples_per_instance = p.history_depth;
  q.resource_limits().max_instances = kMaxInstances;
  q.resource_limits().max_samples = kMaxInstances * p.history_depth;
  q.resource_limits().allocated_samples = std::min(p.history_depth, 100);
  q.durability().kind =
      p.transient_local ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  if (p.deadline) q.deadline().period = to_duration(*p.deadline);
  q.liveliness().kind = dds::AUTOMATIC_LIVELINESS_QOS;
  if (p.liveliness_lease) q.liveliness().lease_duration = to_duration(*p.liveliness_lease);
  if (!p.user_data.empty()) q.user_data().setValue({p.user_data.begin(), p.user_data.end()});
  // Same-host data sharing bypasses the transports the loopback profile pins (and leaves
  // segments in /dev/shm when a process is killed), so by default all traffic goes through the
  // profile's transports. With shared memory asked for (shared_memory_requested()), Fast DDS
  // decides per pair (automatic: bounded types, same host). Both endpoint kinds must agree.
  if (shared_memory_requested()) {
    q.data_sharing().automatic();
  } else {
    q.data_sharing().off();
  }
}

inline dds::DataWriterQos writer_qos(dds::Publisher& pub, const QosProfile& p) {
  dds::DataWriterQos q = pub.get_default_datawriter_qos();
  map_common(p, q);
  // Fast DDS recommends synchronous publication for low latency (the sample is sent in the
  // caller's thread, no queue, no context switch); fine for these small, bounded types.
  q.publish_mode().kind = dds::SYNCHRONOUS_PUBLISH_MODE;
  if (p.liveliness_lease)  // must be < lease; Fast DDS advises < 0.7 lease
    q.liveliness().announcement_period = to_duration(*p.liveliness_lease / 3);
  q.reliable_writer_qos().times.heartbeatPeriod = Duration_t(0, kHeartbeatPeriodMs * 1'000'000u);
  return q;
}

inline dds::DataReaderQos reader_qos(dds::Subscriber& sub, const QosProfile& p) {
  dds::DataReaderQos q = sub.get_default_datareader_qos();
  map_common(p, q);
  return q;
}

}  // namespace blf::bus::fastdds_impl
