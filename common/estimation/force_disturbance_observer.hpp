#pragma once
// Extended-state observer of the force disturbance f_d of (2b), from the measured velocity and
// attitude and the thrust magnitude sent (docs/safety_filter.md, "Disturbance observer"):
//   M v_hat' = f R(Phi) e_3 - K_d v - M g e_3 + f_hat + M l_1 (v - v_hat)
//   f_hat'   = M l_2 (v - v_hat),   l_1 = 2 w, l_2 = w^2  (both poles at -w)
// The thrust direction is the measured one, so the attitude loop's lag is not mistaken for a
// disturbance. |f_hat| is bounded, so that rotor saturation cannot wind it up.
#include "model/types.hpp"

namespace blf {

struct DisturbanceObserverParams {
  double mass_kg = 2.0;
  double gravity_m_s2 = 9.81;
  double linear_drag_kg_s = 0.01;
  double bandwidth_rad_s = 4.0;  // w
  double max_force_N = 3.0;      // bound on |f_hat|
};

class ForceDisturbanceObserver {
 public:
  explicit ForceDisturbanceObserver(DisturbanceObserverParams p) : p_(p) {}
  // One measurement at time t_s [s]: velocity [m/s] world, body z axis in world, and the
  // thrust magnitude [N] in force since the previous measurement. The first call initialises.
  void update(double t_s, const Vec3& velocity_m_s, const Vec3& body_z_world, double thrust_N);
  const Vec3& force_N() const { return f_hat_; }  // f_hat, world
  bool initialised() const { return initialised_; }

 private:
  DisturbanceObserverParams p_;
  bool initialised_ = false;
  double t_ = 0.0;
  Vec3 v_hat_ = Vec3::Zero();
  Vec3 f_hat_ = Vec3::Zero();
};

}  // namespace blf
