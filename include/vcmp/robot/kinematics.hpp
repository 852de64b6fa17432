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

#if defined(__GNUC__)
#define VCMP_INLINE inline __attribute__((always_inline))
#else
#define VCMP_INLINE inline
#endif

/// Per-thread scratch for kinematics of one batch (Pinocchio-style Data), with the model compiled
/// once for the kernels: constants in the lane scalar type (broadcast from memory), and structure
/// found once. Most joint origins rotate by multiples of 90 degrees (a column permutation with
/// signs), most offsets and sphere centres have zero coordinates, and the root's pose is constant.
/// Entries within the lane precision of 0 or +-1 are snapped (for float, |error| < 1e-7 against
/// float's 6e-8 resolution; exact for double).
template <class V>
struct KinematicsData {
  using S = simd::Scalar<V>;
  std::vector<Transform<V>> body_pose;  // world pose of each body
  std::vector<V> sx, sy, sz;            // world centres of every collision sphere
  std::vector<Vec3<V>> moment;          // scratch for com_jacobian

  struct Step {       // one body
    int parent = -1;  // -1: the joint origin is relative to the world (root, or child of a root at the origin)
    int dof = -1;     // -1: no joint
    JointType type = JointType::Root;
    bool constant = false;      // pose independent of q (the root): computed here, once
    bool scaled = false;        // joint value = multiplier * q + offset (mimic)
    std::int8_t src[3]{};       // column j of the origin rotation is +-unit vector src[j], or -1 (general)
    std::uint8_t negative = 0;  // bit j: that column is the negative unit vector
    std::uint8_t p_mask = 0;    // bit k: origin translation coordinate k is non-zero
    // Found once from the above: bit j of `flip`: a picked column j is negated when it is picked (a
    // revolute joint folds the signs of columns 0 and 1 into its cos and sin instead); bit j of
    // `fold`: the joint's cos and sin for column j carry that sign.
    std::uint8_t flip = 0, fold = 0;
    S multiplier = 1, offset = 0;
    int segment_begin = 0, segment_end = 0;  // its sphere segments
    bool chained = false;                    // its parent is the previous moving body (pose still in registers)
    bool kept = false;                       // a later body has it as an unchained parent: sphere-only FK stores its pose
  };
  struct Segment {  // spheres [begin, end) of the program order, on one body, with one zero pattern
    int mask, begin, end;
  };
  std::vector<Step> steps;
  std::vector<Segment> segments;
  std::vector<S> origin;    // 12 per body: r[9], p[3] of Body::origin
  std::vector<S> centre;    // 3 per sphere, program order
  std::vector<int> sphere;  // program order -> Model sphere index
  std::vector<int> moving;  // the bodies forward_kinematics updates (not constant), in order

  /// Makes forward_kinematics_sphere_centres store body b's pose too.
  void keep_pose(int b) { steps[b].kept = true; }

