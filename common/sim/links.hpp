#pragma once
// The seven data links of the system as the in-process runner sees them, each through its
// scenario faults (docs/faults.md). A message carries the simulated time of the state it derives
// from; a consumer holds the latest message its link has delivered (zero-order hold).
#include <string>
#include <vector>

#include "fault/faulty_input.hpp"
#include "scenario/scenario.hpp"
#include "sim/stages.hpp"

namespace blf {

template <class T>
struct Stamped {
  T value;
  double t_s;  // simulated time of the state it derives from
};

template <class T>
struct Indexed {
  std::size_t index;
  T value;
};

struct LinkReport {
  std::string topic;
  std::string reader;
  fault::FaultCounters counters;
};

template <class T>
fault::FaultyInput<Stamped<T>> make_input(const Scenario& s, const char* topic,
                                          const char* reader) {
  return fault::FaultyInput<Stamped<T>>(fault::find_link(s.faults, topic, reader), s.faults.seed,
                                        std::string(topic) + ">" + reader);
}

struct InProcessLinks {
  explicit InProcessLinks(const Scenario& s)
      : state_to_position(make_input<QuadState>(s, "VehicleState", "position_control")),
        state_to_attitude(make_input<QuadState>(s, "VehicleState", "attitude_control")),
        truth_to_perception(make_input<Indexed<ObstacleSample>>(s, "ObstacleTruth", "perception")),
        tracks_to_position(
            make_input<Indexed<TrackEstimate>>(s, "ObstacleTrack", "position_control")),
        setpoint_to_attitude(
            make_input<AttitudeSetpoint>(s, "AttitudeSetpoint", "attitude_control")),
        wrench_to_mixer(make_input<Wrench>(s, "ThrustTorque", "mixer")),
        rotors_to_plant(make_input<Vec4>(s, "RotorCommand", "plant_sim")) {}

  fault::FaultyInput<Stamped<QuadState>> state_to_position;
  fault::FaultyInput<Stamped<QuadState>> state_to_attitude;
  // Keyed by the obstacle's scenario index; t_s is the measurement time.
  fault::FaultyInput<Stamped<Indexed<ObstacleSample>>> truth_to_perception;
  fault::FaultyInput<Stamped<Indexed<TrackEstimate>>> tracks_to_position;
  fault::FaultyInput<Stamped<AttitudeSetpoint>> setpoint_to_attitude;
  fault::FaultyInput<Stamped<Wrench>> wrench_to_mixer;
  fault::FaultyInput<Stamped<Vec4>> rotors_to_plant;

  // The links that have faults configured, with their counters.
  std::vector<LinkReport> report() const {
    std::vector<LinkReport> out;
    auto add = [&](const auto& in, const char* topic, const char* reader) {
      if (in.faulty()) out.push_back({topic, reader, in.channel()->counters()});
    };
    add(state_to_position, "VehicleState", "position_control");
    add(state_to_attitude, "VehicleState", "attitude_control");
    add(truth_to_perception, "ObstacleTruth", "perception");
    add(tracks_to_position, "ObstacleTrack", "position_control");
    add(setpoint_to_attitude, "AttitudeSetpoint", "attitude_control");
    add(wrench_to_mixer, "ThrustTorque", "mixer");
    add(rotors_to_plant, "RotorCommand", "plant_sim");
    return out;
  }
};

}  // namespace blf
