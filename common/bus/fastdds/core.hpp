#pragma once
// Fast DDS backend: the Core every endpoint shares, and the creation of DataWriters and
// DataReaders with their QoS and status listeners. Included by participant.cpp only.
//
// Ownership: a shared Core holds the DomainParticipant, its one Publisher and one Subscriber, the
// Topics (one per name, each type registered once), every endpoint listener and the participant
// (discovery) listener. The Participant and every endpoint it made hold the Core, so an endpoint
// outliving its Participant stays valid; the DDS entities go when the last holder does. Listeners
// live as long as the Core, so a callback never runs on a freed listener.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "blf_msgsPubSubTypes.h"
#include "bus/bus.hpp"
#include "bus/fastdds/cdr_type.hpp"
#include "bus/fastdds/discovery.hpp"
#include "bus/fastdds/qos_map.hpp"
#include "bus/fastdds/status.hpp"
#include "bus/fastdds/step_filter.hpp"

namespace blf::bus::fastdds_impl {

namespace dds = eprosima::fastdds::dds;

// The fastddsgen type, its generated TopicDataType and the one the participant registers
// (cdr_type.hpp) for each blf::msg topic struct.
template <class Msg>
struct FastTypes;
#define BLF_FAST_TYPES(Type, Name)               \
  template <>                                    \
  struct FastTypes<msg::Type> {                  \
    using Sample = ::blf_msgs::Type;             \
    using PubSub = ::blf_msgs::Type##PubSubType; \
    using Registered = CdrTopicType<PubSub>;     \
    using Data = CdrData<Sample>;                \
  };
BLF_FOR_EACH_TOPIC(BLF_FAST_TYPES)
#undef BLF_FAST_TYPES

struct Core {
  EventHandler on_event;
  detail::TypeMismatchTracker types;  // has its own lock, never held while calling Fast DDS
  DiscoveryListener discovery{on_event, types};
  StepFilterFactory step_filters;  // registered on the participant, which it outlives
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::mutex mu;  // guards topics and listeners
  std::map<std::string, dds::Topic*, std::less<>> topics;
  std::map<std::string, dds::ContentFilteredTopic*, std::less<>> filtered_topics;
  std::vector<std::unique_ptr<dds::DataWriterListener>> writer_listeners;
  std::vector<std::unique_ptr<dds::DataReaderListener>> reader_listeners;
  std::string refused_why;  // with DDS-Security: why an endpoint may be refused

  Core(const ParticipantOptions& o, EventHandler h) : on_event(std::move(h)) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    dds::DomainParticipantQos q = factory->get_default_participant_qos();
    if (!o.name.empty()) q.name(o.name);
    if (o.security) {
      add_security(q, *o.security);
      refused_why = " (DDS-Security: the permissions of " + o.security->dir + " may not allow it)";
    }
    // Mask none: the listener gets the discovery callbacks (never masked in 2.9) but no status,
    // so every endpoint status stays with its endpoint's listener.
    participant = factory->create_participant(o.domain_id, q, &discovery, dds::StatusMask::none());
    if (participant == nullptr)
      throw BusError("Fast DDS: cannot create participant '" + o.name + "' on domain " +
                     std::to_string(o.domain_id) +
                     (o.security ? " (with DDS-Security: Fast DDS logged why the enclave " +
                                       o.security->dir + " was refused)"
                                 : std::string()));
    // Before any writer: a writer can evaluate its readers' step filters only with the factory.
    if (participant->register_content_filter_factory(kStepFilterClass, &step_filters) !=
        ReturnCode_t::RETCODE_OK) {
      destroy();
      throw BusError("Fast DDS: cannot register the step filter");
    }
    publisher = participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    subscriber = participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    if (publisher == nullptr || subscriber == nullptr) {
      destroy();
      throw BusError("Fast DDS: cannot create the publisher or subscriber");
    }
  }
  ~Core() { destroy(); }

  // The builtin plugins (Fast DDS "Security" documentation: PKI-DH, Access-Permissions,
  // AES-GCM-GMAC); the protection kinds come from the signed governance only.
  static void add_security(dds::DomainParticipantQos& q, const SecurityEnclave& e) {
    auto& props = q.properties().properties();
    const auto set = [&](const std::string& k, const std::string& v) { props.emplace_back(k, v); };
    const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
    const std::string access = "dds.sec.access.builtin.Access-Permissions.";
    set("dds.sec.auth.plugin", "builtin.PKI-DH");
    set(auth + "identity_ca", "file://" + e.identity_ca);
    set(auth + "identity_certificate", "file://" + e.certificate);
    set(auth + "private_key", "file://" + e.private_key);
    set("dds.sec.access.plugin", "builtin.Access-Permissions");
    set(access + "permissions_ca", "file://" + e.permissions_ca);
    set(access + "governance", "file://" + e.governance);
    set(access + "permissions", "file://" + e.permissions);
    set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }
  Core(const Core&) = delete;
  Core& operator=(const Core&) = delete;

