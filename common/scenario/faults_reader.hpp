#pragma once
// Internal to the scenario loader: the `faults` and `failsafe` blocks (docs/faults.md).
#include "scenario/scenario.hpp"
#include "scenario/yaml_reader.hpp"

namespace blf::scenario_detail {

fault::FaultConfig read_faults(const Value& v);
FailsafeConfig read_failsafe(const Value& v);

}  // namespace blf::scenario_detail
