// blf_vehicle: one vehicle of a multi-vehicle scenario in a process of its own (docs/
// multi_vehicle.md, "One process per vehicle"): its plant, perception, position control,
// attitude control and mixer on the in-process executor, and DDS only between the vehicles (its
// VehicleState out, the others' in). As a vehicle's flight computer runs its whole stack, and
// with five times fewer processes than five services per vehicle.
//  - lockstep: at each plant step it waits for every other vehicle's state of that step; the
//    flight is then bit for bit the vehicle's in MultiVehicleSimulation (blf_inprocess).
//  - real time: plant steps at the plant rate on absolute deadlines; the others' newest states
//    are held between their samples.
// Writes trajectory.csv and metrics.json into --out. Exit codes: 0 flown, 1 diverged or a
// safety violation, 2 bad input, 3 the other vehicles did not all come (or one went silent in
// lockstep), 4 a DDS error.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <deque>
#include <map>
#include <set>
#include <type_traits>

#include "bus/bus.hpp"
#include "bus/qos.hpp"
#include "common/outputs.hpp"
#include "node/multi_vehicle.hpp"
#include "runtime/clock.hpp"
#include "runtime/signals.hpp"
#include "sim/report.hpp"

namespace {

using namespace blf;

struct Options {
  std::string scenario_file, vendor = "fastdds", mode = "lockstep", out = ".";
  std::vector<std::string> overrides;
  int domain = 0;
  int vehicle_id = -1;
  double input_timeout_s = 20.0;
};

class Failure : public std::runtime_error {
 public:
  Failure(int exit_code, const std::string& what) : std::runtime_error(what), code(exit_code) {}
  int code;
};

// The other vehicles' states as they come off the bus, per vehicle in arrival order.
class Peers {
 public:
  Peers(const Scenario& s, std::uint32_t own, bus::Participant& p, const bus::QosProfile& q)
      : reader_(p, q) {
    for (const VehicleEntry& v : s.vehicles) {
      if (static_cast<std::uint32_t>(v.id) != own) pending_[static_cast<std::uint32_t>(v.id)];
    }
  }
  int matched() const { return reader_.matched_writers(); }
  std::size_t count() const { return pending_.size(); }
  // Takes what has arrived; true if anything did.
  bool poll() {
    bool any = false;
    msg::VehicleState m{};
    while (reader_.take(m)) {
      auto it = pending_.find(m.vehicle_id);
      if (it == pending_.end()) continue;  // its own, or no vehicle of this flight
      it->second.push_back(m);
      ++received_;
      any = true;
    }
    return any;
  }
  bool wait(std::chrono::nanoseconds timeout) { return reader_.wait(timeout); }
  // Every other vehicle has sent something (any step).
  bool all_heard() const {
    return std::all_of(pending_.begin(), pending_.end(),
                       [&](const auto& e) { return heard_.count(e.first) || !e.second.empty(); });
  }
  // Lockstep: each vehicle's state of step k, in the scenario's order, once all are in.
  bool take_step(std::uint64_t k, std::vector<msg::VehicleState>& out) {
    auto of_step = [k](const msg::VehicleState& m) { return m.stamp.sim_step == k; };
    for (const auto& [id, q] : pending_) {
      if (std::find_if(q.begin(), q.end(), of_step) == q.end()) return false;
    }
    out.clear();
    for (auto& [id, q] : pending_) {
      out.push_back(*std::find_if(q.begin(), q.end(), of_step));
      // What is left of it and before it: repeats (the peer said them again, below).
      std::erase_if(q, [k](const msg::VehicleState& m) { return m.stamp.sim_step <= k; });
      heard_.insert(id);
    }
    return true;
  }
  // Real time: each vehicle's newest state that came since the last call (the zero-order hold
  // keeps it until the next).
  void take_newest(std::vector<msg::VehicleState>& out) {
    out.clear();
    for (auto& [id, q] : pending_) {
      if (q.empty()) continue;
      heard_.insert(id);
      out.push_back(q.back());
      q.clear();
    }
  }
  std::string missing(std::uint64_t k) const {
    std::string ids;
    for (const auto& [id, q] : pending_) {
      if (std::none_of(q.begin(), q.end(),
                       [k](const msg::VehicleState& m) { return m.stamp.sim_step == k; })) {
        ids += (ids.empty() ? "" : ", ") + std::to_string(id);
      }
    }
    return ids;
  }
  std::string unheard() const {
    std::string ids;
    for (const auto& [id, q] : pending_) {
      if (q.empty() && !heard_.count(id)) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    }
    return ids;
  }
  long received() const { return received_; }

