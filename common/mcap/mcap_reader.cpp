// McapReader: opening a file, its Footer and its summary section. The data section is in
// reader_scan.cpp.
#include "mcap/mcap_reader.hpp"

#include <algorithm>
#include <cstring>

#include "mcap/crc32.hpp"
#include "mcap/file_io.hpp"
#include "mcap/records.hpp"

namespace blf::mcap {
namespace {

constexpr std::uint64_t kFooterRecord = kRecordPrefix + kFooterContent;  // 29

}  // namespace

McapReader::McapReader(const std::string& path, ReaderOptions options)
    : McapReader(open_file_source(path), options) {}

McapReader McapReader::from_bytes(std::span<const std::uint8_t> bytes, ReaderOptions options) {
  return McapReader(memory_source(bytes), options);
}

McapReader::McapReader(std::unique_ptr<Source> source, ReaderOptions options)
    : src_(std::move(source)), options_(options) {
  open();
}

McapReader::~McapReader() = default;
McapReader::McapReader(McapReader&&) noexcept = default;
McapReader& McapReader::operator=(McapReader&&) noexcept = default;

std::uint64_t McapReader::file_size() const {
  return src_->size();
}

void McapReader::open() {
  const std::uint64_t size = src_->size();
  std::uint8_t magic[8] = {};
  const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(size, 8));
  src_->read(0, n, magic);
  if (size == 0) throw McapError(0, "not an MCAP file (empty file)");
  if (std::memcmp(magic, kMagic.data(), std::min<std::size_t>(n, 5)) != 0)
    throw McapError(0, "not an MCAP file (bad magic)");
  if (n < 8) throw McapError(n, "truncated file: " + std::to_string(size) + " bytes");
  if (magic[5] != kMagic[5])
    throw McapError(5, "unsupported MCAP major version '" +
                           std::string(1, static_cast<char>(magic[5])) +
                           "' (this reader reads version '0')");
  if (std::memcmp(magic, kMagic.data(), 8) != 0) throw McapError(0, "not an MCAP file (bad magic)");

  const Bytes prefix = src_->read_range(8, kRecordPrefix, "the Header record");
  if (prefix[0] != static_cast<std::uint8_t>(Op::kHeader))
    throw McapError(8, std::string("the first record is ") + op_name(prefix[0]) +
                           ", an MCAP file starts with a Header");
  std::uint64_t len = 0;
  for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(prefix[1 + i]) << (8 * i);
  const Bytes content = src_->read_range(8 + kRecordPrefix, len, "the Header record");
  header_ = parse_header(content, 8 + kRecordPrefix);
  header_end_ = 8 + kRecordPrefix + len;
  data_limit_ = size;

  const bool closed = size >= header_end_ + kFooterRecord + 8 && [&] {
    std::uint8_t tail[8];
    src_->read(size - 8, 8, tail);
    return std::memcmp(tail, kMagic.data(), 8) == 0;
  }();
  if (!closed) {
    if (options_.allow_unfinished) return;
    throw McapError(size, "truncated or unfinished file: no Footer and closing magic at the end (" +
                              std::to_string(size) +
                              " bytes; the writer did not close it, recover() can rebuild it)");
  }
  read_footer_and_summary();
}

void McapReader::read_footer_and_summary() {
  const std::uint64_t size = src_->size();
  const std::uint64_t at = size - 8 - kFooterRecord;
  const Bytes rec = src_->read_range(at, kFooterRecord, "the Footer record");
  std::uint64_t len = 0;
  for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(rec[1 + i]) << (8 * i);
  if (rec[0] != static_cast<std::uint8_t>(Op::kFooter) || len != kFooterContent)
    throw McapError(at, "no Footer record (opcode 0x02, length 20) before the closing magic");
  const Footer f = parse_footer(ByteSpan(rec).subspan(kRecordPrefix), at + kRecordPrefix);

  // Layout: header_end <= summary_start <= summary_offset_start <= footer (zeros: absent).
  if (f.summary_start != 0 && (f.summary_start < header_end_ || f.summary_start > at))
    throw McapError(at, "Footer summary_start " + std::to_string(f.summary_start) +
                            " lies outside the file's sections");
  const std::uint64_t lowest = std::max(header_end_, f.summary_start);
  if (f.summary_offset_start != 0 &&
      (f.summary_offset_start < lowest || f.summary_offset_start > at))
    throw McapError(at, "Footer summary_offset_start " + std::to_string(f.summary_offset_start) +
                            " lies outside the file's sections");
  const std::uint64_t summary_end = f.summary_offset_start != 0 ? f.summary_offset_start : at;
  data_limit_ = f.summary_start != 0 ? f.summary_start : summary_end;

  if (f.summary_crc != 0) {
    // From the first summary byte through the footer's summary_offset_start field.
    const std::uint64_t begin = data_limit_;
    const Bytes b = src_->read_range(begin, at + kRecordPrefix + 16 - begin, "the summary");
    const std::uint32_t c = crc32(b);
    if (c != f.summary_crc)
      throw McapError(at, "summary CRC mismatch: Footer says " + std::to_string(f.summary_crc) +
                              ", the summary gives " + std::to_string(c));
  }
  if (f.summary_start != 0) read_summary_records(f.summary_start, summary_end);
  if (f.summary_offset_start != 0) read_summary_offsets(f.summary_offset_start, at);
  footer_ = f;
}

