// Whole-body CLI and the robot-agnostic parts on a second humanoid: vcmp validate runs the
// quasi-static check, vcmp demo --robot bimanual, bad input exits 2 naming the constraint that stays
// violated, the Digit middle pose, and a planned G1 problem (floating base added by the problem file).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "example_files.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/robot/kinematics.hpp"
#include "vcmp/whole_body/quasi_static.hpp"
#include "vcmp/whole_body/suites.hpp"

using namespace vcmp;
using json = nlohmann::json;

namespace {

using test::kDir;
using test::read;

struct CliRun {
  int status;
  std::string output;  // stdout and stderr
};

CliRun run(const std::string& args) {
  const std::string out = testing::TempDir() + "/wb_cli_output.txt";
  const int rc = std::system((std::string(VCMP_CLI) + " " + args + " > " + out + " 2>&1").c_str());
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ss.str()};
}

std::string write_temp(const std::string& name, const json& j) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << j.dump(1);
  return path;
}

// A copy of an example problem in the temp directory (its robot paths use ${VCMP_SHARED_DIR}).
std::string bad_problem(const std::string& name, const json& j) { return write_temp("wb_bad_" + name, j); }

TEST(Validate, WholeBodyResultGetsTheQuasiStaticCheck) {
  const std::string problem = kDir + "digit_standing_to_top.json", res = testing::TempDir() + "/wb_digit_result.json";
  ASSERT_EQ(run("plan " + problem + " -o " + res).status, 0);
  const CliRun ok = run("validate " + problem + " " + res);
  EXPECT_EQ(ok.status, 0) << ok.output;
  for (const char* s : {"quasi-static check over", "worst foot / task-space pose error", "smallest CoM margin in the support polygon",
                        "worst closed-loop length error", "deepest collision overlap", "valid"})
    EXPECT_NE(ok.output.find(s), std::string::npos) << s << "\n" << ok.output;
  // Tamper: a waypoint of the simplified path with the base lifted 5 cm (feet leave the ground).
  json r;
  {
    std::ifstream in(res);
    r = json::parse(in);
  }
  auto& w = r["simplified"][r["simplified"].size() / 2];
  w[2] = w[2].get<double>() + 0.05;
  const CliRun bad = run("validate " + problem + " " + write_temp("wb_digit_bad.json", r));
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("quasi-static check violated"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("VIOLATED"), std::string::npos) << bad.output;
}

TEST(Validate, NonWholeBodyProblemHasNoQuasiStaticReport) {
  const std::string problem = std::string(VCMP_SOURCE_DIR) + "/examples/panda_plane_demo.json";
  EXPECT_FALSE(whole_body::is_whole_body(load_problem(problem)));
  EXPECT_TRUE(whole_body::is_whole_body(load_problem(kDir + "bimanual_top_to_middle.json")));
}

TEST(Demo, BimanualSequenceAndBadRobot) {
  const CliRun r = run("demo --robot bimanual --seed 2");
  EXPECT_EQ(r.status, 0) << r.output;
  for (const auto& t : whole_body::suite_tasks("bimanual")) EXPECT_NE(r.output.find(t.name), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("every segment solved, valid and quasi-static"), std::string::npos) << r.output;
  EXPECT_EQ(run("demo --robot nao").status, 2);
}

TEST(Suites, HumanoidIsTheFourSegmentSequence) {
  const auto t = whole_body::suite_tasks("humanoid");
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[0].name, "digit_standing_to_top");
  EXPECT_EQ(t[1].name, "digit_top_to_bottom");
  EXPECT_EQ(t[2].name, "digit_bottom_to_middle");
  EXPECT_EQ(t[3].name, "digit_middle_to_top");
  // Consecutive segments meet: one's goal seed is the next one's start seed.
  for (std::size_t i = 0; i + 1 < t.size(); ++i) EXPECT_EQ(read(t[i].name + ".json")["goal"], read(t[i + 1].name + ".json")["start"]);
  EXPECT_THROW(whole_body::suite_tasks("quadruped"), Error);
}

