// recorder: subscribes to every topic of the system (raw CDR, either vendor) and writes one MCAP
// file: one omgidl schema per type (the IDL text), one channel per topic with its QoS in the
// metadata, the payloads exactly as received (message encoding "cdr"), zstd chunks, summary and
// index at close. Publish time is the writer's source timestamp (wall clock). Log time is, in
// lockstep, the sample's simulated time (its stamp; a sample without one takes the newest seen),
// as use_sim_time gives in ROS 2, so a viewer's timeline and `blf_rec info`'s rates follow the
// flight; in real time it is the reception time. The "recording" metadata says which.
// It flushes (closes the open chunk and fflush-es) every --flush-ms, so a SIGKILL loses at most
// the samples of the last --flush-ms; `blf_rec recover` rebuilds a readable file from the rest.
// It fsyncs only at close: a crash of the whole machine can lose more.
// Per topic and per writer (its DataWriter GUID) it counts what it received against the writer's
// sequence numbers and reports gaps: a second writer on a topic is tracked as its own stream.
#include <array>
#include <cmath>
#include <ctime>
#include <map>

#include "common/service.hpp"
#include "idl_text.hpp"
#include "mcap/mcap_writer.hpp"

using namespace blf;

namespace {

std::map<std::string, std::string> qos_metadata(const bus::QosProfile& q, const char* vendor) {
  auto ns = [](const std::optional<std::chrono::nanoseconds>& d) {
    return d ? std::to_string(d->count()) : std::string("infinite");
  };
  return {{"reliability", q.reliable ? "reliable" : "best_effort"},
          {"history", "keep_last " + std::to_string(q.history_depth)},
          {"durability", q.transient_local ? "transient_local" : "volatile"},
          {"deadline_ns", ns(q.deadline)},
          {"liveliness", "automatic"},
          {"liveliness_lease_ns", ns(q.liveliness_lease)},
          {"recorded_with", vendor}};
}

// One subscription: counts, and per-writer sequence tracking for gap detection.
struct Channel {
  bus::TopicId id;
  std::string name;
  std::uint16_t mcap_channel = 0;
  std::unique_ptr<bus::RawCdrReader> reader;
  std::uint64_t received = 0;
  std::uint64_t payload_bytes = 0;  // CDR payloads as received, encapsulation included [B]
  struct Span {
    std::uint64_t first, last, count;
    // Never wraps: a stream whose numbers repeat (two writers under one key, e.g. a GUID
    // Cyclone could no longer look up) counts as complete rather than as 10^19 missing.
    std::uint64_t missing() const {
      const std::uint64_t span = last - first + 1;
      return count >= span ? 0 : span - count;
    }
  };
  using Guid = std::array<std::uint8_t, 16>;
  // (writer GUID, stream key: vehicle and service) -> sequence numbers seen
  std::map<std::pair<Guid, std::uint64_t>, Span> writers;
  // Sequence numbers a writer used but that never arrived. take() interleaves the instances of a
  // keyed topic, so order is not checked, only the count against the range.
  std::uint64_t missing() const {
    std::uint64_t m = 0;
    for (const auto& [key, sp] : writers) m += sp.missing();
    return m;
  }
  // Per writer GUID: received and missing, as the report shows them.
  nlohmann::json per_writer() const {
    std::map<Guid, std::pair<std::uint64_t, std::uint64_t>> sum;  // received, missing
    for (const auto& [key, sp] : writers) {
      sum[key.first].first += sp.count;
      sum[key.first].second += sp.missing();
    }
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [guid, n] : sum) {
      std::uint8_t g[16];
      std::copy(guid.begin(), guid.end(), g);
      j[bus::guid_text(g)] = {{"received", n.first}, {"missing", n.second}};
    }
    return j;
  }
  // Decodes `sample` into the topic's struct and returns (writer key, sequence), if it has one;
  // `sim_time_s` gets the sample's simulated time, or stays as it was if it has none.
  std::function<std::optional<std::pair<std::uint64_t, std::uint64_t>>(bus::CdrSample&, bool&,
                                                                       double& sim_time_s)>
      take;
};

// Reader history: the recorder must not lose a sample while it writes a chunk, even on the
// depth-1 real-time streams (a reader's depth does not affect QoS compatibility).
constexpr int kRecorderDepth = 4096;

template <class T>
std::optional<std::pair<std::uint64_t, std::uint64_t>> sequence_of(const T& m) {
  if constexpr (requires { m.stamp.writer_seq; }) {
    std::uint64_t key = 0;
    if constexpr (requires { m.vehicle_id; }) key = m.vehicle_id;
    return std::pair{key, m.stamp.writer_seq};
  } else if constexpr (requires { m.heartbeat; }) {
    return std::pair{(std::uint64_t{m.vehicle_id} << 8) | m.service, m.heartbeat};
  } else {
    return std::nullopt;  // NavigationGoal: state, not a stream
  }
}

