// Batched evaluation of one constraint: hinged residual and Jacobian, for any lane type.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/constraint/so3.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace vcmp {

/// A constant transform in the lane scalar S, with the structure of its rotation, for products
/// with batched poses that leave out its zero entries (compose_constant, constant_apply): the
/// numbers of compose() / apply() with the lifted transform, the sign of a zero
/// aside (a term a * 0 adds only a zero). Most frame offsets and targets turn by multiples of 90
/// degrees or about one axis, so most entries are zero.
template <class S>
struct ConstantPose {
  S r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, p[3] = {0, 0, 0};
  bool identity = true;
  std::uint8_t col[3] = {1, 2, 4}, row[3] = {1, 2, 4};  // bit k of col[j]: r[3k + j] != 0; of row[i]: r[3i + k] != 0
  std::uint8_t p_mask = 0;                              // bit k: p[k] != 0
  ConstantPose() = default;
  explicit ConstantPose(const Transformd& t) {
    const Transformd id = Transformd::identity();
    identity = t.r == id.r && t.p == id.p;
    for (int i = 0; i < 9; ++i) r[i] = static_cast<S>(t.r[i]);
    for (int i = 0; i < 3; ++i) p[i] = static_cast<S>(t.p[i]);
    set_masks();
  }
  /// The inverse, as inverse(lift(t)) computes it in S.
  ConstantPose inverse() const {
    ConstantPose o;
    o.identity = identity;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) o.r[3 * i + j] = r[3 * j + i];
    for (int i = 0; i < 3; ++i) o.p[i] = -simd::fma(r[i], p[0], simd::fma(r[3 + i], p[1], r[6 + i] * p[2]));
    o.set_masks();
    return o;
  }

 private:
  void set_masks() {
    for (int k = 0; k < 3; ++k) {
      col[k] = row[k] = 0;
      for (int t = 0; t < 3; ++t) {
        if (r[3 * t + k] != S(0)) col[k] |= static_cast<std::uint8_t>(1u << t);
        if (r[3 * k + t] != S(0)) row[k] |= static_cast<std::uint8_t>(1u << t);
      }
    }
    p_mask = 0;
    for (int k = 0; k < 3; ++k)
      if (p[k] != S(0)) p_mask |= static_cast<std::uint8_t>(1u << k);
  }
};

/// compose(a, lift(b)) without b's zero entries.
template <class V>
Transform<V> compose_constant(const Transform<V>& a, const ConstantPose<simd::Scalar<V>>& b) {
  if (b.identity) return a;  // compose() with the identity gives a
  Transform<V> o;
  for (int j = 0; j < 3; ++j) {
    V x = V(0), y = V(0), z = V(0);
    bool first = true;
    for (int k = 2; k >= 0; --k) {  // compose()'s order: the k = 2 product innermost
      if (!(b.col[j] >> k & 1u)) continue;
      const V w = V(b.r[3 * k + j]);
      if (first) {
        x = a.r[k] * w, y = a.r[3 + k] * w, z = a.r[6 + k] * w;
        first = false;
      } else {
        x = simd::fma(a.r[k], w, x), y = simd::fma(a.r[3 + k], w, y), z = simd::fma(a.r[6 + k], w, z);
      }
    }
    o.r[j] = x, o.r[3 + j] = y, o.r[6 + j] = z;
  }
  V x = a.p[0], y = a.p[1], z = a.p[2];
  for (int k = 2; k >= 0; --k) {  // apply(a, b.p)
    if (!(b.p_mask >> k & 1u)) continue;
    const V w = V(b.p[k]);
    x = simd::fma(a.r[k], w, x), y = simd::fma(a.r[3 + k], w, y), z = simd::fma(a.r[6 + k], w, z);
  }
  o.p = {x, y, z};
  return o;
}

/// apply(lift(b), v) without b's zero entries.
template <class V>
Vec3<V> constant_apply(const ConstantPose<simd::Scalar<V>>& b, const Vec3<V>& v) {
  const V in[3] = {v.x, v.y, v.z};
  V out[3];
  for (int i = 0; i < 3; ++i) {
    V acc = V(b.p[i]);
    for (int k = 2; k >= 0; --k)
      if (b.row[i] >> k & 1u) acc = simd::fma(V(b.r[3 * i + k]), in[k], acc);
    out[i] = acc;
  }
  return {out[0], out[1], out[2]};
}

/// lift(t) from t's values in the lane scalar (the same numbers).
template <class V>
Transform<V> lift_constant(const ConstantPose<simd::Scalar<V>>& t) {
  Transform<V> o;
  for (int i = 0; i < 9; ++i) o.r[i] = V(t.r[i]);
  for (int i = 0; i < 3; ++i) o.p[i] = V(t.p[i]);
  return o;
}

