#include "control/halfspace_projection.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace blf {

namespace {

// Projection of y onto {a_k.u = b_k, k in W} and its multipliers: u = y + sum lambda_k a_k.
// False when the normals of W are (nearly) linearly dependent.
struct Equality {
  Vec3 u;
  std::array<double, 3> lambda{};
};

bool solve_equality(std::span<const HalfSpace> h, std::span<const int> w, const Vec3& y,
                    Equality& out) {
  const int n = static_cast<int>(w.size());
  out.u = y;
  if (n == 0) return true;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();  // rows: normals of W
  Eigen::Vector3d r = Eigen::Vector3d::Zero();  // b_W - A_W y
  for (int k = 0; k < n; ++k) {
    A.row(k) = h[w[k]].a.transpose();
    r[k] = h[w[k]].b - h[w[k]].a.dot(y);
  }
  const Eigen::Matrix3d G = A * A.transpose();
  Eigen::Vector3d lambda = Eigen::Vector3d::Zero();
  if (n == 1) {
    if (!(G(0, 0) > 1e-12)) return false;
    lambda[0] = r[0] / G(0, 0);
  } else if (n == 2) {
    const double det = G(0, 0) * G(1, 1) - G(0, 1) * G(1, 0);
    if (!(std::abs(det) > 1e-10 * G(0, 0) * G(1, 1))) return false;
    lambda[0] = (G(1, 1) * r[0] - G(0, 1) * r[1]) / det;
    lambda[1] = (G(0, 0) * r[1] - G(1, 0) * r[0]) / det;
  } else {
    const double det = A.determinant();
    if (!(std::abs(det) > 1e-6)) return false;  // unit normals: |det| is the volume they span
    lambda = G.inverse() * r;
  }
  for (int k = 0; k < n; ++k) {
    out.lambda[k] = lambda[k];
    out.u += lambda[k] * h[w[k]].a;
  }
  return true;
}

double max_violation(std::span<const HalfSpace> h, const Vec3& u, int* arg = nullptr) {
  double worst = -1e300;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double v = h[i].b - h[i].a.dot(u);
    if (v > worst) {
      worst = v;
      if (arg) *arg = static_cast<int>(i);
    }
  }
  return worst;
}

bool kkt_candidate(std::span<const HalfSpace> h, std::span<const int> w, const Vec3& y, double tol,
                   Vec3& u) {
  Equality eq;
  if (!solve_equality(h, w, y, eq)) return false;
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (eq.lambda[k] < -tol) return false;
  }
  if (max_violation(h, eq.u) > tol) return false;
  u = eq.u;
  return true;
}

}  // namespace

PolyProjection project_polyhedron_enumerated(std::span<const HalfSpace> h, const Vec3& y,
                                             double tol) {
  PolyProjection out;
  Vec3 u;
  const int m = static_cast<int>(h.size());
  // The projection is unique; the first active set that satisfies the KKT conditions gives it.
  if (kkt_candidate(h, {}, y, tol, u)) return {u, true, 1};
  int tried = 1;
  for (int i = 0; i < m; ++i) {
    const std::array<int, 1> w{i};
    ++tried;
    if (kkt_candidate(h, w, y, tol, u)) return {u, true, tried};
  }
  for (int i = 0; i < m; ++i) {
    for (int j = i + 1; j < m; ++j) {
      const std::array<int, 2> w{i, j};
      ++tried;
      if (kkt_candidate(h, w, y, tol, u)) return {u, true, tried};
    }
  }
  for (int i = 0; i < m; ++i) {
    for (int j = i + 1; j < m; ++j) {
      for (int k = j + 1; k < m; ++k) {
        const std::array<int, 3> w{i, j, k};
        ++tried;
        if (kkt_candidate(h, w, y, tol, u)) return {u, true, tried};
      }
    }
  }
  out.iterations = tried;
  return out;  // no point satisfies every constraint
}

PolyProjection project_polyhedron(std::span<const HalfSpace> h, const Vec3& y, double tol) {
  // Dual active set: add the most violated constraint, drop any whose multiplier turns
  // negative. Ends with the KKT conditions verified, or hands over to the enumeration.
  std::array<int, 4> w{};
  int n = 0;
  Vec3 u = y;
  for (int it = 1; it <= 12; ++it) {
    int j = -1;
    if (max_violation(h, u, &j) <= tol) return {u, true, it};
    if (n == 3 || std::find(w.begin(), w.begin() + n, j) != w.begin() + n) break;
    w[n++] = j;
    for (;;) {
      Equality eq;
      if (!solve_equality(h, std::span<const int>(w.data(), n), y, eq)) {
        n = -1;
        break;
      }
      int drop = -1;
      for (int k = 0; k < n; ++k) {
        if (eq.lambda[k] < -tol && (drop < 0 || eq.lambda[k] < eq.lambda[drop])) drop = k;
      }
      if (drop < 0) {
        u = eq.u;
        break;
      }
      std::copy(w.begin() + drop + 1, w.begin() + n, w.begin() + drop);
      --n;
    }
    if (n < 0) break;
  }
  return project_polyhedron_enumerated(h, y, tol);
}

SetProjection project_intersection(const ThrustSet& set, std::span<const HalfSpace> h,
                                   const Vec3& y, int max_iterations, double tol) {
  SetProjection out;
  auto finish = [&](const Vec3& u, int it) {
    out.u = u;
    out.max_violation = h.empty() ? 0.0 : max_violation(h, u);
    out.feasible = out.max_violation <= tol;
    out.iterations = it;
    return out;
  };
  // Either exact projection alone is the answer when it lands in the other set.
  const Vec3 p = project(set, y);
  if (h.empty() || max_violation(h, p) <= tol) return finish(p, 0);
  const PolyProjection q = project_polyhedron(h, y, tol);
  if (!q.feasible) return finish(p, 0);
  if (contains(set, q.u, tol)) return finish(project(set, q.u), 0);
  // Dykstra's alternating projections: converge to the projection onto the intersection.
  Vec3 x = y, inc_set = Vec3::Zero(), inc_poly = Vec3::Zero(), a = p;
  double gap_before = 1e300;
  for (int it = 1; it <= max_iterations; ++it) {
    a = project(set, x + inc_set);
    inc_set = x + inc_set - a;
    const PolyProjection b = project_polyhedron(h, a + inc_poly, tol);
    inc_poly = a + inc_poly - b.u;
    const double step = (b.u - x).norm();
    x = b.u;
    const double gap = (a - x).norm();
    if (gap <= tol && step <= tol) return finish(project(set, x), it);
    if (it % 10 == 0) {  // a gap that no longer shrinks: the sets do not meet
      if (gap > 1e-3 && gap > 0.98 * gap_before) return finish(a, it);
      gap_before = gap;
    }
  }
  return finish(project(set, x), max_iterations);
}

}  // namespace blf
