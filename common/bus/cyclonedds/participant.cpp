// Cyclone DDS backend of the bus seam, on the C API (Debian ships no Cyclone C++ binding).
//
// One typed writer/reader class per topic, over the plain struct blf::msg::T and the idlc C
// struct blf_msgs_T. All topic types are fixed-size, so samples live on the stack and
// dds_write/dds_take copy straight from/into them.
//
// Threading: Cyclone calls the listeners from its own threads (receive, timed-event); the
// EventHandler is documented as thread-safe and non-blocking. A reader is used by one thread.
// Status listeners: status.hpp; type-mismatch detection from the builtin topics: discovery.hpp.
#include "bus/cyclonedds/participant.hpp"

#include <dds/dds.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

#include "bus/cyclonedds/discovery.hpp"
#include "bus/cyclonedds/status.hpp"
#include "cyclone_convert.hpp"

namespace blf::bus {
namespace {

using cyclonedds::ListenerCtx;
using Clock = std::chrono::steady_clock;

[[noreturn]] void fail(const std::string& what, const char* topic, dds_return_t rc) {
  throw BusError(std::string("cyclonedds: ") + what + " '" + topic + "': " + dds_strretcode(rc));
}

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

// QosProfile -> Cyclone QoS. Writers and readers get the same policies, so a pair built from
// the same profile always matches (and matches a Fast DDS endpoint built from it too).
QosPtr make_qos(const QosProfile& p, bool writer) {
  QosPtr q(dds_create_qos());
  const int depth = std::max(1, p.history_depth);
  if (p.reliable) {
    // A reliable writer blocks at most this long when its unacknowledged data exceeds Cyclone's
    // writer-history watermark, then dds_write fails (thrown as BusError).
    dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  } else {
    dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  }
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, depth);
  if (p.transient_local) {
    dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
    // Without this Cyclone keeps 1 sample per instance for late joiners (NOTES §3; checked: a
    // depth-5 late joiner got 1 sample without it, the last 5 with it). Keep the history depth.
    if (writer) {
      dds_qset_durability_service(q.get(), 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED,
                                  DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
    }
  } else {
    dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  }
  if (p.deadline) dds_qset_deadline(q.get(), p.deadline->count());
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC,
                      p.liveliness_lease ? p.liveliness_lease->count() : DDS_INFINITY);
  // 0.10 already writes XCDR1 for final types; pinned so that a change of default cannot
  // silently break Fast DDS 2.9 interop (a Cyclone XCDR2 writer does not match it).
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q.get(), 1, &xcdr1);
  // Deleting a writer unregisters its instances but does not dispose them: dispose does not
  // carry across vendors (NOTES §3), and no service uses it.
  if (writer) dds_qset_writer_data_lifecycle(q.get(), false);
  return q;
}

// Topic entity owned by one endpoint (Cyclone allows several per name and participant).
dds_entity_t make_topic(dds_entity_t pp, const dds_topic_descriptor_t& desc, const char* name) {
  const dds_entity_t t = dds_create_topic(pp, &desc, name, nullptr, nullptr);
  if (t < 0) fail("cannot create topic", name, t);
  return t;
}

template <class T, class V>
class CycWriter final : public RawWriter {
 public:
  CycWriter(dds_entity_t pp, const std::string& name, const QosProfile& p, const EventHandlerPtr& h)
      : ctx_{name, h} {
    topic_ = make_topic(pp, cyclone::descriptor(static_cast<const T*>(nullptr)), name.c_str());
    const QosPtr q = make_qos(p, true);
    const ListenerPtr l = cyclonedds::make_writer_listener(&ctx_);
    writer_ = dds_create_writer(pp, topic_, q.get(), l.get());
    if (writer_ < 0) {
      dds_delete(topic_);
      fail("cannot create writer", name.c_str(), writer_);
    }
  }
  CycWriter(const CycWriter&) = delete;
  CycWriter& operator=(const CycWriter&) = delete;
  // Errors are ignored: the participant may already have deleted these (it owns them too).
  ~CycWriter() override {
    dds_delete(writer_);
    dds_delete(topic_);
  }

  void write(const void* msg) override {
    V v{};
    cyclone::to_vendor(*static_cast<const T*>(msg), v);
    const dds_return_t rc = dds_write(writer_, &v);
    if (rc != DDS_RETCODE_OK) fail("write failed on", ctx_.topic.c_str(), rc);
  }

  int matched_readers() const override {
    dds_publication_matched_status_t st{};
    if (dds_get_publication_matched_status(writer_, &st) != DDS_RETCODE_OK) return 0;
    return static_cast<int>(st.current_count);
  }

 private:
  ListenerCtx ctx_;  // listener argument: outlives writer_ (deleted first)
  dds_entity_t topic_ = 0;
  dds_entity_t writer_ = 0;
};

