// Built-in robots: our Panda spheres cover the public sphere model, the SRDF's "Never" pairs stay
// apart on fresh samples, the named frames sit where the public descriptions put them.
#include <gtest/gtest.h>

#include <cstdio>
#include <set>

#include "reference.hpp"

namespace vcmp::test {
namespace {

TEST(BuiltinRobots, LoadByNameWithFramesAndSpheres) {
  const Model panda = load_robot("panda");
  EXPECT_EQ(panda.dof_count(), 7);
  for (const char* f : {"panda_link8", "panda_hand", "panda_grasptarget", "panda_leftfinger", "panda_rightfinger"})
    EXPECT_TRUE(panda.has_frame(f)) << f;
  EXPECT_GT(panda.sphere_count(), 20);
  EXPECT_TRUE(panda.warnings.empty());
  const Model iiwa = load_robot("iiwa14");
  EXPECT_EQ(iiwa.dof_count(), 7);
  EXPECT_TRUE(iiwa.has_frame("iiwa_link_ee"));
  EXPECT_GT(iiwa.sphere_count(), 20);
  EXPECT_GT(iiwa.disabled_links.size(), 0u);
}

TEST(BuiltinRobots, PandaFramesAtZero) {
  const Model m = load_robot("panda");
  KinematicsData<double> d(m);
  const std::vector<double> q(7, 0.0);
  forward_kinematics(m, q.data(), d);
  const Transformd flange = frame_pose(m, d, m.frame_index("panda_link8"));
  EXPECT_NEAR(flange.p[0], 0.088, 1e-9);
  EXPECT_NEAR(flange.p[1], 0.0, 1e-9);
  EXPECT_NEAR(flange.p[2], 0.926, 1e-9);
  // Grasp target: 0.212 m along link 7's z axis, turned -pi/4 about it.
  const Transformd l7 = frame_pose(m, d, m.frame_index("panda_link7"));
  const Transformd g = frame_pose(m, d, m.frame_index("panda_grasptarget"));
  const Transformd rel = compose(inverse(l7), g);
  EXPECT_NEAR(rel.p[0], 0, 1e-12);
  EXPECT_NEAR(rel.p[1], 0, 1e-12);
  EXPECT_NEAR(rel.p[2], 0.212, 1e-12);
  const Transformd expect = rotation_about_z(-std::numbers::pi / 4);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(rel.r[i], expect.r[i], 1e-12) << i;
}

TEST(BuiltinRobots, BuiltinKinematicsEqualThePublicDescriptions) {
  for (const auto& [ours, theirs] : {std::pair{"panda", "shared_panda"}, {"iiwa14", "shared_iiwa14"}}) {
    const Robot a = make_robot(ours), b = make_robot(theirs);
    ASSERT_EQ(a.model.dof_count(), b.model.dof_count());
    for (int j = 0; j < a.model.dof_count(); ++j) {
      EXPECT_EQ(a.model.dofs[j].name, b.model.dofs[j].name);
      EXPECT_NEAR(a.model.dofs[j].lower, b.model.dofs[j].lower, 1e-9);
      EXPECT_NEAR(a.model.dofs[j].upper, b.model.dofs[j].upper, 1e-9);
    }
    EXPECT_NEAR(a.model.total_mass, b.model.total_mass, 1e-9) << ours;
    KinematicsData<double> da(a.model), db(b.model);
    for (const auto& q : random_configurations(a.model, 200, 1)) {
      forward_kinematics(a.model, q.data(), da);
      forward_kinematics(b.model, q.data(), db);
      for (const Frame& f : b.model.frames) {
        if (!a.model.has_frame(f.name)) continue;
        const auto [dp, dr] =
            pose_error(frame_pose(a.model, da, a.model.frame_index(f.name)), frame_pose(b.model, db, b.model.frame_index(f.name)));
        EXPECT_LT(dp, 1e-9) << ours << " " << f.name;
        EXPECT_LT(dr, 1e-9) << ours << " " << f.name;
      }
    }
  }
}

// Points sampled uniformly inside every sphere of the public Panda model, at random configurations,
// must lie inside our spheres (of any link) at least 97% of the time.
TEST(BuiltinRobots, PandaSpheresCoverThePublicSphereModel) {
  const Robot ours = make_robot("panda"), pub = make_robot("shared_panda");
  KinematicsData<double> da(ours.model), db(pub.model);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  long inside = 0, total = 0;
  std::vector<long> link_total(pub.model.collision_links.size()), link_inside(pub.model.collision_links.size());
  for (const auto& q : random_configurations(ours.model, 200, 2)) {
    forward_kinematics(ours.model, q.data(), da);
    sphere_centres(ours.model, da);
    forward_kinematics(pub.model, q.data(), db);
    sphere_centres(pub.model, db);
    for (int s = 0; s < pub.model.sphere_count(); ++s) {
      const double r = pub.model.spheres[s].radius;
      for (int k = 0; k < 20; ++k) {
        double v[3];
        do {
          for (double& x : v) x = u(rng);
        } while (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > 1);
        const double p[3] = {db.sx[s] + r * v[0], db.sy[s] + r * v[1], db.sz[s] + r * v[2]};
        bool in = false;
        for (int t = 0; t < ours.model.sphere_count() && !in; ++t) {
          const double dx = p[0] - da.sx[t], dy = p[1] - da.sy[t], dz = p[2] - da.sz[t];
          in = dx * dx + dy * dy + dz * dz <= ours.model.spheres[t].radius * ours.model.spheres[t].radius;
        }
        inside += in;
        ++total;
        link_inside[pub.model.spheres[s].link] += in;
        ++link_total[pub.model.spheres[s].link];
      }
    }
  }
  const double fraction = static_cast<double>(inside) / total;
  std::printf("[ coverage ] %ld of %ld points (%.2f%%) of the public Panda spheres lie inside ours\n", inside, total, 100 * fraction);
  EXPECT_GE(fraction, 0.97);
  for (std::size_t l = 0; l < link_total.size(); ++l)
    EXPECT_GE(static_cast<double>(link_inside[l]) / link_total[l], 0.95) << pub.model.collision_links[l].name;
}

// The SRDF's "Never" pairs were found by sampling; fresh samples must not contradict them often.
TEST(BuiltinRobots, SrdfNeverPairsStayApartOnFreshSamples) {
  for (const char* name : {"panda", "iiwa14"}) {
    const Model m = load_robot(name);
    const std::string srdf = read_text(source(std::string("robots/") + name + "/" + name + ".srdf"));
    std::set<std::pair<int, int>> never;
    tinyxml2::XMLDocument doc;
    doc.Parse(srdf.c_str());
    for (auto* e = doc.RootElement()->FirstChildElement("disable_collisions"); e; e = e->NextSiblingElement("disable_collisions"))
      if (std::string(e->Attribute("reason")) == "Never")
        never.insert({m.collision_link_index(e->Attribute("link1")), m.collision_link_index(e->Attribute("link2"))});
    ASSERT_GT(never.size(), 5u) << name;
    KinematicsData<double> d(m);
    long contacts = 0;
    const auto qs = random_configurations(m, 20000, 99);
    for (const auto& q : qs) {
      forward_kinematics(m, q.data(), d);
      sphere_centres(m, d);
      for (const auto& [a, b] : never) {
        ASSERT_GE(a, 0);
        ASSERT_GE(b, 0);
        const auto &la = m.collision_links[a], &lb = m.collision_links[b];
        bool touch = false;
        for (int i = la.sphere_begin; i < la.sphere_end && !touch; ++i)
          for (int k = lb.sphere_begin; k < lb.sphere_end && !touch; ++k) {
            const double dx = d.sx[i] - d.sx[k], dy = d.sy[i] - d.sy[k], dz = d.sz[i] - d.sz[k];
            const double r = m.spheres[i].radius + m.spheres[k].radius;
            touch = dx * dx + dy * dy + dz * dz < r * r;
          }
        contacts += touch;
      }
    }
    EXPECT_LE(contacts, 2) << name << ": 'Never' pairs in contact";
    // Pairs that are checked must exist and must not include the disabled ones.
    for (const auto& [a, b] : m.self_pairs) EXPECT_FALSE(never.count({a, b}) || never.count({b, a}));
  }
}

}  // namespace
}  // namespace vcmp::test
