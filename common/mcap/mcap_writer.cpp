#include "mcap/mcap_writer.hpp"

#include <algorithm>
#include <stdexcept>

#include "mcap/compression.hpp"
#include "mcap/crc32.hpp"
#include "mcap/file_io.hpp"
#include "mcap/records.hpp"

namespace blf::mcap {

McapWriter::McapWriter(WriterOptions options) : options_(std::move(options)) {
  compressor_ = std::make_unique<Compressor>(options_.compression, options_.zstd_level);
  if (options_.chunk_size == 0) throw std::invalid_argument("MCAP writer: chunk_size must be > 0");
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {
  }
}

void McapWriter::require_open(const char* what) const {
  if (!is_open()) throw std::logic_error(std::string("McapWriter::") + what + ": no file is open");
}

void McapWriter::open(const std::string& path, const std::string& profile,
                      const std::string& library) {
  if (is_open()) throw std::logic_error("McapWriter::open: a file is already open");
  auto sink = std::make_unique<FileSink>(path);
  Bytes b(kMagic.begin(), kMagic.end());
  put_header(b, Header{profile, library});
  sink->write(b);
  sink_ = std::move(sink);
  schemas_.clear();
  channels_.clear();
  chunk_indexes_.clear();
  stats_ = Statistics{};
  chunk_.clear();
  chunk_index_.clear();
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                     std::span<const std::uint8_t> data) {
  require_open("add_schema");
  if (schemas_.size() >= 0xFFFF) throw std::length_error("McapWriter: too many schemas");
  Schema s{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding,
           std::vector<std::uint8_t>(data.begin(), data.end())};
  Bytes b;
  put_schema(b, s);
  sink_->write(b);
  schemas_.push_back(std::move(s));
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return schemas_.back().id;
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                     std::string_view text) {
  return add_schema(name, encoding,
                    std::span<const std::uint8_t>(
                        reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, const std::string& topic,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  require_open("add_channel");
  if (schema_id > schemas_.size())
    throw std::invalid_argument("McapWriter::add_channel: unknown schema id " +
                                std::to_string(schema_id));
  if (channels_.size() >= 0xFFFF) throw std::length_error("McapWriter: too many channels");
  Channel c{static_cast<std::uint16_t>(channels_.size() + 1), schema_id, topic, message_encoding,
            metadata};
  Bytes b;
  put_channel(b, c);
  sink_->write(b);
  stats_.channel_message_counts[c.id] = 0;
  channels_.push_back(std::move(c));
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return channels_.back().id;
}

void McapWriter::add_metadata(const Metadata& m) {
  require_open("add_metadata");
  Bytes b;
  put_metadata(b, m);
  sink_->write(b);
  ++stats_.metadata_count;
}

void McapWriter::write_message(std::uint16_t channel_id, std::uint32_t sequence,
                               std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                               std::span<const std::uint8_t> data) {
  require_open("write_message");
  if (channel_id == 0 || channel_id > channels_.size())
    throw std::invalid_argument("McapWriter::write_message: unknown channel id " +
                                std::to_string(channel_id));
  if (!chunk_.empty() && options_.chunk_span_ns > 0 &&
      std::max(chunk_end_, log_time_ns) - std::min(chunk_start_, log_time_ns) >=
          options_.chunk_span_ns)
    close_chunk();
  if (chunk_.empty()) {
    chunk_start_ = chunk_end_ = log_time_ns;
  } else {
    chunk_start_ = std::min(chunk_start_, log_time_ns);
    chunk_end_ = std::max(chunk_end_, log_time_ns);
  }
  chunk_index_[channel_id].push_back({log_time_ns, chunk_.size()});
  put_message(chunk_, channel_id, sequence, log_time_ns, publish_time_ns, data);

  if (stats_.message_count == 0) {
    stats_.message_start_time = stats_.message_end_time = log_time_ns;
  } else {
    stats_.message_start_time = std::min(stats_.message_start_time, log_time_ns);
    stats_.message_end_time = std::max(stats_.message_end_time, log_time_ns);
  }
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
  if (chunk_.size() >= options_.chunk_size) close_chunk();
}

void McapWriter::close_chunk() {
  if (chunk_.empty()) return;
  ChunkHeader h;
  h.message_start_time = chunk_start_;
  h.message_end_time = chunk_end_;
  h.uncompressed_size = chunk_.size();
  h.uncompressed_crc = crc32(chunk_);
  h.compression = compressor_->name();
  const ByteSpan records = compressor_->compress(chunk_);
  h.compressed_size = records.size();

  ChunkIndex ci;
  ci.message_start_time = h.message_start_time;
  ci.message_end_time = h.message_end_time;
  ci.chunk_start_offset = sink_->offset();
  ci.compression = h.compression;
  ci.compressed_size = h.compressed_size;
  ci.uncompressed_size = h.uncompressed_size;
  Bytes b;
  put_chunk_prefix(b, h);
  sink_->write(b);
  sink_->write(records);
  ci.chunk_length = sink_->offset() - ci.chunk_start_offset;

  // One Message Index per channel of the chunk, entries in log-time order (stable).
  b.clear();
  const std::uint64_t index_start = sink_->offset();
  for (auto& [channel, entries] : chunk_index_) {
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& a, const auto& c) { return a.log_time < c.log_time; });
    ci.message_index_offsets[channel] = index_start + b.size();
    put_message_index(b, MessageIndex{channel, std::move(entries)});
  }
  sink_->write(b);
  ci.message_index_length = b.size();
  chunk_indexes_.push_back(std::move(ci));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
}

void McapWriter::flush(bool durable) {
  require_open("flush");
  close_chunk();
  if (durable) {
    sink_->sync();
  } else {
    sink_->flush();
  }
}

void McapWriter::close() {
  if (!is_open()) return;
  close_chunk();
  const std::uint64_t data_end = sink_->offset();
  sink_->write(encode_tail(data_end, sink_->crc(), schemas_, channels_, chunk_indexes_, stats_));
  auto sink = std::move(sink_);
  closed_size_ = sink->offset();
  sink->close();
}

std::uint64_t McapWriter::message_count(std::uint16_t channel_id) const {
  const auto it = stats_.channel_message_counts.find(channel_id);
  return it == stats_.channel_message_counts.end() ? 0 : it->second;
}

std::uint64_t McapWriter::bytes_written() const {
  return sink_ ? sink_->offset() : closed_size_;
}

}  // namespace blf::mcap
