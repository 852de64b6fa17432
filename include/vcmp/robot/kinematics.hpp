// Batched forward kinematics, Jacobians and centre of mass: one configuration per lane.
// A configuration batch is `const V* q` with q[j] holding coordinate j for every lane.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include "vcmp/robot/model.hpp"

namespace vcmp {

/// Per-thread scratch for kinematics of one batch (Pinocchio-style Data), with the model's
/// constants converted once to the lane scalar type (so the kernels broadcast them from memory).
template <class V>
struct KinematicsData {
  using S = simd::Scalar<V>;
  std::vector<Transform<V>> body_pose;  // world pose of each body
  std::vector<V> sx, sy, sz;            // world centres of every collision sphere
  std::vector<Vec3<V>> moment;          // scratch for com_jacobian
  std::vector<S> origin;                // 12 per body: r[9], p[3] of Body::origin
  std::vector<S> centre;                // 3 per sphere: Sphere::centre
  struct Run {
    int body, begin, end;  // consecutive spheres [begin, end) on one body
  };
  std::vector<Run> runs;
  bool identity_root = false;  // body 0 is a fixed root at the world origin
  // Structure of the constants, found once: most joint origins rotate by multiples of 90 degrees
  // and most offsets have zero coordinates. Entries within the lane precision of 0 or +-1 are
  // snapped (for float, |error| < 1e-7 relative to float's 6e-8 resolution; exact for double).
  std::vector<std::int8_t> column_source;  // 3 per body: the one row k with b.r[3k+j] = +-1, or -1 (general)
  std::vector<std::uint8_t> p_mask;        // per body: bit k set if origin p[k] != 0
  std::vector<std::uint8_t> c_mask;        // per sphere: bit k set if centre[k] != 0

