// The environment culling (flat scan of small scenes against the lanes' union box, BVH traversal of
// large ones) never changes a verdict: on coherent batches (points along short joint-space segments,
// as the planner checks them) in scenes of small cubes like the plane problems' and of mixed
// obstacles, every lane's verdict equals a brute-force test of every sphere against every obstacle
// with the same kernels and the checker's own sphere centres.
#include <algorithm>
#include <bit>

#include "common.hpp"

namespace vcmp::testing {
namespace {

template <class V>
class Culling : public ::testing::Test {};
TYPED_TEST_SUITE(Culling, LaneTypes);

// n obstacles in the plane problems' region: aligned cubes (half size 1.2-28 mm, or 5-45 mm so that
// configurations collide often), or every kind (rotated).
Environment culling_scene(std::mt19937& rng, int n, bool cubes_only, double h_lo, double h_hi) {
  Environment env;
  std::uniform_real_distribution<double> h(h_lo, h_hi);
  const ShapeKind kinds[] = {ShapeKind::Cuboid, ShapeKind::Sphere, ShapeKind::Capsule, ShapeKind::Cylinder};
  for (int i = 0; i < n; ++i) {
    const Vec3d c = random_vec(rng, {-0.1, -0.8, -0.2}, {0.8, 0.8, 0.7});
    if (cubes_only) {
      const double s = h(rng);
      env.add_cuboid("cube" + std::to_string(i), c, {s, s, s});
    } else {
      add_random_obstacle(env, rng, kinds[i % 4], c, h(rng), i % 8 == 0);
    }
  }
  return env;
}

// Brute force on the centres the checker placed (scratch.kin after valid()): lane bits of the
// configurations where some sphere overlaps some obstacle, or an attachment sphere a sphere of a
// link it is checked against (every sphere pair; the checker's pruned pairs can never touch).
template <class V>
std::uint32_t brute_hits(const CollisionModel& cm, const CollisionScratch<V>& s) {
  const auto& R = cm.packed_robot();
  const auto& E = cm.packed_environment();
  simd::Mask<V> hit = simd::mask_false<V>();
  for (const collision::PackedObstacle& o : E.obstacles)
    for (std::size_t i = 0; i < R.x.size(); ++i) {
      const simd::Mask<V> h = collision::ball_hits(o, s.kin.sx[i], s.kin.sy[i], s.kin.sz[i], R.r[i]);
      if constexpr (simd::is_scalar<V>)
        hit = hit || h;
      else
        hit = hit | h;
    }
  // The attachment's pairs (self-collision is off in these models).
  for (const auto& [a, b] : R.attach_pairs)
    for (int i = R.links[a].begin; i < R.links[a].end; ++i)
      for (int k = R.links[b].begin; k < R.links[b].end; ++k) {
        const float rr = R.r[i] + R.r[k];
        const simd::Mask<V> h =
            collision::balls_within(s.kin.sx[i], s.kin.sy[i], s.kin.sz[i], s.kin.sx[k], s.kin.sy[k], s.kin.sz[k], rr * rr);
        if constexpr (simd::is_scalar<V>)
          hit = hit || h;
        else
          hit = hit | h;
      }
  return simd::bits<V>(hit);
}

TYPED_TEST(Culling, CoherentBatchesAgreeWithBruteForce) {
  using V = TypeParam;
  constexpr int W = simd::width<V>;
  const auto model = panda();
  std::mt19937 rng(77 + W);
  Attachment pen;
  pen.name = "pen";
  pen.frame = "panda_grasptarget";
  for (int i = 0; i < 9; ++i) pen.spheres.push_back({{0, 0, 0.02 * i}, 0.01});
  struct Case {
    int n;
    bool cubes;
    double h_lo, h_hi;
  };
  // Flat scans (cubes: at most kFlatObstacles) and BVH traversals (more, or large obstacles).
  const Case cases[] = {{10, true, 0.0012, 0.028}, {100, true, 0.0012, 0.028}, {100, true, 0.005, 0.045},  {60, false, 0.02, 0.08},
                        {256, true, 0.005, 0.045}, {257, true, 0.005, 0.045},  {400, true, 0.0012, 0.028}, {300, false, 0.01, 0.05}};
  int total = 0, colliding = 0, flat_scenes = 0;
  for (std::size_t sc = 0; sc < std::size(cases); ++sc) {
    const Case& c = cases[sc];
    const auto env = std::make_shared<const Environment>(culling_scene(rng, c.n, c.cubes, c.h_lo, c.h_hi));
    const bool with_pen = sc % 2 == 1;
    const CollisionModel cm(model, env, with_pen ? std::vector<Attachment>{pen} : std::vector<Attachment>{}, false);
    const bool flat = !cm.packed_environment().flat[0].empty();
    if (c.cubes) EXPECT_EQ(flat, c.n <= collision::PackedEnvironment::kFlatObstacles) << "scene " << sc;
    flat_scenes += flat;
    CollisionScratch<V> scratch(cm);
    int scene_hits = 0;
    for (int batch = 0; batch < 1024 / W; ++batch) {
      // W points along a segment of length 0.02-1 rad around a random configuration (the planner's
      // edge batches and perturbations of one point), clamped to the limits.
      const std::vector<double> a = random_configuration(*model, rng);
      std::vector<double> d(a.size());
      std::normal_distribution<double> nd(0, 1);
      double len = 0;
      for (double& x : d) x = nd(rng), len += x * x;
      const double scale = std::uniform_real_distribution<double>(0.02, 1.0)(rng) / std::sqrt(len);
      std::vector<std::vector<double>> qs;
      for (int i = 0; i < W; ++i) {
        std::vector<double> q = a;
        const double t = W == 1 ? 0.0 : static_cast<double>(i) / (W - 1) - 0.5;
        for (std::size_t j = 0; j < q.size(); ++j)
          q[j] = static_cast<float>(std::clamp(a[j] + t * scale * d[j], model->dofs[j].lower, model->dofs[j].upper));
        qs.push_back(q);
      }
      const auto q = pack_lanes<V>(qs);
      const std::uint32_t valid = simd::bits<V>(cm.valid(q.data(), scratch));
      const std::uint32_t all = W == 32 ? ~0u : (1u << W) - 1u;
      const std::uint32_t expect = ~brute_hits<V>(cm, scratch) & all;
      ASSERT_EQ(valid, expect) << "scene " << sc << " batch " << batch;
      EXPECT_EQ(cm.all_valid(q.data(), scratch), expect == all) << "scene " << sc << " batch " << batch;
      scene_hits += std::popcount(~valid & all);
      total += W;
    }
    colliding += scene_hits;
    EXPECT_GT(scene_hits, 0) << "scene " << sc;
  }
  std::cout << "[ lanes " << W << " ] coherent batches: " << total << " configurations, " << colliding << " colliding\n";
  EXPECT_GT(flat_scenes, 0);
  EXPECT_LT(flat_scenes, static_cast<int>(std::size(cases)));
  EXPECT_GT(colliding, total / 10);
  EXPECT_LT(colliding, total * 9 / 10);
}

}  // namespace
}  // namespace vcmp::testing
