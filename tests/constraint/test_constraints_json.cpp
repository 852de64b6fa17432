// JSON constraint stacks: the example files load and behave, bad input names constraint and field,
// and the `vcmp project` CLI (exit 0 converged, 1 not converged, 2 bad input).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "problems.hpp"
#include "vcmp/io/constraints.hpp"

namespace vcmp {
namespace {

using json = nlohmann::json;

std::string example(const std::string& name) { return std::string(VCMP_SOURCE_DIR) + "/examples/constraints/" + name; }

/// The Error message thrown by constraints_from_json, or "" if it did not throw.
std::string error_of(const json& j, std::shared_ptr<const Model> m = problems::panda()) {
  try {
    constraints_from_json(j, m, "test.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

json tsr(json lower = {-1, -1, -1, -1, -1, -1}, json upper = {1, 1, 1, 1, 1, 1}) {
  return {{"type", "task_space"}, {"name", "hand"}, {"frame", "panda_grasptarget"}, {"lower", lower}, {"upper", upper}};
}

TEST(ConstraintsJson, ExamplesLoad) {
  const auto plane = constraints_from_json(read_json_file(example("panda_plane.json")), problems::panda(), "panda_plane.json");
  EXPECT_EQ(plane.size(), 1u);
  EXPECT_EQ(plane.names()[0], "hand_on_plane");
  const auto doc = read_json_file(example("digit_whole_body.json"));
  const auto digit = constraints_from_json(doc, problems::digit(), "digit_whole_body.json");
  EXPECT_EQ(digit.size(), 6u);
  EXPECT_EQ(digit.rows(), 6 + 6 + 2 + 1 + 1 + 6);
  const auto st = projection_settings_from_json(doc, "digit_whole_body.json");
  EXPECT_EQ(st.combination, ProjectionCombination::Stacked);
  // The file's stack is the same as the test's C++ stack: equal residuals at a seed.
  ConstraintSet cpp(problems::digit());
  problems::add_digit_constraints(cpp, true);
  const auto q =
      problems::digit_configuration(*problems::digit(), problems::tasks()["tasks"]["digit"]["named_configurations"]["rack_2"]["values"]);
  const auto a = violations(digit, q), b = violations(cpp, q);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-6) << i;
  EXPECT_GT(a[5], 0.01);  // rack_2 is off the box-hold pose
}

TEST(ConstraintsJson, FixedPoseAndDistanceAndUnits) {
  json j = {
      {"constraints",
       {{{"type", "fixed_pose"}, {"frame", "panda_hand"}, {"pose", {{"position", {0.3, 0, 0.5}}, {"orientation_wxyz", {0, 1, 0, 0}}}}},
        {{"type", "distance"}, {"frame_a", "panda_link0"}, {"frame_b", "panda_hand"}, {"min_length", 0.2}, {"max_length", 0.9}}}}};
  const auto set = constraints_from_json(j, problems::panda(), "t.json");
  EXPECT_EQ(set.rows(), 7);
  EXPECT_EQ(set.names()[0], "constraint_0");
  EXPECT_EQ(set[0].lower, std::vector<double>(6, 0.0));
}

void expect_error(const json& j, const std::vector<std::string>& parts, std::shared_ptr<const Model> m = problems::panda()) {
  const std::string msg = error_of(j, m);
  ASSERT_FALSE(msg.empty()) << j.dump();
  for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
}

TEST(ConstraintsJson, BadInput) {
  expect_error(json{{"constraints", json::array()}}, {"test.json", "empty"});
  expect_error(json::array(), {"empty"});
  expect_error(json{{"constraints", {tsr({-1, -1, 2, -1, -1, -1})}}}, {"constraint 0", "'hand'", "row 2", "lower 2 > upper 1"});
  {
    json c = tsr();
    c["frame"] = "no_such_frame";
    expect_error(json{{"constraints", {c}}}, {"constraint 0", "'hand'", "frame", "no_such_frame"});
  }
  {
    json c = tsr();
    c["reference"] = {{"orientation_wxyz", {1, 0.2, 0, 0}}};
    expect_error(json{{"constraints", {tsr(), c}}}, {"constraints[1]", "'hand'", "reference.orientation_wxyz", "unit quaternion"});
  }
  {
    json c = tsr();
    c["colour"] = "red";
    expect_error(json{{"constraints", {c}}}, {"constraints[0]", "unknown key 'colour'"});
  }
  expect_error(json{{"constraints", {tsr()}}, {"extra", 1}}, {"unknown key 'extra'"});
  expect_error(json{{"constraints", {{{"type", "com_polygon"}, {"name", "com"}, {"polygon", {{0, 0}, {1, 0}}}}}}},
               {"constraint 0", "'com'", "polygon", "at least 3"}, problems::digit());
  expect_error(json{{"constraints", {{{"type", "com_polygon"}, {"name", "com"}, {"polygon", {{0, 0}, {1, 0}, {0.2, 0.2}, {0, 1}}}}}}},
               {"'com'", "not convex"}, problems::digit());
  expect_error(json{{"constraints", {{{"type", "relative_pose"}, {"name", "rel"}, {"frame", "panda_hand"}, {"relative_to", "nowhere"}}}}},
               {"'rel'", "relative_to", "nowhere"});
  expect_error(json{{"constraints", {{{"type", "warp"}}}}}, {"constraints[0]", "unknown type 'warp'"});
  expect_error(json{{"constraints", {tsr({-1, -1, -1})}}}, {"'hand'", "lower", "6 numbers"});
  {
    json c = tsr();
    c["lower"][4] = "x";
    expect_error(json{{"constraints", {c}}}, {"'hand'", "lower[4]", "number"});
  }
  expect_error(json{{"constraints", {{{"type", "distance"}, {"name", "rod"}, {"frame_a", "panda_hand"}, {"frame_b", "panda_link0"}}}}},
               {"'rod'", "length"});
  // Settings errors
  try {
    projection_settings_from_json(json{{"settings", {{"method", "newton"}}}}, "s.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("newton"), std::string::npos);
  }
  try {
    projection_settings_from_json(json{{"settings", {{"max_iterations", 0}}}}, "s.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("settings.max_iterations"), std::string::npos);
  }
}

TEST(ConstraintsApi, BadInputWithoutJson) {
  ConstraintSet abstract(3);
  EXPECT_THROW(abstract.add_com_polygon("com", {{0, 0}, {1, 0}, {0, 1}}), Error);  // needs a robot
  EXPECT_THROW(ConstraintSet(0), Error);
  ConstraintSet set(problems::panda());
  EXPECT_THROW(set.add_relative_pose("same", "panda_hand", "panda_hand", Transformd::identity(), {}, {}), Error);
  Transformd bad = Transformd::identity();
  bad.r[0] = 2;
  EXPECT_THROW(set.add_task_space("x", "panda_hand", bad, Transformd::identity(), {}, {}), Error);
  EXPECT_THROW(set.add_user("u", 0, [](const auto*, auto*, auto*) {}), Error);
  EXPECT_THROW(set.add_user("u", 1, [](const auto*, auto*, auto*) {}, {1}, {0}), Error);
  EXPECT_THROW(violations(set, std::vector<double>{1.0, 2.0}), Error);
}

// ---- CLI ---------------------------------------------------------------------------------
struct CliRun {
  int status = -1;
  std::string out;
};

CliRun run(const std::string& args) {
  const std::string cmd = std::string(VCMP_CLI) + " " + args + " 2>/dev/null";
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string write_temp(const std::string& name, const json& j) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << j.dump();
  return path;
}

TEST(Cli, ProjectConvergesAndReports) {
  const std::string robot = "--robot " + problems::shared_dir() + "/robots/panda/panda_spherized.urdf";
  const CliRun r = run("project " + robot + " --constraints " + example("panda_line.json") + " --q 0.2,0.5,0,-1.8,0,2.3,0.78");
  ASSERT_EQ(r.status, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_GT(j["iterations"].get<int>(), 1);
  ASSERT_EQ(j["residuals"].size(), 1u);
  EXPECT_EQ(j["residuals"][0]["name"], "hand_on_line");
  // Independent check of the printed configuration.
  auto set = constraints_from_json(read_json_file(example("panda_line.json")), problems::panda(), "line");
  EXPECT_LE(max_violation(set, j["q"].get<std::vector<double>>()), 1e-3);
  EXPECT_GT(max_violation(set, j["seed"].get<std::vector<double>>()), 1e-2);
}

TEST(Cli, ProjectFailsWithReason) {
  const std::string robot = "--robot " + problems::shared_dir() + "/robots/panda/panda_spherized.urdf";
  const CliRun r =
      run("project " + robot + " --constraints " + example("panda_line.json") + " --q 0.2,0.5,0,-1.8,0,2.3,0.78 --iterations 1");
  EXPECT_EQ(r.status, 1);
  const json j = json::parse(r.out);
  EXPECT_FALSE(j["converged"].get<bool>());
  EXPECT_NE(j["reason"].get<std::string>().find("hand_on_line"), std::string::npos);
}

TEST(Cli, ProjectBadInputExits2) {
  const std::string robot = "--robot " + problems::shared_dir() + "/robots/panda/panda_spherized.urdf";
  EXPECT_EQ(run("project " + robot + " --constraints " + example("panda_line.json") + " --q 0.2,0.5").status, 2);
  EXPECT_EQ(run("project " + robot + " --constraints /nonexistent.json --q 0,0,0,0,0,0,0").status, 2);
  const std::string bad = write_temp("bad_stack.json", json{{"constraints", {tsr({-1, -1, 2, -1, -1, -1})}}});
  EXPECT_EQ(run("project " + robot + " --constraints " + bad + " --q 0,0,0,-1,0,1,0").status, 2);
  EXPECT_EQ(run("project " + robot + " --q 0,0,0,-1,0,1,0").status, 2);  // --constraints missing
}

TEST(Cli, ProjectDigitStack) {
  const auto& named = problems::tasks()["tasks"]["digit"]["named_configurations"];
  const auto q = problems::digit_configuration(*problems::digit(), named["rack_2"]["values"]);
  std::string qs;
  for (double v : q) qs += (qs.empty() ? "" : ",") + std::to_string(v);
  const CliRun r = run("project --robot " + problems::shared_dir() + "/robots/digit/digit_model_floating_spherized.urdf --constraints " +
                       example("digit_whole_body.json") + " --q " + qs);
  ASSERT_EQ(r.status, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["residuals"].size(), 6u);
  ConstraintSet cpp(problems::digit());
  problems::add_digit_constraints(cpp, true);
  EXPECT_LE(max_violation(cpp, j["q"].get<std::vector<double>>()), 1e-3);
}

}  // namespace
}  // namespace vcmp

namespace vcmp {
TEST(ConstraintsJson, ReduceRowsSetting) {
  EXPECT_TRUE(projection_settings_from_json(nlohmann::json::object(), "s.json").reduce_rows);  // the default
  EXPECT_FALSE(projection_settings_from_json(nlohmann::json{{"settings", {{"reduce_rows", false}}}}, "s.json").reduce_rows);
  try {
    projection_settings_from_json(nlohmann::json{{"settings", {{"reduce_rows", "no"}}}}, "s.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("settings.reduce_rows"), std::string::npos) << e.what();
  }
}
}  // namespace vcmp
