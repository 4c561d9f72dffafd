#pragma once
// Cyclone DDS backend: the raw CDR endpoints, for recording and replay. Private to the Cyclone
// backend (includes vendor headers); header-only so that the backend stays one translation unit.
//
// Reader: dds_takecdr hands over the received serdata; ddsi_serdata_size / ddsi_serdata_to_ser
// copy its serialized form (4-byte header included, as received: Cyclone keeps the bytes, with
// any trailing padding, and only byte-swaps big-endian data to native order) and
// ddsi_serdata_to_sample decodes it into the idlc struct. The serdata is released at once, so
// nothing taken outlives the call (a serdata must not outlive its sertype, which goes with the
// participant).
//
// Writer: ddsi_serdata_from_ser_iov builds a serdata from the recorded bytes on the topic's
// sertype (it normalizes, i.e. validates, them: NULL if malformed) and dds_writecdr publishes it.
// Cyclone 0.10.2 has no dds_get_entity_sertype (added in 0.11), so the sertype is learnt once per
// writer from a probe: a writer and a reader on a topic of the same type under a name of its own
// ("blf_sertype_probe_<topic>", so that no other endpoint matches or compares QoS with them;
// a partition is not enough, Cyclone reports a partition mismatch as an incompatible QoS) exchange
// one zero sample locally, and the serdata taken carries the sertype. Cyclone interns sertypes by
// type within a domain, so it is the writer's own; the probe topic is kept for the writer's life
// all the same, so the pointer stays valid even if it were not (dds_writecdr would then convert).
#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "bus/bus.hpp"
#include "bus/cyclonedds/endpoints.hpp"
#include "cyclone_convert.hpp"

namespace blf::bus::cyclonedds {

struct SerdataUnref {
  void operator()(ddsi_serdata* d) const { ddsi_serdata_unref(d); }
};
using SerdataPtr = std::unique_ptr<ddsi_serdata, SerdataUnref>;

inline std::int64_t realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// The serialized form of `d`, 4-byte encapsulation header first.
inline void serialized(const ddsi_serdata& d, std::vector<std::uint8_t>& out) {
  out.resize(ddsi_serdata_size(&d));
  ddsi_serdata_to_ser(&d, 0, out.size(), out.data());
}

// The sertype of the topic type `desc` (see the file comment), learnt from `zero` on a probe
// topic created here and returned in `probe_topic` (which keeps the sertype alive; the caller
// deletes it). V is the topic's idlc struct.
template <class V>
const ddsi_sertype* probe_sertype(dds_entity_t pp, const dds_topic_descriptor_t& desc,
                                  const std::string& name, const V& zero,
                                  dds_entity_t& probe_topic) {
  probe_topic = make_topic(pp, desc, ("blf_sertype_probe_" + name).c_str());
  const QosPtr rq = make_qos(QosProfile{}, false), wq = make_qos(QosProfile{}, true);
  const dds_entity_t r = dds_create_reader(pp, probe_topic, rq.get(), nullptr);
  const dds_entity_t w = r < 0 ? r : dds_create_writer(pp, probe_topic, wq.get(), nullptr);
  // Local delivery is synchronous: the sample is in the reader when dds_write returns.
  dds_return_t rc = w < 0 ? w : dds_write(w, &zero);
  ddsi_serdata* taken = nullptr;
  dds_sample_info_t info{};
  if (rc >= 0) rc = dds_takecdr(r, &taken, 1, &info, DDS_ANY_STATE);
  const SerdataPtr d(taken);
  dds_delete(w);
  dds_delete(r);
  if (rc < 0) fail("cannot learn the sertype of", name.c_str(), rc);
  if (rc != 1 || !d || !info.valid_data || d->type == nullptr)
    throw BusError("cyclonedds: cannot learn the sertype of '" + name +
                   "': the local probe sample did not arrive");
  return d->type;
}

// Takes serdata one at a time (oldest first within an instance) until one with valid data, which
// is returned with its `info`; dispose/unregister notifications are dropped. Null when none is
// left.
inline SerdataPtr take_valid_serdata(dds_entity_t reader, const std::string& topic,
                                     dds_sample_info_t& info) {
  for (;;) {
    ddsi_serdata* taken = nullptr;
    info = dds_sample_info_t{};
    const dds_return_t n = dds_takecdr(reader, &taken, 1, &info, DDS_ANY_STATE);
    SerdataPtr d(taken);
    if (n < 0) fail("take failed on", topic.c_str(), n);
    if (n == 0) return nullptr;
    if (info.valid_data && d) return d;
  }
}

template <class T, class V>
class CycCdrReader final : public RawCdrReader, ReaderBase {
 public:
  CycCdrReader(dds_entity_t pp, const std::string& name, const QosProfile& p,
               const EventHandlerPtr& h)
      : ReaderBase(pp, cyclone::descriptor(static_cast<const T*>(nullptr)), name, p, h) {}

  bool take(CdrSample& sample, void* msg) override {
    if (!pending_ && !take_valid()) return false;
    pending_ = false;
    sample.bytes.swap(bytes_);
    sample.source_time_ns = source_ns_;
    sample.reception_time_ns = reception_ns_;
    std::copy_n(writer_guid(publication_).v, 16, sample.writer_guid);
    if (msg != nullptr) cyclone::from_vendor(sample_, *static_cast<T*>(msg));
    return true;
  }
  bool wait(std::chrono::nanoseconds timeout) override {
    if (pending_) return true;
    return pending_ = wait_until(timeout, [this] { return take_valid(); });
  }
  int matched_writers() const override { return matched(); }

