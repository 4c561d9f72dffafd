#include "common/executor.hpp"

#include <cmath>
#include <set>

#include "node/inprocess_executor.hpp"
#include "node/topology.hpp"
#include "scenario/vehicles.hpp"
#include "sim/report.hpp"

namespace blf::svc {

namespace {

// Lockstep: an input due every n-th step of a topic written every plant step, on a fault-free
// link (a latency fault reads step k - L), needs only the samples of its steps; the others are
// filtered before they wake it (bus.hpp, StepFilter). Not for the other vehicles' inputs, which
// may run ahead.
bus::StepFilter step_filter(const Service& s, const node::NodeSpec& node, const node::InputSpec& in,
                            bool ahead) {
  if (!s.lockstep() || in.mission || ahead || in.divisor <= 1) return {};
  const TopicDecl* t = Topology::standard().topic(bus::topic_name(in.topic));
  if (t == nullptr || t->rate != topology::Rate::kPlant) return {};
  if (fault::find_link(s.scenario().faults, bus::topic_name(in.topic), node.name) != nullptr)
    return {};
  return {static_cast<std::uint64_t>(in.divisor), 0};
}

}  // namespace

Ports::Ports(Service& s, const node::NodeSpec& spec) {
  for (const node::InputSpec& in : spec.inputs) {
    const std::size_t instances = node::input_instances(in, s.scenario());
    // From other vehicles: their states, and the shared obstacles' truth (the first vehicle's
    // plant publishes it for all; docs/multi_vehicle.md).
    const bool ahead = s.scenario().vehicles.size() > 1 &&
                       (in.other_vehicles || in.topic == bus::TopicId::kObstacleTruth);
    const bus::StepFilter filter = step_filter(s, spec, in, ahead);
    bus::with_topic_type(in.topic, [&](const auto* type) {
      using T = std::remove_cv_t<std::remove_pointer_t<decltype(type)>>;
      inputs.push_back(std::make_unique<TypedInputPort<T>>(s, in, instances, ahead, filter));
    });
  }
  for (bus::TopicId out : spec.outputs) {
    bus::with_topic_type(out, [&](const auto* type) {
      using T = std::remove_cv_t<std::remove_pointer_t<decltype(type)>>;
      outputs.push_back(std::make_unique<TypedOutputPort<T>>(s));
    });
  }
}

void Ports::write(node::Outbox& out) {
  out.for_each([&](const auto& m) {
    using T = std::decay_t<decltype(m)>;
    for (auto& p : outputs) {
      if (p->topic() == bus::TopicOf<T>::id) p->write(&m);
    }
  });
  out.clear();
}

Executor::Executor(Service& s, node::Node& n)
    : s_(s), node_(n), links_(n, s.scenario()), ports_(s, n.spec()), loop_(n.spec().rate_hz) {}

node::StepContext Executor::context(std::uint64_t step, double t_s) const {
  return {step, t_s, !s_.lockstep(), runtime::monotonic_ns(), s_.vehicle_id()};
}

std::uint64_t Executor::steps() const {
  const Scenario& sc = s_.scenario();
  return static_cast<std::uint64_t>(std::llround(sc.duration_s * sc.rates.plant_hz));
}

bool Executor::stopping() {
  return runtime::stop_requested() || (!is_clock() && s_.plant_finished());
}

void Executor::publish(const node::StepContext& ctx) {
  ports_.write(links_.outbox());
  if (const long n = links_.rejected().total(); n > rejections_logged_) {
    if (long held = 0; rejection_log_.allow(runtime::monotonic_ns(), held)) {
      spdlog::warn("refused {} input sample(s) at t = {:.3f} s (total {}): {}",
                   n - rejections_logged_, ctx.t_s, n,
                   node::rejections_to_json(links_.rejected()).dump());
      rejections_logged_ = n;
    }
  }
  s_.update_failsafe(node_.failsafe_state(), ctx.t_s);
  s_.heartbeat(ctx.step);
  if (is_clock() && runtime::monotonic_ns() - last_progress_ns_ > 1'000'000'000) {
    last_progress_ns_ = runtime::monotonic_ns();
    spdlog::info("progress t = {:.2f} / {:.1f} s", ctx.t_s, s_.scenario().duration_s);
  }
}

void Executor::start() {
  const Topology& topo = Topology::standard();
  const std::vector<std::string>& running = s_.expected();
  const Scenario& sc = s_.scenario();
  // No ObstacleTruth without a shared obstacle, no ObstacleTrack without any obstacle.
  const bool no_truth = sc.obstacles.size() == other_vehicle_count(sc);
  const bool no_tracks = sc.obstacles.empty();
  const int vehicles = sc.vehicles.empty() ? 1 : static_cast<int>(sc.vehicles.size());
  const int rec = s_.recorder_readers();
  auto writer_running = [&](bus::TopicId t) {
    const TopicDecl* d = topo.topic(bus::topic_name(t));
    return d->writer == "*" ||
           std::find(running.begin(), running.end(), d->writer) != running.end();
  };
  // Every vehicle's readers of a topic match every vehicle's writer (the key tells them apart
  // at the reader, docs/multi_vehicle.md): its readers and its peers= readers, per vehicle.
  auto readers_needed = [&](bus::TopicId t) {
    int peers = 0;
    if (vehicles > 1) {
      for (const std::string& n : topo.topic(bus::topic_name(t))->peers) {
        peers += std::find(running.begin(), running.end(), n) != running.end() ? 1 : 0;
      }
    }
    return vehicles * (topo.readers_among(bus::topic_name(t), running) + peers) + rec;
  };
  auto skipped = [&](bus::TopicId t) {
    return (t == bus::TopicId::kObstacleTruth && no_truth) ||
           (t == bus::TopicId::kObstacleTrack && no_tracks);
  };
  if (is_clock()) {  // the mission goes out first: a controller is ready only once it has it
    node_.mission(context(0, 0.0), links_.outbox());
    ports_.write(links_.outbox());
    std::map<std::string, bool> ready;
    for (const std::string& n : running) {
      if (n != s_.name()) ready[n] = false;
    }
    auto status = s_.reader<msg::ServiceStatus>();
    // A status of another scenario is not this flight's peer: ignored, and named if that peer
    // never comes ready. (A forged one, from a process on the domain, must not end the flight.)
    std::map<std::string, bool> other_scenario;
    auto missing = [&] {
      std::string names;
      for (const auto& [n, r] : ready) {
        if (r) continue;
        names += (names.empty() ? "" : ", ") + n;
        if (other_scenario[n])
          names += " (" + n + " flies another scenario: another file or other --set overrides)";
      }
      return names;
    };
    // On iceoryx (Cyclone DDS 0.10, shared memory) a subscriber that joins late does not get the
    // transient-local history (its request exceeds the publisher's capacity): the mission is
    // repeated once a second until every peer is ready. It is the same sample each time.
    const bool repeat_mission = bus::shared_memory_requested();
    std::int64_t mission_sent_ns = runtime::monotonic_ns();
    s_.wait_for(
        [&] {
          if (repeat_mission && runtime::monotonic_ns() - mission_sent_ns > 1'000'000'000) {
            mission_sent_ns = runtime::monotonic_ns();
            node_.mission(context(0, 0.0), links_.outbox());
            ports_.write(links_.outbox());
          }
          msg::ServiceStatus st;
          while (status->take(st)) {
            const char* n = topo.name_of(st.service);
            if (!ready.count(n)) continue;
            // Another vehicle's services are not this one's (a tool serves every vehicle).
            const NodeDecl* from = topo.node(st.service);
            if (st.vehicle_id != s_.vehicle_id() && from->role != topology::Role::kTool) continue;
            if (st.scenario_digest != s_.scenario_digest()) {
              other_scenario[n] = true;
              continue;
            }
            if (st.state >= static_cast<std::uint8_t>(ServiceState::kReady)) ready[n] = true;
          }
          return std::all_of(ready.begin(), ready.end(), [](const auto& e) { return e.second; });
        },
        "services to be ready", missing);
  }
  // Every peer must be matched from this side too (discovery is not symmetric in time), so that
  // no consumer, and not the recorder, misses step 0.
  auto unmatched = [&] {
    std::string names;
    auto add = [&](const std::string& n) { names += (names.empty() ? "" : ", ") + n; };
    for (const auto& in : ports_.inputs) {
      if (skipped(in->spec().topic)) continue;
      if (writer_running(in->spec().topic) && in->matched_writers() < 1)
        add(std::string(bus::topic_name(in->spec().topic)) + " (no writer)");
    }
    for (const auto& out : ports_.outputs) {
      if (skipped(out->topic())) continue;
      const int need = readers_needed(out->topic());
      if (out->matched_readers() < need) {
        add(std::string(bus::topic_name(out->topic())) + " (" +
            std::to_string(out->matched_readers()) + " of " + std::to_string(need) + " readers)");
      }
    }
    return names;
  };
  s_.wait_for([&] { return unmatched().empty(); }, "every reader and writer to match", unmatched);
  for (const auto& in : ports_.inputs) {
    if (!in->spec().mission) continue;
    // Refused samples (a second writer's) do not count; the detail says how many came.
    s_.wait_for([&] { return in->take_one(links_, 0, true, 0); },
                std::string("the ") + bus::topic_name(in->spec().topic),
                [&] {
                  const nlohmann::json r = node::rejections_to_json(links_.rejected());
                  return r.empty() ? std::string("none came")
                                   : "every one came was refused: " + r.dump();
                });
  }
  s_.mark_ready();
  if (is_clock() && !s_.lockstep() && vehicles > 1) {
    // Real time: every vehicle's simulated time starts together, since a track's age compares
    // the stamps of two plants. Each clock reports ready, then waits for the others' ready
    // (docs/multi_vehicle.md); lockstep keeps them together by itself.
    std::set<std::uint32_t> waiting;
    for (const VehicleEntry& v : sc.vehicles) {
      if (static_cast<std::uint32_t>(v.id) != s_.vehicle_id()) {
        waiting.insert(static_cast<std::uint32_t>(v.id));
      }
    }
    auto status = s_.reader<msg::ServiceStatus>();
    s_.wait_for(
        [&] {
          msg::ServiceStatus st;
          while (status->take(st)) {
            const NodeDecl* from = topo.node(st.service);
            if (from != nullptr && from->role == topology::Role::kClock &&
                st.scenario_digest == s_.scenario_digest() &&
                st.state >= static_cast<std::uint8_t>(ServiceState::kReady)) {
              waiting.erase(st.vehicle_id);
            }
          }
          return waiting.empty();
        },
        "the other vehicles' plants to be ready",
        [&] {
          std::string ids;
          for (std::uint32_t v : waiting) ids += (ids.empty() ? "" : ", ") + std::to_string(v);
          return "vehicles " + ids;
        });
  }
  if (is_clock()) s_.set_state(ServiceState::kRunning);
}

nlohmann::json Executor::stats() const {
  nlohmann::json j = node_.report();
  j["loop"] = loop_.to_json();
  j["rejected_samples"] = node::rejections_to_json(links_.rejected());
  for (auto& [k, v] : extra_.items()) j[k] = v;
  // What each reader took (refused samples included), and its step filter (docs/dds.md).
  for (const auto& in : ports_.inputs) {
    j["inputs"][bus::topic_name(in->spec().topic)] = {{"taken", in->taken()},
                                                      {"step_filter", in->filter().stride}};
  }
  for (const auto& l : links_.links()) {
    if (l->channel() != nullptr) {
      j["faults"][bus::topic_name(l->spec().topic)] =
          fault_counters_to_json(l->channel()->counters());
    }
  }
  return j;
}

int run_node(const std::string& name, node::Node& n, int argc, char** argv,
             const NodeHooks& hooks) {
  Service s(name, argc, argv, hooks.add_options);
  if (!s.ok()) return s.exit_code();
  try {
    try {
      n.configure(s.scenario());
      node::check_against_topology(n.spec(), Topology::standard());
    } catch (const std::invalid_argument& e) {
      spdlog::error("{}", e.what());  // bad input (exit 2), as a bad scenario file is
      return 2;
    }
    if (hooks.configured) hooks.configured(s);
    std::unique_ptr<Executor> ex =
        s.lockstep() ? make_lockstep_executor(s, n) : make_realtime_executor(s, n);
    ex->start();
    const std::int64_t start = runtime::monotonic_ns();
    ex->run();
    nlohmann::json stats = ex->stats();
    stats["run_wall_time_s"] = static_cast<double>(runtime::monotonic_ns() - start) * 1e-9;
    int code = hooks.finish ? hooks.finish(s, stats) : 0;
    // A run the clock did not end is a failed run; a consumer stopped by the launcher at the
    // end of the run has done its part.
    const bool stopped = runtime::stop_requested() && n.spec().trigger == node::Trigger::kClock;
    if (stopped) {
      spdlog::warn("stopped by signal {}", runtime::stop_signal());
      code = 1;
    }
    s.set_state(stopped ? ServiceState::kFailed : ServiceState::kFinished);
    s.write_stats(std::move(stats));
    return code;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    s.set_state(ServiceState::kFailed);
    return 1;
  }
}

}  // namespace blf::svc
