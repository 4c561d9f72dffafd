// Parsing of MCAP record contents. Fields are read in specification order; bytes after the known
// fields are ignored (records may be extended), except where a field runs to the record's end.
#include <string>

#include "mcap/crc32.hpp"
#include "mcap/records.hpp"

namespace blf::mcap {
namespace {

std::map<std::string, std::string> string_map(Decoder& d, const char* field) {
  Decoder m = d.prefixed(field);
  std::map<std::string, std::string> out;
  while (!m.done()) {
    const std::uint64_t at = m.offset();
    std::string k = m.str("metadata key");
    std::string v = m.str("metadata value");
    if (!out.emplace(std::move(k), std::move(v)).second)
      throw McapError(at, std::string("duplicate key in ") + field);
  }
  return out;
}

std::map<std::uint16_t, std::uint64_t> id_map(Decoder& d, const char* field) {
  Decoder m = d.prefixed(field);
  if (m.remaining() % 10 != 0)
    m.fail(std::string(field) + " length " + std::to_string(m.remaining()) +
           " is not a multiple of 10");
  std::map<std::uint16_t, std::uint64_t> out;
  while (!m.done()) {
    const std::uint64_t at = m.offset();
    const std::uint16_t k = m.u16("map key");
    if (!out.emplace(k, m.u64("map value")).second)
      throw McapError(at,
                      std::string("duplicate channel id ") + std::to_string(k) + " in " + field);
  }
  return out;
}

}  // namespace

Header parse_header(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Header");
  Header h;
  h.profile = d.str("profile");
  h.library = d.str("library");
  return h;
}

Footer parse_footer(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Footer");
  Footer f;
  f.summary_start = d.u64("summary_start");
  f.summary_offset_start = d.u64("summary_offset_start");
  f.summary_crc = d.u32("summary_crc");
  if (!d.done()) d.fail("has " + std::to_string(d.remaining()) + " bytes past summary_crc");
  return f;
}

Schema parse_schema(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Schema");
  Schema s;
  s.id = d.u16("id");
  s.name = d.str("name");
  s.encoding = d.str("encoding");
  const std::uint32_t n = d.u32("data length");
  const ByteSpan data = d.bytes(n, "data");
  s.data.assign(data.begin(), data.end());
  if (s.id == 0) throw McapError(at, "Schema record: id 0 is invalid");
  return s;
}

Channel parse_channel(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Channel");
  Channel c;
  c.id = d.u16("id");
  c.schema_id = d.u16("schema_id");
  c.topic = d.str("topic");
  c.message_encoding = d.str("message_encoding");
  c.metadata = string_map(d, "metadata");
  return c;
}

Message parse_message(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Message");
  Message m;
  m.channel_id = d.u16("channel_id");
  m.sequence = d.u32("sequence");
  m.log_time = d.u64("log_time");
  m.publish_time = d.u64("publish_time");
  const ByteSpan data = d.rest();
  m.data.assign(data.begin(), data.end());
  return m;
}

ChunkHeader parse_chunk(ByteSpan content, std::uint64_t at, ByteSpan& records) {
  Decoder d(content, at, "Chunk");
  ChunkHeader h;
  h.message_start_time = d.u64("message_start_time");
  h.message_end_time = d.u64("message_end_time");
  h.uncompressed_size = d.u64("uncompressed_size");
  h.uncompressed_crc = d.u32("uncompressed_crc");
  h.compression = d.str("compression");
  h.compressed_size = d.u64("records length");
  records = d.bytes(h.compressed_size, "records");
  return h;
}

MessageIndex parse_message_index(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Message Index");
  MessageIndex mi;
  mi.channel_id = d.u16("channel_id");
  Decoder e = d.prefixed("records");
  if (e.remaining() % 16 != 0)
    e.fail("records length " + std::to_string(e.remaining()) + " is not a multiple of 16");
  mi.entries.reserve(e.remaining() / 16);
  while (!e.done()) {
    MessageIndexEntry en;
    en.log_time = e.u64("log_time");
    en.offset = e.u64("offset");
    mi.entries.push_back(en);
  }
  return mi;
}

ChunkIndex parse_chunk_index(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Chunk Index");
  ChunkIndex ci;
  ci.message_start_time = d.u64("message_start_time");
  ci.message_end_time = d.u64("message_end_time");
  ci.chunk_start_offset = d.u64("chunk_start_offset");
  ci.chunk_length = d.u64("chunk_length");
  ci.message_index_offsets = id_map(d, "message_index_offsets");
  ci.message_index_length = d.u64("message_index_length");
  ci.compression = d.str("compression");
  ci.compressed_size = d.u64("compressed_size");
  ci.uncompressed_size = d.u64("uncompressed_size");
  return ci;
}

Statistics parse_statistics(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Statistics");
  Statistics s;
  s.message_count = d.u64("message_count");
  s.schema_count = d.u16("schema_count");
  s.channel_count = d.u32("channel_count");
  s.attachment_count = d.u32("attachment_count");
  s.metadata_count = d.u32("metadata_count");
  s.chunk_count = d.u32("chunk_count");
  s.message_start_time = d.u64("message_start_time");
  s.message_end_time = d.u64("message_end_time");
  s.channel_message_counts = id_map(d, "channel_message_counts");
  return s;
}

SummaryOffset parse_summary_offset(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Summary Offset");
  SummaryOffset so;
  so.group_opcode = d.u8("group_opcode");
  so.group_start = d.u64("group_start");
  so.group_length = d.u64("group_length");
  return so;
}

std::uint32_t parse_data_end(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Data End");
  return d.u32("data_section_crc");
}

void check_attachment(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Attachment");
  d.u64("log_time");
  d.u64("create_time");
  d.str("name");
  d.str("media_type");
  const std::uint64_t n = d.u64("data length");
  d.bytes(n, "data");
  const std::uint64_t crc_at = d.offset();
  const std::uint32_t stored = d.u32("crc");
  const std::uint32_t computed = crc32(content.first(static_cast<std::size_t>(crc_at - at)));
  if (stored != 0 && stored != computed)
    throw McapError(crc_at, "Attachment CRC mismatch: stored " + std::to_string(stored) +
                                ", computed " + std::to_string(computed));
}

Metadata parse_metadata(ByteSpan content, std::uint64_t at) {
  Decoder d(content, at, "Metadata");
  Metadata m;
  m.name = d.str("name");
  m.metadata = string_map(d, "metadata");
  return m;
}

}  // namespace blf::mcap
