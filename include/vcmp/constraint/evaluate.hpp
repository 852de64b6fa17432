// Batched evaluation of one constraint: hinged residual and Jacobian, for any lane type.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/constraint/so3.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace vcmp {

/// Per-thread memory for evaluating the constraints of one set.
template <class V>
struct EvalScratch {
  std::optional<KinematicsData<V>> kin;
  std::vector<V> ja, jb, value, juser;
  explicit EvalScratch(const ConstraintSet& set) {
    const int nd = set.dof();
    if (set.model()) kin.emplace(*set.model());
    ja.assign(6 * nd, V(0));
    jb.assign(6 * nd, V(0));
    value.assign(std::max(set.max_rows(), 6), V(0));
  }
};

namespace detail {

/// e = f - clamp(f, lower, upper); with J, rows strictly inside their bounds get a zero Jacobian
/// (only c.cols are touched: the other columns are zero).
template <class V>
void apply_bounds(const Constraint& c, int nd, const V* f, V* e, V* J) {
  for (int r = 0; r < c.rows; ++r) {
    const V lo = lift<V>(c.lower[r]), hi = lift<V>(c.upper[r]);
    e[r] = f[r] - simd::clamp(f[r], lo, hi);
    if (J && c.lower[r] < c.upper[r]) {
      const auto inside = so3::mask_and<V>(f[r] >= lo, f[r] <= hi);
      V* row = J + r * nd;
      for (int j : c.cols) row[j] = simd::select(inside, V(0), row[j]);
    }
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

template <class V>
void pose_value(const Model& m, const Constraint& c, EvalScratch<V>& s, V* f, V* J) {
  using S = simd::Scalar<V>;
  const int nd = m.dof_count();
  const KinematicsData<V>& kin = *s.kin;
  const Transform<V> H = compose(frame_pose(m, kin, c.frame), lift<V>(c.offset));
  const Transform<V> T = lift<V>(c.target);
  Transform<V> rel = H;  // pose of H in the base frame
  Vec3<V> d{V(0), V(0), V(0)};
  const bool relative = c.base_frame >= 0;
  std::array<V, 9> M;  // R_T^T R_G^T: world vectors -> error frame
  if (relative) {
    const Transform<V> G = frame_pose(m, kin, c.base_frame);
    if (J) {
      zero_columns(s.ja.data(), 6, nd, c.cols);
      chain_point_jacobian(m, kin, c.chain_b, translation(G), s.ja.data());
    }
    rel = compose(inverse(G), H);
    d = translation(H) - translation(G);
    const Transform<V> Mt = compose(G, T);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) M[3 * i + j] = Mt.r[3 * j + i];
  } else {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) M[3 * i + j] = T.r[3 * j + i];
  }
  const Transform<V> E = compose(inverse(T), rel);
  V theta;
  const Vec3<V> phi = so3::log(E.r, &theta);
  f[0] = E.p[0];
  f[1] = E.p[1];
  f[2] = E.p[2];
  f[3] = phi.x;
  f[4] = phi.y;
  f[5] = phi.z;
  if (!J) return;
  zero_columns(s.jb.data(), 6, nd, c.cols);
  chain_point_jacobian(m, kin, c.chain_a, translation(H), s.jb.data());
  const std::array<V, 9> L = so3::left_jacobian_inverse(phi, theta);
  std::array<V, 9> N;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) N[3 * i + j] = simd::fma(L[3 * i], M[j], simd::fma(L[3 * i + 1], M[3 + j], L[3 * i + 2] * M[6 + j]));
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
  (void)S(0);
}

template <class V>
void com_value(const Model& m, const Constraint& c, EvalScratch<V>& s, V* f, V* J) {
  using S = simd::Scalar<V>;
  const int nd = m.dof_count();
  const Vec3<V> cm = centre_of_mass(m, *s.kin);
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
  f[0] = simd::select(outside, cm.x - px, V(0));
  f[1] = simd::select(outside, cm.y - py, V(0));
  if (!J) return;
  com_jacobian(m, *s.kin, s.ja.data());
  // d(c - p)/dc = I - u u^T on an edge's interior, I at a vertex, 0 inside.
  const V on = simd::select(outside, V(S(1)), V(0));
  const V a00 = on * (V(S(1)) - interior * ux * ux), a01 = -on * interior * ux * uy, a11 = on * (V(S(1)) - interior * uy * uy);
  const V* jc = s.ja.data();
  for (int col = 0; col < nd; ++col) {
    J[col] = simd::fma(a00, jc[col], a01 * jc[nd + col]);
    J[nd + col] = simd::fma(a01, jc[col], a11 * jc[nd + col]);
  }
}

template <class V>
void distance_value(const Model& m, const Constraint& c, EvalScratch<V>& s, V* f, V* J) {
  using S = simd::Scalar<V>;
  const int nd = m.dof_count();
  const Vec3<V> pa = apply(frame_pose(m, *s.kin, c.frame), lift<V>(c.point));
  const Vec3<V> pb = apply(frame_pose(m, *s.kin, c.frame_b), lift<V>(c.point_b));
  const Vec3<V> d = pa - pb;
  const V len = simd::sqrt(squared_norm(d));
  f[0] = len;
  if (!J) return;
  zero_columns(s.ja.data(), 6, nd, c.cols);
  zero_columns(s.jb.data(), 6, nd, c.cols);
  chain_point_jacobian(m, *s.kin, c.chain_a, pa, s.ja.data());
  chain_point_jacobian(m, *s.kin, c.chain_b, pb, s.jb.data());
  const V inv = V(S(1)) / simd::max(len, V(S(1e-12)));
  const V ux = d.x * inv, uy = d.y * inv, uz = d.z * inv;
  const V* ja = s.ja.data();
  const V* jb = s.jb.data();
  for (int col : c.cols)
    J[col] = simd::fma(ux, ja[col] - jb[col], simd::fma(uy, ja[nd + col] - jb[nd + col], uz * (ja[2 * nd + col] - jb[2 * nd + col])));
}

}  // namespace detail

/// Hinged residual e (c.rows) and Jacobian J (c.rows x dof, row-major) of constraint c at q.
/// Needs the poses of c.bodies (forward_kinematics_bodies) for robot constraints.
/// J = nullptr: the residual only (no Jacobian work). `clean`: J's entries outside c.cols are
/// already zero (left as they are); otherwise every entry of J is written.
template <class V>
void evaluate(const ConstraintSet& set, const Constraint& c, const V* q, EvalScratch<V>& s, V* e, V* J, bool clean = false) {
  const int nd = set.dof();
  if (J && c.type == ConstraintType::User)
    for (int i = 0; i < c.rows * nd; ++i) J[i] = V(0);
  else if (J && !clean)
    detail::zero_columns(J, c.rows, nd, c.other_cols);
  V* f = s.value.data();
  switch (c.type) {
    case ConstraintType::Pose:
      detail::pose_value(*set.model(), c, s, f, J);
      break;
    case ConstraintType::ComPolygon:
      detail::com_value(*set.model(), c, s, f, J);
      break;
    case ConstraintType::Distance:
      detail::distance_value(*set.model(), c, s, f, J);
      break;
    case ConstraintType::User:
      if (J) {
        c.user->get<V>()(q, f, J);
      } else {  // the functor always fills a Jacobian
        s.juser.resize(static_cast<std::size_t>(c.rows) * nd);
        for (auto& x : s.juser) x = V(0);
        c.user->get<V>()(q, f, s.juser.data());
      }
      break;
  }
  detail::apply_bounds(c, nd, f, e, J);
}

}  // namespace vcmp