  explicit KinematicsData(const Model& m)
      : body_pose(m.bodies.size()), sx(m.spheres.size()), sy(m.spheres.size()), sz(m.spheres.size()), moment(m.bodies.size()) {
    constexpr double snap = std::is_same_v<S, float> ? 1e-7 : 0.0;
    auto snapped = [&](double v) -> S {
      if (std::abs(v) <= snap) return S(0);
      if (std::abs(std::abs(v) - 1) <= snap) return v > 0 ? S(1) : S(-1);
      return static_cast<S>(v);
    };
    const Transformd id = Transformd::identity();
    std::vector<std::vector<int>> spheres_of(m.bodies.size());
    for (int i = 0; i < m.sphere_count(); ++i) spheres_of[m.spheres[i].body].push_back(i);
    for (int b = 0; b < m.body_count(); ++b) {
      const Body& body = m.bodies[b];
      const std::size_t at = origin.size();
      for (double v : body.origin.r) origin.push_back(snapped(v));
      Step st;
      for (int k = 0; k < 3; ++k) {
        origin.push_back(snapped(body.origin.p[k]));
        if (origin.back() != S(0)) st.p_mask |= 1u << k;
      }
      for (int j = 0; j < 3; ++j) {
        int src = -1, count = 0;
        for (int k = 0; k < 3; ++k)
          if (origin[at + 3 * k + j] != S(0)) ++count, src = k;
        const bool unit = count == 1 && std::abs(origin[at + 3 * src + j]) == S(1);
        st.src[j] = static_cast<std::int8_t>(unit ? src : -1);
        if (unit && origin[at + 3 * src + j] < S(0)) st.negative |= 1u << j;
      }
      st.type = body.type;
      st.dof = body.type == JointType::Root ? -1 : body.dof;
      st.scaled = body.multiplier != 1.0 || body.offset != 0.0;
      st.multiplier = static_cast<S>(body.multiplier);
      st.offset = static_cast<S>(body.offset);
      st.parent = body.parent;
      if (st.parent >= 0) {
        const Body& p = m.bodies[st.parent];
        if (p.type == JointType::Root && p.parent < 0 && p.origin.r == id.r && p.origin.p == id.p) st.parent = -1;
      }
      st.constant = body.type == JointType::Root && (st.parent < 0 || steps[st.parent].constant);
      for (int j = 0; j < 3; ++j) {
        if (st.src[j] < 0 || !(st.negative >> j & 1u)) continue;
        if (body.type == JointType::Revolute && j < 2) {
          if (st.parent >= 0) st.fold |= static_cast<std::uint8_t>(1u << j);
        } else {
          st.flip |= static_cast<std::uint8_t>(1u << j);
        }
      }
      // Its spheres grouped by zero pattern (the program order); results go to the model's index.
      st.segment_begin = static_cast<int>(segments.size());
      for (int mask = 0; mask < 8; ++mask) {
        const int begin = static_cast<int>(sphere.size());
        for (int i : spheres_of[b]) {
          const Vec3d& c = m.spheres[i].centre;
          const S x = snapped(c.x), y = snapped(c.y), z = snapped(c.z);
          if (((x != S(0)) | (y != S(0)) << 1 | (z != S(0)) << 2) != mask) continue;
          centre.insert(centre.end(), {x, y, z});
          sphere.push_back(i);
        }
        if (static_cast<int>(sphere.size()) > begin) segments.push_back({mask, begin, static_cast<int>(sphere.size())});
      }
      st.segment_end = static_cast<int>(segments.size());
      steps.push_back(st);
      if (!st.constant) moving.push_back(b);
    }
    for (std::size_t i = 0; i < moving.size(); ++i) {
      Step& st = steps[moving[i]];
      st.chained = i > 0 && st.parent == moving[i - 1];
      if (!st.chained && st.parent >= 0 && !steps[st.parent].constant) steps[st.parent].kept = true;
    }
    // Constant poses and their sphere centres, once.
    for (int b = 0; b < m.body_count(); ++b) {
      if (!steps[b].constant) continue;
      Transform<V>& t = body_pose[b];
      const S* o = &origin[12 * b];
      const int parent = steps[b].parent;
      Transform<V> local;
      for (int i = 0; i < 9; ++i) local.r[i] = V(o[i]);
      for (int i = 0; i < 3; ++i) local.p[i] = V(o[9 + i]);
      t = parent < 0 ? local : compose(body_pose[parent], local);
      for (int g = steps[b].segment_begin; g < steps[b].segment_end; ++g)
        for (int s = segments[g].begin; s < segments[g].end; ++s) {
          const Vec3<V> c = apply(t, Vec3<V>{V(centre[3 * s]), V(centre[3 * s + 1]), V(centre[3 * s + 2])});
          sx[sphere[s]] = c.x;
          sy[sphere[s]] = c.y;
          sz[sphere[s]] = c.z;
        }
    }
  }
};