/// A pose constraint's constants in the lane scalar, for the projector's residual: the offset of
/// its frame, its own offset, the target and the target's inverse.
template <class S>
struct PoseConstants {
  ConstantPose<S> frame_offset, offset, target, target_inverse;
  PoseConstants() = default;
  PoseConstants(const Model& m, const Constraint& c)
      : frame_offset(m.frames[c.frame].offset), offset(c.offset), target(c.target), target_inverse(target.inverse()) {}
};

/// A constraint's row bounds (at most 6 rows) in the lane scalar, the values lift() gives, and
/// which rows have lower < upper (bit r): converted once, not per evaluation.
template <class S>
struct LaneBounds {
  std::array<S, 6> lower{}, upper{};
  unsigned ranged = 0;
  LaneBounds() = default;
  explicit LaneBounds(const Constraint& c) {
    for (int r = 0; r < c.rows && r < 6; ++r) {
      lower[r] = static_cast<S>(c.lower[r]);
      upper[r] = static_cast<S>(c.upper[r]);
      if (c.lower[r] < c.upper[r]) ranged |= 1u << r;
    }
  }
};

/// What a constraint's residual evaluation leaves for its Jacobian (evaluate_residual, then
/// evaluate_jacobian at the same q): the raw values and the intermediate quantities of its kind.
template <class V>
struct EvalCache {
  std::array<V, 6> f;      // raw values (rows; the hinge of the Jacobian reads them)
  Vec3<V> a, b, d;         // pose: origins of H and G, H - G; distance: the two points, their difference
  std::array<V, 9> M;      // pose: world vectors -> error frame
  Vec3<V> phi;             // pose: log of the error rotation
  V theta, len;            // pose: |phi|; distance: the length
  V on, interior, ux, uy;  // CoM: outside the polygon (1/0), on an edge's interior (1/0), that edge's direction
};

/// Per-thread memory for evaluating the constraints of one set.
template <class V>
struct EvalScratch {
  std::optional<KinematicsData<V>> kin;
  std::vector<V> ja, jb, value, juser;
  std::vector<EvalCache<V>> cache;  // per constraint of the set (evaluate_residual -> evaluate_jacobian)
  // CoM constraints: each body's centre of mass in the world (the residual's, reused by the
  // Jacobian) and the sub-tree moments of the Jacobian.
  std::vector<Vec3<V>> com_p, moment;
  std::vector<PoseConstants<simd::Scalar<V>>> pose;  // per constraint of the set (pose constraints)
  std::vector<LaneBounds<simd::Scalar<V>>> bounds;   // per constraint of the set (at most 6 rows)
  explicit EvalScratch(const ConstraintSet& set) {
    const int nd = set.dof();
    if (set.model()) {
      kin.emplace(*set.model());
      com_p.resize(set.model()->bodies.size());
      moment.resize(set.model()->bodies.size());
    }
    for (const Constraint& c : set.constraints())
      pose.push_back(set.model() && c.type == ConstraintType::Pose ? PoseConstants<simd::Scalar<V>>(*set.model(), c)
                                                                   : PoseConstants<simd::Scalar<V>>());
    for (const Constraint& c : set.constraints()) bounds.emplace_back(c);
    ja.assign(6 * nd, V(0));
    jb.assign(6 * nd, V(0));
    value.assign(std::max(set.max_rows(), 6), V(0));
    cache.resize(set.size());
  }
};

