// Link poses, frame Jacobians and sphere centres against KDL (kdl_parser tree of the same URDF),
// on 1008 random configurations per robot, at every lane width (16, 8, float, double).
// KDL turns a floating joint into a fixed one; we compose the base pose ourselves with KDL's own
// RPY convention, KDL::Rotation::RPY(roll, pitch, yaw) = Rz(yaw) Ry(pitch) Rx(roll).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <kdl/jntarray.hpp>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl/treejnttojacsolver.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <map>
#include <memory>
#include <set>

#include "reference.hpp"

namespace vcmp::test {
namespace {

constexpr int kConfigs = 1008;  // a multiple of kChunk
constexpr int kChunk = 16;

Transformd to_transform(const KDL::Frame& f) {
  Transformd t;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) t.r[3 * i + j] = f.M(i, j);
    t.p[i] = f.p(i);
  }
  return t;
}

/// KDL's view of one robot.
struct KdlReference {
  KDL::Tree tree;
  std::unique_ptr<KDL::TreeFkSolverPos_recursive> fk;
  std::unique_ptr<KDL::TreeJntToJacSolver> jac;
  std::map<std::string, int> kdl_index;  // joint name -> KDL q index
  std::vector<int> dof_of_kdl;           // KDL q index -> our dof
  std::string root;

  explicit KdlReference(const Robot& r) {
    if (!kdl_parser::treeFromString(without_geometry(r.urdf), tree)) throw std::runtime_error("kdl_parser failed on " + r.name);
    fk = std::make_unique<KDL::TreeFkSolverPos_recursive>(tree);
    jac = std::make_unique<KDL::TreeJntToJacSolver>(tree);
    root = tree.getRootSegment()->first;
    dof_of_kdl.assign(tree.getNrOfJoints(), -1);
    for (const auto& [name, el] : tree.getSegments()) {
      const KDL::Segment& seg = GetTreeElementSegment(el);
      if (seg.getJoint().getType() == KDL::Joint::None) continue;
      const int k = static_cast<int>(GetTreeElementQNr(el));
      dof_of_kdl[k] = r.model.dof_index(seg.getJoint().getName());
    }
  }

  KDL::JntArray joints(const std::vector<double>& q) const {
    KDL::JntArray a(tree.getNrOfJoints());
    for (unsigned k = 0; k < a.rows(); ++k) a(k) = q[dof_of_kdl[k]];
    return a;
  }
};

/// Index of the first floating-base coordinate (x), -1 without one.
int base_index(const Model& m) {
  for (int j = 0; j < m.dof_count(); ++j)
    if (m.dofs[j].name.size() > 5 && m.dofs[j].name.ends_with("_roll")) return j - 3;
  return -1;
}

/// Floating base pose from our six coordinates (x, y, z, roll, pitch, yaw).
KDL::Frame base_pose(const Robot& r, const std::vector<double>& q) {
  if (!r.floating) return KDL::Frame::Identity();
  const int i = base_index(r.model);
  return KDL::Frame(KDL::Rotation::RPY(q[i + 3], q[i + 4], q[i + 5]), KDL::Vector(q[i], q[i + 1], q[i + 2]));
}

struct Expected {
  std::vector<Transformd> pose;          // per frame, world
  std::vector<std::vector<double>> jac;  // per frame, 6 x dof row-major (tree joints; base columns are left 0)
  std::vector<Vec3d> sphere;             // per sphere, world
};

struct Errors {
  double pos = 0, rot = 0, jac = 0, sphere = 0;
  double fused = 0;        // forward_kinematics_spheres against the two-pass result
  double centres = 0;      // forward_kinematics_sphere_centres against the two-pass result
  double centres_kdl = 0;  // forward_kinematics_sphere_centres against KDL
  double chain = 0;        // forward_kinematics_chain (each frame's chain) against forward_kinematics
};

/// The non-constant bodies of frame f's chain, root first.
std::vector<int> chain_of(const Model& m, int f) {
  std::vector<int> bodies;
  for (int b = m.frames[f].body; b >= 0; b = m.bodies[b].parent) bodies.insert(bodies.begin(), b);
  return bodies;
}

