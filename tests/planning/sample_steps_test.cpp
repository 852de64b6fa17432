// PlannerSettings::sample_steps: after the first extend step toward a sample, the tree keeps stepping
// toward it from the node just added while each step gets closer (at most sample_steps steps), and
// connect starts from the last node. Checked against geometry computed here (an obstacle-free box:
// the first sample, re-drawn from the seed, fixes where the tree stops, hence the path's length), on
// the constrained unit sphere with a wall and on cluttered Panda line problems by the independent path
// checker; the setting is read from problem files and `--set`, and a bad value is an error naming it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "unit_sphere.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/planning/planner.hpp"

using namespace vcmp;
using namespace vcmp::planning;

namespace {

const std::string kSource = std::string(VCMP_SOURCE_DIR) + "/";

template <class V>
std::unique_ptr<Space<V>> free_box() {
  auto batch = [](const V* q) {
    (void)q;
    return simd::mask_true<V>();
  };
  auto point = [](const double* q) {
    (void)q;
    return true;
  };
  return std::make_unique<FunctionSpace<V>>(std::vector<double>{0, 0}, std::vector<double>{10, 10}, batch, point);
}

template <class V>
class SampleSteps : public ::testing::Test {};
using LaneTypes = ::testing::Types<float, simd::Default>;
TYPED_TEST_SUITE(SampleSteps, LaneTypes);

}  // namespace

// In a free box without the direct edge, the first iteration extends the start tree toward the first
// uniform sample x by steps of `range` (the last one ends at x), at most sample_steps of them, and
// the goal tree connects straight to the last node: the path is start -> stop -> goal along two
// straight lines, stop = start + min(sample_steps * range, |x - start|) (x - start) / |x - start|.
TYPED_TEST(SampleSteps, TreeStopsWhereTheGeometrySays) {
  const std::vector<double> start{0.5, 0.5}, goal{9.5, 9.5};
  const double range = 0.5;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    // The planner's first draw: one uniform per coordinate within the bounds [0, 10].
    Rng rng(seed);
    double x[2];
    for (double& v : x) v = static_cast<float>(rng.uniform(0.0, 10.0));
    const double d = std::hypot(x[0] - start[0], x[1] - start[1]);
    for (int steps : {1, 2, 3, 5}) {
      PlannerSettings s;
      s.range = range;
      s.resolution = 0.05;
      s.direct_edge = false;
      s.simplify = false;
      s.seed = seed;
      s.sample_steps = steps;
      Planner<TypeParam> planner(free_box<TypeParam>(), s);
      const PlanResult r = planner.plan(start, goal);
      ASSERT_TRUE(r.solved()) << r.reason;
      EXPECT_EQ(r.iterations, 1) << "seed " << seed << " steps " << steps;
      const double reach = std::min(steps * range, d);
      const double stop[2] = {start[0] + (x[0] - start[0]) * reach / d, start[1] + (x[1] - start[1]) * reach / d};
      const double expected = reach + std::hypot(goal[0] - stop[0], goal[1] - stop[1]);
      EXPECT_NEAR(r.cost, expected, 1e-4) << "seed " << seed << " steps " << steps << " |x - start| " << d;
      if (steps == 1) EXPECT_EQ(r.stats.sample_extra_steps, 0);
      if (d > steps * range + 1e-3) EXPECT_EQ(r.stats.sample_extra_steps, steps - 1) << "seed " << seed;
    }
  }
}

TYPED_TEST(SampleSteps, SpherePathsValid) {
  int extra = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    PlannerSettings s;
    s.range = 0.3;
    s.resolution = 0.05;
    s.seed = seed;
    s.sample_steps = 2;
    Planner<TypeParam> planner(test::walled_unit_sphere<TypeParam>(), s);
    const std::vector<double> a{0, 0.6, 0.8}, b{0, 0.6, -0.8};
    const PlanResult r = planner.plan(a, b);
    ASSERT_TRUE(r.solved()) << r.reason;
    extra += r.stats.sample_extra_steps > 0;
    auto check = test::walled_unit_sphere<TypeParam>();
    for (const auto* path : {&r.path, &r.simplified}) {
      const PathCheck c = check_path(*check, *path, s.resolution, true, &a, &b);
      EXPECT_TRUE(c.ok) << "seed " << seed << ": " << c.message;
    }
  }
  EXPECT_GT(extra, 0);
}

// Cluttered lp problems (they need tens to hundreds of iterations): every path passes the checker.
TEST(SampleStepsPanda, LinePathsValid) {
  long extra = 0;
  for (int index : {11, 21, 29, 36}) {
    for (std::uint64_t seed : {1, 2}) {
      const std::string text = R"({"import": {"format": "mcvamp-line", "problems": ")" + kSource +
                               R"(examples/benchmarks/lines.json", "index": )" + std::to_string(index) + R"(, "keep_orientation": false}})";
      const Problem p = load_problem_string(text, "import.json", kSource, {"sample_steps=2", "seed=" + std::to_string(seed)});
      ASSERT_EQ(p.settings.sample_steps, 2);
      Planner<simd::Default> planner(p.space(), p.settings);
      const PlanResult r = planner.plan(p.start, p.goal);
      ASSERT_TRUE(r.solved()) << "problem " << index << ": " << r.reason;
      extra += r.stats.sample_extra_steps;
      auto space = p.space<float>();
      for (const auto* path : {&r.path, &r.simplified}) {
        const PathCheck c = check_path(*space, *path, p.settings.resolution, true, &p.start, &p.goal);
        EXPECT_TRUE(c.ok) << "problem " << index << " seed " << seed << ": " << c.message;
      }
    }
  }
  EXPECT_GT(extra, 0);
}

TEST(SampleStepsSettings, BadValuesNameTheSetting) {
  PlannerSettings s;
  s.sample_steps = 0;
  try {
    s.check();
    FAIL() << "sample_steps = 0 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'sample_steps'"), std::string::npos) << e.what();
  }
  const std::string text = R"({"import": {"format": "mcvamp-line", "problems": ")" + kSource +
                           R"(examples/benchmarks/lines.json", "index": 3}, "planner": {"sample_steps": 3}})";
  EXPECT_EQ(load_problem_string(text, "import.json", kSource).settings.sample_steps, 3);
  std::string msg;
  try {
    load_problem_string(text, "import.json", kSource, {"sample_steps=0"});
  } catch (const Error& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("sample_steps"), std::string::npos) << msg;
}
