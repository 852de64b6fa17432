// SO(3) log map and the inverse of its left Jacobian, batched over lanes, finite everywhere.
// Branch-free: every lane computes the regular, small-angle and near-pi forms and selects.
#pragma once

#include <array>

#include "vcmp/math.hpp"

namespace vcmp::so3 {

template <class V>
inline simd::Mask<V> mask_and(const simd::Mask<V>& a, const simd::Mask<V>& b) {
  if constexpr (simd::is_scalar<V>)
    return a && b;
  else
    return a & b;
}
template <class V>
inline simd::Mask<V> mask_or(const simd::Mask<V>& a, const simd::Mask<V>& b) {
  if constexpr (simd::is_scalar<V>)
    return a || b;
  else
    return a | b;
}
template <class V>
inline simd::Mask<V> mask_not(const simd::Mask<V>& a) {
  if constexpr (simd::is_scalar<V>)
    return !a;
  else
    return !a;
}

/// Rotation vector phi (|phi| = theta in [0, pi]) with exp([phi]x) = R; R row-major.
template <class V>
inline Vec3<V> log(const std::array<V, 9>& R, V* theta_out = nullptr) {
  using S = simd::Scalar<V>;
  const V vx = R[7] - R[5], vy = R[2] - R[6], vz = R[3] - R[1];  // 2 sin(theta) n
  const V s2 = simd::sqrt(simd::fma(vx, vx, simd::fma(vy, vy, vz * vz)));
  const V c = simd::clamp(V(S(0.5)) * (R[0] + R[4] + R[8] - V(S(1))), V(S(-1)), V(S(1)));
  const V theta = simd::atan2(V(S(0.5)) * s2, c);
  const V t2 = theta * theta;
  // theta / (2 sin theta): series near 0, ratio elsewhere (s2 guarded against 0).
  const V series = simd::fma(t2, simd::fma(t2, V(S(7.0 / 720.0)), V(S(1.0 / 12.0))), V(S(0.5)));
  const V ratio = theta / simd::max(s2, V(S(1e-30)));
  const V k = simd::select(theta < V(S(1e-3)), series, ratio);
  Vec3<V> regular{k * vx, k * vy, k * vz};
  if (theta_out) *theta_out = theta;
  const auto near_pi = c < V(S(-0.9));
  if (!simd::any(near_pi)) return regular;  // every lane selects the regular form below
  // Near pi: axis from the symmetric part, (R + R^T)/2 = c I + (1 - c) n n^T; sign from the skew part.
  const V omc = simd::max(V(S(1)) - c, V(S(1e-6)));
  const V d0 = R[0], d1 = R[4], d2 = R[8];
  auto axis = [&](int i) {
    const V di = R[4 * i];
    const V vi = i == 0 ? vx : (i == 1 ? vy : vz);
    V ni = simd::sqrt(simd::max((di - c) / omc, V(S(0))));
    ni = simd::select(vi < V(S(0)), -ni, ni);
    const V inv = V(S(1)) / (V(S(2)) * omc * simd::select(simd::abs(ni) < V(S(1e-6)), V(S(1e-6)), ni));
    std::array<V, 3> n;
    for (int j = 0; j < 3; ++j) n[j] = j == i ? ni : (R[3 * i + j] + R[3 * j + i]) * inv;
    return n;
  };
  const auto n0 = axis(0), n1 = axis(1), n2 = axis(2);
  const auto m0 = mask_and<V>(d0 >= d1, d0 >= d2);
  const auto m1 = d1 >= d2;
  std::array<V, 3> n;
  for (int j = 0; j < 3; ++j) n[j] = simd::select(m0, n0[j], simd::select(m1, n1[j], n2[j]));
  return {simd::select(near_pi, theta * n[0], regular.x), simd::select(near_pi, theta * n[1], regular.y),
          simd::select(near_pi, theta * n[2], regular.z)};
}

/// Inverse of the left Jacobian of exp at phi: d(phi)/dt = Jl^-1(phi) w for dR/dt = [w]x R.
/// Jl^-1 = I - [phi]x / 2 + a(theta) [phi]x^2, a = 1/theta^2 - (1 + cos)/(2 theta sin). Row-major out.
template <class V>
inline std::array<V, 9> left_jacobian_inverse(const Vec3<V>& phi, const V& theta) {
  using S = simd::Scalar<V>;
  const V t2 = theta * theta;
  // Series of a(theta) about 0 (accurate to ~1e-15 for theta < 0.3).
  V series = V(S(1.0 / 47900160.0));
  series = simd::fma(series, t2, V(S(1.0 / 1209600.0)));
  series = simd::fma(series, t2, V(S(1.0 / 30240.0)));
  series = simd::fma(series, t2, V(S(1.0 / 720.0)));
  series = simd::fma(series, t2, V(S(1.0 / 12.0)));
  // Closed form with (1 + cos)/sin = sin/(1 - cos), finite up to and at pi; not computed when
  // every lane takes the series (the select's result is the same).
  const auto small = theta < V(S(0.3));
  V a = series;
  if (!simd::all(small)) {
    const V ts = simd::max(theta, V(S(0.3)));
    const auto [s, c] = simd::sincos(ts);
    const V closed = V(S(1)) / (ts * ts) - s / (V(S(2)) * ts * (V(S(1)) - c));
    a = simd::select(small, series, closed);
  }
  const V x = phi.x, y = phi.y, z = phi.z;
  // [phi]x^2 = phi phi^T - theta^2 I
  std::array<V, 9> J;
  J[0] = V(S(1)) + a * (x * x - t2);
  J[4] = V(S(1)) + a * (y * y - t2);
  J[8] = V(S(1)) + a * (z * z - t2);
  const V h = V(S(0.5));
  J[1] = simd::fma(a, x * y, h * z);
  J[3] = simd::fma(a, x * y, -h * z);
  J[2] = simd::fma(a, x * z, -h * y);
  J[6] = simd::fma(a, x * z, h * y);
  J[5] = simd::fma(a, y * z, h * x);
  J[7] = simd::fma(a, y * z, -h * x);
  return J;
}

}  // namespace vcmp::so3
