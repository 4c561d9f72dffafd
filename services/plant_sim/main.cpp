// plant_sim: the quadrotor (1)-(3) and the obstacles. It publishes the mission (NavigationGoal),
// VehicleState every plant step and ObstacleTruth every perception step. Lockstep: it is the
// clock, and advances a step only when the RotorCommand due for it has arrived. Real-time: a
// 1 kHz wall-clock loop with the latest command held. At the end it writes the same
// metrics.json as the in-process runner, from the true state at every plant step.
#include <map>
#include <sstream>

#include "common/convert.hpp"
#include "common/faulty_link.hpp"
#include "common/outputs.hpp"
#include "common/service.hpp"
#include "runtime/loop_stats.hpp"
#include "sim/closed_loop.hpp"

using namespace blf;

namespace {

msg::NavigationGoal make_goal(const Scenario& sc, std::uint32_t vehicle_id) {
  if (sc.goal.waypoints_m.size() > 16) throw svc::ServiceError("at most 16 waypoints");
  msg::NavigationGoal g;
  g.vehicle_id = vehicle_id;
  g.waypoint_count = static_cast<std::uint32_t>(sc.goal.waypoints_m.size());
  for (std::size_t i = 0; i < sc.goal.waypoints_m.size(); ++i) {
    for (int c = 0; c < 3; ++c)
      g.waypoints_m[3 * i + static_cast<std::size_t>(c)] = sc.goal.waypoints_m[i][c];
  }
  g.waypoint_tolerance_m = sc.goal.waypoint_tolerance_m;
  g.yaw_rad = sc.goal.yaw_rad;
  return g;
}

std::vector<std::string> split(const std::string& csv) {
  std::vector<std::string> out;
  std::stringstream ss(csv);
  for (std::string item; std::getline(ss, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string expect = "perception,position_control,attitude_control,mixer";
  svc::Service s(svc::ServiceId::kPlantSim, argc, argv, [&](CLI::App& app) {
    app.add_option("--expect", expect, "Services that must be ready before the first step")
        ->capture_default_str();
  });
  if (!s.ok()) return s.exit_code();
  try {
    const Scenario& sc = s.scenario();
    PlantStage plant(sc);
    const LoopDivisors div = loop_divisors(sc.rates);
    const double h = 1.0 / sc.rates.plant_hz;
    auto state_out = s.writer<msg::VehicleState>();
    auto truth_out = s.writer<msg::ObstacleTruth>();
    auto goal_out = s.writer<msg::NavigationGoal>();
    auto cmd_in = s.reader<msg::RotorCommand>();
    auto status_in = s.reader<msg::ServiceStatus>();
    goal_out->write(make_goal(sc, s.vehicle_id()));

    // Every expected service must report READY (transient-local status) before step 0.
    std::map<std::string, bool> ready;
    for (const auto& name : split(expect)) ready[name] = false;
    s.wait_for(
        [&] {
          msg::ServiceStatus st;
          while (status_in->take(st)) {
            const char* n = svc::service_name(static_cast<svc::ServiceId>(st.service));
            if (ready.count(n) &&
                st.state >= static_cast<std::uint8_t>(svc::ServiceState::kReady)) {
              ready[n] = true;
            }
          }
          for (const auto& [n, r] : ready) {
            if (!r) return false;
          }
          return true;
        },
        "services to be ready: " + expect);
    // Every reader must be matched from this side too (discovery is not symmetric in time), so
    // that no consumer, and not the recorder, misses step 0.
    const auto expected = [&](std::initializer_list<const char*> names) {
      int n = 0;
      for (const char* name : names) n += ready.count(name) ? 1 : 0;
      return n;
    };
    s.wait_for(
        [&] {
          return state_out->matched_readers() >=
                     expected({"position_control", "attitude_control", "recorder"}) &&
                 (sc.obstacles.empty() ||
                  truth_out->matched_readers() >= expected({"perception", "recorder"})) &&
                 goal_out->matched_readers() >= expected({"position_control", "recorder"}) &&
                 cmd_in->matched_writers() >= expected({"mixer"});
        },
        "plant_sim's writers to match every reader");
    s.mark_ready();
    s.set_state(svc::ServiceState::kRunning);

    TrajectoryCsv csv(s.out_dir() / "trajectory.csv", sc, false);
    MetricsAccumulator metrics = make_metrics(sc);
    runtime::LoopStats stats(sc.rates.plant_hz);
    runtime::Samples chain_latency;
    const long long steps = std::llround(sc.duration_s * sc.rates.plant_hz);
    const std::int64_t start = runtime::monotonic_ns();
    std::int64_t next = start, last_progress = start;
    const auto period = static_cast<std::int64_t>(1e9 / sc.rates.plant_hz);
    msg::VehicleState vs;
    vs.vehicle_id = s.vehicle_id();
    msg::ObstacleTruth ot;
    msg::RotorCommand cmd;
    // RotorCommand through its scenario faults; the plant applies what the link delivers. The
    // chain latency is measured on arrival (transport); an injected latency on this link is in
    // its fault counters.
    svc::FaultyLink<msg::RotorCommand> cmd_link(s, "RotorCommand");
    const auto apply = [&](const msg::RotorCommand& c) {
      plant.apply(svc::vec4(c.rotor_speed_rad_s));
    };
    long late_commands = 0;  // real-time steps flown on a held (older) command
    std::uint64_t truth_seq = 0;
    for (long long k = 0; k <= steps && !runtime::stop_requested(); ++k) {
      const auto step = static_cast<std::uint64_t>(k);
      const double t = step_time(k, sc.rates.plant_hz);
      const bool last = k == steps;
      if (!s.lockstep()) {
        runtime::sleep_until_ns(next);
        stats.tick(runtime::monotonic_ns());
      }
      const std::vector<ObstacleSample> truth = plant.obstacle_truth(t);
      const std::int64_t now = runtime::monotonic_ns();
      if (!last && k % div.perception == 0) {
        for (std::size_t i = 0; i < truth.size(); ++i) {
          ot.obstacle_id = static_cast<std::uint32_t>(sc.obstacles[i].id);
          ot.stamp = {step, t, now, truth_seq++};
          ot.position_m = svc::arr3(truth[i].position_m);
          ot.velocity_m_s = svc::arr3(truth[i].velocity_m_s);
          truth_out->write(ot);
        }
      }
      const QuadState& x = plant.state();
      vs.stamp = {step, t, now, step};
      vs.position_m = svc::arr3(x.position_m);
      vs.velocity_m_s = svc::arr3(x.velocity_m_s);
      vs.euler_rad = svc::arr3(x.euler_rad);
      vs.body_rate_rad_s = svc::arr3(x.body_rate_rad_s);
      vs.rotor_speed_rad_s = svc::arr4(plant.rotor_speed());
      state_out->write(vs);
      if (s.lockstep() && !last && k % div.attitude == 0) {
        if (!svc::take_step(s, *cmd_in, step, cmd, "RotorCommand")) break;
        cmd_link.push(cmd);
        cmd_link.deliver(cmd_link.now_ns(step), apply);
      } else if (!s.lockstep() && !last) {
        // Real-time: commands are taken as they arrive (latency measured on arrival) until the
        // one for this step is in or 90 % of the period has passed; the newest is applied to
        // this step, else the previous one is held (zero-order hold).
        const std::int64_t actuation_deadline = next + period * 9 / 10;
        bool current = false;
        for (std::int64_t t_now = runtime::monotonic_ns(); !current && t_now < actuation_deadline;
             t_now = runtime::monotonic_ns()) {
          if (!cmd_in->wait(std::chrono::nanoseconds(actuation_deadline - t_now))) continue;
          while (cmd_in->take(cmd)) {
            chain_latency.add(runtime::monotonic_ns() - cmd.stamp.state_wall_time_ns);
            cmd_link.push(cmd);
            current = cmd.stamp.sim_step == step;
          }
        }
        if (!current) ++late_commands;
        cmd_link.deliver(runtime::monotonic_ns(), apply);
      }
      const bool ok =
          metrics.observe(t, x, plant.rotor_speed(), obstacle_truth_for_metrics(sc, truth, t));
      if (k % sc.output.trajectory_decimation == 0) {
        std::vector<Vec3> positions;
        for (const auto& o : truth) positions.push_back(o.position_m);
        csv.write({t, &x, plant.rotor_speed(), positions, nullptr, 0.0, nullptr, nullptr});
      }
      if (runtime::monotonic_ns() - last_progress > 1'000'000'000) {
        last_progress = runtime::monotonic_ns();
        spdlog::info("progress t = {:.2f} / {:.1f} s", t, sc.duration_s);
      }
      s.heartbeat(step);
      if (!ok || last) break;
      plant.step(t, h);
      next += period;
      if (!s.lockstep() && runtime::monotonic_ns() > next) stats.missed_deadline();
    }
    const double wall = static_cast<double>(runtime::monotonic_ns() - start) * 1e-9;
    // Lockstep: the last samples must reach every reader (the recorder included) before
    // FINISHED ends the run and this process deletes its writers. (Real-time streams are best
    // effort: nothing is acknowledged.)
    if (s.lockstep()) {
      const auto wait = std::chrono::seconds(2);
      if (!state_out->wait_acknowledged(wait) || !truth_out->wait_acknowledged(wait)) {
        spdlog::warn("the last VehicleState or ObstacleTruth not acknowledged within 2 s");
      }
    }
    const RunMetrics& m = metrics.result();
    s.set_state(runtime::stop_requested() ? svc::ServiceState::kFailed
                                          : svc::ServiceState::kFinished);
    nlohmann::json j = metrics_to_json(sc, m, wall, s.lockstep() ? "lockstep" : "realtime");
    j["vendor"] = bus::vendor_name(s.vendor());
    if (!s.lockstep()) {
      j["state_to_rotor_command_latency_ms"] = chain_latency.summary_ms();
      j["steps_on_held_command"] = late_commands;
    }
    std::ofstream(s.out_dir() / "plant_metrics.json") << j.dump(2) << '\n';
    nlohmann::json stats_j = {{"loop", stats.to_json()},
                              {"state_to_rotor_command_latency_ms", chain_latency.summary_ms()}};
    cmd_link.report(stats_j);
    s.write_stats(stats_j);
    print_summary(m, wall);
    if (runtime::stop_requested()) {
      spdlog::warn("stopped by signal {} at step {}", runtime::stop_signal(), m.sim_steps);
      return 1;
    }
    return m.diverged ? 1 : 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    s.set_state(svc::ServiceState::kFailed);
    return 1;
  }
}
