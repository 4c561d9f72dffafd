// Fast DDS backend of the bus seam, on the DDS-layer C++ API (eprosima::fastdds::dds, 2.9).
//
// Ownership: a shared Core holds the DomainParticipant, its one Publisher and one Subscriber, the
// Topics (one per name, each type registered once), every endpoint listener and the participant
// (discovery) listener. The Participant
// and every endpoint it made hold the Core, so an endpoint outliving its Participant stays valid;
// the DDS entities go when the last holder does. Listeners live as long as the Core, so a
// callback never runs on a freed listener.
//
// Threading: make_writer/make_reader may be called from any thread (the topic table is locked).
// write() and take() keep no shared scratch state. Status listeners: status.hpp. Type-mismatch
// detection from discovery: discovery.hpp. QoS mapping and the loopback check: qos_map.hpp.
#include "bus/fastdds/participant.hpp"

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
#include <string_view>
#include <vector>

#include "blf_msgsPubSubTypes.h"
#include "bus/fastdds/discovery.hpp"
#include "bus/fastdds/qos_map.hpp"
#include "bus/fastdds/status.hpp"
#include "fastdds_convert.hpp"

namespace blf::bus {
namespace {

namespace dds = eprosima::fastdds::dds;
using namespace fastdds_impl;

constexpr const char* kProfilesVar = "FASTRTPS_DEFAULT_PROFILES_FILE";

// The fastddsgen type and its TopicDataType for each blf::msg topic struct.
template <class Msg>
struct FastTypes;
#define BLF_FAST_TYPES(Type, Name)               \
  template <>                                    \
  struct FastTypes<msg::Type> {                  \
    using Sample = ::blf_msgs::Type;             \
    using PubSub = ::blf_msgs::Type##PubSubType; \
  };
BLF_FOR_EACH_TOPIC(BLF_FAST_TYPES)
#undef BLF_FAST_TYPES

struct Core {
  EventHandler on_event;
  detail::TypeMismatchTracker types;  // has its own lock, never held while calling Fast DDS
  DiscoveryListener discovery{on_event, types};
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::mutex mu;  // guards topics and listeners
  std::map<std::string, dds::Topic*, std::less<>> topics;
  std::vector<std::unique_ptr<dds::DataWriterListener>> writer_listeners;
  std::vector<std::unique_ptr<dds::DataReaderListener>> reader_listeners;

  Core(const ParticipantOptions& o, EventHandler h) : on_event(std::move(h)) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    dds::DomainParticipantQos q = factory->get_default_participant_qos();
    if (!o.name.empty()) q.name(o.name);
    // Mask none: the listener gets the discovery callbacks (never masked in 2.9) but no status,
    // so every endpoint status stays with its endpoint's listener.
    participant = factory->create_participant(o.domain_id, q, &discovery, dds::StatusMask::none());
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

  // The topic `name` of type PubSub, created (and the type registered) on first use. A
  // participant holds one Topic per name, so a name already used with another type is refused.
  // Caller holds `mu`.
  template <class PubSub>
  dds::Topic* topic(const std::string& name) {
    dds::TypeSupport type = participant->find_type(PubSub().getName());
    if (type.empty()) {
      type = dds::TypeSupport(new PubSub());
      if (type.register_type(participant) != ReturnCode_t::RETCODE_OK)
        throw BusError("Fast DDS: cannot register the type of topic " + name);
    }
    if (auto it = topics.find(name); it != topics.end()) {
      if (it->second->get_type_name() != type.get_type_name())
        throw BusError("Fast DDS: topic " + name + " already has type " +
                       it->second->get_type_name() + " on this participant, not " +
                       type.get_type_name());
      return it->second;
    }
    dds::Topic* t = participant->create_topic(name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw BusError("Fast DDS: cannot create topic " + name);
    topics.emplace(name, t);
    return t;
  }

  // An endpoint of ours exists on `name` with type PubSub: checks it against the remote
  // endpoints discovered so far. Caller does not hold `mu` (the handler runs here).
  template <class PubSub>
  void local_endpoint(const std::string& name) {
    emit_all(on_event, types.add_local(name, PubSub().getName()));
  }
};

template <class Msg>
class FastWriter final : public RawWriter {
 public:
  FastWriter(std::shared_ptr<Core> core, std::string name, const QosProfile& qos)
      : core_(std::move(core)), name_(std::move(name)) {
    create(qos);
    core_->local_endpoint<typename FastTypes<Msg>::PubSub>(name_);
  }
  ~FastWriter() override { core_->publisher->delete_datawriter(w_); }
  FastWriter(const FastWriter&) = delete;
  FastWriter& operator=(const FastWriter&) = delete;

