#pragma once
// Fast DDS backend: endpoints of another system's types (ROS 2; bus.hpp ForeignType,
// docs/ros2.md). Included by participant.cpp only.
//
// Fast DDS needs no generated code for these: a TopicDataType under the ROS type name, unkeyed,
// whose serialize copies the caller's payload (encapsulation header first) and whose deserialize
// copies what arrived. The type is registered once per participant; the remote side sees the
// type name, no key and the QoS, as from a ROS 2 node.
#include <fastdds/dds/topic/TopicDataType.hpp>

#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "bus/fastdds/core.hpp"
#include "bus/fastdds/endpoints.hpp"
#include "bus/fastdds/qos_map.hpp"

namespace blf::bus::fastdds_impl {

struct ForeignData {
  std::span<const std::uint8_t> raw;   // writer: the payload to publish
  std::vector<std::uint8_t> received;  // reader: the payload as received
};

class ForeignTopicType final : public eprosima::fastdds::dds::TopicDataType {
 public:
  // Larger than any payload the mirror writes (an Odometry is 728 bytes).
  static constexpr std::uint32_t kMaxPayload = 64 * 1024;

  explicit ForeignTopicType(const char* type_name) {
    setName(type_name);
    m_typeSize = kMaxPayload;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, frtps::SerializedPayload_t* payload) override {
    const auto& raw = static_cast<ForeignData*>(data)->raw;
    if (raw.size() < 4 || raw.size() > payload->max_size) return false;
    std::memcpy(payload->data, raw.data(), raw.size());
    payload->length = static_cast<std::uint32_t>(raw.size());
    payload->encapsulation = raw[1] == 0 ? CDR_BE : CDR_LE;
    return true;
  }
  bool deserialize(frtps::SerializedPayload_t* payload, void* data) override {
    try {
      static_cast<ForeignData*>(data)->received.assign(payload->data,
                                                       payload->data + payload->length);
      return true;
    } catch (...) {  // never unwind into a Fast DDS thread
      return false;
    }
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    const auto n = static_cast<std::uint32_t>(static_cast<ForeignData*>(data)->raw.size());
    return [n] { return n; };
  }
  void* createData() override { return new ForeignData(); }
  void deleteData(void* data) override { delete static_cast<ForeignData*>(data); }
  bool getKey(void*, frtps::InstanceHandle_t*, bool) override { return false; }
};

// The topic `name` of `type`, created (and the type registered) on first use.
inline dds::Topic* foreign_topic(Core& c, ForeignType type, const std::string& name) {
  std::lock_guard lock(c.mu);
  const char* type_name = foreign_type_name(type);
  if (c.participant->find_type(type_name).empty()) {
    dds::TypeSupport ts(new ForeignTopicType(type_name));
    if (ts.register_type(c.participant) != ReturnCode_t::RETCODE_OK)
      throw BusError(std::string("Fast DDS: cannot register type ") + type_name);
  }
  if (auto it = c.topics.find(name); it != c.topics.end()) {
    if (it->second->get_type_name() != type_name)
      throw BusError("Fast DDS: topic " + name + " already has type " +
                     it->second->get_type_name());
    return it->second;
  }
  dds::Topic* t = c.participant->create_topic(name, type_name, dds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw BusError("Fast DDS: cannot create topic " + name);
  c.topics.emplace(name, t);
  return t;
}

// The QoS of a foreign endpoint: the profile's, never with data sharing (the types are
// unbounded).
template <class Q>
void foreign_qos(Q& q) {
  q.data_sharing().off();
}

class FastForeignWriter final : public RawCdrWriter, WriterBase {
 public:
  FastForeignWriter(std::shared_ptr<Core> core, ForeignType type, const std::string& name,
                    const QosProfile& qos)
      : WriterBase(std::move(core), name) {
    dds::Topic* t = foreign_topic(*core_, type, name);
    dds::DataWriterQos q = writer_qos(*core_->publisher, qos);
    foreign_qos(q);
    w_ = core_->publisher->create_datawriter(t, q, nullptr, dds::StatusMask::none());
    if (w_ == nullptr) throw BusError("Fast DDS: cannot create a writer on " + name);
  }
  void write(std::span<const std::uint8_t> cdr) override {
    if (cdr.size() < 4 || cdr[0] != 0 || cdr[1] > 1)
      throw BusError("Fast DDS: refusing a payload on " + name_ + " without a plain CDR header");
    ForeignData d;
    d.raw = cdr;
    publish(&d);
  }
  int matched_readers() const override { return matched(); }
  bool wait_acknowledged(std::chrono::nanoseconds timeout) override {
    return acknowledged(timeout);
  }
};

class FastForeignReader final : public RawCdrReader, ReaderBase {
 public:
  FastForeignReader(std::shared_ptr<Core> core, ForeignType type, const std::string& name,
                    const QosProfile& qos)
      : ReaderBase(std::move(core)) {
    dds::Topic* t = foreign_topic(*core_, type, name);
    dds::DataReaderQos q = reader_qos(*core_->subscriber, qos);
    foreign_qos(q);
    r_ = core_->subscriber->create_datareader(t, q, nullptr, dds::StatusMask::none());
    if (r_ == nullptr) throw BusError("Fast DDS: cannot create a reader on " + name);
  }
  bool take(CdrSample& sample, void*) override {
    ForeignData d;
    dds::SampleInfo info;
    if (!take_valid(d, info)) return false;
    sample.bytes.swap(d.received);
    sample.reception_time_ns = realtime_ns();
    sample.source_time_ns = info.source_timestamp.to_ns();
    const auto& g = info.sample_identity.writer_guid();
    std::copy_n(g.guidPrefix.value, 12, sample.writer_guid);
    std::copy_n(g.entityId.value, 4, sample.writer_guid + 12);
    return true;
  }
  bool wait(std::chrono::nanoseconds timeout) override { return wait_for(timeout); }
  int matched_writers() const override { return matched(); }
};

}  // namespace blf::bus::fastdds_impl
