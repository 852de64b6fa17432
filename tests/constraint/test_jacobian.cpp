// Every constraint's Jacobian against central finite differences of its residual (double), and the
// float / AVX2 / AVX-512 lanes against the double evaluation; log map near 0 and pi; residual values
// against an independent Eigen computation.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "lanes.hpp"
#include "problems.hpp"
#include "vcmp/constraint/evaluate.hpp"

namespace vcmp {
namespace {

using problems::bimanual_iiwa;
using problems::digit;
using problems::panda;

std::vector<double> random_q(const Model& m, std::mt19937& rng) {
  std::vector<double> q(m.dof_count());
  for (int j = 0; j < m.dof_count(); ++j) {
    const auto& d = m.dofs[j];
    const double lo = d.bounded ? d.lower : -0.5, hi = d.bounded ? d.upper : 0.5;
    q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

/// Residual of every constraint (double) at q.
std::vector<double> residual(const ConstraintSet& set, const std::vector<double>& q) {
  std::vector<double> v, e;
  evaluate_reference(set, q, v, e);
  return e;
}

/// Max |J - J_fd| over all rows; also checks rows match in count.
double fd_error(const ConstraintSet& set, const std::vector<double>& q, double* jmax = nullptr) {
  std::vector<double> v, e, J;
  evaluate_reference(set, q, v, e, &J);
  const int n = set.dof(), k = static_cast<int>(e.size());
  double err = 0, big = 0;
  const double h = 1e-6;
  for (int c = 0; c < n; ++c) {
    auto qp = q, qm = q;
    qp[c] += h;
    qm[c] -= h;
    const auto ep = residual(set, qp), em = residual(set, qm);
    for (int r = 0; r < k; ++r) {
      const double fd = (ep[r] - em[r]) / (2 * h);
      err = std::max(err, std::abs(fd - J[r * n + c]));
      big = std::max(big, std::abs(J[r * n + c]));
    }
  }
  if (jmax) *jmax = big;
  return err;
}

Transformd rotation_about(const Vec3d& axis, double angle) {
  const double n = std::sqrt(axis.x * axis.x + axis.y * axis.y + axis.z * axis.z);
  const double s = std::sin(angle / 2) / n;
  return from_quaternion_xyz({std::cos(angle / 2), axis.x * s, axis.y * s, axis.z * s}, {0, 0, 0});
}

const std::array<double, 6> kZero{0, 0, 0, 0, 0, 0};

// Equality task-space constraint whose rotation error at q is `angle` about `axis` (0 and near pi).
ConstraintSet panda_tsr_at(const std::vector<double>& q, const Vec3d& axis, double angle) {
  const auto m = panda();
  KinematicsData<double> d(*m);
  forward_kinematics(*m, q.data(), d);
  const Transformd rTe = from_rpy_xyz({0.1, -0.2, 0.3}, {0.01, 0.02, 0.1});
  const Transformd F = compose(frame_pose(*m, d, m->frame_index("panda_grasptarget")), rTe);
  // E = wTr^-1 F should be a rotation of `angle`: wTr = F * Rot^-1 (plus a position offset).
  Transformd wTr = compose(F, inverse(rotation_about(axis, angle)));
  wTr.p[0] += 0.05;
  ConstraintSet set(m);
  set.add_task_space("tsr", "panda_grasptarget", rTe, wTr, kZero, kZero);
  return set;
}

TEST(Jacobian, TaskSpaceRandomConfigurations) {
  std::mt19937 rng(1);
  for (int t = 0; t < 10; ++t) {
    const auto q = random_q(*panda(), rng);
    ConstraintSet set(panda());
    set.add_task_space("tsr", "panda_grasptarget", from_rpy_xyz({0.3, 0.2, 0.1}, {0, 0, 0.05}), from_rpy_xyz({1, -2, 0.5}, {0.4, 0.1, 0.3}),
                       kZero, kZero);
    double big = 0;
    EXPECT_LT(fd_error(set, q, &big), 1e-6) << "trial " << t;
    EXPECT_GT(big, 0.1);  // the Jacobian is not trivially zero
  }
}

TEST(Jacobian, LogMapNearZeroAndPi) {
  std::mt19937 rng(2);
  const Vec3d axes[3] = {{1, 0, 0}, {0.3, -0.5, 0.8}, {-0.2, 0.9, 0.1}};
  for (const double angle : {0.0, 1e-7, 1e-4, 0.01, 0.29, 0.31, 1.0, 2.5, 2.7, M_PI - 0.2, M_PI - 1e-2, M_PI - 1e-3, M_PI - 1e-4}) {
    for (const auto& axis : axes) {
      const auto q = random_q(*panda(), rng);
      const auto set = panda_tsr_at(q, axis, angle);
      // The residual's rotation part has norm `angle`.
      const auto e = residual(set, q);
      EXPECT_NEAR(std::sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5]), angle, 1e-9) << angle;
      EXPECT_LT(fd_error(set, q), 2e-6) << "angle " << angle;
    }
  }
}

TEST(Jacobian, LogMapExactlyPiIsFinite) {
  std::mt19937 rng(3);
  const auto q = random_q(*panda(), rng);
  for (const Vec3d axis : {Vec3d{1, 0, 0}, Vec3d{0, 1, 0}, Vec3d{0, 0, 1}, Vec3d{1, 1, 1}}) {
    const auto set = panda_tsr_at(q, axis, M_PI);
    std::vector<double> v, e, J;
    evaluate_reference(set, q, v, e, &J);
    EXPECT_NEAR(std::sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5]), M_PI, 1e-9);
    for (double x : J) EXPECT_TRUE(std::isfinite(x));
  }
}

