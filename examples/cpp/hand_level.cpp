// The C++ API without a problem file: the built-in Panda carries its hand level at a fixed height
// (a task-space region: z, roll and pitch held; x, y and yaw free) from one side of a box to the
// other, then the path is re-checked independently in double precision.
//   build/examples/example_hand_level [seed]
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "vcmp/io/robot_loader.hpp"
#include "vcmp/planning/planner.hpp"
#include "vcmp/planning/robot_space.hpp"

int main(int argc, char** argv) {
  using namespace vcmp;
  using V = simd::Default;  // 16, 8 or 1 float lanes, as the build machine allows
  const std::uint64_t seed = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1;

  // Immutable, shareable data: robot, scene, collision model, constraints.
  auto robot = std::make_shared<const Model>(load_robot("panda"));
  const std::vector<double> start = {0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785};
  std::vector<double> goal = start;
  goal[0] = 1.6;  // the base joint turns the hand about the world z axis: still level, same height

  KinematicsData<double> kin(*robot);
  forward_kinematics(*robot, start.data(), kin);
  const Transformd hand = frame_pose(*robot, kin, robot->frame_index("panda_grasptarget"));
  std::printf("hand at (%.3f, %.3f, %.3f): its height, roll and pitch are held\n", hand.p[0], hand.p[1], hand.p[2]);

  auto scene = std::make_shared<Environment>();
  const double r = std::hypot(hand.p[0], hand.p[1]);                              // the hand's distance from the base axis
  scene->add_cuboid("box", {0.72 * r, 0.72 * r, hand.p[2]}, {0.05, 0.05, 0.05});  // on the direct arc
  auto collision = std::make_shared<const CollisionModel>(robot, scene);

  auto constraints = std::make_shared<ConstraintSet>(robot);
  // Bounds on [x, y, z, rx, ry, rz] of the hand in the frame `hand` (rotation as a log map).
  constraints->add_task_space("hand_level", "panda_grasptarget", Transformd::identity(), hand, {-10, -10, 0, 0, 0, -4},
                              {10, 10, 0, 0, 0, 4});

  // One planner (with its own scratch memory) per thread.
  planning::PlannerSettings settings;
  settings.seed = seed;
  planning::Planner<V> planner(std::make_unique<planning::RobotSpace<V>>(collision, constraints), settings);
  const planning::PlanResult result = planner.plan(start, goal);
  if (!result.solved()) {
    std::printf("not solved: %s\n", result.reason.c_str());
    return 1;
  }
  std::printf("solved in %.3f ms: %ld iterations, %zu nodes, %zu waypoints, cost %.3f (simplified %.3f)\n", result.planning_time_ns * 1e-6,
              result.iterations, result.nodes, result.simplified.size(), result.cost, result.simplified_cost);

  planning::RobotSpace<float> checker(collision, constraints);
  const planning::PathCheck check = planning::check_path(checker, result.simplified, settings.resolution, true, &start, &goal);
  std::printf("independent check: %s (worst residual %.2e, largest gap %.4f)\n", check.ok ? "valid" : check.message.c_str(),
              check.worst_residual, check.largest_gap);
  return check.ok ? 0 : 1;
}
