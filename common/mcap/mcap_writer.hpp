#pragma once
// Writes MCAP files (https://mcap.dev/spec, major version 0): Schema and Channel records in the
// data section as they are added, messages in chunks (zstd or uncompressed), each chunk followed
// by one Message Index record per channel in it, and at close() the Data End record, a summary
// (schemas, channels, chunk indexes, statistics, summary offsets), the Footer and closing magic.
// A pure library: no threads, no clocks; the caller gives every time stamp.
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mcap/mcap_types.hpp"

namespace blf::mcap {

class FileSink;
class Compressor;

struct WriterOptions {
  std::string compression = "zstd";  // "zstd" or "" (no compression)
  int zstd_level = 3;
  // A chunk is closed once its uncompressed records reach this size ...
  std::uint64_t chunk_size = 1024 * 1024;
  // ... or before a message whose log time would make the chunk span this long (0: no limit).
  std::uint64_t chunk_span_ns = 100'000'000;
};

class McapWriter {
 public:
  explicit McapWriter(WriterOptions options = {});
  ~McapWriter();  // close()s an open file; errors there are swallowed (call close() to see them)
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Creates `path` and writes the magic and the Header. McapError if the file cannot be created.
  void open(const std::string& path, const std::string& profile = "",
            const std::string& library = "blfnav");
  bool is_open() const { return sink_ != nullptr; }

  // Ids start at 1 and are unique within the file. The records go to the data section at once.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           std::span<const std::uint8_t> data);
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           std::string_view text);
  // schema_id 0 means no schema; otherwise it must come from add_schema.
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});

  // A Metadata record in the data section (e.g. the recording's resolved scenario).
  void add_metadata(const Metadata& m);

  // Buffers the message into the current chunk; the chunk is written when full (see options).
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                     std::uint64_t publish_time_ns, std::span<const std::uint8_t> data);

  // Closes the current chunk (if it holds anything) and fflush-es: after this returns, a killed
  // process loses nothing written so far. `durable` also fsyncs, so that a crash of the machine
  // loses nothing either; that can stall for tens of milliseconds.
  void flush(bool durable = true);
  // Closes the current chunk, writes Data End, summary, Footer and magic; fsyncs and closes.
  void close();

  std::uint64_t message_count(std::uint16_t channel_id) const;  // 0 for an unknown channel
  std::uint64_t message_count() const { return stats_.message_count; }
  std::uint32_t chunk_count() const { return stats_.chunk_count; }
  // Bytes in the file so far (not the open chunk's messages); after close(), the file's size.
  std::uint64_t bytes_written() const;

 private:
  void close_chunk();
  void require_open(const char* what) const;

  WriterOptions options_;
  std::unique_ptr<FileSink> sink_;
  std::unique_ptr<Compressor> compressor_;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<ChunkIndex> chunk_indexes_;
  Statistics stats_;
  // The open chunk: uncompressed records, log time range, index entries per channel.
  std::uint64_t closed_size_ = 0;
  std::vector<std::uint8_t> chunk_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<std::uint16_t, std::vector<MessageIndexEntry>> chunk_index_;
};

}  // namespace blf::mcap
