#pragma once
// Chunk compression: "" (none) and "zstd" (libzstd frames). Internal to common/mcap.
#include <cstdint>
#include <memory>
#include <string>

#include "mcap/records.hpp"

namespace blf::mcap {

bool compression_supported(const std::string& compression);

class Compressor {
 public:
  // Throws std::invalid_argument for a compression other than "" and "zstd".
  Compressor(std::string compression, int zstd_level);
  ~Compressor();
  Compressor(const Compressor&) = delete;
  Compressor& operator=(const Compressor&) = delete;
  const std::string& name() const { return name_; }
  // Returns `in` itself for "", else the compressed bytes (in an internal buffer).
  ByteSpan compress(ByteSpan in);

 private:
  struct Ctx;
  std::string name_;
  int level_;
  std::unique_ptr<Ctx> ctx_;
  Bytes out_;
};

// Decompresses a chunk's records into `out` (resized to exactly `uncompressed_size`). Allocation
// grows with the output actually produced, never beyond `uncompressed_size`. Every problem (unknown
// compression, corrupt frame, size mismatch) is an McapError at `at`.
void decompress(const std::string& compression, ByteSpan in, std::uint64_t uncompressed_size,
                Bytes& out, std::uint64_t at);

}  // namespace blf::mcap