namespace detail {

/// Sphere centres of one segment: c = R x + p with only the coordinates of x in Mask.
template <int Mask, class V>
VCMP_INLINE void place_segment(const V (&r)[9], const V (&p)[3], const simd::Scalar<V>* c, const int* index, int n, V* sx, V* sy, V* sz) {
  for (int s = 0; s < n; ++s, c += 3) {
    V x = p[0], y = p[1], z = p[2];
    if constexpr ((Mask & 1) != 0) x = simd::fma(r[0], V(c[0]), x), y = simd::fma(r[3], V(c[0]), y), z = simd::fma(r[6], V(c[0]), z);
    if constexpr ((Mask & 2) != 0) x = simd::fma(r[1], V(c[1]), x), y = simd::fma(r[4], V(c[1]), y), z = simd::fma(r[7], V(c[1]), z);
    if constexpr ((Mask & 4) != 0) x = simd::fma(r[2], V(c[2]), x), y = simd::fma(r[5], V(c[2]), y), z = simd::fma(r[8], V(c[2]), z);
    const int k = index[s];
    sx[k] = x;
    sy[k] = y;
    sz[k] = z;
  }
}

/// World centres of the spheres of body b, whose pose is (r, p).
template <class V>
VCMP_INLINE void place_spheres(KinematicsData<V>& d, int b, const V (&r)[9], const V (&p)[3]) {
  const auto& st = d.steps[b];
  V *x = d.sx.data(), *y = d.sy.data(), *z = d.sz.data();
  for (int g = st.segment_begin; g < st.segment_end; ++g) {
    const auto& seg = d.segments[g];
    const simd::Scalar<V>* c = &d.centre[3 * seg.begin];
    const int* index = &d.sphere[seg.begin];
    const int n = seg.end - seg.begin;
    switch (seg.mask) {
      case 0:
        place_segment<0>(r, p, c, index, n, x, y, z);
        break;
      case 1:
        place_segment<1>(r, p, c, index, n, x, y, z);
        break;
      case 2:
        place_segment<2>(r, p, c, index, n, x, y, z);
        break;
      case 3:
        place_segment<3>(r, p, c, index, n, x, y, z);
        break;
      case 4:
        place_segment<4>(r, p, c, index, n, x, y, z);
        break;
      case 5:
        place_segment<5>(r, p, c, index, n, x, y, z);
        break;
      case 6:
        place_segment<6>(r, p, c, index, n, x, y, z);
        break;
      default:
        place_segment<7>(r, p, c, index, n, x, y, z);
        break;
    }
  }
}

/// Column J of (parent rotation a) * (origin rotation o).
template <int J, class V, class Step>
VCMP_INLINE void origin_column(const Step& st, const V* a, const simd::Scalar<V>* o, V (&r)[9]) {
  const int k = st.src[J];
  if (k >= 0) {  // +-column k of a; revolute joints fold the sign of columns 0 and 1 into (c, s)
    const V x = a[k], y = a[3 + k], z = a[6 + k];
    if (st.flip >> J & 1u)
      r[J] = -x, r[3 + J] = -y, r[6 + J] = -z;
    else
      r[J] = x, r[3 + J] = y, r[6 + J] = z;
  } else {
    for (int i = 0; i < 3; ++i)
      r[3 * i + J] = simd::fma(a[3 * i], V(o[J]), simd::fma(a[3 * i + 1], V(o[3 + J]), a[3 * i + 2] * V(o[6 + J])));
  }
}

/// Column J of (parent rotation a, in registers) * (origin rotation o): as origin_column, with the
/// column pick as a switch so that a stays in registers.
template <int J, class V, class Step>
VCMP_INLINE void origin_column_registers(const Step& st, const V (&a)[9], const simd::Scalar<V>* o, V (&r)[9]) {
  V x, y, z;
  switch (st.src[J]) {
    case 0:
      x = a[0], y = a[3], z = a[6];
      break;
    case 1:
      x = a[1], y = a[4], z = a[7];
      break;
    case 2:
      x = a[2], y = a[5], z = a[8];
      break;
    default:
      for (int i = 0; i < 3; ++i)
        r[3 * i + J] = simd::fma(a[3 * i], V(o[J]), simd::fma(a[3 * i + 1], V(o[3 + J]), a[3 * i + 2] * V(o[6 + J])));
      return;
  }
  if (st.flip >> J & 1u)
    r[J] = -x, r[3 + J] = -y, r[6 + J] = -z;
  else
    r[J] = x, r[3 + J] = y, r[6 + J] = z;
}

/// The joint's motion applied to (r, p), the body frame at q = 0.
template <class V, class Step>
VCMP_INLINE void joint_motion(const V* q, const Step& st, V (&r)[9], V (&p)[3]) {
  if (st.type == JointType::Root) return;
  V value = q[st.dof];
  if (st.scaled) value = simd::fma(V(st.multiplier), value, V(st.offset));
  if (st.type == JointType::Revolute) {
    const auto [s, c] = simd::sincos(value);
    // Columns 0 and 1 turn by the joint angle; signs of permuted parent columns fold into c, s.
    V c0 = c, s0 = s, c1 = c, s1 = s;
    if (st.fold & 1u) c0 = -c, s0 = -s;
    if (st.fold & 2u) c1 = -c, s1 = -s;
    for (int i = 0; i < 3; ++i) {
      const V x = r[3 * i], y = r[3 * i + 1];
      r[3 * i] = simd::fma(x, c0, y * s1);
      r[3 * i + 1] = simd::fnma(x, s0, y * c1);
    }
  } else {
    for (int i = 0; i < 3; ++i) p[i] = simd::fma(r[3 * i + 2], value, p[i]);
  }
}

/// World pose (r, p) of a non-constant body b from its parent's stored pose and q.
template <class V>
VCMP_INLINE void body_pose(const V* q, KinematicsData<V>& d, int b, V (&r)[9], V (&p)[3]) {
  using S = simd::Scalar<V>;
  const auto& st = d.steps[b];
  const S* o = &d.origin[12 * b];
  if (st.parent < 0) {  // parent at the world origin
    for (int i = 0; i < 9; ++i) r[i] = V(o[i]);
    for (int i = 0; i < 3; ++i) p[i] = V(o[9 + i]);
  } else {
    const V* a = d.body_pose[st.parent].r.data();  // read in place (columns are picked at run time)
    for (int i = 0; i < 3; ++i) p[i] = d.body_pose[st.parent].p[i];
    for (int k = 0; k < 3; ++k)
      if (st.p_mask >> k & 1u)
        for (int i = 0; i < 3; ++i) p[i] = simd::fma(a[3 * i + k], V(o[9 + k]), p[i]);
    origin_column<0>(st, a, o, r);
    origin_column<1>(st, a, o, r);
    origin_column<2>(st, a, o, r);
  }
  joint_motion(q, st, r, p);
}

/// World pose (r, p) of body b whose parent's pose (a, ap) is given in registers.
template <class V>
VCMP_INLINE void chained_body_pose(const V* q, const KinematicsData<V>& d, int b, const V (&a)[9], const V (&ap)[3], V (&r)[9], V (&p)[3]) {
  const auto& st = d.steps[b];
  const simd::Scalar<V>* o = &d.origin[12 * b];
  for (int i = 0; i < 3; ++i) p[i] = ap[i];
  for (int k = 0; k < 3; ++k)
    if (st.p_mask >> k & 1u)
      for (int i = 0; i < 3; ++i) p[i] = simd::fma(a[3 * i + k], V(o[9 + k]), p[i]);
  origin_column_registers<0>(st, a, o, r);
  origin_column_registers<1>(st, a, o, r);
  origin_column_registers<2>(st, a, o, r);
  joint_motion(q, st, r, p);
}

template <class V>
VCMP_INLINE void store_pose(KinematicsData<V>& d, int b, const V (&r)[9], const V (&p)[3]) {
  Transform<V>& t = d.body_pose[b];
  for (int i = 0; i < 9; ++i) t.r[i] = r[i];
  for (int i = 0; i < 3; ++i) t.p[i] = p[i];
}

}  // namespace detail

