#pragma once
// Fast DDS backend: the typed endpoints (blf::msg structs) and the raw CDR endpoints (recording
// and replay), all over the one registered type of cdr_type.hpp. Included by participant.cpp
// only. write() and take() keep no shared scratch state: each call has its own data object.
#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "bus/bus.hpp"
#include "bus/fastdds/core.hpp"
#include "fastdds_convert.hpp"

namespace blf::bus::fastdds_impl {

namespace dds = eprosima::fastdds::dds;

inline std::int64_t realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// What every writer shares: the DataWriter and its lifetime.
class WriterBase {
 public:
  WriterBase(std::shared_ptr<Core> core, std::string name) noexcept
      : core_(std::move(core)), name_(std::move(name)) {}
  ~WriterBase() {
    if (w_ != nullptr) core_->publisher->delete_datawriter(w_);
  }
  WriterBase(const WriterBase&) = delete;
  WriterBase& operator=(const WriterBase&) = delete;

  int matched() const {
    dds::PublicationMatchedStatus s;
    return w_->get_publication_matched_status(s) == ReturnCode_t::RETCODE_OK ? s.current_count : 0;
  }
  void publish(void* data) {
    if (w_->write(data, dds::HANDLE_NIL) != ReturnCode_t::RETCODE_OK)
      throw BusError("Fast DDS: write failed on " + name_);
  }
  bool acknowledged(std::chrono::nanoseconds timeout) {
    const auto s = std::chrono::duration_cast<std::chrono::seconds>(timeout);
    const eprosima::fastrtps::Duration_t d(static_cast<std::int32_t>(s.count()),
                                           static_cast<std::uint32_t>((timeout - s).count()));
    return w_->wait_for_acknowledgments(d) == ReturnCode_t::RETCODE_OK;
  }

 protected:
  std::shared_ptr<Core> core_;
  const std::string name_;
  dds::DataWriter* w_ = nullptr;  // set by the derived constructor
};

// What every reader shares: the DataReader, its lifetime, wait and the matched count.
class ReaderBase {
 public:
  explicit ReaderBase(std::shared_ptr<Core> core) noexcept : core_(std::move(core)) {}
  ~ReaderBase() {
    if (waitset_ != nullptr) waitset_->detach_condition(r_->get_statuscondition());
    if (r_ != nullptr) core_->subscriber->delete_datareader(r_);
  }
  ReaderBase(const ReaderBase&) = delete;
  ReaderBase& operator=(const ReaderBase&) = delete;

  bool wait_for(std::chrono::nanoseconds timeout) {
    if (waitset_ == nullptr) return r_->wait_for_unread_message(to_duration(timeout));
    if (r_->get_unread_count() > 0) return true;
    dds::ConditionSeq active;
    waitset_->wait(active, to_duration(timeout));
    return r_->get_unread_count() > 0;
  }
  int matched() const {
    dds::SubscriptionMatchedStatus s;
    return r_->get_subscription_matched_status(s) == ReturnCode_t::RETCODE_OK ? s.current_count : 0;
  }

  // The next unread valid sample (oldest first within an instance) into `d`; dispose/unregister
  // infos, which carry no data, are consumed and skipped.
  template <class Data>
  bool take_valid(Data& d, dds::SampleInfo& info) {
    while (r_->take_next_sample(&d, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) return true;
    return false;
  }

 protected:
  // A step-filtered reader waits for DATA_AVAILABLE, which only a sample that enters its history
  // raises: wait_for_unread_message also wakes for each sample the filter dropped (measured:
  // docs/dds.md, "Step filters").
  void wait_on_data_available() {
    dds::StatusCondition& c = r_->get_statuscondition();
    c.set_enabled_statuses(dds::StatusMask::data_available());
    waitset_ = std::make_unique<dds::WaitSet>();
    if (waitset_->attach_condition(c) != ReturnCode_t::RETCODE_OK)
      throw BusError("Fast DDS: cannot wait on a filtered reader");
  }

  std::shared_ptr<Core> core_;
  dds::DataReader* r_ = nullptr;  // set by the derived constructor
  std::unique_ptr<dds::WaitSet> waitset_;
};

template <class Msg>
class FastWriter final : public RawWriter, WriterBase {
 public:
  FastWriter(std::shared_ptr<Core> core, std::string name, const QosProfile& qos)
      : WriterBase(std::move(core), std::move(name)) {
    w_ = core_->make_writer<Msg>(name_, qos);
  }