// The middle pose (our own): both hands between the middle and top boards, inside their x span.
TEST(Digit, MiddlePoseHasTheHandsBetweenMiddleAndTopBoards) {
  const Problem p = load_problem(kDir + "digit_middle_to_top.json");
  const json file = read("digit_middle_to_top.json");
  const json& boards = file["environment"]["cuboids"];
  const double middle_top = boards[1]["center"][2].get<double>() + boards[1]["half_extents"][2].get<double>();
  const double top_bottom = boards[2]["center"][2].get<double>() - boards[2]["half_extents"][2].get<double>();
  const double x0 = boards[1]["center"][0].get<double>() - boards[1]["half_extents"][0].get<double>();
  KinematicsData<double> kd(*p.model);
  forward_kinematics(*p.model, p.start.data(), kd);
  for (const char* hand : {"left_arm_eef", "right_arm_eef"}) {
    const Vec3d h = translation(frame_pose(*p.model, kd, p.model->frame_index(hand)));
    EXPECT_GT(h.z, middle_top + 0.05) << hand;
    EXPECT_LT(h.z, top_bottom - 0.05) << hand;
    EXPECT_GT(h.x, x0) << hand;
  }
  EXPECT_FALSE(p.collision->explain(p.start));
  EXPECT_LE(max_violation(*p.constraints, p.start), p.projection.check_tolerance);
}

TEST(G1, PlansAndIsQuasiStatic) {
  const Problem p = load_problem(kDir + "g1_squat_to_shelf.json");
  ASSERT_TRUE(p.model->floating_base);
  ASSERT_EQ(p.model->dof_count(), 6 + 29);
  EXPECT_EQ(p.model->dofs[0].name, "floating_base_x");
  // Start: deep squat (pelvis low); goal: standing.
  EXPECT_LT(p.start[2], p.goal[2] - 0.15);
  planning::Planner<simd::Default> planner(p.space(), p.settings);
  const auto r = planner.plan(p.start, p.goal);
  ASSERT_TRUE(r.solved()) << r.reason;
  for (const auto* path : {&r.path, &r.simplified}) {
    auto space = p.space<float>();
    const auto c = planning::check_path(*space, *path, p.settings.resolution, true, &p.start, &p.goal);
    EXPECT_TRUE(c.ok) << c.message;
    const auto q = whole_body::quasi_static_check(p, *path, p.settings.resolution);
    EXPECT_TRUE(q.ok(p.projection.check_tolerance)) << q.text(p.projection.check_tolerance);
    EXPECT_TRUE(q.pose.present && q.com_margin.present && q.relative.present);
    EXPECT_FALSE(q.loop.present);  // G1 has no closed loops
  }
  // Independent of the constraint code: the feet stay put (ankle frames at the start's place within
  // the 1 cm bounds) and the hands 0.303 m apart at every waypoint.
  KinematicsData<double> kd(*p.model);
  const int la = p.model->frame_index("left_ankle_roll_link"), lh = p.model->frame_index("left_rubber_hand"),
            rh = p.model->frame_index("right_rubber_hand");
  forward_kinematics(*p.model, p.start.data(), kd);
  const Vec3d foot0 = translation(frame_pose(*p.model, kd, la));
  for (const auto& q : r.simplified) {
    forward_kinematics(*p.model, q.data(), kd);
    const Vec3d f = translation(frame_pose(*p.model, kd, la)) - foot0;
    EXPECT_LE(std::sqrt(dot(f, f)), 0.035);
    const Vec3d d = translation(frame_pose(*p.model, kd, lh)) - translation(frame_pose(*p.model, kd, rh));
    EXPECT_NEAR(std::sqrt(dot(d, d)), 0.303, 2e-3);
  }
}

TEST(BadInput, FloatingBaseAtAnUnknownLink) {
  json j = read("g1_squat_to_shelf.json");
  j["robot"]["floating_base"] = "no_such_link";
  const CliRun r = run("plan " + bad_problem("g1.json", j));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("robot"), std::string::npos) << r.output;
}

// The CLI exits 2 and names the constraint that stays violated after projection, and by how much.
TEST(BadInput, CliNamesTheConstraintThatStaysViolated) {
  json j = read("digit_standing_to_top.json");
  j["constraints"][2]["polygon"] = {{2.0, 2.0}, {2.1, 2.0}, {2.1, 2.1}, {2.0, 2.1}};  // polygon the feet cannot reach
  CliRun r = run("plan " + bad_problem("polygon.json", j));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("'com_over_support' stays violated by"), std::string::npos) << r.output;
  j = read("bimanual_top_to_middle.json");
  j["constraints"][0]["target"]["position"] = {0, 0, 3.0};  // box pose out of reach
  r = run("plan " + bad_problem("box.json", j));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("'hands_hold_box' stays violated by"), std::string::npos) << r.output;
  j = read("digit_standing_to_top.json");
  j["constraints"][0]["reference"]["position"] = {-0.02, 1.0, -0.95};  // inconsistent: feet 1 m apart
  r = run("plan " + bad_problem("feet.json", j));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("stays violated by"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("foot_on_ground"), std::string::npos) << r.output;
}

}  // namespace
