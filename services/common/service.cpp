#include "service.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "node/flight.hpp"
#include "outputs.hpp"
#include "runtime/loop_stats.hpp"
#include "scenario/vehicles.hpp"

namespace blf::svc {

std::uint64_t scenario_digest(const std::string& text, const std::vector<std::string>& overrides) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a, 64 bit
  auto mix = [&](const std::string& bytes) {
    for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  };
  mix(text);
  for (const std::string& o : overrides) mix(std::string(1, '\0') + o);
  return h;
}

void EventCounters::on_event(const bus::Event& e) {
  if (e.kind == bus::EventKind::kMatched) {
    // A reader's topic has one writer per vehicle in the topology (or many: writer=*). One more
    // is another process on the domain: without DDS-Security only the input checks stand
    // between its samples and the node, so say who it is.
    const TopicDecl* d = Topology::standard().topic(e.topic);
    if (d != nullptr && d->writer != "*" && e.matched_now > writers_ &&
        !e.remote_writer_guid.empty()) {
      std::lock_guard lock(mu_);
      unexpected_[e.topic].push_back(e.remote_writer_guid);
      spdlog::warn(
          "a second writer on {}: GUID {} ({} matched; the topology has one per vehicle, {}); its "
          "samples still go through the input checks",
          e.topic, e.remote_writer_guid, e.matched_now, d->writer);
    }
    return;  // otherwise informational only
  }
  // A writer coming alive (at discovery) is normal; losing one is what deserves a warning.
  const bool benign = e.kind == bus::EventKind::kLivelinessChanged &&
                      e.detail.find("not_alive 0") != std::string::npos;
  const std::int64_t now = runtime::monotonic_ns();
  std::lock_guard lock(mu_);
  Entry& en = entries_[{static_cast<int>(e.kind), e.topic}];
  ++en.count;
  if (benign) {
    spdlog::debug("{} on {}: {}", bus::event_name(e.kind), e.topic, e.detail);
  } else if (long held = 0; en.limit.allow(now, held)) {  // once a second per kind and topic
    spdlog::warn("{} on {}: {} (total {}, {} more since last report)", bus::event_name(e.kind),
                 e.topic, e.detail, en.count, held);
  }
}

long EventCounters::count(bus::EventKind kind) const {
  std::lock_guard lock(mu_);
  long n = 0;
  for (const auto& [key, en] : entries_) {
    if (key.first == static_cast<int>(kind)) n += en.count;
  }
  return n;
}

nlohmann::json EventCounters::unexpected_writers() const {
  std::lock_guard lock(mu_);
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [topic, guids] : unexpected_) j[topic] = guids;
  return j;
}

nlohmann::json EventCounters::to_json() const {
  std::lock_guard lock(mu_);
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, en] : entries_) {
    j[bus::event_name(static_cast<bus::EventKind>(key.first))][key.second] = en.count;
  }
  return j;
}

