#pragma once
// The small exact solvers of the safety filter, in R^3 (docs/safety_filter.md):
//   - the Euclidean projection onto a polyhedron {u : a_i.u >= b_i}, by a dual active set with
//     a KKT check and, should that fail, enumeration of every active set of up to 3 constraints;
//   - the projection onto the polyhedron intersected with the thrust set, by Dykstra's
//     alternating projections between the two exact projections.
// No QP solver of this size is packaged in Debian 12, and a handful of constraints in R^3 does
// not need one.
#include <span>

#include "control/thrust_set.hpp"

namespace blf {

struct HalfSpace {
  Vec3 a = Vec3::UnitZ();  // unit normal
  double b = 0.0;          // a.u >= b
};

struct PolyProjection {
  Vec3 u = Vec3::Zero();
  bool feasible = false;  // false: the constraints have no common point (u meaningless)
  int iterations = 0;
};

// Nearest point to y with a_i.u >= b_i - tol for all i.
PolyProjection project_polyhedron(std::span<const HalfSpace> h, const Vec3& y, double tol = 1e-9);

// The same by enumeration of all active sets of size <= 3: the reference for tests and the
// fallback of project_polyhedron.
PolyProjection project_polyhedron_enumerated(std::span<const HalfSpace> h, const Vec3& y,
                                             double tol = 1e-9);

struct SetProjection {
  Vec3 u = Vec3::Zero();       // in the thrust set always
  double max_violation = 0.0;  // max_i (b_i - a_i.u), <= 0 when every half-space holds
  bool feasible = false;       // max_violation <= the solver tolerance
  int iterations = 0;          // Dykstra iterations (0: one exact projection sufficed)
};

// Nearest point to y in (thrust set) cap (half-spaces).
SetProjection project_intersection(const ThrustSet& set, std::span<const HalfSpace> h,
                                   const Vec3& y, int max_iterations = 200, double tol_N = 1e-7);

}  // namespace blf
