#include "blf_rec/commands.hpp"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <span>
#include <sstream>

#include "cdr_codec.hpp"
#include "idl_text.hpp"

namespace blf::rec {
namespace {

[[gnu::format(printf, 2, 3)]] void appendf(std::string& out, const char* format, ...) {
  std::va_list args, again;
  va_start(args, format);
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, format, args);
  va_end(args);
  if (n > 0) {
    const std::size_t at = out.size();
    out.resize(at + static_cast<std::size_t>(n) + 1);
    std::vsnprintf(out.data() + at, static_cast<std::size_t>(n) + 1, format, again);
    out.resize(at + static_cast<std::size_t>(n));
  }
  va_end(again);
}

// Per schema name: the CSV columns of its blf::msg type and the row writer (msg::CdrError on a
// payload that does not decode).
struct Codec {
  std::vector<std::string> columns;
  void (*row)(std::span<const std::uint8_t> payload, std::ostream& out) = nullptr;
};

const std::map<std::string, Codec>& codecs() {
  static const std::map<std::string, Codec> all = [] {
    std::map<std::string, Codec> c;
#define BLF_CODEC(Type, TypeName)                                           \
  {                                                                         \
    Codec k;                                                                \
    msg::csv_header(static_cast<const msg::Type*>(nullptr), "", k.columns); \
    k.row = [](std::span<const std::uint8_t> payload, std::ostream& out) {  \
      msg::Type m;                                                          \
      msg::CdrReader rd(payload);                                           \
      msg::decode(rd, m);                                                   \
      msg::csv_row(m, out);                                                 \
    };                                                                      \
    c.emplace(TypeName, std::move(k));                                      \
  }
    BLF_FOR_EACH_TOPIC_TYPE_NAME(BLF_CODEC)
#undef BLF_CODEC
    return c;
  }();
  return all;
}

std::string u(std::uint64_t v) {
  return std::to_string(v);
}

// Per schema name of a stamped type: the stamp's state_wall_time_ns of a payload (CdrError if it
// does not decode).
using StampReader = long long (*)(std::span<const std::uint8_t> payload);
template <class T>
void add_stamp_reader(std::map<std::string, StampReader>& r, const char* type_name) {
  if constexpr (requires(T m) { m.stamp.state_wall_time_ns; }) {
    r.emplace(type_name, [](std::span<const std::uint8_t> payload) -> long long {
      T m;
      msg::CdrReader rd(payload);
      msg::decode(rd, m);
      return m.stamp.state_wall_time_ns;
    });
  }
}
const std::map<std::string, StampReader>& stamp_readers() {
  static const std::map<std::string, StampReader> all = [] {
    std::map<std::string, StampReader> r;
#define BLF_STAMP(Type, TypeName) add_stamp_reader<msg::Type>(r, TypeName);
    BLF_FOR_EACH_TOPIC_TYPE_NAME(BLF_STAMP)
#undef BLF_STAMP
    return r;
  }();
  return all;
}

Distribution distribution(std::vector<double> v) {
  Distribution d;
  d.count = v.size();
  if (v.empty()) return d;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  d.p50_ms = at(0.5);
  d.p90_ms = at(0.9);
  d.p99_ms = at(0.99);
  d.max_ms = v.back();
  return d;
}

}  // namespace

std::vector<TopicLatency> latency(mcap::McapReader& reader) {
  struct Stamped {
    long long publish_ns, log_ns, state_ns;
  };
  std::map<std::uint16_t, std::vector<Stamped>> samples;
  std::map<std::uint16_t, StampReader> by_channel;
  const mcap::ScanResult scan = reader.scan([&](const mcap::Message& m) {
    auto it = by_channel.find(m.channel_id);
    if (it == by_channel.end()) {
      const mcap::Channel& ch = reader.channels().at(m.channel_id);
      const auto schema = reader.schemas().find(ch.schema_id);
      StampReader f = nullptr;
      if (schema != reader.schemas().end() && ch.message_encoding == "cdr") {
        const auto r = stamp_readers().find(schema->second.name);
        if (r != stamp_readers().end()) f = r->second;
      }
      it = by_channel.emplace(m.channel_id, f).first;
    }
    if (it->second == nullptr) return;
    try {
      samples[m.channel_id].push_back({static_cast<long long>(m.publish_time),
                                       static_cast<long long>(m.log_time), it->second(m.data)});
    } catch (const msg::CdrError& e) {
      throw Error("latency: " + reader.channels().at(m.channel_id).topic +
                  ": a message does not decode: " + e.what());
    }
  });
  const mcap::Metadata* rec = nullptr;
  for (const mcap::Metadata& m : scan.metadata) {
    if (m.name == "recording") rec = &m;
  }
  if (rec == nullptr || !rec->metadata.count("monotonic_to_realtime_ns"))
    throw Error(
        "latency: no \"recording\" metadata with the clock offset (not the recorder's, or "
        "recorded before blf_rec latency existed)");
  long long offset = 0;
  try {
    offset = std::stoll(rec->metadata.at("monotonic_to_realtime_ns"));
  } catch (const std::exception&) {
    throw Error("latency: the recording's monotonic_to_realtime_ns is not a number");
  }
  const auto log_time = rec->metadata.find("log_time");
  const bool reception = log_time != rec->metadata.end() && log_time->second == "reception";
  std::vector<TopicLatency> out;
  for (const auto& [id, v] : samples) {
    std::vector<double> age, hop;
    for (const Stamped& x : v) {
      age.push_back(static_cast<double>(x.publish_ns - (x.state_ns + offset)) * 1e-6);
      if (reception) hop.push_back(static_cast<double>(x.log_ns - x.publish_ns) * 1e-6);
    }
    out.push_back({reader.channels().at(id).topic, distribution(std::move(age)),
                   distribution(std::move(hop))});
  }
  return out;
}

