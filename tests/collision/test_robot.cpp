// Whole-robot checks: environment against FCL, self-collision against a brute-force double check,
// attachments, joint limits and motion validation, at every lane width.
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>

#include "common.hpp"
#include "vcmp/io/scene.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace vcmp::testing {
namespace {

template <class V>
class Robot : public ::testing::Test {};
TYPED_TEST_SUITE(Robot, LaneTypes);

struct WorldSphere {
  Vec3d c;
  double r;
  int body;
  std::string link;
};

// World spheres of the robot by double FK (Model spheres), plus the attachment's spheres placed
// through frame_pose (independent of the checker's packing).
std::vector<WorldSphere> world_spheres(const Model& m, const std::vector<double>& q, const Attachment* att, int* robot_count) {
  KinematicsData<double> d(m);
  forward_kinematics(m, q.data(), d);
  std::vector<WorldSphere> out;
  for (const Sphere& s : m.spheres) out.push_back({apply(d.body_pose[s.body], s.centre), s.radius, s.body, m.collision_links[s.link].name});
  *robot_count = static_cast<int>(out.size());
  if (att) {
    const int f = m.frame_index(att->frame);
    const Transformd t = compose(frame_pose(m, d, f), att->offset);
    for (const auto& [c, r] : att->spheres) out.push_back({apply(t, c), r, m.frames[f].body, att->name});
  }
  return out;
}

Attachment pen() {
  Attachment a;
  a.name = "pen";
  a.frame = "panda_grasptarget";
  for (int i = 0; i < 9; ++i) a.spheres.push_back({{0, 0, 0.02 * i}, 0.01});
  return a;
}

Environment random_scene(std::mt19937& rng, int n) {
  Environment env;
  std::uniform_real_distribution<double> u(0, 1);
  const ShapeKind kinds[] = {ShapeKind::Sphere, ShapeKind::Capsule, ShapeKind::Cylinder, ShapeKind::Cuboid};
  for (int i = 0; i < n; ++i)
    add_random_obstacle(env, rng, kinds[i % 4], random_vec(rng, {-0.7, -0.7, 0.0}, {0.7, 0.7, 1.1}), 0.04 + 0.08 * u(rng), i % 8 == 3);
  return env;
}

// Counts of reference verdicts (+1 colliding, 0 free, -1 within the band); add() is false for the band.
struct Tally {
  int cases = 0, in_band = 0, colliding = 0;
  bool add(int v, bool& any_band, bool& all_ref) {
    ++cases;
    if (v < 0) return ++in_band, any_band = true, false;
    colliding += v;
    all_ref = all_ref && v == 0;
    return true;
  }
};

// Reference verdict from FCL: +1 colliding, 0 free, -1 within the band (skipped).
int fcl_verdict(const std::vector<WorldSphere>& spheres, int robot_count, const std::vector<std::shared_ptr<fcl::CollisionObjectd>>& obs,
                const Environment& env, const Model& m) {
  bool hit = false, band = false;
  for (const WorldSphere& s : spheres)
    for (std::size_t k = 0; k < obs.size(); ++k) {
      Vec3d lo, hi;
      env.obstacles()[k].bounds(lo, hi);
      // Cheap conservative skip: the sphere's box misses the obstacle's box by more than the band.
      if (s.c.x + s.r < lo.x - 1e-3 || s.c.x - s.r > hi.x + 1e-3 || s.c.y + s.r < lo.y - 1e-3 || s.c.y - s.r > hi.y + 1e-3 ||
          s.c.z + s.r < lo.z - 1e-3 || s.c.z - s.r > hi.z + 1e-3)
        continue;
      const double d = fcl_ball_distance(*obs[k], s.c, s.r);
      if (std::abs(d) < kBand) band = true;
      if (d < 0) hit = true;
    }
  // Attachment spheres against robot links on other bodies.
  for (std::size_t a = robot_count; a < spheres.size(); ++a)
    for (int i = 0; i < robot_count; ++i) {
      if (spheres[i].body == spheres[a].body) continue;
      const Vec3d d = spheres[a].c - spheres[i].c;
      const double gap = std::sqrt(dot(d, d)) - spheres[a].r - spheres[i].r;
      if (std::abs(gap) < kBand) band = true;
      if (gap < 0) hit = true;
    }
  (void)m;
  return band ? -1 : hit ? 1 : 0;
}

TYPED_TEST(Robot, EnvironmentAgreesWithFcl) {
  using V = TypeParam;
  constexpr int W = simd::width<V>;
  const auto model = panda();
  std::mt19937 rng(11 + W);
  Tally tally;
  auto& [cases, in_band, colliding] = tally;
  for (int scene = 0; scene < 12; ++scene) {
    // 10 obstacles, or 40 and 80 (deeper BVHs).
    const auto env = std::make_shared<const Environment>(random_scene(rng, scene < 8 ? 10 : scene < 10 ? 40 : 80));
    const bool with_pen = scene % 2 == 1;
    const Attachment att = pen();
    const CollisionModel cm(model, env, with_pen ? std::vector<Attachment>{att} : std::vector<Attachment>{}, false);
    CollisionScratch<V> scratch(cm);
    std::vector<std::shared_ptr<fcl::CollisionObjectd>> obs;
    for (const Obstacle& o : env->obstacles()) obs.push_back(fcl_object(o));
    for (int batch = 0; batch < 256 / W; ++batch) {
      std::vector<std::vector<double>> qs;
      for (int i = 0; i < W; ++i) qs.push_back(random_configuration(*model, rng));
      const auto q = pack_lanes<V>(qs);
      const std::uint32_t valid = simd::bits<V>(cm.valid(q.data(), scratch));
      bool all_ref = true, any_band = false;
      for (int i = 0; i < W; ++i) {
        int rc = 0;
        const auto spheres = world_spheres(*model, qs[i], with_pen ? &att : nullptr, &rc);
        const int v = fcl_verdict(spheres, rc, obs, *env, *model);
        if (!tally.add(v, any_band, all_ref)) continue;
        EXPECT_EQ(v == 0, bool((valid >> i) & 1u)) << "scene " << scene << " lane " << i;
      }
      if (!any_band) EXPECT_EQ(cm.all_valid(q.data(), scratch), all_ref);
    }
  }
  std::cout << "[ lanes " << W << " ] whole robot vs FCL: " << cases << " configurations, " << colliding << " colliding, " << in_band
            << " within the band\n";
  EXPECT_GT(colliding, cases / 10);
  EXPECT_LT(colliding, cases * 9 / 10);
}

TYPED_TEST(Robot, SelfCollisionAgreesWithBruteForce) {
  using V = TypeParam;
  constexpr int W = simd::width<V>;
  const auto model = panda();
  const CollisionModel cm(model, std::make_shared<const Environment>());
  CollisionScratch<V> scratch(cm);
  std::mt19937 rng(5 + W);
  int cases = 0, colliding = 0, in_band = 0;
  for (int batch = 0; batch < 4096 / W; ++batch) {
    std::vector<std::vector<double>> qs;
    for (int i = 0; i < W; ++i) qs.push_back(random_configuration(*model, rng));
    const auto q = pack_lanes<V>(qs);
    const std::uint32_t valid = simd::bits<V>(cm.valid(q.data(), scratch));
    for (int i = 0; i < W; ++i) {
      KinematicsData<double> d(*model);
      forward_kinematics(*model, qs[i].data(), d);
      bool hit = false, band = false;
      for (const auto& [a, b] : model->self_pairs) {
        const CollisionLink &la = model->collision_links[a], &lb = model->collision_links[b];
        for (int s = la.sphere_begin; s < la.sphere_end; ++s)
          for (int t = lb.sphere_begin; t < lb.sphere_end; ++t) {
            const Sphere &p = model->spheres[s], &r = model->spheres[t];
            const Vec3d diff = apply(d.body_pose[p.body], p.centre) - apply(d.body_pose[r.body], r.centre);
            const double gap = std::sqrt(dot(diff, diff)) - p.radius - r.radius;
            hit = hit || gap < 0;
            band = band || std::abs(gap) < kBand;
          }
      }
      ++cases;
      if (band) {
        ++in_band;
        continue;
      }
      colliding += hit;
      EXPECT_EQ(!hit, bool((valid >> i) & 1u)) << "lane " << i;
    }
  }
  std::cout << "[ lanes " << W << " ] self-collision: " << cases << " configurations, " << colliding << " colliding, " << in_band
            << " within the band\n";
  EXPECT_GT(colliding, cases / 20);
  EXPECT_LT(colliding, cases * 19 / 20);
}

// Links with many spheres have groups: every sphere of such a link is in exactly one of its groups
// and inside the group's bounding sphere (the checker skips a group's spheres when the bound is clear).
TEST(Robot, SphereGroupsCoverTheirLinks) {
  Attachment att = pen();
  const CollisionModel cm(panda(), std::make_shared<const Environment>(), {att});
  const auto& R = cm.packed_robot();
  int grouped = 0;
  for (const auto& L : R.links) {
    if (L.group_begin == L.group_end) continue;
    ++grouped;
    std::vector<int> seen(L.end - L.begin, 0);
    for (int g = L.group_begin; g < L.group_end; ++g) {
      const auto& G = R.groups[g];
      EXPECT_GE(G.end - G.begin, 1);
      for (int k = G.begin; k < G.end; ++k) {
        const int i = R.group_spheres[k];
        ASSERT_GE(i, L.begin);
        ASSERT_LT(i, L.end);
        ++seen[i - L.begin];
        const double dx = R.x[i] - G.c[0], dy = R.y[i] - G.c[1], dz = R.z[i] - G.c[2];
        EXPECT_LE(std::sqrt(dx * dx + dy * dy + dz * dz) + R.r[i], G.radius) << L.name << " group " << g;
      }
    }
    for (int c : seen) EXPECT_EQ(c, 1) << L.name;
  }
  EXPECT_EQ(grouped, 2);  // panda_link5 (12 spheres), panda_hand (18); the pen (9) has none
}

// The checker stores only the poses it reads (the pen's body, panda_link5's for its groups); links on
// other bodies are culled with the cube around their bounding sphere (verdicts: the FCL and
// brute-force tests here).
TEST(Robot, OnlyNeededPosesAreStored) {
  const CollisionModel cm(panda(), std::make_shared<const Environment>(), {pen()});
  const auto& R = cm.packed_robot();
  std::set<std::string> posed;
  for (const auto& L : R.links)
    if (L.posed) posed.insert(L.name);
  EXPECT_EQ(posed, (std::set<std::string>{"panda_link5", "panda_link7", "panda_hand", "panda_leftfinger", "panda_rightfinger", "pen"}));
  EXPECT_EQ(R.pose_bodies.size(), 2u);
  for (const auto& L : R.links)
    EXPECT_EQ(L.posed, std::find(R.pose_bodies.begin(), R.pose_bodies.end(), L.body) != R.pose_bodies.end()) << L.name;
}

// A link's bound with its centre on the segment between two of its spheres (the checker finds it from
// their world centres): it contains every sphere of the link at random configurations, and it is
// used for all Panda links (panda_link6's is 0.4 mm larger than its box-centred bound) and for the pen.
TEST(Robot, SegmentBoundsContainTheirLinks) {
  const auto m = panda();
  const CollisionModel cm(m, std::make_shared<const Environment>(), {pen()});
  const auto& R = cm.packed_robot();
  int segment = 0;
  for (const auto& L : R.links) {
    if (L.bound_a < 0) {
      ADD_FAILURE() << L.name << " has no segment bound";
      continue;
    }
    ++segment;
    EXPECT_TRUE(L.bound_a >= L.begin && L.bound_a < L.end && L.bound_b >= L.begin && L.bound_b < L.end) << L.name;
    EXPECT_TRUE(L.bound_w >= 0 && L.bound_w <= 1) << L.name;
  }
  EXPECT_EQ(segment, static_cast<int>(R.links.size()));
  double tightest = 1e9;
  for_random_world_spheres(cm, 11, 2000, [&](const std::vector<double>&, const std::vector<Vec3d>& c, const std::vector<double>& r) {
    for (const auto& L : R.links) {
      if (L.bound_a < 0) continue;
      const Vec3d centre = c[L.bound_b] + static_cast<double>(L.bound_w) * (c[L.bound_a] - c[L.bound_b]);
      for (int i = L.begin; i < L.end; ++i) {
        const Vec3d d = c[i] - centre;
        const double slack = L.radius - (std::sqrt(dot(d, d)) + r[i]);
        EXPECT_GE(slack, 0) << L.name << " sphere " << i - L.begin;
        tightest = std::min(tightest, slack);
      }
    }
  });
  EXPECT_LT(tightest, 1e-4);  // tight (a sphere touches each bound up to the padding)
}

// The bounding-sphere cull after the world box is skipped only for slender links: the pen (its
// bounding sphere 42 times its box's volume), not Panda's links (at most 2.9). MazeWithPen below
// checks the verdicts on the path without it against FCL.
TEST(Robot, OnlySlenderLinksSkipTheBallCull) {
  const CollisionModel cm(panda(), std::make_shared<const Environment>(), {pen()});
  for (const auto& L : cm.packed_robot().links) {
    const double ratio = 4.0 / 3.0 * std::numbers::pi * std::pow(L.radius, 3) / (8.0 * L.bh[0] * L.bh[1] * L.bh[2]);
    EXPECT_EQ(L.ball_cull, !L.attachment) << L.name << " sphere / box volume " << ratio;
    EXPECT_EQ(L.ball_cull, ratio <= 4.0) << L.name << " sphere / box volume " << ratio;
  }
}

// The environment cull: each link's world box (body-frame box bc/bh placed, half extents
// |rotation| * bh) contains its spheres at random configurations; every packed obstacle box contains
// the obstacle's bounds and every BVH node box its obstacles. A box without the radii (or a wrong
// rotation) fails.
TEST(Robot, CullBoxesContainWhatTheyCull) {
  const auto m = panda();
  const std::string f = shared_dir() + "/benchmarks/mcvamp/maze_scene.json";
  const auto env = std::make_shared<const Environment>(load_scene_file(f));
  const CollisionModel cm(m, env, load_scene_attachments(f, *m));
  const auto& R = cm.packed_robot();
  KinematicsData<double> d(*m);
  double tightest = 1e9;
  for_random_world_spheres(cm, 5, 2000, [&](const std::vector<double>& q, const std::vector<Vec3d>& c, const std::vector<double>& r) {
    forward_kinematics(*m, q.data(), d);
    for (const auto& L : R.links) {
      const Transformd& T = d.body_pose[L.body];
      const Vec3d bc = apply(T, Vec3d{L.bc[0], L.bc[1], L.bc[2]});
      const double centre[3] = {bc.x, bc.y, bc.z};
      for (int k = 0; k < 3; ++k) {
        const double half = std::abs(T.r[3 * k]) * L.bh[0] + std::abs(T.r[3 * k + 1]) * L.bh[1] + std::abs(T.r[3 * k + 2]) * L.bh[2];
        for (int i = L.begin; i < L.end; ++i) {
          const double p[3] = {c[i].x, c[i].y, c[i].z};
          const double slack = half - (std::abs(p[k] - centre[k]) + r[i]);
          EXPECT_GE(slack, 0) << L.name << " sphere " << i - L.begin << " axis " << k;
          tightest = std::min(tightest, slack);
        }
      }
    }
  });
  EXPECT_LT(tightest, 1e-3);  // the boxes are tight somewhere (not trivially huge)
  const auto& E = cm.packed_environment();
  for (const auto& o : E.obstacles) {
    Vec3d lo, hi;
    env->obstacles()[o.source].bounds(lo, hi);
    const double l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z};
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(o.lo[k], l[k]);
      EXPECT_GE(o.hi[k], h[k]);
    }
  }
  for (std::size_t ni = 0; ni < E.nodes.size(); ++ni) {
    const auto& n = E.nodes[ni];
    if (n.count == 0) continue;
    for (int k = n.first; k < n.first + n.count; ++k) {
      Vec3d lo, hi;
      env->obstacles()[E.obstacles[k].source].bounds(lo, hi);
      const double l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z};
      for (int a = 0; a < 3; ++a) {
        EXPECT_LE(n.lo[a], l[a]);
        EXPECT_GE(n.hi[a], h[a]);
      }
    }
  }
}

