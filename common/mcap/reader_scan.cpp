// McapReader::scan: the data section, record by record, in file order.
#include <algorithm>

#include "mcap/chunk.hpp"
#include "mcap/crc32.hpp"
#include "mcap/file_io.hpp"
#include "mcap/mcap_reader.hpp"
#include "mcap/records.hpp"

namespace blf::mcap {
namespace {

using Entries = std::vector<MessageIndexEntry>;

bool entry_less(const MessageIndexEntry& a, const MessageIndexEntry& b) {
  return a.offset < b.offset;
}

// What the data section defines as it is read, and what it counts.
struct DataState {
  std::map<std::uint16_t, Schema>& schemas;
  std::map<std::uint16_t, Channel>& channels;
  const McapReader::MessageFn& on_message;
  ScanResult result;

  void schema(Schema&& s, std::uint64_t at) {
    const auto it = schemas.find(s.id);
    if (it != schemas.end() && !(it->second == s))
      throw McapError(at, "Schema " + std::to_string(s.id) + " differs from an earlier one");
    schemas[s.id] = std::move(s);
  }
  void channel(Channel&& c, std::uint64_t at) {
    if (c.schema_id != 0 && schemas.count(c.schema_id) == 0)
      throw McapError(at, "Channel " + std::to_string(c.id) + " refers to Schema " +
                              std::to_string(c.schema_id) + ", which is not defined before it");
    const auto it = channels.find(c.id);
    if (it != channels.end() && !(it->second == c))
      throw McapError(at, "Channel " + std::to_string(c.id) + " differs from an earlier one");
    channels[c.id] = std::move(c);
  }
  void message(const Message& m, std::uint64_t at) {
    if (channels.count(m.channel_id) == 0)
      throw McapError(at, "Message on Channel " + std::to_string(m.channel_id) +
                              ", which is not defined before it");
    if (result.message_count == 0) {
      result.message_start_time = result.message_end_time = m.log_time;
    } else {
      result.message_start_time = std::min(result.message_start_time, m.log_time);
      result.message_end_time = std::max(result.message_end_time, m.log_time);
    }
    ++result.message_count;
    ++result.channel_message_counts[m.channel_id];
    if (on_message) on_message(m);
  }
};

// Feeds a chunk's records to DataState; keeps the index entries each channel should have.
struct ChunkCollector : ChunkVisitor {
  DataState& data;
  std::map<std::uint16_t, Entries> expected;
  explicit ChunkCollector(DataState& d) : data(d) {}
  void schema(Schema&& s, std::uint64_t offset) override { data.schema(std::move(s), offset); }
  void channel(Channel&& c, std::uint64_t offset) override { data.channel(std::move(c), offset); }
  void message(Message&& m, std::uint64_t offset) override {
    data.message(m, offset);
    expected[m.channel_id].push_back({m.log_time, offset});
  }
};

// A chunk whose Message Index records are being read.
struct OpenChunk {
  ChunkIndex actual;  // as found in the file
  std::map<std::uint16_t, Entries> expected;
};

std::string u(std::uint64_t v) {
  return std::to_string(v);
}

}  // namespace

ScanResult McapReader::scan(const MessageFn& on_message) {
  schemas_.clear();
  channels_.clear();
  DataState data{schemas_, channels_, on_message, {}};
  std::map<std::uint64_t, const ChunkIndex*> indexed;
  for (const auto& ci : chunk_indexes_) indexed[ci.chunk_start_offset] = &ci;
  std::size_t matched = 0;

  Crc32 crc;
  crc.update(src_->read_range(0, header_end_, "the Header"));
  std::optional<OpenChunk> open;
  Bytes scratch;
  const bool unfinished = !footer_;

  auto finish_chunk = [&](std::uint64_t at) {
    if (!open) return;
    OpenChunk& oc = *open;
    if (!oc.actual.message_index_offsets.empty())
      for (const auto& [ch, entries] : oc.expected)
        if (oc.actual.message_index_offsets.count(ch) == 0)
          throw McapError(at, "Chunk at " + u(oc.actual.chunk_start_offset) +
                                  " has messages on Channel " + u(ch) +
                                  " but no Message Index record for it");
    if (!chunk_indexes_.empty()) {
      const auto it = indexed.find(oc.actual.chunk_start_offset);
      if (it == indexed.end())
        throw McapError(oc.actual.chunk_start_offset, "Chunk has no Chunk Index in the summary");
      if (!(*it->second == oc.actual))
        throw McapError(oc.actual.chunk_start_offset,
                        "Chunk Index in the summary does not match the chunk and its Message "
                        "Index records (times, length, sizes, compression or index offsets)");
      ++matched;
    }
    open.reset();
  };

  std::uint64_t off = header_end_;
  for (;;) {
    if (unfinished && off == data_limit_)
      throw McapError(
          off, "truncated file: the data section ends at " + u(off) + " without a Data End record");
    if (data_limit_ - off < kRecordPrefix)
      throw McapError(off, (unfinished ? "truncated file: " : "") + u(data_limit_ - off) +
                               " bytes left before " +
                               (unfinished ? "the end of the file" : "the summary") +
                               ", a record needs 9");
    const Bytes prefix = src_->read_range(off, kRecordPrefix, "a record prefix");
    const std::uint8_t op = prefix[0];
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(prefix[1 + i]) << (8 * i);
    if (len > data_limit_ - off - kRecordPrefix)
      throw McapError(off, std::string(unfinished ? "truncated file: " : "") + op_name(op) +
                               " record declares length " + u(len) + " but only " +
                               u(data_limit_ - off - kRecordPrefix) + " bytes remain before " +
                               (unfinished ? "the end of the file" : "the summary"));
    const Bytes content = src_->read_range(off + kRecordPrefix, len, op_name(op));
    const std::uint64_t c = off + kRecordPrefix;
    const std::uint64_t next = c + len;
    if (op != static_cast<std::uint8_t>(Op::kMessageIndex)) finish_chunk(off);

    if (op == static_cast<std::uint8_t>(Op::kDataEnd)) {
      const std::uint32_t stored = parse_data_end(content, c);
      if (stored != 0 && stored != crc.value())
        throw McapError(off, "data section CRC mismatch: Data End says " + u(stored) +
                                 ", the data section gives " + u(crc.value()));
      if (!unfinished && next != data_limit_)
        throw McapError(
            next, "Data End is followed by " + u(data_limit_ - next) + " bytes before the summary");
      data.result.data_end_found = true;
      break;
    }
    crc.update(prefix);
    crc.update(content);

    switch (static_cast<Op>(op)) {
      case Op::kSchema:
        data.schema(parse_schema(content, c), off);
        break;
      case Op::kChannel:
        data.channel(parse_channel(content, c), off);
        break;
      case Op::kMessage:
        data.message(parse_message(content, c), off);
        break;
      case Op::kChunk: {
        ChunkCollector col(data);
        const ChunkHeader h = read_chunk(content, off, options_.max_chunk_size, scratch, col);
        OpenChunk oc;
        oc.actual = ChunkIndex{
            h.message_start_time, h.message_end_time, off, next - off, {}, 0, h.compression,
            h.compressed_size,    h.uncompressed_size};
        oc.expected = std::move(col.expected);
        for (auto& [ch, e] : oc.expected) std::sort(e.begin(), e.end(), entry_less);
        open = std::move(oc);
        ++data.result.chunk_count;
        break;
      }
      case Op::kMessageIndex: {
        if (!open) throw McapError(off, "Message Index record not directly after a chunk");
        MessageIndex mi = parse_message_index(content, c);
        const auto e = open->expected.find(mi.channel_id);
        if (e == open->expected.end())
          throw McapError(off, "Message Index for Channel " + u(mi.channel_id) +
                                   ", which has no message in the chunk before it");
        if (!open->actual.message_index_offsets.emplace(mi.channel_id, off).second)
          throw McapError(off, "second Message Index for Channel " + u(mi.channel_id));
        std::sort(mi.entries.begin(), mi.entries.end(), entry_less);
        if (mi.entries != e->second)
          throw McapError(off, "Message Index for Channel " + u(mi.channel_id) +
                                   " does not list exactly that channel's messages (" +
                                   u(mi.entries.size()) + " entries, " + u(e->second.size()) +
                                   " messages)");
        open->actual.message_index_length += next - off;
        break;
      }
      case Op::kAttachment:
        check_attachment(content, c);
        ++data.result.attachment_count;
        break;
      case Op::kMetadata:
        data.result.metadata.push_back(parse_metadata(content, c));
        ++data.result.metadata_count;
        break;
      default:
        if (op < 0x10)
          throw McapError(off,
                          std::string(op_name(op)) + " record is not allowed in the data section");
    }
    off = next;
  }
  if (matched != chunk_indexes_.size())
    throw McapError(data_limit_, "summary has " + u(chunk_indexes_.size()) +
                                     " Chunk Index records, the data section " + u(matched) +
                                     " indexed chunks");
  check_summary_against(data.result, data_limit_);
  return data.result;
}

void McapReader::check_summary_against(const ScanResult& r, std::uint64_t at) const {
  for (const auto& [id, s] : summary_schemas_)
    if (schemas_.count(id) == 0 || !(schemas_.at(id) == s))
      throw McapError(at, "summary Schema " + u(id) + " is not a copy of one in the data section");
  for (const auto& [id, ch] : summary_channels_)
    if (channels_.count(id) == 0 || !(channels_.at(id) == ch))
      throw McapError(at, "summary Channel " + u(id) + " is not a copy of one in the data section");
  if (!statistics_) return;
  const Statistics& s = *statistics_;
  auto mismatch = [&](const char* field, std::uint64_t stored, std::uint64_t found) {
    if (stored != found)
      throw McapError(at, std::string("Statistics ") + field + " is " + u(stored) +
                              ", the data section has " + u(found));
  };
  mismatch("message_count", s.message_count, r.message_count);
  mismatch("schema_count", s.schema_count, schemas_.size());
  mismatch("channel_count", s.channel_count, channels_.size());
  mismatch("attachment_count", s.attachment_count, r.attachment_count);
  mismatch("metadata_count", s.metadata_count, r.metadata_count);
  mismatch("chunk_count", s.chunk_count, r.chunk_count);
  mismatch("message_start_time", s.message_start_time, r.message_start_time);
  mismatch("message_end_time", s.message_end_time, r.message_end_time);
  if (s.channel_message_counts.empty()) return;
  for (const auto& [ch, n] : r.channel_message_counts) {
    const auto it = s.channel_message_counts.find(ch);
    mismatch("channel_message_counts", it == s.channel_message_counts.end() ? 0 : it->second, n);
  }
  for (const auto& [ch, n] : s.channel_message_counts)
    if (n != 0 && r.channel_message_counts.count(ch) == 0) mismatch("channel_message_counts", n, 0);
}

std::vector<Message> McapReader::read_messages() {
  std::vector<Message> out;
  scan([&](const Message& m) { out.push_back(m); });
  return out;
}

}  // namespace blf::mcap
