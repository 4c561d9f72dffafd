#include "scenario/declared_reader.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

namespace blf::scenario_detail {

std::optional<bool> read_auto_bool(const Value& v) {
  const std::string mode = v.choice({"auto", "true", "false"});
  return mode == "auto" ? std::nullopt : std::optional<bool>(mode == "true");
}

Mat3 read_covariance_like(const Value& v, bool strict) {
  const Mat3 m = v.mat3();
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      if (std::abs(m(i, j) - m(j, i)) > 1e-12 * scale) {
        v.fail("must be symmetric (entry [" + std::to_string(i) + "][" + std::to_string(j) +
               "] = " + format_number(m(i, j)) + " but [" + std::to_string(j) + "][" +
               std::to_string(i) + "] = " + format_number(m(j, i)) + ")");
      }
    }
  }
  const double min_eig = Eigen::SelfAdjointEigenSolver<Mat3>(m).eigenvalues().minCoeff();
  if (strict && !(min_eig > 0.0)) {
    v.fail("must be positive definite (smallest eigenvalue " + format_number(min_eig) + ")");
  }
  if (!strict && min_eig < -1e-12 * scale) {
    v.fail("must be positive semi-definite (smallest eigenvalue " + format_number(min_eig) + ")");
  }
  return m;
}

int read_int(const Value& v, const Range& r) {
  long long lo = std::numeric_limits<int>::min();
  long long hi = std::numeric_limits<int>::max();
  if (std::isfinite(r.lo)) lo = static_cast<long long>(std::floor(r.lo)) + 1;
  if (std::isfinite(r.lo) && !r.lo_open && std::floor(r.lo) == r.lo) --lo;
  if (std::isfinite(r.hi)) hi = static_cast<long long>(std::ceil(r.hi)) - 1;
  if (std::isfinite(r.hi) && !r.hi_open && std::ceil(r.hi) == r.hi) ++hi;
  return static_cast<int>(v.integer(lo, hi));
}

}  // namespace blf::scenario_detail
