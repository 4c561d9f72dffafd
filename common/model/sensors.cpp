#include "model/sensors.hpp"

#include "model/rotation.hpp"

namespace blf {

SensorModel::SensorModel(const SensorConfig& c, std::uint64_t seed) : c_(c), rng_(seed) {}

Vec3 SensorModel::noise(double stddev) {
  if (stddev <= 0.0) return Vec3::Zero();  // draws nothing: perfect sensors stay exact
  const double x = normal_(rng_), y = normal_(rng_), z = normal_(rng_);
  return stddev * Vec3(x, y, z);
}

SensorSample SensorModel::sample(const QuadState& x, const Vec3& accel_world, double g, bool fix) {
  SensorSample s;
  const Mat3 r = rotation_from_euler(x.euler_rad);
  s.gyro_rad_s = x.body_rate_rad_s + c_.gyro_bias_rad_s + noise(c_.gyro_noise_rad_s);
  s.accel_m_s2 = r.transpose() * (accel_world + Vec3(0.0, 0.0, g)) + c_.accel_bias_m_s2 +
                 noise(c_.accel_noise_m_s2);
  s.has_fix = fix;
  if (fix) {
    s.position_m = x.position_m + noise(c_.position_noise_m);
    s.velocity_m_s = x.velocity_m_s + noise(c_.velocity_noise_m_s);
    s.euler_rad = x.euler_rad + noise(c_.attitude_noise_rad);
  }
  return s;
}

}  // namespace blf
