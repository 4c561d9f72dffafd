// Fast DDS backend of the bus seam, on the DDS-layer C++ API (eprosima::fastdds::dds, 2.9).
//
// Ownership: a shared Core holds the DomainParticipant, its one Publisher and one Subscriber, the
// Topics (one per name, each type registered once) and every endpoint listener. The Participant
// and every endpoint it made hold the Core, so an endpoint outliving its Participant stays valid;
// the DDS entities go when the last holder does. Listeners live as long as the Core, so a
// callback never runs on a freed listener.
//
// Threading: make_writer/make_reader may be called from any thread (the topic table is locked).
// write() and take() keep no shared scratch state. Status callbacks run on Fast DDS threads and go
// straight to the service's EventHandler (which must be thread-safe and must not block); nothing
// is held locked while it runs and an exception from it is swallowed, never thrown into Fast DDS.
#include "bus/fastdds/participant.hpp"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "blf_msgsPubSubTypes.h"
#include "fastdds_convert.hpp"

namespace blf::bus {
namespace {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;
using eprosima::fastrtps::Duration_t;

constexpr const char* kProfilesVar = "FASTRTPS_DEFAULT_PROFILES_FILE";
// Upper bound on instances per endpoint (keyed topics: vehicles x obstacles, vehicles x
// services). Fast DDS defaults to 10, which would reject the eleventh obstacle track.
constexpr int kMaxInstances = 256;
// Reliable writers: a sample lost on the wire is repaired on the next heartbeat. The 3 s default
// would stall a lockstep consumer for seconds; on loopback a 100 ms heartbeat costs nothing.
constexpr int kHeartbeatPeriodMs = 100;

Duration_t to_duration(std::chrono::nanoseconds ns) {
  if (ns.count() <= 0) return Duration_t(0, 0);
  const auto s = std::chrono::duration_cast<std::chrono::seconds>(ns);
  return Duration_t(static_cast<std::int32_t>(s.count()),
                    static_cast<std::uint32_t>((ns - s).count()));
}

const char* policy_name(dds::QosPolicyId_t id) {
  switch (id) {
    case dds::DURABILITY_QOS_POLICY_ID:
      return "DURABILITY";
    case dds::PRESENTATION_QOS_POLICY_ID:
      return "PRESENTATION";
    case dds::DEADLINE_QOS_POLICY_ID:
      return "DEADLINE";
    case dds::LATENCYBUDGET_QOS_POLICY_ID:
      return "LATENCY_BUDGET";
    case dds::OWNERSHIP_QOS_POLICY_ID:
      return "OWNERSHIP";
    case dds::LIVELINESS_QOS_POLICY_ID:
      return "LIVELINESS";
    case dds::PARTITION_QOS_POLICY_ID:
      return "PARTITION";
    case dds::RELIABILITY_QOS_POLICY_ID:
      return "RELIABILITY";
    case dds::DESTINATIONORDER_QOS_POLICY_ID:
      return "DESTINATION_ORDER";
    case dds::HISTORY_QOS_POLICY_ID:
      return "HISTORY";
    case dds::RESOURCELIMITS_QOS_POLICY_ID:
      return "RESOURCE_LIMITS";
    case dds::DURABILITYSERVICE_QOS_POLICY_ID:
      return "DURABILITY_SERVICE";
    case dds::TYPECONSISTENCYENFORCEMENT_QOS_POLICY_ID:
      return "TYPE_CONSISTENCY";
    case dds::DATAREPRESENTATION_QOS_POLICY_ID:
      return "DATA_REPRESENTATION";
    case dds::DISABLEPOSITIVEACKS_QOS_POLICY_ID:
      return "DISABLE_POSITIVE_ACKS";
    default:
      return "OTHER";
  }
}

std::string policy_detail(dds::QosPolicyId_t id) {
  return std::string("policy ") + policy_name(id) + " (id " + std::to_string(id) + ")";
}

std::string matched_detail(const char* side, std::int32_t current, std::int32_t change) {
  return std::string(side) + " current " + std::to_string(current) + " (" +
         (change >= 0 ? "+" : "") + std::to_string(change) + ")";
}

std::string total_detail(std::int32_t total) {
  return "total " + std::to_string(total);
}

const char* rejected_reason(dds::SampleRejectedStatusKind k) {
  switch (k) {
    case dds::REJECTED_BY_INSTANCES_LIMIT:
      return "instances limit";
    case dds::REJECTED_BY_SAMPLES_LIMIT:
      return "samples limit";
    case dds::REJECTED_BY_SAMPLES_PER_INSTANCE_LIMIT:
      return "samples per instance limit";
    default:
      return "not rejected";
  }
}

// Refuses a default participant QoS that could put traffic off the machine; "" when pinned.
std::string loopback_problem(const dds::DomainParticipantQos& q) {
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
    for (const auto& iface : udp->interfaceWhiteList)
      if (iface != "127.0.0.1" && iface != "lo")
        return "a UDPv4 transport whitelists '" + iface + "', not 127.0.0.1";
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
  // Same-host data sharing would bypass the transports the loopback profile pins (and leave
  // segments in /dev/shm when a process is killed); all traffic goes through the profile's
  // transports instead. Both endpoint kinds must agree, so it is off on both.
  q.data_sharing().off();
}

dds::DataWriterQos writer_qos(dds::Publisher& pub, const QosProfile& p) {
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

dds::DataReaderQos reader_qos(dds::Subscriber& sub, const QosProfile& p) {
  dds::DataReaderQos q = sub.get_default_datareader_qos();
  map_common(p, q);
  return q;
}

void emit(const EventHandler& h, EventKind kind, const std::string& topic, std::string detail,
          std::int64_t total) noexcept {
  if (!h) return;
  try {
    h(Event{kind, topic, std::move(detail), total});
  } catch (...) {  // never unwind into a Fast DDS thread
  }
}

class WriterListener final : public dds::DataWriterListener {
 public:
  WriterListener(const EventHandler& h, std::string topic) : h_(h), topic_(std::move(topic)) {}
  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& s) override {
    emit(h_, EventKind::kMatched, topic_,
         matched_detail("writer", s.current_count, s.current_count_change), s.total_count);
  }
  void on_offered_deadline_missed(dds::DataWriter*,
                                  const dds::OfferedDeadlineMissedStatus& s) override {
    emit(h_, EventKind::kOfferedDeadlineMissed, topic_, total_detail(s.total_count), s.total_count);
  }
  void on_offered_incompatible_qos(dds::DataWriter*,
                                   const dds::OfferedIncompatibleQosStatus& s) override {
    emit(h_, EventKind::kIncompatibleQos, topic_, "offered: " + policy_detail(s.last_policy_id),
         s.total_count);
  }
  void on_liveliness_lost(dds::DataWriter*, const dds::LivelinessLostStatus& s) override {
    emit(h_, EventKind::kLivelinessLost, topic_, total_detail(s.total_count), s.total_count);
  }

 private:
  const EventHandler& h_;
  const std::string topic_;
};

class ReaderListener final : public dds::DataReaderListener {
 public:
  ReaderListener(const EventHandler& h, std::string topic) : h_(h), topic_(std::move(topic)) {}
  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& s) override {
    emit(h_, EventKind::kMatched, topic_,
         matched_detail("reader", s.current_count, s.current_count_change), s.total_count);
  }
  void on_requested_deadline_missed(dds::DataReader*,
                                    const dds::RequestedDeadlineMissedStatus& s) override {
    emit(h_, EventKind::kDeadlineMissed, topic_, total_detail(s.total_count), s.total_count);
  }
  void on_liveliness_changed(dds::DataReader*, const dds::LivelinessChangedStatus& s) override {
    // No running total exists for this status; `total` carries the alive count.
    emit(h_, EventKind::kLivelinessChanged, topic_,
         "alive " + std::to_string(s.alive_count) + " not_alive " +
             std::to_string(s.not_alive_count),
         s.alive_count);
  }
  void on_sample_rejected(dds::DataReader*, const dds::SampleRejectedStatus& s) override {
    emit(h_, EventKind::kSampleRejected, topic_, rejected_reason(s.last_reason), s.total_count);
  }
  void on_requested_incompatible_qos(dds::DataReader*,
                                     const dds::RequestedIncompatibleQosStatus& s) override {
    emit(h_, EventKind::kIncompatibleQos, topic_, "requested: " + policy_detail(s.last_policy_id),
         s.total_count);
  }
  void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& s) override {
    emit(h_, EventKind::kSampleLost, topic_, total_detail(s.total_count), s.total_count);
  }

