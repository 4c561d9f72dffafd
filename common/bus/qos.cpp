#include "bus/qos.hpp"

#include <cmath>

#include "bus/bus.hpp"

namespace blf::bus {
namespace {

using std::chrono::nanoseconds;

nanoseconds periods(double hz, double n) {
  return nanoseconds(static_cast<long long>(std::llround(n * 1e9 / hz)));
}

// Lockstep: every sample matters (the consumer waits for the one due), so reliable with a
// history deep enough to cover how far a consumer can lag: at most one perception period
// (20 plant steps at the defaults), and a recorder stalled for a chunk write: 1024 samples are
// 0.3-0.7 s of lockstep traffic.
constexpr int kLockstepDepth = 1024;
constexpr auto kLease = std::chrono::seconds(2);

}  // namespace

QosProfile qos_for(TopicId topic, TimingMode mode, const TopicRates& r) {
  const bool lockstep = mode == TimingMode::kLockstep;
  QosProfile q;
  q.liveliness_lease = kLease;
  // Streams: real-time loops use the latest sample (zero-order hold), so a late retransmission
  // is worthless; best effort, depth 1, deadline of 3 periods (2 samples missed in a row).
  auto stream = [&](double hz) {
    q.reliable = lockstep;
    q.history_depth = lockstep ? kLockstepDepth : 1;
    if (!lockstep) q.deadline = periods(hz, 3.0);
  };
  switch (topic) {
    case TopicId::kVehicleState:
    case TopicId::kSensorReadings:
    case TopicId::kStateEstimate:
      stream(r.plant_hz);
      break;
    case TopicId::kAttitudeSetpoint:
      stream(r.position_hz);
      break;
    case TopicId::kThrustTorque:
    case TopicId::kRotorCommand:
      stream(r.attitude_hz);
      break;
    case TopicId::kObstacleTruth:
    case TopicId::kObstacleTrack:
      // Keyed per obstacle: KEEP_LAST applies per instance. Reliable in both modes: a track
      // arrives at only 20-50 Hz and the controller predicts it forward between updates.
      stream(r.perception_hz);
      q.reliable = true;
      break;
    case TopicId::kControllerDiagnostics:
    case TopicId::kBarrierClearance:
      stream(r.position_hz);
      q.reliable = true;  // diagnostics, for recording: nothing lost
      q.history_depth = kLockstepDepth;
      break;
    case TopicId::kNavigationGoal:
    case TopicId::kServiceStatus:
      // State, not streams: reliable and transient-local, so a late or restarted service gets
      // the current goal and every peer's last status.
      q.reliable = true;
      q.history_depth = 1;
      q.transient_local = true;
      break;
  }
  return q;
}

}  // namespace blf::bus
