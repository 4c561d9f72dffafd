#pragma once
// What a reader accepts (docs/faults.md, "Validated inputs"): every sample is checked before it
// reaches a node's links, in both executors, so that a writer with bad values, or a second
// writer on the domain, cannot put NaN, an impossible rotor speed or a stamp from the future into
// a controller. A rejected sample is dropped and counted; inputs that keep failing go stale and
// the consumer's failsafe takes over. Pure: messages in, a verdict out.
#include <array>
#include <cstdint>
#include <string_view>

#include <nlohmann/json.hpp>

#include "messages.hpp"
#include "scenario/scenario.hpp"

namespace blf::node {

enum class Rejection : std::uint8_t {
  kNone,
  kNotFinite,       // a NaN or an infinity in any field
  kOutOfRange,      // a value outside its documented bounds (InputLimits, idl/blf_msgs.idl)
  kStampBackwards,  // older than a sample already accepted from the same instance
  kStampWindow,     // beyond the stamp window ahead of the reader, or inconsistent in itself
};
inline constexpr std::size_t kRejectionKinds = 5;
std::string_view rejection_name(Rejection r);  // "not_finite", ...

inline constexpr double kRotorSpeedCap_rad_s = 1e5;  // ~10^6 rpm: no rotor spins faster

struct InputLimits {
  double plant_hz = 1000.0;
  // |omega| bound [rad/s]: the vehicle's omega_max when it has one, else kRotorSpeedCap_rad_s.
  double rotor_speed_max_rad_s = kRotorSpeedCap_rad_s;
  // How far ahead of the reader's own step a stamp may be [s]; also the step a rogue can jump.
  double stamp_window_s = 1.0;
  // The run's last step: no stamp lies beyond it (and the window), whoever the reader is.
  long long run_steps = 1LL << 40;
};
InputLimits input_limits(const Scenario& s);

// The content of one sample: finiteness and ranges (a stamp's time of origin is >= 0).
Rejection check_content(const msg::VehicleState& m, const InputLimits& l);
Rejection check_content(const msg::SensorReadings& m, const InputLimits& l);
Rejection check_content(const msg::StateEstimate& m, const InputLimits& l);
Rejection check_content(const msg::ObstacleTruth& m, const InputLimits& l);
Rejection check_content(const msg::ObstacleTrack& m, const InputLimits& l);
Rejection check_content(const msg::NavigationGoal& m, const InputLimits& l);
Rejection check_content(const msg::AttitudeSetpoint& m, const InputLimits& l);
Rejection check_content(const msg::ThrustTorque& m, const InputLimits& l);
Rejection check_content(const msg::RotorCommand& m, const InputLimits& l);
Rejection check_content(const msg::ControllerDiagnostics& m, const InputLimits& l);
Rejection check_content(const msg::BarrierClearance& m, const InputLimits& l);

// The stamp against what the reader has: `last_step` the newest accepted step of the same
// instance (-1: none yet), `reader_step` the step the reader has reached or knows the run to be
// at most at (-1: unknown, a reader restarted mid-flight; then only the run's length bounds it).
Rejection check_stamp(const msg::Provenance& stamp, long long last_step, long long reader_step,
                      const InputLimits& l);

// Counts per topic and reason.
class RejectionCounts {
 public:
  void add(std::size_t topic, Rejection r) { ++n_[topic][static_cast<std::size_t>(r)]; }
  long count(std::size_t topic, Rejection r) const {
    return n_[topic][static_cast<std::size_t>(r)];
  }
  long total() const;
  void merge(const RejectionCounts& o);

 private:
  std::array<std::array<long, kRejectionKinds>, 16> n_{};
};

// {"TOPIC": {"REASON": n, ...}, ...} with the non-zero counts only (metrics.json
// "rejected_samples").
nlohmann::json rejections_to_json(const RejectionCounts& c);

}  // namespace blf::node
