// Planning in abstract spaces (no robot): R^2 / R^3 with obstacles, and the unit sphere in R^3.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "unit_sphere.hpp"
#include "vcmp/planning/planner.hpp"
#include "vcmp/robot/model.hpp"

using namespace vcmp;
using namespace vcmp::planning;

namespace {

// Wall x in [0.45, 0.55], y < 0.8 in the unit square.
template <class V>
std::unique_ptr<Space<V>> wall_space() {
  auto batch = [](const V* q) { return !((q[0] >= V(0.45f)) && (q[0] <= V(0.55f)) && (q[1] < V(0.8f))); };
  auto point = [](const double* q) { return !(q[0] >= 0.45 && q[0] <= 0.55 && q[1] < 0.8); };
  return std::make_unique<FunctionSpace<V>>(std::vector<double>{0, 0}, std::vector<double>{1, 1}, batch, point);
}

struct Ball {
  double c[3], r;
};
const std::vector<Ball> kBalls = {{{0.5, 0.5, 0.5}, 0.3}, {{0.2, 0.7, 0.3}, 0.15}, {{0.8, 0.3, 0.7}, 0.15}, {{0.3, 0.3, 0.8}, 0.12}};

template <class V>
std::unique_ptr<Space<V>> balls_space() {
  auto batch = [](const V* q) {
    simd::Mask<V> ok = simd::mask_true<V>();
    for (const auto& b : kBalls) {
      const V dx = q[0] - V(float(b.c[0])), dy = q[1] - V(float(b.c[1])), dz = q[2] - V(float(b.c[2]));
      ok = ok && (dx * dx + dy * dy + dz * dz > V(float(b.r * b.r)));
    }
    return ok;
  };
  auto point = [](const double* q) {
    for (const auto& b : kBalls)
      if (std::pow(q[0] - b.c[0], 2) + std::pow(q[1] - b.c[1], 2) + std::pow(q[2] - b.c[2], 2) <= b.r * b.r) return false;
    return true;
  };
  return std::make_unique<FunctionSpace<V>>(std::vector<double>{0, 0, 0}, std::vector<double>{1, 1, 1}, batch, point);
}

// Independent checks of an unconstrained path: every segment sampled finely against the point function
// (obstacles shrunk by half the resolution: a straight gap checked at both ends can clip a convex
// obstacle by at most that much).
template <class F>
void expect_segments_free(const std::vector<std::vector<double>>& path, F point, double step) {
  for (std::size_t i = 1; i < path.size(); ++i) {
    double L = 0;
    for (std::size_t j = 0; j < path[i].size(); ++j) L += std::pow(path[i][j] - path[i - 1][j], 2);
    L = std::sqrt(L);
    const int m = std::max(1, int(std::ceil(L / step)));
    std::vector<double> x(path[i].size());
    for (int k = 0; k <= m; ++k) {
      for (std::size_t j = 0; j < x.size(); ++j) x[j] = path[i - 1][j] + (path[i][j] - path[i - 1][j]) * k / m;
      ASSERT_TRUE(point(x.data())) << "segment " << i << " t=" << double(k) / m;
    }
  }
}

template <class V>
class Abstract : public ::testing::Test {};
using LaneTypes = ::testing::Types<float, simd::Default>;
TYPED_TEST_SUITE(Abstract, LaneTypes);

TYPED_TEST(Abstract, WallInTheSquare) {
  using V = TypeParam;
  PlannerSettings s;
  s.range = 0.3;
  s.resolution = 0.01;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    s.seed = seed;
    Planner<V> p(wall_space<V>(), s);
    const std::vector<double> a{0.1, 0.1}, b{0.9, 0.1};
    const PlanResult r = p.plan(a, b);
    ASSERT_TRUE(r.solved()) << r.reason;
    auto space = wall_space<V>();
    for (const auto* path : {&r.path, &r.simplified}) {
      const PathCheck c = check_path(*space, *path, s.resolution, false, &a, &b);
      EXPECT_TRUE(c.ok) << c.message;
      expect_segments_free(
          *path, [](const double* q) { return !(q[0] >= 0.455 && q[0] <= 0.545 && q[1] < 0.795); }, 0.001);
      // The path must go over the wall's end.
      double top = 0;
      for (const auto& q : *path) top = std::max(top, q[1]);
      EXPECT_GE(top, 0.8);
    }
    EXPECT_LE(r.simplified_cost, r.cost + 1e-9);
    EXPECT_NEAR(r.simplified_cost, path_cost(r.simplified), 1e-12);
    EXPECT_GE(r.simplified_cost, 2 * std::hypot(0.4, 0.7) - 0.1);  // no shorter than around the wall's end
  }
  // Without simplification the "simplified" path is the path, and its cost is the path's.
  s.simplify = false;
  Planner<V> p(wall_space<V>(), s);
  const PlanResult r = p.plan({0.1, 0.1}, {0.9, 0.1});
  ASSERT_TRUE(r.solved()) << r.reason;
  EXPECT_EQ(r.simplified, r.path);
  EXPECT_EQ(r.simplified_cost, path_cost(r.path));
  EXPECT_EQ(r.cost, path_cost(r.path));
}

