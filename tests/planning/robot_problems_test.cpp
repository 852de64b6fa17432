// Planning with the Panda: the shipped examples, McVAMP plane problems, generated problems,
// bad input, and several planners on several threads at once.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "vcmp/io/problem.hpp"
#include "vcmp/io/scene.hpp"
#include "vcmp/planning/rng.hpp"

using namespace vcmp;
using json = nlohmann::json;

namespace {

const std::string kExamples = std::string(VCMP_SOURCE_DIR) + "/examples/";
const std::string kMcvamp = std::string(VCMP_SHARED_DIR) + "/benchmarks/mcvamp/";

// Independent re-check: the double-precision constraint reference (violations) and the collision
// explainer at every waypoint, gaps against the resolution, endpoints against the problem.
void expect_valid(const Problem& p, const planning::PlanResult& r) {
  ASSERT_TRUE(r.solved()) << r.reason;
  for (const auto* path : {&r.path, &r.simplified}) {
    ASSERT_GE(path->size(), 2u);
    EXPECT_EQ(path->front(), p.start);
    EXPECT_EQ(path->back(), p.goal);
    for (std::size_t i = 0; i < path->size(); ++i) {
      const auto& q = (*path)[i];
      if (p.constraints) {
        for (double v : violations(*p.constraints, q)) ASSERT_LE(v, p.projection.check_tolerance) << "waypoint " << i;
      }
      const auto hit = p.collision->explain(q);
      ASSERT_FALSE(hit.has_value()) << "waypoint " << i << ": " << hit->message;
      if (i) {
        double g = 0;
        for (std::size_t j = 0; j < q.size(); ++j) g += std::pow(q[j] - (*path)[i - 1][j], 2);
        ASSERT_LE(std::sqrt(g), p.settings.resolution * (1 + 1e-6)) << "gap before waypoint " << i;
      }
    }
    auto space = p.space<float>();
    const auto c = planning::check_path(*space, *path, p.settings.resolution, p.constraints != nullptr, &p.start, &p.goal);
    EXPECT_TRUE(c.ok) << c.message;
  }
  EXPECT_LE(r.simplified_cost, r.cost + 1e-9);
}

planning::PlanResult plan(const Problem& p) {
  planning::Planner<simd::Default> planner(p.space(), p.settings);
  return planner.plan(p.start, p.goal);
}

std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    load_problem_string(text, "bad.json", kExamples, overrides);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

json demo_json() {
  std::ifstream in(kExamples + "panda_plane_demo.json");
  return json::parse(in);
}

TEST(RobotProblems, ShippedExamplesPlanAndValidate) {
  for (const char* name : {"panda_plane_demo.json", "panda_line.json", "panda_plane_mcvamp.json", "panda_maze.json"}) {
    SCOPED_TRACE(name);
    for (std::uint64_t seed : {1, 2}) {
      const Problem p = load_problem(kExamples + name, {"seed=" + std::to_string(seed), "time_limit=5"});
      ASSERT_TRUE(p.constraints);
      expect_valid(p, plan(p));
    }
  }
}

TEST(RobotProblems, McvampPlaneSampleImports) {
  // Every 8th problem of the public sample, cuboid counts 0 to 100.
  for (int index = 0; index < 65; index += 8) {
    SCOPED_TRACE(index);
    const std::string text = R"({"import": {"format": "mcvamp-plane", "problems": ")" + kMcvamp +
                             R"(plane_problems_sample.json", "index": )" + std::to_string(index) + R"(}, "planner": {"time_limit": 5}})";
    const Problem p = load_problem_string(text, "import.json", kExamples);
    EXPECT_EQ(p.model->dof_count(), 7);
    expect_valid(p, plan(p));
  }
}