 private:
  const EventHandler& h_;
  const std::string topic_;
};

struct Core {
  EventHandler on_event;
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::mutex mu;  // guards topics and listeners
  std::map<TopicId, dds::Topic*> topics;
  std::vector<std::unique_ptr<dds::DataWriterListener>> writer_listeners;
  std::vector<std::unique_ptr<dds::DataReaderListener>> reader_listeners;

  Core(const ParticipantOptions& o, EventHandler h) : on_event(std::move(h)) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    dds::DomainParticipantQos q = factory->get_default_participant_qos();
    if (!o.name.empty()) q.name(o.name);
    participant = factory->create_participant(o.domain_id, q, nullptr, dds::StatusMask::none());
    if (participant == nullptr)
      throw BusError("Fast DDS: cannot create participant '" + o.name + "' on domain " +
                     std::to_string(o.domain_id));
    publisher = participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    subscriber = participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    if (publisher == nullptr || subscriber == nullptr) {
      destroy();
      throw BusError("Fast DDS: cannot create the publisher or subscriber");
    }
  }
  ~Core() { destroy(); }
  Core(const Core&) = delete;
  Core& operator=(const Core&) = delete;

  void destroy() noexcept {
    if (participant == nullptr) return;
    participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    participant = nullptr;
  }

  // The topic of `id`, created (and its type registered) on first use. Caller holds `mu`.
  template <class PubSub>
  dds::Topic* topic(TopicId id, const char* name) {
    if (auto it = topics.find(id); it != topics.end()) return it->second;
    dds::TypeSupport type(new PubSub());
    if (type.register_type(participant) != ReturnCode_t::RETCODE_OK)
      throw BusError(std::string("Fast DDS: cannot register the type of topic ") + name);
    dds::Topic* t = participant->create_topic(name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw BusError(std::string("Fast DDS: cannot create topic ") + name);
    topics.emplace(id, t);
    return t;
  }
};

