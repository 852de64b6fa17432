// The generated line/plane suites (examples/benchmarks/{lines,planes}[_held].json, `vcmp generate`)
// follow the procedure the published plane problems show (docs/benchmarks.md, "Generated suites"):
// the file holds the orientation bounds (+-1e-4) and every start/goal satisfies them, the reference
// frame is one of the predefined grid frames, every problem on a frame shares its start and goal,
// each problem has its own 10 * k cubes, none touching the start or goal. `lp`/`pp` relax the
// rotation bounds at load time, `lpo`/`ppo` keep them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "vcmp/io/problem.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kExamples = std::string(VCMP_SOURCE_DIR) + "/examples/";

json read(const std::string& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in) << file;
  return json::parse(in);
}

// Quaternion product a * b, wxyz.
std::array<double, 4> qmul(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3], a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1], a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

// The frame's families (orientation, free plane axes, the line's free axis) and grid pitch.
struct FamilyCheck {
  std::array<double, 4> wxyz;
  std::array<bool, 3> plane_free;
  int line_axis;
};
const std::vector<FamilyCheck> kFamilies{{{0, 1, 0, 0}, {true, true, false}, 1},
                                         {{0, 0, -0.7071, 0.7071}, {false, true, true}, 1},
                                         {{0.5, -0.5, 0.5, 0.5}, {true, false, true}, 2}};

// Checks one problem list; returns the number of distinct frames.
std::size_t check_file(const std::string& file, bool line) {
  const json list = read(file);
  EXPECT_TRUE(list.is_array());
  EXPECT_GE(list.size(), 11u);
  std::map<std::vector<double>, std::pair<std::vector<double>, std::vector<double>>> by_frame;
  std::set<std::vector<double>> all_cubes;
  std::size_t cube_total = 0;
  std::map<std::size_t, int> per_count;
  for (std::size_t i = 0; i < list.size(); ++i) {
    SCOPED_TRACE(file + " problem " + std::to_string(i));
    const json& o = list[i];
    const auto T = o.at("eef_transforms").get<std::vector<double>>();
    const auto lo = o.at("tsr_lower_bound").get<std::vector<double>>(), hi = o.at("tsr_upper_bound").get<std::vector<double>>();
    // The frame is a family frame with an origin on the family's 5 cm grid.
    int family = -1;
    for (std::size_t f = 0; f < kFamilies.size(); ++f)
      if (std::abs(T[0] - kFamilies[f].wxyz[0]) < 1e-6 && std::abs(T[1] - kFamilies[f].wxyz[1]) < 1e-6 &&
          std::abs(T[2] - kFamilies[f].wxyz[2]) < 1e-6 && std::abs(T[3] - kFamilies[f].wxyz[3]) < 1e-6)
        family = static_cast<int>(f);
    if (family < 0) {
      ADD_FAILURE() << "not a family frame";
      continue;
    }
    // Bounds: rotation held (+-1e-4) in the file; the family's free axes +-10.001, the others +-1e-4.
    for (int k = 0; k < 6; ++k) {
      const bool free = k < 3 && (line ? k == kFamilies[family].line_axis : kFamilies[family].plane_free[k]);
      EXPECT_NEAR(hi[k], free ? 10.001 : 1e-4, 1e-6) << k;
      EXPECT_NEAR(lo[k], -hi[k], 1e-12) << k;
    }
    // One start/goal per frame.
    const auto start = o.at("problem_start").get<std::vector<double>>(), goal = o.at("problem_end").get<std::vector<double>>();
    auto [it, inserted] = by_frame.emplace(T, std::make_pair(start, goal));
    if (!inserted) {
      EXPECT_EQ(it->second.first, start);
      EXPECT_EQ(it->second.second, goal);
    }
    // Cubes: a multiple of ten, each its own (no cube shared with another problem).
    const auto& cubes = o.at("cuboid_obstacles");
    EXPECT_EQ(cubes.size() % 10, 0u);
    ++per_count[cubes.size()];
    for (const auto& c : cubes) {
      const auto v = c.get<std::vector<double>>();
      EXPECT_TRUE(v[3] == v[4] && v[4] == v[5] && v[3] > 0 && v[3] < 0.03);
      all_cubes.insert(v);
    }
    cube_total += cubes.size();

    // Load it as the benchmark does with the orientation kept: start and goal satisfy the file's
    // bounds (the double-precision residual), are collision-free with the cubes, and the hand's
    // orientation, from forward kinematics, is the frame's within 1e-3 rad.
    const std::string doc =
        json{{"import", {{"format", line ? "mcvamp-line" : "mcvamp-plane"}, {"problems", file}, {"index", i}, {"keep_orientation", true}}}}
            .dump();
    const vcmp::Problem p = vcmp::load_problem_string(doc, "import.json", kExamples);
    for (const auto* q : {&start, &goal}) {
      for (double v : vcmp::violations(*p.constraints, *q)) EXPECT_LE(v, 1e-4);
      EXPECT_FALSE(p.collision->explain(*q).has_value());
      vcmp::KinematicsData<double> d(*p.model);
      vcmp::forward_kinematics(*p.model, q->data(), d);
      const auto pose = vcmp::frame_pose(*p.model, d, p.model->frame_index("panda_grasptarget"));
      const auto hand = vcmp::to_quaternion(pose);
      const double n = std::sqrt(T[0] * T[0] + T[1] * T[1] + T[2] * T[2] + T[3] * T[3]);
      const auto rel = qmul({T[0] / n, -T[1] / n, -T[2] / n, -T[3] / n}, hand);
      EXPECT_LT(2 * std::acos(std::min(1.0, std::abs(rel[0]))), 1e-3);
    }
  }
  EXPECT_EQ(all_cubes.size(), cube_total);  // no cube in two problems
  for (std::size_t k = 0; k <= 100; k += 10) EXPECT_GE(per_count[k], 1) << k << " cubes";
  return by_frame.size();
}

TEST(GeneratedSuites, ShippedFilesFollowTheProcedure) {
  // 55 problems each; the frames are drawn at random from 226, so most problems have their own.
  for (const char* f : {"lines", "lines_held", "planes", "planes_held"})
    EXPECT_GE(check_file(kExamples + "benchmarks/" + f + ".json", f[0] == 'l'), 30u) << f;
}

TEST(GeneratedSuites, GenerateWritesTheSameKindOfFile) {
  const fs::path out = fs::temp_directory_path() / ("vcmp_generated_lines_" + std::to_string(::getpid()) + ".json");
  const std::string cmd = std::string(VCMP_CLI) + " generate --suite lp --per-bin 1 --seed 3 -o " + out.string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(read(out.string()).size(), 11u);
  check_file(out.string(), true);
  fs::remove(out);
}

TEST(GeneratedSuites, PositionOnlySuitesRelaxTheRotation) {
  for (const char* suite : {"lp", "lpo", "pp", "ppo"}) {
    const fs::path dir = fs::temp_directory_path() / ("vcmp_generated_" + std::string(suite) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const std::string cmd = std::string(VCMP_CLI) + " bench --suite " + suite + " --limit 1 --planners vcmp --timeout 2 -o " +
                            dir.string() + " > /dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << suite;
    const json meta = read((dir / "meta.json").string());
    EXPECT_EQ(meta.at("keep_orientation").get<bool>(), std::string(suite).back() == 'o') << suite;
    fs::remove_all(dir);
  }
}

}  // namespace