namespace detail {

/// e = f - clamp(f, lower, upper).
template <class V>
void hinge_residual(const Constraint& c, const V* f, V* e) {
  for (int r = 0; r < c.rows; ++r) {
    const V lo = lift<V>(c.lower[r]), hi = lift<V>(c.upper[r]);
    e[r] = f[r] - simd::clamp(f[r], lo, hi);
  }
}

/// hinge_residual with c's bounds given in the lane scalar (c.rows <= 6): the same values.
template <class V>
void hinge_residual(const Constraint& c, const LaneBounds<simd::Scalar<V>>& b, const V* f, V* e) {
  for (int r = 0; r < c.rows; ++r) e[r] = f[r] - simd::clamp(f[r], V(b.lower[r]), V(b.upper[r]));
}

/// Lanes where row r's value f_r lies within its bounds (the hinge's flat part; false on
/// equality rows).
template <class V>
simd::Mask<V> inside_bounds(const Constraint& c, int r, const V& f_r) {
  if (!(c.lower[r] < c.upper[r])) return simd::mask_false<V>();
  return so3::mask_and<V>(f_r >= lift<V>(c.lower[r]), f_r <= lift<V>(c.upper[r]));
}

/// inside_bounds with the bounds given in the lane scalar: the same lanes.
template <class V>
simd::Mask<V> inside_bounds(const LaneBounds<simd::Scalar<V>>& b, int r, const V& f_r) {
  if (!(b.ranged >> r & 1u)) return simd::mask_false<V>();
  return so3::mask_and<V>(f_r >= V(b.lower[r]), f_r <= V(b.upper[r]));
}

/// Rows strictly inside their bounds get a zero Jacobian (only c.cols are touched: the other
/// columns are zero).
template <class V>
void hinge_jacobian(const Constraint& c, int nd, const V* f, V* J) {
  for (int r = 0; r < c.rows; ++r) {
    if (!(c.lower[r] < c.upper[r])) continue;
    const auto inside = inside_bounds(c, r, f[r]);
    V* row = J + r * nd;
    for (int j : c.cols) row[j] = simd::select(inside, V(0), row[j]);
  }
}

/// Adds the geometric Jacobian columns (6 x nd, row-major) of the joints of `chain` for a point
/// (world coordinates) to J; J's columns of these joints must be zeroed first.
template <class V>
void chain_point_jacobian(const Model& m, const KinematicsData<V>& d, const std::vector<int>& chain, const Vec3<V>& point, V* J) {
  const int nd = m.dof_count();
  for (int b : chain)
    if (m.bodies[b].dof >= 0) add_joint_column(m.bodies[b], d.body_pose[b], point, nd, m.bodies[b].dof, J);
}

/// Zeroes the columns `cols` of `rows` rows of a row-major matrix with nd columns.
template <class V>
void zero_columns(V* J, int rows, int nd, const std::vector<int>& cols) {
  for (int r = 0; r < rows; ++r)
    for (int col : cols) J[r * nd + col] = V(0);
}

inline bool is_identity(const Transformd& t) {
  const Transformd id = Transformd::identity();
  return t.r == id.r && t.p == id.p;
}

/// frame_pose(frame) * offset, skipping products with identities (frame on its body's origin,
/// no offset): a product with the identity returns its other factor, so the values are the same.
template <class V>
Transform<V> frame_pose_times(const Model& m, const KinematicsData<V>& kin, int frame, const Transformd& offset) {
  const Frame& f = m.frames[frame];
  Transform<V> t = is_identity(f.offset) ? kin.body_pose[f.body] : compose(kin.body_pose[f.body], lift<V>(f.offset));
  if (!is_identity(offset)) t = compose(t, lift<V>(offset));
  return t;
}

/// frame_pose(frame) * offset from the constants of a pose constraint's frame (F) and offset (O):
/// frame_pose_times' numbers, the sign of a zero aside.
template <class V>
Transform<V> frame_pose_times(const Model& m, const KinematicsData<V>& kin, int frame, const ConstantPose<simd::Scalar<V>>& F,
                              const ConstantPose<simd::Scalar<V>>& O) {
  return compose_constant(compose_constant(kin.body_pose[m.frames[frame].body], F), O);
}

/// frame_pose_times(frame, offset) with the frame's offset (F) and the offset (O) given as constants:
/// the same products (the lifted offsets, skipped when identities), with the identity tests and the
/// conversions to the lane scalar done once (8 lanes: 144 -> 93 instructions per call).
template <class V>
Transform<V> frame_pose_lifted(const Model& m, const KinematicsData<V>& kin, int frame, const ConstantPose<simd::Scalar<V>>& F,
                               const ConstantPose<simd::Scalar<V>>& O) {
  const Transform<V>& body = kin.body_pose[m.frames[frame].body];
  Transform<V> t = F.identity ? body : compose(body, lift_constant<V>(F));
  if (!O.identity) t = compose(t, lift_constant<V>(O));
  return t;
}

/// The origin of frame_pose_times(frame, F, O) (the same numbers, the sign of a zero aside),
/// without its rotation when O does not move the origin: only the columns of the body's rotation
/// along which F moves the origin are read.
template <class V>
Vec3<V> frame_point_times(const Model& m, const KinematicsData<V>& kin, int frame, const ConstantPose<simd::Scalar<V>>& F,
                          const ConstantPose<simd::Scalar<V>>& O) {
  if (O.p_mask != 0) return translation(frame_pose_times(m, kin, frame, F, O));
  const Transform<V>& t = kin.body_pose[m.frames[frame].body];
  V x = t.p[0], y = t.p[1], z = t.p[2];
  for (int k = 2; k >= 0; --k) {  // apply(t, F.p)
    if (!(F.p_mask >> k & 1u)) continue;
    const V w = V(F.p[k]);
    x = simd::fma(t.r[k], w, x), y = simd::fma(t.r[3 + k], w, y), z = simd::fma(t.r[6 + k], w, z);
  }
  return {x, y, z};
}

/// `skip_free_rotation` and c.rotation_free: the rotation rows' raw values are written as zero
/// (their bounds hold either way, so the residual and the hinged Jacobian are unchanged) and the log
/// map is not computed; the position rows are the same values.
template <class V>
void pose_residual(const Model& m, const Constraint& c, const KinematicsData<V>& kin, const PoseConstants<simd::Scalar<V>>& pc,
                   EvalCache<V>& k, bool skip_free_rotation = false) {
  const ConstantPose<simd::Scalar<V>>& Ti = pc.target_inverse;
  if (skip_free_rotation && c.rotation_free && c.base_frame < 0) {  // the origin of H only
    for (int i = 0; i < 9; ++i) k.M[i] = V(Ti.r[i]);                // T.r transposed
    k.a = frame_point_times(m, kin, c.frame, pc.frame_offset, pc.offset);
    k.d = {V(0), V(0), V(0)};
    const Vec3<V> p = constant_apply(Ti, k.a);
    k.phi = {V(0), V(0), V(0)};
    k.theta = V(0);
    k.f = {p.x, p.y, p.z, V(0), V(0), V(0)};
    return;
  }
  // The whole pose: the plain products (with ConstantPose's loops the held-orientation residual
  // took more instructions, lpo +3.7% per project() call), of frame_pose_times(c.frame, c.offset)
  // and lift(c.target) with the constants' lane-scalar values and identity flags (precomputed).
  const Transform<V> H = frame_pose_lifted(m, kin, c.frame, pc.frame_offset, pc.offset);
  const Transform<V> T = lift_constant<V>(pc.target);
  Transform<V> rel = H;  // pose of H in the base frame
  Vec3<V> d{V(0), V(0), V(0)};
  if (c.base_frame >= 0) {
    const Transform<V> G = frame_pose_times(m, kin, c.base_frame, Transformd::identity());
    k.b = translation(G);
    rel = compose(inverse(G), H);
    d = translation(H) - translation(G);
    const Transform<V> Mt = compose(G, T);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) k.M[3 * i + j] = Mt.r[3 * j + i];
  } else {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) k.M[3 * i + j] = T.r[3 * j + i];
  }
  k.a = translation(H);
  k.d = d;
  if (skip_free_rotation && c.rotation_free) {
    const Vec3<V> p = apply(inverse(T), translation(rel));  // compose(inverse(T), rel).p
    k.phi = {V(0), V(0), V(0)};
    k.theta = V(0);
    k.f = {p.x, p.y, p.z, V(0), V(0), V(0)};
    return;
  }
  const Transform<V> E = compose(inverse(T), rel);
  k.phi = so3::log(E.r, &k.theta);
  k.f[0] = E.p[0];
  k.f[1] = E.p[1];
  k.f[2] = E.p[2];
  k.f[3] = k.phi.x;
  k.f[4] = k.phi.y;
  k.f[5] = k.phi.z;
}

