// `vcmp generate`: makes the generated Panda line/plane benchmark suites (lp, lpo, pp, ppo) in the
// McVAMP plane/line problem format, by the procedure the published problems follow: pick a line or
// plane from a predefined set, sample valid start and goal configurations on it, add random cubes
// ten at a time (none touching the start or goal), and keep each problem the planner solves.
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <unistd.h>
#include <numbers>
#include <random>

#include "command.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/io/robot_loader.hpp"
#include "vcmp/projection/project.hpp"

namespace vcmp::cli {
namespace {

using json = nlohmann::json;

struct Surface {
  std::array<double, 4> wxyz;  // reference frame orientation; the hand's z axis is the frame's z axis
  std::array<double, 3> origin;
};

// Planes are the reference frame's xy plane, lines its x axis (the hand's z axis along the frame's z).
std::vector<Surface> surfaces() {
  const double s = std::sqrt(0.5);
  std::vector<Surface> out;
  for (double z : {0.15, 0.3, 0.45}) out.push_back({{0, 1, 0, 0}, {0.45, 0.0, z}});   // horizontal, hand down, x free
  for (double z : {0.2, 0.4}) out.push_back({{0, s, s, 0}, {0.45, 0.0, z}});          // horizontal, hand down, rotated: y free
  for (double x : {0.5, 0.6}) out.push_back({{0.5, 0.5, 0.5, 0.5}, {x, 0.0, 0.45}});  // vertical, hand forward
  return out;
}

struct Options {
  std::string suite, out, robot = "panda";
  int per_bin = 5;
  std::uint64_t seed = 7;
  double time_limit = 2.0;
};

std::vector<double> to_vec(const std::array<double, 4>& q, const std::array<double, 3>& p) {
  return {q[0], q[1], q[2], q[3], p[0], p[1], p[2]};
}

int run(const Options& o) {
  const bool line = o.suite == "lp" || o.suite == "lpo";
  const bool orient = o.suite == "lpo" || o.suite == "ppo";
  if (o.suite != "lp" && o.suite != "lpo" && o.suite != "pp" && o.suite != "ppo")
    throw Error("--suite '" + o.suite + "' is unknown (lp, lpo, pp, ppo)");
  if (o.per_bin < 1) throw Error("--per-bin must be at least 1");
  auto model = std::make_shared<Model>(load_robot(o.robot));
  const int frame = model->frame_index("panda_grasptarget");
  (void)frame;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0, 1);
  const auto surf = surfaces();
  std::vector<double> lo(6), hi(6);
  for (int k = 0; k < 6; ++k) {
    const bool free_pos = k == 0 || (k == 1 && !line);
    const double w = k < 3 ? (free_pos ? 10.0 : 1e-4) : (orient ? 1e-4 : 1000.0);
    lo[k] = -w;
    hi[k] = w;
  }
  ProjectionSettings ps;
  ps.tolerance = 1e-5;
  ps.max_iterations = 100;
  ps.max_distance = 0;