// The BVH with leaves sized by the cost model: every obstacle in exactly one leaf, every node's box
// (inner nodes too) containing the bounds of every obstacle below it, children in preorder, leaves
// of 1-16 obstacles; scattered small cubes get small leaves, the maze's walls (heaped over its
// plank) larger ones. EnvironmentAgreesWithFcl and MazeWithPenAgreesWithReferences check the
// verdicts over such trees against FCL.
TEST(Robot, BvhHoldsEveryObstacleOnce) {
  std::mt19937 rng(17);
  std::vector<std::pair<std::string, Environment>> scenes;
  for (int n : {1, 2, 3, 5, 10, 17, 40, 80, 200}) scenes.emplace_back("random " + std::to_string(n), random_scene(rng, n));
  {
    Environment cubes;  // 20 scattered small cubes, as in the microbenchmark
    std::uniform_real_distribution<double> x(-0.8, 0.8), z(0.0, 1.0), h(0.01, 0.03);
    for (int i = 0; i < 20; ++i) {
      const double e = h(rng);
      cubes.add_cuboid("cube" + std::to_string(i), {x(rng), x(rng), z(rng)}, {e, e, e});
    }
    scenes.emplace_back("cubes", cubes);
  }
  const std::string dir = shared_dir() + "/benchmarks/mcvamp/";
  scenes.emplace_back("maze", load_scene_file(dir + "maze_scene.json"));
  scenes.emplace_back("cage", load_scene_file(dir + "embedded_scenes.json#panda_sphere_cage"));
  for (const auto& scene : scenes) {
    const std::string& name = scene.first;  // a plain reference: Clang 14 cannot capture a structured binding
    const auto env = std::make_shared<const Environment>(scene.second);
    const CollisionModel cm(panda(), env);
    const auto& E = cm.packed_environment();
    ASSERT_EQ(E.obstacles.size(), env->size()) << name;
    std::vector<int> seen(env->size(), 0);
    int largest = 0, smallest = 1 << 30;
    // Walks the tree from node ni; returns the index after its subtree and collects its obstacles.
    std::function<int(int, std::vector<int>&)> walk = [&](int ni, std::vector<int>& below) -> int {
      const auto& n = E.nodes.at(ni);
      std::vector<int> mine;
      int next;
      if (n.count > 0) {
        EXPECT_LE(n.count, 16) << name;
        largest = std::max(largest, n.count);
        smallest = std::min(smallest, n.count);
        for (int k = n.first; k < n.first + n.count; ++k) {
          mine.push_back(E.obstacles.at(k).source);
          ++seen.at(E.obstacles[k].source);
        }
        next = ni + 1;
      } else {
        EXPECT_GT(n.right, ni + 1) << name;
        EXPECT_EQ(walk(ni + 1, mine), n.right) << name << ": the left subtree ends where the right child starts";
        next = walk(n.right, mine);
      }
      for (int o : mine) {
        Vec3d lo, hi;
        env->obstacles()[o].bounds(lo, hi);
        const double l[3] = {lo.x, lo.y, lo.z}, h[3] = {hi.x, hi.y, hi.z};
        for (int a = 0; a < 3; ++a) {
          EXPECT_LE(n.lo[a], l[a]) << name << " node " << ni;
          EXPECT_GE(n.hi[a], h[a]) << name << " node " << ni;
        }
      }
      below.insert(below.end(), mine.begin(), mine.end());
      return next;
    };
    std::vector<int> all;
    EXPECT_EQ(walk(0, all), static_cast<int>(E.nodes.size())) << name;
    for (int c : seen) EXPECT_EQ(c, 1) << name;
    std::cout << "[ bvh ] " << name << ": " << E.nodes.size() << " nodes, leaves of " << smallest << "-" << largest << " obstacles\n";
    if (name == "cubes") EXPECT_LE(largest, 5);
    if (name == "maze") EXPECT_GE(largest, 6);
  }
}

