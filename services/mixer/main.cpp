// mixer: ThrustTorque -> RotorCommand, the inverse of (1) with saturation priority, on every
// sample as it arrives (both timing modes).
#include "common/convert.hpp"
#include "common/service.hpp"
#include "runtime/loop_stats.hpp"
#include "sim/stages.hpp"

using namespace blf;

int main(int argc, char** argv) {
  svc::Service s(svc::ServiceId::kMixer, argc, argv);
  if (!s.ok()) return s.exit_code();
  return svc::run(s, [&]() -> nlohmann::json {
    const MixerStage stage(s.scenario());
    auto in = s.reader<msg::ThrustTorque>();
    auto out = s.writer<msg::RotorCommand>();
    s.wait_for(
        [&] { return in->matched_writers() > 0 && out->matched_readers() > s.recorder_readers(); },
        "attitude_control (ThrustTorque) and plant_sim (RotorCommand)");
    s.mark_ready();
    runtime::Samples input_age;
    long saturated = 0, handled = 0;
    msg::ThrustTorque tt;
    msg::RotorCommand cmd;
    cmd.vehicle_id = s.vehicle_id();
    while (!runtime::stop_requested() && !s.plant_finished()) {
      if (!in->wait(std::chrono::milliseconds(50))) {
        s.heartbeat(cmd.stamp.sim_step);
        continue;
      }
      while (in->take(tt)) {
        const MixerOutput m = stage.update({tt.thrust_N, svc::vec3(tt.torque_N_m)});
        cmd.stamp = tt.stamp;
        cmd.stamp.writer_seq = static_cast<std::uint64_t>(handled++);
        cmd.rotor_speed_rad_s = svc::arr4(m.rotor_speed_rad_s);
        cmd.saturated = m.saturated;
        saturated += m.saturated ? 1 : 0;
        out->write(cmd);
        if (!s.lockstep()) input_age.add(runtime::monotonic_ns() - tt.stamp.state_wall_time_ns);
      }
      s.heartbeat(cmd.stamp.sim_step);
    }
    return nlohmann::json({{"commands", handled},
                           {"saturated", saturated},
                           {"input_age_ms", {{"ThrustTorque", input_age.summary_ms()}}}});
  });
}
