// Finds the link pairs an SRDF may disable: joined by a joint ("Adjacent"), never in contact over
// many random configurations within the joint limits ("Never"), always in contact ("Always"), or
// rigidly attached to one body ("Rigid").
// Build against the library (see robots/README.md) and run:
//   collision_pairs ROBOT.urdf [SAMPLES] > pairs.xml
#include <cstdio>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "vcmp/io/robot_loader.hpp"
#include "vcmp/robot/kinematics.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s ROBOT.urdf [SAMPLES]\n", argv[0]);
    return 2;
  }
  const vcmp::Model m = vcmp::load_urdf(argv[1]);
  const long samples = argc > 2 ? std::stol(argv[2]) : 200000;
  const int nl = static_cast<int>(m.collision_links.size());
  std::set<std::pair<std::string, std::string>> adjacent;
  for (const auto& [a, b] : m.adjacent_links) adjacent.insert({a, b}), adjacent.insert({b, a});

  std::vector<long> hits(nl * nl, 0);
  vcmp::KinematicsData<double> d(m);
  std::mt19937_64 rng(7);
  std::vector<double> q(m.dof_count());
  for (long s = 0; s < samples; ++s) {
    for (int j = 0; j < m.dof_count(); ++j) q[j] = std::uniform_real_distribution<double>(m.dofs[j].lower, m.dofs[j].upper)(rng);
    vcmp::forward_kinematics(m, q.data(), d);
    vcmp::sphere_centres(m, d);
    for (int a = 0; a < nl; ++a)
      for (int b = a + 1; b < nl; ++b) {
        const auto &la = m.collision_links[a], &lb = m.collision_links[b];
        bool touch = false;
        for (int i = la.sphere_begin; i < la.sphere_end && !touch; ++i)
          for (int k = lb.sphere_begin; k < lb.sphere_end && !touch; ++k) {
            const double dx = d.sx[i] - d.sx[k], dy = d.sy[i] - d.sy[k], dz = d.sz[i] - d.sz[k];
            const double r = m.spheres[i].radius + m.spheres[k].radius;
            touch = dx * dx + dy * dy + dz * dz < r * r;
          }
        hits[a * nl + b] += touch;
      }
  }
  std::printf("  <!-- %ld random configurations -->\n", samples);
  for (int a = 0; a < nl; ++a)
    for (int b = a + 1; b < nl; ++b) {
      const std::string &na = m.collision_links[a].name, &nb = m.collision_links[b].name;
      const long h = hits[a * nl + b];
      const char* reason = nullptr;
      if (adjacent.count({na, nb}))
        reason = "Adjacent";
      else if (m.collision_links[a].body == m.collision_links[b].body)
        reason = "Rigid";  // on one body: their distance never changes
      else if (h == 0)
        reason = "Never";
      else if (h == samples)
        reason = "Always";
      if (reason)
        std::printf("  <disable_collisions link1=\"%s\" link2=\"%s\" reason=\"%s\"/>\n", na.c_str(), nb.c_str(), reason);
      else
        std::fprintf(stderr, "checked: %s - %s (in contact in %.3f%% of samples)\n", na.c_str(), nb.c_str(), 100.0 * h / samples);
    }
  return 0;
}