template <class Msg, class Vendor, class PubSub>
class FastWriter final : public RawWriter {
 public:
  FastWriter(std::shared_ptr<Core> core, TopicId id, const char* name, const QosProfile& qos)
      : core_(std::move(core)), name_(name) {
    std::lock_guard lock(core_->mu);
    dds::Topic* t = core_->topic<PubSub>(id, name);
    auto listener = std::make_unique<WriterListener>(core_->on_event, name);
    const auto mask = dds::StatusMask::publication_matched()
                      << dds::StatusMask::offered_deadline_missed()
                      << dds::StatusMask::offered_incompatible_qos()
                      << dds::StatusMask::liveliness_lost();
    w_ = core_->publisher->create_datawriter(t, writer_qos(*core_->publisher, qos), listener.get(),
                                             mask);
    if (w_ == nullptr) throw BusError(std::string("Fast DDS: cannot create a writer on ") + name);
    core_->writer_listeners.push_back(std::move(listener));
  }
  ~FastWriter() override { core_->publisher->delete_datawriter(w_); }
  FastWriter(const FastWriter&) = delete;
  FastWriter& operator=(const FastWriter&) = delete;

  void write(const void* msg) override {
    Vendor v;
    fastdds::to_vendor(*static_cast<const Msg*>(msg), v);
    if (w_->write(&v, dds::HANDLE_NIL) != ReturnCode_t::RETCODE_OK)
      throw BusError(std::string("Fast DDS: write failed on ") + name_);
  }
  int matched_readers() const override {
    dds::PublicationMatchedStatus s;
    return w_->get_publication_matched_status(s) == ReturnCode_t::RETCODE_OK ? s.current_count : 0;
  }

 private:
  std::shared_ptr<Core> core_;
  const char* name_;
  dds::DataWriter* w_ = nullptr;
};

template <class Msg, class Vendor, class PubSub>
class FastReader final : public RawReader {
 public:
  FastReader(std::shared_ptr<Core> core, TopicId id, const char* name, const QosProfile& qos)
      : core_(std::move(core)) {
    std::lock_guard lock(core_->mu);
    dds::Topic* t = core_->topic<PubSub>(id, name);
    auto listener = std::make_unique<ReaderListener>(core_->on_event, name);
    // Not data_available: readers are polled (take/wait), so no callback per sample.
    const auto mask = dds::StatusMask::subscription_matched()
                      << dds::StatusMask::requested_deadline_missed()
                      << dds::StatusMask::requested_incompatible_qos()
                      << dds::StatusMask::liveliness_changed() << dds::StatusMask::sample_lost()
                      << dds::StatusMask::sample_rejected();
    r_ = core_->subscriber->create_datareader(t, reader_qos(*core_->subscriber, qos),
                                              listener.get(), mask);
    if (r_ == nullptr) throw BusError(std::string("Fast DDS: cannot create a reader on ") + name);
    core_->reader_listeners.push_back(std::move(listener));
  }
  ~FastReader() override { core_->subscriber->delete_datareader(r_); }
  FastReader(const FastReader&) = delete;
  FastReader& operator=(const FastReader&) = delete;

