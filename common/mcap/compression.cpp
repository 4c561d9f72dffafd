#include "mcap/compression.hpp"

#include <zstd.h>

#include <algorithm>
#include <stdexcept>

namespace blf::mcap {

bool compression_supported(const std::string& compression) {
  return compression.empty() || compression == "zstd";
}

struct Compressor::Ctx {
  ZSTD_CCtx* cctx = nullptr;
  ~Ctx() { ZSTD_freeCCtx(cctx); }
};

Compressor::Compressor(std::string compression, int zstd_level)
    : name_(std::move(compression)), level_(zstd_level), ctx_(std::make_unique<Ctx>()) {
  if (!compression_supported(name_))
    throw std::invalid_argument("MCAP writer: unsupported compression '" + name_ +
                                "' (use \"\" or \"zstd\")");
  if (name_ == "zstd") {
    ctx_->cctx = ZSTD_createCCtx();
    if (ctx_->cctx == nullptr) throw std::bad_alloc();
  }
}

Compressor::~Compressor() = default;

ByteSpan Compressor::compress(ByteSpan in) {
  if (name_.empty()) return in;
  out_.resize(ZSTD_compressBound(in.size()));
  const std::size_t n =
      ZSTD_compressCCtx(ctx_->cctx, out_.data(), out_.size(), in.data(), in.size(), level_);
  if (ZSTD_isError(n))
    throw std::runtime_error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
  return ByteSpan(out_.data(), n);
}

namespace {

struct DCtx {
  ZSTD_DCtx* p = ZSTD_createDCtx();
  ~DCtx() { ZSTD_freeDCtx(p); }
};

void zstd_decompress(ByteSpan in, std::uint64_t size, Bytes& out, std::uint64_t at) {
  DCtx d;
  if (d.p == nullptr) throw std::bad_alloc();
  // Start small (a corrupt header may claim any size) and double as real output appears.
  std::uint64_t cap =
      std::min<std::uint64_t>(size, 4 * static_cast<std::uint64_t>(in.size()) + 65536);
  out.resize(static_cast<std::size_t>(cap));
  ZSTD_inBuffer ib{in.data(), in.size(), 0};
  ZSTD_outBuffer ob{out.data(), out.size(), 0};
  std::uint8_t scratch = 0;
  for (;;) {
    const bool at_limit = ob.pos == ob.size && ob.size == size;
    if (ob.pos == ob.size && !at_limit) {
      cap = std::min<std::uint64_t>(size, std::max<std::uint64_t>(2 * cap, 65536));
      out.resize(static_cast<std::size_t>(cap));
      ob.dst = out.data();
      ob.size = out.size();
    }
    // At the declared size, one byte of scratch tells whether the frame holds more.
    ZSTD_outBuffer sb{&scratch, 1, 0};
    ZSTD_outBuffer* o = at_limit ? &sb : &ob;
    const std::size_t ret = ZSTD_decompressStream(d.p, o, &ib);
    if (ZSTD_isError(ret))
      throw McapError(at, std::string("zstd chunk is corrupt: ") + ZSTD_getErrorName(ret));
    if (sb.pos > 0)
      throw McapError(
          at, "zstd chunk decompresses to more than its uncompressed_size " + std::to_string(size));
    if (ret == 0 && ib.pos == ib.size) break;
    if (ib.pos == ib.size && o->pos < o->size)
      throw McapError(at, "zstd chunk is truncated (frame incomplete)");
  }
  if (ob.pos != size)
    throw McapError(at, "zstd chunk decompresses to " + std::to_string(ob.pos) +
                            " bytes, its uncompressed_size says " + std::to_string(size));
  out.resize(ob.pos);
}

}  // namespace

void decompress(const std::string& compression, ByteSpan in, std::uint64_t uncompressed_size,
                Bytes& out, std::uint64_t at) {
  if (compression.empty()) {
    if (in.size() != uncompressed_size)
      throw McapError(at, "uncompressed chunk holds " + std::to_string(in.size()) +
                              " bytes, its uncompressed_size says " +
                              std::to_string(uncompressed_size));
    out.assign(in.begin(), in.end());
    return;
  }
  if (compression == "zstd") return zstd_decompress(in, uncompressed_size, out, at);
  throw McapError(at, "unsupported chunk compression '" + compression +
                          "' (this reader handles \"\" and \"zstd\")");
}

}  // namespace blf::mcap
