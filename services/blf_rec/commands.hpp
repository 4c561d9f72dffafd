#pragma once
// What blf_rec's info, export and recover commands do, as functions (main.cpp is the command
// line around them; tests/fuzz/blf_rec_fuzz.cpp feeds them arbitrary files). No DDS.
//
// Every problem with an input is an mcap::McapError (the container: truncated, corrupt, foreign)
// or a rec::Error (a payload that does not decode by its recorded schema, an output that cannot
// be written); no other exception escapes for any input file.
#include <cstdint>
#include <functional>
#include <ostream>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcap/mcap_reader.hpp"
#include "mcap/recover.hpp"

namespace blf::rec {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ---- info: topics, types, counts, rates and duration

struct TopicSummary {
  std::string topic;
  std::string type;  // schema name, "-" for a channel without one
  std::uint64_t messages = 0;
  double rate_hz = 0.0;  // messages over the whole recording's duration
};

struct Summary {
  std::uint64_t message_count = 0;
  std::uint32_t chunk_count = 0;
  double duration_s = 0.0;               // first to last message log time
  std::string library;                   // the writer named in the Header
  std::vector<TopicSummary> topics;      // every channel, by channel id
  std::vector<mcap::Metadata> metadata;  // e.g. "scenario": what the recorder flew (recording.md)
};

// Scans the whole file (every check of the strict reader).
Summary summarize(mcap::McapReader& reader);
Summary summarize(const std::string& path);
// What `blf_rec info` prints.
std::string format_summary(const std::string& file, const Summary& s);

// ---- latency: per topic, from the stamps (docs/recording.md)

struct Distribution {
  std::uint64_t count = 0;
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0;
};
struct TopicLatency {
  std::string topic;
  // publish time - the wall time of the VehicleState the sample derives from: the latency
  // accumulated along the chain up to this topic's writer (needs the recording's clock offset)
  Distribution state_age;
  // log time - publish time: this one hop, writer to recorder (real-time recordings only, whose
  // log time is the reception time)
  Distribution hop;
};
// Every stamped topic of a blfnav recording. Throws rec::Error if the recording lacks its
// "recording" metadata (made before it was kept).
std::vector<TopicLatency> latency(mcap::McapReader& reader);
std::string format_latency(const std::string& file, const std::vector<TopicLatency>& rows);

// ---- export: one CSV per topic, one column per field of its recorded type

// The schema names (e.g. "blf_msgs::VehicleState") export can decode ("cdr" channels only).
const std::set<std::string>& decodable_types();
// The CSV file name of a topic: the topic with every character outside [A-Za-z0-9_.-] replaced
// by '_', a leading '.' by '_', at most 120 characters, then ".csv". Always one plain file name
// (never a path, "." or ".."); the system's topics map to themselves ("VehicleState.csv").
std::string csv_file_name(const std::string& topic);

struct ExportOptions {
  std::set<std::string> topics;  // empty: every topic
  // Told about every channel skipped for want of a decoder (topic and why).
  std::function<void(const std::string&)> warn;
  mcap::ReaderOptions reader;
};

struct ExportResult {
  std::uint64_t rows = 0;
  std::size_t files = 0;  // CSV files written (one per exported topic)
};

// Opens the stream a CSV file is written to, given its file name (from csv_file_name, made unique
// per file); it must stay valid until export_csv returns.
using SinkFactory = std::function<std::ostream&(const std::string& file_name)>;

// Every message of an exported channel becomes one row: log and publish time, then its fields.
// The summary's channels get a file (with its header) even without messages; a channel defined
// only in the data section gets one when its first message arrives. Two channels share a file
// when they have the same topic and schema; otherwise a later one gets "NAME~ID.csv".
ExportResult export_csv(mcap::McapReader& reader, const ExportOptions& options,
                        const SinkFactory& open);
// export_csv into files in `dir` (created if needed); rec::Error if one cannot be written.
ExportResult export_to_dir(const std::string& path, const std::string& dir,
                           const ExportOptions& options);
// What `blf_rec export` prints.
std::string format_export(const std::string& dir, const ExportResult& r);

// ---- recover: rebuild a complete file from a damaged one

// mcap::recover; rec::Error if `out` is the input itself.
mcap::Recovery recover_file(const std::string& damaged, const std::string& out);
// What `blf_rec recover` prints.
std::string format_recovery(const std::string& out, const mcap::Recovery& r);

}  // namespace blf::rec
