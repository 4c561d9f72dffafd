#pragma once
// Cyclone DDS backend: type-mismatch detection from the builtin topics. Private to the Cyclone
// backend (includes the vendor header); header-only so that the backend stays one translation
// unit.
//
// Cyclone 0.10 never raises INCONSISTENT_TOPIC. Between two Cyclone endpoints with type
// information a type difference shows as an incompatible QoS (TYPE_CONSISTENCY); against a Fast
// DDS endpoint (no type information) the endpoints just never match, silently. So two readers on
// DDS_BUILTIN_TOPIC_DCPSPUBLICATION / DCPSSUBSCRIPTION (dds_builtintopic_endpoint_t: topic_name,
// type_name) feed every endpoint of other participants to the TypeMismatchTracker, from a
// data-available listener. Cyclone runs that listener on its receive thread for remote endpoints,
// and synchronously in the creating thread for local ones (also for the historical samples while
// the builtin reader itself is being created); it locks only the tracker and swallows exceptions.
// Builtin readers are local: they put nothing on the wire.
#include <dds/dds.h>

#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "bus/bus.hpp"
#include "bus/cyclonedds/status.hpp"
#include "bus/type_mismatch.hpp"

namespace blf::bus::cyclonedds {

class Discovery {
 public:
  explicit Discovery(EventHandlerPtr h) : h_(std::move(h)) {}
  Discovery(const Discovery&) = delete;
  Discovery& operator=(const Discovery&) = delete;

  // Watches the discovery data of participant `pp`; throws BusError if it cannot.
  void start(dds_entity_t pp) {
    dds_return_t rc = dds_get_guid(pp, &self_);
    if (rc == DDS_RETCODE_OK) {
      pub_ = make_reader(pp, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, true);
      rc = pub_;
    }
    if (rc >= 0) {
      sub_ = make_reader(pp, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, false);
      rc = sub_;
    }
    if (rc < 0)
      throw BusError(std::string("cyclonedds: cannot read the discovery builtin topics: ") +
                     dds_strretcode(rc));
  }
  // Deletes the builtin readers (waiting for a running callback), so that deleting the
  // participant's endpoints afterwards runs no callback.
  void stop() noexcept {
    if (pub_ > 0) dds_delete(pub_);
    if (sub_ > 0) dds_delete(sub_);
    pub_ = sub_ = 0;
  }

  // The writers of other participants, as announced (Participant::remote_writers).
  std::vector<RemoteWriter> remote_writers() const {
    std::lock_guard lock(mu_);
    std::vector<RemoteWriter> out;
    for (const auto& [k, w] : writers_) out.push_back(w);
    return out;
  }

  // An endpoint of ours exists on `topic` with type `type`.
  void local(const std::string& topic, const char* type) { emit(t_.add_local(topic, type)); }

 private:
  dds_entity_t make_reader(dds_entity_t pp, dds_entity_t builtin, bool writers) {
    const ListenerPtr l(dds_create_listener(this));
    dds_lset_data_available(l.get(), writers ? on_writers : on_readers);
    const dds_entity_t rd = dds_create_reader(pp, builtin, nullptr, l.get());
    if (rd > 0) drain(rd, writers);  // in case a historical sample came before the listener ran
    return rd;
  }

  static void on_writers(dds_entity_t rd, void* arg) {
    static_cast<Discovery*>(arg)->drain(rd, true);
  }
  static void on_readers(dds_entity_t rd, void* arg) {
    static_cast<Discovery*>(arg)->drain(rd, false);
  }

  // Takes every sample; an alive endpoint of another participant is checked, a disposed or
  // unregistered one forgotten (its key is valid in an invalid sample too).
  void drain(dds_entity_t rd, bool writers) noexcept {
    constexpr int kBatch = 16;
    for (;;) {
      void* buf[kBatch] = {};
      dds_sample_info_t info[kBatch];
      const dds_return_t n = dds_take(rd, buf, info, kBatch, kBatch);  // loaned samples
      if (n <= 0) return;
      std::vector<Event> events;
      try {
        for (dds_return_t i = 0; i < n; ++i) {
          const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(buf[i]);
          const std::string key(reinterpret_cast<const char*>(ep->key.v), sizeof ep->key.v);
          if (info[i].instance_state != DDS_IST_ALIVE) {
            t_.remove_remote(key);
            if (writers) forget_writer(key);
          } else if (info[i].valid_data &&
                     std::memcmp(ep->participant_key.v, self_.v, sizeof self_.v) != 0 &&
                     ep->topic_name != nullptr && ep->type_name != nullptr) {
            auto e = t_.add_remote(key, {writers, ep->topic_name, ep->type_name});
            events.insert(events.end(), e.begin(), e.end());
            if (writers) remember_writer(key, *ep);
          }
        }
      } catch (...) {  // e.g. bad_alloc: never unwind into Cyclone's C threads
      }
      dds_return_loan(rd, buf, n);
      emit(events);
    }
  }

  void remember_writer(const std::string& key, const dds_builtintopic_endpoint_t& ep) {
    RemoteWriter w;
    w.topic = ep.topic_name;
    w.type = ep.type_name;
    w.keyed = ep.key.v[15] == 0x02;  // the entity kind: a writer with key (0x03: without)
    dds_reliability_kind_t rel{};
    dds_duration_t block = 0;
    w.reliable = ep.qos != nullptr && dds_qget_reliability(ep.qos, &rel, &block) &&
                 rel == DDS_RELIABILITY_RELIABLE;
    dds_durability_kind_t dur{};
    w.transient_local = ep.qos != nullptr && dds_qget_durability(ep.qos, &dur) &&
                        dur == DDS_DURABILITY_TRANSIENT_LOCAL;
    void* ud = nullptr;
    size_t n = 0;
    if (ep.qos != nullptr && dds_qget_userdata(ep.qos, &ud, &n) && ud != nullptr) {
      w.user_data.assign(static_cast<const char*>(ud), n);
    }
    dds_free(ud);
    std::lock_guard lock(mu_);
    writers_[key] = std::move(w);
  }
  void forget_writer(const std::string& key) {
    std::lock_guard lock(mu_);
    writers_.erase(key);
  }

  void emit(const std::vector<Event>& events) const noexcept {
    if (!h_ || !*h_) return;
    for (const auto& e : events) {
      try {
        (*h_)(e);
      } catch (...) {  // NOLINT(bugprone-empty-catch): nothing sensible to do on this thread
      }
    }
  }

  EventHandlerPtr h_;
  detail::TypeMismatchTracker t_;
  dds_guid_t self_{};
  dds_entity_t pub_ = 0, sub_ = 0;
  mutable std::mutex mu_;                        // guards writers_
  std::map<std::string, RemoteWriter> writers_;  // by GUID key
};

}  // namespace blf::bus::cyclonedds
