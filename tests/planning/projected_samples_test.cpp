// PlannerSettings::projected_samples: uniform samples drawn a batch of lanes at a time, projected
// together, the converged ones collision-checked, and the valid ones extended to as on-manifold
// targets. Paths pass the independent checkers (abstract space, Panda line and maze problems, the
// bimanual iiwa and Digit whole-body tasks); the samples' collision check matters (without it an
// invalid target becomes a tree node: both the "dust" test and lp problem 35 give invalid paths);
// the setting is read from problem files and `--set`, and bad values are errors naming it.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "unit_sphere.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/planning/planner.hpp"
#include "vcmp/whole_body/quasi_static.hpp"
#include "vcmp/whole_body/suites.hpp"

using namespace vcmp;
using namespace vcmp::planning;

namespace {

const std::string kSource = std::string(VCMP_SOURCE_DIR) + "/";
const std::string kMcvamp = std::string(VCMP_SHARED_DIR) + "/benchmarks/mcvamp/";

// "Dust": a point is invalid when a hash of its float coordinates falls below a threshold, so about
// kDust of all points are invalid, scattered everywhere at random, and only a check of that very
// point finds out. Every point the planner puts into a path must therefore have been checked.
constexpr std::uint32_t kDust = 150;  // per mille
bool dust_free(const float* q) {
  std::uint32_t h = 2166136261u;
  for (int j = 0; j < 3; ++j) {
    std::uint32_t b = 0;
    std::memcpy(&b, q + j, sizeof b);
    h = (h ^ b) * 16777619u;
    h ^= h >> 15;
  }
  h *= 2246822519u;
  h ^= h >> 13;
  return h % 1000u >= kDust;
}

// The unit sphere in R^3 (as in abstract_space_test.cpp: an equatorial wall |z| < 0.1 open where
// x > 0.8), plus the dust.
template <class V>
std::unique_ptr<Space<V>> dusty_sphere() {
  auto batch = [](const V* q) {
    constexpr int W = simd::width<V>;
    alignas(64) float c[3][W];
    for (int j = 0; j < 3; ++j) simd::store(c[j], q[j]);
    alignas(64) float free[W];
    for (int l = 0; l < W; ++l) {
      const float p[3] = {c[0][l], c[1][l], c[2][l]};
      free[l] = dust_free(p) ? 1.0f : 0.0f;
    }
    return (simd::load<V>(free) > V(0.5f)) && !((simd::abs(q[2]) < V(0.1f)) && (q[0] < V(0.8f)));
  };
  auto point = [](const double* q) {
    const float p[3] = {static_cast<float>(q[0]), static_cast<float>(q[1]), static_cast<float>(q[2])};
    return dust_free(p) && !(std::abs(q[2]) < 0.1 && q[0] < 0.8);
  };
  auto s = std::make_unique<FunctionSpace<V>>(std::vector<double>{-2, -2, -2}, std::vector<double>{2, 2, 2}, batch, point);
  test::constrain_to_unit_sphere(*s);
  return s;
}

template <class V>
class ProjectedSamples : public ::testing::Test {};
using LaneTypes = ::testing::Types<float, simd::Default>;
TYPED_TEST_SUITE(ProjectedSamples, LaneTypes);

Problem load(const std::string& text, const std::vector<std::string>& sets) {
  return load_problem_string(text, "import.json", kSource, sets);
}
std::string line_problem(int index) {
  return R"({"import": {"format": "mcvamp-line", "problems": ")" + kSource + R"(examples/benchmarks/lines.json", "index": )" +
         std::to_string(index) + R"(, "keep_orientation": false}})";
}
std::string maze_problem(int index) {
  return R"({"import": {"format": "mcvamp-maze", "problems": ")" + kMcvamp + R"(maze_pen_problems.json", "scene": ")" + kMcvamp +
         R"(maze_scene.json", "index": )" + std::to_string(index) + "}}";
}

PlanResult plan(const Problem& p) {
  Planner<simd::Default> planner(p.space(), p.settings);
  return planner.plan(p.start, p.goal);
}

// The independent path checker (double precision: bounds, constraints, collisions at every waypoint,
// gaps, endpoints) on both paths; for whole-body problems also the quasi-static check.
void expect_valid(const Problem& p, const PlanResult& r) {
  ASSERT_TRUE(r.solved()) << r.reason;
  auto space = p.space<float>();
  for (const auto* path : {&r.path, &r.simplified}) {
    const PathCheck c = check_path(*space, *path, p.settings.resolution, true, &p.start, &p.goal);
    EXPECT_TRUE(c.ok) << c.message;
    if (whole_body::is_whole_body(p)) {
      const auto q = whole_body::quasi_static_check(p, *path, p.settings.resolution);
      EXPECT_TRUE(q.ok(p.projection.check_tolerance)) << q.text(p.projection.check_tolerance);
    }
  }
}

