#pragma once
// Failsafe states of the consumers (docs/faults.md) and a log of their transitions. The code of
// each state is what ServiceStatus.failsafe carries.
#include <cstdint>
#include <string>
#include <vector>

namespace blf {

enum class FailsafeState : std::uint8_t {
  kNone = 0,
  kLevelHover = 1,  // attitude_control: stale setpoint, level at hover thrust
  kDescend = 2,     // attitude_control: still stale, descend at a bounded rate
  kMixerHover = 3,  // mixer: stale thrust/torque, hover thrust and zero torque
  kMotorsOff = 4,   // mixer: still stale, rotors stopped (when configured)
  kTrackHold = 5,   // position_control: a track older than its limit, hold position
};
const char* failsafe_name(FailsafeState s);

struct FailsafeTransition {
  double t_s;
  FailsafeState from;
  FailsafeState to;
};

// The state of one consumer over a run; records every change.
class FailsafeLog {
 public:
  // Returns true if the state changed.
  bool set(double t_s, FailsafeState s) {
    if (s == FailsafeState::kNone) nominal_seen_ = true;
    if (s == state_) return false;
    transitions_.push_back({t_s, state_, s});
    // Waiting for the first input at start is recorded, not counted as an activation.
    if (state_ == FailsafeState::kNone && nominal_seen_) ++activations_;
    state_ = s;
    return true;
  }
  FailsafeState state() const { return state_; }
  // Entries into a non-nominal state after the consumer had once run nominally.
  long activations() const { return activations_; }
  const std::vector<FailsafeTransition>& transitions() const { return transitions_; }

 private:
  FailsafeState state_ = FailsafeState::kNone;
  long activations_ = 0;
  bool nominal_seen_ = false;
  std::vector<FailsafeTransition> transitions_;
};

}  // namespace blf