// The maze with the pen, self-collision on, at configurations around the 200 maze start/goal
// configurations (the pen among the walls: many obstacles per BVH leaf reach the pen's bound, the
// path that tests each sphere against the leaf's box first) and uniform ones. Reference: FCL for
// the environment and the pen against the links, a brute-force double check of every self pair.
// valid() is compared lane by lane, all_valid() (its early exit) with the batch verdict.
TYPED_TEST(Robot, MazeWithPenAgreesWithReferences) {
  using V = TypeParam;
  constexpr int W = simd::width<V>;
  const auto model = panda();
  const std::string dir = shared_dir() + "/benchmarks/mcvamp/";
  const auto env = std::make_shared<const Environment>(load_scene_file(dir + "maze_scene.json"));
  const auto atts = load_scene_attachments(dir + "maze_scene.json", *model);
  ASSERT_EQ(atts.size(), 1u);
  const CollisionModel cm(model, env, atts);
  CollisionScratch<V> scratch(cm);
  std::vector<std::shared_ptr<fcl::CollisionObjectd>> obs;
  for (const Obstacle& o : env->obstacles()) obs.push_back(fcl_object(o));
  std::vector<std::vector<double>> seeds;
  {
    std::ifstream in(dir + "maze_pen_problems.json");
    for (const auto& p : nlohmann::json::parse(in))
      for (const char* key : {"problem_start", "problem_end"}) seeds.push_back(p[key].get<std::vector<double>>());
  }
  std::mt19937 rng(23 + W);
  std::uniform_real_distribution<double> u(-1, 1);
  Tally tally;
  auto& [cases, in_band, colliding] = tally;
  int batches_mixed = 0;
  for (int batch = 0; batch < 2048 / W; ++batch) {
    std::vector<std::vector<double>> qs;
    for (int i = 0; i < W; ++i) {
      if (batch % 4 == 3) {
        qs.push_back(random_configuration(*model, rng));
        continue;
      }
      // Around a maze configuration, by up to 0.05, 0.1 or 0.2 rad per joint.
      const double spread = 0.05 * (1 << (batch % 3));
      auto q = seeds[rng() % seeds.size()];
      for (int j = 0; j < model->dof_count(); ++j)
        q[j] = static_cast<float>(std::clamp(q[j] + spread * u(rng), model->dofs[j].lower, model->dofs[j].upper));
      qs.push_back(q);
    }
    const auto q = pack_lanes<V>(qs);
    const std::uint32_t valid = simd::bits<V>(cm.valid(q.data(), scratch));
    bool all_ref = true, any_band = false, any_free = false;
    for (int i = 0; i < W; ++i) {
      int rc = 0;
      const auto spheres = world_spheres(*model, qs[i], &atts[0], &rc);
      int v = fcl_verdict(spheres, rc, obs, *env, *model);
      for (const auto& [a, b] : model->self_pairs) {
        const CollisionLink &la = model->collision_links[a], &lb = model->collision_links[b];
        for (int s = la.sphere_begin; s < la.sphere_end; ++s)
          for (int t = lb.sphere_begin; t < lb.sphere_end; ++t) {
            const Vec3d d = spheres[s].c - spheres[t].c;
            const double gap = std::sqrt(dot(d, d)) - spheres[s].r - spheres[t].r;
            if (std::abs(gap) < kBand) v = -1;
            if (gap < 0 && v == 0) v = 1;
          }
      }
      if (!tally.add(v, any_band, all_ref)) continue;
      any_free = any_free || v == 0;
      EXPECT_EQ(v == 0, bool((valid >> i) & 1u)) << "batch " << batch << " lane " << i;
    }
    batches_mixed += any_free && !all_ref;
    if (!any_band) EXPECT_EQ(cm.all_valid(q.data(), scratch), all_ref) << "batch " << batch;
  }
  std::cout << "[ lanes " << W << " ] maze with pen: " << cases << " configurations, " << colliding << " colliding, " << in_band
            << " within the band\n";
  EXPECT_GT(colliding, cases / 5);
  EXPECT_LT(colliding, cases * 4 / 5);
  if (W > 1) EXPECT_GT(batches_mixed, 2048 / W / 4);
}

