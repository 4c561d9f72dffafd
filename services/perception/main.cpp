// perception: noisy position measurements of each obstacle at the perception rate, one
// constant-velocity Kalman filter per track, tracks published with mean and covariance (and the
// vehicle's own position covariance, for Prop. 1). Input: ObstacleTruth from plant_sim, through
// its scenario faults: a track without a new measurement goes out again with its old stamp.
#include <map>

#include "common/convert.hpp"
#include "common/faulty_link.hpp"
#include "common/service.hpp"
#include "runtime/loop_stats.hpp"
#include "sim/stages.hpp"

using namespace blf;

int main(int argc, char** argv) {
  svc::Service s(svc::ServiceId::kPerception, argc, argv);
  if (!s.ok()) return s.exit_code();
  return svc::run(s, [&]() -> nlohmann::json {
    const Scenario& sc = s.scenario();
    PerceptionStage stage(sc);
    const LoopDivisors div = loop_divisors(sc.rates);
    auto truth_in = s.reader<msg::ObstacleTruth>();
    auto out = s.writer<msg::ObstacleTrack>();
    if (!sc.obstacles.empty()) {
      s.wait_for(
          [&] {
            return truth_in->matched_writers() > 0 && out->matched_readers() > s.recorder_readers();
          },
          "plant_sim (ObstacleTruth) and position_control (ObstacleTrack)");
    }
    s.mark_ready();

    std::map<std::uint32_t, std::size_t> index;
    for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
      index[static_cast<std::uint32_t>(sc.obstacles[i].id)] = i;
    }
    std::vector<msg::ObstacleTruth> latest(sc.obstacles.size());  // received (handshake)
    std::vector<bool> have(sc.obstacles.size(), false);
    svc::FaultyLink<msg::ObstacleTruth> link(s, "ObstacleTruth");
    auto drain = [&] {
      msg::ObstacleTruth m;
      while (truth_in->take(m)) {
        const auto it = index.find(m.obstacle_id);
        if (it == index.end()) continue;
        latest[it->second] = m;
        have[it->second] = true;
        link.push(m, static_cast<std::uint32_t>(it->second));
      }
    };
    // The wall time of each track's measurement (0: the prior, never measured).
    std::vector<std::int64_t> measured_wall_ns(sc.obstacles.size(), 0);
    msg::ObstacleTrack tr;
    tr.vehicle_id = s.vehicle_id();
    tr.vehicle_position_cov_m2 = svc::arr9(stage.vehicle_position_cov());
    std::uint64_t seq = 0;
    // Measures what the link has delivered by `now_ns`, then publishes every track for `step`.
    auto update_and_publish = [&](std::int64_t now_ns, std::uint64_t step) {
      link.deliver(now_ns, [&](const msg::ObstacleTruth& m) {
        const std::size_t i = index.at(m.obstacle_id);
        stage.measure(i, m.stamp.sim_time_s, {svc::vec3(m.position_m), svc::vec3(m.velocity_m_s)});
        measured_wall_ns[i] = m.stamp.state_wall_time_ns;
      });
      const auto& tracks = stage.tracks();
      for (std::size_t i = 0; i < tracks.size(); ++i) {
        tr.obstacle_id = static_cast<std::uint32_t>(sc.obstacles[i].id);
        tr.stamp = {step, tracks[i].stamp_s, measured_wall_ns[i], seq++};
        tr.position_m = svc::arr3(tracks[i].position_m);
        tr.velocity_m_s = svc::arr3(tracks[i].velocity_m_s);
        tr.position_cov_m2 = svc::arr9(tracks[i].position_cov_m2);
        tr.velocity_cov_m2_s2 = svc::arr9(tracks[i].velocity_cov_m2_s2);
        out->write(tr);
      }
    };

    runtime::LoopStats stats(sc.rates.perception_hz);
    const long long steps = std::llround(sc.duration_s * sc.rates.plant_hz);
    if (sc.obstacles.empty()) {
      while (!runtime::stop_requested() && !s.plant_finished()) {
        runtime::sleep_until_ns(runtime::monotonic_ns() + 50'000'000);
        s.heartbeat(0);
      }
    } else if (s.lockstep()) {
      for (long long k = 0; k < steps; k += div.perception) {
        const auto step = static_cast<std::uint64_t>(k);
        const std::int64_t deadline =
            runtime::monotonic_ns() + static_cast<std::int64_t>(s.input_timeout_s() * 1e9);
        bool all = false;
        while (!all) {
          drain();
          all = true;
          for (std::size_t i = 0; i < latest.size(); ++i) {
            all = all && have[i] && latest[i].stamp.sim_step == step;
          }
          if (all) break;
          if (runtime::stop_requested() || s.plant_finished()) break;
          if (runtime::monotonic_ns() > deadline) {
            throw svc::ServiceError("no ObstacleTruth set for step " + std::to_string(step));
          }
          truth_in->wait(std::chrono::milliseconds(20));
        }
        if (!all) break;
        update_and_publish(link.now_ns(step), step);
        s.heartbeat(step);
      }
    } else {
      const auto period = static_cast<std::int64_t>(1e9 / sc.rates.perception_hz);
      std::int64_t next = runtime::monotonic_ns();
      while (!runtime::stop_requested() && !s.plant_finished()) {
        runtime::sleep_until_ns(next);
        const std::int64_t now = runtime::monotonic_ns();
        stats.tick(now);
        drain();
        bool all = true;
        for (bool h : have) all = all && h;
        if (all) {
          stats.input_age("ObstacleTruth").add(now - latest[0].stamp.state_wall_time_ns);
          update_and_publish(now, latest[0].stamp.sim_step);
        }
        s.heartbeat(latest[0].stamp.sim_step);
        next += period;
        if (runtime::monotonic_ns() > next) stats.missed_deadline();
      }
    }
    if (s.lockstep()) s.linger();
    nlohmann::json j = {{"published", seq}, {"loop", stats.to_json()}};
    link.report(j);
    return j;
  });
}