std::string format_latency(const std::string& file, const std::vector<TopicLatency>& rows) {
  std::string out = file + ": latency per topic [ms], from the stamps\n";
  out += "  state age: publish time - the wall time of the VehicleState it derives from\n";
  out += "  hop: reception - publish time (real-time recordings)\n";
  appendf(out, "%-24s %8s %9s %9s %9s %9s   %9s %9s\n", "topic", "samples", "age p50", "age p90",
          "age p99", "age max", "hop p50", "hop p99");
  for (const TopicLatency& r : rows) {
    const Distribution& a = r.state_age;
    appendf(out, "%-24s %8llu %9.3f %9.3f %9.3f %9.3f", r.topic.c_str(),
            static_cast<unsigned long long>(a.count), a.p50_ms, a.p90_ms, a.p99_ms, a.max_ms);
    if (r.hop.count > 0) {
      appendf(out, "   %9.3f %9.3f\n", r.hop.p50_ms, r.hop.p99_ms);
    } else {
      out += "           -         -\n";
    }
  }
  return out;
}

Summary summarize(mcap::McapReader& reader) {
  const mcap::ScanResult s = reader.scan();
  Summary out;
  out.message_count = s.message_count;
  out.chunk_count = s.chunk_count;
  out.duration_s =
      s.message_count ? static_cast<double>(s.message_end_time - s.message_start_time) * 1e-9 : 0.0;
  out.library = reader.header().library;
  out.metadata = s.metadata;
  for (const auto& [id, ch] : reader.channels()) {
    TopicSummary t;
    t.topic = ch.topic;
    const auto schema = reader.schemas().find(ch.schema_id);
    t.type = schema == reader.schemas().end() ? "-" : schema->second.name;
    const auto n = s.channel_message_counts.find(id);
    t.messages = n == s.channel_message_counts.end() ? 0 : n->second;
    t.rate_hz = out.duration_s > 0 ? static_cast<double>(t.messages) / out.duration_s : 0.0;
    out.topics.push_back(std::move(t));
  }
  return out;
}

Summary summarize(const std::string& path) {
  mcap::McapReader reader(path);
  return summarize(reader);
}

std::string format_summary(const std::string& file, const Summary& s) {
  std::string out;
  appendf(out, "%s: %llu messages in %u chunks, %.3f s, library '%s'\n", file.c_str(),
          static_cast<unsigned long long>(s.message_count), s.chunk_count, s.duration_s,
          s.library.c_str());
  appendf(out, "%-24s %-36s %10s %10s\n", "topic", "type", "messages", "rate[Hz]");
  for (const auto& t : s.topics)
    appendf(out, "%-24s %-36s %10llu %10.1f\n", t.topic.c_str(), t.type.c_str(),
            static_cast<unsigned long long>(t.messages), t.rate_hz);
  for (const auto& m : s.metadata) {
    if (m.name != "scenario") {
      appendf(out, "metadata '%s' (%zu keys)\n", m.name.c_str(), m.metadata.size());
      continue;
    }
    auto get = [&](const char* k) {
      const auto it = m.metadata.find(k);
      return it == m.metadata.end() ? std::string("?") : it->second;
    };
    std::string sets = get("overrides");
    std::replace(sets.begin(), sets.end(), '\n', ' ');
    appendf(out, "scenario '%s' from %s, digest %s, overrides: %s\n", get("name").c_str(),
            get("file").c_str(), get("digest").c_str(), sets.empty() ? "none" : sets.c_str());
  }
  return out;
}

const std::set<std::string>& decodable_types() {
  static const std::set<std::string> names = [] {
    std::set<std::string> n;
    for (const auto& [name, codec] : codecs()) n.insert(name);
    return n;
  }();
  return names;
}

std::string csv_file_name(const std::string& topic) {
  std::string name = topic.substr(0, 120);
  for (char& c : name) {
    const bool plain = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                       c == '_' || c == '-' || c == '.';
    if (!plain) c = '_';
  }
  if (name.empty() || name[0] == '.') name.insert(name.begin(), '_');
  return name + ".csv";
}

