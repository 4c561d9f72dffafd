#pragma once
// Files under common/mcap: a sink that counts and checksums what it writes, and a random-access
// source over a file or over memory. Internal to common/mcap.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "mcap/crc32.hpp"
#include "mcap/records.hpp"

namespace blf::mcap {

class FileSink {
 public:
  // Creates (truncates) `path`; McapError on failure.
  explicit FileSink(const std::string& path);
  ~FileSink();
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;
  void write(ByteSpan bytes);
  std::uint64_t offset() const { return offset_; }
  // CRC-32 of every byte written so far.
  std::uint32_t crc() const { return crc_.value(); }
  // fflush: what was written survives the process being killed (the kernel holds it).
  void flush();
  // flush, then fsync: it also survives a crash of the machine.
  void sync();
  // sync() and fclose(); McapError if anything failed.
  void close();

 private:
  [[noreturn]] void fail(const char* what) const;
  std::string path_;
  std::FILE* f_ = nullptr;
  std::uint64_t offset_ = 0;
  Crc32 crc_;
};

class Source {
 public:
  virtual ~Source() = default;
  virtual std::uint64_t size() const = 0;
  // Reads exactly `n` bytes at `offset` (the caller checks the range); McapError on failure.
  virtual void read(std::uint64_t offset, std::size_t n, std::uint8_t* dst) const = 0;
  // Reads [offset, offset + n) after checking it lies inside the file; `what` names it in errors.
  Bytes read_range(std::uint64_t offset, std::uint64_t n, const char* what) const;
};

std::unique_ptr<Source> open_file_source(const std::string& path);
// Does not copy: `bytes` must outlive the source.
std::unique_ptr<Source> memory_source(ByteSpan bytes);

}  // namespace blf::mcap
