#pragma once
// Shared Eigen aliases. Frames: world is z-up (F_g = [0,0,g], eq. 2b); body follows Fig. 1.
#include <Eigen/Dense>

namespace blf {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

}  // namespace blf