TYPED_TEST(Abstract, BallsInTheCube) {
  using V = TypeParam;
  PlannerSettings s;
  s.range = 0.4;
  s.resolution = 0.02;
  s.seed = 3;
  Planner<V> p(balls_space<V>(), s);
  const std::vector<double> a{0.05, 0.05, 0.05}, b{0.95, 0.95, 0.95};
  const PlanResult r = p.plan(a, b);
  ASSERT_TRUE(r.solved()) << r.reason;
  auto space = balls_space<V>();
  EXPECT_TRUE(check_path(*space, r.simplified, s.resolution, false, &a, &b).ok);
  auto point = [](const double* q) {
    for (const auto& b : kBalls)
      if (std::pow(q[0] - b.c[0], 2) + std::pow(q[1] - b.c[1], 2) + std::pow(q[2] - b.c[2], 2) <= std::pow(b.r - 0.01, 2)) return false;
    return true;
  };
  expect_segments_free(r.path, point, 0.002);
  expect_segments_free(r.simplified, point, 0.002);
}

TYPED_TEST(Abstract, SphereManifoldThroughTheGap) {
  using V = TypeParam;
  for (int variant = 0; variant < 7; ++variant) {
    PlannerSettings s;
    s.tangent_steps = variant >= 5;  // steps along the sphere's tangent plane (FunctionSpace::tangent_project)
    s.tangent_perturbation = variant == 6;
    s.range = 0.4;
    s.resolution = 0.05;
    s.two_stage = variant != 1;
    s.dynamic_domain = variant == 2;
    s.balance = variant != 3;
    s.partial_extend = variant == 4;  // edges that hit the wall keep their valid prefix
    s.edge_attempts = variant == 4 ? 4 : 1;
    s.seed = 11 + variant;
    Planner<V> p(test::walled_unit_sphere<V>(), s);
    const std::vector<double> a{0, 0, 1}, b{0, 0, -1};
    const PlanResult r = p.plan(a, b);
    ASSERT_TRUE(r.solved()) << "variant " << variant << ": " << r.reason;
    for (const auto* path : {&r.path, &r.simplified}) {
      double worst = 0, gap = 0;
      bool through_gap = false;
      for (std::size_t i = 0; i < path->size(); ++i) {
        const auto& q = (*path)[i];
        worst = std::max(worst, std::abs(std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]) - 1));
        EXPECT_FALSE(std::abs(q[2]) < 0.1 && q[0] < 0.8) << "waypoint " << i << " in the wall";
        if (std::abs(q[2]) < 0.1) through_gap = true;
        if (i)
          gap = std::max(gap, std::sqrt(std::pow(q[0] - (*path)[i - 1][0], 2) + std::pow(q[1] - (*path)[i - 1][1], 2) +
                                        std::pow(q[2] - (*path)[i - 1][2], 2)));
      }
      EXPECT_LE(worst, 1.01e-4) << "variant " << variant;
      EXPECT_LE(gap, s.resolution * (1 + 1e-6)) << "variant " << variant;
      EXPECT_TRUE(through_gap);
      auto space = test::walled_unit_sphere<V>();
      const PathCheck c = check_path(*space, *path, s.resolution, true, &a, &b);
      EXPECT_TRUE(c.ok) << c.message;
    }
    // Geodesic around the gap is at least pi (pole to pole); the chord-length cost is close to arc length.
    EXPECT_GE(r.simplified_cost, M_PI - 0.05);
    EXPECT_LE(r.simplified_cost, r.cost + 1e-9);
  }
}

