// ros2_mirror: the flight as ROS 2 sees topics (docs/ros2.md). A tool outside the control loop:
// it reads VehicleState, ObstacleTruth and ControllerDiagnostics and republishes, at --rate-hz
// of flight time (lockstep) or of wall time (real time), on
//   rt/blf/odom       nav_msgs/msg/Odometry
//   rt/blf/pose       geometry_msgs/msg/PoseStamped
//   rt/blf/obstacles  visualization_msgs/msg/MarkerArray  (a sphere of diameter 2 R_i each)
// as a ROS 2 node would write them: DDS types pkg::msg::dds_::Type_, unkeyed, plain CDR, the
// default ROS 2 QoS (reliable, volatile, keep last 10) and the Jazzy type hash in USER_DATA. A
// ROS 2 machine on the same domain sees them as /blf/odom, ... (`ros2 topic echo /blf/odom`).
// Stamps are simulated time in lockstep (as use_sim_time), CLOCK_REALTIME in real time.
// With no ROS 2 reader it reads nothing: its DDS readers are made when the first one matches.
#include <cmath>
#include <ctime>
#include <map>
#include <thread>

#include "common/ros2_types.hpp"
#include "common/service.hpp"

using namespace blf;

namespace {

struct Out {
  std::unique_ptr<bus::RawCdrWriter> writer;
  std::uint64_t published = 0;
  int matched_max = 0;
};

std::uint64_t realtime_ns() {
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1'000'000'000u +
         static_cast<std::uint64_t>(now.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  double rate_hz = 50.0;
  int wait_readers = 0;
  std::string frame = "world", prefix = "rt/blf/";
  svc::Service s("ros2_mirror", argc, argv, [&](CLI::App& app) {
    app.add_option("--rate-hz", rate_hz, "Republishing rate, in flight time [Hz]")
        ->capture_default_str()
        ->check(CLI::Range(1.0, 1000.0));
    app.add_option("--frame", frame, "frame_id of the world frame (z up)")->capture_default_str();
    app.add_option("--wait-readers", wait_readers,
                   "Be ready only once each topic has this many readers (within the input "
                   "timeout)")
        ->capture_default_str()
        ->check(CLI::Range(0, 64));
  });
  if (!s.ok()) return s.exit_code();
  try {
    // ROS 2's default QoS profile for topics: reliable, volatile, keep last 10.
    auto ros_qos = [](const char* type) {
      bus::QosProfile q;
      q.reliable = true;
      q.history_depth = 10;
      q.user_data = "typehash=" + ros2::type_hash(type) + ";";
      return q;
    };
    auto& pp = s.participant();
    std::map<std::string, Out> out;
    out["odom"].writer = pp.make_foreign_writer(bus::ForeignType::kRos2Odometry, prefix + "odom",
                                                ros_qos(ros2::kOdometry));
    out["pose"].writer = pp.make_foreign_writer(bus::ForeignType::kRos2PoseStamped, prefix + "pose",
                                                ros_qos(ros2::kPoseStamped));
    out["obstacles"].writer = pp.make_foreign_writer(
        bus::ForeignType::kRos2MarkerArray, prefix + "obstacles", ros_qos(ros2::kMarkerArray));
    // Deep readers, as the recorder's: a lockstep burst never overflows them.
    auto deep = [&](bus::TopicId t) {
      bus::QosProfile q = s.qos(t);
      q.history_depth = std::max(q.history_depth, 4096);
      return q;
    };
    std::unique_ptr<bus::Reader<msg::VehicleState>> state_in;
    std::unique_ptr<bus::Reader<msg::ObstacleTruth>> truth_in;
    std::unique_ptr<bus::Reader<msg::ControllerDiagnostics>> diag_in;
    auto watched = [&] {
      for (const auto& [name, o] : out) {
        if (o.writer->matched_readers() > 0) return true;
      }
      return false;
    };
    auto open = [&] {
      state_in =
          std::make_unique<bus::Reader<msg::VehicleState>>(pp, deep(bus::TopicId::kVehicleState));
      truth_in =
          std::make_unique<bus::Reader<msg::ObstacleTruth>>(pp, deep(bus::TopicId::kObstacleTruth));
      diag_in = std::make_unique<bus::Reader<msg::ControllerDiagnostics>>(
          pp, deep(bus::TopicId::kControllerDiagnostics));
    };
    // The scenario's obstacles, in its order (ControllerDiagnostics' arrays follow it).
    std::vector<ros2::Sphere> spheres;
    std::map<std::uint32_t, std::size_t> index;
    for (const ObstacleConfig& o : s.scenario().obstacles) {
      index[static_cast<std::uint32_t>(o.id)] = spheres.size();
      spheres.push_back(
          {static_cast<std::uint32_t>(o.id),
           {o.initial_position_m.x(), o.initial_position_m.y(), o.initial_position_m.z()},
           o.bound.radius_m});
    }
    s.wait_for(
        [&] {
          for (const auto& [name, o] : out) {
            if (o.writer->matched_readers() < wait_readers) return false;
          }
          return true;
        },
        std::to_string(wait_readers) + " ROS 2 readers on each topic (--wait-readers)");
    if (watched()) {
      open();
      // Waited-for readers see the flight from step 0: the flight's writers first.
      s.wait_for([&] { return state_in->matched_writers() > 0 && truth_in->matched_writers() > 0; },
                 "the plant's VehicleState and ObstacleTruth");
    }
    s.mark_ready();

    const bool sim_time = s.lockstep();
    const double period_s = 1.0 / rate_hz;
    msg::VehicleState state{};
    bool have_state = false;
    double next_s = 0.0;
    std::int64_t next_wall = 0;
    auto publish = [&](Out& o, const std::vector<std::uint8_t>& cdr) {
      o.writer->write(cdr);
      ++o.published;
      o.matched_max = std::max(o.matched_max, o.writer->matched_readers());
    };
    auto mirror = [&] {
      const std::uint64_t stamp =
          sim_time ? static_cast<std::uint64_t>(std::llround(state.stamp.sim_time_s * 1e9))
                   : realtime_ns();
      publish(out["odom"], ros2::encode_odometry(state, stamp, frame));
      publish(out["pose"], ros2::encode_pose_stamped(state, stamp, frame));
      publish(out["obstacles"], ros2::encode_spheres(spheres, stamp, frame));
    };
    std::int64_t finished_at = 0, last_sample = runtime::monotonic_ns();
    while (!runtime::stop_requested()) {
      if (!state_in) {  // nobody watching yet
        if (watched()) open();
        if (finished_at == 0 && s.plant_finished()) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        s.heartbeat(0);
        continue;
      }
      bool any = false;
      msg::ObstacleTruth t;
      while (truth_in->take(t)) {
        any = true;
        if (auto it = index.find(t.obstacle_id); it != index.end())
          spheres[it->second].position_m = t.position_m;
      }
      msg::ControllerDiagnostics d;
      while (diag_in->take(d)) {
        any = true;
        for (std::size_t i = 0; i < spheres.size() && i < d.obstacle_count; ++i)
          spheres[i].radius_m = d.safety_radius_m[i];
      }
      msg::VehicleState v;
      while (state_in->take(v)) {
        any = true;
        if (!have_state || v.stamp.sim_time_s >= state.stamp.sim_time_s) state = v;
        have_state = true;
        // Lockstep: every period of flight time, from the state at that time.
        if (sim_time && state.stamp.sim_time_s + 1e-9 >= next_s) {
          mirror();
          next_s = state.stamp.sim_time_s + period_s;
        }
      }
      const std::int64_t now = runtime::monotonic_ns();
      if (!sim_time && have_state && now >= next_wall) {
        mirror();
        next_wall = now + static_cast<std::int64_t>(period_s * 1e9);
      }
      if (any) last_sample = now;
      if (finished_at == 0 && s.plant_finished()) finished_at = now;
      if (finished_at != 0 && now - last_sample > 300'000'000) break;
      if (!any) state_in->wait(std::chrono::milliseconds(1));
      s.heartbeat(0);
    }
    // Reliable: what was written reaches the readers matched now before the writers go.
    for (auto& [name, o] : out) o.writer->wait_acknowledged(std::chrono::seconds(2));
    nlohmann::json stats = nlohmann::json::object();
    for (const auto& [name, o] : out) {
      stats[prefix + name] = {{"published", o.published}, {"matched_readers_max", o.matched_max}};
    }
    spdlog::info("mirrored {} states to ROS 2", out["odom"].published);
    s.set_state(svc::ServiceState::kFinished);
    s.write_stats({{"topics", stats},
                   {"rate_hz", rate_hz},
                   {"frame", frame},
                   {"read_the_flight", state_in != nullptr}});  // false: no ROS 2 reader came
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    s.set_state(svc::ServiceState::kFailed);
    return 1;
  }
}
