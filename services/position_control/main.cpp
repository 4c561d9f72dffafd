// position_control: the BLF controller (5)-(14) with (29)-(30). Lockstep: runs at each position
// step k on VehicleState(k) and, at perception steps, the ObstacleTracks of step k; between
// track updates each track is predicted forward with its velocity. Real-time: a periodic loop
// on the latest of each.
#include <map>

#include "common/convert.hpp"
#include "common/service.hpp"
#include "runtime/loop_stats.hpp"
#include "sim/stages.hpp"

using namespace blf;

namespace {

TrackEstimate to_track(const msg::ObstacleTrack& m) {
  TrackEstimate t;
  t.stamp_s = m.stamp.sim_time_s;
  t.position_m = svc::vec3(m.position_m);
  t.velocity_m_s = svc::vec3(m.velocity_m_s);
  t.position_cov_m2 = svc::mat3(m.position_cov_m2);
  t.velocity_cov_m2_s2 = svc::mat3(m.velocity_cov_m2_s2);
  return t;
}

// Fix k+1 of docs/fixes.md on <=> bit k.
std::uint32_t active_fixes(const FixesConfig& f) {
  return (f.thrust_floor ? 1u : 0u) | (f.scale_torque_disturbance ? 2u : 0u) |
         (f.zero_euler_accel_feedforward ? 4u : 0u) | (f.attractive_speed_limit ? 8u : 0u) |
         (f.adaptive_gain_projection ? 16u : 0u);
}

}  // namespace

