#pragma once
// Internal to the scenario loader: a checked reader over a yaml-cpp tree. Every value carries
// its dotted key path ("obstacles[2].safety_radius_m"), so that any problem becomes a
// ScenarioError naming the file and the key. A map is opened with the list of keys it allows;
// unknown and duplicate keys are rejected there, before any value is read.
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "model/types.hpp"
#include "scenario/range.hpp"

namespace blf::scenario_detail {

class Map;

// One node of the document and where it is.
class Value {
 public:
  Value(YAML::Node node, std::string path, std::string origin);

  const std::string& path() const { return path_; }
  const std::string& origin() const { return origin_; }
  bool is_null() const { return !node_.IsDefined() || node_.IsNull(); }
  bool is_map() const { return node_.IsMap(); }

  // Throws ScenarioError(origin, path, problem). The root's path reads "<root>".
  [[noreturn]] void fail(const std::string& problem) const;

  // A map whose keys must all be in `allowed`.
  Map map(std::initializer_list<std::string_view> allowed) const;
  Map map(const std::vector<std::string_view>& allowed) const;
  std::vector<Value> list() const;

  double number(const Range& r = {}) const;
  long long integer(long long min, long long max) const;
  std::uint64_t unsigned_integer() const;
  bool boolean() const;
  std::string string() const;
  // One of `options`, as written.
  std::string choice(std::initializer_list<std::string_view> options) const;
  // Exactly three numbers; each must lie in `r` (an element's error names "key[i]").
  Vec3 vec3(const Range& r = {}) const;
  // Three diagonal entries, or a 3x3 list of lists (rows). Symmetry etc. is the caller's.
  Mat3 mat3() const;

 private:
  Value element(std::size_t i) const;
  std::string describe() const;  // what the node is, for "expected X (got Y)"
  const std::string& plain_scalar(const char* expected) const;

  YAML::Node node_;
  std::string path_;
  std::string origin_;
};

// A map node whose keys have been checked against the allowed set.
class Map {
 public:
  bool has(std::string_view key) const;
  Value at(std::string_view key) const;  // required: "required key missing" if absent
  std::optional<Value> find(std::string_view key) const;
  const Value& self() const { return self_; }

  // Optional keys: `out` keeps its default when the key is absent.
  void get(std::string_view key, double& out, const Range& r = {}) const;
  void get(std::string_view key, bool& out) const;
  void get(std::string_view key, Vec3& out, const Range& r = {}) const;

 private:
  friend class Value;
  Map(Value self, YAML::Node node, std::vector<std::string_view> allowed);
  void check_allowed(std::string_view key) const;

  Value self_;
  YAML::Node node_;
  std::vector<std::string_view> allowed_;
};

// Applies one "dotted.key=yaml-value" override to `root` (see load_scenario). Missing map keys
// are created; list indices ("obstacles.2.x" or "obstacles[2].x") must exist.
void apply_override(YAML::Node& root, const std::string& spec, const std::string& origin);

}  // namespace blf::scenario_detail
