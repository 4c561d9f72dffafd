#pragma once
// Cyclone DDS backend: endpoints of another system's types (ROS 2; bus.hpp ForeignType,
// docs/ros2.md). Private to the Cyclone backend; header-only, as the other endpoint headers.
//
// The raw CDR endpoints of cdr_endpoints.hpp, on the idlc descriptors of idl/ros2_msgs.idl: the
// writer learns the type's sertype from the same local probe (a zero sample whose strings are
// empty) and publishes the caller's bytes with dds_writecdr after ddsi_serdata_from_ser_iov has
// validated them; the reader hands over what arrived. No sample is converted to a struct.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <span>
#include <string>

#include "bus/bus.hpp"
#include "bus/cyclonedds/cdr_endpoints.hpp"
#include "bus/cyclonedds/endpoints.hpp"
#include "ros2_msgs.h"

namespace blf::bus::cyclonedds {

inline const dds_topic_descriptor_t& foreign_descriptor(ForeignType t) {
  switch (t) {
    case ForeignType::kRos2Odometry:
      return nav_msgs_msg_dds__Odometry__desc;
    case ForeignType::kRos2PoseStamped:
      return geometry_msgs_msg_dds__PoseStamped__desc;
    case ForeignType::kRos2MarkerArray:
      return visualization_msgs_msg_dds__MarkerArray__desc;
  }
  throw BusError("cyclonedds: unknown foreign type");
}

// The probe's zero sample of each type, with empty (not null) strings.
template <class V>
V zero_sample();
template <>
inline nav_msgs_msg_dds__Odometry_ zero_sample() {
  nav_msgs_msg_dds__Odometry_ v{};
  v.header.frame_id = const_cast<char*>("");
  v.child_frame_id = const_cast<char*>("");
  return v;
}
template <>
inline geometry_msgs_msg_dds__PoseStamped_ zero_sample() {
  geometry_msgs_msg_dds__PoseStamped_ v{};
  v.header.frame_id = const_cast<char*>("");
  return v;
}
template <>
inline visualization_msgs_msg_dds__MarkerArray_ zero_sample() {
  return visualization_msgs_msg_dds__MarkerArray_{};  // no markers
}

template <class V>
class CycForeignWriter final : public RawCdrWriter, WriterBase {
 public:
  CycForeignWriter(dds_entity_t pp, ForeignType type, const std::string& name, const QosProfile& p,
                   const EventHandlerPtr& h)
      : WriterBase(pp, foreign_descriptor(type), name, p, h) {
    try {
      sertype_ = probe_sertype(pp, foreign_descriptor(type), name, zero_sample<V>(), probe_topic_);
    } catch (...) {
      dds_delete(probe_topic_);
      throw;
    }
  }
  ~CycForeignWriter() override { dds_delete(probe_topic_); }
  CycForeignWriter(const CycForeignWriter&) = delete;
  CycForeignWriter& operator=(const CycForeignWriter&) = delete;

  void write(std::span<const std::uint8_t> cdr) override {
    if (cdr.size() < 4 || cdr[0] != 0 || cdr[1] > 1 || cdr.size() > UINT32_MAX / 2)
      throw BusError("cyclonedds: refusing a payload on '" + ctx_.topic +
                     "' without a plain CDR header");
    ddsrt_iovec_t iov{};
    iov.iov_base = const_cast<std::uint8_t*>(cdr.data());  // only read
    iov.iov_len = static_cast<ddsrt_iov_len_t>(cdr.size());
    SerdataPtr d(ddsi_serdata_from_ser_iov(sertype_, SDK_DATA, 1, &iov, cdr.size()));
    if (!d)
      throw BusError("cyclonedds: refusing a malformed payload on '" + ctx_.topic + "' (not a " +
                     sertype_->type_name + ")");
    const dds_return_t rc = dds_writecdr(writer_, d.release());
    if (rc != DDS_RETCODE_OK) fail("write failed on", ctx_.topic.c_str(), rc);
  }
  int matched_readers() const override { return matched(); }
  bool wait_acknowledged(std::chrono::nanoseconds timeout) override {
    return acknowledged(timeout);
  }

 private:
  dds_entity_t probe_topic_ = 0;  // holds sertype_
  const ddsi_sertype* sertype_ = nullptr;
};

class CycForeignReader final : public RawCdrReader, ReaderBase {
 public:
  CycForeignReader(dds_entity_t pp, ForeignType type, const std::string& name, const QosProfile& p,
                   const EventHandlerPtr& h)
      : ReaderBase(pp, foreign_descriptor(type), name, p, h) {}

  bool take(CdrSample& sample, void*) override {
    if (!pending_ && !take_valid()) return false;
    pending_ = false;
    sample.bytes.swap(bytes_);
    sample.source_time_ns = source_ns_;
    sample.reception_time_ns = reception_ns_;
    std::fill(std::begin(sample.writer_guid), std::end(sample.writer_guid), 0);
    return true;
  }
  bool wait(std::chrono::nanoseconds timeout) override {
    if (pending_) return true;
    return pending_ = wait_until(timeout, [this] { return take_valid(); });
  }
  int matched_writers() const override { return matched(); }

 private:
  bool take_valid() {
    dds_sample_info_t info{};
    const SerdataPtr d = take_valid_serdata(reader_, ctx_.topic, info);
    if (!d) return false;
    reception_ns_ = realtime_ns();
    source_ns_ = info.source_timestamp;
    serialized(*d, bytes_);
    return true;
  }

  std::vector<std::uint8_t> bytes_;
  std::int64_t source_ns_ = 0, reception_ns_ = 0;
  bool pending_ = false;
};

}  // namespace blf::bus::cyclonedds
