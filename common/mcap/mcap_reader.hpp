#pragma once
// A strict MCAP reader for our tools and tests. Opening checks the magic, the Header, the Footer,
// the closing magic, the summary CRC and every summary record (grouping by opcode, Summary Offset
// records, chunk index bounds). scan() then reads the data section in file order and checks every
// record length, every chunk (compression, size, CRC of the uncompressed records, the records in
// it), the Message Index records after each chunk, the Chunk Index of each chunk, the Data End CRC
// and that the Statistics and the summary's schemas and channels agree with the data.
// Nothing in a file can crash it: every problem is an McapError (offset + what is wrong), and no
// allocation exceeds the bytes left in the file (or, for a chunk's uncompressed records, the
// declared size, bounded by ReaderOptions::max_chunk_size).
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mcap/mcap_types.hpp"

namespace blf::mcap {

class Source;

struct ReaderOptions {
  // Accept a file that has no Footer yet (a recording in progress, or one whose writer was
  // killed): open() skips the footer and summary, and scan() reads the data section until it
  // ends, throwing McapError at a partial record (after delivering the messages before it).
  bool allow_unfinished = false;
  // Largest uncompressed chunk accepted.
  std::uint64_t max_chunk_size = std::uint64_t{1} << 30;
};

struct ScanResult {
  std::uint64_t message_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::vector<Metadata> metadata;  // every Metadata record, in file order
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;  // channels with messages
  std::uint64_t message_start_time = 0, message_end_time = 0;
  bool data_end_found = false;
};

class McapReader {
 public:
  explicit McapReader(const std::string& path, ReaderOptions options = {});
  // Reads from memory without copying: `bytes` must outlive the reader.
  static McapReader from_bytes(std::span<const std::uint8_t> bytes, ReaderOptions options = {});
  ~McapReader();
  McapReader(McapReader&&) noexcept;
  McapReader& operator=(McapReader&&) noexcept;

  const Header& header() const { return header_; }
  // Empty optional for an unfinished file read with allow_unfinished.
  const std::optional<Footer>& footer() const { return footer_; }
  std::uint64_t file_size() const;

  // Summary section (empty when the file has none).
  const std::optional<Statistics>& statistics() const { return statistics_; }
  const std::vector<ChunkIndex>& chunk_indexes() const { return chunk_indexes_; }
  const std::vector<SummaryOffset>& summary_offsets() const { return summary_offsets_; }
  // The summary's schemas and channels after open(); after scan(), every one in the data section.
  const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, Channel>& channels() const { return channels_; }

  // Reads and checks the whole data section, calling `on_message` for each message in file order.
  using MessageFn = std::function<void(const Message&)>;
  ScanResult scan(const MessageFn& on_message = {});
  // scan() collecting every message.
  std::vector<Message> read_messages();

 private:
  McapReader(std::unique_ptr<Source> source, ReaderOptions options);
  void open();
  void read_footer_and_summary();
  void read_summary_records(std::uint64_t begin, std::uint64_t end);
  void read_summary_offsets(std::uint64_t begin, std::uint64_t end);
  void check_summary_against(const ScanResult& r, std::uint64_t at) const;

  std::unique_ptr<Source> src_;
  ReaderOptions options_;
  Header header_;
  std::optional<Footer> footer_;
  std::uint64_t header_end_ = 0;  // first byte after the Header record
  std::uint64_t data_limit_ = 0;  // the data section ends (with Data End) exactly here
  std::optional<Statistics> statistics_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<SummaryOffset> summary_offsets_;
  // Runs of summary records: opcode -> (start, length).
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> summary_groups_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::map<std::uint16_t, Schema> summary_schemas_;
  std::map<std::uint16_t, Channel> summary_channels_;
};

}  // namespace blf::mcap
