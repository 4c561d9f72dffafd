#pragma once
// Cyclone DDS status listeners -> blf::bus::Event. Private to the Cyclone backend (includes the
// vendor header); header-only so that the backend stays one translation unit.
//
// Cyclone invokes these from its receive and timed-event threads, with the entity's lock
// released; dds_delete of the entity waits for a running callback, so the ListenerCtx only has
// to outlive its entity.
#include <dds/dds.h>

#include <cstdint>
#include <memory>
#include <string>

#include "bus/bus.hpp"

namespace blf::bus {

using EventHandlerPtr = std::shared_ptr<const EventHandler>;

struct ListenerDeleter {
  void operator()(dds_listener_t* l) const { dds_delete_listener(l); }
};
using ListenerPtr = std::unique_ptr<dds_listener_t, ListenerDeleter>;

namespace cyclonedds {

// The argument of every callback of one endpoint.
struct ListenerCtx {
  std::string topic;
  EventHandlerPtr handler;

  // Never lets an exception escape into Cyclone's C threads.
  void emit(EventKind kind, std::string detail, std::int64_t total, int matched_now = -1,
            std::string writer_guid = {}) const noexcept {
    if (!handler || !*handler) return;
    try {
      (*handler)(Event{kind, topic, std::move(detail), total, matched_now, std::move(writer_guid)});
    } catch (...) {  // NOLINT(bugprone-empty-catch): nothing sensible to do on this thread
    }
  }
};

inline const char* policy_name(std::uint32_t id) {
  switch (id) {
    case DDS_DURABILITY_QOS_POLICY_ID:
      return "DURABILITY";
    case DDS_PRESENTATION_QOS_POLICY_ID:
      return "PRESENTATION";
    case DDS_DEADLINE_QOS_POLICY_ID:
      return "DEADLINE";
    case DDS_LATENCYBUDGET_QOS_POLICY_ID:
      return "LATENCY_BUDGET";
    case DDS_OWNERSHIP_QOS_POLICY_ID:
      return "OWNERSHIP";
    case DDS_LIVELINESS_QOS_POLICY_ID:
      return "LIVELINESS";
    case DDS_PARTITION_QOS_POLICY_ID:
      return "PARTITION";
    case DDS_RELIABILITY_QOS_POLICY_ID:
      return "RELIABILITY";
    case DDS_DESTINATIONORDER_QOS_POLICY_ID:
      return "DESTINATION_ORDER";
    case DDS_HISTORY_QOS_POLICY_ID:
      return "HISTORY";
    case DDS_RESOURCELIMITS_QOS_POLICY_ID:
      return "RESOURCE_LIMITS";
    case DDS_DURABILITYSERVICE_QOS_POLICY_ID:
      return "DURABILITY_SERVICE";
    case DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID:
      return "TYPE_CONSISTENCY";
    case DDS_DATA_REPRESENTATION_QOS_POLICY_ID:
      return "DATA_REPRESENTATION";
    default:
      return "OTHER";
  }
}

inline std::string policy_detail(std::uint32_t id) {
  return std::string("policy ") + policy_name(id) + " (id " + std::to_string(id) + ")";
}

inline std::string matched_detail(std::uint32_t current, std::int32_t change) {
  return "current " + std::to_string(current) + " (" + (change >= 0 ? "+" : "") +
         std::to_string(change) + ")";
}

inline const ListenerCtx& ctx(void* arg) {
  return *static_cast<const ListenerCtx*>(arg);
}

// Reader side.
inline void on_requested_deadline_missed(dds_entity_t,
                                         const dds_requested_deadline_missed_status_t s,
                                         void* arg) {
  ctx(arg).emit(EventKind::kDeadlineMissed, "total " + std::to_string(s.total_count),
                s.total_count);
}
inline void on_requested_incompatible_qos(dds_entity_t,
                                          const dds_requested_incompatible_qos_status_t s,
                                          void* arg) {
  ctx(arg).emit(EventKind::kIncompatibleQos, "requested: " + policy_detail(s.last_policy_id),
                s.total_count);
}
inline void on_liveliness_changed(dds_entity_t, const dds_liveliness_changed_status_t s,
                                  void* arg) {
  ctx(arg).emit(
      EventKind::kLivelinessChanged,
      "alive " + std::to_string(s.alive_count) + " not_alive " + std::to_string(s.not_alive_count),
      s.alive_count);
}
inline void on_sample_lost(dds_entity_t, const dds_sample_lost_status_t s, void* arg) {
  ctx(arg).emit(EventKind::kSampleLost, "total " + std::to_string(s.total_count), s.total_count);
}
inline void on_sample_rejected(dds_entity_t, const dds_sample_rejected_status_t s, void* arg) {
  const char* why = s.last_reason == DDS_REJECTED_BY_INSTANCES_LIMIT ? "instances limit"
                    : s.last_reason == DDS_REJECTED_BY_SAMPLES_LIMIT ? "samples limit"
                    : s.last_reason == DDS_REJECTED_BY_SAMPLES_PER_INSTANCE_LIMIT
                        ? "samples per instance limit"
                        : "not rejected";
  ctx(arg).emit(EventKind::kSampleRejected, why, s.total_count);
}
inline void on_subscription_matched(dds_entity_t reader, const dds_subscription_matched_status_t s,
                                    void* arg) {
  std::string guid;
  if (s.current_count_change > 0) {  // the writer that came: its GUID from discovery
    if (dds_builtintopic_endpoint_t* ep =
            dds_get_matched_publication_data(reader, s.last_publication_handle)) {
      std::uint8_t b[16];
      for (int i = 0; i < 16; ++i) b[i] = ep->key.v[i];
      guid = guid_text(b);
      dds_builtintopic_free_endpoint(ep);
    }
  }
  ctx(arg).emit(EventKind::kMatched,
                "reader " + matched_detail(s.current_count, s.current_count_change), s.total_count,
                static_cast<int>(s.current_count), std::move(guid));
}

// Writer side.
inline void on_offered_deadline_missed(dds_entity_t, const dds_offered_deadline_missed_status_t s,
                                       void* arg) {
  ctx(arg).emit(EventKind::kOfferedDeadlineMissed, "total " + std::to_string(s.total_count),
                s.total_count);
}
inline void on_offered_incompatible_qos(dds_entity_t, const dds_offered_incompatible_qos_status_t s,
                                        void* arg) {
  ctx(arg).emit(EventKind::kIncompatibleQos, "offered: " + policy_detail(s.last_policy_id),
                s.total_count);
}
inline void on_liveliness_lost(dds_entity_t, const dds_liveliness_lost_status_t s, void* arg) {
  ctx(arg).emit(EventKind::kLivelinessLost, "total " + std::to_string(s.total_count),
                s.total_count);
}
inline void on_publication_matched(dds_entity_t, const dds_publication_matched_status_t s,
                                   void* arg) {
  ctx(arg).emit(EventKind::kMatched,
                "writer " + matched_detail(s.current_count, s.current_count_change), s.total_count);
}

inline ListenerPtr make_reader_listener(const ListenerCtx* c) {
  ListenerPtr l(dds_create_listener(const_cast<ListenerCtx*>(c)));
  dds_lset_requested_deadline_missed(l.get(), on_requested_deadline_missed);
  dds_lset_requested_incompatible_qos(l.get(), on_requested_incompatible_qos);
  dds_lset_liveliness_changed(l.get(), on_liveliness_changed);
  dds_lset_sample_lost(l.get(), on_sample_lost);
  dds_lset_sample_rejected(l.get(), on_sample_rejected);
  dds_lset_subscription_matched(l.get(), on_subscription_matched);
  return l;
}

inline ListenerPtr make_writer_listener(const ListenerCtx* c) {
  ListenerPtr l(dds_create_listener(const_cast<ListenerCtx*>(c)));
  dds_lset_offered_deadline_missed(l.get(), on_offered_deadline_missed);
  dds_lset_offered_incompatible_qos(l.get(), on_offered_incompatible_qos);
  dds_lset_liveliness_lost(l.get(), on_liveliness_lost);
  dds_lset_publication_matched(l.get(), on_publication_matched);
  return l;
}

}  // namespace cyclonedds
}  // namespace blf::bus
