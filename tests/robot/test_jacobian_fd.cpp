// Every Jacobian (frame, point, centre of mass) against central finite differences of our own
// double-precision forward kinematics, on 1008 random configurations per robot (floating-base
// columns included), and the float lane widths against the double Jacobians.
#include <gtest/gtest.h>

#include <cstdio>

#include "reference.hpp"

namespace vcmp::test {
namespace {

constexpr int kConfigs = 1008;
constexpr double kStep = 1e-6;

/// Angular velocity w with dR/dt = [w]x R, from (R+ - R-) / 2h and R.
Vec3d angular(const Transformd& plus, const Transformd& minus, const Transformd& at) {
  double m[9];  // dR * R^T
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += (plus.r[3 * i + k] - minus.r[3 * i + k]) / (2 * kStep) * at.r[3 * j + k];
      m[3 * i + j] = s;
    }
  return {(m[7] - m[5]) / 2, (m[2] - m[6]) / 2, (m[3] - m[1]) / 2};
}

/// A point fixed to each frame, off its origin, in the frame's coordinates.
constexpr Vec3d kOffset{0.07, -0.04, 0.11};

struct Snapshot {
  std::vector<Transformd> frames;
  std::vector<Vec3d> points;  // kOffset on each frame, world
  Vec3d com;
};

Snapshot snapshot(const Model& m, KinematicsData<double>& d, const std::vector<double>& q) {
  forward_kinematics(m, q.data(), d);
  Snapshot s;
  for (int f = 0; f < static_cast<int>(m.frames.size()); ++f) {
    s.frames.push_back(frame_pose(m, d, f));
    s.points.push_back(apply(s.frames.back(), kOffset));
  }
  s.com = centre_of_mass(m, d);
  return s;
}

class FiniteDifferenceTest : public ::testing::TestWithParam<std::string> {};

TEST_P(FiniteDifferenceTest, AllJacobiansMatchFiniteDifferences) {
  const Robot r = make_robot(GetParam());
  const Model& m = r.model;
  const int nd = m.dof_count(), nf = static_cast<int>(m.frames.size());
  KinematicsData<double> d(m);
  const auto qs = random_configurations(m, kConfigs, 5);
  double e_frame = 0, e_point = 0, e_com = 0, scale = 0;
  std::vector<double> J(6 * nd), Jp(6 * nd), Jc(3 * nd);
  for (const auto& q : qs) {
    // Finite-difference columns, one coordinate at a time.
    std::vector<Snapshot> plus, minus;
    for (int j = 0; j < nd; ++j) {
      auto qp = q, qm = q;
      qp[j] += kStep;
      qm[j] -= kStep;
      plus.push_back(snapshot(m, d, qp));
      minus.push_back(snapshot(m, d, qm));
    }
    const Snapshot at = snapshot(m, d, q);
    for (int f = 0; f < nf; ++f) {
      frame_jacobian(m, d, f, J.data());
      point_jacobian(m, d, m.frames[f].body, at.points[f], Jp.data());
      for (int j = 0; j < nd; ++j) {
        const Transformd &p = plus[j].frames[f], &n = minus[j].frames[f];
        const Vec3d w = angular(p, n, at.frames[f]);
        const double lin[3] = {(p.p[0] - n.p[0]) / (2 * kStep), (p.p[1] - n.p[1]) / (2 * kStep), (p.p[2] - n.p[2]) / (2 * kStep)};
        const double ang[3] = {w.x, w.y, w.z};
        const Vec3d dp = (1 / (2 * kStep)) * (plus[j].points[f] - minus[j].points[f]);
        const double plin[3] = {dp.x, dp.y, dp.z};
        for (int row = 0; row < 3; ++row) {
          e_frame = std::max({e_frame, std::abs(J[row * nd + j] - lin[row]), std::abs(J[(3 + row) * nd + j] - ang[row])});
          e_point = std::max({e_point, std::abs(Jp[row * nd + j] - plin[row]), std::abs(Jp[(3 + row) * nd + j] - ang[row])});
          scale = std::max(scale, std::abs(lin[row]));
        }
      }
    }
    com_jacobian(m, d, Jc.data());
    for (int j = 0; j < nd; ++j) {
      const Vec3d dc = (1 / (2 * kStep)) * (plus[j].com - minus[j].com);
      e_com = std::max({e_com, std::abs(Jc[j] - dc.x), std::abs(Jc[nd + j] - dc.y), std::abs(Jc[2 * nd + j] - dc.z)});
    }
  }
  std::printf("[ %s ] max |J - finite difference|: frame %.2e, point %.2e, centre of mass %.2e (largest entry %.2f)\n", r.name.c_str(),
              e_frame, e_point, e_com, scale);
  EXPECT_GT(scale, 0.1);  // the Jacobians are not trivially zero
  EXPECT_LT(e_frame, 1e-6);
  EXPECT_LT(e_point, 1e-6);
  EXPECT_LT(e_com, 1e-6);
}

/// Point and centre-of-mass Jacobians in float lanes against the double ones (frame Jacobians
/// are compared with KDL at every width in test_kinematics_kdl.cpp).
template <class V>
std::pair<double, double> lane_errors(const Model& m, const std::vector<std::vector<double>>& qs) {
  const int nd = m.dof_count();
  KinematicsData<V> d(m);
  KinematicsData<double> dd(m);
  std::vector<V> Jp(6 * nd), Jc(3 * nd);
  std::vector<double> Jpd(6 * nd), Jcd(3 * nd);
  double ep = 0, ec = 0;
  for (std::size_t first = 0; first < qs.size(); first += simd::width<V>) {
    const std::vector<V> q = pack<V>(qs, first);
    forward_kinematics(m, q.data(), d);
    com_jacobian(m, d, Jc.data());
    for (int l = 0; l < simd::width<V> && first + l < qs.size(); ++l) {
      forward_kinematics(m, qs[first + l].data(), dd);
      com_jacobian(m, dd, Jcd.data());
      for (int i = 0; i < 3 * nd; ++i) ec = std::max(ec, std::abs(simd::lane(Jc[i], l) - Jcd[i]));
    }
    for (int f = 0; f < static_cast<int>(m.frames.size()); ++f) {
      const Vec3<V> p = apply(frame_pose(m, d, f), lift<V>(kOffset));
      point_jacobian(m, d, m.frames[f].body, p, Jp.data());
      for (int l = 0; l < simd::width<V> && first + l < qs.size(); ++l) {
        forward_kinematics(m, qs[first + l].data(), dd);
        point_jacobian(m, dd, m.frames[f].body, apply(frame_pose(m, dd, f), kOffset), Jpd.data());
        for (int i = 0; i < 6 * nd; ++i) ep = std::max(ep, std::abs(simd::lane(Jp[i], l) - Jpd[i]));
      }
    }
  }
  return {ep, ec};
}

TEST_P(FiniteDifferenceTest, FloatLanePointAndComJacobiansMatchDouble) {
  const Robot r = make_robot(GetParam());
  const auto qs = random_configurations(r.model, 256, 9);
  std::vector<std::pair<const char*, std::pair<double, double>>> errors;
#if defined(__AVX512F__)
  errors.emplace_back("16 lanes", lane_errors<simd::Lanes<16>>(r.model, qs));
#endif
#if defined(__AVX2__)
  errors.emplace_back("8 lanes", lane_errors<simd::Lanes<8>>(r.model, qs));
#endif
  errors.emplace_back("float", lane_errors<float>(r.model, qs));
  for (const auto& [name, e] : errors) {
    std::printf("[ %s %-8s ] max error vs double: point Jacobian %.2e, centre-of-mass Jacobian %.2e\n", r.name.c_str(), name, e.first,
                e.second);
    EXPECT_LT(e.first, 1e-5) << name;
    EXPECT_LT(e.second, 1e-5) << name;
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, FiniteDifferenceTest, ::testing::ValuesIn(robot_names()), [](const auto& info) { return info.param; });

}  // namespace
}  // namespace vcmp::test