TEST(Jacobian, RelativePose) {
  std::mt19937 rng(4);
  const auto m = bimanual_iiwa();
  for (const double angle : {0.0, 1e-5, 0.7, M_PI - 1e-3}) {
    for (int t = 0; t < 3; ++t) {
      const auto q = random_q(*m, rng);
      KinematicsData<double> d(*m);
      forward_kinematics(*m, q.data(), d);
      const Transformd G = frame_pose(*m, d, m->frame_index("iiwa_left_iiwa_link_7"));
      const Transformd H = frame_pose(*m, d, m->frame_index("iiwa_right_iiwa_link_7"));
      // T such that T^-1 G^-1 H is a rotation by `angle`.
      Transformd T = compose(compose(inverse(G), H), inverse(rotation_about({0.2, 0.4, -0.9}, angle)));
      T.p[1] -= 0.03;
      ConstraintSet set(m);
      set.add_relative_pose("rel", "iiwa_right_iiwa_link_7", "iiwa_left_iiwa_link_7", T, kZero, kZero);
      const auto e = residual(set, q);
      EXPECT_NEAR(std::sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5]), angle, 1e-9);
      double big = 0;
      EXPECT_LT(fd_error(set, q, &big), 2e-6) << "angle " << angle;
      EXPECT_GT(big, 0.1);
    }
  }
}

TEST(Jacobian, DigitStack) {
  std::mt19937 rng(5);
  const auto m = digit();
  ConstraintSet set(m);
  problems::add_digit_constraints(set, true);
  int com_outside = 0;
  for (int t = 0; t < 6; ++t) {
    const auto q = random_q(*m, rng);
    EXPECT_LT(fd_error(set, q), 2e-6) << "trial " << t;
    if (violations(set, q)[2] > 0) ++com_outside;
  }
  EXPECT_GT(com_outside, 0);  // the CoM rows were exercised
}

