// Centre of mass against DART (its own URDF loader and skeleton), 1008 random configurations per
// robot, every lane width. DART gets the URDF without a floating joint (root at identity); we
// compose the base pose, R = Rz(yaw) Ry(pitch) Rx(roll), with Eigen.
#include <gtest/gtest.h>

#include <cstdio>
#include <dart/dynamics/Joint.hpp>
#include <dart/dynamics/Skeleton.hpp>
#include <dart/utils/urdf/DartLoader.hpp>

#include "reference.hpp"

namespace vcmp::test {
namespace {

constexpr int kConfigs = 1008;

/// Removes the world link and the floating joint: DART then gives the root a free joint at identity.
std::string without_floating_joint(const std::string& xml) {
  tinyxml2::XMLDocument doc;
  doc.Parse(xml.c_str());
  auto* robot = doc.RootElement();
  for (auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    if (std::string(j->Attribute("type")) != "floating") continue;
    const std::string parent = j->FirstChildElement("parent")->Attribute("link");
    robot->DeleteChild(j);
    for (auto* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link"))
      if (parent == l->Attribute("name")) {
        robot->DeleteChild(l);
        break;
      }
    break;
  }
  tinyxml2::XMLPrinter p;
  doc.Print(&p);
  return p.CStr();
}

int base_index(const Model& m) {
  for (int j = 0; j < m.dof_count(); ++j)
    if (m.dofs[j].name.ends_with("_roll")) return j - 3;
  return -1;
}

template <class V>
double max_error(const Model& m, const std::vector<std::vector<double>>& qs, const std::vector<Eigen::Vector3d>& ref) {
  KinematicsData<V> d(m);
  double err = 0;
  for (std::size_t first = 0; first < qs.size(); first += simd::width<V>) {
    const std::vector<V> q = pack<V>(qs, first);
    forward_kinematics(m, q.data(), d);
    const Vec3<V> c = centre_of_mass(m, d);
    for (int l = 0; l < simd::width<V> && first + l < qs.size(); ++l)
      err = std::max({err, std::abs(simd::lane(c.x, l) - ref[first + l].x()), std::abs(simd::lane(c.y, l) - ref[first + l].y()),
                      std::abs(simd::lane(c.z, l) - ref[first + l].z())});
  }
  return err;
}

class DartTest : public ::testing::TestWithParam<std::string> {};

TEST_P(DartTest, CentreOfMassMatchesDartAtEveryLaneWidth) {
  const Robot r = make_robot(GetParam());
  const Model& m = r.model;
  dart::utils::DartLoader::Options options;
  options.mDefaultInertia = dart::dynamics::Inertia(0.0);  // links without <inertial> weigh nothing, as in URDF
  dart::utils::DartLoader loader(options);
  const auto skel = loader.parseSkeletonString(without_floating_joint(without_geometry(r.urdf)), "");
  ASSERT_TRUE(skel) << r.name;
  EXPECT_NEAR(skel->getMass(), m.total_mass, 1e-9);

  const auto qs = random_configurations(m, kConfigs, 23);
  const int b = base_index(m);
  std::vector<Eigen::Vector3d> ref;
  for (const auto& q : qs) {
    for (int j = 0; j < m.dof_count(); ++j) {
      if (b >= 0 && j >= b && j < b + 6) continue;
      auto* joint = skel->getJoint(m.dofs[j].name);
      ASSERT_TRUE(joint) << m.dofs[j].name;
      joint->setPosition(0, q[j]);
    }
    Eigen::Vector3d c = skel->getCOM();
    if (b >= 0) {
      const Eigen::Matrix3d R =
          (Eigen::AngleAxisd(q[b + 5], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(q[b + 4], Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(q[b + 3], Eigen::Vector3d::UnitX()))
              .toRotationMatrix();
      c = R * c + Eigen::Vector3d(q[b], q[b + 1], q[b + 2]);
    }
    ref.push_back(c);
  }
  // The centre of mass moves with the configuration (the comparison is not between constants).
  EXPECT_GT((ref[0] - ref[1]).norm(), 1e-3);

  std::vector<std::pair<const char*, double>> errors;
#if defined(__AVX512F__)
  errors.emplace_back("16 lanes", max_error<simd::Lanes<16>>(m, qs, ref));
#endif
#if defined(__AVX2__)
  errors.emplace_back("8 lanes", max_error<simd::Lanes<8>>(m, qs, ref));
#endif
  errors.emplace_back("float", max_error<float>(m, qs, ref));
  const double ed = max_error<double>(m, qs, ref);
  for (const auto& [name, e] : errors) {
    std::printf("[ %s %-8s ] centre of mass max error %.2e m\n", r.name.c_str(), name, e);
    EXPECT_LT(e, 1e-5) << name;
  }
  std::printf("[ %s double   ] centre of mass max error %.2e m\n", r.name.c_str(), ed);
  EXPECT_LT(ed, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Robots, DartTest, ::testing::ValuesIn(robot_names()), [](const auto& info) { return info.param; });

}  // namespace
}  // namespace vcmp::test
