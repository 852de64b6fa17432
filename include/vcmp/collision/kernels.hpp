// Branch-free (per lane) ball-versus-primitive tests on float lanes, exact for the sphere model.
// An obstacle is packed once into float form; a ball is a lane-wise centre and a radius.
#pragma once

#include <cstdint>

#include "vcmp/collision/environment.hpp"
#include "vcmp/simd.hpp"

namespace vcmp::collision {

/// Float copy of an Obstacle for the lane kernels.
struct PackedObstacle {
  float c[3];          // centre
  float r[9];          // rotation shape -> world, row-major (column 2 = capsule/cylinder axis)
  float h[3];          // cuboid half extents
  float radius;        // cylinder radius
  float half_length;   // capsule / cylinder
  float rounding;      // sphere / capsule radius (the core is inflated by it)
  float lo[3], hi[3];  // world axis-aligned bounding box, grown outward (a cull that never misses)
  ShapeKind kind;
  bool aligned;  // rotation is the identity (cuboids skip the rotation)
  int source;    // index in the Environment
};

PackedObstacle pack(const Obstacle& o, int source);

/// Squared distance from lane points to the core of an obstacle of kind K (0 inside the core);
/// Aligned: a cuboid whose rotation is the identity (ignored for other kinds).
template <ShapeKind K, bool Aligned, class V>
inline V core_distance2(const PackedObstacle& o, const V& x, const V& y, const V& z) {
  const V dx = x - V(o.c[0]), dy = y - V(o.c[1]), dz = z - V(o.c[2]);
  if constexpr (K == ShapeKind::Sphere) {
    return simd::fma(dx, dx, simd::fma(dy, dy, dz * dz));
  } else if constexpr (K == ShapeKind::Capsule || K == ShapeKind::Cylinder) {
    const V ax(o.r[2]), ay(o.r[5]), az(o.r[8]);
    V t = simd::fma(dx, ax, simd::fma(dy, ay, dz * az));
    const V L(o.half_length);
    if constexpr (K == ShapeKind::Capsule) t = simd::clamp(t, -L, L);
    const V px = simd::fnma(t, ax, dx), py = simd::fnma(t, ay, dy), pz = simd::fnma(t, az, dz);
    const V p2 = simd::fma(px, px, simd::fma(py, py, pz * pz));
    if constexpr (K == ShapeKind::Capsule) {
      return p2;
    } else {
      const V zero(0.0f);
      const V dr = simd::max(simd::sqrt(p2) - V(o.radius), zero);
      const V dh = simd::max(simd::abs(t) - L, zero);
      return simd::fma(dr, dr, dh * dh);
    }
  } else {
    V lx = dx, ly = dy, lz = dz;
    if constexpr (!Aligned) {
      lx = simd::fma(V(o.r[0]), dx, simd::fma(V(o.r[3]), dy, V(o.r[6]) * dz));
      ly = simd::fma(V(o.r[1]), dx, simd::fma(V(o.r[4]), dy, V(o.r[7]) * dz));
      lz = simd::fma(V(o.r[2]), dx, simd::fma(V(o.r[5]), dy, V(o.r[8]) * dz));
    }
    const V zero(0.0f);
    const V ex = simd::max(simd::abs(lx) - V(o.h[0]), zero);
    const V ey = simd::max(simd::abs(ly) - V(o.h[1]), zero);
    const V ez = simd::max(simd::abs(lz) - V(o.h[2]), zero);
    return simd::fma(ex, ex, simd::fma(ey, ey, ez * ez));
  }
}

/// Calls f.template operator()<Kind, Aligned>() for the obstacle's kind (run-time kind -> template).
template <class F>
inline decltype(auto) with_kind(const PackedObstacle& o, F&& f) {
  switch (o.kind) {
    case ShapeKind::Sphere:
      return f.template operator()<ShapeKind::Sphere, false>();
    case ShapeKind::Capsule:
      return f.template operator()<ShapeKind::Capsule, false>();
    case ShapeKind::Cylinder:
      return f.template operator()<ShapeKind::Cylinder, false>();
    case ShapeKind::Cuboid:
      break;
  }
  return o.aligned ? f.template operator()<ShapeKind::Cuboid, true>() : f.template operator()<ShapeKind::Cuboid, false>();
}

/// Squared distance from lane points to the obstacle's core (0 inside the core).
template <class V>
inline V core_distance2(const PackedObstacle& o, const V& x, const V& y, const V& z) {
  return with_kind(o, [&]<ShapeKind K, bool Aligned>() { return core_distance2<K, Aligned>(o, x, y, z); });
}

/// Lanes where the ball (centre x, y, z; radius r) overlaps the obstacle (distance < 0).
template <class V>
inline simd::Mask<V> ball_hits(const PackedObstacle& o, const V& x, const V& y, const V& z, float r) {
  const float rr = r + o.rounding;
  return core_distance2(o, x, y, z) < V(rr * rr);
}

/// Lanes where two points are closer than sqrt(rr2).
template <class V>
inline simd::Mask<V> balls_within(const V& ax, const V& ay, const V& az, const V& bx, const V& by, const V& bz, float rr2) {
  const V dx = ax - bx, dy = ay - by, dz = az - bz;
  return simd::fma(dx, dx, simd::fma(dy, dy, dz * dz)) < V(rr2);
}

/// Lanes where two balls overlap (rr: the sum of their radii).
template <class V>
inline simd::Mask<V> balls_overlap(const V& ax, const V& ay, const V& az, const V& bx, const V& by, const V& bz, float rr) {
  return balls_within(ax, ay, az, bx, by, bz, rr * rr);
}

/// Lanes where the lane boxes [lx, hx] x [ly, hy] x [lz, hz] touch the box [lo, hi] (inclusive).
template <class V>
inline simd::Mask<V> boxes_touch(const float* lo, const float* hi, const V& lx, const V& ly, const V& lz, const V& hx, const V& hy,
                                 const V& hz) {
  return (hx >= V(lo[0])) & (lx <= V(hi[0])) & (hy >= V(lo[1])) & (ly <= V(hi[1])) & (hz >= V(lo[2])) & (lz <= V(hi[2]));
}

/// Lanes where a ball touches an axis-aligned box (centre c, half size h), inclusive.
template <class V>
inline simd::Mask<V> ball_touches_box(const float* c, const float* h, const V& x, const V& y, const V& z, float r) {
  const V zero(0.0f);
  const V ex = simd::max(simd::abs(x - V(c[0])) - V(h[0]), zero);
  const V ey = simd::max(simd::abs(y - V(c[1])) - V(h[1]), zero);
  const V ez = simd::max(simd::abs(z - V(c[2])) - V(h[2]), zero);
  return simd::fma(ex, ex, simd::fma(ey, ey, ez * ez)) <= V(r * r);
}

}  // namespace vcmp::collision