// The sphere pairs the checker tests (candidate, partner), as unordered pairs (smaller index first):
// a pair's layout may take either link's spheres as the candidates.
std::set<std::pair<int, int>> kept_sphere_pairs(const collision::PackedRobot& R) {
  std::set<std::pair<int, int>> kept;
  for (const auto& P : R.pairs)
    for (int c = P.begin; c < P.end; ++c)
      for (int k = R.candidates[c].begin; k < R.candidates[c].end; ++k) {
        const int i = R.candidates[c].sphere, j = R.partners[k];
        kept.insert({std::min(i, j), std::max(i, j)});
      }
  return kept;
}

// Each link pair's layout (which link gives the candidates, chosen by expected cost): candidates
// lie in link a, their partners in link b, the link pair is one of the checked pairs (either order),
// no sphere pair is tested twice, and with the maze's pen some pair has a robot link's spheres as
// the candidates against the pen (the choice made for speed; the verdicts are compared with brute
// force in the tests around it and in NearContactAgreesWithBruteForce).
TEST(Robot, PairLayoutsTestEverySpherePairOnce) {
  const auto m = panda();
  const std::string f = shared_dir() + "/benchmarks/mcvamp/maze_scene.json";
  const CollisionModel cm(m, std::make_shared<const Environment>(), load_scene_attachments(f, *m));
  const auto& R = cm.packed_robot();
  std::set<std::pair<int, int>> checked;
  for (const auto* pairs : {&R.self_pairs, &R.attach_pairs})
    for (const auto& [a, b] : *pairs) checked.insert({std::min(a, b), std::max(a, b)});
  std::size_t tested = 0;
  int robot_candidates_against_attachment = 0;
  for (const auto& P : R.pairs) {
    EXPECT_TRUE(checked.count({std::min(P.a, P.b), std::max(P.a, P.b)})) << P.a << " " << P.b;
    const auto &A = R.links[P.a], &B = R.links[P.b];
    robot_candidates_against_attachment += !A.attachment && B.attachment;
    for (int c = P.begin; c < P.end; ++c) {
      const auto& C = R.candidates[c];
      EXPECT_GE(C.sphere, A.begin);
      EXPECT_LT(C.sphere, A.end);
      const float cr = R.r[C.sphere] + B.radius;
      EXPECT_EQ(C.rr, cr * cr);
      for (int k = C.begin; k < C.end; ++k) {
        EXPECT_GE(R.partners[k], B.begin);
        EXPECT_LT(R.partners[k], B.end);
        const float pr = R.r[C.sphere] + R.r[R.partners[k]];
        EXPECT_EQ(R.partner_rr[k], pr * pr);
        ++tested;
      }
    }
  }
  EXPECT_EQ(kept_sphere_pairs(R).size(), tested);
  EXPECT_GT(robot_candidates_against_attachment, 0);
}