TEST(RobotProblems, AllValidAgreesWithTheLaneMask) {
  // Space::all_valid (used for edges, may stop at the first invalid lane) against all(valid) on
  // batches in the clutter of the last sample problem (100 cuboids): free, colliding and mixed.
  const std::string text =
      R"({"import": {"format": "mcvamp-plane", "problems": ")" + kMcvamp + R"(plane_problems_sample.json", "index": 64}})";
  const Problem p = load_problem_string(text, "import.json", kExamples);
  auto space = p.space<simd::Default>();
  constexpr int W = simd::width<simd::Default>;
  const int n = space->dof();
  planning::Rng rng(3);
  std::vector<simd::Default> q(n);
  alignas(64) float col[W];
  int all = 0, some = 0;
  for (int b = 0; b < 400; ++b) {
    const float spread = static_cast<float>(b % 4) * 0.1f;  // small spreads around the start: mostly free batches
    for (int j = 0; j < n; ++j) {
      for (int l = 0; l < W; ++l) {
        const double u = b % 2 ? rng.uniform(space->lower(j), space->upper(j)) : p.start[j] + spread * rng.normal();
        col[l] = static_cast<float>(std::clamp(u, space->lower(j), space->upper(j)));
      }
      q[j] = simd::load<simd::Default>(col);
    }
    const bool every = simd::all(space->valid(q.data()));
    EXPECT_EQ(space->all_valid(q.data()), every) << "batch " << b;
    all += every;
    some += !every;
  }
  EXPECT_GT(all, 0);
  EXPECT_GT(some, 0);
}

TEST(RobotProblems, StartAtAJointLimit) {
  // lp problem 11 starts with panda_joint4 exactly at its upper limit 0.0873, which rounds past it
  // in float: the tree root must be clamped (with seed 12 and 8 lanes a dense point at the float
  // root value failed the path check).
  const std::string text = R"({"import": {"format": "mcvamp-line", "problems": ")" + kExamples +
                           R"(benchmarks/lp.json", "index": 11}, "planner": {"seed": 12, "time_limit": 5}})";
  const Problem p = load_problem_string(text, "import.json", kExamples);
  ASSERT_EQ(p.start[3], p.model->dofs[3].upper);
  expect_valid(p, plan(p));
}

TEST(RobotProblems, McvampMazeImports) {
  const std::string text = R"({"import": {"format": "mcvamp-maze", "problems": ")" + kMcvamp + R"(maze_pen_problems.json", "scene": ")" +
                           kMcvamp + R"(maze_scene.json", "index": 7}})";
  const Problem p = load_problem_string(text, "maze.json", kExamples);
  EXPECT_EQ(p.environment->size(), 26u);
  ASSERT_EQ(p.attachments.size(), 1u);
  EXPECT_EQ(p.attachments[0].spheres.size(), 9u);
  // The seeds are within the region's +-1 cm height band, so they satisfy it as given.
  for (double v : violations(*p.constraints, p.start)) EXPECT_LE(v, p.projection.check_tolerance);
  for (double v : violations(*p.constraints, p.goal)) EXPECT_LE(v, p.projection.check_tolerance);
  EXPECT_FALSE(p.collision->explain(p.start).has_value());
}

// A LoadCache (vcmp bench's loader) parses each imported file once and shares one robot model per
// robot; the problems it gives are the uncached ones: same endpoints, scene, constraint, plans.
TEST(RobotProblems, LoadCacheGivesTheSameProblems) {
  LoadCache cache;
  const std::string spherized = std::string(VCMP_SHARED_DIR) + "/robots/panda/panda_spherized.urdf";
  struct Case {
    std::string text;
    int robot;  // 0: built-in Panda, 1: spherized URDF
  };
  std::vector<Case> cases;
  for (int index : {0, 17, 64})
    cases.push_back({R"({"import": {"format": "mcvamp-plane", "problems": ")" + kMcvamp + R"(plane_problems_sample.json", "index": )" +
                         std::to_string(index) + "}}",
                     0});
  for (int index : {1, 9})
    cases.push_back({R"({"import": {"format": "mcvamp-maze", "problems": ")" + kMcvamp + R"(maze_pen_problems.json", "scene": ")" +
                         kMcvamp + R"(maze_scene.json", "index": )" + std::to_string(index) + "}}",
                     0});
  cases.push_back({R"({"robot": ")" + spherized + R"(", "import": {"format": "mcvamp-plane", "problems": ")" + kMcvamp +
                       R"(plane_problems_sample.json", "index": 17}})",
                   1});
  const Model* shared[2] = {nullptr, nullptr};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE(k);
    const Problem a = load_problem_string(cases[k].text, "import.json", kExamples, {"seed=5", "time_limit=5"});
    const Problem b = load_problem_string(cases[k].text, "import.json", kExamples, {"seed=5", "time_limit=5"}, &cache);
    const Model*& m = shared[cases[k].robot];
    if (!m) m = b.model.get();
    EXPECT_EQ(b.model.get(), m);  // one model per robot
    EXPECT_EQ(a.model->dof_count(), b.model->dof_count());
    EXPECT_EQ(a.model->spheres.size(), b.model->spheres.size());
    EXPECT_EQ(a.start, b.start);
    EXPECT_EQ(a.goal, b.goal);
    EXPECT_EQ(a.environment->size(), b.environment->size());
    EXPECT_EQ(a.attachments.size(), b.attachments.size());
    EXPECT_EQ(a.constraints->rows(), b.constraints->rows());
    const auto ra = plan(a), rb = plan(b);
    ASSERT_TRUE(ra.solved() && rb.solved()) << ra.reason << " / " << rb.reason;
    EXPECT_EQ(ra.iterations, rb.iterations);
    EXPECT_EQ(ra.path, rb.path);
  }
  EXPECT_NE(shared[0], shared[1]);  // the URDF's model is its own
  EXPECT_NE(shared[0]->spheres.size(), shared[1]->spheres.size());
}

