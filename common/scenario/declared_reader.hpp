#pragma once
// Reads declared sections (scenario/params.hpp) of a scenario file: the keys, types, ranges and
// defaults come from their declarations. Private to the loader.
#include <initializer_list>
#include <optional>
#include <string_view>
#include <vector>

#include "scenario/params.hpp"
#include "scenario/yaml_reader.hpp"

namespace blf::scenario_detail {

// enabled: auto | true | false; auto leaves the optional unset.
std::optional<bool> read_auto_bool(const Value& v);
// A 3x3 matrix, symmetric and positive definite (strict) or positive semi-definite.
Mat3 read_covariance_like(const Value& v, bool strict);
// An integer within `r` (and within int).
int read_int(const Value& v, const Range& r);

// Reads each declared key of `set` present in `m` into `out`; absent keys keep out's values, and
// an absent required key is an error.
template <class T>
void read_keys(const Map& m, const ParamSet<T>& set, T& out) {
  for (const Param<T>& p : set.params) {
    const std::optional<Value> v = p.required ? std::optional<Value>(m.at(p.key)) : m.find(p.key);
    if (!v) continue;
    std::visit(
        [&](const auto& field) {
          using F = std::remove_cvref_t<decltype(field)>;
          if constexpr (std::is_same_v<F, double T::*>) {
            out.*field = v->number(p.range) * p.scale;
          } else if constexpr (std::is_same_v<F, int T::*>) {
            out.*field = read_int(*v, p.range);
          } else if constexpr (std::is_same_v<F, bool T::*>) {
            out.*field = v->boolean();
          } else if constexpr (std::is_same_v<F, std::optional<bool> T::*>) {
            out.*field = read_auto_bool(*v);
          } else if constexpr (std::is_same_v<F, Vec3 T::*>) {
            out.*field = v->vec3(p.range) * p.scale;
          } else if constexpr (std::is_same_v<F, MatrixField<T>>) {
            out.*(field.field) =
                read_covariance_like(*v, field.kind == MatrixKind::kPositiveDefinite);
          } else {
            field.read(*v, out);
          }
        },
        p.field);
  }
}

// Opens `v` as a map that allows the keys of every set, then `other_keys` (sub-sections).
template <class... T>
Map open_declared(const Value& v, std::initializer_list<std::string_view> other_keys,
                  const ParamSet<T>&... sets) {
  std::vector<std::string_view> keys;
  (
      [&] {
        for (const auto& p : sets.params) keys.push_back(p.key);
      }(),
      ...);
  keys.insert(keys.end(), other_keys.begin(), other_keys.end());
  return v.map(keys);
}

// One set: opens the map, reads it into `out` and returns the map for the other keys.
template <class T>
Map read_declared(const Value& v, const ParamSet<T>& set, T& out,
                  std::initializer_list<std::string_view> other_keys = {}) {
  const Map m = open_declared(v, other_keys, set);
  read_keys(m, set, out);
  return m;
}

}  // namespace blf::scenario_detail