std::string error_of(const std::string& text, const std::vector<std::string>& sets) {
  try {
    load(text, sets);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// Every path point must have been checked: with about 15% of all points invalid at random, a target
// whose validity was not checked lands in a path now and then (the edge to it checks the points
// before it, not the target). Measured with the check removed: 85 (float) and 21 (16 lanes) of these
// 200 seeds gave an invalid path, and every converged sample counted as on the manifold.
TYPED_TEST(ProjectedSamples, DustySpherePathsValid) {
  using V = TypeParam;
  long converged = 0, on_manifold = 0, batches = 0;
  int invalid = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    PlannerSettings s;
    s.range = 0.6;
    s.resolution = 0.05;
    s.direct_edge = false;
    s.simplify = false;
    s.projected_samples = true;
    s.seed = seed;
    Planner<V> p(dusty_sphere<V>(), s);
    const std::vector<double> a{0, 0, 1}, b{0, 0, -1};
    const PlanResult r = p.plan(a, b);
    ASSERT_TRUE(r.solved()) << "seed " << seed << ": " << r.reason;
    auto check = dusty_sphere<V>();
    const PathCheck c = check_path(*check, r.path, s.resolution, true, &a, &b);
    EXPECT_TRUE(c.ok) << "seed " << seed << ": " << c.message;
    invalid += !c.ok;
    converged += r.stats.samples_converged;
    on_manifold += r.stats.samples_valid;
    batches += r.stats.sample_batches;
  }
  std::printf("%d lanes: %ld sample batches, %ld samples converged, %ld of them valid; %d invalid paths\n", simd::width<V>, batches,
              converged, on_manifold, invalid);
  EXPECT_GT(batches, 0);
  EXPECT_GT(on_manifold, 0);
  EXPECT_LT(on_manifold, converged);  // the dust (and the wall) reject some converged samples
}

// Off (the default), no sample batch is drawn; on, the same seed gives the same plan.
TEST(ProjectedSamplesRobots, OffByDefaultAndDeterministic) {
  const std::string text = line_problem(7);
  const Problem off = load(text, {"time_limit=60"});
  EXPECT_FALSE(off.settings.projected_samples);
  EXPECT_EQ(plan(off).stats.sample_batches, 0);
  const Problem on = load(text, {"time_limit=60", "projected_samples=true", "seed=3"});
  ASSERT_TRUE(on.settings.projected_samples);
  const PlanResult r1 = plan(on), r2 = plan(on);
  ASSERT_TRUE(r1.solved()) << r1.reason;
  EXPECT_EQ(r1.iterations, r2.iterations);
  EXPECT_EQ(r1.path, r2.path);
}

// Panda line problems (lp) and maze problems with the pen: both paths pass the independent checker.
// lp problem 35 with seed 2035 (the bench's `--seed 2000`) at 16 lanes gave a path through cuboid_54
// when the converged samples were not collision-checked.
TEST(ProjectedSamplesRobots, PandaLineAndMazePathsValid) {
  long on_manifold = 0;
  auto run = [&](const std::string& what, const std::string& problem, std::uint64_t seed) {
    SCOPED_TRACE(what + ", seed " + std::to_string(seed));
    const Problem p = load(problem, {"seed=" + std::to_string(seed), "time_limit=60", "max_iterations=200000", "projected_samples=true"});
    const PlanResult r = plan(p);
    expect_valid(p, r);
    on_manifold += r.stats.samples_valid;
  };
  for (int index : {35, 3, 20, 41})
    for (std::uint64_t seed : {2000 + static_cast<std::uint64_t>(index), std::uint64_t{1}, std::uint64_t{2}})
      run("lp problem " + std::to_string(index), line_problem(index), seed);
  for (int index : {1, 17, 58})
    for (std::uint64_t seed : {1, 2}) run("maze problem " + std::to_string(index), maze_problem(index), seed);
  EXPECT_GT(on_manifold, 0);
}

// The whole-body suites: the humanoid suite turns the setting (and two sample steps) on, the bimanual one does not; every
// task of both plans with it on, and both paths pass the path checker and the quasi-static check.
TEST(ProjectedSamplesRobots, WholeBodyTasksValid) {
  for (const char* suite : {"humanoid", "bimanual"}) {
    const auto tasks = whole_body::suite_tasks(suite);
    const bool humanoid = std::string(suite) == "humanoid";
    for (const auto& t : tasks) {
      const std::vector<std::string> want =
          humanoid ? std::vector<std::string>{"projected_samples=true", "sample_steps=2"} : std::vector<std::string>{};
      EXPECT_EQ(t.settings, want) << t.name;
      for (std::uint64_t seed : {1, 2, 3}) {
        SCOPED_TRACE(t.name + ", seed " + std::to_string(seed));
        std::vector<std::string> sets = t.settings;
        sets.insert(sets.end(), {"seed=" + std::to_string(seed), "projected_samples=true"});
        const Problem p = load_problem(t.file, sets);
        ASSERT_TRUE(whole_body::is_whole_body(p));
        const PlanResult r = plan(p);
        expect_valid(p, r);
        EXPECT_GT(r.stats.sample_batches, 0);
      }
    }
  }
}

TEST(ProjectedSamplesRobots, BadValuesNameTheSetting) {
  const std::string text = line_problem(3);
  EXPECT_NE(error_of(text, {"projected_samples=1"}).find("projected_samples"), std::string::npos);
  EXPECT_NE(error_of(text, {"projected_samples=yes"}).find("projected_samples"), std::string::npos);
  const std::string in_file = R"({"import": {"format": "mcvamp-line", "problems": ")" + kSource +
                              R"(examples/benchmarks/lines.json", "index": 3}, "planner": {"projected_samples": "true"}})";
  const std::string e = error_of(in_file, {});
  EXPECT_NE(e.find("projected_samples"), std::string::npos) << e;
  EXPECT_NE(e.find("true or false"), std::string::npos) << e;
  const std::string both = error_of(text, {"projected_samples=true", "dynamic_domain=true"});
  EXPECT_NE(both.find("projected_samples"), std::string::npos) << both;
  EXPECT_NE(both.find("dynamic_domain"), std::string::npos) << both;
  EXPECT_EQ(error_of(text, {"projected_samples=false", "dynamic_domain=true"}), "");
}
