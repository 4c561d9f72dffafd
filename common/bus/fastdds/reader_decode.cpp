// Fast DDS's decoding at a reader: the type the seam registers (common/bus/fastdds/cdr_type.hpp,
// around the fastddsgen type support), whose deserialize() the DataReader runs on every received
// payload, then the conversion into blf::msg. (The generated deserialize alone lets a
// BadParamException out on a bad encapsulation header; the seam's type catches it.)
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <sstream>

#include "blf_msgsPubSubTypes.h"
#include "bus/fastdds/cdr_type.hpp"
#include "bus/reader_decode.hpp"
#include "cdr_codec.hpp"
#include "fastdds_convert.hpp"

namespace blf::fuzz {
namespace {

template <class Sample, class PubSub, class Msg>
std::optional<std::string> decode(std::span<const std::uint8_t> cdr) {
  eprosima::fastrtps::rtps::SerializedPayload_t p(static_cast<std::uint32_t>(cdr.size()));
  if (!cdr.empty()) std::memcpy(p.data, cdr.data(), cdr.size());
  p.length = static_cast<std::uint32_t>(cdr.size());
  bus::fastdds_impl::CdrTopicType<PubSub> type;
  bus::fastdds_impl::CdrData<Sample> d;
  if (!type.deserialize(&p, &d)) return std::nullopt;
  Msg m{};
  fastdds::from_vendor(d.sample, m);
  std::ostringstream row;
  msg::csv_row(m, row);
  return row.str();
}

}  // namespace

std::optional<std::string> fastdds_decode(std::size_t topic, std::span<const std::uint8_t> cdr) {
  std::size_t i = 0;
#define BLF_FUZZ_FAST(Type, Name) \
  if (i++ == topic) return decode<::blf_msgs::Type, ::blf_msgs::Type##PubSubType, msg::Type>(cdr);
  BLF_FOR_EACH_TOPIC(BLF_FUZZ_FAST)
#undef BLF_FUZZ_FAST
  return std::nullopt;
}

}  // namespace blf::fuzz
