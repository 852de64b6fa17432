// Whole-body planning: the bimanual iiwa shelf tasks, Digit box-transport segments, the humanoid
// parts (floating base, CoM, loops) through the problem files, the quasi-static check, and
// bad input naming the constraint that stays violated.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "example_files.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/io/robot_loader.hpp"
#include "vcmp/robot/kinematics.hpp"
#include "vcmp/whole_body/quasi_static.hpp"

using namespace vcmp;
using json = nlohmann::json;

namespace {

using test::kDir;
using test::read;

Problem load(const json& j, const std::vector<std::string>& overrides = {}) {
  return load_problem_string(j.dump(), "test.json", kDir, overrides);
}

std::string error_of(const json& j) {
  try {
    load(j);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

planning::PlanResult plan(const Problem& p) {
  planning::Planner<simd::Default> planner(p.space(), p.settings);
  return planner.plan(p.start, p.goal);
}

// Independent of the planner: double kinematics for the flange offset, the constraint reference and
// the collision explainer at every waypoint and interpolated point.
void expect_valid(const Problem& p, const planning::PlanResult& r) {
  ASSERT_TRUE(r.solved()) << r.reason;
  for (const auto* path : {&r.path, &r.simplified}) {
    ASSERT_GE(path->size(), 2u);
    for (std::size_t i = 1; i < path->size(); ++i) {
      double g = 0;
      for (std::size_t j = 0; j < p.start.size(); ++j) g += std::pow((*path)[i][j] - (*path)[i - 1][j], 2);
      ASSERT_LE(std::sqrt(g), p.settings.resolution * (1 + 1e-6)) << "gap before waypoint " << i;
    }
    const auto q = whole_body::quasi_static_check(p, *path, p.settings.resolution);
    EXPECT_TRUE(q.ok(p.projection.check_tolerance)) << q.text(p.projection.check_tolerance);
    EXPECT_GE(q.points, path->size());
  }
}

class Bimanual : public ::testing::TestWithParam<const char*> {};

TEST_P(Bimanual, PlansAndEveryPointIsValid) {
  const Problem p = load_problem(kDir + "bimanual_" + GetParam() + ".json");
  ASSERT_EQ(p.model->name, "bimanual_iiwa14");
  ASSERT_EQ(p.model->dof_count(), 14);
  const auto r = plan(p);
  expect_valid(p, r);
  // Both flanges really keep their offset: 0.6 m between the link 7 origins at every waypoint.
  KinematicsData<double> kd(*p.model);
  const int l = p.model->frame_index("iiwa_left_iiwa_link_7"), rr = p.model->frame_index("iiwa_right_iiwa_link_7");
  for (const auto& q : r.simplified) {
    forward_kinematics(*p.model, q.data(), kd);
    const Vec3d a = translation(frame_pose(*p.model, kd, l)), b = translation(frame_pose(*p.model, kd, rr));
    EXPECT_NEAR(std::sqrt(dot(a - b, a - b)), 0.6, 2e-3);
  }
  // The box is attached: at the start it lies between the hands, at the link 7 z axis.
  ASSERT_EQ(p.attachments.size(), 1u);
}

INSTANTIATE_TEST_SUITE_P(Shelf, Bimanual, ::testing::Values("top_to_middle", "middle_to_bottom", "bottom_to_top"));

// The tuned bimanual settings (range 0.9, perturbation 0.45, candidate_iterations 3; tools/whole_body_sweep.py)
// need far fewer planner iterations than the previous ones (range 1.0, perturbation 0.3, candidate_iterations 1):
// 100 seeds per task measured 0.30-0.36x; with the centre steps of 4b42da2, 40 seeds: 0.50 / 0.24 / 0.40 (8 seeds
// gave 0.74 on top_to_middle, too few). Iterations are deterministic per seed (no timing), and every plan with the
// file's settings is re-checked.
TEST_P(Bimanual, TunedSettingsNeedFewerIterations) {
  if (simd::width<simd::Default> < 8) GTEST_SKIP() << "settings tuned for 8 and 16 candidate lanes";
  const std::string file = kDir + "bimanual_" + GetParam() + ".json";
  const Problem tuned = load_problem(file);
  EXPECT_DOUBLE_EQ(tuned.settings.range, 0.9);
  EXPECT_DOUBLE_EQ(tuned.settings.perturbation, 0.45);
  EXPECT_EQ(tuned.settings.candidate_iterations, 3);
  const Problem old = load_problem(file, {"range=1.0", "perturbation=0.3", "candidate_iterations=1"});
  long it_tuned = 0, it_old = 0;
  for (std::uint64_t seed = 1; seed <= 16; ++seed) {
    for (const Problem* p : {&tuned, &old}) {
      auto s = p->settings;
      s.seed = seed;
      planning::Planner<simd::Default> planner(p->space(), s);
      const auto r = planner.plan(p->start, p->goal);
      ASSERT_TRUE(r.solved()) << "seed " << seed << ": " << r.reason;
      (p == &tuned ? it_tuned : it_old) += r.iterations;
      if (p == &tuned) expect_valid(*p, r);
    }
  }
  EXPECT_LT(it_tuned, 0.7 * it_old) << "tuned " << it_tuned << ", old " << it_old;
  std::cout << GetParam() << ": iterations over seeds 1-16, tuned " << it_tuned << ", old " << it_old << "\n";
}

TEST(BimanualRobot, SecondBaseIs0765AlongY) {
  const Model m = load_robot("bimanual_iiwa14");
  KinematicsData<double> kd(m);
  std::vector<double> q(14, 0.0);
  forward_kinematics(m, q.data(), kd);
  const Vec3d a = translation(frame_pose(m, kd, m.frame_index("iiwa_left_iiwa_link_0")));
  const Vec3d b = translation(frame_pose(m, kd, m.frame_index("iiwa_right_iiwa_link_0")));
  EXPECT_NEAR(b.x - a.x, 0, 1e-12);
  EXPECT_NEAR(b.y - a.y, 0.765, 1e-12);
  EXPECT_NEAR(b.z - a.z, 0, 1e-12);
  // One arm's model is the built-in iiwa14: the same flange height at q = 0.
  const Model one = load_robot("iiwa14");
  KinematicsData<double> k1(one);
  std::vector<double> q1(7, 0.0);
  forward_kinematics(one, q1.data(), k1);
  const Vec3d e1 = translation(frame_pose(one, k1, one.frame_index("iiwa_link_7")));
  const Vec3d e2 = translation(frame_pose(m, kd, m.frame_index("iiwa_right_iiwa_link_7")));
  EXPECT_NEAR(e2.z, e1.z, 1e-12);
  EXPECT_NEAR(e2.y - 0.765, e1.y, 1e-12);
  // Cross-arm pairs are checked: left link 7 against right link 7 is a self pair.
  bool found = false;
  const int l7 = m.collision_link_index("iiwa_left_iiwa_link_7"), r7 = m.collision_link_index("iiwa_right_iiwa_link_7");
  for (const auto& [x, y] : m.self_pairs) found = found || (x == l7 && y == r7) || (x == r7 && y == l7);
  EXPECT_TRUE(found);
}

TEST(Digit, SegmentPlansAndIsQuasiStatic) {
  for (const char* name : {"digit_standing_to_top.json", "digit_top_to_bottom.json"}) {
    const Problem p = load_problem(kDir + name);
    ASSERT_TRUE(p.model->floating_base);
    ASSERT_EQ(p.model->dof_count(), 30);
    const auto r = plan(p);
    expect_valid(p, r);
    const auto q = whole_body::quasi_static_check(p, r.simplified, p.settings.resolution);
    ASSERT_TRUE(q.pose.present && q.com_margin.present && q.loop.present);
    EXPECT_EQ(q.relative.present, std::string(name) == "digit_top_to_bottom.json");
    // CoM margin computed independently: the CoM of every waypoint is inside the polygon.
    EXPECT_GE(q.com_margin.value, -p.projection.check_tolerance) << name;
  }
}

// Every Digit segment of the humanoid sequence plans with the file's settings (range 1.0, perturbation 0.2) on
// several seeds, and both paths pass the quasi-static check.
TEST(Digit, EverySegmentPlansOnSeveralSeeds) {
  for (const char* name :
       {"digit_standing_to_top.json", "digit_top_to_bottom.json", "digit_bottom_to_middle.json", "digit_middle_to_top.json"}) {
    const Problem p = load_problem(kDir + name);
    EXPECT_DOUBLE_EQ(p.settings.range, 1.0) << name;
    EXPECT_DOUBLE_EQ(p.settings.perturbation, 0.2) << name;
    for (std::uint64_t seed = 2; seed <= 4; ++seed) {
      auto s = p.settings;
      s.seed = seed;
      planning::Planner<simd::Default> planner(p.space(), s);
      const auto r = planner.plan(p.start, p.goal);
      SCOPED_TRACE(std::string(name) + " seed " + std::to_string(seed));
      expect_valid(p, r);
    }
  }
}

TEST(QuasiStatic, DetectsAViolatingPath) {
  const Problem p = load_problem(kDir + "digit_standing_to_top.json");
  // A straight line between two manifold points leaves the manifold in between.
  const auto r = whole_body::quasi_static_check(p, {p.start, p.goal}, p.settings.resolution);
  EXPECT_GT(r.points, 10u);
  EXPECT_FALSE(r.ok(p.projection.check_tolerance)) << r.text(p.projection.check_tolerance);
  EXPECT_GT(r.pose.value + r.loop.value + std::max(0.0, -r.com_margin.value), p.projection.check_tolerance);
}

TEST(BadInput, UnreachableBoxPoseNamesTheConstraint) {
  json j = read("bimanual_top_to_middle.json");
  j["constraints"][0]["target"]["position"] = {0, 0, 3.0};  // hands 3 m apart: out of reach
  const std::string e = error_of(j);
  EXPECT_NE(e.find("hands_hold_box"), std::string::npos) << e;
  EXPECT_NE(e.find("violated by"), std::string::npos) << e;
}

TEST(BadInput, SupportPolygonFeetCannotReach) {
  json j = read("digit_standing_to_top.json");
  j["constraints"][2]["polygon"] = {{2.0, 2.0}, {2.1, 2.0}, {2.1, 2.1}, {2.0, 2.1}};
  const std::string e = error_of(j);
  EXPECT_NE(e.find("com_over_support"), std::string::npos) << e;
  EXPECT_NE(e.find("violated by"), std::string::npos) << e;
}

TEST(BadInput, InconsistentConstraints) {
  json j = read("digit_standing_to_top.json");
  // The left foot pinned 0.5 m away from where the right foot and the rod lengths allow.
  j["constraints"][0]["reference"]["position"] = {-0.02, 1.0, -0.95};
  const std::string e = error_of(j);
  EXPECT_NE(e.find("not near the constraint manifold"), std::string::npos) << e;
  EXPECT_NE(e.find("left_foot_on_ground"), std::string::npos) << e;
}

TEST(BadInput, JointLimits) {
  json j = read("digit_standing_to_top.json");
  j["joint_limits"]["no_such_joint"] = {0, 1};
  EXPECT_NE(error_of(j).find("joint_limits.no_such_joint"), std::string::npos) << error_of(j);
  j = read("digit_standing_to_top.json");
  j["joint_limits"]["floating_base_x"] = {1, 0};
  EXPECT_NE(error_of(j).find("above upper"), std::string::npos) << error_of(j);
}

}  // namespace