Service::Service(const std::string& node_name, int argc, char** argv,
                 const std::function<void(CLI::App&)>& add_options)
    : name_(node_name) {
  spdlog::set_pattern(std::string("[%H:%M:%S.%e] [") + name_ + "] [%l] %v");
  const Topology& topo = Topology::standard();
  if (const NodeDecl* d = topo.node(name_)) {
    id_ = d->id;
  } else {
    spdlog::error("'{}' is not a node of the manifest (idl/blf_msgs.idl)", name_);
    exit_code_ = 2;
    return;
  }
  std::string expect;
  CLI::App app{std::string("blfnav ") + name()};
  std::string scenario_file, vendor = "", mode = "lockstep", out = ".";
  std::vector<std::string> overrides;
  app.add_option("--scenario", scenario_file, "Scenario YAML file")->required();
  app.add_option("--set", overrides, "Override a scenario key (key=value)");
  app.add_option("--vendor", vendor,
                 "fastdds or cyclonedds (default: $BLF_DDS_VENDOR, else fastdds)");
  app.add_option("--mode", mode, "lockstep or realtime")->capture_default_str();
  app.add_option("--out", out, "Output folder")->capture_default_str();
  app.add_option("--domain", domain_id_, "DDS domain id")->capture_default_str();
  app.add_option("--vehicle-id", vehicle_id_, "Vehicle id (topic key)")->capture_default_str();
  app.add_option("--input-timeout", input_timeout_s_, "Lockstep: max wait for an input [s]")
      ->capture_default_str();
  app.add_flag("--recorded", recorded_, "The recorder runs: writers also wait for its readers");
  app.add_flag("--join", joining_,
               "Started mid-flight (a restart): accept input stamps from any step of the run");
  app.add_option(
      "--expect", expect,
      "Comma list of the flight's services (default: the manifest's flight nodes this scenario "
      "flies)");
  bool validate_only = false;
  app.add_flag("--validate", validate_only, "Load and check the scenario, then exit");
  if (add_options) add_options(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    exit_code_ = app.exit(e) == 0 ? 0 : 2;  // 0 after --help
    return;
  }
  try {
    if (!expect.empty()) {
      expected_.clear();
      for (std::size_t b = 0; b <= expect.size();) {
        const std::size_t e = std::min(expect.find(',', b), expect.size());
        const std::string item = expect.substr(b, e - b);
        if (!item.empty()) {
          if (topo.node(item) == nullptr) throw ServiceError("--expect: no service '" + item + "'");
          expected_.push_back(item);
        }
        b = e + 1;
      }
    }
    scenario_ = load_scenario(scenario_file, overrides);
    for (const std::string& w : scenario_.warnings) spdlog::warn("{}: {}", scenario_file, w);
    if (!scenario_.vehicles.empty() && !validate_only) {
      // A multi-vehicle flight (docs/multi_vehicle.md): a flight node flies the vehicle its
      // --vehicle-id names; a tool (the recorder) takes the first one's timing.
      const auto& vs = scenario_.vehicles;
      const auto it = std::find_if(vs.begin(), vs.end(), [&](const VehicleEntry& v) {
        return static_cast<std::uint32_t>(v.id) == vehicle_id_;
      });
      const NodeDecl* me = topo.node(name_);
      if (it == vs.end() && me != nullptr && me->role != topology::Role::kTool) {
        std::string ids;
        for (const VehicleEntry& v : vs) ids += (ids.empty() ? "" : ", ") + std::to_string(v.id);
        throw ServiceError("--vehicle-id " + std::to_string(vehicle_id_) +
                           ": not in the scenario's vehicles: (" + ids + ")");
      }
      scenario_ = vehicle_scenario(scenario_,
                                   it == vs.end() ? 0 : static_cast<std::size_t>(it - vs.begin()));
      if (it == vs.end()) vehicle_id_ = scenario_.vehicle_id;
    }
    if (expect.empty()) {
      expected_ = node::flight_nodes(topo, scenario_);
    } else {
      const auto listed = [&](const std::string& n) {
        return std::find(expected_.begin(), expected_.end(), n) != expected_.end();
      };
      // A subset is a partial flight (tests, a missing service's timeout); but a when= node the
      // scenario turns on carries the controllers' input, and one it turns off has no inputs.
      for (const std::string& n : node::flight_nodes(topo, scenario_)) {
        if (!topo.node(n)->when.empty() && !listed(n)) {
          throw ServiceError("--expect lacks " + n + ", which this scenario flies (" +
                             topo.node(n)->when + ")");
        }
      }
      for (const std::string& n : expected_) {
        const NodeDecl* d = topo.node(n);
        if (d->role != topology::Role::kTool && !node::in_flight(*d, scenario_)) {
          throw ServiceError("--expect: " + n + " does not fly in this scenario (" + d->when +
                             " is false)");
        }
      }
    }
    std::ifstream in(scenario_file, std::ios::binary);
    scenario_text_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    overrides_ = overrides;
    scenario_digest_ = svc::scenario_digest(scenario_text_, overrides_);
    if (validate_only) {
      std::printf("%s: valid\n", scenario_file.c_str());
      std::string flight;
      for (const std::string& n : node::flight_nodes(topo, scenario_)) {
        flight += (flight.empty() ? "" : ",") + n;
      }
      std::printf("flight: %s\n", flight.c_str());  // the launcher reads this line
      if (!scenario_.vehicles.empty()) {            // and this one: one set of services per vehicle
        std::string ids;
        for (const VehicleEntry& v : scenario_.vehicles) {
          ids += (ids.empty() ? "" : ",") + std::to_string(v.id);
        }
        std::printf("vehicles: %s\n", ids.c_str());
      }
      return;  // not runnable, exit code 0
    }
    if (vendor.empty()) {
      vendor_ = bus::default_vendor();
    } else if (auto v = bus::parse_vendor(vendor)) {
      vendor_ = *v;
    } else {
      throw ServiceError("--vendor: '" + vendor + "' is not fastdds or cyclonedds");
    }
    if (mode == "lockstep") {
      mode_ = bus::TimingMode::kLockstep;
    } else if (mode == "realtime") {
      mode_ = bus::TimingMode::kRealTime;
    } else {
      throw ServiceError("--mode: '" + mode + "' is not lockstep or realtime");
    }
    out_dir_ = out;
    std::filesystem::create_directories(out_dir_);
    events_ = std::make_unique<EventCounters>(
        name(), std::max<int>(1, static_cast<int>(scenario_.vehicles.size())));
    participant_ = bus::make_participant(vendor_, {domain_id_, name(), {}},
                                         [this](const bus::Event& e) { events_->on_event(e); });
    status_writer_ = writer<msg::ServiceStatus>();
    status_reader_ = reader<msg::ServiceStatus>();
    runtime::install_stop_handlers();
    spdlog::info("{} on {}, {} mode, scenario {}, domain {}", name(), bus::vendor_name(vendor_),
                 mode, scenario_.name, domain_id_);
    publish_status();
    runnable_ = true;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    exit_code_ = 2;
  }
}

