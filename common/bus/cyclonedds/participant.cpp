// Cyclone DDS backend of the bus seam, on the C API (Debian ships no Cyclone C++ binding).
//
// QoS mapping and the typed endpoints: endpoints.hpp; the raw CDR endpoints (recording and
// replay): cdr_endpoints.hpp.
//
// Threading: Cyclone calls the listeners from its own threads (receive, timed-event); the
// EventHandler is documented as thread-safe and non-blocking. A reader is used by one thread.
// Status listeners: status.hpp; type-mismatch detection from the builtin topics: discovery.hpp.
#include "bus/cyclonedds/participant.hpp"

#include <dds/dds.h>

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

#include "bus/cyclonedds/bind_pin.hpp"
#include "bus/cyclonedds/cdr_endpoints.hpp"
#include "bus/cyclonedds/foreign.hpp"
#include "bus/cyclonedds/discovery.hpp"
#include "bus/cyclonedds/endpoints.hpp"
#include "bus/cyclonedds/status.hpp"
#include "cyclone_convert.hpp"

namespace blf::bus {
namespace {

using cyclonedds::CycCdrReader;
using cyclonedds::CycCdrWriter;
using cyclonedds::CycReader;
using cyclonedds::CycWriter;
using cyclonedds::QosPtr;

// The configuration text $CYCLONEDDS_URI names: a comma-separated list of files (file://PATH
// or PATH) and inline XML fragments, as Cyclone accepts it.
std::string config_text(const std::string& uri) {
  std::string text;
  std::istringstream items(uri);
  for (std::string item; std::getline(items, item, ',');) {
    const auto first = item.find_first_not_of(" \t\r\n");
    if (first == std::string::npos) continue;
    item.erase(0, first);
    if (item.rfind("file://", 0) != 0 && item[0] != '/') {
      text += item + ',';  // inline XML (a comma inside it was a list separator: restored)
      continue;
    }
    const std::string path = item.rfind("file://", 0) == 0 ? item.substr(7) : item;
    std::ifstream in(path);
    if (!in) throw BusError("cyclonedds: CYCLONEDDS_URI='" + uri + "': cannot read " + path);
    std::ostringstream s;
    s << in.rdbuf();
    text += s.str();
  }
  return text;
}

// Lower case, without whitespace and comments, for a tolerant textual check.
std::string squash(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 4, "<!--") == 0) {
      const auto e = s.find("-->", i);
      if (e == std::string::npos) break;
      i = e + 2;
    } else if (std::isspace(static_cast<unsigned char>(s[i])) == 0) {
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(s[i])));
    }
  }
  return out;
}

// Refuses to start unless $CYCLONEDDS_URI names a configuration that disables multicast (every
// AllowMulticast it sets is false, and there is one) and does not enable shared memory: without
// one, Cyclone uses every interface and multicast. (Cyclone exports no way to read back the
// configuration in effect, so this checks the text it is given.)
void check_config() {
  const char* env = std::getenv("CYCLONEDDS_URI");
  if (env == nullptr || *env == '\0') {
    throw BusError(
        "cyclonedds: CYCLONEDDS_URI is not set; set it to file://<abs path>/deploy/dds/"
        "cyclonedds_loopback.xml (without it Cyclone uses every interface and multicast)");
  }
  const std::string cfg = squash(config_text(env));
  const auto refuse = [&](const char* why) {
    throw BusError(std::string("cyclonedds: CYCLONEDDS_URI='") + env + "' " + why +
                   "; use deploy/dds/cyclonedds_loopback.xml");
  };
  const std::string am = "<allowmulticast>";
  std::size_t n = 0;
  for (auto i = cfg.find(am); i != std::string::npos; i = cfg.find(am, i + 1), ++n) {
    if (cfg.compare(i + am.size(), 22, "false</allowmulticast>") != 0) {
      refuse("allows multicast");
    }
  }
  if (n == 0) refuse("does not set <AllowMulticast>false</AllowMulticast>");
  // Receive sockets on the configured interface's address, not 0.0.0.0 (bind_pin.hpp).
  if (const std::string ip = cyclonedds::configured_ipv4(config_text(env)); !ip.empty())
    cyclonedds::pin_wildcard_binds(ip);
  // iceoryx blocks at start without a running iox-roudi: only when asked for, which the
  // launcher does after it has started one (BLF_SHARED_MEMORY=1; docs/dds.md).
  const bool shm_ok = shared_memory_requested();
  for (auto i = cfg.find("<sharedmemory>"); i != std::string::npos;
       i = cfg.find("<sharedmemory>", i + 1)) {
    if (!shm_ok && cfg.substr(i, cfg.find("</sharedmemory>", i) - i).find("<enable>true") !=
                       std::string::npos) {
      refuse("enables shared memory (iceoryx) without BLF_SHARED_MEMORY=1 and a running iox-roudi");
    }
  }
}

