#pragma once
// Cyclone DDS backend: QoS mapping, the entities every endpoint owns, and the typed endpoints.
// Private to the Cyclone backend (includes the vendor header); header-only so that the backend
// stays one translation unit.
//
// One typed writer/reader class per topic, over the plain struct blf::msg::T and the idlc C
// struct blf_msgs_T. All topic types are fixed-size, so samples live on the stack and
// dds_write/dds_take copy straight from/into them. A reader is used by one thread.
#include <dds/dds.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>

#include "bus/bus.hpp"
#include "bus/cyclonedds/status.hpp"
#include "cyclone_convert.hpp"

namespace blf::bus::cyclonedds {

using Clock = std::chrono::steady_clock;

[[noreturn]] inline void fail(const std::string& what, const char* topic, dds_return_t rc) {
  throw BusError(std::string("cyclonedds: ") + what + " '" + topic + "': " + dds_strretcode(rc));
}

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

// QosProfile -> Cyclone QoS. Writers and readers get the same policies, so a pair built from
// the same profile always matches (and matches a Fast DDS endpoint built from it too).
inline QosPtr make_qos(const QosProfile& p, bool writer) {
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
    // Without this Cyclone keeps 1 sample per instance for late joiners (docs/dds.md; checked: a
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
  // carry across vendors (docs/dds.md), and no service uses it.
  if (writer) dds_qset_writer_data_lifecycle(q.get(), false);
  if (!p.user_data.empty()) dds_qset_userdata(q.get(), p.user_data.data(), p.user_data.size());
  return q;
}

// Topic entity owned by one endpoint (Cyclone allows several per name and participant).
inline dds_entity_t make_topic(dds_entity_t pp, const dds_topic_descriptor_t& desc,
                               const char* name) {
  const dds_entity_t t = dds_create_topic(pp, &desc, name, nullptr, nullptr);
  if (t < 0) fail("cannot create topic", name, t);
  return t;
}

// A topic and a writer on it with the profile's QoS and the status listener.
class WriterBase {
 public:
  WriterBase(dds_entity_t pp, const dds_topic_descriptor_t& desc, const std::string& name,
             const QosProfile& p, const EventHandlerPtr& h)
      : ctx_{name, h} {
    topic_ = make_topic(pp, desc, name.c_str());
    const QosPtr q = make_qos(p, true);
    const ListenerPtr l = make_writer_listener(&ctx_);
    writer_ = dds_create_writer(pp, topic_, q.get(), l.get());
    if (writer_ < 0) {
      const dds_return_t rc = writer_;
      dds_delete(topic_);
      fail("cannot create writer", name.c_str(), rc);
    }
  }
  WriterBase(const WriterBase&) = delete;
  WriterBase& operator=(const WriterBase&) = delete;
  // Errors are ignored: the participant may already have deleted these (it owns them too).
  ~WriterBase() {
    dds_delete(writer_);
    dds_delete(topic_);
  }

  int matched() const {
    dds_publication_matched_status_t st{};
    if (dds_get_publication_matched_status(writer_, &st) != DDS_RETCODE_OK) return 0;
    return static_cast<int>(st.current_count);
  }
  bool acknowledged(std::chrono::nanoseconds timeout) const {
    return dds_wait_for_acks(writer_, static_cast<dds_duration_t>(timeout.count())) ==
           DDS_RETCODE_OK;
  }

