// blf_rec: the command-line tool for recordings.
//   info FILE                     topics, types, counts, rates and duration
//   export FILE --out DIR         one CSV per topic, one column per field
//   replay FILE [options]         republish onto either vendor, original timing or as fast as
//                                 possible, optionally some topics or a time range
//   scenario FILE                 the scenario it flew: YAML text and --set overrides
//   recover DAMAGED OUT           rebuild a complete file from a truncated one
// A truncated, corrupt or foreign file is a clear error (exit 2), never a crash.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "blf_rec/commands.hpp"
#include "blf_rec/ros2_export.hpp"
#include "bus/bus.hpp"
#include "cdr_codec.hpp"
#include "common/service.hpp"
#include "idl_text.hpp"
#include "mcap/mcap_reader.hpp"
#include "runtime/clock.hpp"
#include "runtime/signals.hpp"

using namespace blf;

namespace {

std::set<std::string> split(const std::string& csv) {
  std::set<std::string> out;
  std::stringstream ss(csv);
  for (std::string t; std::getline(ss, t, ',');) {
    if (!t.empty()) out.insert(t);
  }
  return out;
}

struct ReplayOptions {
  std::string file, vendor = "fastdds", topics, paced_by, mode = "lockstep", wait_ready;
  bool as_fast_as_possible = false;
  double start_s = 0.0, end_s = 1e300, match_timeout_s = 20.0;
  int domain = 0, pace_period = 5;
};

template <class T>
std::optional<std::uint64_t> step_of(const T& m) {
  if constexpr (requires { m.stamp.sim_step; }) {
    return m.stamp.sim_step;
  } else {
    return std::nullopt;
  }
}

// The sim step a recorded payload carries, if its type has a stamp.
std::optional<std::uint64_t> sim_step_of(const std::string& type, std::span<const std::uint8_t> d) {
  std::optional<std::uint64_t> step;
#define BLF_STEP(Type, TypeName) \
  if (type == TypeName) {        \
    msg::Type m;                 \
    msg::CdrReader rd(d);        \
    msg::decode(rd, m);          \
    step = step_of(m);           \
  }
  BLF_FOR_EACH_TOPIC_TYPE_NAME(BLF_STEP)
#undef BLF_STEP
  return step;
}

int replay(const ReplayOptions& o) {
  runtime::install_stop_handlers();
  const std::int64_t replay_start_ns = runtime::monotonic_ns();
  mcap::McapReader r(o.file);
  const auto wanted = split(o.topics);
  const auto vendor = bus::parse_vendor(o.vendor);
  if (!vendor)
    throw std::invalid_argument("--vendor: '" + o.vendor + "' is not fastdds or cyclonedds");
  const bus::TimingMode mode =
      o.mode == "realtime" ? bus::TimingMode::kRealTime : bus::TimingMode::kLockstep;
  std::map<std::string, bus::TopicId> ids;
  std::map<std::string, std::string> type_of;  // topic -> type name
#define BLF_ID(Type, Name)           \
  ids[Name] = bus::TopicId::k##Type; \
  type_of[Name] = std::string(msg::kIdlModule) + "::" #Type;
  BLF_FOR_EACH_TOPIC(BLF_ID)
#undef BLF_ID
  // Only our own type goes onto our topic (the consumers decode it as that): checked before
  // anything is put on the wire.
  std::map<std::uint16_t, std::string> selected_channels;  // channel id -> topic
  for (const auto& [id, ch] : r.channels()) {
    if ((!wanted.empty() && !wanted.count(ch.topic)) || !ids.count(ch.topic)) continue;
    const auto schema = r.schemas().find(ch.schema_id);
    if (schema == r.schemas().end() || schema->second.name != type_of[ch.topic]) {
      throw std::invalid_argument(
          "replay: channel " + std::to_string(id) + " (" + ch.topic + ") has " +
          (schema == r.schemas().end() ? "no schema" : "schema " + schema->second.name) +
          "; expected " + type_of[ch.topic]);
    }
    selected_channels[id] = ch.topic;
  }
  auto p =
      bus::make_participant(*vendor, {o.domain, "blf_rec replay", {}}, [](const bus::Event&) {});
  std::map<std::uint16_t, std::pair<std::unique_ptr<bus::RawCdrWriter>, std::string>> writers;
  for (const auto& [id, topic] : selected_channels) {
    writers[id] = {p->make_cdr_writer(ids[topic], bus::qos_for(ids[topic], mode, {})),
                   type_of[topic]};
  }
  std::unique_ptr<bus::RawCdrReader> pace;
  if (!o.paced_by.empty()) {
    if (!ids.count(o.paced_by))
      throw std::invalid_argument("--paced-by: unknown topic " + o.paced_by);
    pace = p->make_cdr_reader(ids[o.paced_by], bus::qos_for(ids[o.paced_by], mode, {}));
  }
  const std::int64_t deadline =
      runtime::monotonic_ns() + static_cast<std::int64_t>(o.match_timeout_s * 1e9);
  for (const auto& [id, w] : writers) {
    while (w.first->matched_readers() == 0 || (pace && pace->matched_writers() == 0)) {
      if (runtime::monotonic_ns() > deadline || runtime::stop_requested()) {
        throw std::runtime_error("replay: no reader matched " + r.channels().at(id).topic);
      }
      runtime::sleep_until_ns(runtime::monotonic_ns() + 10'000'000);
    }
  }
  // Services that must report READY before the first stream sample (state topics such as the
  // goal go out before: a controller is ready only once it has its goal). Then their readers have
  // matched ours from their side too (discovery is not symmetric in time).
  std::set<std::string> not_ready = split(o.wait_ready);
  auto wait_ready = [&] {
    // Its own participant: the replayed ServiceStatus goes out through a raw writer on `p`.
    auto sp = bus::make_participant(*vendor, {o.domain, "blf_rec replay status", {}},
                                    [](const bus::Event&) {});
    bus::Reader<msg::ServiceStatus> status(*sp,
                                           bus::qos_for(bus::TopicId::kServiceStatus, mode, {}));
    msg::ServiceStatus st;
    const std::int64_t until =
        runtime::monotonic_ns() + static_cast<std::int64_t>(o.match_timeout_s * 1e9);
    while (!not_ready.empty()) {
      while (status.take(st)) {
        // Statuses replayed from the recording are older than this replay: not evidence.
        if (st.wall_time_ns >= replay_start_ns &&
            st.state >= static_cast<std::uint8_t>(svc::ServiceState::kReady)) {
          not_ready.erase(Topology::standard().name_of(st.service));
        }
      }
      if (runtime::monotonic_ns() > until || runtime::stop_requested()) {
        throw std::runtime_error("replay: not ready: " + *not_ready.begin());
      }
      status.wait(std::chrono::milliseconds(20));
    }
  };
  bool waited = not_ready.empty();
  std::uint64_t paced_step = 0, sent = 0;
  bool have_paced = false;
  bus::CdrSample ps;
  std::uint64_t first_pub = 0;
  const std::int64_t wall0 = runtime::monotonic_ns();
  // In the order the samples were published (their writers' source times), not the order the
  // recorder happened to take them in: a lockstep consumer needs the causal order.
  std::vector<mcap::Message> selected;
  r.scan([&](const mcap::Message& m) {
    if (writers.count(m.channel_id)) selected.push_back(m);
  });
  std::stable_sort(selected.begin(), selected.end(),
                   [](const auto& a, const auto& b) { return a.publish_time < b.publish_time; });
  for (const mcap::Message& m : selected) {
    if (runtime::stop_requested()) break;
    const auto it = writers.find(m.channel_id);
    if (first_pub == 0) first_pub = m.publish_time;
    const double t = static_cast<double>(m.publish_time - first_pub) * 1e-9;
    if (t < o.start_s || t > o.end_s) continue;
    if (!o.as_fast_as_possible && !pace) {
      runtime::sleep_until_ns(wall0 + static_cast<std::int64_t>((t - o.start_s) * 1e9));
    }
    if (!waited && sim_step_of(it->second.second, m.data)) {
      wait_ready();
      waited = true;
    }
    if (pace) {  // lockstep replay: stay within one pace period of the consumer
      if (const auto k = sim_step_of(it->second.second, m.data)) {
        const std::int64_t need =
            static_cast<std::int64_t>(*k / static_cast<std::uint64_t>(o.pace_period)) *
                o.pace_period -
            o.pace_period;
        const std::int64_t until =
            runtime::monotonic_ns() + static_cast<std::int64_t>(o.match_timeout_s * 1e9);
        while (need >= 0 && (!have_paced || static_cast<std::int64_t>(paced_step) < need)) {
          if (runtime::monotonic_ns() > until)
            throw std::runtime_error("replay: the paced topic stopped");
          if (pace->wait(std::chrono::milliseconds(20)) && pace->take(ps, nullptr)) {
            if (const auto ks = sim_step_of(type_of[o.paced_by], ps.bytes)) {
              paced_step = *ks;
              have_paced = true;
            }
          }
        }
      }
    }
    it->second.first->write(m.data);
    ++sent;
  }
  // Every service waited for reads ServiceStatus too. Its reader must have matched ours before we
  // leave, or a replayed "plant finished" never reaches it: discovery is not symmetric in time,
  // and a reader that matches while our transient-local writer lives still gets the last status.
  const auto expected = static_cast<int>(split(o.wait_ready).size());
  for (auto& [id, w] : writers) {
    if (r.channels().at(id).topic != "ServiceStatus") continue;
    const std::int64_t until =
        runtime::monotonic_ns() + static_cast<std::int64_t>(o.match_timeout_s * 1e9);
    while (w.first->matched_readers() < expected && runtime::monotonic_ns() < until &&
           !runtime::stop_requested()) {
      runtime::sleep_until_ns(runtime::monotonic_ns() + 10'000'000);
    }
    if (w.first->matched_readers() < expected) {
      spdlog::warn("replay: ServiceStatus matched {} of the {} services waited for",
                   w.first->matched_readers(), expected);
    }
  }
  for (auto& [id, w] : writers) {
    if (!w.first->wait_acknowledged(std::chrono::seconds(5))) {
      spdlog::warn("replay: {} not acknowledged by every reader within 5 s",
                   r.channels().at(id).topic);
    }
  }
  std::printf("replayed %llu messages on %s\n", static_cast<unsigned long long>(sent),
              o.vendor.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"blf_rec: inspect, export, replay and recover MCAP recordings"};
  app.require_subcommand(1);
  std::string file, out, topics;
  auto* info_cmd = app.add_subcommand("info", "Topics, types, counts, rates and duration");
  info_cmd->add_option("file", file, "MCAP file")->required();
  auto* lat = app.add_subcommand("latency", "Per topic, the latency distribution from the stamps");
  lat->add_option("file", file, "MCAP file")->required();
  auto* exp = app.add_subcommand("export", "One CSV per topic, one column per field");
  exp->add_option("file", file, "MCAP file")->required();
  exp->add_option("--out", out, "Output folder")->required();
  exp->add_option("--topics", topics, "Comma list of topics (default: all)");
  std::string frame = "world";
  auto* ros2 = app.add_subcommand("export-ros2",
                                  "A ROS 2 MCAP (nav_msgs/Odometry, geometry_msgs/PoseStamped, "
                                  "visualization_msgs/MarkerArray)");
  ros2->add_option("file", file, "MCAP file")->required();
  ros2->add_option("--out", out, "The ROS 2 MCAP file to write")->required();
  ros2->add_option("--frame", frame, "frame_id of the world frame (z up)")->capture_default_str();
  ReplayOptions ro;
  auto* rep = app.add_subcommand("replay", "Republish a recording onto DDS");
  rep->add_option("file", ro.file, "MCAP file")->required();
  rep->add_option("--vendor", ro.vendor, "fastdds or cyclonedds")->capture_default_str();
  rep->add_option("--domain", ro.domain, "DDS domain id")->capture_default_str();
  rep->add_option("--mode", ro.mode, "QoS of lockstep or realtime")->capture_default_str();
  rep->add_option("--topics", ro.topics, "Comma list of topics (default: all)");
  rep->add_flag("--fast", ro.as_fast_as_possible, "As fast as possible (default: original timing)");
  rep->add_option("--start", ro.start_s, "Skip messages published before this [s after the first]");
  rep->add_option("--end", ro.end_s, "Skip messages published after this [s after the first]");
  rep->add_option("--paced-by", ro.paced_by,
                  "Lockstep: publish step k only after TOPIC has reached step k - period");
  rep->add_option("--pace-period", ro.pace_period, "Plant steps per paced output")
      ->capture_default_str();
  rep->add_option("--match-timeout", ro.match_timeout_s, "Seconds to wait for readers")
      ->capture_default_str();
  rep->add_option(
      "--wait-ready", ro.wait_ready,
      "Comma list of services (e.g. position_control) to report ready before replaying");
  auto* scn = app.add_subcommand(
      "scenario", "Print the scenario the recording flew: its YAML, with the --set overrides");
  scn->add_option("file", file, "MCAP file")->required();
  std::string damaged;
  auto* rec_cmd = app.add_subcommand("recover", "Rebuild a complete file from a truncated one");
  rec_cmd->add_option("damaged", damaged, "Damaged MCAP file")->required();
  rec_cmd->add_option("out", out, "Recovered file")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    if (*info_cmd) {
      std::fputs(rec::format_summary(file, rec::summarize(file)).c_str(), stdout);
      return 0;
    }
    if (*lat) {
      mcap::McapReader reader(file);
      std::fputs(rec::format_latency(file, rec::latency(reader)).c_str(), stdout);
      return 0;
    }
    if (*exp) {
      rec::ExportOptions eo;
      eo.topics = split(topics);
      eo.warn = [](const std::string& what) {
        std::fprintf(stderr, "export: skipping %s\n", what.c_str());
      };
      std::fputs(rec::format_export(out, rec::export_to_dir(file, out, eo)).c_str(), stdout);
      return 0;
    }
    if (*ros2) {
      if (std::filesystem::exists(out) && std::filesystem::equivalent(out, file)) {
        std::fprintf(stderr, "blf_rec: export-ros2: --out is the recording itself\n");
        return 2;
      }
      std::fputs(rec::format_export_ros2(out, rec::export_ros2(file, out, frame)).c_str(), stdout);
      return 0;
    }
    if (*rep) return replay(ro);
    if (*scn) {
      for (const auto& m : rec::summarize(file).metadata) {
        if (m.name != "scenario") continue;
        std::string sets;
        for (std::size_t b = 0, e; b < m.metadata.at("overrides").size(); b = e + 1) {
          const std::string& o = m.metadata.at("overrides");
          e = std::min(o.find('\n', b), o.size());
          sets += "# --set " + o.substr(b, e - b) + "\n";
        }
        std::printf("# blf_rec scenario: '%s' as recorded from %s (digest %s)\n%s%s",
                    m.metadata.at("name").c_str(), m.metadata.at("file").c_str(),
                    m.metadata.at("digest").c_str(), sets.c_str(), m.metadata.at("yaml").c_str());
        return 0;
      }
      std::fprintf(stderr, "blf_rec: %s holds no scenario (recorded before it was stored)\n",
                   file.c_str());
      return 2;
    }
    if (*rec_cmd) {
      std::fputs(rec::format_recovery(out, rec::recover_file(damaged, out)).c_str(), stdout);
      return 0;
    }
  } catch (const mcap::McapError& e) {
    std::fprintf(stderr, "blf_rec: %s\n", e.what());
    if (!*rec_cmd)
      std::fprintf(stderr, "blf_rec: if the recorder was killed, try: blf_rec recover FILE OUT\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "blf_rec: %s\n", e.what());
    return 2;
  }
  return 0;
}