/// One joint's geometric Jacobian column for a point (world coordinates): linear l, angular w;
/// the values add_joint_column adds to a zeroed column.
template <class V>
VCMP_INLINE void joint_column(const Body& bb, const Transform<V>& t, const Vec3<V>& point, Vec3<V>& l, Vec3<V>& w) {
  const Vec3<V> axis = column(t, 2);
  const V k = lift<V>(bb.multiplier);
  const V zero = V(0);
  if (bb.type == JointType::Revolute) {
    const Vec3<V> v = cross(axis, point - translation(t));
    l = {simd::fma(k, v.x, zero), simd::fma(k, v.y, zero), simd::fma(k, v.z, zero)};
    w = {simd::fma(k, axis.x, zero), simd::fma(k, axis.y, zero), simd::fma(k, axis.z, zero)};
  } else if (bb.type == JointType::Prismatic) {
    l = {simd::fma(k, axis.x, zero), simd::fma(k, axis.y, zero), simd::fma(k, axis.z, zero)};
    w = {zero, zero, zero};
  } else {
    l = w = {zero, zero, zero};
  }
}

/// A joint of the reference frame's chain (chain_b), in a pose constraint's error: -v_G + d x w_G
/// (linear) and -w_G (angular), with v_G, w_G its joint_column at `point` and d the error's offset.
template <class V>
VCMP_INLINE void base_joint_column(const Body& bb, const Transform<V>& t, const Vec3<V>& point, const Vec3<V>& d, Vec3<V>& l, Vec3<V>& w) {
  Vec3<V> g, gw;
  joint_column(bb, t, point, g, gw);
  const V zero = V(0);
  l = {zero - g.x + simd::fnma(d.z, gw.y, d.y * gw.z), zero - g.y + simd::fnma(d.x, gw.z, d.z * gw.x),
       zero - g.z + simd::fnma(d.y, gw.x, d.x * gw.y)};
  w = {zero - gw.x, zero - gw.y, zero - gw.z};
}

/// J column col of a pose constraint from the frame's linear / angular velocity (error frame: M, N).
template <class V>
VCMP_INLINE void pose_column(const std::array<V, 9>& M, const std::array<V, 9>& N, const Vec3<V>& l, const Vec3<V>& w, int nd, int col,
                             V* J) {
  for (int i = 0; i < 3; ++i) {
    J[i * nd + col] = simd::fma(M[3 * i], l.x, simd::fma(M[3 * i + 1], l.y, M[3 * i + 2] * l.z));
    J[(3 + i) * nd + col] = simd::fma(N[3 * i], w.x, simd::fma(N[3 * i + 1], w.y, N[3 * i + 2] * w.z));
  }
}