 protected:
  ListenerCtx ctx_;  // listener argument: outlives writer_ (deleted first)
  dds_entity_t topic_ = 0;
  dds_entity_t writer_ = 0;
};

// A topic filter function of dds_set_topic_filter_and_arg: the step filter (bus.hpp) on the
// vendor sample V. Runs on Cyclone's receive path, before the sample enters the reader's cache.
template <class V>
bool step_filter(const void* sample, void* arg) {
  const auto* f = static_cast<const StepFilter*>(arg);
  return static_cast<const V*>(sample)->stamp.sim_step % f->stride == f->phase;
}
using TopicFilterFn = bool (*)(const void*, void*);

// A topic, a reader on it, and wait(): a waitset on a read condition over unread samples.
// Samples taken are removed, so every sample in the cache is unread and one already waiting
// triggers it at once. With a `filter_fn`, the reader's own topic entity filters with `filter`
// (set before the reader exists, as Cyclone asks).
class ReaderBase {
 public:
  ReaderBase(dds_entity_t pp, const dds_topic_descriptor_t& desc, const std::string& name,
             const QosProfile& p, const EventHandlerPtr& h, StepFilter filter = {},
             TopicFilterFn filter_fn = nullptr)
      : ctx_{name, h}, filter_(filter) {
    topic_ = make_topic(pp, desc, name.c_str());
    if (filter_fn != nullptr) {
      const dds_return_t rc = dds_set_topic_filter_and_arg(topic_, filter_fn, &filter_);
      if (rc != DDS_RETCODE_OK) {
        dds_delete(topic_);
        fail("cannot set the step filter of", name.c_str(), rc);
      }
    }
    const QosPtr q = make_qos(p, false);
    const ListenerPtr l = make_reader_listener(&ctx_);
    reader_ = dds_create_reader(pp, topic_, q.get(), l.get());
    if (reader_ < 0) {
      const dds_return_t rc = reader_;
      dds_delete(topic_);
      fail("cannot create reader", name.c_str(), rc);
    }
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
  ReaderBase(const ReaderBase&) = delete;
  ReaderBase& operator=(const ReaderBase&) = delete;
  ~ReaderBase() {
    dds_delete(waitset_);
    dds_delete(reader_);
    dds_delete(topic_);
  }

  int matched() const {
    dds_subscription_matched_status_t st{};
    if (dds_get_subscription_matched_status(reader_, &st) != DDS_RETCODE_OK) return 0;
    return static_cast<int>(st.current_count);
  }

 protected:
  // Until `fetch()` (which takes one valid sample and keeps it for the next take(), so that
  // "available" means a valid sample and nothing is read twice) succeeds or the timeout passes.
  template <class F>
  bool wait_until(std::chrono::nanoseconds timeout, F&& fetch) {
    const auto start = Clock::now();
    const auto end =
        timeout > Clock::time_point::max() - start ? Clock::time_point::max() : start + timeout;
    for (;;) {
      if (fetch()) return true;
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

  ListenerCtx ctx_;
  StepFilter filter_;  // the topic filter's argument: outlives the topic (deleted first)
  dds_entity_t topic_ = 0;
  dds_entity_t reader_ = 0;
  dds_entity_t waitset_ = 0;
};

template <class T, class V>
class CycWriter final : public RawWriter, WriterBase {
 public:
  CycWriter(dds_entity_t pp, const std::string& name, const QosProfile& p, const EventHandlerPtr& h)
      : WriterBase(pp, cyclone::descriptor(static_cast<const T*>(nullptr)), name, p, h) {}

  void write(const void* msg) override {
    V v{};
    cyclone::to_vendor(*static_cast<const T*>(msg), v);
    const dds_return_t rc = dds_write(writer_, &v);
    if (rc != DDS_RETCODE_OK) fail("write failed on", ctx_.topic.c_str(), rc);
  }
  int matched_readers() const override { return matched(); }
  bool wait_acknowledged(std::chrono::nanoseconds timeout) override {
    return acknowledged(timeout);
  }
};

template <class T, class V>
class CycReader final : public RawReader, ReaderBase {
 public:
  CycReader(dds_entity_t pp, const std::string& name, const QosProfile& p, const EventHandlerPtr& h,
            StepFilter filter)
      : ReaderBase(pp, cyclone::descriptor(static_cast<const T*>(nullptr)), name, p, h, filter,
                   filter_fn(filter, name)) {}

  bool take(void* msg) override {
    if (!pending_ && !take_valid()) return false;
    pending_ = false;
    cyclone::from_vendor(sample_, *static_cast<T*>(msg));
    return true;
  }
  bool wait(std::chrono::nanoseconds timeout) override {
    if (pending_) return true;
    return pending_ = wait_until(timeout, [this] { return take_valid(); });
  }
  int matched_writers() const override { return matched(); }

 private:
  // Takes samples one at a time (oldest first within an instance) until a valid one lands in
  // sample_ (dispose/unregister notifications are dropped); false when none is left.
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

  static TopicFilterFn filter_fn(StepFilter filter, const std::string& name) {
    check_step_filter(filter, name);
    if (!filter.active()) return nullptr;
    if constexpr (requires(const V& v) { v.stamp.sim_step; }) {
      return &step_filter<V>;
    } else {
      throw BusError("cyclonedds: a step filter on " + name + ", which has no stamp");
    }
  }

  V sample_{};
  bool pending_ = false;
};

}  // namespace blf::bus::cyclonedds