TYPED_TEST(Abstract, DeterministicPerSeedAndAcrossThreads) {
  using V = TypeParam;
  PlannerSettings s;
  s.range = 0.4;
  s.resolution = 0.05;
  const std::vector<double> a{0, 0, 1}, b{0, 0, -1};
  constexpr int kRuns = 4;
  std::vector<PlanResult> single(kRuns), threaded(kRuns);
  for (int i = 0; i < kRuns; ++i) {
    s.seed = 100 + i;
    single[i] = Planner<V>(test::walled_unit_sphere<V>(), s).plan(a, b);
    ASSERT_TRUE(single[i].solved());
  }
  std::vector<std::thread> th;
  for (int i = 0; i < kRuns; ++i)
    th.emplace_back([&, i] {
      PlannerSettings si = s;
      si.seed = 100 + i;
      threaded[i] = Planner<V>(test::walled_unit_sphere<V>(), si).plan(a, b);
    });
  for (auto& t : th) t.join();
  for (int i = 0; i < kRuns; ++i) {
    EXPECT_EQ(single[i].path, threaded[i].path) << "seed " << 100 + i;
    EXPECT_EQ(single[i].simplified, threaded[i].simplified);
    EXPECT_EQ(single[i].iterations, threaded[i].iterations);
  }
  EXPECT_NE(single[0].path, single[1].path);
  // The same planner instance replans identically.
  s.seed = 100;
  Planner<V> p(test::walled_unit_sphere<V>(), s);
  EXPECT_EQ(p.plan(a, b).path, single[0].path);
  EXPECT_EQ(p.plan(a, b).path, single[0].path);
}

TYPED_TEST(Abstract, UnsolvableAndInvalidEndpoints) {
  using V = TypeParam;
  auto batch = [](const V* q) { return !((q[0] >= V(0.45f)) && (q[0] <= V(0.55f))); };
  auto point = [](const double* q) { return !(q[0] >= 0.45 && q[0] <= 0.55); };
  PlannerSettings s;
  s.range = 0.3;
  s.resolution = 0.01;
  s.max_iterations = 300;
  auto make = [&] { return std::make_unique<FunctionSpace<V>>(std::vector<double>{0, 0}, std::vector<double>{1, 1}, batch, point); };
  PlanResult r = Planner<V>(make(), s).plan({0.1, 0.5}, {0.9, 0.5});
  EXPECT_EQ(r.status, Status::IterationLimit);
  EXPECT_EQ(r.iterations, 300);
  EXPECT_NE(r.reason.find("iteration limit"), std::string::npos);
  s.max_iterations = 100000000;
  s.time_limit = 0.05;
  r = Planner<V>(make(), s).plan({0.1, 0.5}, {0.9, 0.5});
  EXPECT_EQ(r.status, Status::TimeLimit);
  r = Planner<V>(make(), s).plan({0.5, 0.5}, {0.9, 0.5});
  EXPECT_EQ(r.status, Status::StartInvalid);
  r = Planner<V>(make(), s).plan({0.1, 0.5}, {1.5, 0.5});
  EXPECT_EQ(r.status, Status::GoalInvalid);
  EXPECT_NE(r.reason.find("bounds"), std::string::npos);
  r = Planner<V>(test::walled_unit_sphere<V>(), s).plan({0, 0, 1.2}, {0, 0, -1});
  EXPECT_EQ(r.status, Status::StartInvalid);
  EXPECT_NE(r.reason.find("residual"), std::string::npos);
  EXPECT_THROW(Planner<V>(make(), s).plan({0.1}, {0.9, 0.5}), Error);
}