  auto sample_on = [&](const ConstraintSet& cs, const CollisionModel& cm, std::vector<double>& q) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      q.resize(model->dof_count());
      for (int j = 0; j < model->dof_count(); ++j) q[j] = model->dofs[j].lower + u(rng) * (model->dofs[j].upper - model->dofs[j].lower);
      if (!project_reference(cs, ps, q)) continue;
      if (!cm.explain(q)) return true;
    }
    return false;
  };

  constexpr int kBins = 11;
  std::vector<int> have(kBins, 0);
  json problems = json::array();
  int bases = 0;
  while (std::any_of(have.begin(), have.end(), [&](int h) { return h < o.per_bin; }) && bases < 2000) {
    ++bases;
    const Surface& s = surf[rng() % surf.size()];
    const Transformd wTr = from_quaternion_xyz(s.wxyz, {s.origin[0], s.origin[1], s.origin[2]});
    auto cs = std::make_shared<ConstraintSet>(model);
    cs->add_task_space("tsr", "panda_grasptarget", Transformd::identity(), wTr, {lo[0], lo[1], lo[2], lo[3], lo[4], lo[5]},
                       {hi[0], hi[1], hi[2], hi[3], hi[4], hi[5]});
    const CollisionModel free_space(model, std::make_shared<Environment>());
    std::vector<double> start, goal;
    if (!sample_on(*cs, free_space, start) || !sample_on(*cs, free_space, goal)) continue;
    KinematicsData<double> d(*model);
    forward_kinematics(*model, start.data(), d);
    const auto ps0 = frame_pose(*model, d, model->frame_index("panda_grasptarget"));
    forward_kinematics(*model, goal.data(), d);
    const auto ps1 = frame_pose(*model, d, model->frame_index("panda_grasptarget"));
    const double hand_distance = std::hypot(ps0.p[0] - ps1.p[0], ps0.p[1] - ps1.p[1], ps0.p[2] - ps1.p[2]);
    if (hand_distance < 0.25) continue;

    json cubes = json::array();
    for (int bin = 0; bin < kBins; ++bin) {
      // Ten more cubes, none touching the start or goal configuration.
      for (int added = 0; bin > 0 && added < 10;) {
        // Cube sizes and placement ranges as in the published plane problems.
        const double h = 0.001 + 0.027 * u(rng);
        const std::array<double, 3> c{-0.1 + 0.9 * u(rng), -0.8 + 1.6 * u(rng), -0.2 + 0.9 * u(rng)};
        auto env = std::make_shared<Environment>();
        env->add_cuboid("c", {c[0], c[1], c[2]}, {h, h, h});
        const CollisionModel cm(model, env);
        if (cm.explain(start) || cm.explain(goal)) continue;
        cubes.push_back({c[0], c[1], c[2], h, h, h});
        ++added;
      }
      if (have[bin] >= o.per_bin) continue;
      json rec{{"cuboid_obstacles", cubes},
               {"eef_transforms", to_vec(s.wxyz, s.origin)},
               {"eef_transforms_ref_frame_w_world", {1, 0, 0, 0, 0, 0, 0}},
               {"tsr_lower_bound", lo},
               {"tsr_upper_bound", hi},
               {"problem_start", start},
               {"problem_end", goal},
               {"problem_number", problems.size()}};
      // Keep it if the planner solves it.
      const std::string tmp = o.out + ".tmp";
      std::ofstream(tmp) << json::array({rec}).dump();
      json doc{{"robot", o.robot},
               {"import", {{"format", line ? "mcvamp-line" : "mcvamp-plane"}, {"problems", tmp}, {"index", 0}, {"keep_orientation", true}}},
               {"planner", {{"time_limit", o.time_limit}, {"seed", o.seed + problems.size()}}}};
      bool solved = false;
      try {
        const Problem p = load_problem_string(doc.dump(), tmp, ".");
        planning::Planner<simd::Default> planner(p.space<>(), p.settings);
        solved = planner.plan(p.start, p.goal).solved();
      } catch (const Error&) {
      }
      std::remove(tmp.c_str());
      if (!solved) break;  // more cubes only make it harder: start a new base problem
      problems.push_back(rec);
      ++have[bin];
      if (isatty(STDERR_FILENO)) std::cerr << "\r" << o.suite << ": " << problems.size() << " problems" << std::flush;
    }
  }
  std::cerr << o.suite << ": " << problems.size() << " problems from " << bases << " base problems\n";
  std::ofstream out(o.out);
  if (!out) throw Error("cannot write '" + o.out + "'");
  out << "[\n";
  for (std::size_t i = 0; i < problems.size(); ++i) out << problems[i].dump() << (i + 1 < problems.size() ? ",\n" : "\n");
  out << "]\n";
  for (int b = 0; b < kBins; ++b)
    if (have[b] < o.per_bin) std::cerr << "vcmp: warning: bin " << 10 * b << " has " << have[b] << " problems\n";
  return 0;
}

const Register generate{
    {"generate", "Generate a Panda line/plane benchmark suite (lp, lpo, pp, ppo) in the McVAMP format",
     [](CLI::App& app) -> std::function<int()> {
       auto o = std::make_shared<Options>();
       app.add_option("--suite", o->suite, "lp, lpo (line), pp, ppo (plane); o = orientation held")->required();
       app.add_option("-o,--out", o->out, "Output file")->required();
       app.add_option("--per-bin", o->per_bin, "Problems per cube count (0, 10, ..., 100)")->capture_default_str();
       app.add_option("--seed", o->seed, "Random seed")->capture_default_str();
       app.add_option("--robot", o->robot, "Robot the problems are made with")->capture_default_str();
       app.add_option("--time-limit", o->time_limit, "Planner time limit when checking a problem is solvable")->capture_default_str();
       return [o] { return run(*o); };
     }}};

}  // namespace
}  // namespace vcmp::cli
