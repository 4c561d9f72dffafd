#include "bus/bus.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "bus/cyclonedds/participant.hpp"
#include "bus/fastdds/participant.hpp"

namespace blf::bus {

std::optional<Vendor> parse_vendor(std::string_view name) {
  if (name == "fastdds") return Vendor::kFastDds;
  if (name == "cyclonedds") return Vendor::kCycloneDds;
  return std::nullopt;
}

const char* vendor_name(Vendor v) {
  return v == Vendor::kFastDds ? "fastdds" : "cyclonedds";
}

const char* foreign_type_name(ForeignType t) {
  switch (t) {
    case ForeignType::kRos2Odometry:
      return "nav_msgs::msg::dds_::Odometry_";
    case ForeignType::kRos2PoseStamped:
      return "geometry_msgs::msg::dds_::PoseStamped_";
    case ForeignType::kRos2MarkerArray:
      return "visualization_msgs::msg::dds_::MarkerArray_";
  }
  return "unknown";
}

Vendor default_vendor() {
  const char* env = std::getenv("BLF_DDS_VENDOR");
  if (env == nullptr || *env == '\0') return Vendor::kFastDds;
  if (auto v = parse_vendor(env)) return *v;
  throw BusError(std::string("BLF_DDS_VENDOR='") + env + "' is not fastdds or cyclonedds");
}

std::string guid_text(const std::uint8_t (&bytes)[16]) {
  static const char* kHex = "0123456789abcdef";
  std::string out;
  for (int i = 0; i < 16; ++i) {
    if (i == 12) out += '.';
    out += kHex[bytes[i] >> 4];
    out += kHex[bytes[i] & 0xf];
  }
  return out;
}

const char* event_name(EventKind k) {
  switch (k) {
    case EventKind::kDeadlineMissed:
      return "requested_deadline_missed";
    case EventKind::kOfferedDeadlineMissed:
      return "offered_deadline_missed";
    case EventKind::kIncompatibleQos:
      return "incompatible_qos";
    case EventKind::kLivelinessChanged:
      return "liveliness_changed";
    case EventKind::kLivelinessLost:
      return "liveliness_lost";
    case EventKind::kSampleLost:
      return "sample_lost";
    case EventKind::kSampleRejected:
      return "sample_rejected";
    case EventKind::kMatched:
      return "matched";
    case EventKind::kTypeMismatch:
      return "type_mismatch";
    case EventKind::kSecurityRefused:
      return "security_refused";
  }
  return "unknown";
}

bool shared_memory_requested() {
  const char* v = std::getenv("BLF_SHARED_MEMORY");
  return v != nullptr && std::string_view(v) == "1";
}

SecurityEnclave load_enclave(const std::string& dir) {
  std::error_code ec;
  const std::filesystem::path d = std::filesystem::absolute(dir, ec);
  if (ec || !std::filesystem::is_directory(d, ec))
    throw BusError("security: enclave '" + dir + "' is not a folder (make one with " +
                   "deploy/keystore.sh)");
  const auto file = [&](const char* name) {
    const std::string f = (d / name).string();
    if (!std::filesystem::is_regular_file(f, ec) || !std::ifstream(f))
      throw BusError("security: enclave '" + dir + "' has no readable " + name);
    return f;
  };
  return {d.string(),
          file("identity_ca.cert.pem"),
          file("cert.pem"),
          file("key.pem"),
          file("permissions_ca.cert.pem"),
          file("governance.p7s"),
          file("permissions.p7s")};
}

std::unique_ptr<Participant> make_participant(Vendor vendor, const ParticipantOptions& options,
                                              EventHandler on_event) {
  ParticipantOptions o = options;
  if (const char* env = std::getenv(kEnclaveVar); !o.security && env != nullptr && *env != '\0')
    o.security = load_enclave(env);
  if (vendor == Vendor::kFastDds) return make_fastdds_participant(o, std::move(on_event));
  return make_cyclonedds_participant(o, std::move(on_event));
}

}  // namespace blf::bus
