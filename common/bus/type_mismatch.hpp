#pragma once
// Type-mismatch bookkeeping shared by both backends (vendor-neutral, header-only, internal to
// common/bus). A backend feeds it the topic names and type names of its own endpoints and the
// remote endpoints its discovery reports; it answers with the kTypeMismatch events to emit.
//
// A mismatch is a remote endpoint (writer or reader, of another participant) on a topic name
// this participant has had an endpoint on, with a type name different from the local one. Each
// (remote endpoint, local type) pair is reported once, whichever became known first: remote
// endpoints are remembered until discovery removes them, so a local endpoint created later is
// still checked against them.
//
// Thread-safe. The mutex guards bookkeeping only: no middleware call and no EventHandler runs
// under it (the backends emit the returned events after the call), so discovery callbacks that
// Cyclone runs synchronously in the thread creating an endpoint cannot deadlock on it.
#include <cstdint>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "bus/bus.hpp"

namespace blf::bus::detail {

class TypeMismatchTracker {
 public:
  // `key` identifies a remote endpoint (its GUID bytes); `writer` says which kind it is.
  struct Remote {
    bool writer = false;
    std::string topic;
    std::string type;
  };

  // A local endpoint on `topic` of type `type`: the events for the remote endpoints already known.
  std::vector<Event> add_local(std::string_view topic, std::string_view type) {
    std::lock_guard lock(mu_);
    const std::string t(topic), ty(type);
    std::vector<Event> out;
    if (!local_[t].insert(ty).second) return out;  // this (topic, type) was already checked
    for (const auto& [key, r] : remote_)
      if (r.topic == t) check(key, r, ty, out);
    return out;
  }

  // A remote endpoint discovered (or its QoS changed): the events it causes.
  std::vector<Event> add_remote(const std::string& key, Remote r) {
    std::lock_guard lock(mu_);
    std::vector<Event> out;
    const auto it = remote_.insert_or_assign(key, std::move(r)).first;
    if (const auto l = local_.find(it->second.topic); l != local_.end())
      for (const auto& ty : l->second) check(key, it->second, ty, out);
    return out;
  }

  // A remote endpoint removed by discovery (a GUID is never reused, so this only bounds memory).
  void remove_remote(const std::string& key) {
    std::lock_guard lock(mu_);
    remote_.erase(key);
    for (auto it = reported_.lower_bound({key, {}}); it != reported_.end() && it->first == key;)
      it = reported_.erase(it);
  }

 private:
  // Caller holds mu_.
  void check(const std::string& key, const Remote& r, const std::string& local_type,
             std::vector<Event>& out) {
    if (r.type == local_type || !reported_.emplace(key, local_type).second) return;
    out.push_back(Event{EventKind::kTypeMismatch, r.topic,
                        std::string(r.writer ? "remote writer" : "remote reader") + " type " +
                            r.type + ", local type " + local_type,
                        ++total_, -1, std::string()});
  }

  std::mutex mu_;
  std::map<std::string, std::set<std::string>> local_;      // topic name -> local type names
  std::map<std::string, Remote> remote_;                    // remote endpoint key -> what it is
  std::set<std::pair<std::string, std::string>> reported_;  // (remote key, local type)
  std::int64_t total_ = 0;                                  // mismatches reported so far
};

}  // namespace blf::bus::detail