Service::~Service() = default;

bus::QosProfile Service::qos(bus::TopicId topic) const {
  const LoopRates& r = scenario_.rates;
  return bus::qos_for(topic, mode_, {r.plant_hz, r.attitude_hz, r.position_hz, r.perception_hz});
}

void Service::wait_for(const std::function<bool()>& matched, const std::string& what,
                       const std::function<std::string()>& detail) {
  const std::int64_t deadline =
      runtime::monotonic_ns() + static_cast<std::int64_t>(input_timeout_s_ * 1e9);
  while (!matched()) {
    if (runtime::stop_requested()) {
      throw ServiceError("stopped while waiting for " + what + (detail ? ": " + detail() : ""));
    }
    if (runtime::monotonic_ns() > deadline) {
      throw ServiceError("timed out after " + std::to_string(input_timeout_s_) + " s waiting for " +
                         what + (detail ? ": " + detail() : std::string()));
    }
    heartbeat(0);
    runtime::sleep_until_ns(runtime::monotonic_ns() + 5'000'000);
  }
}

void Service::mark_ready() {
  set_state(ServiceState::kReady);
  std::filesystem::create_directories(out_dir_ / "ready");
  std::ofstream(out_dir_ / "ready" / name()) << getpid() << '\n';
  spdlog::info("ready");
}

void Service::set_state(ServiceState s) {
  state_ = s;
  publish_status();
}