  void write(const void* msg) override {
    typename FastTypes<Msg>::Data d;
    fastdds::to_vendor(*static_cast<const Msg*>(msg), d.sample);
    publish(&d);
  }
  int matched_readers() const override { return matched(); }
  bool wait_acknowledged(std::chrono::nanoseconds timeout) override {
    return acknowledged(timeout);
  }
};

template <class Msg>
class FastReader final : public RawReader, ReaderBase {
 public:
  FastReader(std::shared_ptr<Core> core, const std::string& name, const QosProfile& qos,
             StepFilter filter)
      : ReaderBase(std::move(core)) {
    r_ = core_->make_reader<Msg>(name, qos, filter);
    if (filter.active()) wait_on_data_available();
  }

  bool take(void* msg) override {
    typename FastTypes<Msg>::Data d;
    dds::SampleInfo info;
    if (!take_valid(d, info)) return false;
    fastdds::from_vendor(d.sample, *static_cast<Msg*>(msg));
    return true;
  }
  bool wait(std::chrono::nanoseconds timeout) override { return wait_for(timeout); }
  int matched_writers() const override { return matched(); }
};

// Recording: the payload bytes as received (the registered type copies them in deserialize),
// plus the decoded struct.
template <class Msg>
class FastCdrReader final : public RawCdrReader, ReaderBase {
 public:
  FastCdrReader(std::shared_ptr<Core> core, const std::string& name, const QosProfile& qos)
      : ReaderBase(std::move(core)) {
    r_ = core_->make_reader<Msg>(name, qos);
  }

  bool take(CdrSample& sample, void* msg) override {
    typename FastTypes<Msg>::Data d;
    d.capture = &sample.bytes;
    dds::SampleInfo info;
    if (!take_valid(d, info)) return false;
    sample.reception_time_ns = realtime_ns();
    sample.source_time_ns = info.source_timestamp.to_ns();
    const auto& g = info.sample_identity.writer_guid();
    std::copy_n(g.guidPrefix.value, 12, sample.writer_guid);
    std::copy_n(g.entityId.value, 4, sample.writer_guid + 12);
    if (msg != nullptr) fastdds::from_vendor(d.sample, *static_cast<Msg*>(msg));
    return true;
  }
  bool wait(std::chrono::nanoseconds timeout) override { return wait_for(timeout); }
  int matched_writers() const override { return matched(); }
};

// Replay: the recorded bytes go into the payload unchanged, after they decode as the topic's
// type (which also gives Fast DDS the sample's instance).
template <class Msg>
class FastCdrWriter final : public RawCdrWriter, WriterBase {
 public:
  FastCdrWriter(std::shared_ptr<Core> core, std::string name, const QosProfile& qos)
      : WriterBase(std::move(core), std::move(name)) {
    w_ = core_->make_writer<Msg>(name_, qos);
  }

  void write(std::span<const std::uint8_t> cdr) override {
    typename FastTypes<Msg>::Data d;
    if (const std::string why = decode_cdr(cdr, d.sample); !why.empty())
      throw BusError("Fast DDS: refusing to publish a malformed " + name_ + " payload: " + why);
    d.raw = cdr;
    publish(&d);
  }
  int matched_readers() const override { return matched(); }
  bool wait_acknowledged(std::chrono::nanoseconds timeout) override {
    return acknowledged(timeout);
  }
};

}  // namespace blf::bus::fastdds_impl