void McapReader::read_summary_records(std::uint64_t begin, std::uint64_t end) {
  const Bytes b = src_->read_range(begin, end - begin, "the summary section");
  Decoder d(b, begin, "summary");
  std::uint8_t current = 0;
  bool channels_before_stats = false;
  while (!d.done()) {
    const RecordView r = next_record(d, "the summary section");
    const std::uint64_t c = r.offset + kRecordPrefix;
    if (r.op != current) {
      if (summary_groups_.count(r.op) != 0)
        throw McapError(r.offset, std::string(op_name(r.op)) +
                                      " records in the summary are not grouped by opcode");
      summary_groups_[r.op] = {r.offset, 0};
      current = r.op;
    }
    summary_groups_[r.op].second += r.size();
    switch (static_cast<Op>(r.op)) {
      case Op::kSchema: {
        Schema s = parse_schema(r.content, c);
        const std::uint16_t id = s.id;
        if (!summary_schemas_.emplace(id, std::move(s)).second)
          throw McapError(r.offset, "summary repeats Schema " + std::to_string(id));
        break;
      }
      case Op::kChannel: {
        Channel ch = parse_channel(r.content, c);
        const std::uint16_t id = ch.id;
        if (ch.schema_id != 0 && summary_schemas_.count(ch.schema_id) == 0)
          throw McapError(r.offset, "summary Channel " + std::to_string(id) + " refers to Schema " +
                                        std::to_string(ch.schema_id) +
                                        ", not in the summary before it");
        if (!summary_channels_.emplace(id, std::move(ch)).second)
          throw McapError(r.offset, "summary repeats Channel " + std::to_string(id));
        channels_before_stats = true;
        break;
      }
      case Op::kChunkIndex: {
        ChunkIndex ci = parse_chunk_index(r.content, c);
        if (ci.chunk_start_offset < header_end_ || ci.chunk_start_offset > data_limit_ ||
            ci.chunk_length > data_limit_ - ci.chunk_start_offset ||
            ci.chunk_length < kRecordPrefix)
          throw McapError(r.offset, "Chunk Index points outside the data section (chunk at " +
                                        std::to_string(ci.chunk_start_offset) + ", length " +
                                        std::to_string(ci.chunk_length) + ")");
        for (const auto& [ch, off] : ci.message_index_offsets)
          if (summary_channels_.count(ch) == 0)
            throw McapError(r.offset, "Chunk Index refers to Channel " + std::to_string(ch) +
                                          ", which is not in the summary before it");
        chunk_indexes_.push_back(std::move(ci));
        break;
      }
      case Op::kStatistics: {
        if (statistics_) throw McapError(r.offset, "summary holds more than one Statistics record");
        Statistics s = parse_statistics(r.content, c);
        for (const auto& [ch, count] : s.channel_message_counts)
          if (!channels_before_stats || summary_channels_.count(ch) == 0)
            throw McapError(r.offset, "Statistics counts Channel " + std::to_string(ch) +
                                          ", which is not in the summary before it");
        statistics_ = std::move(s);
        break;
      }
      case Op::kAttachmentIndex:
      case Op::kMetadataIndex:
        break;  // we write neither; their targets are not checked
      default:
        if (r.op < 0x80)
          throw McapError(r.offset, std::string(op_name(r.op)) +
                                        " record is not allowed in the summary section");
    }
  }
  schemas_ = summary_schemas_;
  channels_ = summary_channels_;
}

void McapReader::read_summary_offsets(std::uint64_t begin, std::uint64_t end) {
  const Bytes b = src_->read_range(begin, end - begin, "the summary offset section");
  Decoder d(b, begin, "summary offset");
  while (!d.done()) {
    const RecordView r = next_record(d, "the summary offset section");
    if (r.op != static_cast<std::uint8_t>(Op::kSummaryOffset)) {
      if (r.op >= 0x80) continue;
      throw McapError(r.offset, std::string(op_name(r.op)) +
                                    " record is not allowed in the summary offset section");
    }
    const SummaryOffset so = parse_summary_offset(r.content, r.offset + kRecordPrefix);
    const auto g = summary_groups_.find(so.group_opcode);
    if (g == summary_groups_.end() || g->second.first != so.group_start ||
        g->second.second != so.group_length)
      throw McapError(r.offset, std::string("Summary Offset for ") + op_name(so.group_opcode) +
                                    " (start " + std::to_string(so.group_start) + ", length " +
                                    std::to_string(so.group_length) +
                                    ") does not match that group in the summary");
    summary_offsets_.push_back(so);
  }
}

}  // namespace blf::mcap