void Service::heartbeat(std::uint64_t last_sim_step) {
  last_step_ = last_sim_step;
  if (runtime::monotonic_ns() - last_heartbeat_ns_ >= 1'000'000'000) publish_status();
}

void Service::update_failsafe(FailsafeState state, double t_s) {
  if (state == failsafe_) return;
  if (long held = 0; failsafe_log_.allow(runtime::monotonic_ns(), held)) {
    spdlog::warn("failsafe {} -> {} at t = {:.3f} s ({} more changes since the last report)",
                 failsafe_name(failsafe_), failsafe_name(state), t_s, held);
  }
  failsafe_ = state;
  ++failsafe_changes_;
  publish_status();
}

void Service::publish_status() {
  msg::ServiceStatus st;
  st.vehicle_id = vehicle_id_;
  st.service = id_;
  st.state = static_cast<std::uint8_t>(state_);
  st.timing_mode = static_cast<std::uint8_t>(mode_);
  st.vendor = static_cast<std::uint8_t>(vendor_);
  st.failsafe = static_cast<std::uint8_t>(failsafe_);
  st.heartbeat = heartbeat_++;
  st.last_sim_step = last_step_;
  st.last_sim_time_s = static_cast<double>(last_step_) / scenario_.rates.plant_hz;
  st.run_duration_s = scenario_.duration_s;
  st.scenario_digest = scenario_digest_;
  st.wall_time_ns = runtime::monotonic_ns();
  last_heartbeat_ns_ = st.wall_time_ns;
  status_writer_->write(st);
}

bool Service::plant_finished() {
  const NodeDecl* self = Topology::standard().node(id_);
  const bool tool = self != nullptr && self->role == topology::Role::kTool;
  const std::size_t vehicles = scenario_.vehicles.size();
  msg::ServiceStatus st;
  while (status_reader_->take(st)) {
    const NodeDecl* from = Topology::standard().node(st.service);
    if (from != nullptr && from->role == topology::Role::kClock &&
        st.scenario_digest == scenario_digest_ &&
        (st.state == static_cast<std::uint8_t>(ServiceState::kFinished) ||
         st.state == static_cast<std::uint8_t>(ServiceState::kFailed))) {
      if (st.vehicle_id == vehicle_id_ && !(tool && vehicles > 1)) plant_finished_ = true;
      plants_finished_.insert(st.vehicle_id);
    }
  }
  if (tool && vehicles > 1) {
    plant_finished_ = std::all_of(scenario_.vehicles.begin(), scenario_.vehicles.end(),
                                  [&](const VehicleEntry& v) {
                                    return plants_finished_.count(static_cast<std::uint32_t>(v.id));
                                  });
  }
  return plant_finished_;
}

void Service::linger() {
  const std::int64_t deadline =
      runtime::monotonic_ns() + static_cast<std::int64_t>(input_timeout_s_ * 1e9);
  while (!runtime::stop_requested() && !plant_finished() && runtime::monotonic_ns() < deadline) {
    heartbeat(last_step_);
    runtime::sleep_until_ns(runtime::monotonic_ns() + 10'000'000);
  }
}

void Service::write_stats(nlohmann::json stats) const {
  if (failsafe_changes_ > 0) {  // the changes the 1 Hz log left out are summed up here
    spdlog::info("failsafe: {} changes in all ({} not logged one by one), final state {}",
                 failsafe_changes_, failsafe_changes_ - failsafe_log_.allowed(),
                 failsafe_name(failsafe_));
  }
  stats["service"] = name();
  stats["vendor"] = bus::vendor_name(vendor_);
  stats["mode"] = lockstep() ? "lockstep" : "realtime";
  stats["dds_events"] = events_->to_json();
  stats["unexpected_writers"] = events_->unexpected_writers();
  // Wake-ups per step (issue 13): the main thread's are mostly the executor's blocking waits on
  // its inputs; all threads' add the middleware's receive and event threads.
  const double steps = static_cast<double>(std::max<std::uint64_t>(last_step_, 1));
  const auto switches = [&](const runtime::ContextSwitches& c) {
    return nlohmann::json{
        {"voluntary", c.voluntary},
        {"involuntary", c.involuntary},
        {"per_plant_step", static_cast<double>(c.voluntary + c.involuntary) / steps}};
  };
  const runtime::ContextSwitches all = runtime::read_all_threads_context_switches();
  stats["context_switches"] = switches(runtime::read_context_switches());
  stats["context_switches"]["all_threads"] = switches(all);
  stats["context_switches"]["all_threads"]["threads"] = all.threads;
  write_file_atomically(out_dir_ / (std::string(name()) + ".json"), stats.dump(2) + "\n");
}

}  // namespace blf::svc