template <class T>
void bind(Channel& c, bus::Participant& p, const bus::QosProfile& q) {
  c.reader = p.make_cdr_reader(bus::TopicOf<T>::id, q);
  auto* r = c.reader.get();
  c.take = [r](bus::CdrSample& s, bool& got, double& sim_time_s) {
    T m;
    got = r->take(s, &m);
    if (!got) return std::optional<std::pair<std::uint64_t, std::uint64_t>>{};
    if constexpr (requires { m.stamp.sim_time_s; }) {
      sim_time_s = m.stamp.sim_time_s;
    } else if constexpr (requires { m.last_sim_time_s; }) {
      sim_time_s = std::max(sim_time_s, m.last_sim_time_s);
    }
    return sequence_of(m);
  };
}

void count(Channel& c, const bus::CdrSample& sample,
           const std::optional<std::pair<std::uint64_t, std::uint64_t>>& seq) {
  ++c.received;
  if (!seq) return;
  Channel::Guid g;
  std::copy(std::begin(sample.writer_guid), std::end(sample.writer_guid), g.begin());
  auto [it, fresh] =
      c.writers.emplace(std::pair{g, seq->first}, Channel::Span{seq->second, seq->second, 0});
  auto& sp = it->second;
  sp.first = std::min(sp.first, seq->second);
  sp.last = std::max(sp.last, seq->second);
  ++sp.count;
}

}  // namespace