template <class T, class V>
class CycReader final : public RawReader {
 public:
  CycReader(dds_entity_t pp, const std::string& name, const QosProfile& p, const EventHandlerPtr& h)
      : ctx_{name, h} {
    topic_ = make_topic(pp, cyclone::descriptor(static_cast<const T*>(nullptr)), name.c_str());
    const QosPtr q = make_qos(p, false);
    const ListenerPtr l = cyclonedds::make_reader_listener(&ctx_);
    reader_ = dds_create_reader(pp, topic_, q.get(), l.get());
    if (reader_ < 0) {
      const dds_return_t rc = reader_;
      dds_delete(topic_);
      fail("cannot create reader", name.c_str(), rc);
    }
    // wait(): a waitset on a read condition over unread samples. Samples taken are removed,
    // so every sample in the cache is unread and one already waiting triggers it at once.
    const dds_entity_t cond = dds_create_readcondition(
        reader_, DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ANY_INSTANCE_STATE);
    waitset_ = cond < 0 ? cond : dds_create_waitset(pp);
    const dds_return_t rc = waitset_ < 0 ? waitset_ : dds_waitset_attach(waitset_, cond, 0);
    if (rc < 0) {
      dds_delete(waitset_);
      dds_delete(reader_);  // deletes the read condition too
      dds_delete(topic_);
      fail("cannot create waitset for", name.c_str(), rc);
    }
  }
  CycReader(const CycReader&) = delete;
  CycReader& operator=(const CycReader&) = delete;
  ~CycReader() override {
    dds_delete(waitset_);
    dds_delete(reader_);
    dds_delete(topic_);
  }

  bool take(void* msg) override {
    if (!pending_ && !take_valid()) return false;
    pending_ = false;
    cyclone::from_vendor(sample_, *static_cast<T*>(msg));
    return true;
  }

  // A sample found here is kept in sample_ for the next take(), so that "available" means a
  // valid sample (dispose/unregister notifications are dropped) and nothing is read twice.
  bool wait(std::chrono::nanoseconds timeout) override {
    if (pending_) return true;
    const auto start = Clock::now();
    const auto end =
        timeout > Clock::time_point::max() - start ? Clock::time_point::max() : start + timeout;
    for (;;) {
      if (take_valid()) return pending_ = true;
      const auto left = end - Clock::now();
      if (left <= Clock::duration::zero()) return false;
      const dds_duration_t t =
          end == Clock::time_point::max()
              ? DDS_INFINITY
              : std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
      const dds_return_t rc = dds_waitset_wait(waitset_, nullptr, 0, t);
      if (rc < 0) fail("waitset failed on", ctx_.topic.c_str(), rc);
    }
  }

  int matched_writers() const override {
    dds_subscription_matched_status_t st{};
    if (dds_get_subscription_matched_status(reader_, &st) != DDS_RETCODE_OK) return 0;
    return static_cast<int>(st.current_count);
  }

 private:
  // Takes samples one at a time (oldest first within an instance) until a valid one lands in
  // sample_; false when none is left.
  bool take_valid() {
    for (;;) {
      void* buf[1] = {&sample_};
      dds_sample_info_t info{};
      const dds_return_t n = dds_take(reader_, buf, &info, 1, 1);
      if (n < 0) fail("take failed on", ctx_.topic.c_str(), n);
      if (n == 0) return false;
      if (info.valid_data) return true;
    }
  }

  ListenerCtx ctx_;
  dds_entity_t topic_ = 0;
  dds_entity_t reader_ = 0;
  dds_entity_t waitset_ = 0;
  V sample_{};
  bool pending_ = false;
};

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
  for (auto i = cfg.find("<sharedmemory>"); i != std::string::npos;
       i = cfg.find("<sharedmemory>", i + 1)) {
    if (cfg.substr(i, cfg.find("</sharedmemory>", i) - i).find("<enable>true") !=
        std::string::npos) {
      refuse("enables shared memory (iceoryx)");
    }
  }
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
    pp_ = dds_create_participant(static_cast<dds_domainid_t>(o.domain_id), q.get(), nullptr);
    if (pp_ < 0) {
      throw BusError(std::string("cyclonedds: cannot create participant (CYCLONEDDS_URI='") +
                     std::getenv("CYCLONEDDS_URI") + "'): " + dds_strretcode(pp_) +
                     " (Cyclone rejects an unknown element or interface; its reason is on stderr)");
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
                                         std::string_view name) override {
    switch (topic) {
#define BLF_CYC_READER(Type, Name) \
  case TopicId::k##Type:           \
    return endpoint<CycReader<msg::Type, blf_msgs_##Type>, msg::Type>(name, Name, qos);
      BLF_FOR_EACH_TOPIC(BLF_CYC_READER)
#undef BLF_CYC_READER
    }
    throw BusError("cyclonedds: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

 private:
  // An endpoint of type T on `name` (empty: the topic's own name `own`), checked for type
  // mismatches against the endpoints discovered so far.
  template <class E, class T>
  std::unique_ptr<E> endpoint(std::string_view name, const char* own, const QosProfile& qos) {
    const std::string n = name.empty() ? std::string(own) : std::string(name);
    auto e = std::make_unique<E>(pp_, n, qos, handler_);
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