// Configurations on the boundary between colliding and free (bisected between a colliding and a
// free configuration along the straight segment, 24 steps): the maze's pen and the robot, no
// obstacles, against a brute-force double check of every self and pen pair (links on the pen's body
// skipped, as the checker does), lanes within the band skipped.
TYPED_TEST(Robot, NearContactAgreesWithBruteForce) {
  using V = TypeParam;
  constexpr int W = simd::width<V>;
  const auto model = panda();
  const std::string f = shared_dir() + "/benchmarks/mcvamp/maze_scene.json";
  const auto atts = load_scene_attachments(f, *model);
  ASSERT_EQ(atts.size(), 1u);
  const CollisionModel cm(model, std::make_shared<const Environment>(), atts);
  CollisionScratch<V> scratch(cm);
  const int pen_body = model->frames[model->frame_index(atts[0].frame)].body;
  // +1 colliding, 0 free, -1 within the band.
  auto reference = [&](const std::vector<double>& q) {
    int rc = 0;
    const auto sp = world_spheres(*model, q, &atts[0], &rc);
    bool hit = false, band = false;
    auto gap = [&](int s, int t) {
      const Vec3d d = sp[s].c - sp[t].c;
      const double g = std::sqrt(dot(d, d)) - sp[s].r - sp[t].r;
      hit = hit || g < 0;
      band = band || std::abs(g) < kBand;
    };
    for (const auto& [a, b] : model->self_pairs) {
      const CollisionLink &la = model->collision_links[a], &lb = model->collision_links[b];
      for (int s = la.sphere_begin; s < la.sphere_end; ++s)
        for (int t = lb.sphere_begin; t < lb.sphere_end; ++t) gap(s, t);
    }
    const auto& touch = atts[0].touch_links;
    for (int s = rc; s < static_cast<int>(sp.size()); ++s)
      for (int t = 0; t < rc; ++t)
        if (sp[t].body != pen_body && std::find(touch.begin(), touch.end(), sp[t].link) == touch.end()) gap(s, t);
    return band ? -1 : hit ? 1 : 0;
  };
  std::mt19937 rng(31 + W);
  std::vector<std::vector<double>> near;
  int tries = 0;
  while (near.size() < 1024 && tries++ < 100000) {
    auto a = random_configuration(*model, rng), b = random_configuration(*model, rng);
    const int ra = reference(a), rb = reference(b);
    if (ra < 0 || rb < 0 || ra == rb) continue;
    if (ra == 1) std::swap(a, b);  // a free, b colliding
    for (int step = 0; step < 24; ++step) {
      std::vector<double> mid(a.size());
      for (std::size_t j = 0; j < a.size(); ++j) mid[j] = static_cast<float>(0.5 * (a[j] + b[j]));
      const int rm = reference(mid);
      if (rm < 0) break;
      (rm == 1 ? b : a) = mid;
    }
    near.push_back(a);
    near.push_back(b);
  }
  ASSERT_EQ(near.size(), 1024u);
  int cases = 0, colliding = 0, in_band = 0;
  for (std::size_t first = 0; first + W <= near.size(); first += W) {
    const std::vector<std::vector<double>> qs(near.begin() + first, near.begin() + first + W);
    const auto q = pack_lanes<V>(qs);
    const std::uint32_t valid = simd::bits<V>(cm.valid(q.data(), scratch));
    for (int i = 0; i < W; ++i) {
      const int v = reference(qs[i]);
      ++cases;
      if (v < 0) {
        ++in_band;
        continue;
      }
      colliding += v;
      EXPECT_EQ(v == 0, bool((valid >> i) & 1u)) << "configuration " << first + i;
    }
  }
  std::cout << "[ lanes " << W << " ] near contact: " << cases << " configurations, " << colliding << " colliding, " << in_band
            << " within the band\n";
  EXPECT_GT(colliding, cases / 4);
  EXPECT_LT(colliding, cases * 3 / 4);
}

// The checker drops the sphere pairs of checked link pairs that its reach analysis proves can never
// touch within the joint limits. Sample configurations biased to the limits (where links fold
// closest): no dropped pair may ever overlap, and the analysis must drop something.
TEST(Robot, DroppedSpherePairsNeverTouch) {
  const auto model = panda();
  const Attachment att = pen();
  const CollisionModel cm(model, std::make_shared<const Environment>(), {att});
  const auto& R = cm.packed_robot();
  const std::set<std::pair<int, int>> kept = kept_sphere_pairs(R);
  std::vector<std::pair<int, int>> dropped;
  for (const auto* pairs : {&R.self_pairs, &R.attach_pairs})
    for (const auto& [a, b] : *pairs)
      for (int i = R.links[a].begin; i < R.links[a].end; ++i)
        for (int j = R.links[b].begin; j < R.links[b].end; ++j)
          if (!kept.count({std::min(i, j), std::max(i, j)})) dropped.emplace_back(i, j);
  ASSERT_GT(dropped.size(), 100u);
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> pick(0, 2);
  double closest = 1e9;
  for (int n = 0; n < 100000; ++n) {
    std::vector<double> q = random_configuration(*model, rng);
    for (int j = 0; j < model->dof_count(); ++j) {
      const int p = pick(rng);
      if (p == 0) q[j] = model->dofs[j].lower;
      if (p == 1) q[j] = model->dofs[j].upper;
    }
    int rc = 0;
    const auto spheres = world_spheres(*model, q, &att, &rc);
    for (const auto& [i, j] : dropped) {
      const Vec3d d = spheres[i].c - spheres[j].c;
      closest = std::min(closest, std::sqrt(dot(d, d)) - spheres[i].r - spheres[j].r);
    }
  }
  std::cout << "[ pruning ] " << dropped.size() << " dropped sphere pairs, " << kept.size() << " kept; closest dropped gap " << closest
            << " m\n";
  EXPECT_GT(closest, 0.0);
}