template <class V>
void pose_jacobian(const Model& m, const Constraint& c, EvalScratch<V>& s, const EvalCache<V>& k, V* J) {
  const int nd = m.dof_count();
  const KinematicsData<V>& kin = *s.kin;
  const bool relative = c.base_frame >= 0;
  const std::array<V, 9>& M = k.M;
  const Vec3<V>& d = k.d;
  const std::array<V, 9> L = so3::left_jacobian_inverse(k.phi, k.theta);
  std::array<V, 9> N;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) N[3 * i + j] = simd::fma(L[3 * i], M[j], simd::fma(L[3 * i + 1], M[3 + j], L[3 * i + 2] * M[6 + j]));
  if (c.distinct_dofs) {
    // Each column comes from one body of one chain: written directly, no 6 x nd buffers. The
    // arithmetic is the buffered one's with the other chain's (zero) terms left out.
    Vec3<V> l, w;
    for (int b : c.chain_a) {
      const Body& bb = m.bodies[b];
      if (bb.dof < 0) continue;
      joint_column(bb, kin.body_pose[b], k.a, l, w);
      pose_column(M, N, l, w, nd, bb.dof, J);
    }
    for (int b : c.chain_b) {  // the base frame's joints
      const Body& bb = m.bodies[b];
      if (bb.dof < 0) continue;
      base_joint_column(bb, kin.body_pose[b], k.b, d, l, w);
      pose_column(M, N, l, w, nd, bb.dof, J);
    }
    return;
  }
  if (relative) {
    zero_columns(s.ja.data(), 6, nd, c.cols);
    chain_point_jacobian(m, kin, c.chain_b, k.b, s.ja.data());
  }
  zero_columns(s.jb.data(), 6, nd, c.cols);
  chain_point_jacobian(m, kin, c.chain_a, k.a, s.jb.data());
  const V* jb = s.jb.data();
  const V* ja = s.ja.data();
  for (int col : c.cols) {
    V lx = jb[col], ly = jb[nd + col], lz = jb[2 * nd + col];
    V ax = jb[3 * nd + col], ay = jb[4 * nd + col], az = jb[5 * nd + col];
    if (relative) {
      const V bx = ja[3 * nd + col], by = ja[4 * nd + col], bz = ja[5 * nd + col];
      // v_H - v_G + d x w_G
      lx = lx - ja[col] + simd::fnma(d.z, by, d.y * bz);
      ly = ly - ja[nd + col] + simd::fnma(d.x, bz, d.z * bx);
      lz = lz - ja[2 * nd + col] + simd::fnma(d.y, bx, d.x * by);
      ax = ax - bx;
      ay = ay - by;
      az = az - bz;
    }
    for (int i = 0; i < 3; ++i) {
      J[i * nd + col] = simd::fma(M[3 * i], lx, simd::fma(M[3 * i + 1], ly, M[3 * i + 2] * lz));
      J[(3 + i) * nd + col] = simd::fma(N[3 * i], ax, simd::fma(N[3 * i + 1], ay, N[3 * i + 2] * az));
    }
  }
}

/// The columns of pose_jacobian_rows with NP position rows, then NR - NP rotation rows, whose
/// coefficient rows (of M or N) are co[3 t .. 3 t + 2]: a fixed count, so they stay in registers.
/// Row t's entries are zero in the lanes of inside[t] (the hinge, applied before the store).
template <int NP, int NR, class V>
void pose_rows_columns(const Model& m, const Constraint& c, const KinematicsData<V>& kin, const EvalCache<V>& k,
                       const std::array<V, 18>& cf, const std::array<simd::Mask<V>, 6>& in, V* J) {
  // cf and in are read in place (fixed indices): a copy into local arrays was a memcpy call per
  // Jacobian (8 lanes: 76 instructions of 620 here) and stayed in memory anyway.
  const int nd = m.dof_count();
  const V zero = V(0);
  const auto write = [&](const Vec3<V>& l, const Vec3<V>& w, int col) {
    V* out = J + col;
    for (int t = 0; t < NP; ++t)
      out[t * nd] = simd::select(in[t], zero, simd::fma(cf[3 * t], l.x, simd::fma(cf[3 * t + 1], l.y, cf[3 * t + 2] * l.z)));
    for (int t = NP; t < NR; ++t)
      out[t * nd] = simd::select(in[t], zero, simd::fma(cf[3 * t], w.x, simd::fma(cf[3 * t + 1], w.y, cf[3 * t + 2] * w.z)));
  };
  Vec3<V> l, w;
  for (int b : c.chain_a) {
    const Body& bb = m.bodies[b];
    if (bb.dof < 0) continue;
    joint_column(bb, kin.body_pose[b], k.a, l, w);
    write(l, w, bb.dof);
  }
  for (int b : c.chain_b) {  // the base frame's joints, as pose_jacobian
    const Body& bb = m.bodies[b];
    if (bb.dof < 0) continue;
    base_joint_column(bb, kin.body_pose[b], k.b, k.d, l, w);
    write(l, w, bb.dof);
  }
}

