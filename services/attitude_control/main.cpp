// attitude_control: AMFC (33) at the attitude rate. Lockstep: runs at each attitude step k on
// VehicleState(k) and, at position steps, AttitudeSetpoint(k). Real-time: runs on each
// VehicleState of an attitude step, with the latest setpoint held (zero-order hold). Both inputs
// pass through their scenario faults; a stale setpoint engages the failsafe (docs/faults.md).
#include "common/convert.hpp"
#include "common/faulty_link.hpp"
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

    msg::VehicleState st;                                     // the latest received
    msg::VehicleState held = svc::initial_state_message(sc);  // the latest delivered
    msg::AttitudeSetpoint sp_msg, sp_held;
    AttitudeSetpoint sp;
    bool have_sp = false;
    svc::FaultyLink<msg::VehicleState> state_link(s, "VehicleState");
    svc::FaultyLink<msg::AttitudeSetpoint> sp_link(s, "AttitudeSetpoint");
    auto deliver = [&](std::int64_t now_ns) {
      state_link.deliver(now_ns, [&](const msg::VehicleState& m) { held = m; });
      sp_link.deliver(now_ns, [&](const msg::AttitudeSetpoint& m) {
        sp_held = m;
        sp = to_setpoint(m);
        have_sp = true;
      });
    };
    msg::ThrustTorque tt;
    tt.vehicle_id = s.vehicle_id();
    std::uint64_t seq = 0;
    // At time t [s] of plant step `step`, on the delivered state and setpoint.
    auto compute_and_publish = [&](double t, std::uint64_t step) {
      const Wrench w =
          stage.update(t, have_sp ? &sp : nullptr, sp_held.stamp.sim_time_s, svc::to_state(held));
      s.update_failsafe(stage.failsafe().state(), t);
      tt.stamp = held.stamp;
      tt.stamp.sim_step = step;
      tt.stamp.writer_seq = seq++;
      tt.thrust_N = w.thrust_N;
      tt.torque_N_m = svc::arr3(w.torque_N_m);
      out->write(tt);
    };

    runtime::LoopStats stats(sc.rates.attitude_hz);
    const long long steps = std::llround(sc.duration_s * sc.rates.plant_hz);
    if (s.lockstep()) {
      const std::function<void(const msg::VehicleState&)> push_state =
          [&](const msg::VehicleState& m) { state_link.push(m); };
      for (long long k = 0; k < steps; k += div.attitude) {
        const auto step = static_cast<std::uint64_t>(k);
        if (!svc::take_step(s, *state_in, step, st, "VehicleState", push_state)) break;
        if (k % div.position == 0) {
          if (!svc::take_step(s, *sp_in, step, sp_msg, "AttitudeSetpoint")) break;
          sp_link.push(sp_msg);
        }
        deliver(state_link.now_ns(step));
        compute_and_publish(step_time(k, sc.rates.plant_hz), step);
        s.heartbeat(step);
      }
    } else {
      // Real-time: driven by the plant's clock. Each VehicleState of an attitude step triggers
      // one update with the latest setpoint held, so sense-to-actuate is the chain's transport
      // latency rather than a timer's phase (as PX4 runs attitude control on each new attitude).
      const auto period = static_cast<std::int64_t>(1e9 / sc.rates.attitude_hz);
      std::int64_t last_run = 0;
      bool have_any_sp = false;
      while (!runtime::stop_requested() && !s.plant_finished()) {
        if (!state_in->wait(std::chrono::milliseconds(50))) continue;
        while (sp_in->take(sp_msg)) {
          sp_link.push(sp_msg);
          have_any_sp = true;
        }
        while (state_in->take(st)) {
          state_link.push(st);
          if (st.stamp.sim_step % static_cast<std::uint64_t>(div.attitude) != 0 || !have_any_sp)
            continue;
          const std::int64_t now = runtime::monotonic_ns();
          deliver(now);
          stats.tick(now);
          if (last_run > 0 && now - last_run > period + period / 2) stats.missed_deadline();
          last_run = now;
          stats.input_age("VehicleState").add(now - held.stamp.state_wall_time_ns);
          if (have_sp)
            stats.input_age("AttitudeSetpoint").add(now - sp_held.stamp.state_wall_time_ns);
          compute_and_publish(st.stamp.sim_time_s, st.stamp.sim_step);
        }
        s.heartbeat(st.stamp.sim_step);
      }
    }
    if (s.lockstep()) s.linger();
    nlohmann::json j = {{"published", seq},
                        {"loop", stats.to_json()},
                        {"failsafe", failsafe_to_json(stage.failsafe())}};
    state_link.report(j);
    sp_link.report(j);
    return j;
  });
}