  explicit KinematicsData(const Model& m)
      : body_pose(m.bodies.size()), sx(m.spheres.size()), sy(m.spheres.size()), sz(m.spheres.size()), moment(m.bodies.size()) {
    constexpr double snap = std::is_same_v<S, float> ? 1e-7 : 0.0;
    auto snapped = [&](double v) -> S {
      if (std::abs(v) <= snap) return S(0);
      if (std::abs(std::abs(v) - 1) <= snap) return v > 0 ? S(1) : S(-1);
      return static_cast<S>(v);
    };
    for (const Body& b : m.bodies) {
      const std::size_t at = origin.size();
      for (double v : b.origin.r) origin.push_back(snapped(v));
      std::uint8_t pm = 0;
      for (int k = 0; k < 3; ++k) {
        origin.push_back(snapped(b.origin.p[k]));
        if (origin.back() != S(0)) pm |= 1u << k;
      }
      p_mask.push_back(pm);
      for (int j = 0; j < 3; ++j) {
        int src = -1, count = 0;
        for (int k = 0; k < 3; ++k)
          if (origin[at + 3 * k + j] != S(0)) ++count, src = k;
        const bool unit = count == 1 && std::abs(origin[at + 3 * src + j]) == S(1);
        column_source.push_back(static_cast<std::int8_t>(unit ? src : -1));
      }
    }
    for (int i = 0; i < m.sphere_count(); ++i) {
      const Sphere& sp = m.spheres[i];
      centre.insert(centre.end(), {snapped(sp.centre.x), snapped(sp.centre.y), snapped(sp.centre.z)});
      c_mask.push_back(
          static_cast<std::uint8_t>((centre[3 * i] != S(0)) | (centre[3 * i + 1] != S(0)) << 1 | (centre[3 * i + 2] != S(0)) << 2));
      if (runs.empty() || runs.back().body != sp.body)
        runs.push_back({sp.body, i, i + 1});
      else
        runs.back().end = i + 1;
    }
    if (!m.bodies.empty()) {
      const Transformd id = Transformd::identity();
      const Body& root = m.bodies[0];
      identity_root = root.type == JointType::Root && root.parent < 0 && root.origin.r == id.r && root.origin.p == id.p;
    }
  }
};

/// a * b with b given as 12 scalars (r[9] row-major, p[3]).
template <class V>
inline Transform<V> compose_scalars(const Transform<V>& a, const simd::Scalar<V>* b) {
  Transform<V> o;
  for (int i = 0; i < 3; ++i) {
    const V a0 = a.r[3 * i], a1 = a.r[3 * i + 1], a2 = a.r[3 * i + 2];
    for (int j = 0; j < 3; ++j) o.r[3 * i + j] = simd::fma(a0, V(b[j]), simd::fma(a1, V(b[3 + j]), a2 * V(b[6 + j])));
    o.p[i] = simd::fma(a0, V(b[9]), simd::fma(a1, V(b[10]), simd::fma(a2, V(b[11]), a.p[i])));
  }
  return o;
}

/// World pose of body b from its parent's (already computed) pose.
template <class V>
inline void update_body_pose(const Model& m, const V* q, KinematicsData<V>& d, int b) {
  const Body& body = m.bodies[b];
  const simd::Scalar<V>* o = &d.origin[12 * b];
  Transform<V> t;
  if (body.parent < 0 || (body.parent == 0 && d.identity_root)) {  // parent at the world origin
    for (int i = 0; i < 9; ++i) t.r[i] = V(o[i]);
    for (int i = 0; i < 3; ++i) t.p[i] = V(o[9 + i]);
  } else {
    const Transform<V>& a = d.body_pose[body.parent];
    const std::int8_t* src = &d.column_source[3 * b];
    for (int j = 0; j < 3; ++j) {
      if (src[j] >= 0) {  // column j of the product is +-column src of a
        const V sign(o[3 * src[j] + j]);
        for (int i = 0; i < 3; ++i) t.r[3 * i + j] = a.r[3 * i + src[j]] * sign;
      } else {
        for (int i = 0; i < 3; ++i)
          t.r[3 * i + j] = simd::fma(a.r[3 * i], V(o[j]), simd::fma(a.r[3 * i + 1], V(o[3 + j]), a.r[3 * i + 2] * V(o[6 + j])));
      }
    }
    t.p = a.p;
    for (int k = 0; k < 3; ++k)
      if (d.p_mask[b] >> k & 1u)
        for (int i = 0; i < 3; ++i) t.p[i] = simd::fma(a.r[3 * i + k], V(o[9 + k]), t.p[i]);
  }
  if (body.type != JointType::Root) {
    V value = q[body.dof];
    if (body.multiplier != 1.0 || body.offset != 0.0) value = simd::fma(lift<V>(body.multiplier), value, lift<V>(body.offset));
    if (body.type == JointType::Revolute) {
      const auto [s, c] = simd::sincos(value);
      for (int i = 0; i < 3; ++i) {
        const V x = t.r[3 * i], y = t.r[3 * i + 1];
        t.r[3 * i] = simd::fma(x, c, y * s);
        t.r[3 * i + 1] = simd::fnma(x, s, y * c);
      }
    } else {
      for (int i = 0; i < 3; ++i) t.p[i] = simd::fma(t.r[3 * i + 2], value, t.p[i]);
    }
  }
  d.body_pose[b] = t;
}

/// World poses of all bodies.
template <class V>
void forward_kinematics(const Model& m, const V* q, KinematicsData<V>& d) {
  for (int b = 0; b < m.body_count(); ++b) update_body_pose(m, q, d, b);
}

/// World poses of the listed bodies only (topological order, every needed ancestor listed).
template <class V>
void forward_kinematics_bodies(const Model& m, const V* q, KinematicsData<V>& d, std::span<const int> bodies) {
  for (const int b : bodies) update_body_pose(m, q, d, b);
}

/// World centres of all collision spheres (after forward_kinematics).
template <class V>
void sphere_centres(const Model& m, KinematicsData<V>& d) {
  (void)m;
  for (const auto& run : d.runs) {
    const Transform<V> t = d.body_pose[run.body];  // kept in registers across the run
    for (int s = run.begin; s < run.end; ++s) {
      const simd::Scalar<V>* c = &d.centre[3 * s];
      V x = t.p[0], y = t.p[1], z = t.p[2];
      const unsigned mask = d.c_mask[s];
      for (int k = 0; k < 3; ++k)
        if (mask >> k & 1u) {
          const V w(c[k]);
          x = simd::fma(t.r[k], w, x);
          y = simd::fma(t.r[3 + k], w, y);
          z = simd::fma(t.r[6 + k], w, z);
        }
      d.sx[s] = x;
      d.sy[s] = y;
      d.sz[s] = z;
    }
  }
}

template <class V>
Transform<V> frame_pose(const Model& m, const KinematicsData<V>& d, int frame) {
  const Frame& f = m.frames[frame];
  return compose(d.body_pose[f.body], lift<V>(f.offset));
}

/// Geometric Jacobian (rows: linear velocity xyz, angular velocity xyz; world frame) of a
/// point fixed to a body, given in world coordinates. J is row-major 6 x dof.
template <class V>
void point_jacobian(const Model& m, const KinematicsData<V>& d, int body, const Vec3<V>& point, V* J) {
  const int nd = m.dof_count();
  for (int i = 0; i < 6 * nd; ++i) J[i] = V(0);
  if (body < 0) return;
  for (int b : m.bodies[body].chain) {
    const Body& bb = m.bodies[b];
    const Transform<V>& t = d.body_pose[b];
    const Vec3<V> axis = column(t, 2);
    const V k = lift<V>(bb.multiplier);
    const int c = bb.dof;
    if (bb.type == JointType::Revolute) {
      const Vec3<V> v = cross(axis, point - translation(t));
      J[c] = simd::fma(k, v.x, J[c]);
      J[nd + c] = simd::fma(k, v.y, J[nd + c]);
      J[2 * nd + c] = simd::fma(k, v.z, J[2 * nd + c]);
      J[3 * nd + c] = simd::fma(k, axis.x, J[3 * nd + c]);
      J[4 * nd + c] = simd::fma(k, axis.y, J[4 * nd + c]);
      J[5 * nd + c] = simd::fma(k, axis.z, J[5 * nd + c]);
    } else if (bb.type == JointType::Prismatic) {
      J[c] = simd::fma(k, axis.x, J[c]);
      J[nd + c] = simd::fma(k, axis.y, J[nd + c]);
      J[2 * nd + c] = simd::fma(k, axis.z, J[2 * nd + c]);
    }
  }
}

/// Geometric Jacobian of a frame's origin (6 x dof, row-major).
template <class V>
void frame_jacobian(const Model& m, const KinematicsData<V>& d, int frame, V* J) {
  const Transform<V> t = frame_pose(m, d, frame);
  point_jacobian(m, d, m.frames[frame].body, translation(t), J);
}

/// Centre of mass in the world frame.
template <class V>
Vec3<V> centre_of_mass(const Model& m, const KinematicsData<V>& d) {
  Vec3<V> c{V(0), V(0), V(0)};
  for (int b = 0; b < m.body_count(); ++b) {
    const Body& body = m.bodies[b];
    if (body.mass == 0) continue;
    const Vec3<V> p = apply(d.body_pose[b], lift<V>(body.com));
    const V w = lift<V>(body.mass / m.total_mass);
    c = {simd::fma(w, p.x, c.x), simd::fma(w, p.y, c.y), simd::fma(w, p.z, c.z)};
  }
  return c;
}

/// Jacobian of the centre of mass (3 x dof, row-major).
template <class V>
void com_jacobian(const Model& m, KinematicsData<V>& d, V* J) {
  const int nd = m.dof_count();
  for (int i = 0; i < 3 * nd; ++i) J[i] = V(0);
  // Sub-tree mass-weighted centres: column of joint b is axis_b x (c_sub(b) - o_b) * m_sub(b) / M.
  auto& moment = d.moment;
  for (auto& v : moment) v = {V(0), V(0), V(0)};
  for (int b = m.body_count() - 1; b >= 0; --b) {
    const Body& body = m.bodies[b];
    if (body.mass != 0) {
      const Vec3<V> p = apply(d.body_pose[b], lift<V>(body.com));
      const V w = lift<V>(body.mass);
      moment[b] = {simd::fma(w, p.x, moment[b].x), simd::fma(w, p.y, moment[b].y), simd::fma(w, p.z, moment[b].z)};
    }
    if (body.parent >= 0) moment[body.parent] = moment[body.parent] + moment[b];
  }
  for (int b = 0; b < m.body_count(); ++b) {
    const Body& body = m.bodies[b];
    if (body.type == JointType::Root || body.subtree_mass == 0) continue;
    const Transform<V>& t = d.body_pose[b];
    const Vec3<V> axis = column(t, 2);
    const V k = lift<V>(body.multiplier / m.total_mass);
    const int c = body.dof;
    Vec3<V> v;
    if (body.type == JointType::Revolute) {
      const V ms = lift<V>(body.subtree_mass);
      const Vec3<V> o = translation(t);
      v = cross(axis, Vec3<V>{simd::fnma(ms, o.x, moment[b].x), simd::fnma(ms, o.y, moment[b].y), simd::fnma(ms, o.z, moment[b].z)});
    } else {
      v = lift<V>(body.subtree_mass) * axis;
    }
    J[c] = simd::fma(k, v.x, J[c]);
    J[nd + c] = simd::fma(k, v.y, J[nd + c]);
    J[2 * nd + c] = simd::fma(k, v.z, J[2 * nd + c]);
  }
}

}  // namespace vcmp
