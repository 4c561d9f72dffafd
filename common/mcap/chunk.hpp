#pragma once
// Opening a Chunk record: header, compression, size bound, CRC of the uncompressed records, and
// each record inside. Internal to common/mcap (the reader and recover use it).
#include <cstdint>

#include "mcap/records.hpp"

namespace blf::mcap {

class ChunkVisitor {
 public:
  virtual ~ChunkVisitor() = default;
  // `offset`: where the record starts in the uncompressed records. A visitor that rejects a
  // record throws McapError(offset, problem); read_chunk reports it at the chunk's file offset.
  virtual void schema(Schema&& s, std::uint64_t offset) = 0;
  virtual void channel(Channel&& c, std::uint64_t offset) = 0;
  virtual void message(Message&& m, std::uint64_t offset) = 0;
};

// `content` is the Chunk record's content and `at` the file offset of the record. Checks: known
// compression, uncompressed_size <= max_uncompressed, exact decompressed size, uncompressed_crc
// (when non-zero), record framing inside, only Schema/Channel/Message records inside (0x80+ are
// skipped), and message_start/end_time equal to the messages' log time range. `scratch` holds the
// uncompressed records afterwards. Every problem is an McapError at `at` naming what is wrong.
ChunkHeader read_chunk(ByteSpan content, std::uint64_t at, std::uint64_t max_uncompressed,
                       Bytes& scratch, ChunkVisitor& visitor);

}  // namespace blf::mcap
