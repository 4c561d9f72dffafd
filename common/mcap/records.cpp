#include "mcap/records.hpp"

#include <cstring>

#include "mcap/crc32.hpp"

namespace blf::mcap {

const char* op_name(std::uint8_t op) {
  static constexpr const char* kNames[] = {
      "invalid (0x00)",   "Header",     "Footer",        "Schema",         "Channel",
      "Message",          "Chunk",      "Message Index", "Chunk Index",    "Attachment",
      "Attachment Index", "Statistics", "Metadata",      "Metadata Index", "Summary Offset",
      "Data End"};
  if (op < sizeof(kNames) / sizeof(kNames[0])) return kNames[op];
  return op >= 0x80 ? "application-defined" : "unknown";
}

McapError::McapError(std::uint64_t offset, const std::string& problem)
    : std::runtime_error("MCAP error at offset " + std::to_string(offset) + ": " + problem),
      offset_(offset),
      problem_(problem) {}

void Encoder::le(std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

void Encoder::str(std::string_view s) {
  u32(static_cast<std::uint32_t>(s.size()));
  out_.insert(out_.end(), s.begin(), s.end());
}

std::size_t Encoder::begin_record(Op op) {
  const std::size_t at = out_.size();
  u8(static_cast<std::uint8_t>(op));
  u64(0);
  return at;
}

void Encoder::end_record(std::size_t begin) {
  const std::uint64_t len = out_.size() - begin - kRecordPrefix;
  for (int i = 0; i < 8; ++i) out_[begin + 1 + i] = static_cast<std::uint8_t>(len >> (8 * i));
}

std::size_t Encoder::begin_length() {
  const std::size_t at = out_.size();
  u32(0);
  return at;
}

void Encoder::end_length(std::size_t begin) {
  const std::uint64_t len = out_.size() - begin - 4;
  for (int i = 0; i < 4; ++i) out_[begin + i] = static_cast<std::uint8_t>(len >> (8 * i));
}

void Decoder::fail(const std::string& problem) const {
  throw McapError(offset(), std::string(record_) + " record: " + problem);
}

void Decoder::need(std::uint64_t n, const char* field) const {
  if (n > remaining())
    fail("field '" + std::string(field) + "' needs " + std::to_string(n) + " bytes but only " +
         std::to_string(remaining()) + " remain in the record");
}

std::uint64_t Decoder::le(int n, const char* field) {
  need(static_cast<std::uint64_t>(n), field);
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(b_[pos_ + i]) << (8 * i);
  pos_ += static_cast<std::size_t>(n);
  return v;
}

ByteSpan Decoder::bytes(std::uint64_t n, const char* field) {
  need(n, field);
  const ByteSpan s = b_.subspan(pos_, static_cast<std::size_t>(n));
  pos_ += static_cast<std::size_t>(n);
  return s;
}

std::string Decoder::str(const char* field) {
  const std::uint32_t n = u32(field);
  const ByteSpan s = bytes(n, field);
  return std::string(s.begin(), s.end());
}

Decoder Decoder::prefixed(const char* field) {
  const std::uint32_t n = u32(field);
  const std::uint64_t at = offset();
  return Decoder(bytes(n, field), at, record_);
}

RecordView next_record(Decoder& d, const char* where) {
  RecordView r;
  r.offset = d.offset();
  if (d.remaining() < kRecordPrefix)
    throw McapError(r.offset, std::string("truncated record in ") + where + ": " +
                                  std::to_string(d.remaining()) + " bytes left, a record needs 9");
  r.op = d.u8("opcode");
  const std::uint64_t len = d.u64("length");
  if (r.op == 0) throw McapError(r.offset, std::string("invalid opcode 0x00 in ") + where);
  if (len > d.remaining())
    throw McapError(r.offset, std::string(op_name(r.op)) + " record in " + where +
                                  " declares length " + std::to_string(len) + " but only " +
                                  std::to_string(d.remaining()) + " bytes remain");
  r.content = d.bytes(len, "content");
  return r;
}

// ---- writing ----

void put_header(Bytes& out, const Header& h) {
  Encoder e(out);
  const auto r = e.begin_record(Op::kHeader);
  e.str(h.profile);
  e.str(h.library);
  e.end_record(r);
}

void put_schema(Bytes& out, const Schema& s) {
  Encoder e(out);
  const auto r = e.begin_record(Op::kSchema);
  e.u16(s.id);
  e.str(s.name);
  e.str(s.encoding);
  e.u32(static_cast<std::uint32_t>(s.data.size()));
  e.raw(s.data);
  e.end_record(r);
}

namespace {
// A Map<string, string>: its byte length, then each key and value.
void put_string_map(Encoder& e, const std::map<std::string, std::string>& map) {
  const auto m = e.begin_length();
  for (const auto& [k, v] : map) {
    e.str(k);
    e.str(v);
  }
  e.end_length(m);
}
}  // namespace

void put_metadata(Bytes& out, const Metadata& md) {
  Encoder e(out);
  const auto r = e.begin_record(Op::kMetadata);
  e.str(md.name);
  put_string_map(e, md.metadata);
  e.end_record(r);
}

void put_channel(Bytes& out, const Channel& c) {
  Encoder e(out);
  const auto r = e.begin_record(Op::kChannel);
  e.u16(c.id);
  e.u16(c.schema_id);
  e.str(c.topic);
  e.str(c.message_encoding);
  put_string_map(e, c.metadata);
  e.end_record(r);
}

void put_message(Bytes& out, std::uint16_t channel_id, std::uint32_t sequence,
                 std::uint64_t log_time, std::uint64_t publish_time, ByteSpan data) {
  Encoder e(out);
  const auto r = e.begin_record(Op::kMessage);
  e.u16(channel_id);
  e.u32(sequence);
  e.u64(log_time);
  e.u64(publish_time);
  e.raw(data);
  e.end_record(r);
}

void put_message_index(Bytes& out, const MessageIndex& mi) {
  Encoder e(out);
  const auto r = e.begin_record(Op::kMessageIndex);
  e.u16(mi.channel_id);
  e.u32(static_cast<std::uint32_t>(mi.entries.size() * 16));
  for (const auto& en : mi.entries) {
    e.u64(en.log_time);
    e.u64(en.offset);
  }
  e.end_record(r);
}

void put_chunk_index(Bytes& out, const ChunkIndex& ci) {
  Encoder e(out);
  const auto r = e.begin_record(Op::kChunkIndex);
  e.u64(ci.message_start_time);
  e.u64(ci.message_end_time);
  e.u64(ci.chunk_start_offset);
  e.u64(ci.chunk_length);
  e.u32(static_cast<std::uint32_t>(ci.message_index_offsets.size() * 10));
  for (const auto& [ch, off] : ci.message_index_offsets) {
    e.u16(ch);
    e.u64(off);
  }
  e.u64(ci.message_index_length);
  e.str(ci.compression);
  e.u64(ci.compressed_size);
  e.u64(ci.uncompressed_size);
  e.end_record(r);
}

void put_statistics(Bytes& out, const Statistics& s) {
  Encoder e(out);
  const auto r = e.begin_record(Op::kStatistics);
  e.u64(s.message_count);
  e.u16(s.schema_count);
  e.u32(s.channel_count);
  e.u32(s.attachment_count);
  e.u32(s.metadata_count);
  e.u32(s.chunk_count);
  e.u64(s.message_start_time);
  e.u64(s.message_end_time);
  e.u32(static_cast<std::uint32_t>(s.channel_message_counts.size() * 10));
  for (const auto& [ch, n] : s.channel_message_counts) {
    e.u16(ch);
    e.u64(n);
  }
  e.end_record(r);
}

void put_summary_offset(Bytes& out, const SummaryOffset& so) {
  Encoder e(out);
  const auto r = e.begin_record(Op::kSummaryOffset);
  e.u8(so.group_opcode);
  e.u64(so.group_start);
  e.u64(so.group_length);
  e.end_record(r);
}

void put_data_end(Bytes& out, std::uint32_t data_section_crc) {
  Encoder e(out);
  const auto r = e.begin_record(Op::kDataEnd);
  e.u32(data_section_crc);
  e.end_record(r);
}

void put_chunk_prefix(Bytes& out, const ChunkHeader& h) {
  Encoder e(out);
  e.u8(static_cast<std::uint8_t>(Op::kChunk));
  e.u64(8 + 8 + 8 + 4 + 4 + h.compression.size() + 8 + h.compressed_size);
  e.u64(h.message_start_time);
  e.u64(h.message_end_time);
  e.u64(h.uncompressed_size);
  e.u32(h.uncompressed_crc);
  e.str(h.compression);
  e.u64(h.compressed_size);
}

Bytes encode_tail(std::uint64_t data_end_offset, std::uint32_t data_crc,
                  const std::vector<Schema>& schemas, const std::vector<Channel>& channels,
                  const std::vector<ChunkIndex>& chunk_indexes, const Statistics& stats) {
  Bytes out;
  put_data_end(out, data_crc);
  const std::size_t summary_begin = out.size();
  std::vector<SummaryOffset> groups;
  auto group = [&](Op op, auto&& emit) {
    const std::size_t b = out.size();
    emit();
    if (out.size() > b)
      groups.push_back({static_cast<std::uint8_t>(op), data_end_offset + b, out.size() - b});
  };
  group(Op::kSchema, [&] {
    for (const auto& s : schemas) put_schema(out, s);
  });
  group(Op::kChannel, [&] {
    for (const auto& c : channels) put_channel(out, c);
  });
  group(Op::kChunkIndex, [&] {
    for (const auto& ci : chunk_indexes) put_chunk_index(out, ci);
  });
  group(Op::kStatistics, [&] { put_statistics(out, stats); });
  const std::size_t offsets_begin = out.size();
  for (const auto& g : groups) put_summary_offset(out, g);

  Encoder e(out);
  e.u8(static_cast<std::uint8_t>(Op::kFooter));
  e.u64(kFooterContent);
  e.u64(data_end_offset + summary_begin);
  e.u64(groups.empty() ? 0 : data_end_offset + offsets_begin);
  // summary_crc: from the first summary byte through the footer's summary_offset_start field.
  e.u32(crc32(ByteSpan(out).subspan(summary_begin)));
  e.raw(kMagic);
  return out;
}

}  // namespace blf::mcap
