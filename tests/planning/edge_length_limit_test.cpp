// make_edge's length limit (used by path simplification to drop shortcuts that cannot be shorter):
// it gives up before the collision checks once the projected points already make the edge too long,
// and never changes an edge that stays within the limit.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "unit_sphere.hpp"
#include "vcmp/planning/planner.hpp"

namespace vcmp::planning {

struct PlannerInternals {
  template <class V>
  static bool make_edge(Planner<V>& p, const float* a, const float* b, std::vector<float>& out, double limit) {
    return p.make_edge(a, b, false, out, false, limit);
  }
};

namespace {

using V = simd::Default;

struct Counted {
  std::shared_ptr<long> validity_calls = std::make_shared<long>(0);
  std::unique_ptr<Planner<V>> planner;
};

Counted sphere_planner() {
  Counted c;
  auto calls = c.validity_calls;
  auto batch = [calls](const V* q) {
    ++*calls;
    return q[0] > V(-2.0f);  // everything valid
  };
  auto s = std::make_unique<FunctionSpace<V>>(std::vector<double>{-2, -2, -2}, std::vector<double>{2, 2, 2}, batch,
                                              [](const double*) { return true; });
  test::constrain_to_unit_sphere(*s);
  PlannerSettings st;
  st.resolution = 0.05;
  c.planner = std::make_unique<Planner<V>>(std::move(s), st);
  return c;
}

double polyline(const float* a, const std::vector<float>& dense) {
  double len = 0;
  const float* prev = a;
  for (std::size_t i = 0; i < dense.size(); i += 3) {
    len += std::sqrt(std::pow(dense[i] - prev[0], 2) + std::pow(dense[i + 1] - prev[1], 2) + std::pow(dense[i + 2] - prev[2], 2));
    prev = dense.data() + i;
  }
  return len;
}

TEST(EdgeLengthLimit, GivesUpOnlyWhenTheEdgeIsLonger) {
  auto c = sphere_planner();
  const float a[3] = {1, 0, 0}, b[3] = {0, 1, 0};  // a quarter circle: length pi / 2, chord sqrt 2
  std::vector<float> free, kept, dropped;
  ASSERT_TRUE(PlannerInternals::make_edge(*c.planner, a, b, free, std::numeric_limits<double>::infinity()));
  const long calls_free = *c.validity_calls;
  const double length = polyline(a, free);
  EXPECT_NEAR(length, M_PI / 2, 2e-3);

  // Just above the edge's length: the same edge.
  ASSERT_TRUE(PlannerInternals::make_edge(*c.planner, a, b, kept, length * (1 + 1e-4)));
  EXPECT_EQ(kept, free);

  // Below it (but above the chord, so only the projected points reveal it): no edge, fewer checks.
  *c.validity_calls = 0;
  EXPECT_FALSE(PlannerInternals::make_edge(*c.planner, a, b, dropped, length * (1 - 2e-3)));
  EXPECT_LT(*c.validity_calls, calls_free);
  // Far below: given up after the first projected points, before any collision check.
  *c.validity_calls = 0;
  EXPECT_FALSE(PlannerInternals::make_edge(*c.planner, a, b, dropped, 1.45));
  EXPECT_EQ(*c.validity_calls, 0);
}

}  // namespace
}  // namespace vcmp::planning