Expected expected(const Robot& r, const KdlReference& ref, const std::vector<UrdfSphere>& spheres, const std::vector<double>& q) {
  const Model& m = r.model;
  const int nd = m.dof_count();
  const KDL::JntArray a = ref.joints(q);
  const KDL::Frame base = base_pose(r, q);
  Expected e;
  std::map<std::string, KDL::Frame> link;
  for (const Frame& f : m.frames) {
    KDL::Frame t;
    EXPECT_GE(ref.fk->JntToCart(a, t, f.name), 0) << f.name;
    if (f.name != ref.root) t = base * t;
    link[f.name] = t;
    e.pose.push_back(to_transform(t));
    KDL::Jacobian j(a.rows());
    EXPECT_GE(ref.jac->JntToJac(a, j, f.name), 0) << f.name;
    std::vector<double> J(6 * nd, 0.0);
    for (unsigned k = 0; k < a.rows(); ++k) {
      KDL::Twist c = j.getColumn(k);
      if (f.name != ref.root) c = base.M * c;  // rotate into the world; KDL's reference point is the frame origin
      for (int row = 0; row < 3; ++row) {
        J[row * nd + ref.dof_of_kdl[k]] = c.vel(row);
        J[(3 + row) * nd + ref.dof_of_kdl[k]] = c.rot(row);
      }
    }
    e.jac.push_back(std::move(J));
  }
  for (const UrdfSphere& s : spheres) {
    const KDL::Vector c = link.at(s.link) * KDL::Vector(s.xyz[0], s.xyz[1], s.xyz[2]);
    e.sphere.push_back({c.x(), c.y(), c.z()});
  }
  return e;
}

