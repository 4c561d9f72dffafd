#pragma once
// The JSON every run reports (metrics.json, <service>.json): one writer for in-process and
// distributed runs, so that the two can be compared key by key.
#include <nlohmann/json.hpp>
#include <string>

#include "fault/fault_model.hpp"
#include "scenario/scenario.hpp"
#include "sim/failsafe.hpp"
#include "sim/metrics.hpp"
#include "sim/stages.hpp"

namespace blf {

// metrics.json; `mode` is "inprocess", "lockstep" or "realtime".
nlohmann::json metrics_to_json(const Scenario& s, const RunMetrics& m, double wall_time_s,
                               const std::string& mode);
// One link's injected-fault counters, as metrics.json reports them under "faults".
nlohmann::json fault_counters_to_json(const fault::FaultCounters& c);
// One consumer's failsafe history, as metrics.json reports it under "failsafe".
nlohmann::json failsafe_to_json(const FailsafeLog& log);
// The safety filter's counters (docs/safety_filter.md); {"enabled": false} when it is off.
nlohmann::json safety_filter_to_json(const PositionStage& stage);

}  // namespace blf