  void destroy() noexcept {
    if (participant == nullptr) return;
    participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    participant = nullptr;
  }

  // The topic `name` of Msg's type, created (and the type registered) on first use. A
  // participant holds one Topic per name, so a name already used with another type is refused.
  // Caller holds `mu`.
  template <class Msg>
  dds::Topic* topic(const std::string& name) {
    using Registered = typename FastTypes<Msg>::Registered;
    dds::TypeSupport type = participant->find_type(Registered().getName());
    if (type.empty()) {
      type = dds::TypeSupport(new Registered());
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

  // An endpoint of ours exists on `name` with Msg's type: checks it against the remote
  // endpoints discovered so far. Caller does not hold `mu` (the handler runs here).
  template <class Msg>
  void local_endpoint(const std::string& name) {
    emit_all(on_event, types.add_local(name, typename FastTypes<Msg>::PubSub().getName()));
  }

  // A DataWriter on `name` with the mapped QoS and a status listener owned by the Core (created
  // before the endpoint, so it outlives every callback); reported to the mismatch tracker.
  template <class Msg>
  dds::DataWriter* make_writer(const std::string& name, const QosProfile& qos) {
    dds::DataWriter* w = nullptr;
    {
      std::lock_guard lock(mu);
      dds::Topic* t = topic<Msg>(name);
      auto* listener =
          writer_listeners.emplace_back(std::make_unique<WriterListener>(on_event, name)).get();
      const auto mask = dds::StatusMask::publication_matched()
                        << dds::StatusMask::offered_deadline_missed()
                        << dds::StatusMask::offered_incompatible_qos()
                        << dds::StatusMask::liveliness_lost();
      w = publisher->create_datawriter(t, writer_qos(*publisher, qos), listener, mask);
      if (w == nullptr) throw BusError("Fast DDS: cannot create a writer on " + name + refused_why);
    }
    local_endpoint<Msg>(name);
    return w;
  }

  // The content filtered topic of `filter` over `related`, made on first use. Caller holds `mu`.
  dds::ContentFilteredTopic* filtered_topic(dds::Topic* related, StepFilter filter) {
    const std::string name = related->get_name() + "/step%" + std::to_string(filter.stride) + "=" +
                             std::to_string(filter.phase);
    if (auto it = filtered_topics.find(name); it != filtered_topics.end()) return it->second;
    dds::ContentFilteredTopic* t = participant->create_contentfilteredtopic(
        name, related, kStepFilterExpression,
        {std::to_string(filter.stride), std::to_string(filter.phase)}, kStepFilterClass);
    if (t == nullptr) throw BusError("Fast DDS: cannot create the filtered topic " + name);
    filtered_topics.emplace(name, t);
    return t;
  }

  // A DataReader likewise, on the filtered topic when `filter` is active. Not data_available:
  // readers are polled (take/wait), so no callback per sample.
  template <class Msg>
  dds::DataReader* make_reader(const std::string& name, const QosProfile& qos,
                               StepFilter filter = {}) {
    check_step_filter(filter, name);
    if constexpr (!requires(const Msg& m) { m.stamp.sim_step; }) {
      if (filter.active()) throw BusError("Fast DDS: a step filter on " + name + " (no stamp)");
    }
    dds::DataReader* r = nullptr;
    {
      std::lock_guard lock(mu);
      dds::Topic* related = topic<Msg>(name);
      dds::TopicDescription* t = related;
      if (filter.active()) t = filtered_topic(related, filter);
      auto* listener =
          reader_listeners.emplace_back(std::make_unique<ReaderListener>(on_event, name)).get();
      const auto mask = dds::StatusMask::subscription_matched()
                        << dds::StatusMask::requested_deadline_missed()
                        << dds::StatusMask::requested_incompatible_qos()
                        << dds::StatusMask::liveliness_changed() << dds::StatusMask::sample_lost()
                        << dds::StatusMask::sample_rejected();
      r = subscriber->create_datareader(t, reader_qos(*subscriber, qos), listener, mask);
      if (r == nullptr) throw BusError("Fast DDS: cannot create a reader on " + name + refused_why);
    }
    local_endpoint<Msg>(name);
    return r;
  }
};

}  // namespace blf::bus::fastdds_impl
