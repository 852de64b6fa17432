// for_each_counter lists every PlannerStats counter once, under its member's name, with its value.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "unit_sphere.hpp"
#include "vcmp/planning/planner.hpp"

using namespace vcmp;
using namespace vcmp::planning;

TEST(PlannerStats, EveryCounterListedOnce) {
  PlannerStats s;
  long* first = &s.extends;
  for (std::size_t i = 0; i < sizeof(PlannerStats) / sizeof(long); ++i) first[i] = 1000 + static_cast<long>(i);
  std::set<std::string> names;
  std::set<long> values;
  for_each_counter(s, [&](const char* name, long v) {
    names.insert(name);
    values.insert(v);
  });
  // A counter added to PlannerStats but not to for_each_counter fails here.
  EXPECT_EQ(sizeof(PlannerStats), sizeof(long) * names.size());
  EXPECT_EQ(values.size(), names.size());
  EXPECT_EQ(*values.begin(), 1000);
}

namespace {
using V = simd::Default;
// The unit sphere with a wall at z = 0 and a gap near x = 1, planned across the wall with seed 3.
PlanResult plan_through_the_gap(bool measure_cpu_time = false) {
  auto space = std::make_unique<FunctionSpace<V>>(
      std::vector<double>{-2, -2, -2}, std::vector<double>{2, 2, 2},
      [](const V* q) { return simd::abs(q[2]) > V(0.05f) || q[0] > V(0.9f); },
      [](const double* q) { return std::abs(q[2]) > 0.05 || q[0] > 0.9; });
  test::constrain_to_unit_sphere(*space);
  PlannerSettings st;
  st.seed = 3;
  st.measure_cpu_time = measure_cpu_time;
  return Planner<V>(std::move(space), st).plan({0, 0.6, 0.8}, {0, -0.6, -0.8});
}
}  // namespace

TEST(PlannerStats, NamesCarryTheirValues) {
  const PlanResult r = plan_through_the_gap();
  ASSERT_TRUE(r.solved()) << r.reason;
  long extends = -1, validity = -1, edges = -1;
  for_each_counter(r.stats, [&](const char* name, long v) {
    if (std::string(name) == "extends") extends = v;
    if (std::string(name) == "validity_batches") validity = v;
    if (std::string(name) == "edges") edges = v;
  });
  EXPECT_EQ(extends, r.stats.extends);
  EXPECT_EQ(validity, r.stats.validity_batches);
  EXPECT_EQ(edges, r.stats.edges);
  EXPECT_GT(r.stats.extends, 0);
}

// measure_cpu_time: the planning interval on the thread CPU clock, next to planning_time_ns; off by default.
TEST(PlannerStats, CpuTimeOfThePlanningInterval) {
  const PlanResult off = plan_through_the_gap(false), on = plan_through_the_gap(true);
  ASSERT_TRUE(off.solved() && on.solved());
  EXPECT_EQ(off.planning_cpu_ns, 0);
  EXPECT_GT(on.planning_cpu_ns, 0);
  // One thread: CPU time cannot exceed the wall interval by more than the clocks' reads and granularity.
  EXPECT_LE(on.planning_cpu_ns, on.planning_time_ns + 100'000);
  EXPECT_EQ(on.iterations, off.iterations);  // measuring does not change the plan
}