// A problem's environment may be a scene file: its obstacles and attachments are the problem's,
// exactly as the scene reader gives them; inline scenes and "attachments" use the same format.
TEST(RobotProblems, EnvironmentFromASceneFile) {
  json j = demo_json();
  j.erase("constraints");
  j["start"] = {0, -0.3, 0, -2.2, 0, 2.0, 0.785};
  j["goal"] = {0.5, -0.3, 0, -2.2, 0, 2.0, 0.785};
  j["environment"] = "scenes/panda_table.json";
  const Problem p = load_problem_string(j.dump(), "scene.json", kExamples);
  const Model& m = *p.model;
  const Environment scene = load_scene_file(kExamples + "scenes/panda_table.json");
  const auto attachments = load_scene_attachments(kExamples + "scenes/panda_table.json", m);
  ASSERT_EQ(p.environment->size(), scene.size());
  ASSERT_EQ(p.attachments.size(), attachments.size());
  ASSERT_EQ(p.attachments.size(), 1u);
  EXPECT_EQ(p.attachments[0].name, "pen");
  EXPECT_EQ(p.attachments[0].spheres.size(), attachments[0].spheres.size());
  // The same scene written inline, with the attachment under "attachments" and "link" for "frame".
  std::ifstream in(kExamples + "scenes/panda_table.json");
  json inline_scene = json::parse(in);
  json att = inline_scene["attachments"];
  inline_scene.erase("attachments");
  att[0]["link"] = att[0]["frame"];
  att[0].erase("frame");
  j["environment"] = inline_scene;
  j["attachments"] = att;
  const Problem q = load_problem_string(j.dump(), "inline.json", kExamples);
  EXPECT_EQ(q.environment->size(), scene.size());
  ASSERT_EQ(q.attachments.size(), 1u);
  EXPECT_EQ(q.attachments[0].frame, "panda_grasptarget");
  EXPECT_EQ(q.attachments[0].touch_links, attachments[0].touch_links);
}

// Generated problems: the demo's constraint with random boxes, random seeds on the manifold.
TEST(RobotProblems, GeneratedProblems) {
  planning::Rng rng(42);
  int solved = 0, total = 0;
  for (int k = 0; k < 6; ++k) {
    json j = demo_json();
    json boxes = json::array();
    const int count = static_cast<int>(rng.below(20));
    for (int i = 0; i < count; ++i) {
      const double h = rng.uniform(0.02, 0.05);
      boxes.push_back({{"name", "g" + std::to_string(i)},
                       {"center", {rng.uniform(0.3, 0.8), rng.uniform(-0.6, 0.6), rng.uniform(0.0, 0.8)}},
                       {"half_extents", {h, h, h}}});
    }
    j["environment"]["cuboids"] = boxes;
    j["planner"]["seed"] = k + 1;
    j["planner"]["time_limit"] = 3;
    Problem p;
    try {
      p = load_problem_string(j.dump(), "generated.json", kExamples);
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("hits"), std::string::npos) << e.what();  // a box on the start or goal
      continue;
    }
    ++total;
    const auto r = plan(p);
    if (!r.solved()) continue;
    ++solved;
    expect_valid(p, r);
  }
  EXPECT_GE(total, 3);
  EXPECT_EQ(solved, total);
}

TEST(RobotProblems, UnconstrainedProblem) {
  json j = demo_json();
  j.erase("constraints");
  const Problem p = load_problem_string(j.dump(), "free.json", kExamples);
  EXPECT_FALSE(p.constraints);
  const auto r = plan(p);
  ASSERT_TRUE(r.solved()) << r.reason;
  for (const auto* path : {&r.path, &r.simplified}) {
    auto space = p.space<float>();
    const auto c = planning::check_path(*space, *path, p.settings.resolution, false, &p.start, &p.goal);
    EXPECT_TRUE(c.ok) << c.message;
  }
}