// The builtin plugins, by full path: Debian installs them outside libddsc's RUNPATH
// (BLF_CYCLONE_SECURITY_DIR, found by common/CMakeLists.txt). Property names as in Cyclone's
// dds_security_api_defs.h; the protection kinds come from the signed governance.
void add_security(dds_qos_t* q, const SecurityEnclave& e) {
  const std::string lib = BLF_CYCLONE_SECURITY_DIR;
  const auto plugin = [&](const char* what, const std::string& file, const std::string& fn) {
    const std::string k = std::string("dds.sec.") + what + ".library.";
    dds_qset_prop(q, (k + "path").c_str(), (lib + "/" + file).c_str());
    dds_qset_prop(q, (k + "init").c_str(), ("init_" + fn).c_str());
    dds_qset_prop(q, (k + "finalize").c_str(), ("finalize_" + fn).c_str());
  };
  plugin("auth", "libdds_security_auth.so", "authentication");
  plugin("access", "libdds_security_ac.so", "access_control");
  plugin("crypto", "libdds_security_crypto.so", "crypto");
  dds_qset_prop(q, "dds.sec.auth.identity_ca", ("file:" + e.identity_ca).c_str());
  dds_qset_prop(q, "dds.sec.auth.identity_certificate", ("file:" + e.certificate).c_str());
  dds_qset_prop(q, "dds.sec.auth.private_key", ("file:" + e.private_key).c_str());
  dds_qset_prop(q, "dds.sec.access.permissions_ca", ("file:" + e.permissions_ca).c_str());
  dds_qset_prop(q, "dds.sec.access.governance", ("file:" + e.governance).c_str());
  dds_qset_prop(q, "dds.sec.access.permissions", ("file:" + e.permissions).c_str());
}

class CycParticipant final : public Participant {
 public:
  CycParticipant(const ParticipantOptions& o, EventHandler on_event)
      : handler_(std::make_shared<const EventHandler>(std::move(on_event))), discovery_(handler_) {
    check_config();
    if (o.domain_id < 0 || o.domain_id > 232) {
      throw BusError("cyclonedds: domain id " + std::to_string(o.domain_id) + " out of 0..232");
    }
    const QosPtr q(dds_create_qos());
    if (!o.name.empty()) dds_qset_entity_name(q.get(), o.name.c_str());
    if (o.security) add_security(q.get(), *o.security);
    pp_ = dds_create_participant(static_cast<dds_domainid_t>(o.domain_id), q.get(), nullptr);
    if (pp_ < 0) {
      throw BusError(std::string("cyclonedds: cannot create participant (CYCLONEDDS_URI='") +
                     std::getenv("CYCLONEDDS_URI") + "'): " + dds_strretcode(pp_) +
                     (o.security ? " (with DDS-Security: the enclave " + o.security->dir +
                                       " was refused; Cyclone's reason is on stderr)"
                                 : std::string(" (Cyclone rejects an unknown element or "
                                               "interface; its reason is on stderr)")));
    }
    try {
      discovery_.start(pp_);
    } catch (...) {
      dds_delete(pp_);
      throw;
    }
  }
  CycParticipant(const CycParticipant&) = delete;
  CycParticipant& operator=(const CycParticipant&) = delete;
  // Deletes every entity still owned (endpoints destroyed later find theirs gone: harmless).
  ~CycParticipant() override {
    discovery_.stop();
    dds_delete(pp_);
  }

  Vendor vendor() const override { return Vendor::kCycloneDds; }

