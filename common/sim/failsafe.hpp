#pragma once
// Failsafe states of the consumers (docs/faults.md) and a log of their transitions. The code of
// each state is what ServiceStatus.failsafe carries.
#include <cstdint>
#include <string>
#include <vector>

namespace blf {

enum class FailsafeState : std::uint8_t {
  kNone = 0,
  kLevelHover = 1,   // attitude_control: stale setpoint, level at hover thrust
  kDescend = 2,      // attitude_control: still stale, descend at a bounded rate
  kMixerHover = 3,   // mixer: stale thrust/torque, hover thrust and zero torque
  kMotorsOff = 4,    // mixer: still stale, rotors stopped (when configured); plant_sim: no command
  kTrackHold = 5,    // position_control: a track older than its limit, hold position
  kCommandHold = 6,  // plant_sim: no new command for its timeout, the last one held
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
  // Returns true if the state changed. `startup`: the consumer has had no input yet and is
  // still within its timeout (waiting at start, recorded but not an activation); once the
  // timeout passes without input, the same state counts as an activation.
  bool set(double t_s, FailsafeState s, bool startup = false) {
    const bool count =
        s != FailsafeState::kNone && !startup && (state_ == FailsafeState::kNone || in_startup_);
    if (count) ++activations_;
    if (s == FailsafeState::kNone || !startup) in_startup_ = false;
    if (startup) in_startup_ = true;
    if (s == state_) return false;
    transitions_.push_back({t_s, state_, s});
    state_ = s;
    return true;
  }
  FailsafeState state() const { return state_; }
  // Entries into a non-nominal state, the wait for a first input within its timeout excepted.
  long activations() const { return activations_; }
  const std::vector<FailsafeTransition>& transitions() const { return transitions_; }

 private:
  FailsafeState state_ = FailsafeState::kNone;
  long activations_ = 0;
  bool in_startup_ = false;
  std::vector<FailsafeTransition> transitions_;
};

}  // namespace blf