// Links whose relative pose depends on joints 6 and 7 alone (panda_link5 against panda_link7, the
// hand and the pen on it): on a grid over both joints' ranges (limits included) no sphere pair the
// reach analysis dropped comes within touching distance, and the analysis (its per-box bound on how
// far the joints move a point) is tight enough to drop most of link5 / link7's pairs, which come
// within millimetres of each other at joint 6's lower limit.
TEST(Robot, TwoJointPairsDroppedOnlyIfApartOnAGrid) {
  const auto model = panda();
  const Attachment att = pen();
  const CollisionModel cm(model, std::make_shared<const Environment>(), {att});
  const auto& R = cm.packed_robot();
  const std::set<std::pair<int, int>> kept = kept_sphere_pairs(R);
  auto link = [&](const std::string& name) {
    for (std::size_t l = 0; l < R.links.size(); ++l)
      if (R.links[l].name == name) return static_cast<int>(l);
    return -1;
  };
  const int l5 = link("panda_link5");
  ASSERT_GE(l5, 0);
  std::vector<std::pair<int, int>> dropped;
  int kept_l5_l7 = 0, all_l5_l7 = 0;
  for (const char* other : {"panda_link7", "panda_hand", "pen"}) {
    const int b = link(other);
    ASSERT_GE(b, 0) << other;
    for (int i = R.links[l5].begin; i < R.links[l5].end; ++i)
      for (int j = R.links[b].begin; j < R.links[b].end; ++j) {
        const bool k = kept.count({std::min(i, j), std::max(i, j)}) > 0;
        if (!k) dropped.emplace_back(i, j);
        if (std::string(other) == "panda_link7") kept_l5_l7 += k, ++all_l5_l7;
      }
  }
  EXPECT_EQ(all_l5_l7, 60);
  EXPECT_LE(kept_l5_l7, 6);  // 14 with the earlier global bound (a joint's lever from the link origin)
  const Dof &j6 = model->dofs[5], &j7 = model->dofs[6];
  std::vector<double> q(model->dof_count(), 0.0);
  for (int j = 7; j < model->dof_count(); ++j) q[j] = 0.5 * (model->dofs[j].lower + model->dofs[j].upper);  // fingers
  double closest = 1e9;
  constexpr int kSteps = 240;
  for (int a = 0; a <= kSteps; ++a)
    for (int c = 0; c <= kSteps; ++c) {
      q[5] = j6.lower + (j6.upper - j6.lower) * a / kSteps;
      q[6] = j7.lower + (j7.upper - j7.lower) * c / kSteps;
      int rc = 0;
      const auto spheres = world_spheres(*model, q, &att, &rc);
      for (const auto& [i, j] : dropped) {
        const Vec3d d = spheres[i].c - spheres[j].c;
        closest = std::min(closest, std::sqrt(dot(d, d)) - spheres[i].r - spheres[j].r);
      }
    }
  std::cout << "[ pruning ] joints 6-7: " << dropped.size() << " dropped sphere pairs, link5 / link7 keeps " << kept_l5_l7 << " of "
            << all_l5_l7 << "; closest dropped gap on the grid " << closest << " m\n";
  EXPECT_GT(closest, 0.0);
}

// Attachment spheres are placed with only the body-frame coordinates some sphere of the attachment
// uses (the pen: z only): the centres equal the full placement (apply) bit for bit, on every lane.
TYPED_TEST(Robot, AttachmentCentresEqualTheFullPlacement) {
  using V = TypeParam;
  constexpr int W = simd::width<V>;
  const auto model = panda();
  Attachment tilted;  // spheres off the axis: every term
  tilted.name = "tilted";
  tilted.frame = "panda_link4";
  tilted.offset.p = {0.01, -0.02, 0.03};
  tilted.spheres = {{{0.05, 0.0, 0.0}, 0.01}, {{0.0, 0.04, 0.01}, 0.02}};
  Attachment flat;  // x and y only in the frame of panda_link7's body
  flat.name = "flat";
  flat.frame = "panda_link7";
  flat.spheres = {{{0.1, 0.0, 0.0}, 0.01}, {{0.0, -0.1, 0.0}, 0.01}, {{0.07, 0.07, 0.0}, 0.01}};
  const CollisionModel cm(model, std::make_shared<const Environment>(), {pen(), tilted, flat}, false);
  const auto& R = cm.packed_robot();
  std::map<std::string, int> axes;
  for (const auto& L : R.links)
    if (L.attachment) axes[L.name] = L.axes;
  EXPECT_EQ(axes["pen"], 4);
  EXPECT_EQ(axes["tilted"], 7);
  EXPECT_EQ(axes["flat"], 3);
  CollisionScratch<V> s(cm);
  std::mt19937 rng(23 + W);
  for (int batch = 0; batch < 8; ++batch) {
    std::vector<std::vector<double>> qs;
    for (int i = 0; i < W; ++i) qs.push_back(random_configuration(*model, rng));
    const auto q = pack_lanes<V>(qs);
    cm.valid(q.data(), s);
    for (const auto& L : R.links) {
      if (!L.attachment) continue;
      for (int i = L.begin; i < L.end; ++i) {
        const Vec3<V> c = apply(s.kin.body_pose[L.body], Vec3<V>{V(R.x[i]), V(R.y[i]), V(R.z[i])});
        EXPECT_EQ(simd::bits<V>(c.x == s.kin.sx[i]), simd::bits<V>(simd::mask_true<V>())) << L.name << " sphere " << i;
        EXPECT_EQ(simd::bits<V>(c.y == s.kin.sy[i]), simd::bits<V>(simd::mask_true<V>())) << L.name << " sphere " << i;
        EXPECT_EQ(simd::bits<V>(c.z == s.kin.sz[i]), simd::bits<V>(simd::mask_true<V>())) << L.name << " sphere " << i;
      }
    }
  }
}

// The reach analysis is memoised process-wide by everything it reads: another load of the same
// robot gets the same pairs, and a robot with other joint limits gets its own analysis.
TEST(Robot, PairAnalysisCacheKeepsRobotsApart) {
  const auto env = std::make_shared<const Environment>();
  auto lists = [](const CollisionModel& cm) { return kept_sphere_pairs(cm.packed_robot()); };
  const auto full = lists(CollisionModel(panda(), env, {pen()}));
  Model narrow = *panda();
  narrow.dofs[5].lower = 1.5;  // joint 6 nearly fixed: link 5 and the hand stay apart
  narrow.dofs[5].upper = 1.51;
  const auto few = lists(CollisionModel(std::make_shared<const Model>(narrow), env, {pen()}));
  EXPECT_LT(few.size(), full.size());
  for (const auto& p : few) EXPECT_TRUE(full.count(p)) << p.first << " " << p.second;
  const auto again = lists(CollisionModel(std::make_shared<const Model>(*panda()), env, {pen()}));
  EXPECT_EQ(again, full);
}

// A configuration with the hand pointing down over the table area (found once, deterministic).
std::vector<double> hand_down() { return {0.0, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785}; }

TYPED_TEST(Robot, PenHitsWallAndWithAttachmentsDoesNotChangeTheOriginal) {
  using V = TypeParam;
  const auto model = panda();
  const auto q0 = hand_down();
  int rc = 0;
  const Attachment att = pen();
  const auto spheres = world_spheres(*model, q0, &att, &rc);
  // A thin wall through the pen's tip sphere, below the hand and fingers.
  const Vec3d tip = spheres.back().c;
  auto env = std::make_shared<Environment>();
  env->add_cuboid("wall", tip, {0.1, 0.1, 0.005});
  for (int i = 0; i < rc; ++i) ASSERT_GT(env->obstacles()[0].clearance(spheres[i].c, spheres[i].r), 0.005) << spheres[i].link;

  const CollisionModel bare(model, env);
  const CollisionModel held = bare.with_attachments({att});
  std::vector<std::vector<double>> qs{q0};
  const auto q = pack_lanes<V>(qs);
  CollisionScratch<V> s1(bare), s2(held);
  EXPECT_TRUE(bare.all_valid(q.data(), s1));
  EXPECT_FALSE(held.all_valid(q.data(), s2));
  EXPECT_EQ(simd::bits<V>(held.valid(q.data(), s2)), 0u);
  // The original is unchanged (and one scratch serves both models).
  EXPECT_TRUE(bare.attachments().empty());
  EXPECT_TRUE(bare.all_valid(q.data(), s2));
  const auto r = held.explain(q0);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, CollisionReport::Kind::Environment);
  EXPECT_EQ(r->link, "pen");
  EXPECT_TRUE(r->link_is_attachment);
  EXPECT_EQ(r->other, "wall");
  EXPECT_NE(r->message.find("pen"), std::string::npos);
  EXPECT_NE(r->message.find("wall"), std::string::npos);
  EXPECT_FALSE(bare.explain(q0));
}

