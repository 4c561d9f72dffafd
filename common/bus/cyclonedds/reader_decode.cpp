// Cyclone DDS's decoding at a reader: dds_stream_normalize_data() checks and byte-swaps the
// received payload against the type's ops (the step that refuses a malformed sample), then
// dds_stream_read() fills the idlc C struct, then the conversion into blf::msg.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <sstream>
#include <vector>

#include "bus/reader_decode.hpp"
#include "cdr_codec.hpp"
#include "cyclone_convert.hpp"

namespace blf::fuzz {
namespace {

constexpr std::uint32_t kXcdr1 = 1;  // CDR_ENC_VERSION_1: the project writes XCDR1 only

template <class Msg, class V>
std::optional<std::string> decode(std::span<const std::uint8_t> cdr) {
  // The encapsulation header: 00 00 big endian, 00 01 little endian plain CDR.
  if (cdr.size() < 4 || cdr[0] != 0x00 || (cdr[1] != 0x00 && cdr[1] != 0x01)) return std::nullopt;
  const bool swap = (cdr[1] == 0x01) != (std::endian::native == std::endian::little);
  std::vector<char> data(cdr.begin() + 4, cdr.end());
  const auto size = static_cast<std::uint32_t>(data.size());
  data.push_back(0);  // never a null buffer: Cyclone always has one, if empty
  const std::uint32_t* ops = cyclone::descriptor(static_cast<const Msg*>(nullptr)).m_ops;
  std::uint32_t off = 0;
  if (dds_stream_normalize_data(data.data(), &off, size, swap, kXcdr1, ops) == nullptr)
    return std::nullopt;
  dds_istream_t is{reinterpret_cast<const unsigned char*>(data.data()), size, 0, kXcdr1};
  V v{};
  dds_stream_read(&is, reinterpret_cast<char*>(&v), ops);
  Msg m{};
  cyclone::from_vendor(v, m);
  std::ostringstream row;
  msg::csv_row(m, row);
  return row.str();
}

}  // namespace

std::optional<std::string> cyclone_decode(std::size_t topic, std::span<const std::uint8_t> cdr) {
  std::size_t i = 0;
#define BLF_FUZZ_CYC(Type, Name) \
  if (i++ == topic) return decode<msg::Type, blf_msgs_##Type>(cdr);
  BLF_FOR_EACH_TOPIC(BLF_FUZZ_CYC)
#undef BLF_FUZZ_CYC
  return std::nullopt;
}

}  // namespace blf::fuzz
