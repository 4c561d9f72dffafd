#pragma once
// The allowed interval of a number in a scenario file, as the loader checks it and the docs
// state it.
#include <limits>
#include <string>

namespace blf::scenario_detail {

// An interval of allowed numbers; the default allows every finite number.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  bool contains(double x) const;
  std::string describe() const;  // "> 0", ">= 0", "in (0, 1)", ...
};

inline Range any_finite() {
  return {};
}
inline Range gt(double lo) {
  return {lo, std::numeric_limits<double>::infinity(), true, false};
}
inline Range ge(double lo) {
  return {lo, std::numeric_limits<double>::infinity(), false, false};
}
inline Range interval(double lo, bool lo_open, double hi, bool hi_open) {
  return {lo, hi, lo_open, hi_open};
}

// Shortest decimal form that round-trips for typical inputs ("0.1", "1e-05", "-1").
std::string format_number(double x);

}  // namespace blf::scenario_detail
