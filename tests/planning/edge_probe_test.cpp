// The planner's nearest-neighbour scan (planning/nearest.hpp) against brute force, and the two-stage
// extension's edge probes (PlannerSettings::edge_probes): paths still pass the independent
// checker, and the probes spare edges that would have been built and failed.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "lane_widths.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/planning/nearest.hpp"
#include "vcmp/planning/rng.hpp"

using namespace vcmp;

namespace {

const std::string kMcvamp = std::string(VCMP_SHARED_DIR) + "/benchmarks/mcvamp/";

// Brute force: the first node (index order) with the smallest squared distance.
int brute_nearest(const std::vector<std::vector<float>>& nodes, const float* x, float* d2) {
  float best = std::numeric_limits<float>::infinity();
  int arg = -1;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    float s = 0;
    for (std::size_t j = 0; j < nodes[i].size(); ++j) {
      const float d = nodes[i][j] - x[j];
      s = std::fma(d, d, s);
    }
    if (s < best) best = s, arg = static_cast<int>(i);
  }
  *d2 = best;
  return arg;
}

template <class V>
void nearest_matches_brute_force() {
  constexpr int W = simd::width<V>;
  planning::Rng rng(7);
  for (int dof : {1, 7, 13}) {
    for (int size : {1, 2, W - 1, W, W + 1, 3 * W + 5, 200}) {
      if (size < 1) continue;
      std::vector<std::vector<float>> nodes(size, std::vector<float>(dof));
      // Values on a coarse grid (every sum of squares exact, whatever the rounding of the fused
      // multiply-add): many exact ties between nodes, in and across blocks.
      for (auto& q : nodes)
        for (float& v : q) v = static_cast<float>(static_cast<int>(rng.uniform(-3, 3))) * 0.5f;
      for (int i = 0; i + 3 < size; i += 5) nodes[i + 3] = nodes[i];  // duplicates
      std::vector<float> soa(static_cast<std::size_t>((size + W - 1) / W) * dof * W, 1e15f);
      for (int i = 0; i < size; ++i)
        for (int j = 0; j < dof; ++j) soa[(static_cast<std::size_t>(i / W) * dof + j) * W + i % W] = nodes[i][j];
      for (int k = 0; k < 50; ++k) {
        std::vector<float> x(dof);
        if (k % 2)
          x = nodes[static_cast<std::size_t>(rng.below(static_cast<std::uint64_t>(size)))];  // on a node: distance 0, ties
        else
          for (float& v : x) v = static_cast<float>(static_cast<int>(rng.uniform(-8, 8))) * 0.25f;
        float d_ref = 0, d = 0;
        const int want = brute_nearest(nodes, x.data(), &d_ref);
        const int got = planning::nearest_in_blocks<V>(soa.data(), size, dof, x.data(), &d);
        ASSERT_EQ(got, want) << "lanes " << W << ", dof " << dof << ", size " << size << ", query " << k;
        ASSERT_EQ(d, d_ref);
      }
    }
  }
}

Problem maze_problem(int index, const std::vector<std::string>& sets) {
  const std::string text = R"({"import": {"format": "mcvamp-maze", "problems": ")" + kMcvamp + R"(maze_pen_problems.json", "scene": ")" +
                           kMcvamp + R"(maze_scene.json", "index": )" + std::to_string(index) + "}}";
  return load_problem_string(text, "maze.json", kMcvamp, sets);
}

}  // namespace

TEST(Nearest, MatchesBruteForce) {
  vcmp::testing::for_each_lane_width([](auto lanes) { nearest_matches_brute_force<typename decltype(lanes)::type>(); });
}

// In the maze most candidate edges run into a wall. With the probes, every path still passes the
// checker (dense, on the manifold, collision-free), probes ran and rejected candidates, and far fewer
// edges are built per extension than without them (measured: 0.55x, 2.97 -> 1.62; the test asks for < 0.75x).
TEST(EdgeProbes, MazePathsValidAndFewerEdgesBuilt) {
  if (simd::width<simd::Default> < 8) GTEST_SKIP() << "probes need several candidate lanes (measured at 8 and 16)";
  long edges[2] = {0, 0}, extends[2] = {0, 0}, batches = 0, rejects = 0;
  for (int index : {17, 68, 58, 1, 5}) {
    for (std::uint64_t seed : {1, 2, 3}) {
      for (int probes = 0; probes < 2; ++probes) {
        SCOPED_TRACE("problem " + std::to_string(index) + ", seed " + std::to_string(seed) + ", probes " + std::to_string(probes));
        const Problem p = maze_problem(index, {"seed=" + std::to_string(seed), "time_limit=60", "max_iterations=200000",
                                               std::string("edge_probes=") + (probes ? "true" : "false")});
        ASSERT_EQ(p.settings.edge_probes, probes == 1);
        planning::Planner<simd::Default> planner(p.space(), p.settings);
        const auto r = planner.plan(p.start, p.goal);
        ASSERT_TRUE(r.solved()) << r.reason;
        auto space = p.space<float>();
        for (const auto* path : {&r.path, &r.simplified}) {
          const auto c = planning::check_path(*space, *path, p.settings.resolution, true, &p.start, &p.goal);
          EXPECT_TRUE(c.ok) << c.message;
        }
        edges[probes] += r.stats.edges;
        extends[probes] += r.stats.extends;
        if (probes)
          batches += r.stats.edge_probe_batches, rejects += r.stats.edge_probe_rejects;
        else
          EXPECT_EQ(r.stats.edge_probe_batches, 0);
      }
    }
  }
  EXPECT_GT(batches, 0);
  EXPECT_GT(rejects, 0);
  const double per_extend_without = static_cast<double>(edges[0]) / extends[0];
  const double per_extend_with = static_cast<double>(edges[1]) / extends[1];
  std::printf("edges per extension: %.3f without probes, %.3f with (%ld probe batches, %ld candidates rejected)\n", per_extend_without,
              per_extend_with, batches, rejects);
  EXPECT_LT(per_extend_with, 0.75 * per_extend_without);
}
