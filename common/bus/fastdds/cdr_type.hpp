#pragma once
// Fast DDS backend: the one TopicDataType registered per topic type, serving both the typed
// endpoints and the raw CDR endpoints (recording and replay). Included by participant.cpp only.
//
// Why one type for both: a Fast DDS participant holds one registered type per type name, and a
// second TopicDataType under the generated name is refused (register_type: "another type with
// the same name"). A recorder publishes its ServiceStatus typed and records every topic raw, and
// blf_rec paces itself on a raw reader while replaying, all in one participant; a second
// participant per raw use would cost discovery and a participant id (Fast DDS never reuses one in
// a process, and ids beyond maxInitialPeersRange never find each other). So the participant
// registers CdrTopicType<PubSub> instead of the generated PubSub, under the generated name, with
// the generated key-ness, maximum size, bounded-ness and getKey: the wire, the matching and the
// instances are exactly those of the generated type.
//
// Its data object is CdrData: the generated sample plus two optional raw-byte channels set by the
// endpoint on its own object (never on shared state, so no locking):
// - `capture` (readers): deserialize first copies payload->data[0, length) into it, then
//   delegates to the generated deserialize;
// - `raw` (writers): serialize copies these recorded bytes into the payload unchanged; the writer
//   decodes them into `sample` first (decode_cdr), which also gives getKey the right instance.
// With neither set, the type is the generated one plus one branch.
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include <cstdint>
#include <cstring>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace blf::bus::fastdds_impl {

namespace frtps = eprosima::fastrtps::rtps;

template <class Sample>
struct CdrData {
  Sample sample{};
  std::span<const std::uint8_t> raw;             // writer: publish these bytes as they are
  std::vector<std::uint8_t>* capture = nullptr;  // reader: receives the payload as received
};

// Decodes a serialized payload (with its encapsulation header) into `out`; "" if it is a
// well-formed plain CDR (XCDR1) encoding of Sample, else why not. At most the 0..3 bytes that pad
// the sample to a multiple of 4 may follow it (both vendors may send them).
template <class Sample>
std::string decode_cdr(std::span<const std::uint8_t> b, Sample& out) {
  if (b.size() < 4) return "payload of " + std::to_string(b.size()) + " bytes has no header";
  if (b[0] != 0 || b[1] > 1)
    return "encapsulation " + std::to_string(b[0]) + " " + std::to_string(b[1]) +
           " is not plain CDR (00 00 or 00 01)";
  try {
    // Cdr only reads from a buffer it deserializes (the cast drops const for its interface).
    eprosima::fastcdr::FastBuffer buffer(
        reinterpret_cast<char*>(const_cast<std::uint8_t*>(b.data())), b.size());
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN,
                               eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();
    out.deserialize(cdr);
    const std::size_t used = cdr.getSerializedDataLength();  // header included
    if (b.size() > (used + 3) / 4 * 4)
      return std::to_string(b.size() - used) + " bytes follow the " + std::to_string(used) +
             "-byte sample";
  } catch (const eprosima::fastcdr::exception::Exception& e) {
    return std::string("does not deserialize: ") + e.what();
  } catch (const std::exception& e) {
    return std::string("does not deserialize: ") + e.what();
  }
  return {};
}

template <class PubSub>
class CdrTopicType final : public eprosima::fastdds::dds::TopicDataType {
 public:
  using Sample = typename PubSub::type;
  using Data = CdrData<Sample>;

  CdrTopicType() {
    setName(inner_.getName());
    m_typeSize = inner_.m_typeSize;
    m_isGetKeyDefined = inner_.m_isGetKeyDefined;
    auto_fill_type_object(inner_.auto_fill_type_object());
    auto_fill_type_information(inner_.auto_fill_type_information());
    type_identifier(inner_.type_identifier());
    type_object(inner_.type_object());
    type_information(inner_.type_information());
  }

  bool serialize(void* data, frtps::SerializedPayload_t* payload) override {
    auto* d = static_cast<Data*>(data);
    if (d->raw.empty()) return inner_.serialize(&d->sample, payload);
    if (d->raw.size() > payload->max_size) return false;
    std::memcpy(payload->data, d->raw.data(), d->raw.size());
    payload->length = static_cast<std::uint32_t>(d->raw.size());
    payload->encapsulation = d->raw[1] == 0 ? CDR_BE : CDR_LE;
    return true;
  }

  // Also called on Fast DDS threads (keyed topics without a key hash), on an object of
  // createData() (no capture). Never throws into Fast DDS: a malformed payload is just refused.
  bool deserialize(frtps::SerializedPayload_t* payload, void* data) override {
    auto* d = static_cast<Data*>(data);
    try {
      if (d->capture != nullptr) d->capture->assign(payload->data, payload->data + payload->length);
      return inner_.deserialize(payload, &d->sample);
    } catch (...) {
      return false;
    }
  }

  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    auto* d = static_cast<Data*>(data);
    if (d->raw.empty()) return inner_.getSerializedSizeProvider(&d->sample);
    const auto n = static_cast<std::uint32_t>(d->raw.size());
    return [n] { return n; };
  }

  bool getKey(void* data, frtps::InstanceHandle_t* handle, bool force_md5) override {
    return inner_.getKey(&static_cast<Data*>(data)->sample, handle, force_md5);
  }

  void* createData() override { return new Data(); }
  void deleteData(void* data) override { delete static_cast<Data*>(data); }

  // Bounded like the generated type (same maximum size). Not plain: the data object is not the
  // wire layout (nothing here uses loans or data sharing, which is off).
  bool is_bounded() const override { return inner_.is_bounded(); }

 private:
  // Its getKey uses a key buffer of its own, shared by this type's endpoints in the participant,
  // exactly as when the generated type itself was registered.
  PubSub inner_;
};

}  // namespace blf::bus::fastdds_impl