  void write(const void* msg) override {
    typename FastTypes<Msg>::Sample v;
    fastdds::to_vendor(*static_cast<const Msg*>(msg), v);
    if (w_->write(&v, dds::HANDLE_NIL) != ReturnCode_t::RETCODE_OK)
      throw BusError("Fast DDS: write failed on " + name_);
  }
  int matched_readers() const override {
    dds::PublicationMatchedStatus s;
    return w_->get_publication_matched_status(s) == ReturnCode_t::RETCODE_OK ? s.current_count : 0;
  }

 private:
  void create(const QosProfile& qos) {
    std::lock_guard lock(core_->mu);
    dds::Topic* t = core_->topic<typename FastTypes<Msg>::PubSub>(name_);
    // Owned by the Core before the endpoint exists, so it outlives every callback.
    auto* listener = core_->writer_listeners
                         .emplace_back(std::make_unique<WriterListener>(core_->on_event, name_))
                         .get();
    const auto mask = dds::StatusMask::publication_matched()
                      << dds::StatusMask::offered_deadline_missed()
                      << dds::StatusMask::offered_incompatible_qos()
                      << dds::StatusMask::liveliness_lost();
    w_ = core_->publisher->create_datawriter(t, writer_qos(*core_->publisher, qos), listener, mask);
    if (w_ == nullptr) throw BusError("Fast DDS: cannot create a writer on " + name_);
  }

  std::shared_ptr<Core> core_;
  const std::string name_;
  dds::DataWriter* w_ = nullptr;
};

template <class Msg>
class FastReader final : public RawReader {
 public:
  FastReader(std::shared_ptr<Core> core, const std::string& name, const QosProfile& qos)
      : core_(std::move(core)) {
    create(name, qos);
    core_->local_endpoint<typename FastTypes<Msg>::PubSub>(name);
  }
  ~FastReader() override { core_->subscriber->delete_datareader(r_); }
  FastReader(const FastReader&) = delete;
  FastReader& operator=(const FastReader&) = delete;

  // The next unread sample (oldest first within an instance); dispose/unregister infos, which
  // carry no data, are consumed and skipped.
  bool take(void* msg) override {
    typename FastTypes<Msg>::Sample v;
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
  void create(const std::string& name, const QosProfile& qos) {
    std::lock_guard lock(core_->mu);
    dds::Topic* t = core_->topic<typename FastTypes<Msg>::PubSub>(name);
    // Owned by the Core before the endpoint exists, so it outlives every callback.
    auto* listener = core_->reader_listeners
                         .emplace_back(std::make_unique<ReaderListener>(core_->on_event, name))
                         .get();
    // Not data_available: readers are polled (take/wait), so no callback per sample.
    const auto mask = dds::StatusMask::subscription_matched()
                      << dds::StatusMask::requested_deadline_missed()
                      << dds::StatusMask::requested_incompatible_qos()
                      << dds::StatusMask::liveliness_changed() << dds::StatusMask::sample_lost()
                      << dds::StatusMask::sample_rejected();
    r_ = core_->subscriber->create_datareader(t, reader_qos(*core_->subscriber, qos), listener,
                                              mask);
    if (r_ == nullptr) throw BusError("Fast DDS: cannot create a reader on " + name);
  }

  std::shared_ptr<Core> core_;
  dds::DataReader* r_ = nullptr;
};

class FastParticipant final : public Participant {
 public:
  explicit FastParticipant(std::shared_ptr<Core> core) : core_(std::move(core)) {}
  Vendor vendor() const override { return Vendor::kFastDds; }

  std::unique_ptr<RawWriter> make_writer(TopicId topic, const QosProfile& qos,
                                         std::string_view name) override {
    switch (topic) {
#define BLF_FAST_WRITER(Type, Name) \
  case TopicId::k##Type:            \
    return std::make_unique<FastWriter<msg::Type>>(core_, or_default(name, Name), qos);
      BLF_FOR_EACH_TOPIC(BLF_FAST_WRITER)
#undef BLF_FAST_WRITER
    }
    throw BusError("Fast DDS: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

  std::unique_ptr<RawReader> make_reader(TopicId topic, const QosProfile& qos,
                                         std::string_view name) override {
    switch (topic) {
#define BLF_FAST_READER(Type, Name) \
  case TopicId::k##Type:            \
    return std::make_unique<FastReader<msg::Type>>(core_, or_default(name, Name), qos);
      BLF_FOR_EACH_TOPIC(BLF_FAST_READER)
#undef BLF_FAST_READER
    }
    throw BusError("Fast DDS: unknown topic id " + std::to_string(static_cast<int>(topic)));
  }

 private:
  static std::string or_default(std::string_view name, const char* own) {
    return name.empty() ? std::string(own) : std::string(name);
  }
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
