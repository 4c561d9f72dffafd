#include "mcap/recover.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "mcap/chunk.hpp"
#include "mcap/file_io.hpp"
#include "mcap/records.hpp"

namespace blf::mcap {
namespace {

// Collects a chunk's schemas, channels and message index entries before anything is kept: a
// chunk is carried over whole or not at all.
struct Pending : ChunkVisitor {
  const std::map<std::uint16_t, Schema>& schemas;
  const std::map<std::uint16_t, Channel>& channels;
  std::map<std::uint16_t, Schema> new_schemas;
  std::map<std::uint16_t, Channel> new_channels;
  std::map<std::uint16_t, std::vector<MessageIndexEntry>> index;
  std::uint64_t count = 0;

  Pending(const std::map<std::uint16_t, Schema>& s, const std::map<std::uint16_t, Channel>& c)
      : schemas(s), channels(c) {}
  bool has_schema(std::uint16_t id) const {
    return schemas.count(id) != 0 || new_schemas.count(id) != 0;
  }
  bool has_channel(std::uint16_t id) const {
    return channels.count(id) != 0 || new_channels.count(id) != 0;
  }
  // Records repeating an id must repeat its record exactly (the strict reader checks that too).
  template <typename T>
  static bool differs(const std::map<std::uint16_t, T>& a, const std::map<std::uint16_t, T>& b,
                      const T& r) {
    const auto i = a.find(r.id);
    const auto j = b.find(r.id);
    return (i != a.end() && !(i->second == r)) || (j != b.end() && !(j->second == r));
  }
  void schema(Schema&& s, std::uint64_t offset) override {
    if (differs(schemas, new_schemas, s))
      throw McapError(offset, "Schema " + std::to_string(s.id) + " differs from an earlier one");
    if (!has_schema(s.id)) new_schemas[s.id] = std::move(s);
  }
  void channel(Channel&& c, std::uint64_t offset) override {
    if (c.schema_id != 0 && !has_schema(c.schema_id))
      throw McapError(offset, "Channel refers to an undefined Schema");
    if (differs(channels, new_channels, c))
      throw McapError(offset, "Channel " + std::to_string(c.id) + " differs from an earlier one");
    if (!has_channel(c.id)) new_channels[c.id] = std::move(c);
  }
  void message(Message&& m, std::uint64_t offset) override {
    if (!has_channel(m.channel_id)) throw McapError(offset, "Message on an undefined Channel");
    index[m.channel_id].push_back({m.log_time, offset});
    ++count;
  }
};

struct Output {
  FileSink sink;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<ChunkIndex> chunk_indexes;
  Statistics stats;