TEST(RobotProblems, ThreadsGiveTheSinglethreadedPaths) {
  const Problem p = load_problem(kExamples + "panda_plane_demo.json");
  constexpr int kRuns = 4;
  std::vector<planning::PlanResult> single(kRuns), threaded(kRuns);
  auto run = [&p](int i) {
    planning::PlannerSettings s = p.settings;
    s.seed = 10 + i;
    planning::Planner<simd::Default> planner(p.space(), s);
    return planner.plan(p.start, p.goal);
  };
  for (int i = 0; i < kRuns; ++i) single[i] = run(i);
  std::vector<std::thread> threads;
  for (int i = 0; i < kRuns; ++i) threads.emplace_back([&, i] { threaded[i] = run(i); });
  for (auto& t : threads) t.join();
  for (int i = 0; i < kRuns; ++i) {
    ASSERT_TRUE(single[i].solved());
    EXPECT_EQ(single[i].path, threaded[i].path) << "seed " << 10 + i;
    EXPECT_EQ(single[i].simplified, threaded[i].simplified);
    EXPECT_EQ(single[i].iterations, threaded[i].iterations);
  }
  EXPECT_NE(single[0].path, single[1].path);
}

TEST(RobotProblems, StartOrGoalOffTheManifoldOrColliding) {
  json j = demo_json();
  j["start"][0] = 0.3;  // moves the hand off the plane, farther than the allowed seed distance
  j["projection"] = {{"seed_distance", 0.05}};
  std::string e = error_of(j.dump());
  EXPECT_NE(e.find("start is not near the constraint manifold"), std::string::npos) << e;
  EXPECT_NE(e.find("'hand_level_on_plane'"), std::string::npos) << e;
  j = demo_json();
  j["environment"]["cuboids"].push_back({{"name", "on_goal"}, {"center", {0.29, -0.62, 0.44}}, {"half_extents", {0.05, 0.05, 0.05}}});
  e = error_of(j.dump());
  EXPECT_NE(e.find("goal is invalid"), std::string::npos) << e;
  EXPECT_NE(e.find("'on_goal'"), std::string::npos) << e;
  j = demo_json();
  j["goal"][3] = -0.01;  // beyond panda_joint4's upper limit
  e = error_of(j.dump());
  EXPECT_NE(e.find("goal"), std::string::npos) << e;
}

