// attitude_control: AMFC (33) at the attitude rate. Lockstep: runs at each attitude step k on
// VehicleState(k) and, at position steps, AttitudeSetpoint(k). Real-time: runs on each
// VehicleState of an attitude step, with the latest setpoint held (zero-order hold).
#include "common/convert.hpp"
#include "common/service.hpp"
#include "runtime/loop_stats.hpp"
#include "sim/stages.hpp"

using namespace blf;

namespace {

AttitudeSetpoint to_setpoint(const msg::AttitudeSetpoint& m) {
  AttitudeSetpoint sp;
  sp.thrust_N = m.thrust_N;
  sp.euler_rad = svc::vec3(m.euler_rad);
  return sp;
}

}  // namespace

int main(int argc, char** argv) {
  svc::Service s(svc::ServiceId::kAttitudeControl, argc, argv);
  if (!s.ok()) return s.exit_code();
  return svc::run(s, [&]() -> nlohmann::json {
    const Scenario& sc = s.scenario();
    AttitudeStage stage(sc);
    const LoopDivisors div = loop_divisors(sc.rates);
    auto state_in = s.reader<msg::VehicleState>();
    auto sp_in = s.reader<msg::AttitudeSetpoint>();
    auto out = s.writer<msg::ThrustTorque>();
    s.wait_for(
        [&] {
          return state_in->matched_writers() > 0 && sp_in->matched_writers() > 0 &&
                 out->matched_readers() > s.recorder_readers();
        },
        "plant_sim (VehicleState), position_control (AttitudeSetpoint) and mixer (ThrustTorque)");
    s.mark_ready();

    msg::VehicleState st;
    msg::AttitudeSetpoint sp_msg;
    AttitudeSetpoint sp;
    bool have_state = false, have_sp = false;
    msg::ThrustTorque tt;
    tt.vehicle_id = s.vehicle_id();
    std::uint64_t seq = 0;
    auto compute_and_publish = [&] {
      const Wrench w = stage.update(sp, svc::to_state(st));
      tt.stamp = st.stamp;
      tt.stamp.writer_seq = seq++;
      tt.thrust_N = w.thrust_N;
      tt.torque_N_m = svc::arr3(w.torque_N_m);
      out->write(tt);
    };

    runtime::LoopStats stats(sc.rates.attitude_hz);
    const long long steps = std::llround(sc.duration_s * sc.rates.plant_hz);
    if (s.lockstep()) {
      for (long long k = 0; k < steps; k += div.attitude) {
        const auto step = static_cast<std::uint64_t>(k);
        if (!svc::take_step(s, *state_in, step, st, "VehicleState")) break;
        if (k % div.position == 0) {
          if (!svc::take_step(s, *sp_in, step, sp_msg, "AttitudeSetpoint")) break;
          sp = to_setpoint(sp_msg);
        }
        compute_and_publish();
        s.heartbeat(step);
      }
    } else {
      // Real-time: driven by the plant's clock. Each VehicleState of an attitude step triggers
      // one update with the latest setpoint held, so sense-to-actuate is the chain's transport
      // latency rather than a timer's phase (as PX4 runs attitude control on each new attitude).
      const auto period = static_cast<std::int64_t>(1e9 / sc.rates.attitude_hz);
      std::int64_t last_run = 0;
      while (!runtime::stop_requested() && !s.plant_finished()) {
        if (!state_in->wait(std::chrono::milliseconds(50))) continue;
        while (sp_in->take(sp_msg)) {
          sp = to_setpoint(sp_msg);
          have_sp = true;
        }
        while (state_in->take(st)) {
          have_state = true;
          if (st.stamp.sim_step % static_cast<std::uint64_t>(div.attitude) != 0 || !have_sp)
            continue;
          const std::int64_t now = runtime::monotonic_ns();
          stats.tick(now);
          if (last_run > 0 && now - last_run > period + period / 2) stats.missed_deadline();
          last_run = now;
          stats.input_age("VehicleState").add(now - st.stamp.state_wall_time_ns);
          stats.input_age("AttitudeSetpoint").add(now - sp_msg.stamp.state_wall_time_ns);
          compute_and_publish();
        }
        s.heartbeat(st.stamp.sim_step);
      }
      (void)have_state;
    }
    if (s.lockstep()) s.linger();
    return nlohmann::json({{"published", seq}, {"loop", stats.to_json()}});
  });
}
