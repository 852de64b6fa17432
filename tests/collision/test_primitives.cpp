// Every ball-versus-primitive kernel against FCL 0.7's analytic sphere-shape routines, at each lane width.
#include "common.hpp"

namespace vcmp::testing {
namespace {

template <class V>
class Primitives : public ::testing::Test {};
TYPED_TEST_SUITE(Primitives, LaneTypes);

struct Tally {
  int cases = 0, in_band = 0, hits = 0, wrong_lanes = 0, wrong_double = 0;
};

// `cases` random balls against random obstacles of one kind; our lane kernel (and the double
// Obstacle::clearance used by explain) must agree with FCL outside the tolerance band.
template <class V>
Tally compare(ShapeKind kind, bool aligned, int cases, unsigned seed) {
  constexpr int W = simd::width<V>;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Tally t;
  while (t.cases < cases) {
    Environment env;
    add_random_obstacle(env, rng, kind, random_vec(rng, {-1, -1, -1}, {1, 1, 1}), 0.05 + 0.3 * u(rng), aligned);
    const Obstacle& o = env.obstacles()[0];
    const collision::PackedObstacle p = collision::pack(o, 0);
    const auto fo = fcl_object(o);
    const float r = static_cast<float>(0.005 + 0.15 * u(rng));
    Vec3d lo, hi;
    o.bounds(lo, hi);
    const double m = r + 0.02;
    alignas(64) float x[W], y[W], z[W];
    for (int i = 0; i < W; ++i) {
      const Vec3d c = random_vec(rng, {lo.x - m, lo.y - m, lo.z - m}, {hi.x + m, hi.y + m, hi.z + m});
      x[i] = static_cast<float>(c.x);
      y[i] = static_cast<float>(c.y);
      z[i] = static_cast<float>(c.z);
    }
    const std::uint32_t hit = simd::bits<V>(collision::ball_hits(p, simd::load<V>(x), simd::load<V>(y), simd::load<V>(z), r));
    for (int i = 0; i < W; ++i) {
      ++t.cases;
      const Vec3d c{x[i], y[i], z[i]};
      const double d = fcl_ball_distance(*fo, c, r);
      if (std::abs(d) < kBand) {
        ++t.in_band;
        continue;
      }
      const bool fcl_hit = d < 0, ours = (hit >> i) & 1u;
      t.hits += fcl_hit;
      if (fcl_hit != ours) {
        ++t.wrong_lanes;
        ADD_FAILURE() << shape_kind_name(kind) << " lane " << i << ": FCL distance " << d << ", kernel says " << (ours ? "hit" : "free");
      }
      if (fcl_hit != (o.clearance(c, r) < 0)) {
        ++t.wrong_double;
        ADD_FAILURE() << shape_kind_name(kind) << ": FCL distance " << d << ", double clearance " << o.clearance(c, r);
      }
    }
  }
  return t;
}

constexpr int kCasesPerKind = 8000;  // x 5 variants x 3 lane widths = 120,000 cases

TYPED_TEST(Primitives, AgreeWithFcl) {
  struct Variant {
    ShapeKind kind;
    bool aligned;
    const char* name;
  };
  const Variant variants[] = {{ShapeKind::Sphere, false, "sphere"},
                              {ShapeKind::Capsule, false, "capsule"},
                              {ShapeKind::Cylinder, false, "cylinder"},
                              {ShapeKind::Cuboid, false, "oriented cuboid"},
                              {ShapeKind::Cuboid, true, "axis-aligned cuboid"}};
  unsigned seed = 100 + simd::width<TypeParam>;
  for (const Variant& v : variants) {
    const Tally t = compare<TypeParam>(v.kind, v.aligned, kCasesPerKind, seed++);
    std::cout << "[ lanes " << simd::width<TypeParam> << " ] ball vs " << v.name << ": " << t.cases << " cases, " << t.hits
              << " colliding, " << t.in_band << " within the " << kBand << " m band\n";
    EXPECT_EQ(t.wrong_lanes, 0) << v.name;
    EXPECT_EQ(t.wrong_double, 0) << v.name;
    // The random cases must exercise both outcomes.
    EXPECT_GT(t.hits, t.cases / 10) << v.name;
    EXPECT_LT(t.hits, t.cases * 9 / 10) << v.name;
  }
}

// Near-contact cases: balls placed at a known distance from the surface along a random direction.
TYPED_TEST(Primitives, NearSurfaceAgreeWithFcl) {
  constexpr int W = simd::width<TypeParam>;
  std::mt19937 rng(7 + W);
  std::uniform_real_distribution<double> u(0, 1);
  int cases = 0, in_band = 0;
  for (ShapeKind kind : {ShapeKind::Sphere, ShapeKind::Capsule, ShapeKind::Cylinder, ShapeKind::Cuboid}) {
    for (int trial = 0; trial < 2000 / W + 1; ++trial) {
      Environment env;
      add_random_obstacle(env, rng, kind, random_vec(rng, {-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}), 0.1 + 0.2 * u(rng));
      const Obstacle& o = env.obstacles()[0];
      const auto p = collision::pack(o, 0);
      const auto fo = fcl_object(o);
      const float r = 0.02f;
      alignas(64) float x[W], y[W], z[W];
      for (int i = 0; i < W; ++i) {
        // March from the centre outwards until the ball is within +-1 mm of the surface.
        const Vec3d dir = random_vec(rng, {-1, -1, -1}, {1, 1, 1});
        const double n = std::sqrt(dot(dir, dir));
        double lo = 0, hi = 2;
        for (int k = 0; k < 40; ++k) {
          const double mid = (lo + hi) / 2;
          (o.clearance(o.centre() + (mid / n) * dir, r) < 0 ? lo : hi) = mid;
        }
        const double s = lo + (u(rng) - 0.5) * 2e-3;
        const Vec3d c = o.centre() + (s / n) * dir;
        x[i] = static_cast<float>(c.x);
        y[i] = static_cast<float>(c.y);
        z[i] = static_cast<float>(c.z);
      }
      const auto hit =
          simd::bits<TypeParam>(collision::ball_hits(p, simd::load<TypeParam>(x), simd::load<TypeParam>(y), simd::load<TypeParam>(z), r));
      for (int i = 0; i < W; ++i) {
        ++cases;
        const double d = fcl_ball_distance(*fo, {x[i], y[i], z[i]}, r);
        if (std::abs(d) < kBand) {
          ++in_band;
          continue;
        }
        EXPECT_EQ(d < 0, bool((hit >> i) & 1u)) << shape_kind_name(kind) << ": FCL distance " << d;
      }
    }
  }
  std::cout << "[ lanes " << W << " ] near-surface: " << cases << " cases, " << in_band << " within the band\n";
}

TEST(Primitives, BoundsContainTheShape) {
  std::mt19937 rng(3);
  for (ShapeKind kind : {ShapeKind::Sphere, ShapeKind::Capsule, ShapeKind::Cylinder, ShapeKind::Cuboid}) {
    for (int trial = 0; trial < 200; ++trial) {
      Environment env;
      add_random_obstacle(env, rng, kind, random_vec(rng, {-1, -1, -1}, {1, 1, 1}), 0.3);
      const Obstacle& o = env.obstacles()[0];
      Vec3d lo, hi;
      o.bounds(lo, hi);
      const auto fo = fcl_object(o);
      // Points sampled on/in the shape lie within our bounds.
      for (int k = 0; k < 50; ++k) {
        const Vec3d pnt = random_vec(rng, {lo.x - 0.5, lo.y - 0.5, lo.z - 0.5}, {hi.x + 0.5, hi.y + 0.5, hi.z + 0.5});
        if (fcl_ball_distance(*fo, pnt, 1e-6) < -1e-6) {
          EXPECT_GE(pnt.x, lo.x - 1e-9);
          EXPECT_LE(pnt.x, hi.x + 1e-9);
          EXPECT_GE(pnt.y, lo.y - 1e-9);
          EXPECT_LE(pnt.y, hi.y + 1e-9);
          EXPECT_GE(pnt.z, lo.z - 1e-9);
          EXPECT_LE(pnt.z, hi.z + 1e-9);
        }
      }
    }
  }
}

}  // namespace
}  // namespace vcmp::testing
