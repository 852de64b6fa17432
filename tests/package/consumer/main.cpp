// Loads the installed built-in Panda and prints its flange position at the zero configuration.
#include <cstdio>
#include <vector>

#include "vcmp/io/robot_loader.hpp"
#include "vcmp/robot/kinematics.hpp"

int main() {
  const vcmp::Model m = vcmp::load_robot("panda");
  vcmp::KinematicsData<vcmp::simd::Default> d(m);
  std::vector<vcmp::simd::Default> q(m.dof_count(), vcmp::simd::Default(0.0f));
  vcmp::forward_kinematics(m, q.data(), d);
  const auto t = vcmp::frame_pose(m, d, m.frame_index("panda_link8"));
  std::printf("flange %.4f %.4f %.4f\n", vcmp::simd::lane(t.p[0], 0), vcmp::simd::lane(t.p[1], 0), vcmp::simd::lane(t.p[2], 0));
}