/// Rows rows[0..nr) (increasing, 1 <= nr <= 6) of a pose constraint's hinged Jacobian
/// (c.distinct_dofs), row t of J being row rows[t] (stride nd), columns c.cols only (the others are
/// not written). Every entry is the value jacobian_rows gives; N (and the log map's left Jacobian)
/// only when a rotation row is asked for.
template <class V>
void pose_jacobian_rows(const Model& m, const Constraint& c, const LaneBounds<simd::Scalar<V>>& bounds, EvalScratch<V>& s,
                        const EvalCache<V>& k, const int* rows, int nr, V* J) {
  const std::array<V, 9>& M = k.M;
  // Row t's coefficients: M's row (position rows, the first np) or N's (rotation rows).
  std::array<V, 18> co;
  int np = 0;
  while (np < nr && rows[np] < 3) ++np;
  for (int t = 0; t < np; ++t)
    for (int j = 0; j < 3; ++j) co[3 * t + j] = M[3 * rows[t] + j];
  if (np < nr) {
    const std::array<V, 9> L = so3::left_jacobian_inverse(k.phi, k.theta);
    for (int t = np; t < nr; ++t) {
      const int i = rows[t] - 3;
      for (int j = 0; j < 3; ++j) co[3 * t + j] = simd::fma(L[3 * i], M[j], simd::fma(L[3 * i + 1], M[3 + j], L[3 * i + 2] * M[6 + j]));
    }
  }
  // hinge_jacobian on these rows: zero in the lanes strictly inside the row's bounds.
  std::array<simd::Mask<V>, 6> inside;
  for (int t = 0; t < nr; ++t) inside[t] = inside_bounds(bounds, rows[t], k.f[rows[t]]);
  const KinematicsData<V>& kin = *s.kin;
  switch (4 * np + (nr - np)) {
#define VCMP_POSE_ROWS(P, R)                                  \
  case 4 * P + R:                                             \
    pose_rows_columns<P, P + R>(m, c, kin, k, co, inside, J); \
    break;
    VCMP_POSE_ROWS(0, 1)
    VCMP_POSE_ROWS(0, 2)
    VCMP_POSE_ROWS(0, 3)
    VCMP_POSE_ROWS(1, 0)
    VCMP_POSE_ROWS(1, 1)
    VCMP_POSE_ROWS(1, 2)
    VCMP_POSE_ROWS(1, 3)
    VCMP_POSE_ROWS(2, 0)
    VCMP_POSE_ROWS(2, 1)
    VCMP_POSE_ROWS(2, 2)
    VCMP_POSE_ROWS(2, 3)
    VCMP_POSE_ROWS(3, 0)
    VCMP_POSE_ROWS(3, 1)
    VCMP_POSE_ROWS(3, 2)
    VCMP_POSE_ROWS(3, 3)
#undef VCMP_POSE_ROWS
    default:
      break;
  }
}

/// The residual's centre of mass: centre_of_mass()'s sum, keeping each body's centre in s.com_p.
template <class V>
void com_residual(const Model& m, const Constraint& c, EvalScratch<V>& s, EvalCache<V>& k) {
  using S = simd::Scalar<V>;
  const KinematicsData<V>& kin = *s.kin;
  Vec3<V> cm{V(0), V(0), V(0)};
  for (int b = 0; b < m.body_count(); ++b) {
    const Body& body = m.bodies[b];
    if (body.mass == 0) continue;
    const Vec3<V> p = apply(kin.body_pose[b], lift<V>(body.com));
    s.com_p[b] = p;
    const V w = lift<V>(body.mass / m.total_mass);
    cm = {simd::fma(w, p.x, cm.x), simd::fma(w, p.y, cm.y), simd::fma(w, p.z, cm.z)};
  }
  const int n = static_cast<int>(c.polygon.size());
  V best = V(S(1e30)), px = V(0), py = V(0), ux = V(0), uy = V(0), interior = V(0);
  auto outside = simd::mask_false<V>();
  for (int i = 0; i < n; ++i) {
    const auto& a = c.polygon[i];
    const auto& b = c.polygon[(i + 1) % n];
    const double ex = b[0] - a[0], ey = b[1] - a[1], len2 = ex * ex + ey * ey, len = std::sqrt(len2);
    const V rx = cm.x - lift<V>(a[0]), ry = cm.y - lift<V>(a[1]);
    const V t = simd::fma(rx, lift<V>(ex / len2), ry * lift<V>(ey / len2));
    const V tc = simd::clamp(t, V(0), V(S(1)));
    const V qx = simd::fma(tc, lift<V>(ex), lift<V>(a[0])), qy = simd::fma(tc, lift<V>(ey), lift<V>(a[1]));
    const V dx = cm.x - qx, dy = cm.y - qy;
    const V dist2 = simd::fma(dx, dx, dy * dy);
    outside = so3::mask_or<V>(outside, simd::fnma(lift<V>(ey), rx, lift<V>(ex) * ry) < V(0));
    const auto closer = dist2 < best;
    best = simd::select(closer, dist2, best);
    px = simd::select(closer, qx, px);
    py = simd::select(closer, qy, py);
    ux = simd::select(closer, lift<V>(ex / len), ux);
    uy = simd::select(closer, lift<V>(ey / len), uy);
    interior = simd::select(closer, simd::select(so3::mask_and<V>(t > V(0), t < V(S(1))), V(S(1)), V(0)), interior);
  }
  k.f[0] = simd::select(outside, cm.x - px, V(0));
  k.f[1] = simd::select(outside, cm.y - py, V(0));
  k.on = simd::select(outside, V(S(1)), V(0));
  k.interior = interior;
  k.ux = ux;
  k.uy = uy;
}