TEST(PlannerSettings, ContradictoryOrOutOfRange) {
  auto msg = [](auto edit) {
    PlannerSettings s;
    edit(s);
    try {
      s.check();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(msg([](auto& s) {
              s.resolution = 1.0;
              s.range = 0.5;
            }).find("'resolution'"),
            std::string::npos);
  EXPECT_NE(msg([](auto& s) { s.range = -1; }).find("'range'"), std::string::npos);
  EXPECT_NE(msg([](auto& s) { s.time_limit = 0; }).find("'time_limit'"), std::string::npos);
  EXPECT_NE(msg([](auto& s) { s.refine_ratio = 1.0; }).find("'refine_ratio'"), std::string::npos);
  EXPECT_NE(msg([](auto& s) { s.max_iterations = 0; }).find("'max_iterations'"), std::string::npos);
  EXPECT_NE(msg([](auto& s) { s.edge_attempts = 0; }).find("'edge_attempts'"), std::string::npos);
  EXPECT_NE(msg([](auto& s) { s.partial_min_points = 0; }).find("'partial_min_points'"), std::string::npos);
  EXPECT_EQ(msg([](auto&) {}), "");
}

TEST(CheckPath, ReportsTheFirstViolation) {
  auto space = test::walled_unit_sphere<float>();
  std::vector<std::vector<double>> path{{0, 0, 1}, {0, 0.04, std::sqrt(1 - 0.0016)}, {0, 0.2, std::sqrt(1 - 0.04)}};
  PathCheck c = check_path(*space, path, 0.05, true);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.message.find("gap between waypoints 1 and 2"), std::string::npos) << c.message;
  path[1][1] = 0.05;  // off the sphere
  c = check_path(*space, path, 0.05, true);
  EXPECT_NE(c.message.find("waypoint 1"), std::string::npos) << c.message;
  // Unconstrained: interpolated points are checked too.
  auto wall = wall_space<float>();
  c = check_path(*wall, {{0.1, 0.1}, {0.9, 0.1}}, 0.01, false);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.message.find("interpolated"), std::string::npos) << c.message;
  EXPECT_TRUE(check_path(*wall, {{0.1, 0.9}, {0.9, 0.9}}, 0.01, false).ok);
}

}  // namespace

// The cheap perturbation normals (Irwin-Hall sum of four 16-bit uniforms): mean 0, variance 1,
// within +-sqrt(12), symmetric, and the fraction within one standard deviation close to the
// Gaussian's 68.3% (Irwin-Hall n = 4: 66.7%); compared with Box-Muller normals of the same Rng.
TEST(Rng, ApproxNormalMoments) {
  Rng rng(11);
  const int n = 400000;
  double s1 = 0, s2 = 0, s4 = 0, worst = 0;
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.approx_normal();
    s1 += x, s2 += x * x, s4 += x * x * x * x;
    worst = std::max(worst, std::abs(x));
    inside += std::abs(x) <= 1.0;
  }
  EXPECT_NEAR(s1 / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
  EXPECT_NEAR(s4 / n, 2.7, 0.05);  // Irwin-Hall n = 4: 3 - 6/(5*4) = 2.7 (Gaussian: 3)
  EXPECT_LE(worst, std::sqrt(12.0) + 1e-6);
  EXPECT_NEAR(static_cast<double>(inside) / n, 0.667, 0.01);
  double b2 = 0;
  for (int i = 0; i < n; ++i) b2 += std::pow(rng.normal(), 2);
  EXPECT_NEAR(b2 / n, 1.0, 0.01);
}
