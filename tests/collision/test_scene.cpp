// Scene files (our schema and the McVAMP-derived files), bad-input errors, and the `vcmp check` CLI.
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common.hpp"
#include "vcmp/io/scene.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace vcmp::testing {
namespace {

using json = nlohmann::json;

std::string error_of(const json& doc) {
  try {
    (void)environment_from_json(doc, "scene.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Scene, ExampleLoads) {
  const std::string f = std::string(VCMP_SOURCE_DIR) + "/examples/scenes/panda_table.json";
  const Environment env = load_scene_file(f);
  ASSERT_EQ(env.size(), 5u);
  EXPECT_GE(env.find("table"), 0);
  EXPECT_EQ(env.obstacles()[env.find("post")].kind, ShapeKind::Cylinder);
  EXPECT_EQ(env.obstacles()[env.find("bar")].kind, ShapeKind::Capsule);
  const auto atts = load_scene_attachments(f, *panda());
  ASSERT_EQ(atts.size(), 1u);
  EXPECT_EQ(atts[0].name, "pen");
  EXPECT_EQ(atts[0].spheres.size(), 9u);
  EXPECT_EQ(atts[0].touch_links.size(), 3u);
}

TEST(Scene, MazeSceneAndProblemsAreValid) {
  const std::string dir = shared_dir() + "/benchmarks/mcvamp/";
  const auto env = std::make_shared<const Environment>(load_scene_file(dir + "maze_scene.json"));
  EXPECT_EQ(env->size(), 26u);
  const auto atts = load_scene_attachments(dir + "maze_scene.json", *panda());
  ASSERT_EQ(atts.size(), 1u);
  EXPECT_EQ(atts[0].frame, "panda_grasptarget");
  EXPECT_EQ(atts[0].spheres.size(), 9u);
  const CollisionModel cm(panda(), env, atts);
  // The README states the pen is clear of every wall at all 200 start/goal configurations.
  std::ifstream in(dir + "maze_pen_problems.json");
  const json probs = json::parse(in);
  ASSERT_EQ(probs.size(), 100u);
  int invalid = 0;
  for (const auto& p : probs)
    for (const char* key : {"problem_start", "problem_end"}) {
      const auto q = p[key].get<std::vector<double>>();
      if (const auto r = cm.explain(q)) {
        ++invalid;
        ADD_FAILURE() << key << ": " << r->message;
      }
    }
  EXPECT_EQ(invalid, 0);
  // Leaning the shoulder forward dips the pen into the walls for many of them.
  int hits = 0;
  for (const auto& p : probs) {
    auto q = p["problem_start"].get<std::vector<double>>();
    q[1] += 0.15;  // shoulder forward: the hand dips
    hits += cm.explain(q).has_value();
  }
  EXPECT_GT(hits, 20);
}

// explain() with a reused scratch reports what a fresh call reports, configuration after
// configuration (valid ones in between), and refuses a scratch made for another robot.
TEST(Scene, ExplainWithReusedScratch) {
  const std::string f = shared_dir() + "/benchmarks/mcvamp/maze_scene.json";
  const auto m = panda();
  const CollisionModel cm(m, std::make_shared<const Environment>(load_scene_file(f)), load_scene_attachments(f, *m));
  ExplainScratch scratch(*m);
  std::mt19937 rng(21);
  int reports = 0;
  for (int t = 0; t < 300; ++t) {
    const auto q = random_configuration(*m, rng);
    const auto fresh = cm.explain(q), reused = cm.explain(q, scratch);
    ASSERT_EQ(fresh.has_value(), reused.has_value()) << "trial " << t;
    if (!fresh) continue;
    ++reports;
    EXPECT_EQ(fresh->message, reused->message) << "trial " << t;
    EXPECT_EQ(fresh->clearance, reused->clearance) << "trial " << t;
  }
  EXPECT_GT(reports, 20);
  EXPECT_LT(reports, 280);
  const Model iiwa = load_robot("iiwa14");
  ExplainScratch other(iiwa);
  EXPECT_THROW(cm.explain(random_configuration(*m, rng), other), Error);
}

TEST(Scene, SphereCageFromEmbeddedScenes) {
  const std::string f = shared_dir() + "/benchmarks/mcvamp/embedded_scenes.json";
  const auto env = std::make_shared<const Environment>(load_scene_file(f + "#panda_sphere_cage"));
  ASSERT_EQ(env->size(), 13u);
  EXPECT_EQ(env->obstacles()[0].kind, ShapeKind::Sphere);
  EXPECT_DOUBLE_EQ(env->obstacles()[0].radius, 0.15);
  std::ifstream in(f);
  const json doc = json::parse(in);
  const CollisionModel cm(panda(), env);
  for (const char* key : {"start", "goal"}) {
    const auto q = doc["scenes"]["panda_sphere_cage"][key].get<std::vector<double>>();
    EXPECT_FALSE(cm.explain(q)) << key << ": " << cm.explain(q)->message;
  }
  // The maze entry refers to maze_scene.json.
  EXPECT_EQ(load_scene_file(f + "#panda_maze_single_problem").size(), 26u);
  EXPECT_EQ(load_scene_file(f + "#iiwa_bimanual_shelf").size(), 4u);
  EXPECT_THROW(load_scene_file(f), Error);  // several scenes: one must be chosen
  try {
    load_scene_file(f + "#nope");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("panda_sphere_cage"), std::string::npos) << e.what();
  }
}

TEST(Scene, IiwaTextBoxes) {
  const Environment env = load_scene_file(shared_dir() + "/benchmarks/mcvamp/iiwa.txt");
  ASSERT_EQ(env.size(), 4u);
  EXPECT_DOUBLE_EQ(env.obstacles()[3].half_extents.x, 2.5);
}

TEST(Scene, BadInputNamesTheObstacleAndField) {
  const json base = json::parse(R"({"cuboids": [{"name": "wall", "center": [0, 0, 0], "half_extents": [0.1, 0.1, 0.1]}]})");
  EXPECT_EQ(error_of(base), "");
  struct Case {
    std::string patch, expect[2];
  };
  const std::vector<std::pair<json, std::vector<std::string>>> cases{
      {json::parse(R"({"spheres": [{"name": "ball", "center": [0, 0, 0], "radius": -0.1}]})"), {"spheres[0]", "ball", "radius"}},
      {json::parse(R"({"cuboids": [{"name": "wall", "center": [0, 0, 0], "half_extents": [0.1, 0, 0.1]}]})"),
       {"cuboids[0]", "wall", "half_extents[1]"}},
      {json::parse(R"({"cuboids": [{"name": "wall", "center": [0, 0, 0], "half_extents": [0.1, 0.1, 0.1],
                        "orientation_wxyz": [1, 0.1, 0, 0]}]})"),
       {"wall", "orientation_wxyz", "unit"}},
      {json::parse(R"({"cylinders": [{"name": "post", "center": [0, 0, 0], "radius": 0.1, "half_length": -1}]})"), {"post", "half_length"}},
      {json::parse(R"({"capsules": [{"name": "bar", "a": [0, 0, 0], "b": [1, 0], "radius": 0.1}]})"), {"capsules[0]", "b"}},
      {json::parse(R"({"cuboids": [{"name": "wall", "centre": [0, 0, 0], "half_extents": [0.1, 0.1, 0.1]}]})"), {"cuboids[0]", "centre"}},
      {json::parse(R"({"obstacles": []})"), {"obstacles"}},
      {json::parse(R"({"spheres": [{"name": "a", "center": [0, 0, 0], "radius": 1}, {"name": "a", "center": [1, 0, 0], "radius": 1}]})"),
       {"spheres[1]", "'a'"}},
      {json::parse(R"({"cylinders": [{"name": "post", "center": [0, 0, 0], "axis": [0, 0, 0], "radius": 0.1, "half_length": 1}]})"),
       {"post", "axis"}},
  };
  for (const auto& [doc, words] : cases) {
    const std::string e = error_of(doc);
    ASSERT_FALSE(e.empty()) << doc.dump();
    EXPECT_NE(e.find("scene.json"), std::string::npos) << e;
    for (const auto& w : words) EXPECT_NE(e.find(w), std::string::npos) << "'" << w << "' not in: " << e;
  }
  // NaN (possible in a document built in code) and infinity.
  json nan_doc = base;
  nan_doc["cuboids"][0]["center"][2] = std::nan("");
  EXPECT_NE(error_of(nan_doc).find("center[2]"), std::string::npos) << error_of(nan_doc);
  json inf_doc = base;
  inf_doc["cuboids"][0]["half_extents"][0] = std::numeric_limits<double>::infinity();
  EXPECT_NE(error_of(inf_doc).find("half_extents[0]"), std::string::npos) << error_of(inf_doc);
  // Builder API errors name the obstacle too.
  Environment env;
  try {
    env.add_sphere("orb", {0, 0, std::nan("")}, 0.1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("orb"), std::string::npos) << e.what();
  }
}

