#pragma once
// Serialisation of MCAP records (little-endian, strings and maps with uint32 byte lengths) and
// bounds-checked parsing of them. Internal to common/mcap: the writer, reader and recover share it.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mcap/mcap_types.hpp"

namespace blf::mcap {

using Bytes = std::vector<std::uint8_t>;
using ByteSpan = std::span<const std::uint8_t>;

// Appends little-endian fields to a byte buffer.
class Encoder {
 public:
  explicit Encoder(Bytes& out) : out_(out) {}
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void str(std::string_view s);  // uint32 length + bytes
  void raw(ByteSpan b) { out_.insert(out_.end(), b.begin(), b.end()); }
  // Opens a record: opcode and a length placeholder; end_record() fills the length in.
  std::size_t begin_record(Op op);
  void end_record(std::size_t begin);
  // A uint32 byte-length placeholder (arrays and maps); end_length() fills it in.
  std::size_t begin_length();
  void end_length(std::size_t begin);

 private:
  void le(std::uint64_t v, int n);
  Bytes& out_;
};

// Reads fields from a span that starts at file offset `base`; every overrun is an McapError that
// names the record and the field.
class Decoder {
 public:
  Decoder(ByteSpan bytes, std::uint64_t base, const char* record)
      : b_(bytes), base_(base), record_(record) {}
  std::uint8_t u8(const char* field) { return static_cast<std::uint8_t>(le(1, field)); }
  std::uint16_t u16(const char* field) { return static_cast<std::uint16_t>(le(2, field)); }
  std::uint32_t u32(const char* field) { return static_cast<std::uint32_t>(le(4, field)); }
  std::uint64_t u64(const char* field) { return le(8, field); }
  std::string str(const char* field);
  ByteSpan bytes(std::uint64_t n, const char* field);
  // A uint32 byte length and a sub-decoder over exactly that many bytes.
  Decoder prefixed(const char* field);
  ByteSpan rest() { return bytes(remaining(), "data"); }
  std::uint64_t remaining() const { return b_.size() - pos_; }
  bool done() const { return pos_ == b_.size(); }
  std::uint64_t offset() const { return base_ + pos_; }
  [[noreturn]] void fail(const std::string& problem) const;

 private:
  std::uint64_t le(int n, const char* field);
  void need(std::uint64_t n, const char* field) const;
  ByteSpan b_;
  std::uint64_t base_;
  const char* record_;
  std::size_t pos_ = 0;
};

// One record inside a buffer: opcode, offset of its opcode byte, content.
struct RecordView {
  std::uint8_t op = 0;
  std::uint64_t offset = 0;
  ByteSpan content;
  std::uint64_t size() const { return kRecordPrefix + content.size(); }
};
// Reads the next record of a buffer of concatenated records; `where` names the buffer in errors.
RecordView next_record(Decoder& d, const char* where);

// Whole records (opcode, length, content).
void put_header(Bytes& out, const Header& h);
void put_schema(Bytes& out, const Schema& s);
void put_channel(Bytes& out, const Channel& c);
void put_message(Bytes& out, std::uint16_t channel_id, std::uint32_t sequence,
                 std::uint64_t log_time, std::uint64_t publish_time, ByteSpan data);
void put_message_index(Bytes& out, const MessageIndex& mi);
void put_chunk_index(Bytes& out, const ChunkIndex& ci);
void put_statistics(Bytes& out, const Statistics& s);
void put_summary_offset(Bytes& out, const SummaryOffset& so);
void put_metadata(Bytes& out, const Metadata& m);
void put_data_end(Bytes& out, std::uint32_t data_section_crc);
// A Chunk record up to and including the records length; the compressed records follow it.
void put_chunk_prefix(Bytes& out, const ChunkHeader& h);

// Record contents (without the 9-byte prefix) starting at file offset `at`.
Header parse_header(ByteSpan content, std::uint64_t at);
Footer parse_footer(ByteSpan content, std::uint64_t at);
Schema parse_schema(ByteSpan content, std::uint64_t at);
Channel parse_channel(ByteSpan content, std::uint64_t at);
Message parse_message(ByteSpan content, std::uint64_t at);
// The chunk header and the (still compressed) records field.
ChunkHeader parse_chunk(ByteSpan content, std::uint64_t at, ByteSpan& records);
MessageIndex parse_message_index(ByteSpan content, std::uint64_t at);
ChunkIndex parse_chunk_index(ByteSpan content, std::uint64_t at);
Statistics parse_statistics(ByteSpan content, std::uint64_t at);
SummaryOffset parse_summary_offset(ByteSpan content, std::uint64_t at);
std::uint32_t parse_data_end(ByteSpan content, std::uint64_t at);
// Attachment: checks its CRC (when non-zero). Metadata: checks its layout.
void check_attachment(ByteSpan content, std::uint64_t at);
Metadata parse_metadata(ByteSpan content, std::uint64_t at);

// Everything after the data records: Data End, the summary section (schemas, channels, chunk
// indexes, statistics, each group listed by a Summary Offset record), the Footer with its
// summary CRC and the closing magic. `data_end_offset` is where the Data End record starts and
// `data_crc` the CRC-32 of every byte before it.
Bytes encode_tail(std::uint64_t data_end_offset, std::uint32_t data_crc,
                  const std::vector<Schema>& schemas, const std::vector<Channel>& channels,
                  const std::vector<ChunkIndex>& chunk_indexes, const Statistics& stats);

}  // namespace blf::mcap
