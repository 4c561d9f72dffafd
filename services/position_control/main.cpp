// position_control: the BLF controller (5)-(14) with (29)-(30). Lockstep: runs at each position
// step k on VehicleState(k) and, at perception steps, the ObstacleTracks of step k; between
// track updates each track is predicted forward with its velocity. Real-time: a periodic loop
// on the latest of each. Both inputs pass through their scenario faults (docs/faults.md): the
// controller works on what its links have delivered, stamped with the time of its origin.
#include <map>

#include "common/convert.hpp"
#include "common/faulty_link.hpp"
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
    // What the links have delivered; before anything arrives, the scenario's priors (t = 0).
    std::vector<TrackEstimate> tracks = prior_tracks(sc);
    Mat3 vehicle_cov = sc.chance.vehicle_position_cov_m2;
    svc::FaultyLink<msg::VehicleState> state_link(s, "VehicleState");
    svc::FaultyLink<msg::ObstacleTrack> track_link(s, "ObstacleTrack");
    // What has been received, for the lockstep handshake (every track of a perception step).
    std::vector<msg::ObstacleTrack> latest(sc.obstacles.size());
    std::vector<bool> have(sc.obstacles.size(), false);
    auto store = [&](const msg::ObstacleTrack& m) {
      const auto it = index.find(m.obstacle_id);
      if (it == index.end()) return;
      latest[it->second] = m;
      have[it->second] = true;
      track_link.push(m, static_cast<std::uint32_t>(it->second));
    };
    auto deliver_tracks = [&](std::int64_t now_ns) {
      track_link.deliver(now_ns, [&](const msg::ObstacleTrack& m) {
        tracks[index.at(m.obstacle_id)] = to_track(m);
        vehicle_cov = svc::mat3(m.vehicle_position_cov_m2);
      });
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
    msg::VehicleState st;                                     // the latest received
    msg::VehicleState held = svc::initial_state_message(sc);  // the latest delivered
    bool have_held = false;
    auto deliver_state = [&](std::int64_t now_ns) {
      state_link.deliver(now_ns, [&](const msg::VehicleState& m) {
        held = m;
        have_held = true;
      });
    };
    msg::AttitudeSetpoint sp;
    sp.vehicle_id = s.vehicle_id();
    msg::ControllerDiagnostics dg;
    dg.vehicle_id = s.vehicle_id();
    dg.obstacle_count = static_cast<std::uint32_t>(sc.obstacles.size());
    dg.active_fixes = active_fixes(sc.fixes);
    std::uint64_t seq = 0;
    // At time t [s] of plant step `step`, on the delivered state and tracks.
    auto compute_and_publish = [&](double t, std::uint64_t step) {
      const AttitudeSetpoint& out =
          stage.update(t, svc::to_state(held), held.stamp.sim_time_s, tracks, vehicle_cov);
      s.update_failsafe(stage.failsafe().state(), t);
      const BlfTerms& terms = stage.terms();
      sp.stamp = held.stamp;  // the origin of the data: its age travels with it
      sp.stamp.sim_step = step;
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
      if (stage.filter_enabled()) {
        const SafetyFilterResult& f = stage.filter_result();
        dg.filtered_force_N = svc::arr3(stage.command_N());
        dg.filter_change_N = f.change_N;
        dg.filter_min_barrier_m_s = f.min_barrier_m_s < 1e300 ? f.min_barrier_m_s : 0.0;
        dg.filter_active = f.constrained;
        dg.filter_fallback = f.fallback;
      }
      diag_out->write(dg);
      ++seq;
    };

    runtime::LoopStats stats(sc.rates.position_hz);
    const long long steps = std::llround(sc.duration_s * sc.rates.plant_hz);
    if (s.lockstep()) {
      const std::function<void(const msg::VehicleState&)> push_state =
          [&](const msg::VehicleState& m) { state_link.push(m); };
      for (long long k = 0; k < steps; k += div.position) {
        const auto step = static_cast<std::uint64_t>(k);
        if (!svc::take_step(s, *state_in, step, st, "VehicleState", push_state)) break;
        if (need_tracks && k % div.perception == 0 && !take_tracks(step)) break;
        deliver_state(state_link.now_ns(step));
        deliver_tracks(track_link.now_ns(step));
        compute_and_publish(step_time(k, sc.rates.plant_hz), step);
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
        while (state_in->take(st)) {
          have_state = true;
          state_link.push(st);
        }
        while (tracks_in->take(m)) store(m);
        deliver_state(now);
        deliver_tracks(now);
        bool all_tracks = true;
        for (bool h : have) all_tracks = all_tracks && h;
        if (have_state && have_held && all_tracks) {
          stats.input_age("VehicleState").add(now - held.stamp.state_wall_time_ns);
          if (need_tracks)
            stats.input_age("ObstacleTrack").add(now - latest[0].stamp.state_wall_time_ns);
          // The controller's time: the newest state's, advanced by the wall time since it came.
          const double t =
              st.stamp.sim_time_s + static_cast<double>(now - st.stamp.state_wall_time_ns) * 1e-9;
          compute_and_publish(t, st.stamp.sim_step);
        }
        s.heartbeat(st.stamp.sim_step);
        next += period;
        if (runtime::monotonic_ns() > next) stats.missed_deadline();
      }
    }
    if (s.lockstep()) s.linger();
    nlohmann::json j = {{"published", seq},
                        {"loop", stats.to_json()},
                        {"failsafe", failsafe_to_json(stage.failsafe())},
                        {"safety_filter", safety_filter_to_json(stage)}};
    state_link.report(j);
    track_link.report(j);
    return j;
  });
}