TEST(RobotProblems, BadInputNamesTheField) {
  auto with = [](auto edit) {
    json j = demo_json();
    edit(j);
    return j.dump();
  };
  EXPECT_NE(error_of("{ not json").find("malformed JSON"), std::string::npos);
  std::string e = error_of(with([](json& j) { j["colour"] = "red"; }));
  EXPECT_NE(e.find("unknown key 'colour'"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["planner"]["rnage"] = 1; }));
  EXPECT_NE(e.find("unknown key 'rnage'"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["environment"]["cuboids"][0]["colour"] = 1; }));
  EXPECT_NE(e.find("field 'environment': cuboids[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("'colour'"), std::string::npos) << e;
  e = error_of(with([](json& j) {
    j["attachments"] = {
        {{"name", "pen"}, {"frame", "panda_hand"}, {"link", "panda_hand"}, {"spheres", {{{"center", {0, 0, 0}}, {"radius", 0.01}}}}}};
  }));
  EXPECT_NE(e.find("attachments[0]: give either 'frame' or 'link'"), std::string::npos) << e;
  e = error_of(with([](json& j) {
    j["attachments"] = {{{"frame", "no_such_link"}, {"spheres", {{{"center", {0, 0, 0}}, {"radius", 0.01}}}}}};
  }));
  EXPECT_NE(e.find("attachments[0].frame"), std::string::npos) << e;
  EXPECT_NE(e.find("no_such_link"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["environment"]["capsules"] = {{{"a", {0, 0, 0}}, {"b", {0, 0, 1}}, {"radius", -1}}}; }));
  EXPECT_NE(e.find("capsules[0]"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["start"] = {0, 1, 2}; }));
  EXPECT_NE(e.find("field 'start' must have 7 values, has 3"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["robot"] = "no_such_robot"; }));
  EXPECT_NE(e.find("field 'robot'"), std::string::npos) << e;
  EXPECT_NE(e.find("no_such_robot"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["constraints"][0]["frame"] = "no_such_frame"; }));
  EXPECT_NE(e.find("no_such_frame"), std::string::npos) << e;
  EXPECT_NE(e.find("hand_level_on_plane"), std::string::npos) << e;  // the constraint, by name
  e = error_of(with([](json& j) { j["planner"]["resolution"] = 2.0; }));
  EXPECT_NE(e.find("'resolution'"), std::string::npos) << e;
  EXPECT_NE(e.find("'range'"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["planner"]["range"] = "far"; }));
  EXPECT_NE(e.find("planner.range"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["environment"]["cuboids"][0]["half_extents"][1] = -1; }));
  EXPECT_NE(e.find("half_extents"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["constraints"][0]["reference"]["orientation_wxyz"] = {1, 1, 0, 0}; }));
  EXPECT_NE(e.find("unit quaternion"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["constraints"][0]["type"] = "teleport"; }));
  EXPECT_NE(e.find("'teleport'"), std::string::npos) << e;
  e = error_of(with([](json& j) { j["import"] = {{"format", "mcvamp-plane"}, {"problems", "x.json"}}; }));
  EXPECT_NE(e.find("cannot be given together with 'import'"), std::string::npos) << e;
  e = error_of(R"({"import": {"format": "mcvamp-plane", "problems": ")" + kMcvamp + R"(plane_problems_sample.json", "index": 65}})");
  EXPECT_NE(e.find("has 65 problems"), std::string::npos) << e;
  e = error_of(R"({"import": {"format": "mcvamp-cube", "problems": "x"}})");
  EXPECT_NE(e.find("'mcvamp-cube'"), std::string::npos) << e;
  e = error_of(demo_json().dump(), {"resolution=0.9"});
  EXPECT_NE(e.find("'resolution'"), std::string::npos) << e;
  e = error_of(demo_json().dump(), {"no_such=1"});
  EXPECT_NE(e.find("unknown setting 'no_such'"), std::string::npos) << e;
  EXPECT_THROW(load_problem("/no/such/problem.json"), Error);
}

// The CLI: exit status 0 solved, 1 unsolved or invalid path, 2 bad input; validate catches tampering.
int run(const std::string& args) {
  const int rc = std::system((std::string(VCMP_CLI) + " " + args + " > /dev/null 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(Cli, PlanValidateDemo) {
  const std::string dir = testing::TempDir();
  const std::string res = dir + "/h4_result.json", problem = kExamples + "panda_plane_demo.json";
  ASSERT_EQ(run("plan " + problem + " -o " + res + " --seed 3"), 0);
  EXPECT_EQ(run("validate " + problem + " " + res), 0);
  json r;
  {
    std::ifstream in(res);
    r = json::parse(in);
  }
  EXPECT_TRUE(r["solved"].get<bool>());
  EXPECT_EQ(r["settings"]["seed"], 3);
  EXPECT_GT(r["planning_time_ns"].get<long long>(), 0);
  // Tamper: move a middle waypoint off the plane, then make a gap.
  const std::string bad = dir + "/h4_bad.json";
  auto write = [&](const json& j) {
    std::ofstream out(bad);
    out << j.dump();
  };
  json t = r;
  t["simplified"][t["simplified"].size() / 2][0] = t["simplified"][t["simplified"].size() / 2][0].get<double>() + 0.02;
  write(t);
  EXPECT_EQ(run("validate " + problem + " " + bad), 1);
  t = r;
  t["path"].erase(t["path"].size() / 2);
  t["path"].erase(t["path"].size() / 2);
  write(t);
  EXPECT_EQ(run("validate " + problem + " " + bad), 1);
  t = r;
  t["path"][0] = {0, 0, 0};
  write(t);
  EXPECT_EQ(run("validate " + problem + " " + bad), 2);
  EXPECT_EQ(run("plan " + problem + " --set max_iterations=3"), 1);
  EXPECT_EQ(run("plan " + problem + " --set bogus=1"), 2);
  EXPECT_EQ(run("plan /no/such/file.json"), 2);
  EXPECT_EQ(run("demo"), 0);
  EXPECT_EQ(run("demo --robot iiwa14"), 2);
}

}  // namespace

// A line problem whose connect step used to advance forever (projected steps that never got closer
// to the target); connect now stops when a step makes no progress.
TEST(RobotProblems, ConnectStopsWithoutProgress) {
  const json rec = json::parse(R"({"cuboid_obstacles":[],"eef_transforms":[0.5,0.5,0.5,0.5,0.5,0.0,0.45],
    "eef_transforms_ref_frame_w_world":[1,0,0,0,0,0,0],
    "problem_start":[2.91277540120444,-0.9421107045488466,2.0255795678060413,-0.9315318497666638,0.17874337463515258,1.951689293007013,1.3903498055184087],
    "problem_end":[0.6729896739297336,-0.10203720338885512,-0.19788376924737686,-2.5478434930325764,-2.02747288339756,1.3088761840209602,-0.5845510756791635],
    "tsr_lower_bound":[-10.0,-0.0001,-0.0001,-1000.0,-1000.0,-1000.0],"tsr_upper_bound":[10.0,0.0001,0.0001,1000.0,1000.0,1000.0]})");
  const auto file = std::filesystem::temp_directory_path() / ("vcmp_connect_progress_" + std::to_string(::getpid()) + ".json");
  std::ofstream(file) << json::array({rec}).dump();
  const json doc{{"robot", "panda"},
                 {"import", {{"format", "mcvamp-line"}, {"problems", file.string()}, {"index", 0}}},
                 {"planner", {{"time_limit", 5}, {"seed", 1}}}};
  const Problem p = load_problem_string(doc.dump(), "line.json", kExamples);
  expect_valid(p, plan(p));
  std::filesystem::remove(file);
}