int main(int argc, char** argv) {
  svc::Service s(svc::ServiceId::kPositionControl, argc, argv);
  if (!s.ok()) return s.exit_code();
  return svc::run(s, [&]() -> nlohmann::json {
    const Scenario& sc = s.scenario();
    if (sc.obstacles.size() > 32) throw svc::ServiceError("at most 32 obstacles are supported");
    PositionStage stage(sc);
    const LoopDivisors div = loop_divisors(sc.rates);
    auto state_in = s.reader<msg::VehicleState>();
    auto tracks_in = s.reader<msg::ObstacleTrack>();
    auto goal_in = s.reader<msg::NavigationGoal>();
    auto sp_out = s.writer<msg::AttitudeSetpoint>();
    auto diag_out = s.writer<msg::ControllerDiagnostics>();
    const bool need_tracks = !sc.obstacles.empty();
    s.wait_for(
        [&] {
          return state_in->matched_writers() > 0 && goal_in->matched_writers() > 0 &&
                 (!need_tracks || tracks_in->matched_writers() > 0) &&
                 sp_out->matched_readers() > s.recorder_readers() &&
                 diag_out->matched_readers() >= s.recorder_readers();
        },
        "plant_sim (VehicleState, NavigationGoal), perception (ObstacleTrack) and "
        "attitude_control (AttitudeSetpoint)");
    msg::NavigationGoal goal;
    s.wait_for([&] { return goal_in->take(goal); }, "the NavigationGoal");
    std::vector<Vec3> waypoints;
    for (std::uint32_t i = 0; i < goal.waypoint_count; ++i) {
      waypoints.emplace_back(goal.waypoints_m[3 * i], goal.waypoints_m[3 * i + 1],
                             goal.waypoints_m[3 * i + 2]);
    }
    stage.set_goal(waypoints, goal.waypoint_tolerance_m, goal.yaw_rad);
    s.mark_ready();

    std::map<std::uint32_t, std::size_t> index;  // obstacle id -> scenario order
    for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
      index[static_cast<std::uint32_t>(sc.obstacles[i].id)] = i;
    }
    std::vector<TrackEstimate> tracks(sc.obstacles.size());
    std::vector<msg::ObstacleTrack> latest(sc.obstacles.size());
    std::vector<bool> have(sc.obstacles.size(), false);
    auto store = [&](const msg::ObstacleTrack& m) {
      const auto it = index.find(m.obstacle_id);
      if (it == index.end()) return;
      latest[it->second] = m;
      tracks[it->second] = to_track(m);
      have[it->second] = true;
    };
    // Lockstep: every track of perception step `step` must be in before the update.
    auto take_tracks = [&](std::uint64_t step) {
      const std::int64_t deadline =
          runtime::monotonic_ns() + static_cast<std::int64_t>(s.input_timeout_s() * 1e9);
      msg::ObstacleTrack m;
      for (;;) {
        while (tracks_in->take(m)) store(m);
        bool all = true;
        for (std::size_t i = 0; i < latest.size(); ++i) {
          all = all && have[i] && latest[i].stamp.sim_step == step;
        }
        if (all) return true;
        if (runtime::stop_requested() || s.plant_finished()) return false;
        if (runtime::monotonic_ns() > deadline) {
          throw svc::ServiceError("no ObstacleTrack set for step " + std::to_string(step));
        }
        tracks_in->wait(std::chrono::milliseconds(20));
      }
    };

    msg::VehicleState st;
    msg::AttitudeSetpoint sp;
    sp.vehicle_id = s.vehicle_id();
    msg::ControllerDiagnostics dg;
    dg.vehicle_id = s.vehicle_id();
    dg.obstacle_count = static_cast<std::uint32_t>(sc.obstacles.size());
    dg.active_fixes = active_fixes(sc.fixes);
    std::uint64_t seq = 0;
    auto compute_and_publish = [&] {
      const Mat3 vehicle_cov = latest.empty() ? sc.chance.vehicle_position_cov_m2
                                              : svc::mat3(latest[0].vehicle_position_cov_m2);
      const AttitudeSetpoint& out =
          stage.update(st.stamp.sim_time_s, svc::to_state(st), tracks, vehicle_cov);
      const BlfTerms& terms = stage.terms();
      sp.stamp = st.stamp;
      sp.stamp.writer_seq = seq;
      sp.thrust_N = out.thrust_N;
      sp.euler_rad = svc::arr3(out.euler_rad);
      sp.force_N = svc::arr3(terms.u_N);
      sp_out->write(sp);
      dg.stamp = sp.stamp;
      dg.e1_m = svc::arr3(terms.e1);
      dg.e2_m_s = svc::arr3(terms.e2);
      dg.fq_hat = stage.fq_hat();
      for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
        dg.distance_ratio[i] = terms.distance_ratio[i];
        dg.safety_radius_m[i] = stage.radii()[i];
      }
      dg.attractive_saturated = terms.attractive_saturated;
      dg.thrust_floor_active = out.u3_floor_active || out.tilt_limit_active;
      diag_out->write(dg);
      ++seq;
    };

    runtime::LoopStats stats(sc.rates.position_hz);
    const long long steps = std::llround(sc.duration_s * sc.rates.plant_hz);
    if (s.lockstep()) {
      for (long long k = 0; k < steps; k += div.position) {
        const auto step = static_cast<std::uint64_t>(k);
        if (!svc::take_step(s, *state_in, step, st, "VehicleState")) break;
        if (need_tracks && k % div.perception == 0 && !take_tracks(step)) break;
        compute_and_publish();
        s.heartbeat(step);
      }
    } else {
      const auto period = static_cast<std::int64_t>(1e9 / sc.rates.position_hz);
      std::int64_t next = runtime::monotonic_ns();
      bool have_state = false;
      msg::ObstacleTrack m;
      while (!runtime::stop_requested() && !s.plant_finished()) {
        runtime::sleep_until_ns(next);
        const std::int64_t now = runtime::monotonic_ns();
        stats.tick(now);
        while (state_in->take(st)) have_state = true;
        while (tracks_in->take(m)) store(m);
        bool all_tracks = true;
        for (bool h : have) all_tracks = all_tracks && h;
        if (have_state && all_tracks) {
          stats.input_age("VehicleState").add(now - st.stamp.state_wall_time_ns);
          if (need_tracks)
            stats.input_age("ObstacleTrack").add(now - latest[0].stamp.state_wall_time_ns);
          compute_and_publish();
        }
        s.heartbeat(st.stamp.sim_step);
        next += period;
        if (runtime::monotonic_ns() > next) stats.missed_deadline();
      }
    }
    if (s.lockstep()) s.linger();
    return nlohmann::json({{"published", seq}, {"loop", stats.to_json()}});
  });
}
