#pragma once
// Fast DDS backend: type-mismatch detection from discovery. Included by participant.cpp only.
//
// Fast DDS 2.9 does not raise INCONSISTENT_TOPIC (TopicListener::on_inconsistent_topic is never
// called), and a remote endpoint whose type name differs simply never matches, with no status at
// all. So the participant listener watches endpoint discovery (on_publisher_discovery /
// on_subscriber_discovery, which 2.9 calls whatever the participant's status mask) and feeds
// every remote user endpoint to the TypeMismatchTracker. The participant is created with
// StatusMask::none(), so this listener never takes an endpoint status (matched, deadline,
// incompatible QoS, ...) away from the endpoint listeners of status.hpp.
//
// The callbacks run on Fast DDS discovery threads (or, in-process, on the thread creating the
// remote endpoint); they lock only the tracker, never call into Fast DDS, and swallow exceptions.
#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include <algorithm>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "bus/bus.hpp"
#include "bus/type_mismatch.hpp"

namespace blf::bus::fastdds_impl {

namespace dds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;

// The 16 GUID bytes, as the tracker's endpoint key.
inline std::string guid_key(const frtps::GUID_t& g) {
  std::string k(reinterpret_cast<const char*>(g.guidPrefix.value), frtps::GuidPrefix_t::size);
  k.append(reinterpret_cast<const char*>(g.entityId.value), frtps::EntityId_t::size);
  return k;
}

inline void emit_all(const EventHandler& h, const std::vector<Event>& events) noexcept {
  if (!h) return;
  for (const auto& e : events) {
    try {
      h(e);
    } catch (...) {  // never unwind into a Fast DDS thread
    }
  }
}

class DiscoveryListener final : public dds::DomainParticipantListener {
 public:
  DiscoveryListener(const EventHandler& h, detail::TypeMismatchTracker& t) : h_(h), t_(t) {}

  void on_publisher_discovery(dds::DomainParticipant* p, frtps::WriterDiscoveryInfo&& i) override {
    const bool removed = i.status == frtps::WriterDiscoveryInfo::REMOVED_WRITER;
    endpoint(p, i.info.guid(), removed, true, i.info.topicName().to_string(),
             i.info.typeName().to_string());
    remember(p, i, removed);
  }
  // The writers of other participants, as announced (Participant::remote_writers).
  std::vector<RemoteWriter> remote_writers() const {
    std::lock_guard lock(mu_);
    std::vector<RemoteWriter> out;
    for (const auto& [k, w] : writers_) out.push_back(w);
    return out;
  }
  void on_subscriber_discovery(dds::DomainParticipant* p, frtps::ReaderDiscoveryInfo&& i) override {
    endpoint(p, i.info.guid(), i.status == frtps::ReaderDiscoveryInfo::REMOVED_READER, false,
             i.info.topicName().to_string(), i.info.typeName().to_string());
  }
  // With DDS-Security: a remote participant that failed authentication (or join access control).
  void onParticipantAuthentication(dds::DomainParticipant*,
                                   frtps::ParticipantAuthenticationInfo&& i) override {
    if (i.status != frtps::ParticipantAuthenticationInfo::UNAUTHORIZED_PARTICIPANT) return;
    try {
      std::uint8_t b[16] = {};
      std::copy_n(i.guid.guidPrefix.value, 12, b);
      std::copy_n(i.guid.entityId.value, 4, b + 12);
      Event e;
      e.kind = EventKind::kSecurityRefused;
      e.topic = "(participant)";
      e.remote_writer_guid = guid_text(b);
      e.detail = "participant " + e.remote_writer_guid + " failed authentication";
      emit_all(h_, {e});
    } catch (...) {  // never unwind into a Fast DDS thread
    }
  }

 private:
  void endpoint(dds::DomainParticipant* p, const frtps::GUID_t& g, bool removed, bool writer,
                std::string topic, std::string type) noexcept {
    try {
      // Our own endpoints are not remote (and one participant holds one type per topic name).
      if (p != nullptr && g.guidPrefix == p->guid().guidPrefix) return;
      if (removed) {
        t_.remove_remote(guid_key(g));
        return;
      }
      emit_all(h_, t_.add_remote(guid_key(g), {writer, std::move(topic), std::move(type)}));
    } catch (...) {  // e.g. bad_alloc: never unwind into a Fast DDS thread
    }
  }

  void remember(dds::DomainParticipant* p, const frtps::WriterDiscoveryInfo& i,
                bool removed) noexcept {
    try {
      const frtps::GUID_t& g = i.info.guid();
      if (p != nullptr && g.guidPrefix == p->guid().guidPrefix) return;
      std::lock_guard lock(mu_);
      if (removed) {
        writers_.erase(guid_key(g));
        return;
      }
      const auto& q = i.info.m_qos;
      const auto& ud = q.m_userData.getValue();
      writers_[guid_key(g)] =
          RemoteWriter{i.info.topicName().to_string(),
                       i.info.typeName().to_string(),
                       i.info.topicKind() == frtps::WITH_KEY,
                       q.m_reliability.kind == dds::RELIABLE_RELIABILITY_QOS,
                       q.m_durability.kind == dds::TRANSIENT_LOCAL_DURABILITY_QOS,
                       std::string(ud.begin(), ud.end())};
    } catch (...) {  // never unwind into a Fast DDS thread
    }
  }

  const EventHandler& h_;
  detail::TypeMismatchTracker& t_;
  mutable std::mutex mu_;                        // guards writers_
  std::map<std::string, RemoteWriter> writers_;  // by GUID key
};

}  // namespace blf::bus::fastdds_impl