// Stage 1 keeps projecting candidate_iterations more iterations after the first candidate
// converges, so the unperturbed steer point (lane 0, tried first) usually wins instead of the
// perturbation that happened to start nearest the manifold. On plane problems with 50-70 cubes
// this needs far fewer iterations (measured 2026-12-17: 65 problems x 4 seeds, mean iterations
// 72-106 -> 34-39). Compared by the geometric mean over 40 runs: the iteration counts are heavy
// tailed, and a sum is decided by the longest run or two (at 8 lanes one problem's runs gave a sum
// ratio of 0.93 with a geometric-mean ratio of 0.47, 2026-12-18).
TEST(RobotProblems, CandidateIterationsLetTheSteerPointWin) {
  if (simd::width<simd::Default> < 8) GTEST_SKIP() << "needs 8 or more candidate lanes (measured at 8 and 16)";
  double log_sum[2] = {0, 0};
  for (int index : {46, 47, 52, 56, 59}) {
    for (int seed = 1; seed <= 8; ++seed) {
      for (int k = 0; k < 2; ++k) {
        const std::string text = R"({"import": {"format": "mcvamp-plane", "problems": ")" + kMcvamp +
                                 R"(plane_problems_sample.json", "index": )" + std::to_string(index) + R"(}})";
        const Problem p = load_problem_string(text, "import.json", kExamples,
                                              {"seed=" + std::to_string(seed), "time_limit=30", "max_iterations=20000",
                                               "candidate_iterations=" + std::to_string(k == 0 ? 0 : 1)});
        const auto r = plan(p);
        expect_valid(p, r);
        log_sum[k] += std::log(static_cast<double>(std::max<long>(r.iterations, 1)));
      }
    }
  }
  const double geomean[2] = {std::exp(log_sum[0] / 40), std::exp(log_sum[1] / 40)};
  std::printf("iterations, geometric mean: candidate_iterations=0 %.1f, 1 %.1f\n", geomean[0], geomean[1]);
  EXPECT_LT(geomean[1], geomean[0] * 0.7) << "candidate_iterations=0 " << geomean[0] << ", 1 " << geomean[1];
  EXPECT_THROW(load_problem_string(
                   R"({"import": {"format": "mcvamp-plane", "problems": ")" + kMcvamp + R"(plane_problems_sample.json", "index": 0}})",
                   "import.json", kExamples, {"candidate_iterations=-1"}),
               Error);
}