template <class V>
void compare(const Robot& r, const std::vector<std::vector<double>>& qs, std::size_t first, const std::vector<Expected>& exp,
             const std::vector<int>& sphere_order, Errors& err) {
  const Model& m = r.model;
  const int nd = m.dof_count();
  const int b = base_index(m);
  KinematicsData<V> d(m), fused(m), centres(m), chain(m);
  for (auto& t : centres.body_pose)  // poses it does not store must not be read: make them garbage
    if (!centres.steps[&t - centres.body_pose.data()].constant) t = lift<V>(Transformd{{7, 7, 7, 7, 7, 7, 7, 7, 7}, {7, 7, 7}});
  std::vector<V> J(6 * nd);
  for (std::size_t start = first; start < first + kChunk; start += simd::width<V>) {
    const std::vector<V> q = pack<V>(qs, start);
    forward_kinematics(m, q.data(), d);
    sphere_centres(m, d);
    forward_kinematics_spheres(m, q.data(), fused);           // one pass: must give the same numbers
    forward_kinematics_sphere_centres(m, q.data(), centres);  // sphere centres only: the same numbers too
    for (int b = 0; b < m.body_count(); ++b)
      for (int l = 0; l < simd::width<V>; ++l)
        for (int i = 0; i < 12; ++i) {
          const auto& x = i < 9 ? d.body_pose[b].r[i] : d.body_pose[b].p[i - 9];
          const auto& y = i < 9 ? fused.body_pose[b].r[i] : fused.body_pose[b].p[i - 9];
          err.fused = std::max(err.fused, static_cast<double>(std::abs(simd::lane(x, l) - simd::lane(y, l))));
        }
    for (int k = 0; k < m.sphere_count(); ++k)
      for (int l = 0; l < simd::width<V>; ++l)
        err.fused = std::max({err.fused, static_cast<double>(std::abs(simd::lane(d.sx[k], l) - simd::lane(fused.sx[k], l))),
                              static_cast<double>(std::abs(simd::lane(d.sy[k], l) - simd::lane(fused.sy[k], l))),
                              static_cast<double>(std::abs(simd::lane(d.sz[k], l) - simd::lane(fused.sz[k], l)))});
    for (int k = 0; k < m.sphere_count(); ++k)
      for (int l = 0; l < simd::width<V>; ++l)
        err.centres = std::max({err.centres, static_cast<double>(std::abs(simd::lane(d.sx[k], l) - simd::lane(centres.sx[k], l))),
                                static_cast<double>(std::abs(simd::lane(d.sy[k], l) - simd::lane(centres.sy[k], l))),
                                static_cast<double>(std::abs(simd::lane(d.sz[k], l) - simd::lane(centres.sz[k], l)))});
    // Each frame's chain alone (forward_kinematics_chain): the same numbers as forward_kinematics.
    for (int f = 0; f < static_cast<int>(m.frames.size()); ++f) {
      const std::vector<int> bodies = chain_of(m, f);
      for (std::size_t b = 0; b < chain.body_pose.size(); ++b)  // stale values must not be read: garbage
        if (!chain.steps[b].constant) chain.body_pose[b] = lift<V>(Transformd{{7, 7, 7, 7, 7, 7, 7, 7, 7}, {7, 7, 7}});
      forward_kinematics_chain(m, q.data(), chain, bodies);
      for (const int b : bodies)
        for (int i = 0; i < 12; ++i) {
          const auto& x = i < 9 ? d.body_pose[b].r[i] : d.body_pose[b].p[i - 9];
          const auto& y = i < 9 ? chain.body_pose[b].r[i] : chain.body_pose[b].p[i - 9];
          for (int l = 0; l < simd::width<V>; ++l)
            err.chain = std::max(err.chain, static_cast<double>(std::abs(simd::lane(x, l) - simd::lane(y, l))));
        }
    }
    for (int f = 0; f < static_cast<int>(m.frames.size()); ++f) {
      const Transform<V> t = frame_pose(m, d, f);
      frame_jacobian(m, d, f, J.data());
      for (int l = 0; l < simd::width<V>; ++l) {
        const Expected& e = exp[start + l - first];
        const auto [dp, dr] = pose_error(lane_pose(t, l), e.pose[f]);
        err.pos = std::max(err.pos, dp);
        err.rot = std::max(err.rot, dr);
        for (int row = 0; row < 6; ++row)
          for (int c = 0; c < nd; ++c) {
            if (b >= 0 && c >= b && c < b + 6) continue;  // base columns: checked by finite differences
            err.jac = std::max(err.jac, std::abs(simd::lane(J[row * nd + c], l) - e.jac[f][row * nd + c]));
          }
      }
    }
    for (int l = 0; l < simd::width<V>; ++l) {
      const Expected& e = exp[start + l - first];
      for (std::size_t s = 0; s < sphere_order.size(); ++s) {
        const int k = sphere_order[s];
        const Vec3d& c = e.sphere[s];
        err.sphere = std::max({err.sphere, std::abs(simd::lane(d.sx[k], l) - c.x), std::abs(simd::lane(d.sy[k], l) - c.y),
                               std::abs(simd::lane(d.sz[k], l) - c.z)});
        err.centres_kdl = std::max({err.centres_kdl, std::abs(simd::lane(centres.sx[k], l) - c.x),
                                    std::abs(simd::lane(centres.sy[k], l) - c.y), std::abs(simd::lane(centres.sz[k], l) - c.z)});
      }
    }
  }
}

class KdlTest : public ::testing::TestWithParam<std::string> {};