ExportResult export_csv(mcap::McapReader& reader, const ExportOptions& options,
                        const SinkFactory& open) {
  struct File {
    std::ostream* out;
    std::string topic, type;  // the channels written into it
  };
  struct Exported {
    const File* file;
    const Codec* codec;
    std::uint64_t messages = 0;
  };
  std::map<std::string, File> files;           // by file name
  std::map<std::uint16_t, Exported> exported;  // by channel id
  std::set<std::uint16_t> skipped;

  // Decides what happens to a channel's messages. With `defer_unknown_schema`, a channel whose
  // schema is not known yet (the summary may list a channel without its schema) is left
  // undecided: its first message settles it, by the data section's schema.
  auto decide = [&](const mcap::Channel& ch, bool defer_unknown_schema) {
    if (!options.topics.empty() && options.topics.count(ch.topic) == 0) {
      skipped.insert(ch.id);
      return;
    }
    const auto schema = reader.schemas().find(ch.schema_id);
    if (schema == reader.schemas().end() && ch.schema_id != 0 && defer_unknown_schema) return;
    const auto codec =
        schema == reader.schemas().end() ? codecs().end() : codecs().find(schema->second.name);
    if (codec == codecs().end() || ch.message_encoding != "cdr") {
      if (options.warn) options.warn(ch.topic + " (no decoder for its schema)");
      skipped.insert(ch.id);
      return;
    }
    const std::string& type = schema->second.name;
    std::string name = csv_file_name(ch.topic);
    for (;;) {
      const auto f = files.find(name);
      if (f == files.end()) break;
      if (f->second.topic == ch.topic && f->second.type == type) break;  // shares the file
      name = name.substr(0, name.size() - 4) + "~" + u(ch.id) + ".csv";
    }
    auto f = files.find(name);
    if (f == files.end()) {
      std::ostream& out = open(name);
      out << "log_time_ns,publish_time_ns";
      for (const auto& col : codec->second.columns) out << ',' << col;
      out << '\n';
      f = files.emplace(name, File{&out, ch.topic, type}).first;
    }
    exported[ch.id] = Exported{&f->second, &codec->second};
  };

  for (const auto& [id, ch] : reader.channels()) decide(ch, true);  // the summary's channels

  ExportResult result;
  std::ostringstream line;
  line.precision(17);  // every double round-trips
  reader.scan([&](const mcap::Message& m) {
    if (skipped.count(m.channel_id) != 0) return;
    auto it = exported.find(m.channel_id);
    if (it == exported.end()) {
      // The reader has defined the channel (and its schema) before any message on it.
      decide(reader.channels().at(m.channel_id), false);
      it = exported.find(m.channel_id);
      if (it == exported.end()) return;
    }
    Exported& e = it->second;
    line.str("");
    line << m.log_time << ',' << m.publish_time;
    try {
      e.codec->row(m.data, line);
    } catch (const msg::CdrError& err) {
      throw Error("export: " + e.file->topic + ": message " + u(e.messages + 1) + " (log time " +
                  u(m.log_time) + ") does not decode as " + e.file->type + ": " + err.what());
    }
    line << '\n';
    *e.file->out << line.view();
    ++e.messages;
    ++result.rows;
  });
  result.files = files.size();
  return result;
}

ExportResult export_to_dir(const std::string& path, const std::string& dir,
                           const ExportOptions& options) {
  namespace fs = std::filesystem;
  mcap::McapReader reader(path, options.reader);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("export: cannot create the folder " + dir + ": " + ec.message());
  std::map<std::string, std::unique_ptr<std::ofstream>> files;
  const auto open = [&](const std::string& name) -> std::ostream& {
    auto f = std::make_unique<std::ofstream>(fs::path(dir) / name);
    if (!*f) throw Error("export: cannot create " + (fs::path(dir) / name).string());
    return *files.emplace(name, std::move(f)).first->second;
  };
  const ExportResult r = export_csv(reader, options, open);
  for (auto& [name, f] : files) {
    f->close();
    if (f->fail()) throw Error("export: writing " + (fs::path(dir) / name).string() + " failed");
  }
  return r;
}

std::string format_export(const std::string& dir, const ExportResult& r) {
  std::string out;
  appendf(out, "exported %llu rows of %zu topics into %s\n",
          static_cast<unsigned long long>(r.rows), r.files, dir.c_str());
  return out;
}

mcap::Recovery recover_file(const std::string& damaged, const std::string& out) {
  try {
    return mcap::recover(damaged, out);
  } catch (const std::invalid_argument& e) {
    throw Error(e.what());
  }
}

std::string format_recovery(const std::string& out, const mcap::Recovery& r) {
  std::string text;
  appendf(text, "recovered %llu messages in %u chunks into %s; dropped %llu bytes (%s)\n",
          static_cast<unsigned long long>(r.messages_kept), r.chunks_kept, out.c_str(),
          static_cast<unsigned long long>(r.bytes_dropped), r.stop_reason.c_str());
  return text;
}

}  // namespace blf::rec
