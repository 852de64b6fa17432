// The McVAMP maze with the default planner settings: paths pass the independent checker, and the pen
// stays inside the maze's border walls (a forward-kinematics check of our own at every waypoint).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "vcmp/io/problem.hpp"
#include "vcmp/robot/kinematics.hpp"

using namespace vcmp;

namespace {

const std::string kMcvamp = std::string(VCMP_SHARED_DIR) + "/benchmarks/mcvamp/";

Problem maze_problem(int index, const std::vector<std::string>& sets = {}) {
  const std::string text = R"({"import": {"format": "mcvamp-maze", "problems": ")" + kMcvamp + R"(maze_pen_problems.json", "scene": ")" +
                           kMcvamp + R"(maze_scene.json", "index": )" + std::to_string(index) + "}}";
  return load_problem_string(text, "maze.json", kMcvamp, sets);
}

// Inside of the border walls (maze_scene.json: x 0.184..0.667, y -0.660..0.661), less a margin (pen radius 0.01, less the tilt the region
// allows).
bool pen_inside(double x, double y, double m = 0.005) { return x > 0.184 + m && x < 0.667 - m && y > -0.660 + m && y < 0.661 - m; }

}  // namespace

TEST(Maze, DefaultSettingsSolveAndThePenStaysInTheMaze) {
  // Problems that need few iterations (17, 68, 58: 8-22 in the benchmark run) and one that needs more (1).
  for (int index : {17, 68, 58, 1}) {
    for (std::uint64_t seed : {1, 2}) {
      SCOPED_TRACE("problem " + std::to_string(index) + ", seed " + std::to_string(seed));
      const Problem p = maze_problem(index, {"seed=" + std::to_string(seed), "time_limit=60", "max_iterations=200000"});
      EXPECT_GE(p.settings.edge_attempts, 16);  // every valid stage-1 candidate is tried (docs/benchmarks.md, maze)
      planning::Planner<simd::Default> planner(p.space(), p.settings);
      const auto r = planner.plan(p.start, p.goal);
      ASSERT_TRUE(r.solved()) << r.reason;
      auto space = p.space<float>();
      const auto c = planning::check_path(*space, r.simplified, p.settings.resolution, true, &p.start, &p.goal);
      EXPECT_TRUE(c.ok) << c.message;
      KinematicsData<double> kd(*p.model);
      const int pen = p.model->frame_index("panda_grasptarget");
      for (std::size_t i = 0; i < r.path.size(); ++i) {
        forward_kinematics(*p.model, r.path[i].data(), kd);
        const auto t = frame_pose(*p.model, kd, pen);
        ASSERT_TRUE(pen_inside(t.p[0], t.p[1])) << "waypoint " << i << " at " << t.p[0] << ", " << t.p[1];
        EXPECT_NEAR(t.p[2], 0.20607783, 0.0101);
      }
    }
  }
}