/// World pose of body b from its parent's (already computed) pose.
template <class V>
inline void update_body_pose(const Model& m, const V* q, KinematicsData<V>& d, int b) {
  (void)m;
  if (d.steps[b].constant) return;
  V r[9], p[3];
  detail::body_pose(q, d, b, r, p);
  detail::store_pose(d, b, r, p);
}

namespace detail {

/// One pass over the moving bodies: each pose stays in registers for its chained child. Stores
/// every pose (StoreAll) or only those of bodies with a later unchained child; places the spheres
/// (Spheres) while the pose is in registers.
template <bool StoreAll, bool Spheres, class V>
VCMP_INLINE void kinematics_pass(const V* q, KinematicsData<V>& d) {
  // Pose of the previous moving body. Initialised without a loop: GCC 12 then keeps it in registers.
  V r[9] = {V(0), V(0), V(0), V(0), V(0), V(0), V(0), V(0), V(0)}, p[3] = {V(0), V(0), V(0)};
  for (const int b : d.moving) {
    const auto& st = d.steps[b];
    V nr[9], np[3];
    if (st.chained)
      chained_body_pose(q, d, b, r, p, nr, np);
    else
      body_pose(q, d, b, nr, np);
    for (int i = 0; i < 9; ++i) r[i] = nr[i];
    for (int i = 0; i < 3; ++i) p[i] = np[i];
    if (StoreAll || st.kept) store_pose(d, b, r, p);
    if constexpr (Spheres) place_spheres(d, b, r, p);
  }
}

}  // namespace detail

/// World poses of all bodies.
template <class V>
void forward_kinematics(const Model& m, const V* q, KinematicsData<V>& d) {
  (void)m;
  detail::kinematics_pass<true, false>(q, d);
}

/// World poses of all bodies and the world centres of all collision spheres, each body's spheres
/// placed while its pose is in registers (faster than forward_kinematics then sphere_centres).
template <class V>
void forward_kinematics_spheres(const Model& m, const V* q, KinematicsData<V>& d) {
  (void)m;
  detail::kinematics_pass<true, true>(q, d);
}

/// World centres of all collision spheres (d.sx, d.sy, d.sz) for callers that need no link
/// poses (e.g. collision checking): as forward_kinematics_spheres, but only the poses of bodies
/// with a later unchained child are stored. d.body_pose is otherwise left stale (frame_pose,
/// Jacobians and centre of mass need forward_kinematics).
template <class V>
void forward_kinematics_sphere_centres(const Model& m, const V* q, KinematicsData<V>& d) {
  (void)m;
  detail::kinematics_pass<false, true>(q, d);
}