  std::unique_ptr<RawWriter> make_writer(TopicId topic, const QosProfile& qos,
                                         std::string_view name) override {
    switch (topic) {
#define BLF_CYC_WRITER(Type, Name) \
  case TopicId::k##Type:           \
    return endpoint<CycWriter<msg::Type, blf_msgs_##Type>, msg::Type>(name, Name, qos);
      BLF_FOR_EACH_TOPIC(BLF_CYC_WRITER)
#undef BLF_CYC_WRITER
    }
    throw BusError("cyclonedds: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

  std::unique_ptr<RawReader> make_reader(TopicId topic, const QosProfile& qos,
                                         std::string_view name, StepFilter filter) override {
    switch (topic) {
#define BLF_CYC_READER(Type, Name) \
  case TopicId::k##Type:           \
    return endpoint<CycReader<msg::Type, blf_msgs_##Type>, msg::Type>(name, Name, qos, filter);
      BLF_FOR_EACH_TOPIC(BLF_CYC_READER)
#undef BLF_CYC_READER
    }
    throw BusError("cyclonedds: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

  std::unique_ptr<RawCdrReader> make_cdr_reader(TopicId topic, const QosProfile& qos) override {
    switch (topic) {
#define BLF_CYC_CDR_READER(Type, Name) \
  case TopicId::k##Type:               \
    return endpoint<CycCdrReader<msg::Type, blf_msgs_##Type>, msg::Type>({}, Name, qos);
      BLF_FOR_EACH_TOPIC(BLF_CYC_CDR_READER)
#undef BLF_CYC_CDR_READER
    }
    throw BusError("cyclonedds: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

  std::unique_ptr<RawCdrWriter> make_cdr_writer(TopicId topic, const QosProfile& qos) override {
    switch (topic) {
#define BLF_CYC_CDR_WRITER(Type, Name) \
  case TopicId::k##Type:               \
    return endpoint<CycCdrWriter<msg::Type, blf_msgs_##Type>, msg::Type>({}, Name, qos);
      BLF_FOR_EACH_TOPIC(BLF_CYC_CDR_WRITER)
#undef BLF_CYC_CDR_WRITER
    }
    throw BusError("cyclonedds: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

  std::unique_ptr<RawCdrWriter> make_foreign_writer(ForeignType type, const std::string& name,
                                                    const QosProfile& qos) override {
    std::unique_ptr<RawCdrWriter> w;
    switch (type) {
      case ForeignType::kRos2Odometry:
        w = std::make_unique<cyclonedds::CycForeignWriter<nav_msgs_msg_dds__Odometry_>>(pp_, type, name, qos,
                                                                            handler_);
        break;
      case ForeignType::kRos2PoseStamped:
        w = std::make_unique<cyclonedds::CycForeignWriter<geometry_msgs_msg_dds__PoseStamped_>>(
            pp_, type, name, qos, handler_);
        break;
      case ForeignType::kRos2MarkerArray:
        w = std::make_unique<cyclonedds::CycForeignWriter<visualization_msgs_msg_dds__MarkerArray_>>(
            pp_, type, name, qos, handler_);
        break;
    }
    if (!w) throw BusError("cyclonedds: unknown foreign type");
    discovery_.local(name, foreign_type_name(type));
    return w;
  }
  std::unique_ptr<RawCdrReader> make_foreign_reader(ForeignType type, const std::string& name,
                                                    const QosProfile& qos) override {
    auto r = std::make_unique<cyclonedds::CycForeignReader>(pp_, type, name, qos, handler_);
    discovery_.local(name, foreign_type_name(type));
    return r;
  }
  std::vector<RemoteWriter> remote_writers() const override { return discovery_.remote_writers(); }

 private:
  // An endpoint of type T on `name` (empty: the topic's own name `own`), checked for type
  // mismatches against the endpoints discovered so far.
  template <class E, class T, class... Extra>
  std::unique_ptr<E> endpoint(std::string_view name, const char* own, const QosProfile& qos,
                              const Extra&... extra) {
    const std::string n = name.empty() ? std::string(own) : std::string(name);
    auto e = std::make_unique<E>(pp_, n, qos, handler_, extra...);
    discovery_.local(n, cyclone::descriptor(static_cast<const T*>(nullptr)).m_typename);
    return e;
  }

  EventHandlerPtr handler_;          // shared with every endpoint's listener argument
  cyclonedds::Discovery discovery_;  // outlives pp_'s builtin readers (stopped first)
  dds_entity_t pp_ = 0;
};

}  // namespace

std::unique_ptr<Participant> make_cyclonedds_participant(const ParticipantOptions& options,
                                                         EventHandler on_event) {
  return std::make_unique<CycParticipant>(options, std::move(on_event));
}

}  // namespace blf::bus