// A scratch made for a model with fewer spheres and links (no attachment) refits itself when it is
// used with one that has more (and again when the model changes back): the same verdicts as
// scratches made for each model.
TYPED_TEST(Robot, OneScratchRefitsForAnotherModel) {
  using V = TypeParam;
  constexpr int W = simd::width<V>;
  const auto model = panda();
  std::mt19937 rng(31 + W);
  const auto env = std::make_shared<const Environment>(random_scene(rng, 12));
  const CollisionModel bare(model, env);
  const CollisionModel held = bare.with_attachments({pen()});
  CollisionScratch<V> shared(bare), own_bare(bare), own_held(held);
  for (int batch = 0; batch < 16; ++batch) {
    std::vector<std::vector<double>> qs;
    for (int i = 0; i < W; ++i) qs.push_back(random_configuration(*model, rng));
    const auto q = pack_lanes<V>(qs);
    const CollisionModel& cm = batch % 2 == 0 ? held : bare;
    CollisionScratch<V>& own = batch % 2 == 0 ? own_held : own_bare;
    EXPECT_EQ(simd::bits<V>(cm.valid(q.data(), shared)), simd::bits<V>(cm.valid(q.data(), own))) << "batch " << batch;
    EXPECT_EQ(shared.kin.sx.size(), cm.packed_robot().x.size());
    EXPECT_EQ(shared.lx.size(), cm.packed_robot().links.size());
  }
}

TYPED_TEST(Robot, AttachmentTouchLinks) {
  using V = TypeParam;
  const auto model = panda();
  const auto q0 = hand_down();
  KinematicsData<double> d(*model);
  forward_kinematics(*model, q0.data(), d);
  // A ball fixed to panda_link6 that, at q0, sits on the first sphere of panda_hand (body 7).
  const CollisionLink& hand = model->collision_links[model->collision_link_index("panda_hand")];
  const Sphere& hs = model->spheres[hand.sphere_begin];
  const Vec3d world = apply(d.body_pose[hs.body], hs.centre);
  const int f6 = model->frame_index("panda_link6");
  const Vec3d local = apply(inverse(frame_pose(*model, d, f6)), world);
  Attachment a;
  a.name = "blob";
  a.frame = "panda_link6";
  a.spheres = {{local, 0.01}};
  const CollisionModel none(model, std::make_shared<const Environment>());
  const CollisionModel cm = none.with_attachments({a});
  CollisionScratch<V> s(cm);
  std::vector<std::vector<double>> qs{q0};
  const auto q = pack_lanes<V>(qs);
  ASSERT_TRUE(none.all_valid(q.data(), s));
  EXPECT_FALSE(cm.all_valid(q.data(), s));
  const auto r = cm.explain(q0);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, CollisionReport::Kind::SelfCollision);
  EXPECT_EQ(r->link, "blob");
  EXPECT_EQ(r->other, "panda_hand");
  // Declaring the links it touches (every link of body 7 within reach) makes it valid.
  a.touch_links = {"panda_hand", "panda_link7", "panda_leftfinger", "panda_rightfinger"};
  const CollisionModel touching = none.with_attachments({a});
  EXPECT_TRUE(touching.all_valid(q.data(), s)) << touching.explain(q0)->message;
  EXPECT_FALSE(touching.explain(q0));
  // On the hand's own body the same ball is never checked against the hand.
  Attachment b;
  b.name = "in_hand";
  b.frame = "panda_hand";
  b.spheres = {{hs.centre, 0.05}};
  const auto& hf = model->frames[model->frame_index("panda_hand")];
  b.spheres = {{apply(inverse(hf.offset), hs.centre), 0.05}};
  EXPECT_TRUE(none.with_attachments({b}).all_valid(q.data(), s));
}

TEST(Robot, AttachmentErrorsNameTheAttachment) {
  const auto model = panda();
  const CollisionModel cm(model, std::make_shared<const Environment>());
  Attachment a = pen();
  a.frame = "no_such_frame";
  try {
    (void)cm.with_attachments({a});
    FAIL() << "unknown frame accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("pen"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no_such_frame"), std::string::npos) << e.what();
  }
  a = pen();
  a.spheres[3].second = -0.1;
  EXPECT_THROW((void)cm.with_attachments({a}), Error);
  a = pen();
  a.touch_links = {"panda_nose"};
  try {
    (void)cm.with_attachments({a});
    FAIL() << "unknown touch link accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("panda_nose"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)cm.with_attachments({pen(), pen()}), Error);  // duplicate name
}

TYPED_TEST(Robot, JointLimitsPerLane) {
  using V = TypeParam;
  constexpr int W = simd::width<V>;
  const auto model = panda();
  const CollisionModel cm(model, std::make_shared<const Environment>(), {}, false);
  CollisionScratch<V> s(cm);
  const auto q0 = hand_down();
  ASSERT_FALSE(cm.explain(q0));
  for (int j = 0; j < model->dof_count(); ++j) {
    for (int side = 0; side < 2; ++side) {
      std::vector<std::vector<double>> qs(W, q0);
      // Odd lanes go 1 mrad beyond the limit.
      for (int i = 1; i < W; i += 2) qs[i][j] = side ? model->dofs[j].upper + 1e-3 : model->dofs[j].lower - 1e-3;
      if (W == 1) qs[0][j] = side ? model->dofs[j].upper + 1e-3 : model->dofs[j].lower - 1e-3;
      const auto q = pack_lanes<V>(qs);
      std::uint32_t expect = 0;
      for (int i = 0; i < W; i += 2) expect |= 1u << i;
      if (W == 1) expect = 0;
      EXPECT_EQ(simd::bits<V>(cm.valid(q.data(), s)), expect) << "joint " << j;
      const auto r = cm.explain(qs[W == 1 ? 0 : 1]);
      ASSERT_TRUE(r);
      EXPECT_EQ(r->kind, CollisionReport::Kind::JointLimit);
      EXPECT_EQ(r->joint, j);
      EXPECT_NE(r->message.find(model->dofs[j].name), std::string::npos);
    }
  }
  // Exactly at the limits is valid.
  std::vector<double> lo, hi;
  for (const Dof& d : model->dofs) lo.push_back(d.lower), hi.push_back(d.upper);
  EXPECT_FALSE(cm.explain(lo) && cm.explain(lo)->kind == CollisionReport::Kind::JointLimit);
  std::vector<std::vector<double>> qs{lo};
  auto q = pack_lanes<V>(qs);
  EXPECT_TRUE(cm.all_valid(q.data(), s));
  qs = {hi};
  q = pack_lanes<V>(qs);
  EXPECT_TRUE(cm.all_valid(q.data(), s));
  EXPECT_THROW(cm.explain(std::vector<double>(3, 0.0)), Error);
}

