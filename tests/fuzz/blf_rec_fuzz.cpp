// libFuzzer target for blf_rec's commands (services/blf_rec/commands.hpp): every input is a file
// given to `info`, to `export` (every message CDR-decoded into CSV rows by its recorded schema)
// and to `recover`, whose output then goes through info and export again, as files.
// Never a crash, a sanitizer report, a leak or a hang (libFuzzer -timeout), and every failure is
// an mcap::McapError or a rec::Error with a message: any other exception escapes and aborts.
// Checked on success:
//  - info: the per-topic counts add up to the message count; duration and rates are finite;
//  - export: one row per message of each decodable channel, every row as many columns as its
//    file's header, file names that are plain, distinct names; info and export agree on whether
//    the container is valid;
//  - recover: its output passes info with exactly the messages it kept, and export as files.
// Built and run by tests/fuzz/run_fuzz.sh (clang, -fsanitize=fuzzer,address,undefined).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <sstream>
#include <string>

#include "blf_rec/commands.hpp"

namespace {

namespace fs = std::filesystem;
using blf::mcap::McapError;
using blf::mcap::McapReader;
using blf::mcap::ReaderOptions;

[[noreturn]] void fail(const std::string& why) {
  std::fprintf(stderr, "blf_rec_fuzz: %s\n", why.c_str());
  std::abort();
}

ReaderOptions reader_options() {
  ReaderOptions o;  // the tool's options, with a smaller chunk limit (fuzzer memory)
  o.max_chunk_size = std::uint64_t{64} << 20;
  return o;
}

const std::string& scratch() {
  static const std::string dir = [] {
    const char* d = std::getenv("BLF_FUZZ_SCRATCH");
    return std::string(d != nullptr ? d : "/tmp") + "/blf_rec_fuzz_" + std::to_string(::getpid());
  }();
  return dir;
}

// How an attempt ended: the problem's text, or empty for success.
template <class F>
std::string attempt(const F& f) {
  try {
    f();
  } catch (const McapError& e) {
    if (e.problem().empty()) fail("McapError without a problem");
    return std::string("mcap: ") + e.what();
  } catch (const blf::rec::Error& e) {
    if (std::string(e.what()).empty()) fail("rec::Error without a message");
    return std::string("rec: ") + e.what();
  }
  return "";
}

void check_summary(const blf::rec::Summary& s) {
  std::uint64_t sum = 0;
  for (const auto& t : s.topics) {
    sum += t.messages;
    if (!std::isfinite(t.rate_hz) || t.rate_hz < 0) fail("rate of " + t.topic + " not finite");
  }
  if (sum != s.message_count) fail("per-topic counts do not add up to the message count");
  if (!std::isfinite(s.duration_s) || s.duration_s < 0) fail("duration not finite");
  (void)blf::rec::format_summary("fuzz.mcap", s);
}

// Messages on channels export decodes, counted by a reader of its own.
std::uint64_t decodable_messages(std::span<const std::uint8_t> bytes) {
  McapReader r = McapReader::from_bytes(bytes, reader_options());
  std::uint64_t n = 0;
  r.scan([&](const blf::mcap::Message& m) {
    const auto& ch = r.channels().at(m.channel_id);
    const auto s = r.schemas().find(ch.schema_id);
    if (ch.message_encoding == "cdr" && s != r.schemas().end() &&
        blf::rec::decodable_types().count(s->second.name) != 0)
      ++n;
  });
  return n;
}

// One file name in the folder: [A-Za-z0-9_.~-], not hidden, ".csv" at the end.
bool plain_csv_name(const std::string& name) {
  if (name.size() < 5 || name[0] == '.' || name.substr(name.size() - 4) != ".csv") return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.' || c == '~' || c == '-';
  });
}

std::size_t columns(const std::string& line) {
  return static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
}

// Every file: a header, then rows of as many columns; returns the number of rows.
std::uint64_t check_csv(const std::map<std::string, std::ostringstream>& files) {
  std::uint64_t rows = 0;
  for (const auto& [name, out] : files) {
    std::istringstream in(out.str());
    std::string header, line;
    if (!std::getline(in, header) || header.rfind("log_time_ns,publish_time_ns", 0) != 0)
      fail(name + ": no header");
    while (std::getline(in, line)) {
      if (columns(line) != columns(header)) fail(name + ": a row does not match the header");
      ++rows;
    }
  }
  return rows;
}

void info_and_export(std::span<const std::uint8_t> bytes) {
  blf::rec::Summary summary;
  const std::string info_error = attempt([&] {
    McapReader r = McapReader::from_bytes(bytes, reader_options());
    summary = blf::rec::summarize(r);
  });
  if (info_error.empty()) check_summary(summary);

  std::map<std::string, std::ostringstream> files;
  blf::rec::ExportOptions o;
  o.reader = reader_options();
  o.warn = [](const std::string& what) {
    if (what.empty()) fail("empty warning");
  };
  blf::rec::ExportResult res;
  const std::string export_error = attempt([&] {
    McapReader r = McapReader::from_bytes(bytes, reader_options());
    res = blf::rec::export_csv(r, o, [&](const std::string& name) -> std::ostream& {
      if (!plain_csv_name(name)) fail("file name '" + name + "' is not a plain CSV name");
      if (files.count(name) != 0) fail("file '" + name + "' opened twice");
      return files[name];
    });
  });
  // The container is valid or not whatever is done with its messages: export stops at the same
  // McapError as info, unless a payload that does not decode stopped it first.
  const bool export_container_error = export_error.rfind("mcap: ", 0) == 0;
  if ((export_error.empty() && !info_error.empty()) ||
      (export_container_error && export_error != info_error))
    fail("info says '" + info_error + "' but export says '" + export_error + "'");
  if (!export_error.empty()) return;
  if (res.files != files.size()) fail("export miscounts its files");
  if (check_csv(files) != res.rows) fail("export miscounts its rows");
  if (res.rows != decodable_messages(bytes)) fail("export left out messages it can decode");
  (void)blf::rec::format_export("out", res);
}

void recover_and_check(std::span<const std::uint8_t> bytes) {
  const std::string in = scratch() + "_in.mcap", out = scratch() + "_out.mcap";
  const std::string csv = scratch() + "_csv";
  std::FILE* f = std::fopen(in.c_str(), "wb");
  if (f == nullptr) fail("cannot write " + in);
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size())
    fail("cannot write " + in);
  std::fclose(f);
  blf::mcap::Recovery rec;
  if (!attempt([&] { rec = blf::rec::recover_file(in, out); }).empty()) return;
  (void)blf::rec::format_recovery(out, rec);
  blf::rec::Summary s;  // the tool's own reader options from here on, as the user runs it
  const std::string info_error = attempt([&] { s = blf::rec::summarize(out); });
  if (!info_error.empty()) fail("the recovered file fails info: " + info_error);
  check_summary(s);
  if (s.message_count != rec.messages_kept) fail("recover miscounts what it kept");
  const std::string export_error =
      attempt([&] { blf::rec::export_to_dir(out, csv, blf::rec::ExportOptions{}); });
  if (export_error.rfind("mcap: ", 0) == 0)
    fail("the recovered file fails export: " + export_error);
  std::error_code ec;
  fs::remove_all(csv, ec);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  info_and_export(bytes);
  recover_and_check(bytes);
  return 0;
}
