#pragma once
// blf::msg <-> library types. Copies only: the values pass through exactly.
#include <array>

#include "messages.hpp"
#include "model/quadrotor.hpp"
#include "scenario/scenario.hpp"

namespace blf::node {

inline Vec3 vec3(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}
inline std::array<double, 3> arr3(const Vec3& v) {
  return {v[0], v[1], v[2]};
}
inline Vec4 vec4(const std::array<double, 4>& a) {
  return {a[0], a[1], a[2], a[3]};
}
inline std::array<double, 4> arr4(const Vec4& v) {
  return {v[0], v[1], v[2], v[3]};
}
inline Mat3 mat3(const std::array<double, 9>& a) {
  Mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = a[static_cast<std::size_t>(3 * r + c)];
  return m;
}
inline std::array<double, 9> arr9(const Mat3& m) {
  std::array<double, 9> a{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a[static_cast<std::size_t>(3 * r + c)] = m(r, c);
  return a;
}

inline QuadState to_state(const msg::VehicleState& m) {
  return {vec3(m.position_m), vec3(m.velocity_m_s), vec3(m.euler_rad), vec3(m.body_rate_rad_s)};
}

// The estimate as the VehicleState a controller holds: the same fields, the same stamp.
inline msg::VehicleState as_vehicle_state(const msg::StateEstimate& e) {
  msg::VehicleState m{};
  m.vehicle_id = e.vehicle_id;
  m.stamp = e.stamp;
  m.position_m = e.position_m;
  m.velocity_m_s = e.velocity_m_s;
  m.euler_rad = e.euler_rad;
  m.body_rate_rad_s = e.body_rate_rad_s;
  m.rotor_speed_rad_s = e.rotor_speed_rad_s;
  return m;
}

inline SensorSample to_sample(const msg::SensorReadings& m) {
  SensorSample s;
  s.gyro_rad_s = vec3(m.gyro_rad_s);
  s.accel_m_s2 = vec3(m.accel_m_s2);
  s.has_fix = m.has_fix;
  s.position_m = vec3(m.position_m);
  s.velocity_m_s = vec3(m.velocity_m_s);
  s.euler_rad = vec3(m.euler_rad);
  return s;
}

// What a consumer of VehicleState holds before its link delivers anything: the scenario's initial
// state, stamped t = 0.
inline msg::VehicleState initial_state_message(const Scenario& sc) {
  msg::VehicleState m{};
  m.stamp = {0, 0.0, 0, 0};
  m.position_m = arr3(sc.initial_state.position_m);
  m.velocity_m_s = arr3(sc.initial_state.velocity_m_s);
  m.euler_rad = arr3(sc.initial_state.euler_rad);
  m.body_rate_rad_s = arr3(sc.initial_state.body_rate_rad_s);
  return m;
}

}  // namespace blf::node