// Dense scalar reference for an edge: the float one-lane checker at the same points motion_valid
// must visit (i / n, i = 1..n-1, n = ceil(length / resolution)).
bool reference_edge(const CollisionModel& cm, const std::vector<float>& a, const std::vector<float>& b, float res) {
  CollisionScratch<float> s(cm);
  double len2 = 0;
  for (std::size_t j = 0; j < a.size(); ++j) len2 += double(b[j] - a[j]) * double(b[j] - a[j]);
  const int n = std::max(1, static_cast<int>(std::ceil(std::sqrt(len2) / res)));
  std::vector<float> q(a.size());
  for (int i = 1; i < n; ++i) {
    const float t = static_cast<float>(i) * (1.0f / static_cast<float>(n));
    for (std::size_t j = 0; j < a.size(); ++j) q[j] = std::fma(t, b[j] - a[j], a[j]);
    if (!cm.all_valid(q.data(), s)) return false;
  }
  return true;
}

TYPED_TEST(Robot, MotionValidation) {
  using V = TypeParam;
  const auto model = panda();
  const int nd = model->dof_count();
  // A wall in front of the robot; a sweep of joint 1 carries the arm through it.
  auto env = std::make_shared<Environment>();
  env->add_cuboid("wall", {0.5, 0.0, 0.5}, {0.02, 0.08, 0.6});
  const CollisionModel cm(model, env);
  CollisionScratch<V> s(cm);
  std::vector<float> a{-1.0f, 0.3f, 0.0f, -1.5f, 0.0f, 1.8f, 0.785f}, b = a;
  b[0] = 1.0f;
  ASSERT_FALSE(cm.explain(std::vector<double>(a.begin(), a.end())));
  ASSERT_FALSE(cm.explain(std::vector<double>(b.begin(), b.end())));
  {
    std::vector<double> mid(a.begin(), a.end());
    mid[0] = 0;
    ASSERT_TRUE(cm.explain(mid));  // the middle of the edge is in the wall
  }
  EXPECT_FALSE(cm.motion_valid(a.data(), b.data(), 0.01f, s));
  EXPECT_FALSE(reference_edge(cm, a, b, 0.01f));
  // A free edge on the far side of the robot.
  std::vector<float> c{2.0f, 0.3f, 0.0f, -1.5f, 0.0f, 1.8f, 0.785f}, e = c;
  e[0] = 2.8f;
  EXPECT_TRUE(reference_edge(cm, c, e, 0.001f));
  EXPECT_TRUE(cm.motion_valid(c.data(), e.data(), 1.0f / 64, s));
  EXPECT_TRUE(cm.motion_valid(c.data(), e.data(), 1.0f / 64, s, true));
  // Endpoints: checked only on request.
  std::vector<float> in_wall = a;
  in_wall[0] = 0.0f;
  std::vector<float> near = in_wall;
  near[0] = 0.0f + 1e-4f;
  EXPECT_TRUE(cm.motion_valid(in_wall.data(), near.data(), 0.01f, s));
  EXPECT_FALSE(cm.motion_valid(in_wall.data(), near.data(), 0.01f, s, true));
  EXPECT_FALSE(cm.motion_valid(near.data(), in_wall.data(), 0.01f, s, true));

  // Resolution respected: random edges in a cluttered scene agree with the reference points.
  std::mt19937 rng(21);
  const auto clutter = std::make_shared<const Environment>(random_scene(rng, 12));
  const CollisionModel cc(model, clutter);
  CollisionScratch<V> sc(cc);
  int rejected = 0, edges = 0;
  for (int k = 0; k < 150; ++k) {
    const auto qa = random_configuration(*model, rng), qb = random_configuration(*model, rng);
    std::vector<float> fa(qa.begin(), qa.end()), fb(qb.begin(), qb.end());
    for (int j = 0; j < nd; ++j) fb[j] = fa[j] + 0.15f * (fb[j] - fa[j]);  // short edges: both outcomes occur
    const float res = k % 2 ? 0.05f : 0.01f;
    const bool ref = reference_edge(cc, fa, fb, res);
    EXPECT_EQ(cc.motion_valid(fa.data(), fb.data(), res, sc), ref) << "edge " << k;
    rejected += !ref;
    ++edges;
  }
  EXPECT_GT(rejected, 10);
  EXPECT_LT(rejected, edges - 10);
}

// A float "valid" must hold in double: a sphere obstacle placed to overlap one robot sphere by
// 2e-8 m (in double) is always reported, although that is below float rounding of the FK.
TYPED_TEST(Robot, FloatValidIsValidInDouble) {
  using V = TypeParam;
  const auto model = panda();
  std::mt19937 rng(91);
  const CollisionModel bare(model, std::make_shared<const Environment>(), {}, false);
  std::vector<Vec3d> centres;
  std::vector<double> radii;
  int missed = 0;
  const int trials = 300;
  for (int t = 0; t < trials; ++t) {
    auto q = random_configuration(*model, rng);
    for (double& x : q) x = static_cast<float>(x);  // the configuration both precisions see
    bare.world_spheres(q, centres, radii);
    const int k = std::uniform_int_distribution<int>(0, static_cast<int>(radii.size()) - 1)(rng);
    const Vec3d u = random_vec(rng, {-1, -1, -1}, {1, 1, 1});
    const double n = std::sqrt(u.x * u.x + u.y * u.y + u.z * u.z);
    const double r = 0.05, d = radii[k] + r - 2e-8;
    const Vec3d c{centres[k].x + d * u.x / n, centres[k].y + d * u.y / n, centres[k].z + d * u.z / n};
    auto env = std::make_shared<Environment>();
    env->add_sphere("probe", c, r);
    const CollisionModel cm(model, env, {}, false);
    ASSERT_TRUE(cm.explain(q).has_value()) << "trial " << t;  // double sees the overlap
    CollisionScratch<V> scratch(cm);
    const auto lanes = pack_lanes<V>({q});
    missed += simd::bits<V>(cm.valid(lanes.data(), scratch)) != 0;
  }
  EXPECT_EQ(missed, 0) << "of " << trials << " overlaps of 2e-8 m";
}

}  // namespace
}  // namespace vcmp::testing