/// The two rows of a CoM constraint: com_jacobian()'s x and y rows (its arithmetic, from the body
/// centres the residual left in s.com_p; the z row is not needed), times the hinge's d(c - p)/dc.
/// Inside the polygon in every lane the rows are zero (written directly; they may differ from the
/// products by the sign of a zero only, which no sum, product or step distinguishes).
template <class V>
void com_jacobian_rows(const Model& m, EvalScratch<V>& s, const EvalCache<V>& k, V* J) {
  using S = simd::Scalar<V>;
  const int nd = m.dof_count();
  if (!simd::any(k.on > V(0))) {
    for (int col = 0; col < 2 * nd; ++col) J[col] = V(0);
    return;
  }
  V* jc = s.ja.data();
  const auto centre = [&](int b) -> const Vec3<V>& { return s.com_p[b]; };
  com_jacobian_from_centres(m, *s.kin, centre, 2, s.moment, jc);
  // d(c - p)/dc = I - u u^T on an edge's interior, I at a vertex, 0 inside.
  const V on = k.on, interior = k.interior, ux = k.ux, uy = k.uy;
  const V a00 = on * (V(S(1)) - interior * ux * ux), a01 = -on * interior * ux * uy, a11 = on * (V(S(1)) - interior * uy * uy);
  for (int col = 0; col < nd; ++col) {
    J[col] = simd::fma(a00, jc[col], a01 * jc[nd + col]);
    J[nd + col] = simd::fma(a01, jc[col], a11 * jc[nd + col]);
  }
}

template <class V>
void distance_residual(const Model& m, const Constraint& c, const KinematicsData<V>& kin, EvalCache<V>& k) {
  k.a = apply(frame_pose_times(m, kin, c.frame, Transformd::identity()), lift<V>(c.point));
  k.b = apply(frame_pose_times(m, kin, c.frame_b, Transformd::identity()), lift<V>(c.point_b));
  k.d = k.a - k.b;
  k.len = simd::sqrt(squared_norm(k.d));
  k.f[0] = k.len;
}

template <class V>
void distance_jacobian(const Model& m, const Constraint& c, EvalScratch<V>& s, const EvalCache<V>& k, V* J) {
  using S = simd::Scalar<V>;
  const int nd = m.dof_count();
  zero_columns(s.ja.data(), 6, nd, c.cols);
  zero_columns(s.jb.data(), 6, nd, c.cols);
  chain_point_jacobian(m, *s.kin, c.chain_a, k.a, s.ja.data());
  chain_point_jacobian(m, *s.kin, c.chain_b, k.b, s.jb.data());
  const V inv = V(S(1)) / simd::max(k.len, V(S(1e-12)));
  const V ux = k.d.x * inv, uy = k.d.y * inv, uz = k.d.z * inv;
  const V* ja = s.ja.data();
  const V* jb = s.jb.data();
  for (int col : c.cols)
    J[col] = simd::fma(ux, ja[col] - jb[col], simd::fma(uy, ja[nd + col] - jb[nd + col], uz * (ja[2 * nd + col] - jb[2 * nd + col])));
}

/// Raw values of a robot constraint c into f and k.f, and what its Jacobian needs into k.
template <class V>
void residual_values(const ConstraintSet& set, const Constraint& c, EvalScratch<V>& s, EvalCache<V>& k, V* f,
                     bool skip_free_rotation = false) {
  switch (c.type) {
    case ConstraintType::Pose: {
      const Constraint* first = set.constraints().data();
      const std::less<const Constraint*> before;
      if (!before(&c, first) && before(&c, first + s.pose.size()))
        pose_residual(*set.model(), c, *s.kin, s.pose[static_cast<std::size_t>(&c - first)], k, skip_free_rotation);
      else  // not a constraint of the set
        pose_residual(*set.model(), c, *s.kin, PoseConstants<simd::Scalar<V>>(*set.model(), c), k, skip_free_rotation);
      break;
    }
    case ConstraintType::ComPolygon:
      com_residual(*set.model(), c, s, k);
      break;
    case ConstraintType::Distance:
      distance_residual(*set.model(), c, *s.kin, k);
      break;
    case ConstraintType::User:
      return;  // not cached: evaluate() and evaluate_jacobian() call the functor
  }
  for (int r = 0; r < c.rows; ++r) f[r] = k.f[r];
}

