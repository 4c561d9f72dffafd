#include "mcap/chunk.hpp"

#include <algorithm>

#include "mcap/compression.hpp"
#include "mcap/crc32.hpp"

namespace blf::mcap {

ChunkHeader read_chunk(ByteSpan content, std::uint64_t at, std::uint64_t max_uncompressed,
                       Bytes& scratch, ChunkVisitor& visitor) {
  ByteSpan records;
  const ChunkHeader h = parse_chunk(content, at + kRecordPrefix, records);
  if (!compression_supported(h.compression))
    throw McapError(at, "Chunk uses unsupported compression '" + h.compression +
                            "' (this reader handles \"\" and \"zstd\")");
  if (h.uncompressed_size > max_uncompressed)
    throw McapError(at, "Chunk declares uncompressed_size " + std::to_string(h.uncompressed_size) +
                            ", above the reader's limit of " + std::to_string(max_uncompressed));
  decompress(h.compression, records, h.uncompressed_size, scratch, at);
  if (h.uncompressed_crc != 0) {
    const std::uint32_t c = crc32(scratch);
    if (c != h.uncompressed_crc)
      throw McapError(at, "Chunk CRC mismatch: uncompressed_crc says " +
                              std::to_string(h.uncompressed_crc) + ", the records give " +
                              std::to_string(c));
  }
  std::uint64_t first = 0, last = 0, count = 0;
  Decoder d(scratch, 0, "Chunk");
  try {
    while (!d.done()) {
      const RecordView r = next_record(d, "chunk");
      const std::uint64_t off = r.offset;
      switch (static_cast<Op>(r.op)) {
        case Op::kSchema:
          visitor.schema(parse_schema(r.content, off + kRecordPrefix), off);
          break;
        case Op::kChannel:
          visitor.channel(parse_channel(r.content, off + kRecordPrefix), off);
          break;
        case Op::kMessage: {
          Message m = parse_message(r.content, off + kRecordPrefix);
          first = count == 0 ? m.log_time : std::min(first, m.log_time);
          last = count == 0 ? m.log_time : std::max(last, m.log_time);
          ++count;
          visitor.message(std::move(m), off);
          break;
        }
        default:
          if (r.op < 0x80)
            throw McapError(off, std::string(op_name(r.op)) + " record is not allowed in a chunk");
      }
    }
  } catch (const McapError& e) {
    throw McapError(
        at, "in Chunk, at uncompressed offset " + std::to_string(e.offset()) + ": " + e.problem());
  }
  if (first != h.message_start_time || last != h.message_end_time)
    throw McapError(at, "Chunk message_start/end_time " + std::to_string(h.message_start_time) +
                            "/" + std::to_string(h.message_end_time) +
                            " differ from its messages' log times " + std::to_string(first) + "/" +
                            std::to_string(last));
  return h;
}

}  // namespace blf::mcap
