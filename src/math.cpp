#include "vcmp/math.hpp"

namespace vcmp {

Transformd from_rpy_xyz(const Vec3d& rpy, const Vec3d& xyz) {
  const double sr = std::sin(rpy.x), cr = std::cos(rpy.x);
  const double sp = std::sin(rpy.y), cp = std::cos(rpy.y);
  const double sy = std::sin(rpy.z), cy = std::cos(rpy.z);
  // R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention.
  return {{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr, -sp, cp * sr,
           cp * cr},
          {xyz.x, xyz.y, xyz.z}};
}

Transformd from_quaternion_xyz(const std::array<double, 4>& q, const Vec3d& xyz) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y), 2 * (x * y + w * z), 1 - 2 * (x * x + z * z),
           2 * (y * z - w * x), 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
          {xyz.x, xyz.y, xyz.z}};
}

std::array<double, 4> to_quaternion(const Transformd& t) {
  const auto& r = t.r;
  const double tr = r[0] + r[4] + r[8];
  std::array<double, 4> q;
  if (tr > 0) {
    const double s = std::sqrt(tr + 1.0) * 2;
    q = {0.25 * s, (r[7] - r[5]) / s, (r[2] - r[6]) / s, (r[3] - r[1]) / s};
  } else if (r[0] > r[4] && r[0] > r[8]) {
    const double s = std::sqrt(1.0 + r[0] - r[4] - r[8]) * 2;
    q = {(r[7] - r[5]) / s, 0.25 * s, (r[1] + r[3]) / s, (r[2] + r[6]) / s};
  } else if (r[4] > r[8]) {
    const double s = std::sqrt(1.0 + r[4] - r[0] - r[8]) * 2;
    q = {(r[2] - r[6]) / s, (r[1] + r[3]) / s, 0.25 * s, (r[5] + r[7]) / s};
  } else {
    const double s = std::sqrt(1.0 + r[8] - r[0] - r[4]) * 2;
    q = {(r[3] - r[1]) / s, (r[2] + r[6]) / s, (r[5] + r[7]) / s, 0.25 * s};
  }
  if (q[0] < 0)
    for (double& v : q) v = -v;
  return q;
}

Transformd rotation_about_z(double a) {
  const double s = std::sin(a), c = std::cos(a);
  return {{c, -s, 0, s, c, 0, 0, 0, 1}, {0, 0, 0}};
}

Transformd align_z_to(const Vec3d& a) {
  const double c = a.z;  // cos of the angle between z and a
  if (c > 1 - 1e-12) return Transformd::identity();
  if (c < -1 + 1e-12) return {{1, 0, 0, 0, -1, 0, 0, 0, -1}, {0, 0, 0}};  // pi about x
  // Rodrigues about k = z x a / |z x a|.
  Vec3d k{-a.y, a.x, 0};
  const double s = std::sqrt(k.x * k.x + k.y * k.y);
  k = {k.x / s, k.y / s, 0};
  const double v = 1 - c;
  return {{c + k.x * k.x * v, k.x * k.y * v, k.y * s, k.x * k.y * v, c + k.y * k.y * v, -k.x * s, -k.y * s, k.x * s, c}, {0, 0, 0}};
}

}  // namespace vcmp
