#pragma once
// Rebuilds a complete MCAP file from a damaged one, typically a recording whose writer was
// killed: no summary or footer, the last chunk partly written.
#include <cstdint>
#include <string>

namespace blf::mcap {

struct Recovery {
  std::uint64_t messages_kept = 0;
  std::uint32_t chunks_kept = 0;
  std::uint64_t bytes_kept = 0;       // of the damaged file: magic, header and the good records
  std::uint64_t bytes_dropped = 0;    // of its data section after them (0 if Data End was reached)
  std::uint32_t records_skipped = 0;  // complete records not carried over (attachments, metadata)
  bool data_end_found = false;        // the damaged file's data section was complete
  std::string stop_reason;            // why reading stopped where it did
};

// Reads `damaged` from the start and copies to `out`, byte for byte, the Header and every
// complete record of the data section up to the first one that is partial or invalid: Schema
// and Channel records, Messages outside chunks, and each Chunk whose records decompress to their
// declared size and CRC. It then writes for them fresh Message Index records, Data End, a
// summary (schemas, channels, chunk indexes, statistics, summary offsets), Footer and magic.
// McapError if `damaged` is not an MCAP file (bad magic or Header) or `out` cannot be written;
// std::invalid_argument if `out` is `damaged` itself.
Recovery recover(const std::string& damaged, const std::string& out);

}  // namespace blf::mcap