 private:
  bus::Reader<msg::VehicleState> reader_;
  std::map<std::uint32_t, std::deque<msg::VehicleState>> pending_;  // scenario's ids, sorted
  std::set<std::uint32_t> heard_;
  long received_ = 0;
};

int fly(const Options& o) {
  Scenario scenario;
  try {
    scenario = load_scenario(o.scenario_file, o.overrides);
  } catch (const ScenarioError& e) {
    throw Failure(2, e.what());
  }
  if (scenario.vehicles.size() < 2) throw Failure(2, o.scenario_file + ": no vehicles: list");
  const auto it = std::find_if(scenario.vehicles.begin(), scenario.vehicles.end(),
                               [&](const VehicleEntry& v) { return v.id == o.vehicle_id; });
  if (it == scenario.vehicles.end()) {
    std::string ids;
    for (const VehicleEntry& v : scenario.vehicles) {
      ids += (ids.empty() ? "" : ", ") + std::to_string(v.id);
    }
    throw Failure(2, "--vehicle-id " + std::to_string(o.vehicle_id) +
                         ": not in the scenario's vehicles: (" + ids + ")");
  }
  const auto vendor = bus::parse_vendor(o.vendor);
  if (!vendor) throw Failure(2, "--vendor: '" + o.vendor + "' is not fastdds or cyclonedds");
  if (o.mode != "lockstep" && o.mode != "realtime") {
    throw Failure(2, "--mode: '" + o.mode + "' is not lockstep or realtime");
  }
  const bool lockstep = o.mode == "lockstep";
  const std::filesystem::path out(o.out);
  std::filesystem::create_directories(out);

  std::unique_ptr<TrajectoryCsv> csv;
  long rows = 0;
  OneVehicleFlight flight(scenario, static_cast<std::size_t>(it - scenario.vehicles.begin()),
                          [&](const StepRecord& r) {
                            if (rows++ % scenario.output.trajectory_decimation == 0) csv->write(r);
                          });
  const Scenario& s = flight.scenario();
  csv = std::make_unique<TrajectoryCsv>(out / "trajectory.csv", s, true);
  const std::uint32_t own = s.vehicle_id;

  std::unique_ptr<bus::Participant> participant;
  try {
    participant = bus::make_participant(*vendor, {o.domain, "blf_vehicle", {}}, {});
  } catch (const bus::BusError& e) {
    throw Failure(4, e.what());
  }
  const LoopRates& r = s.rates;
  const bus::QosProfile qos =
      bus::qos_for(bus::TopicId::kVehicleState,
                   lockstep ? bus::TimingMode::kLockstep : bus::TimingMode::kRealTime,
                   {r.plant_hz, r.attitude_hz, r.position_hz, r.perception_hz});
  bus::Writer<msg::VehicleState> writer(*participant, qos);
  Peers peers(scenario, own, *participant, qos);
  runtime::install_stop_handlers();
  spdlog::info("vehicle {} on {}, {} mode, scenario {}, domain {}, {} other vehicles", own,
               o.vendor, o.mode, scenario.name, o.domain, peers.count());

  const std::int64_t discovery_start = runtime::monotonic_ns();
  // Every other vehicle's writer and reader matched, and this process's own (both vendors match
  // a writer with a reader of the same participant).
  const auto others = static_cast<int>(peers.count()) + 1;
  const std::int64_t match_deadline =
      runtime::monotonic_ns() + static_cast<std::int64_t>(o.input_timeout_s * 1e9);
  while (peers.matched() < others || writer.matched_readers() < others) {
    if (runtime::stop_requested()) throw Failure(130, "stopped while discovering the others");
    if (runtime::monotonic_ns() > match_deadline) {
      throw Failure(3, "timed out after " + std::to_string(o.input_timeout_s) +
                           " s waiting for the other vehicles: " + std::to_string(peers.matched()) +
                           " writers and " + std::to_string(writer.matched_readers()) +
                           " readers of " + std::to_string(others) + " matched");
    }
    runtime::sleep_until_ns(runtime::monotonic_ns() + 10'000'000);
  }

  const double discovery_s = static_cast<double>(runtime::monotonic_ns() - discovery_start) * 1e-9;
  node::InProcessExecutor& exec = flight.executor();
  const std::uint64_t steps = exec.steps();
  std::deque<msg::VehicleState> sent;  // the last two states published
  auto publish = [&](const node::Outbox& box) {
    box.for_each([&](const auto& m) {
      if constexpr (std::is_same_v<std::decay_t<decltype(m)>, msg::VehicleState>) {
        writer.write(m);
        sent.push_back(m);
        if (sent.size() > 2) sent.pop_front();
      }
    });
  };
  std::vector<msg::VehicleState> in;
  const std::int64_t period = static_cast<std::int64_t>(1e9 / r.plant_hz);
  long missed_deadlines = 0;
  std::int64_t max_late_ns = 0, waited_ns = 0;
  exec.begin();
  std::int64_t start = runtime::monotonic_ns(), next = start, last_progress = start;
  for (std::uint64_t k = 0; k <= steps && !runtime::stop_requested(); ++k) {
    if (!lockstep && k > 0) {
      runtime::sleep_until_ns(next);
      max_late_ns = std::max(max_late_ns, runtime::monotonic_ns() - next);
    }
    exec.emit(k, publish);
    if (!lockstep && k == 0) {
      // Real time starts together: step 0's state again every 10 ms until every other vehicle
      // has been heard from, so that their simulated times start within about that (a track's
      // age compares two vehicles' stamps).
      const std::int64_t deadline =
          runtime::monotonic_ns() + static_cast<std::int64_t>(o.input_timeout_s * 1e9);
      while (peers.poll(), !peers.all_heard()) {
        if (runtime::stop_requested()) throw Failure(130, "stopped while waiting for the others");
        if (runtime::monotonic_ns() > deadline) {
          throw Failure(3, "timed out waiting for the first states of vehicles " + peers.unheard());
        }
        writer.write(sent.back());
        runtime::sleep_until_ns(runtime::monotonic_ns() + 10'000'000);
      }
      start = next = runtime::monotonic_ns();
    }
    if (k < steps) {
      if (lockstep) {
        const std::int64_t t0 = runtime::monotonic_ns();
        const std::int64_t deadline = t0 + static_cast<std::int64_t>(o.input_timeout_s * 1e9);
        peers.poll();
        while (!peers.take_step(k, in)) {
          if (runtime::stop_requested()) break;
          if (runtime::monotonic_ns() > deadline) {
            throw Failure(3, "timed out after " + std::to_string(o.input_timeout_s) +
                                 " s at step " + std::to_string(k) +
                                 " waiting for the states of vehicles " + peers.missing(k));
          }
          // Matched from this side is not matched from the other's: a reader that came to know
          // this writer after a write never gets that sample. Waiting a while, say the last two
          // states again (a peer is at most one step behind); a duplicate of a step is dropped.
          if (!peers.wait(std::chrono::milliseconds(100))) {
            for (const msg::VehicleState& m : sent) writer.write(m);
          }
          peers.poll();
        }
        waited_ns += runtime::monotonic_ns() - t0;
      } else {
        peers.poll();
        peers.take_newest(in);
      }
      for (const msg::VehicleState& m : in) exec.give_peer(m, k);
    }
    if (!exec.advance(k)) break;
    if ((k & 1023) == 0 && runtime::monotonic_ns() - last_progress > 5'000'000'000) {
      last_progress = runtime::monotonic_ns();  // progress, every 5 s at most (the launcher's)
      spdlog::info("t = {:.2f} / {:.1f} s", static_cast<double>(k) / r.plant_hz, s.duration_s);
    }
    next += period;
    if (!lockstep && runtime::monotonic_ns() > next) ++missed_deadlines;
  }
  const double wall = static_cast<double>(runtime::monotonic_ns() - start) * 1e-9;
  // Lockstep: the others still wait for this vehicle's last states; stay until they have them.
  if (lockstep) writer.wait_acknowledged(std::chrono::seconds(5));
  csv->close();

  const RunMetrics& m = flight.metrics();
  nlohmann::json j = metrics_to_json(s, m, wall, lockstep ? "lockstep" : "realtime");
  j["vehicle_id"] = own;
  j["deployment"] = {{"kind", "one process per vehicle"}, {"vendor", o.vendor}};
  j["peer_states_received"] = peers.received();
  j["discovery_s"] = discovery_s;  // from the participant to every other vehicle matched
  if (lockstep) {
    j["waiting_for_peers_s"] = static_cast<double>(waited_ns) * 1e-9;
  } else {
    j["loop"] = {{"missed_deadlines", missed_deadlines},
                 {"max_lateness_ms", static_cast<double>(max_late_ns) * 1e-6}};
  }
  write_file_atomically(out / "metrics.json", j.dump(2) + "\n");
  print_summary(m, wall);
  if (runtime::stop_requested()) return 130;
  return m.diverged || m.safety_violations > 0 ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_pattern("[%H:%M:%S.%e] [blf_vehicle] [%l] %v");
  Options o;
  CLI::App app{"blfnav blf_vehicle: one vehicle's five nodes in one process, DDS between vehicles"};
  app.add_option("--scenario", o.scenario_file, "Scenario YAML file with vehicles:")->required();
  app.add_option("--vehicle-id", o.vehicle_id, "The vehicle this process flies")->required();
  app.add_option("--set", o.overrides, "Override a scenario key (key=value)");
  app.add_option("--vendor", o.vendor, "fastdds or cyclonedds")->capture_default_str();
  app.add_option("--mode", o.mode, "lockstep or realtime")->capture_default_str();
  app.add_option("--out", o.out, "Output folder")->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id")->capture_default_str();
  app.add_option("--input-timeout", o.input_timeout_s,
                 "Max wait for the other vehicles (discovery; lockstep: each step) [s]")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    return fly(o);
  } catch (const Failure& e) {
    spdlog::error("{}", e.what());
    return e.code;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 4;
  }
}