  explicit Output(const std::string& path) : sink(path) {}
  void count(std::uint16_t channel, std::uint64_t log_time, std::uint64_t n = 1) {
    if (stats.message_count == 0) {
      stats.message_start_time = stats.message_end_time = log_time;
    } else {
      stats.message_start_time = std::min(stats.message_start_time, log_time);
      stats.message_end_time = std::max(stats.message_end_time, log_time);
    }
    stats.message_count += n;
    stats.channel_message_counts[channel] += n;
  }
  void keep(Pending& p) {
    schemas.merge(p.new_schemas);
    channels.merge(p.new_channels);
  }
};

// Magic and a Header record; returns the Header record's content length.
std::uint64_t check_start(const Source& src) {
  const std::uint64_t size = src.size();
  Bytes head(static_cast<std::size_t>(std::min<std::uint64_t>(size, 8 + kRecordPrefix)));
  src.read(0, head.size(), head.data());
  if (head.size() < 8 || !std::equal(kMagic.begin(), kMagic.end(), head.begin()))
    throw McapError(0, "not an MCAP file (bad magic)");
  if (head.size() < 8 + kRecordPrefix || head[8] != static_cast<std::uint8_t>(Op::kHeader))
    throw McapError(8, "no Header record after the magic: nothing to recover");
  std::uint64_t len = 0;
  for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(head[9 + i]) << (8 * i);
  const Bytes content = src.read_range(8 + kRecordPrefix, len, "the Header record");
  parse_header(content, 8 + kRecordPrefix);
  return len;
}

}  // namespace

Recovery recover(const std::string& damaged, const std::string& out_path) {
  std::error_code ec;
  if (std::filesystem::equivalent(damaged, out_path, ec))
    throw std::invalid_argument("mcap recover: the output '" + out_path + "' is the input file");
  const auto src = open_file_source(damaged);
  const std::uint64_t size = src->size();
  const std::uint64_t hlen = check_start(*src);

  Recovery rec;
  Output o(out_path);
  o.sink.write(src->read_range(0, 8 + kRecordPrefix + hlen, "the Header"));
  std::uint64_t off = 8 + kRecordPrefix + hlen;
  Bytes scratch;

  for (;;) {
    if (off == size) {
      rec.stop_reason = "end of file (no Data End record)";
      break;
    }
    if (size - off < kRecordPrefix) {
      rec.stop_reason = "partial record prefix at offset " + std::to_string(off);
      break;
    }
    const Bytes prefix = src->read_range(off, kRecordPrefix, "a record prefix");
    const std::uint8_t op = prefix[0];
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(prefix[1 + i]) << (8 * i);
    if (len > size - off - kRecordPrefix) {
      rec.stop_reason = std::string("partial ") + op_name(op) + " record at offset " +
                        std::to_string(off) + " (declares " + std::to_string(len) + " bytes, " +
                        std::to_string(size - off - kRecordPrefix) + " remain)";
      break;
    }
    if (op == static_cast<std::uint8_t>(Op::kDataEnd)) {
      rec.data_end_found = true;
      rec.stop_reason = "Data End record at offset " + std::to_string(off);
      break;
    }
    const Bytes content = src->read_range(off + kRecordPrefix, len, op_name(op));
    const std::uint64_t c = off + kRecordPrefix;
    // First check the record (nothing is written for an invalid one), then carry it over.
    Pending p(o.schemas, o.channels);
    ChunkHeader h;
    Message m;
    try {
      switch (static_cast<Op>(op)) {
        case Op::kSchema:
          p.schema(parse_schema(content, c), off);
          break;
        case Op::kChannel:
          p.channel(parse_channel(content, c), off);
          break;
        case Op::kMessage:
          m = parse_message(content, c);
          p.message(Message{m.channel_id, 0, m.log_time, 0, {}}, off);
          break;
        case Op::kChunk:
          h = read_chunk(content, off, std::uint64_t{1} << 32, scratch, p);
          break;
        case Op::kMetadata:  // kept: a recording's scenario (docs/recording.md)
          parse_metadata(content, c);
          break;
        default:
          if (op < 0x10 && op != static_cast<std::uint8_t>(Op::kMessageIndex) &&
              op != static_cast<std::uint8_t>(Op::kAttachment))
            throw McapError(off, std::string(op_name(op)) + " record in the data section");
      }
    } catch (const McapError& e) {
      rec.stop_reason = std::string("invalid ") + op_name(op) + " record: " + e.what();
      break;
    }
    o.keep(p);
    if (op == static_cast<std::uint8_t>(Op::kSchema) ||
        op == static_cast<std::uint8_t>(Op::kChannel)) {
      o.sink.write(prefix);
      o.sink.write(content);
    } else if (op == static_cast<std::uint8_t>(Op::kMetadata)) {
      o.sink.write(prefix);
      o.sink.write(content);
      ++o.stats.metadata_count;
    } else if (op == static_cast<std::uint8_t>(Op::kMessage)) {
      o.sink.write(prefix);
      o.sink.write(content);
      o.count(m.channel_id, m.log_time);
      ++rec.messages_kept;
    } else if (op == static_cast<std::uint8_t>(Op::kChunk)) {
      ChunkIndex ci{
          h.message_start_time, h.message_end_time, o.sink.offset(),    kRecordPrefix + len, {}, 0,
          h.compression,        h.compressed_size,  h.uncompressed_size};
      o.sink.write(prefix);
      o.sink.write(content);
      // Fresh Message Index records (the damaged file's may be partial or missing).
      Bytes index;
      const std::uint64_t index_start = o.sink.offset();
      for (auto& [channel, entries] : p.index) {
        for (const auto& e : entries) o.count(channel, e.log_time);
        std::stable_sort(entries.begin(), entries.end(),
                         [](const auto& x, const auto& y) { return x.log_time < y.log_time; });
        ci.message_index_offsets[channel] = index_start + index.size();
        put_message_index(index, MessageIndex{channel, std::move(entries)});
      }
      o.sink.write(index);
      ci.message_index_length = index.size();
      o.chunk_indexes.push_back(std::move(ci));
      ++o.stats.chunk_count;
      ++rec.chunks_kept;
      rec.messages_kept += p.count;
    } else if (op != static_cast<std::uint8_t>(Op::kMessageIndex)) {
      ++rec.records_skipped;  // attachments, unknown records
    }
    off += kRecordPrefix + len;
  }
  rec.bytes_kept = off;
  rec.bytes_dropped = rec.data_end_found ? 0 : size - off;

  std::vector<Schema> schemas;
  for (auto& [id, s] : o.schemas) schemas.push_back(s);
  std::vector<Channel> channels;
  for (auto& [id, ch] : o.channels) channels.push_back(ch);
  for (const auto& [id, ch] : o.channels) o.stats.channel_message_counts.try_emplace(id, 0);
  o.stats.schema_count = static_cast<std::uint16_t>(schemas.size());
  o.stats.channel_count = static_cast<std::uint32_t>(channels.size());
  const std::uint64_t data_end = o.sink.offset();
  o.sink.write(encode_tail(data_end, o.sink.crc(), schemas, channels, o.chunk_indexes, o.stats));
  o.sink.close();
  return rec;
}

}  // namespace blf::mcap