/// World poses of the listed bodies only (topological order, every needed ancestor listed).
template <class V>
void forward_kinematics_bodies(const Model& m, const V* q, KinematicsData<V>& d, std::span<const int> bodies) {
  for (const int b : bodies) update_body_pose(m, q, d, b);
}

/// World poses of the listed bodies only (topological order, every needed non-constant ancestor
/// listed), as forward_kinematics_bodies, in one pass like forward_kinematics: a pose stays in
/// registers for a child listed right after it. The same numbers as forward_kinematics.
template <class V>
void forward_kinematics_chain(const Model& m, const V* q, KinematicsData<V>& d, std::span<const int> bodies) {
  (void)m;
  V r[9] = {V(0), V(0), V(0), V(0), V(0), V(0), V(0), V(0), V(0)}, p[3] = {V(0), V(0), V(0)};
  int previous = -1;
  for (const int b : bodies) {
    const auto& st = d.steps[b];
    if (st.constant) continue;
    V nr[9], np[3];
    if (previous >= 0 && st.parent == previous)
      detail::chained_body_pose(q, d, b, r, p, nr, np);
    else
      detail::body_pose(q, d, b, nr, np);
    for (int i = 0; i < 9; ++i) r[i] = nr[i];
    for (int i = 0; i < 3; ++i) p[i] = np[i];
    detail::store_pose(d, b, r, p);
    previous = b;
  }
}

/// World centres of all collision spheres (after forward_kinematics).
template <class V>
void sphere_centres(const Model& m, KinematicsData<V>& d) {
  (void)m;
  for (const int b : d.moving) {
    const Transform<V>& t = d.body_pose[b];
    V r[9], p[3];
    for (int i = 0; i < 9; ++i) r[i] = t.r[i];
    for (int i = 0; i < 3; ++i) p[i] = t.p[i];
    detail::place_spheres(d, b, r, p);
  }
}

template <class V>
Transform<V> frame_pose(const Model& m, const KinematicsData<V>& d, int frame) {
  const Frame& f = m.frames[frame];
  return compose(d.body_pose[f.body], lift<V>(f.offset));
}

/// Adds one joint's geometric Jacobian column (6 rows of a row-major matrix with nd columns, column c)
/// for a point in world coordinates; t is the pose of the joint's body.
template <class V>
void add_joint_column(const Body& bb, const Transform<V>& t, const Vec3<V>& point, int nd, int c, V* J) {
  const Vec3<V> axis = column(t, 2);
  const V k = lift<V>(bb.multiplier);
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

/// Geometric Jacobian (rows: linear velocity xyz, angular velocity xyz; world frame) of a
/// point fixed to a body, given in world coordinates. J is row-major 6 x dof.
template <class V>
void point_jacobian(const Model& m, const KinematicsData<V>& d, int body, const Vec3<V>& point, V* J) {
  const int nd = m.dof_count();
  for (int i = 0; i < 6 * nd; ++i) J[i] = V(0);
  if (body < 0) return;
  for (int b : m.bodies[body].chain) add_joint_column(m.bodies[b], d.body_pose[b], point, nd, m.bodies[b].dof, J);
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

/// Rows x, y and (rows = 3) z of the centre-of-mass Jacobian (rows x dof, row-major, J overwritten),
/// from each massive body's centre of mass in the world frame, centre(b); moment: body_count() scratch.
template <class V, class Centre>
void com_jacobian_from_centres(const Model& m, const KinematicsData<V>& d, const Centre& centre, int rows, std::vector<Vec3<V>>& moment,
                               V* J) {
  const int nd = m.dof_count();
  for (int i = 0; i < rows * nd; ++i) J[i] = V(0);
  // Sub-tree mass-weighted centres: column of joint b is axis_b x (c_sub(b) - o_b) * m_sub(b) / M.
  for (auto& v : moment) v = {V(0), V(0), V(0)};
  for (int b = m.body_count() - 1; b >= 0; --b) {
    const Body& body = m.bodies[b];
    if (body.mass != 0) {
      const Vec3<V> p = centre(b);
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
    if (rows == 3) J[2 * nd + c] = simd::fma(k, v.z, J[2 * nd + c]);
  }
}

/// Jacobian of the centre of mass (3 x dof, row-major).
template <class V>
void com_jacobian(const Model& m, KinematicsData<V>& d, V* J) {
  const auto centre = [&](int b) { return apply(d.body_pose[b], lift<V>(m.bodies[b].com)); };
  com_jacobian_from_centres(m, d, centre, 3, d.moment, J);
}

}  // namespace vcmp