// RobotSpace::certainly_on_manifold (the planner's float shortcut for the endpoints' constraint
// check) against the double-precision check: a lane it accepts must pass constraint_violation;
// points projected in double precision are accepted; points moved off the manifold are not all
// accepted. A plane sample problem with its orientation free (one row) and held (four rows).
TEST(RobotProblems, CertainlyOnManifoldImpliesTheDoubleCheck) {
  constexpr int W = simd::width<simd::Default>;
  constexpr int batches = 640 / W;  // 640 points at every width
  for (const std::string file : {"plane_problems_sample.json"}) {
    for (int keep = 0; keep < 2; ++keep) {
      const std::string text = R"({"import": {"format": "mcvamp-plane", "problems": ")" + kMcvamp + file +
                               R"(", "index": 10, "keep_orientation": )" + (keep ? "true" : "false") + "}}";
      const Problem p = load_problem_string(text, "import.json", kExamples);
      auto space = p.space<simd::Default>();
      const int n = space->dof();
      ProjectionSettings ps = p.projection.settings(*p.constraints);
      ps.tolerance = 1e-5;
      planning::Rng rng(5);
      std::vector<simd::Default> q(n);
      std::vector<std::vector<float>> lanes(W, std::vector<float>(n));
      alignas(64) float col[W];
      int held = 0, exact = 0, off_rejected = 0;
      for (int b = 0; b < batches; ++b) {
        for (int l = 0; l < W; ++l) {
          std::vector<double> x(n);
          for (int j = 0; j < n; ++j) x[j] = rng.uniform(space->lower(j), space->upper(j));
          if (!project_reference(*p.constraints, ps, x)) x = p.start;
          const double off = ((b * W + l) % 4) * 1e-4;  // 0, 1e-4, 2e-4, 3e-4 rad on every joint
          for (int j = 0; j < n; ++j)
            lanes[l][j] = static_cast<float>(std::clamp(x[j] + off * (j % 2 ? 1 : -1), space->lower(j), space->upper(j)));
        }
        for (int j = 0; j < n; ++j) {
          for (int l = 0; l < W; ++l) col[l] = lanes[l][j];
          q[j] = simd::load<simd::Default>(col);
        }
        const std::uint32_t bits = simd::bits<simd::Default>(space->certainly_on_manifold(q.data()));
        for (int l = 0; l < W; ++l) {
          const std::vector<double> d(lanes[l].begin(), lanes[l].end());
          const bool passes = space->constraint_violation(d.data()).empty();
          const bool h = (bits >> l) & 1u;
          if (h) EXPECT_TRUE(passes) << "batch " << b << " lane " << l << ": " << space->constraint_violation(d.data());
          held += h;
          if ((b * W + l) % 4 == 0) exact += h;
          if ((b * W + l) % 4 == 3) off_rejected += !h;
        }
      }
      EXPECT_GT(exact, batches * W / 4 * 9 / 10) << "keep " << keep;  // projected points: (almost) all accepted
      EXPECT_GT(off_rejected, 0) << "keep " << keep;
      std::printf("keep_orientation %d: accepted %d of %d, exact %d, 3e-4 off rejected %d\n", keep, held, batches * W, exact, off_rejected);
      EXPECT_GT(held, 0);
    }
  }
}

// The endpoints' float shortcut (RobotSpace::certainly_on_manifold, run at check_tolerance - 0.1
// tolerance) certifies the plane sample's endpoints, which the problem loader accepts up to
// check_tolerance (measured: 130 of 130; with `tolerance` itself 97), and every endpoint it
// certifies passes the double-precision check. The planner counts the endpoints it had to check in
// double (PlannerStats::endpoint_double_checks).
TEST(RobotProblems, PlaneEndpointsCertifiedInFloat) {
  int certified = 0, total = 0;
  long double_checks = 0;
  for (int index = 0; index < 65; ++index) {
    const std::string text = R"({"import": {"format": "mcvamp-plane", "problems": ")" + kMcvamp +
                             R"(plane_problems_sample.json", "index": )" + std::to_string(index) + R"(}})";
    const Problem p = load_problem_string(text, "import.json", kExamples, {"max_iterations=1", "simplify=false"});
    auto space = p.space<simd::Default>();
    const int n = space->dof();
    std::vector<simd::Default> q(n);
    for (int l = 0; l < 2; ++l) {
      const std::vector<double>& e = l == 0 ? p.start : p.goal;
      std::vector<double> ef(n);
      for (int j = 0; j < n; ++j) ef[j] = static_cast<float>(e[j]);
      for (int j = 0; j < n; ++j) q[j] = simd::Default(static_cast<float>(e[j]));  // the endpoint in every lane
      if (simd::bits<simd::Default>(space->certainly_on_manifold(q.data())) & 1u) {
        ++certified;
        EXPECT_TRUE(space->constraint_violation(ef.data()).empty()) << "problem " << index << " endpoint " << l;
      }
      ++total;
    }
    double_checks += plan(p).stats.endpoint_double_checks;
  }
  std::printf("certified %d of %d endpoints, planner double checks %ld\n", certified, total, double_checks);
  EXPECT_GE(certified, total - 3);
  EXPECT_EQ(double_checks, total - certified);
}