TEST(Scene, AttachmentErrors) {
  const auto doc =
      json::parse(R"({"attachments": [{"name": "tool", "frame": "panda_nose", "spheres": [{"center": [0, 0, 0], "radius": 0.01}]}]})");
  try {
    (void)attachments_from_json(doc, *panda(), "scene.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("attachments[0]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("panda_nose"), std::string::npos) << e.what();
  }
  auto bad_radius =
      json::parse(R"({"attachments": [{"name": "tool", "frame": "panda_hand", "spheres": [{"center": [0, 0, 0], "radius": 0}]}]})");
  EXPECT_THROW((void)attachments_from_json(bad_radius, *panda(), "scene.json"), Error);
  auto bad_touch = json::parse(
      R"({"attachments": [{"name": "tool", "frame": "panda_hand", "spheres": [{"center": [0, 0, 0], "radius": 0.1}], "touch_links": ["x"]}]})");
  EXPECT_THROW((void)attachments_from_json(bad_touch, *panda(), "scene.json"), Error);
}

// ---- CLI ----------------------------------------------------------------------------------

struct CliRun {
  int status;
  std::string out;
};

CliRun run(const std::string& args) {
  const std::string cmd = std::string(VCMP_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
}

TEST(CheckCli, ValidInvalidAndBadInput) {
  const std::string robot = "--robot " + panda_urdf() + " --srdf " + panda_srdf();
  const std::string scene = " --scene " + std::string(VCMP_SOURCE_DIR) + "/examples/scenes/panda_table.json";
  CliRun r = run("check " + robot + scene + " --q 0,-0.5,0,-2.0,0,1.6,0.785");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(json::parse(r.out)["valid"], true) << r.out;
  // Arm stretched down into the table.
  r = run("check " + robot + scene + " --q 0,1.4,0,-0.4,0,1.6,0.785");
  EXPECT_EQ(r.status, 1) << r.out;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["valid"], false);
  EXPECT_EQ(j["violation"]["kind"], "environment") << r.out;
  EXPECT_EQ(j["violation"]["obstacle"], "table") << r.out;
  // Joint limit, as text.
  r = run("check " + robot + scene + " --text --q 3.5,-0.5,0,-2.0,0,1.6,0.785");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("panda_joint1"), std::string::npos) << r.out;
  // Self-collision (built-in Panda, elbow folded): the reported pair overlaps by the reported
  // amount in a double-precision FK of our own.
  const std::vector<double> folded{0, 0, 0, -0.5, 0, 0.2, 0};
  r = run("check --robot panda --q 0,0,0,-0.5,0,0.2,0");
  EXPECT_EQ(r.status, 1) << r.out;
  const json v = json::parse(r.out)["violation"];
  ASSERT_EQ(v["kind"], "self_collision") << r.out;
  const Model m = load_robot("panda");
  const auto& la = m.collision_links[m.collision_link_index(v["link"])];
  const auto& lb = m.collision_links[m.collision_link_index(v["other_link"])];
  const Sphere& sa = m.spheres[la.sphere_begin + v["sphere"].get<int>()];
  const Sphere& sb = m.spheres[lb.sphere_begin + v["other_sphere"].get<int>()];
  KinematicsData<double> kd(m);
  forward_kinematics(m, folded.data(), kd);
  const Vec3d ca = apply(kd.body_pose[sa.body], sa.centre), cb = apply(kd.body_pose[sb.body], sb.centre);
  const double overlap = sa.radius + sb.radius - std::sqrt(dot(ca - cb, ca - cb));
  EXPECT_GT(overlap, 0);
  EXPECT_NEAR(overlap, v["overlap"].get<double>(), 1e-5) << r.out;
  // Bad input: wrong length, unknown scene file, malformed number.
  EXPECT_EQ(run("check " + robot + scene + " --q 0,0,0").status, 2);
  EXPECT_EQ(run("check " + robot + " --scene /nonexistent.json --q 0,0,0,0,0,0,0").status, 2);
  r = run("check " + robot + scene + " --q 0,0,x,0,0,0,0");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--q[2]"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace vcmp::testing