// The checkers' reused double-precision scratch gives each configuration's own values (poses,
// centre of mass and Jacobians are rebuilt per call, nothing carries over), and refuses a scratch
// made for another set.
TEST(Reference, ReusedScratchGivesFreshValues) {
  std::mt19937 rng(9);
  const auto m = digit();
  ConstraintSet set(m);
  problems::add_digit_constraints(set, true);
  EvalScratch<double> scratch(set);
  for (int t = 0; t < 20; ++t) {
    const auto q = random_q(*m, rng);
    std::vector<double> value, residual, jacobian, value1, residual1, jacobian1;
    evaluate_reference(set, q, scratch, value, residual, &jacobian);
    evaluate_reference(set, q, value1, residual1, &jacobian1);
    EXPECT_EQ(value, value1) << "trial " << t;
    EXPECT_EQ(residual, residual1) << "trial " << t;
    EXPECT_EQ(jacobian, jacobian1) << "trial " << t;
    EXPECT_EQ(violations(set, q, scratch), violations(set, q)) << "trial " << t;
  }
  ConstraintSet other(m);
  other.add_task_space("toe", "left_toe_roll", Transformd::identity(), Transformd::identity(), {}, {});
  EXPECT_THROW(violations(other, random_q(*m, rng), scratch), Error);
}

TEST(Jacobian, ComPolygonEdgeAndVertexRegions) {
  const auto m = digit();
  const auto q0 = problems::digit_configuration(*m, problems::tasks()["tasks"]["digit"]["named_configurations"]["standing"]["values"]);
  KinematicsData<double> d(*m);
  forward_kinematics(*m, q0.data(), d);
  const auto c = centre_of_mass(*m, d);
  // Triangle placed so the CoM is (1) inside, (2) beside an edge, (3) beyond a vertex.
  struct Case {
    double dx, dy, expect;
  };
  for (const Case k : {Case{0, 0, 0.0}, Case{0.2, 0, 0.1}, Case{0.2, 0.2, std::hypot(0.1, 0.1)}}) {
    ConstraintSet set(m);
    const double x = c.x - k.dx, y = c.y - k.dy;
    set.add_com_polygon("com", {{x - 0.1, y - 0.1}, {x + 0.1, y - 0.1}, {x + 0.1, y + 0.1}, {x - 0.1, y + 0.1}});
    EXPECT_NEAR(violations(set, q0)[0], k.expect, 1e-12);
    EXPECT_LT(fd_error(set, q0), 2e-6);
  }
}

TEST(Jacobian, UserConstraintOnAbstractSpace) {
  ConstraintSet set(3);
  set.add_user("unit_sphere", 1, [](const auto* q, auto* f, auto* J) {
    f[0] = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] - 1;
    for (int i = 0; i < 3; ++i) J[i] = q[i] + q[i];
  });
  EXPECT_LT(fd_error(set, {0.3, -0.7, 1.2}), 1e-7);
  EXPECT_NEAR(max_violation(set, std::vector<double>{0.0, 0.6, 0.8}), 0.0, 1e-12);
  EXPECT_NEAR(max_violation(set, std::vector<double>{0.0, 0.0, 2.0}), 3.0, 1e-12);
}

// Residual values against Eigen (independent pose composition and AngleAxis log).
TEST(Residual, TaskSpaceMatchesEigen) {
  std::mt19937 rng(6);
  const auto m = panda();
  auto eig = [](const Transformd& t) {
    Eigen::Isometry3d o = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) o.linear()(i, j) = t.r[3 * i + j];
      o.translation()[i] = t.p[i];
    }
    return o;
  };
  for (int t = 0; t < 20; ++t) {
    const auto q = random_q(*m, rng);
    const Transformd rTe = from_rpy_xyz({0.1, 0.2, -0.3}, {0, 0.01, 0.1}), wTr = from_rpy_xyz({M_PI, 0.1, 0.4}, {0.5, -0.2, 0.3});
    ConstraintSet set(m);
    const std::array<double, 6> lo{-0.01, -0.02, -0.03, -0.1, -0.2, -0.3}, hi{0.01, 0.02, 0.03, 0.1, 0.2, 0.3};
    set.add_task_space("tsr", "panda_grasptarget", rTe, wTr, lo, hi);
    KinematicsData<double> d(*m);
    forward_kinematics(*m, q.data(), d);
    const Eigen::Isometry3d E = eig(wTr).inverse() * eig(frame_pose(*m, d, m->frame_index("panda_grasptarget"))) * eig(rTe);
    const Eigen::AngleAxisd aa(E.linear());
    const Eigen::Vector3d phi = aa.axis() * aa.angle();
    double expect[6] = {E.translation()[0], E.translation()[1], E.translation()[2], phi[0], phi[1], phi[2]};
    const auto e = residual(set, q);
    for (int r = 0; r < 6; ++r) {
      const double hinge = expect[r] > hi[r] ? expect[r] - hi[r] : (expect[r] < lo[r] ? expect[r] - lo[r] : 0.0);
      EXPECT_NEAR(e[r], hinge, 1e-9) << "row " << r;
    }
  }
}

