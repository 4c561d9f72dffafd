#pragma once
// QoS, defined once per topic; both backends read this table (docs/qos.md explains each choice).
#include <chrono>
#include <optional>
#include <string>

namespace blf::bus {

enum class TopicId : int;

enum class TimingMode : unsigned char { kLockstep = 0, kRealTime = 1 };

struct QosProfile {
  bool reliable = true;
  int history_depth = 1;         // KEEP_LAST depth
  bool transient_local = false;  // late joiners get the last `history_depth` samples
  // Real-time mode only: the longest gap between samples a reader accepts before it reports a
  // missed deadline; also the writer's offered deadline. Unset in lockstep.
  std::optional<std::chrono::nanoseconds> deadline;
  // AUTOMATIC liveliness lease; unset means infinite.
  std::optional<std::chrono::nanoseconds> liveliness_lease;
  // The endpoint's USER_DATA (empty: none). ROS 2 Jazzy puts "typehash=RIHS01_<hex>;" there.
  std::string user_data;
};

struct TopicRates {
  double plant_hz = 1000.0;
  double attitude_hz = 1000.0;
  double position_hz = 200.0;
  double perception_hz = 50.0;
};

QosProfile qos_for(TopicId topic, TimingMode mode, const TopicRates& rates);

}  // namespace blf::bus
