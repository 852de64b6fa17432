// Batched forward kinematics, Jacobians and centre of mass: one configuration per lane.
// A configuration batch is `const V* q` with q[j] holding coordinate j for every lane.
#pragma once

#include <vector>

#include "vcmp/robot/model.hpp"

namespace vcmp {

/// Per-thread scratch for kinematics of one batch (Pinocchio-style Data).
template <class V>
struct KinematicsData {
  std::vector<Transform<V>> body_pose;  // world pose of each body
  std::vector<V> sx, sy, sz;            // world centres of every collision sphere
  std::vector<Vec3<V>> moment;          // scratch for com_jacobian
  explicit KinematicsData(const Model& m)
      : body_pose(m.bodies.size()), sx(m.spheres.size()), sy(m.spheres.size()), sz(m.spheres.size()), moment(m.bodies.size()) {}
};

/// World poses of all bodies.
template <class V>
void forward_kinematics(const Model& m, const V* q, KinematicsData<V>& d) {
  const int n = m.body_count();
  for (int b = 0; b < n; ++b) {
    const Body& body = m.bodies[b];
    Transform<V> t = body.parent < 0 ? lift<V>(body.origin) : compose(d.body_pose[body.parent], lift<V>(body.origin));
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
}

/// World centres of all collision spheres (after forward_kinematics).
template <class V>
void sphere_centres(const Model& m, KinematicsData<V>& d) {
  const int n = m.sphere_count();
  for (int s = 0; s < n; ++s) {
    const Sphere& sp = m.spheres[s];
    const Vec3<V> c = apply(d.body_pose[sp.body], lift<V>(sp.centre));
    d.sx[s] = c.x;
    d.sy[s] = c.y;
    d.sz[s] = c.z;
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
