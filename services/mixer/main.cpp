// mixer: ThrustTorque -> RotorCommand, the inverse of (1) with saturation priority, on every
// sample as it arrives (both timing modes), through the link's scenario faults. On stale input
// it commands hover thrust (docs/faults.md); in real time a timer covers an input that stops.
#include "common/convert.hpp"
#include "common/faulty_link.hpp"
#include "common/service.hpp"
#include "runtime/loop_stats.hpp"
#include "sim/stages.hpp"

using namespace blf;

int main(int argc, char** argv) {
  svc::Service s(svc::ServiceId::kMixer, argc, argv);
  if (!s.ok()) return s.exit_code();
  return svc::run(s, [&]() -> nlohmann::json {
    MixerStage stage(s.scenario());
    const Scenario& sc = s.scenario();
    auto in = s.reader<msg::ThrustTorque>();
    auto out = s.writer<msg::RotorCommand>();
    s.wait_for(
        [&] { return in->matched_writers() > 0 && out->matched_readers() > s.recorder_readers(); },
        "attitude_control (ThrustTorque) and plant_sim (RotorCommand)");
    s.mark_ready();
    runtime::Samples input_age;
    long saturated = 0, handled = 0;
    svc::FaultyLink<msg::ThrustTorque> link(s, "ThrustTorque");
    msg::ThrustTorque tt, held;
    bool have_held = false;
    msg::RotorCommand cmd;
    cmd.vehicle_id = s.vehicle_id();
    auto deliver = [&](std::int64_t now_ns) {
      link.deliver(now_ns, [&](const msg::ThrustTorque& m) {
        held = m;
        have_held = true;
      });
    };
    // At time t [s] of plant step `step`, on the delivered thrust and torque.
    auto mix_and_publish = [&](double t, std::uint64_t step) {
      const Wrench w{held.thrust_N, svc::vec3(held.torque_N_m)};
      const MixerOutput m = stage.update(t, have_held ? &w : nullptr, held.stamp.sim_time_s);
      s.update_failsafe(stage.failsafe().state(), t);
      cmd.stamp = have_held ? held.stamp : tt.stamp;
      cmd.stamp.sim_step = step;
      cmd.stamp.writer_seq = static_cast<std::uint64_t>(handled++);
      cmd.rotor_speed_rad_s = svc::arr4(m.rotor_speed_rad_s);
      cmd.saturated = m.saturated;
      saturated += m.saturated ? 1 : 0;
      out->write(cmd);
    };
    const auto timeout = std::chrono::nanoseconds(
        static_cast<std::int64_t>(sc.failsafe.mixer_input_timeout_s * 1e9));
    std::int64_t last_input_ns = 0;
    while (!runtime::stop_requested() && !s.plant_finished()) {
      const bool woke = in->wait(s.lockstep() ? std::chrono::nanoseconds(50'000'000) : timeout);
      if (!woke) {
        // Real time: the input stopped. Keep commanding (the failsafe) from the last one's time
        // advanced by the wall clock, at the timeout's rate.
        if (!s.lockstep() && last_input_ns > 0 && !s.plant_finished()) {
          deliver(runtime::monotonic_ns());
          const double t = step_time(static_cast<long long>(tt.stamp.sim_step), sc.rates.plant_hz) +
                           static_cast<double>(runtime::monotonic_ns() - last_input_ns) * 1e-9;
          mix_and_publish(t, tt.stamp.sim_step);
        }
        s.heartbeat(cmd.stamp.sim_step);
        continue;
      }
      while (in->take(tt)) {
        last_input_ns = runtime::monotonic_ns();
        link.push(tt);
        deliver(link.now_ns(tt.stamp.sim_step));
        mix_and_publish(step_time(static_cast<long long>(tt.stamp.sim_step), sc.rates.plant_hz),
                        tt.stamp.sim_step);
        if (!s.lockstep()) input_age.add(runtime::monotonic_ns() - held.stamp.state_wall_time_ns);
      }
      s.heartbeat(cmd.stamp.sim_step);
    }
    nlohmann::json j = {{"commands", handled},
                        {"saturated", saturated},
                        {"input_age_ms", {{"ThrustTorque", input_age.summary_ms()}}},
                        {"failsafe", failsafe_to_json(stage.failsafe())}};
    link.report(j);
    return j;
  });
}