TEST(Residual, DistanceMatchesFramePositions) {
  const auto m = digit();
  std::mt19937 rng(7);
  ConstraintSet set(m);
  set.add_distance("rod", "left_l1_start", {0, 0, 0.01}, "left_l1_end", {0.02, 0, 0}, 0.503, 0.503);
  for (int t = 0; t < 5; ++t) {
    const auto q = random_q(*m, rng);
    KinematicsData<double> d(*m);
    forward_kinematics(*m, q.data(), d);
    const auto a = apply(frame_pose(*m, d, m->frame_index("left_l1_start")), Vec3d{0, 0, 0.01});
    const auto b = apply(frame_pose(*m, d, m->frame_index("left_l1_end")), Vec3d{0.02, 0, 0});
    EXPECT_NEAR(violations(set, q)[0], std::abs(std::sqrt(squared_norm(a - b)) - 0.503), 1e-12);
  }
}

// Lanes (float, AVX2, AVX-512) against the double evaluation, one random configuration per lane.
template <class V>
void check_lanes(const ConstraintSet& set, std::vector<std::vector<double>> configs) {
  const int n = set.dof(), W = simd::width<V>;
  while (static_cast<int>(configs.size()) < W) configs.push_back(configs[configs.size() % configs.size()]);
  const auto q = testing::pack<V>(configs, 0);
  EvalScratch<V> s(set);
  forward_kinematics(*set.model(), q.data(), *s.kin);
  for (std::size_t ci = 0; ci < set.size(); ++ci) {
    const Constraint& c = set[ci];
    std::vector<V> e(c.rows), J(c.rows * n);
    evaluate(set, c, q.data(), s, e.data(), J.data());
    for (int i = 0; i < W; ++i) {
      ConstraintSet one = set;  // evaluate the same constraint in double
      std::vector<double> v, ed, Jd;
      evaluate_reference(set, configs[i], v, ed, &Jd);
      int off = 0;
      for (std::size_t k = 0; k < ci; ++k) off += set[k].rows;
      for (int r = 0; r < c.rows; ++r) {
        EXPECT_NEAR(simd::lane(e[r], i), ed[off + r], 2e-4) << c.name << " row " << r << " lane " << i;
        for (int col = 0; col < n; ++col)
          EXPECT_NEAR(simd::lane(J[r * n + col], i), Jd[(off + r) * n + col], 2e-3) << c.name << " J " << r << "," << col << " lane " << i;
      }
    }
  }
}

template <class V>
void check_all_lanes() {
  std::mt19937 rng(8);
  std::vector<std::vector<double>> qs;
  for (int i = 0; i < 16; ++i) qs.push_back(random_q(*panda(), rng));
  for (const double angle : {0.0, 1e-3, 0.2, 1.5, M_PI - 1e-2}) check_lanes<V>(panda_tsr_at(qs[0], {0.3, 0.4, -0.5}, angle), qs);
  ConstraintSet dset(digit());
  problems::add_digit_constraints(dset, true);
  std::vector<std::vector<double>> dq;
  for (int i = 0; i < 16; ++i) dq.push_back(random_q(*digit(), rng));
  check_lanes<V>(dset, dq);
}

TEST(Lanes, Scalar) { check_all_lanes<simd::Lanes<1>>(); }
#if defined(__AVX2__)
TEST(Lanes, Avx2) { check_all_lanes<simd::Lanes<8>>(); }
#endif
#if defined(__AVX512F__)
TEST(Lanes, Avx512) { check_all_lanes<simd::Lanes<16>>(); }
#endif

}  // namespace
}  // namespace vcmp