TEST_P(KdlTest, PosesJacobiansAndSpheresMatchKdlAtEveryLaneWidth) {
  const Robot r = make_robot(GetParam());
  const Model& m = r.model;
  ASSERT_GT(m.dof_count(), 0);
  const KdlReference ref(r);
  ASSERT_EQ(static_cast<int>(ref.tree.getNrOfJoints()) + (r.floating ? 6 : 0), m.dof_count());

  // Spheres as written in the URDF, matched to ours link by link, in file order.
  const std::vector<UrdfSphere> spheres = urdf_spheres(r.urdf);
  ASSERT_EQ(static_cast<int>(spheres.size()), m.sphere_count());
  std::vector<int> order;
  std::map<std::string, int> next;
  for (const UrdfSphere& s : spheres) {
    const int l = m.collision_link_index(s.link);
    ASSERT_GE(l, 0) << s.link;
    const int k = m.collision_links[l].sphere_begin + next[s.link]++;
    ASSERT_LT(k, m.collision_links[l].sphere_end);
    EXPECT_NEAR(m.spheres[k].radius, s.radius, 1e-12);
    order.push_back(k);
  }

  const auto qs = random_configurations(m, kConfigs, 11);
  Errors e16, e8, e1, ed;
  for (std::size_t first = 0; first < qs.size(); first += kChunk) {
    std::vector<Expected> exp;
    for (std::size_t i = first; i < first + kChunk; ++i) exp.push_back(expected(r, ref, spheres, qs[i]));
#if defined(__AVX512F__)
    compare<simd::Lanes<16>>(r, qs, first, exp, order, e16);
#endif
#if defined(__AVX2__)
    compare<simd::Lanes<8>>(r, qs, first, exp, order, e8);
#endif
    compare<float>(r, qs, first, exp, order, e1);
    compare<double>(r, qs, first, exp, order, ed);
  }
  for (const auto& [name, e, tol] : {std::tuple{"16 lanes", e16, 1e-5}, {"8 lanes", e8, 1e-5}, {"float", e1, 1e-5}, {"double", ed, 1e-9}}) {
    std::printf("[ %s %-8s ] max error: position %.2e m, rotation %.2e rad, Jacobian %.2e, sphere centre %.2e m (centres only %.2e m)\n",
                r.name.c_str(), name, e.pos, e.rot, e.jac, e.sphere, e.centres_kdl);
    EXPECT_LT(e.pos, tol) << name;
    EXPECT_LT(e.rot, tol) << name;
    EXPECT_LT(e.jac, tol) << name;
    EXPECT_LT(e.sphere, tol) << name;
    EXPECT_LT(e.centres_kdl, tol) << name << ": forward_kinematics_sphere_centres";
    EXPECT_EQ(e.fused, 0.0) << name << ": forward_kinematics_spheres differs from forward_kinematics + sphere_centres";
    EXPECT_EQ(e.centres, 0.0) << name << ": forward_kinematics_sphere_centres differs from forward_kinematics + sphere_centres";
    EXPECT_EQ(e.chain, 0.0) << name << ": forward_kinematics_chain differs from forward_kinematics";
  }
}

// The KDL comparison above covers both origin paths of the kinematics: the Panda's joint origins
// are all signed column permutations (multiples of 90 degrees), Digit's include general rotations.
TEST(KinematicsStructure, RobotsUnderTestCoverPermutedAndGeneralOrigins) {
  auto columns = [](const std::string& name) {
    const Robot r = make_robot(name);
    const KinematicsData<float> d(r.model);
    std::pair<int, int> n{0, 0};  // permuted, general columns of moving bodies' origins
    for (const int b : d.moving)
      for (int j = 0; j < 3; ++j) ++(d.steps[b].src[j] >= 0 ? n.first : n.second);
    return n;
  };
  const auto panda = columns("panda");
  EXPECT_GT(panda.first, 0);
  EXPECT_EQ(panda.second, 0);
  const auto digit = columns("digit");
  EXPECT_GT(digit.second, 0);
}

// The synthetic chain (its KDL comparison below) puts every column permutation of a joint origin
// on a body chained to its parent, with and without negated columns (fixed joints merge into the
// next origin, so not all 24 signed ones are left).
TEST(KinematicsStructure, PermutedChainChainsEveryColumnPermutation) {
  const Robot r = make_robot("permuted_chain");
  const KinematicsData<float> d(r.model);
  std::set<std::array<int, 3>> permutations;
  int flipped = 0, folded = 0;
  for (const int b : d.moving) {
    const auto& st = d.steps[b];
    if (!st.chained || st.src[0] < 0 || st.src[1] < 0 || st.src[2] < 0) continue;
    permutations.insert({st.src[0], st.src[1], st.src[2]});
    flipped += st.flip != 0;
    folded += st.fold != 0;
  }
  EXPECT_EQ(permutations.size(), 6u);
  EXPECT_GT(flipped, 0);
  EXPECT_GT(folded, 0);
}

INSTANTIATE_TEST_SUITE_P(Robots, KdlTest, ::testing::ValuesIn(robot_names()), [](const auto& info) { return info.param; });
INSTANTIATE_TEST_SUITE_P(Synthetic, KdlTest, ::testing::Values(std::string("permuted_chain")), [](const auto& info) { return info.param; });

}  // namespace
}  // namespace vcmp::test