  // The next unread sample (oldest first within an instance); dispose/unregister infos, which
  // carry no data, are consumed and skipped.
  bool take(void* msg) override {
    Vendor v;
    dds::SampleInfo info;
    while (r_->take_next_sample(&v, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      fastdds::from_vendor(v, *static_cast<Msg*>(msg));
      return true;
    }
    return false;
  }
  bool wait(std::chrono::nanoseconds timeout) override {
    return r_->wait_for_unread_message(to_duration(timeout));
  }
  int matched_writers() const override {
    dds::SubscriptionMatchedStatus s;
    return r_->get_subscription_matched_status(s) == ReturnCode_t::RETCODE_OK ? s.current_count : 0;
  }

 private:
  std::shared_ptr<Core> core_;
  dds::DataReader* r_ = nullptr;
};

class FastParticipant final : public Participant {
 public:
  explicit FastParticipant(std::shared_ptr<Core> core) : core_(std::move(core)) {}
  Vendor vendor() const override { return Vendor::kFastDds; }

  std::unique_ptr<RawWriter> make_writer(TopicId topic, const QosProfile& qos) override {
    switch (topic) {
#define BLF_FAST_WRITER(Type, Name)                                                                \
  case TopicId::k##Type:                                                                           \
    return std::make_unique<                                                                       \
        FastWriter<msg::Type, ::blf_msgs::Type, ::blf_msgs::Type##PubSubType>>(core_, topic, Name, \
                                                                               qos);
      BLF_FOR_EACH_TOPIC(BLF_FAST_WRITER)
#undef BLF_FAST_WRITER
    }
    throw BusError("Fast DDS: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

  std::unique_ptr<RawReader> make_reader(TopicId topic, const QosProfile& qos) override {
    switch (topic) {
#define BLF_FAST_READER(Type, Name)                                                                \
  case TopicId::k##Type:                                                                           \
    return std::make_unique<                                                                       \
        FastReader<msg::Type, ::blf_msgs::Type, ::blf_msgs::Type##PubSubType>>(core_, topic, Name, \
                                                                               qos);
      BLF_FOR_EACH_TOPIC(BLF_FAST_READER)
#undef BLF_FAST_READER
    }
    throw BusError("Fast DDS: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

 private:
  std::shared_ptr<Core> core_;
};

}  // namespace

std::unique_ptr<Participant> make_fastdds_participant(const ParticipantOptions& options,
                                                      EventHandler on_event) {
  // The guard (NOTES §3): a missing or misspelled profile would make Fast DDS log an error and
  // run on every interface with multicast. Check before anything touches the network.
  const char* file = std::getenv(kProfilesVar);
  if (file == nullptr || *file == '\0')
    throw BusError(std::string("Fast DDS: ") + kProfilesVar +
                   " is not set; point it at the loopback profile deploy/dds/fastdds_loopback.xml");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw BusError(std::string("Fast DDS: ") + kProfilesVar + "='" + file +
                   "' does not name an existing file");
  auto* factory = dds::DomainParticipantFactory::get_instance();
  // Loads the XML once per process; it always returns OK, even for a file it could not parse,
  // hence the check of what it actually produced.
  if (factory->load_profiles() != ReturnCode_t::RETCODE_OK)
    throw BusError(std::string("Fast DDS: cannot load ") + kProfilesVar + "='" + file + "'");
  const std::string problem = loopback_problem(factory->get_default_participant_qos());
  if (!problem.empty())
    throw BusError(std::string("Fast DDS refuses to start: the profile ") + kProfilesVar + "='" +
                   file + "' did not take effect: " + problem);
  return std::make_unique<FastParticipant>(std::make_shared<Core>(options, std::move(on_event)));
}

}  // namespace blf::bus
