// libFuzzer target for common/mcap. Any input must end in a clean McapError or a success, never
// in a crash, a sanitizer report, a leak or another exception. Every input is also recovered, and
// what recover() writes must then pass the strict reader with exactly the messages it kept.
// Built and run by tests/fuzz/run_fuzz.sh (clang, -fsanitize=fuzzer,address,undefined).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string>

#include "mcap/mcap_reader.hpp"
#include "mcap/recover.hpp"

namespace {

using blf::mcap::McapError;
using blf::mcap::McapReader;
using blf::mcap::ReaderOptions;

const std::string& scratch(const char* what) {
  static const std::string dir = [] {
    const char* d = std::getenv("BLF_FUZZ_SCRATCH");
    return std::string(d != nullptr ? d : "/tmp") + "/blf_mcap_fuzz_" + std::to_string(::getpid());
  }();
  static const std::string in = dir + "_in.mcap", out = dir + "_out.mcap";
  return what[0] == 'i' ? in : out;
}

void read_all(std::span<const std::uint8_t> bytes, bool allow_unfinished) {
  ReaderOptions o;
  o.allow_unfinished = allow_unfinished;
  o.max_chunk_size = std::uint64_t{64} << 20;
  try {
    McapReader r = McapReader::from_bytes(bytes, o);
    std::uint64_t n = 0;
    const auto res = r.scan([&](const blf::mcap::Message&) { ++n; });
    if (res.message_count != n) std::abort();
  } catch (const McapError& e) {
    if (e.problem().empty()) std::abort();
  }
}

void recover_and_check(std::span<const std::uint8_t> bytes) {
  std::FILE* f = std::fopen(scratch("in").c_str(), "wb");
  if (f == nullptr) std::abort();
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) std::abort();
  std::fclose(f);
  blf::mcap::Recovery rec;
  try {
    rec = blf::mcap::recover(scratch("in"), scratch("out"));
  } catch (const McapError&) {
    return;  // not an MCAP file, or no Header: nothing to recover
  }
  try {  // what recover() writes is a complete, valid file
    McapReader r(scratch("out"));
    if (r.scan().message_count != rec.messages_kept) std::abort();
  } catch (const McapError& e) {
    std::fprintf(stderr, "recovered file rejected: %s\n", e.what());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  read_all(bytes, false);
  read_all(bytes, true);
  recover_and_check(bytes);
  return 0;
}
