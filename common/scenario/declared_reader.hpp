#pragma once
// Reads a declared section (scenario/params.hpp) of a scenario file: the keys, ranges and
// defaults come from its declaration. Private to the loader.
#include <initializer_list>
#include <string_view>
#include <vector>

#include "scenario/params.hpp"
#include "scenario/yaml_reader.hpp"

namespace blf::scenario_detail {

// enabled: auto | true | false; auto leaves the optional unset.
inline std::optional<bool> read_auto_bool(const Value& v) {
  const std::string mode = v.choice({"auto", "true", "false"});
  return mode == "auto" ? std::nullopt : std::optional<bool>(mode == "true");
}

// Reads every declared key of `v` into `out` (absent keys keep out's values) and returns the map
// for the caller's `other_keys`, which the section also allows.
template <class T>
Map read_declared(const Value& v, const ParamSet<T>& set, T& out,
                  std::initializer_list<std::string_view> other_keys = {}) {
  std::vector<std::string_view> keys(other_keys);
  for (const Param<T>& p : set.params) keys.push_back(p.key);
  const Map m = v.map(keys);
  for (const Param<T>& p : set.params) {
    if (const auto* d = std::get_if<double T::*>(&p.field)) {
      m.get(p.key, out.**d, p.range);
    } else if (const auto* b = std::get_if<bool T::*>(&p.field)) {
      m.get(p.key, out.**b);
    } else if (auto e = m.find(p.key)) {
      out.*std::get<std::optional<bool> T::*>(p.field) = read_auto_bool(*e);
    }
  }
  return m;
}

}  // namespace blf::scenario_detail
