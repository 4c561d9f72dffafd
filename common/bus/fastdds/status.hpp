#pragma once
// Fast DDS backend: the status listeners that turn DDS statuses into blf::bus::Event. Included by
// participant.cpp only. Callbacks run on Fast DDS threads and call the service's EventHandler
// directly (it must be thread-safe and must not block); nothing is locked while it runs, and an
// exception from it is swallowed rather than thrown into a Fast DDS thread. The detail strings
// match the Cyclone backend's (bus/cyclonedds/status.hpp).
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/dds/core/policy/QosPolicies.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>

#include <cstdint>
#include <string>

#include "bus/bus.hpp"

namespace blf::bus::fastdds_impl {

namespace dds = eprosima::fastdds::dds;

inline const char* policy_name(dds::QosPolicyId_t id) {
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

inline std::string policy_detail(dds::QosPolicyId_t id) {
  return std::string("policy ") + policy_name(id) + " (id " + std::to_string(id) + ")";
}

inline std::string matched_detail(const char* side, std::int32_t current, std::int32_t change) {
  return std::string(side) + " current " + std::to_string(current) + " (" +
         (change >= 0 ? "+" : "") + std::to_string(change) + ")";
}

inline std::string total_detail(std::int32_t total) {
  return "total " + std::to_string(total);
}

inline const char* rejected_reason(dds::SampleRejectedStatusKind k) {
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

inline void emit(const EventHandler& h, EventKind kind, const std::string& topic,
                 std::string detail, std::int64_t total, int matched_now = -1,
                 std::string writer_guid = {}) noexcept {
  if (!h) return;
  try {
    h(Event{kind, topic, std::move(detail), total, matched_now, std::move(writer_guid)});
  } catch (...) {  // never unwind into a Fast DDS thread
  }
}

// The GUID of a remote writer from its instance handle (which holds the GUID in Fast DDS).
inline std::string writer_guid(const eprosima::fastrtps::rtps::InstanceHandle_t& h) {
  const eprosima::fastrtps::rtps::GUID_t g = eprosima::fastrtps::rtps::iHandle2GUID(h);
  std::uint8_t b[16];
  for (int i = 0; i < 12; ++i) b[i] = g.guidPrefix.value[i];
  for (int i = 0; i < 4; ++i) b[12 + i] = g.entityId.value[i];
  return guid_text(b);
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
         matched_detail("reader", s.current_count, s.current_count_change), s.total_count,
         s.current_count,
         s.current_count_change > 0 ? writer_guid(s.last_publication_handle) : std::string());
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

}  // namespace blf::bus::fastdds_impl
