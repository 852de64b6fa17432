// Numbers at the edges of the representable: a JSON number that overflows a double, scene geometry
// beyond the float range the checker stores it in, and a time limit past int64 nanoseconds. Each is
// either a vcmp::Error naming the file or field, or (the time limit) planned as "no limit".
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "vcmp/io/problem.hpp"
#include "vcmp/io/scene.hpp"

namespace vcmp {
namespace {

using nlohmann::json;

const std::string kDemo = std::string(VCMP_SOURCE_DIR) + "/examples/panda_plane_demo.json";

std::string demo_text() {
  std::ifstream in(kDemo);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(BadNumbers, OverflowingJsonNumberNamesTheSource) {
  json j = json::parse(demo_text());
  std::string text = j.dump();
  const std::string key = "\"range\":";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.insert(at + key.size(), "1e400,\"x\":");  // "range":1e400,"x":<old value>: the overflow is read first
  const std::string e = error_of([&] { load_problem_string(text, "overflow.json", VCMP_SOURCE_DIR "/examples", {}); });
  EXPECT_NE(e.find("overflow.json"), std::string::npos) << e;
  EXPECT_NE(e.find("1e400"), std::string::npos) << e;
}

TEST(BadNumbers, OverflowingSettingNamesTheKey) {
  Problem p = load_problem(kDemo);
  const std::string e = error_of([&] { apply_setting(p, "range=1e400"); });
  EXPECT_NE(e.find("--set range"), std::string::npos) << e;
}

TEST(BadNumbers, GeometryBeyondFloatRangeIsRejected) {
  const json centre = {{"cuboids", {{{"name", "far"}, {"center", {0, 0, 1e39}}, {"half_extents", {1, 1, 1}}}}}};
  std::string e = error_of([&] { environment_from_json(centre, "scene.json"); });
  EXPECT_NE(e.find("'far'"), std::string::npos) << e;
  EXPECT_NE(e.find("center[2]"), std::string::npos) << e;
  EXPECT_NE(e.find("float range"), std::string::npos) << e;
  const json radius = {{"spheres", {{{"name", "huge"}, {"center", {0, 0, 1}}, {"radius", 1e308}}}}};
  e = error_of([&] { environment_from_json(radius, "scene.json"); });
  EXPECT_NE(e.find("'huge'"), std::string::npos) << e;
  EXPECT_NE(e.find("radius"), std::string::npos) << e;
  // Large but float-representable values still load.
  const json big = {{"cuboids", {{{"name", "big"}, {"center", {0, 0, 1e30}}, {"half_extents", {1, 1, 1}}}}}};
  EXPECT_EQ(environment_from_json(big, "scene.json").size(), 1u);
}

TEST(BadNumbers, HugeTimeLimitMeansNoLimit) {
  for (const char* limit : {"time_limit=1e12", "time_limit=1e300"}) {
    Problem p = load_problem(kDemo, {limit});
    planning::Planner<simd::Default> planner(p.space<>(), p.settings);
    const auto r = planner.plan(p.start, p.goal);
    EXPECT_TRUE(r.solved()) << limit << ": " << r.reason;
  }
}

}  // namespace
}  // namespace vcmp