int main(int argc, char** argv) {
  std::string file, compression = "zstd", only;
  int flush_ms = 200, drain_ms = 5;
  svc::Service s("recorder", argc, argv, [&](CLI::App& app) {
    app.add_option("--file", file, "MCAP file (default: <out>/recording.mcap)");
    app.add_option("--compression", compression, "zstd or none")->capture_default_str();
    app.add_option("--topics", only, "Comma list of topics to record (default: all)");
    app.add_option("--flush-ms", flush_ms,
                   "Close the open chunk and flush it to the file this often [ms]")
        ->capture_default_str()
        ->check(CLI::Range(10, 10000));
    app.add_option("--drain-ms", drain_ms,
                   "Take what the readers hold this often [ms]; between, the recorder sleeps")
        ->capture_default_str()
        ->check(CLI::Range(1, 100));
  });
  if (!s.ok()) return s.exit_code();
  try {
    if (compression != "zstd" && compression != "none") {
      throw svc::ServiceError("--compression: '" + compression + "' is not zstd or none");
    }
    if (file.empty()) file = (s.out_dir() / "recording.mcap").string();
    mcap::WriterOptions wo;
    wo.compression = compression == "none" ? "" : "zstd";
    wo.chunk_span_ns = static_cast<std::uint64_t>(flush_ms) * 1'000'000;
    mcap::McapWriter w(wo);
    w.open(file, "", "blfnav recorder");
    // Self-describing: the scenario as this flight resolved it. Every service's ServiceStatus
    // carries the same digest; plant_sim refuses to fly with one that differs (recording.md).
    {
      std::string overrides;
      for (const std::string& o : s.overrides()) overrides += (overrides.empty() ? "" : "\n") + o;
      char digest[17];
      std::snprintf(digest, sizeof digest, "%016llx",
                    static_cast<unsigned long long>(s.scenario_digest()));
      w.add_metadata({"scenario",
                      {{"name", s.scenario().name},
                       {"file", s.scenario().source_file.string()},
                       {"yaml", s.scenario_text()},
                       {"overrides", overrides},
                       {"digest", digest}}});
    }
    // How to read the timestamps (docs/recording.md): the wall clock the flight began at is kept
    // here, and in every message's publish time.
    {
      timespec now{};
      clock_gettime(CLOCK_REALTIME, &now);
      const std::int64_t offset =  // stamps' state_wall_time_ns are CLOCK_MONOTONIC
          static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec -
          runtime::monotonic_ns();
      const std::string lockstep = s.lockstep() ? "lockstep" : "realtime";
      w.add_metadata(mcap::Metadata{
          "recording",
          {{"mode", lockstep},
           {"log_time", s.lockstep() ? "simulated" : "reception"},
           {"publish_time", "source (wall clock)"},
           {"wall_time_start_ns",
            std::to_string(static_cast<long long>(now.tv_sec) * 1'000'000'000 + now.tv_nsec)},
           {"monotonic_to_realtime_ns", std::to_string(offset)}}});
    }
    std::vector<Channel> channels;
    const std::string idl = msg::kIdlText;
    const std::string wanted = "," + only + ",";
#define BLF_RECORD_TOPIC(Type, TypeName)                                                          \
  if (only.empty() ||                                                                             \
      wanted.find(std::string(",") + bus::TopicOf<msg::Type>::name + ",") != std::string::npos) { \
    Channel c;                                                                                    \
    c.id = bus::TopicOf<msg::Type>::id;                                                           \
    c.name = bus::TopicOf<msg::Type>::name;                                                       \
    bus::QosProfile q = s.qos(c.id);                                                              \
    q.history_depth = std::max(q.history_depth, kRecorderDepth);                                  \
    const std::uint16_t schema = w.add_schema(TypeName, "omgidl", idl);                           \
    c.mcap_channel =                                                                              \
        w.add_channel(schema, c.name, "cdr", qos_metadata(q, bus::vendor_name(s.vendor())));      \
    bind<msg::Type>(c, s.participant(), q);                                                       \
    channels.push_back(std::move(c));                                                             \
  }
    BLF_FOR_EACH_TOPIC_TYPE_NAME(BLF_RECORD_TOPIC)
#undef BLF_RECORD_TOPIC
    if (channels.empty()) throw svc::ServiceError("--topics: no known topic in '" + only + "'");
    // Topics written in this flight (the manifest, idl/blf_msgs.idl: a named writer among the
    // flight's services, and a reader among them if it has any); one any node may write (a
    // monitor's) is recorded when it appears.
    const Topology& topo = Topology::standard();
    auto has_writer = [&](const std::string& topic) {
      return topo.written_among(topic, s.expected());
    };
    s.wait_for(
        [&] {
          for (const auto& c : channels) {
            if (has_writer(c.name) && c.reader->matched_writers() == 0) return false;
          }
          return true;
        },
        "a writer on every topic the flight's services write");
    s.mark_ready();

    const std::int64_t start = runtime::monotonic_ns();
    std::int64_t last_flush = start, last_sample = start;
    bus::CdrSample sample;
    const bool sim_log_time = s.lockstep();
    double sim_time_s = 0.0;  // the newest simulated time seen (lockstep log times)
    auto drain_all = [&] {
      bool any = false;
      for (Channel& c : channels) {
        bool got = true;
        while (true) {
          double t = sim_time_s;
          const auto seq = c.take(sample, got, t);
          if (!got) break;
          any = true;
          count(c, sample, seq);
          c.payload_bytes += sample.bytes.size();
          // A finite, non-negative simulated time (a refused sample may carry any: the newest).
          if (!(std::isfinite(t) && t >= 0.0 && t < 1e9)) t = sim_time_s;
          sim_time_s = std::max(sim_time_s, t);
          const std::uint64_t log_time = sim_log_time
                                             ? static_cast<std::uint64_t>(std::llround(t * 1e9))
                                             : static_cast<std::uint64_t>(sample.reception_time_ns);
          w.write_message(c.mcap_channel, static_cast<std::uint32_t>(c.received), log_time,
                          static_cast<std::uint64_t>(sample.source_time_ns), sample.bytes);
        }
      }
      return any;
    };
    // Until the plant finishes (then a short drain) or a stop is asked. The readers' histories
    // (kRecorderDepth per instance) hold the samples between drains: waking every --drain-ms,
    // not on each sample, keeps the recorder's wake-ups off the flight's cores (docs/recording.md).
    const std::int64_t drain_ns = std::int64_t{drain_ms} * 1'000'000;
    std::int64_t finished_at = 0, next_drain = start;
    while (!runtime::stop_requested()) {
      const bool any = drain_all();
      const std::int64_t now = runtime::monotonic_ns();
      if (any) last_sample = now;
      if (now - last_flush >= std::int64_t{flush_ms} * 1'000'000) {
        // Not durable: a killed recorder still loses nothing flushed (the kernel holds it), and an
        // fsync here stalls the loop for tens of ms, which overflows the 1 kHz streams' history.
        w.flush(false);
        last_flush = now;
      }
      if (finished_at == 0 && s.plant_finished()) finished_at = now;
      // After the plant finished: keep draining until 300 ms without a sample.
      if (finished_at != 0 && now - last_sample > 300'000'000) break;
      s.heartbeat(0);
      next_drain = std::max(next_drain + drain_ns, runtime::monotonic_ns());
      runtime::sleep_until_ns(next_drain);
    }
    drain_all();
    w.close();
    const double wall = static_cast<double>(runtime::monotonic_ns() - start) * 1e-9;
    nlohmann::json topics = nlohmann::json::object();
    std::uint64_t total = 0, missing = 0, payload = 0;
    for (const Channel& c : channels) {
      const std::uint64_t lost = c.missing();
      topics[c.name] = {{"received", c.received},
                        {"recorded", w.message_count(c.mcap_channel)},
                        {"missing", lost},
                        {"payload_bytes", c.payload_bytes},
                        {"writers", c.per_writer()}};
      total += c.received;
      missing += lost;
      payload += c.payload_bytes;
      if (lost > 0) spdlog::warn("{}: {} samples missing", c.name, lost);
    }
    spdlog::info("recorded {} messages ({} missing) into {} ({} bytes, {} chunks)", total, missing,
                 file, w.bytes_written(), w.chunk_count());
    s.set_state(svc::ServiceState::kFinished);
    s.write_stats({{"file", file},
                   {"messages", total},
                   {"missing", missing},
                   {"bytes", w.bytes_written()},
                   {"payload_bytes", payload},
                   {"chunks", w.chunk_count()},
                   {"wall_time_s", wall},
                   {"messages_per_s", wall > 0 ? static_cast<double>(total) / wall : 0.0},
                   {"compression", compression},
                   {"flush_ms", flush_ms},
                   {"topics", topics}});
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    s.set_state(svc::ServiceState::kFailed);
    return 1;
  }
}
