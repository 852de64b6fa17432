// Small fixed-size 3D math, templated on the lane type (a SIMD batch, float or double).
#pragma once

#include <array>
#include <cmath>

#include "vcmp/simd.hpp"

namespace vcmp {

template <class T>
struct Vec3 {
  T x, y, z;
};

/// Rigid transform: rotation r (row-major 3x3) and translation p.
template <class T>
struct Transform {
  std::array<T, 9> r;
  std::array<T, 3> p;

  static Transform identity() { return {{T(1), T(0), T(0), T(0), T(1), T(0), T(0), T(0), T(1)}, {T(0), T(0), T(0)}}; }
};

using Transformd = Transform<double>;
using Vec3d = Vec3<double>;

template <class T>
inline Vec3<T> operator+(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
inline Vec3<T> operator-(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T>
inline Vec3<T> operator*(const T& s, const Vec3<T>& a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class T>
inline T dot(const Vec3<T>& a, const Vec3<T>& b) {
  return simd::fma(a.x, b.x, simd::fma(a.y, b.y, a.z * b.z));
}
template <class T>
inline Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {simd::fnma(a.z, b.y, a.y * b.z), simd::fnma(a.x, b.z, a.z * b.x), simd::fnma(a.y, b.x, a.x * b.y)};
}
template <class T>
inline T squared_norm(const Vec3<T>& a) {
  return dot(a, a);
}

/// Converts a double-precision value to lane type T (broadcast for SIMD batches).
template <class T, class S>
inline T lift(S s) {
  return T(static_cast<simd::Scalar<T>>(s));
}
template <class T>
inline Vec3<T> lift(const Vec3d& v) {
  return {lift<T>(v.x), lift<T>(v.y), lift<T>(v.z)};
}
template <class T>
inline Transform<T> lift(const Transformd& t) {
  Transform<T> o;
  for (int i = 0; i < 9; ++i) o.r[i] = lift<T>(t.r[i]);
  for (int i = 0; i < 3; ++i) o.p[i] = lift<T>(t.p[i]);
  return o;
}

/// R * v
template <class T>
inline Vec3<T> rotate(const Transform<T>& t, const Vec3<T>& v) {
  return {simd::fma(t.r[0], v.x, simd::fma(t.r[1], v.y, t.r[2] * v.z)), simd::fma(t.r[3], v.x, simd::fma(t.r[4], v.y, t.r[5] * v.z)),
          simd::fma(t.r[6], v.x, simd::fma(t.r[7], v.y, t.r[8] * v.z))};
}
/// R^T * v
template <class T>
inline Vec3<T> rotate_inverse(const Transform<T>& t, const Vec3<T>& v) {
  return {simd::fma(t.r[0], v.x, simd::fma(t.r[3], v.y, t.r[6] * v.z)), simd::fma(t.r[1], v.x, simd::fma(t.r[4], v.y, t.r[7] * v.z)),
          simd::fma(t.r[2], v.x, simd::fma(t.r[5], v.y, t.r[8] * v.z))};
}
/// R * v + p
template <class T>
inline Vec3<T> apply(const Transform<T>& t, const Vec3<T>& v) {
  return {simd::fma(t.r[0], v.x, simd::fma(t.r[1], v.y, simd::fma(t.r[2], v.z, t.p[0]))),
          simd::fma(t.r[3], v.x, simd::fma(t.r[4], v.y, simd::fma(t.r[5], v.z, t.p[1]))),
          simd::fma(t.r[6], v.x, simd::fma(t.r[7], v.y, simd::fma(t.r[8], v.z, t.p[2])))};
}
/// a * b (b may be of another lane type convertible by lift, e.g. a double constant).
template <class T>
inline Transform<T> compose(const Transform<T>& a, const Transform<T>& b) {
  Transform<T> o;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      o.r[3 * i + j] = simd::fma(a.r[3 * i], b.r[j], simd::fma(a.r[3 * i + 1], b.r[3 + j], a.r[3 * i + 2] * b.r[6 + j]));
    }
  }
  const Vec3<T> p = apply(a, Vec3<T>{b.p[0], b.p[1], b.p[2]});
  o.p = {p.x, p.y, p.z};
  return o;
}
template <class T>
inline Transform<T> inverse(const Transform<T>& t) {
  Transform<T> o;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) o.r[3 * i + j] = t.r[3 * j + i];
  const Vec3<T> p = rotate_inverse(t, Vec3<T>{t.p[0], t.p[1], t.p[2]});
  o.p = {-p.x, -p.y, -p.z};
  return o;
}
template <class T>
inline Vec3<T> translation(const Transform<T>& t) {
  return {t.p[0], t.p[1], t.p[2]};
}
template <class T>
inline Vec3<T> column(const Transform<T>& t, int j) {
  return {t.r[j], t.r[3 + j], t.r[6 + j]};
}

// ---- double-precision helpers for model construction and I/O ---------------------------
Transformd from_rpy_xyz(const Vec3d& rpy, const Vec3d& xyz);
/// Unit quaternion (w, x, y, z) to transform; the quaternion must be normalized by the caller.
Transformd from_quaternion_xyz(const std::array<double, 4>& wxyz, const Vec3d& xyz);
std::array<double, 4> to_quaternion(const Transformd& t);
Transformd rotation_about_z(double angle);
/// A rotation that maps the z axis onto the unit vector a.
Transformd align_z_to(const Vec3d& a);

}  // namespace vcmp