 private:
  // Copies the next valid sample into bytes_ and decodes it into sample_; false when none is
  // left.
  bool take_valid() {
    dds_sample_info_t info{};
    const SerdataPtr d = take_valid_serdata(reader_, ctx_.topic, info);
    if (!d) return false;
    reception_ns_ = realtime_ns();
    source_ns_ = info.source_timestamp;
    publication_ = info.publication_handle;
    serialized(*d, bytes_);
    sample_ = V{};
    if (!ddsi_serdata_to_sample(d.get(), &sample_, nullptr, nullptr))
      throw BusError("cyclonedds: cannot decode a sample taken on '" + ctx_.topic + "'");
    return true;
  }

  // The GUID of the writer behind a publication handle, asked of Cyclone once per writer (zeros
  // if it is already gone).
  const dds_guid_t& writer_guid(dds_instance_handle_t h) {
    auto [it, fresh] = guids_.try_emplace(h);
    if (fresh) {
      if (dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader_, h)) {
        it->second = e->key;
        dds_builtintopic_free_endpoint(e);
      }
    }
    return it->second;
  }

  std::vector<std::uint8_t> bytes_;
  V sample_{};
  std::int64_t source_ns_ = 0, reception_ns_ = 0;
  dds_instance_handle_t publication_ = 0;
  std::unordered_map<dds_instance_handle_t, dds_guid_t> guids_;
  bool pending_ = false;
};

template <class T, class V>
class CycCdrWriter final : public RawCdrWriter, WriterBase {
 public:
  CycCdrWriter(dds_entity_t pp, const std::string& name, const QosProfile& p,
               const EventHandlerPtr& h)
      : WriterBase(pp, cyclone::descriptor(static_cast<const T*>(nullptr)), name, p, h) {
    try {
      sertype_ = probe_sertype(pp, cyclone::descriptor(static_cast<const T*>(nullptr)), name, V{},
                               probe_topic_);
    } catch (...) {
      dds_delete(probe_topic_);
      throw;
    }
  }
  ~CycCdrWriter() override { dds_delete(probe_topic_); }  // nothing uses sertype_ any more
  CycCdrWriter(const CycCdrWriter&) = delete;
  CycCdrWriter& operator=(const CycCdrWriter&) = delete;

  void write(std::span<const std::uint8_t> cdr) override {
    // The sertype lives with the topics: not touched once the participant has deleted them.
    const dds_entity_t parent = dds_get_parent(writer_);
    if (parent < 0) fail("write failed on", ctx_.topic.c_str(), parent);
    SerdataPtr d = decode(cdr);
    // dds_writecdr consumes the reference on every path past its entity and argument checks,
    // which pass here (the writer is alive, the serdata not null).
    const dds_return_t rc = dds_writecdr(writer_, d.release());
    if (rc != DDS_RETCODE_OK) fail("write failed on", ctx_.topic.c_str(), rc);
  }
  int matched_readers() const override { return matched(); }
  bool wait_acknowledged(std::chrono::nanoseconds timeout) override {
    return acknowledged(timeout);
  }

 private:
  // A serdata of the recorded bytes, or BusError if they are not a plain CDR (XCDR1) encoding
  // of V. At most the 0..3 bytes padding the sample to a multiple of 4 may follow it.
  SerdataPtr decode(std::span<const std::uint8_t> cdr) const {
    const auto refuse = [&](const std::string& why) {
      throw BusError("cyclonedds: refusing to publish a malformed '" + ctx_.topic +
                     "' payload: " + why);
    };
    if (cdr.size() < 4) refuse("payload of " + std::to_string(cdr.size()) + " bytes has no header");
    if (cdr[0] != 0 || cdr[1] > 1)
      refuse("encapsulation " + std::to_string(cdr[0]) + " " + std::to_string(cdr[1]) +
             " is not plain CDR (00 00 or 00 01)");
    if (cdr.size() > UINT32_MAX / 2) refuse("payload too large");
    ddsrt_iovec_t iov{};
    iov.iov_base = const_cast<std::uint8_t*>(cdr.data());  // only read
    iov.iov_len = static_cast<ddsrt_iov_len_t>(cdr.size());
    SerdataPtr d(ddsi_serdata_from_ser_iov(sertype_, SDK_DATA, 1, &iov, cdr.size()));
    V v{};
    if (!d || !ddsi_serdata_to_sample(d.get(), &v, nullptr, nullptr))
      refuse("does not deserialize as " + std::string(sertype_->type_name));
    // The sample's own size: Cyclone serializes it padded to 4, with the pad count in the low 2
    // bits of the options (header byte 3).
    const SerdataPtr again(ddsi_serdata_from_sample(sertype_, SDK_DATA, &v));
    if (!again) refuse("cannot re-serialize it");
    std::uint8_t header[4] = {};
    ddsi_serdata_to_ser(again.get(), 0, sizeof header, header);
    const std::size_t padded = ddsi_serdata_size(again.get());
    const std::size_t used = padded - (header[3] & 3u);
    if (cdr.size() > padded)
      refuse(std::to_string(cdr.size() - used) + " bytes follow the " + std::to_string(used) +
             "-byte sample");
    return d;
  }

  dds_entity_t probe_topic_ = 0;  // holds sertype_
  const ddsi_sertype* sertype_ = nullptr;
};

}  // namespace blf::bus::cyclonedds