// The direct edge start -> goal (PlannerSettings::direct_edge) before the first sample: on the plane
// sample's problems without cubes it solves the problem in one edge (one iteration, one node added);
// where it fails, nothing else changes (make_edge draws no random numbers): the same iterations,
// nodes and path as without it. Both paths pass the independent checks.
TEST(RobotProblems, DirectEdgeFirst) {
  int direct = 0, same = 0, total = 0;
  for (int index : {0, 1, 2, 4, 5, 6, 9, 30, 46, 52}) {
    planning::PlanResult r[2];
    for (int k = 0; k < 2; ++k) {
      const std::string text = R"({"import": {"format": "mcvamp-plane", "problems": ")" + kMcvamp +
                               R"(plane_problems_sample.json", "index": )" + std::to_string(index) + R"(}})";
      const Problem p =
          load_problem_string(text, "import.json", kExamples, {"time_limit=30", "direct_edge=" + std::string(k == 0 ? "false" : "true")});
      r[k] = plan(p);
      expect_valid(p, r[k]);
      EXPECT_EQ(r[k].stats.direct_edges, k);
    }
    ++total;
    if (r[1].iterations == 1 && r[1].nodes == 3) {
      ++direct;
    } else {
      EXPECT_EQ(r[1].iterations, r[0].iterations) << "problem " << index;
      EXPECT_EQ(r[1].nodes, r[0].nodes) << "problem " << index;
      EXPECT_EQ(r[1].path, r[0].path) << "problem " << index;
      ++same;
    }
    if (index < 10) EXPECT_EQ(r[1].nodes, 3u) << "problem " << index << " (no cubes)";
  }
  std::printf("direct edge solved %d of %d, the other %d unchanged\n", direct, total, same);
}

// projection.reduce_rows (default true) steps a pose constraint on its binding rows only; the rows
// it leaves out are zero, so whole plans are the same as with all six rows: line problems with the
// orientation free and held, and maze problems (pen, height and roll/pitch held).
TEST(RobotProblems, ReducedRowsPlanTheSamePaths) {
  const std::string lines = std::string(VCMP_SOURCE_DIR) + "/examples/benchmarks/";
  std::vector<std::string> imports;
  for (const char* file : {"lines.json", "lines_held.json"})  // the lp and lpo suites
    for (int index : {3, 20, 41})
      imports.push_back(R"({"import": {"format": "mcvamp-line", "problems": ")" + lines + file + R"(", "index": )" + std::to_string(index) +
                        R"(, "keep_orientation": )" + (file[5] == '.' ? "false" : "true") + "}}");
  for (int index : {1, 17})
    imports.push_back(R"({"import": {"format": "mcvamp-maze", "problems": ")" + kMcvamp + R"(maze_pen_problems.json", "scene": ")" +
                      kMcvamp + R"(maze_scene.json", "index": )" + std::to_string(index) + "}}");
  long iterations = 0;
  for (const auto& text : imports) {
    for (int seed : {1, 2}) {
      SCOPED_TRACE(text + ", seed " + std::to_string(seed));
      planning::PlanResult r[2];
      for (int reduce = 0; reduce < 2; ++reduce) {
        const Problem p = load_problem_string(text, "import.json", kExamples,
                                              {"seed=" + std::to_string(seed), "time_limit=60", "max_iterations=200000",
                                               std::string("projection.reduce_rows=") + (reduce ? "true" : "false")});
        ASSERT_EQ(p.projection.reduce_rows, reduce == 1);
        r[reduce] = plan(p);
        ASSERT_TRUE(r[reduce].solved()) << r[reduce].reason;
        if (reduce) expect_valid(p, r[reduce]);
      }
      EXPECT_EQ(r[0].iterations, r[1].iterations);
      EXPECT_EQ(r[0].nodes, r[1].nodes);
      EXPECT_EQ(r[0].path, r[1].path);
      iterations += r[1].iterations;
    }
  }
  EXPECT_GT(iterations, 2 * static_cast<long>(imports.size()));  // searches, not only direct edges
  EXPECT_THROW(load_problem_string(imports[0], "import.json", kExamples, {"projection.reduce_rows=1"}), Error);
}