/// J of c (the other columns zeroed unless `clean`) from what residual_values left in k.
template <class V>
void jacobian_rows(const ConstraintSet& set, const Constraint& c, EvalScratch<V>& s, const EvalCache<V>& k, V* J, bool clean) {
  const int nd = set.dof();
  if (!clean) zero_columns(J, c.rows, nd, c.other_cols);
  switch (c.type) {
    case ConstraintType::Pose:
      pose_jacobian(*set.model(), c, s, k, J);
      break;
    case ConstraintType::ComPolygon:
      com_jacobian_rows(*set.model(), s, k, J);
      break;
    case ConstraintType::Distance:
      distance_jacobian(*set.model(), c, s, k, J);
      break;
    case ConstraintType::User:
      break;
  }
  hinge_jacobian(c, nd, k.f.data(), J);
}

}  // namespace detail

/// Hinged residual e (c.rows) and Jacobian J (c.rows x dof, row-major) of constraint c at q.
/// Needs the poses of c.bodies (forward_kinematics_bodies) for robot constraints.
/// J = nullptr: the residual only (no Jacobian work). `clean`: J's entries outside c.cols are
/// already zero (left as they are); otherwise every entry of J is written.
template <class V>
void evaluate(const ConstraintSet& set, const Constraint& c, const V* q, EvalScratch<V>& s, V* e, V* J, bool clean = false) {
  const int nd = set.dof();
  V* f = s.value.data();
  if (c.type == ConstraintType::User) {
    if (J) {
      for (int i = 0; i < c.rows * nd; ++i) J[i] = V(0);
      c.user->get<V>()(q, f, J);
    } else {  // the functor always fills a Jacobian
      s.juser.resize(static_cast<std::size_t>(c.rows) * nd);
      for (auto& x : s.juser) x = V(0);
      c.user->get<V>()(q, f, s.juser.data());
    }
    detail::hinge_residual(c, f, e);
    if (J) detail::hinge_jacobian(c, nd, f, J);
    return;
  }
  EvalCache<V> k;
  detail::residual_values(set, c, s, k, f);
  detail::hinge_residual(c, f, e);
  if (J) detail::jacobian_rows(set, c, s, k, J, clean);
}

/// Residual e of constraint `ci` of the set at q (the poses of its bodies computed), keeping what
/// its Jacobian needs in s.cache[ci]. The residual and the Jacobian are evaluate()'s; a pose whose
/// rotation rows never bind (Constraint::rotation_free) skips the log map, and its rotation rows'
/// raw values in s.value are then zero (evaluate() gives the log map there).
template <class V>
void evaluate_residual(const ConstraintSet& set, std::size_t ci, const V* q, EvalScratch<V>& s, V* e) {
  const Constraint& c = set[ci];
  if (c.type == ConstraintType::User) return evaluate<V>(set, c, q, s, e, nullptr);
  V* f = s.value.data();
  detail::residual_values(set, c, s, s.cache[ci], f, true);
  detail::hinge_residual(c, s.bounds[ci], f, e);
}

/// Rows rows[0..nr) (increasing, nr >= 1) of constraint ci's Jacobian at the q of the last
/// evaluate_residual(ci), written compactly (row t of J is row rows[t], stride dof), columns
/// set[ci].cols only. Pose constraints with Constraint::distinct_dofs only (jacobian_rows_supported).
template <class V>
void evaluate_jacobian_rows(const ConstraintSet& set, std::size_t ci, EvalScratch<V>& s, const int* rows, int nr, V* J) {
  detail::pose_jacobian_rows(*set.model(), set[ci], s.bounds[ci], s, s.cache[ci], rows, nr, J);
}
inline bool jacobian_rows_supported(const ConstraintSet& set, std::size_t ci) {
  return set.model() && set[ci].type == ConstraintType::Pose && set[ci].distinct_dofs;
}

/// Jacobian J of constraint `ci` at the q of the last evaluate_residual(ci) with this scratch
/// (poses unchanged since); equal to evaluate()'s. `clean` as for evaluate().
template <class V>
void evaluate_jacobian(const ConstraintSet& set, std::size_t ci, const V* q, EvalScratch<V>& s, V* J, bool clean = false) {
  const Constraint& c = set[ci];
  if (c.type == ConstraintType::User) {  // the functor again (it fills values and Jacobian)
    const int nd = set.dof();
    V* f = s.value.data();
    for (int i = 0; i < c.rows * nd; ++i) J[i] = V(0);
    c.user->get<V>()(q, f, J);
    return detail::hinge_jacobian(c, nd, f, J);
  }
  detail::jacobian_rows(set, c, s, s.cache[ci], J, clean);
}

}  // namespace vcmp
