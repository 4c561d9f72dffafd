#pragma once
// What every process of a flight has in common: command line, scenario, logger, DDS participant,
// status publication (ServiceStatus), middleware event counting and readiness. The nodes' loops
// live in executor.hpp; the recorder and blf_rec use this directly.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bus/bus.hpp"
#include "node/topology.hpp"
#include "runtime/clock.hpp"
#include "runtime/rate_limit.hpp"
#include "runtime/signals.hpp"
#include "scenario/scenario.hpp"
#include "sim/failsafe.hpp"

namespace blf::svc {

enum class ServiceState : std::uint8_t {
  kStarting = 0,
  kReady = 1,
  kRunning = 2,
  kFinished = 3,
  kFailed = 4,
};

// The digest of a resolved scenario in ServiceStatus: FNV-1a (64 bit) of the file's text, then of
// each --set override after a NUL (deploy/launch.py computes the same).
std::uint64_t scenario_digest(const std::string& text, const std::vector<std::string>& overrides);

// Thrown when a lockstep input does not arrive in time, or the run must end.
class ServiceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Counts middleware events per (kind, topic) and logs them at most once per second each.
class EventCounters {
 public:
  // `writers`: the writers a topic has, one per vehicle of the flight (docs/multi_vehicle.md).
  explicit EventCounters(std::string service, int writers = 1)
      : service_(std::move(service)), writers_(writers) {}
  void on_event(const bus::Event& e);
  nlohmann::json to_json() const;
  long count(bus::EventKind kind) const;
  // The GUIDs of writers beyond the one the topology gives a topic (idl/blf_msgs.idl) per
  // vehicle, per topic: another process writes it (docs/faults.md, Validated inputs).
  nlohmann::json unexpected_writers() const;

 private:
  std::string service_;
  int writers_;
  mutable std::mutex mu_;
  std::map<std::string, std::vector<std::string>> unexpected_;
  struct Entry {
    long count = 0;
    runtime::RateLimit limit;
  };
  std::map<std::pair<int, std::string>, Entry> entries_;
};

class Service {
 public:
  // Parses the command line (add_options adds service-specific ones), loads the scenario and
  // creates the participant. On bad input it logs why and sets exit_code() to 2.
  // `name` is a node of the manifest (idl/blf_msgs.idl); its id goes out in ServiceStatus.
  Service(const std::string& node_name, int argc, char** argv,
          const std::function<void(CLI::App&)>& add_options = {});
  ~Service();

  // False after --help or bad input; main then returns exit_code() (0 or 2).
  bool ok() const { return runnable_; }
  int exit_code() const { return exit_code_; }
  std::uint8_t id() const { return id_; }
  const char* name() const { return name_.c_str(); }
  // The flight's processes (--expect; default: every flight node of the manifest).
  const std::vector<std::string>& expected() const { return expected_; }
  const Scenario& scenario() const { return scenario_; }
  // The scenario as this service resolved it: the file's text and the --set overrides, and their
  // FNV-1a digest (in ServiceStatus: every service of a flight must have the same).
  const std::string& scenario_text() const { return scenario_text_; }
  const std::vector<std::string>& overrides() const { return overrides_; }
  std::uint64_t scenario_digest() const { return scenario_digest_; }
  bus::TimingMode mode() const { return mode_; }
  bool lockstep() const { return mode_ == bus::TimingMode::kLockstep; }
  bus::Vendor vendor() const { return vendor_; }
  std::uint32_t vehicle_id() const { return vehicle_id_; }
  const std::filesystem::path& out_dir() const { return out_dir_; }
  double input_timeout_s() const { return input_timeout_s_; }
  // Readers each writer must match beyond its consumers before the run starts: 1 when the
  // recorder records this run (--recorded), so that it misses no sample from step 0.
  int recorder_readers() const { return recorded_ ? 1 : 0; }
  // Started mid-flight (--join): inputs may come from any step of the run.
  bool joining() const { return joining_; }
  // CLOCK_MONOTONIC when this service started [ns].
  std::int64_t started_ns() const { return started_ns_; }
  bus::Participant& participant() { return *participant_; }
  bus::QosProfile qos(bus::TopicId topic) const;
  EventCounters& events() { return *events_; }

  template <class T>
  std::unique_ptr<bus::Writer<T>> writer() {
    return std::make_unique<bus::Writer<T>>(*participant_, qos(bus::TopicOf<T>::id));
  }
  template <class T>
  std::unique_ptr<bus::Reader<T>> reader(bus::StepFilter filter = {}) {
    return std::make_unique<bus::Reader<T>>(*participant_, qos(bus::TopicOf<T>::id), filter);
  }

  // Waits until `matched()` is true, polling; throws ServiceError naming `what` on timeout.
  // `detail`, if given, says what is still missing when it times out.
  void wait_for(const std::function<bool()>& matched, const std::string& what,
                const std::function<std::string()>& detail = {});
  // Publishes READY and creates <out>/ready/<name>, which the launcher waits for.
  void mark_ready();
  void set_state(ServiceState s);
  // Call often from the main loop: publishes a heartbeat at 1 Hz with the last step handled.
  void heartbeat(std::uint64_t last_sim_step);
  // The same while waiting: the last step handled stays as it was.
  void keep_alive() { heartbeat(last_step_); }
  // Publishes every change of this service's failsafe state on ServiceStatus and logs it (at
  // most one line a second; the others are counted in the next line and in a summary written
  // with the stats). `t_s` is the run's time.
  void update_failsafe(FailsafeState state, double t_s);
  // Writes <out>/<name>.json: `stats` plus the event counters.
  void write_stats(nlohmann::json stats) const;
  // True once plant_sim has published FINISHED or FAILED (the run is over): this vehicle's, or
  // for a tool (which serves every vehicle, docs/multi_vehicle.md) every vehicle's.
  bool plant_finished();
  // After a service's last lockstep step: stays (serving retransmissions of its last samples)
  // until the plant has finished, a stop is requested, or the input timeout passes.
  void linger();

 private:
  void publish_status();

  std::string name_;
  std::uint8_t id_ = 0;
  std::vector<std::string> expected_;
  bool runnable_ = false;
  int exit_code_ = 0;
  Scenario scenario_;
  std::string scenario_text_;
  std::vector<std::string> overrides_;
  std::uint64_t scenario_digest_ = 0;
  bus::TimingMode mode_ = bus::TimingMode::kLockstep;
  bus::Vendor vendor_ = bus::Vendor::kFastDds;
  std::uint32_t vehicle_id_ = 0;
  int domain_id_ = 0;
  double input_timeout_s_ = 20.0;
  bool recorded_ = false;
  bool joining_ = false;
  std::int64_t started_ns_ = runtime::monotonic_ns();
  std::filesystem::path out_dir_;
  std::unique_ptr<EventCounters> events_;
  std::unique_ptr<bus::Participant> participant_;
  std::unique_ptr<bus::Writer<msg::ServiceStatus>> status_writer_;
  std::unique_ptr<bus::Reader<msg::ServiceStatus>> status_reader_;
  bool plant_finished_ = false;
  std::set<std::uint32_t> plants_finished_;  // vehicles whose plant finished (for a tool)
  ServiceState state_ = ServiceState::kStarting;
  std::uint64_t heartbeat_ = 0;
  FailsafeState failsafe_ = FailsafeState::kNone;
  runtime::RateLimit failsafe_log_;  // one line a second; the rest in the next and the summary
  long failsafe_changes_ = 0;
  std::uint64_t last_step_ = 0;
  std::int64_t last_heartbeat_ns_ = 0;
};

}  // namespace blf::svc
