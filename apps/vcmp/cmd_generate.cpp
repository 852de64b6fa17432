// `vcmp generate`: makes the generated Panda line/plane benchmark suites in the McVAMP plane/line
// problem format, by the procedure the published plane problems show
// (../shared/benchmarks/mcvamp/plane_problems_sample.json, docs/benchmarks.md "Generated suites"):
// - the reference frame is one of a predefined set: three families (hand down over a horizontal plane;
//   hand along -y on a vertical plane; hand along +y on a vertical plane), each on a 5 cm grid of
//   origins; a line is its family's plane with the in-plane axis across the direction of travel held;
// - each frame has one start and one goal, made once: the family's start (goal) seed projected onto
//   the constraint with the orientation held (the file's bounds), so every problem on that frame
//   shares them, as in the published file;
// - a problem with N cubes has N cubes of its own (independent of the other problems), none touching
//   the start or goal; it is kept if the planner solves it as its suite runs it (lp/pp position only,
//   lpo/ppo with the orientation held).
// Every file holds the orientation bounds (+-1e-4) as the published files do; `vcmp bench --suite
// lp`/`pp` replace them with +-1000 at load time as the published benchmark does.
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

#include "command.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/io/robot_loader.hpp"
#include "vcmp/projection/project.hpp"

namespace vcmp::cli {
namespace {

using json = nlohmann::json;

double f32(double v) { return static_cast<double>(static_cast<float>(v)); }  // the published files hold float32 values

// One family of reference frames, as in the published plane problems: the orientation, the grid of
// origins (first + step * i, i < count per axis), the plane's free position axes, the line's free axis,
// and the start/goal seeds (the mean of the sample's starts/goals of the family).
struct Family {
  std::array<double, 4> wxyz;
  std::array<double, 3> first, step;
  std::array<int, 3> count;
  std::array<bool, 3> plane_free;
  int line_axis;
  std::array<double, 7> start_seed, goal_seed;
};

const std::vector<Family>& families() {
  static const std::vector<Family> f{
      // hand down (frame = world rotated by pi about x), horizontal planes z = 0.0399 .. 0.4399 at y = 0.6478;
      // the hand travels along the frame's y (world -y, about 1.27 m in the sample)
      {{0, 1, 0, 0},
       {0.1486, 0.647752, 0.0399},
       {0.05, 0, 0.05},
       {9, 1, 9},
       {true, true, false},
       1,
       {1.031, 0.690, 0.093, -1.246, -0.066, 1.933, 1.915},
       {-1.154, 0.687, 0.147, -1.254, -0.102, 1.934, -0.218}},
      // hand along world -y, vertical planes x = 0.15 .. 0.55 (frame y = world -z, frame z = world -y);
      // the hand travels along the frame's y (world -z, about 0.8 m)
      {{0, 0, -0.7071, 0.7071},
       {0.15, -0.2, 0.2399},
       {0.05, 0.05, 0},
       {9, 9, 1},
       {false, true, true},
       1,
       {1.139, -0.581, -0.395, -2.298, -1.570, 0.777, -2.130},
       {1.097, 1.680, -0.434, -1.112, -0.328, 1.504, -1.280}},
      // hand along world +y, vertical planes x = 0.35 .. 0.7 (frame x = world -z, frame z = world +y);
      // the hand travels along the frame's z (world +y, about 0.7 m)
      {{0.5, -0.5, 0.5, 0.5},
       {0.35, 0.4, 0.35},
       {0.05, 0, 0.05},
       {8, 1, 8},
       {true, false, true},
       2,
       {-0.959, 0.532, 0.316, -1.373, 1.148, 0.963, 1.957},
       {-0.484, 1.172, 1.705, -1.786, 0.410, 2.903, 2.403}},
  };
  return f;
}

struct Frame {
  int family;
  std::array<double, 3> origin;
};

std::vector<Frame> frames() {
  std::vector<Frame> out;
  for (int k = 0; k < static_cast<int>(families().size()); ++k) {
    const Family& f = families()[k];
    for (int i = 0; i < f.count[0]; ++i)
      for (int j = 0; j < f.count[1]; ++j)
        for (int l = 0; l < f.count[2]; ++l)
          out.push_back({k, {f32(f.first[0] + f.step[0] * i), f32(f.first[1] + f.step[1] * j), f32(f.first[2] + f.step[2] * l)}});
  }
  return out;
}

struct Options {
  std::string suite, out, robot = "panda";
  int per_bin = 5;
  std::uint64_t seed = 7;
  double time_limit = 2.0;
};

int run(const Options& o) {
  if (o.suite != "lp" && o.suite != "lpo" && o.suite != "pp" && o.suite != "ppo")
    throw Error("--suite '" + o.suite + "' is unknown (lp, lpo, pp, ppo)");
  const bool line = o.suite[0] == 'l', held = o.suite.back() == 'o';
  if (o.per_bin < 1) throw Error("--per-bin must be at least 1");
  auto model = std::make_shared<Model>(load_robot(o.robot));
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0, 1);
  const auto all_frames = frames();
  const double wide = f32(10.001), tight = f32(1e-4);

  ProjectionSettings ps;
  ps.tolerance = 1e-6;
  ps.max_iterations = 200;
  ps.max_distance = 0;
  const CollisionModel free_space(model, std::make_shared<Environment>());
  const auto inside_limits = [&](const std::vector<double>& q) {
    for (int j = 0; j < model->dof_count(); ++j)
      if (q[j] < model->dofs[j].lower || q[j] > model->dofs[j].upper) return false;
    return true;
  };

  struct Base {
    bool ok = false;
    std::vector<double> lo, hi, start, goal;
  };
  std::map<int, Base> bases;  // per frame index: made once, shared by every problem on the frame
  auto base_of = [&](int index) -> const Base& {
    auto it = bases.find(index);
    if (it != bases.end()) return it->second;
    const Frame& fr = all_frames[index];
    const Family& fam = families()[fr.family];
    Base b;
    b.lo.assign(6, -tight);
    b.hi.assign(6, tight);
    for (int k = 0; k < 3; ++k)
      if (line ? k == fam.line_axis : fam.plane_free[k]) b.lo[k] = -wide, b.hi[k] = wide;
    // As the importer reads it: the float32 quaternion, normalised.
    std::array<double, 4> w{f32(fam.wxyz[0]), f32(fam.wxyz[1]), f32(fam.wxyz[2]), f32(fam.wxyz[3])};
    const double norm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3]);
    for (double& v : w) v /= norm;
    ConstraintSet cs(model);
    cs.add_task_space("tsr", "panda_grasptarget", Transformd::identity(),
                      from_quaternion_xyz(w, {fr.origin[0], fr.origin[1], fr.origin[2]}),
                      {b.lo[0], b.lo[1], b.lo[2], b.lo[3], b.lo[4], b.lo[5]}, {b.hi[0], b.hi[1], b.hi[2], b.hi[3], b.hi[4], b.hi[5]});
    // The seed itself first; if its projection fails, leaves the limits or collides, the seed with up
    // to +-0.2 rad of noise per joint (20 tries). A frame with no valid start or goal is not used.
    auto endpoint = [&](const std::array<double, 7>& seed, std::vector<double>& q) {
      for (int attempt = 0; attempt < 21; ++attempt) {
        q.assign(seed.begin(), seed.end());
        if (attempt > 0)
          for (double& v : q) v += 0.4 * (u(rng) - 0.5);
        if (project_reference(cs, ps, q) && inside_limits(q) && !free_space.explain(q)) return true;
      }
      return false;
    };
    b.ok = endpoint(fam.start_seed, b.start) && endpoint(fam.goal_seed, b.goal);
    // Start and goal hands at least 0.25 m apart (the published plane sample: 0.61-1.32 m); near the
    // edge of the reach a line's two projections can meet.
    if (b.ok) {
      KinematicsData<double> d(*model);
      const int hand = model->frame_index("panda_grasptarget");
      forward_kinematics(*model, b.start.data(), d);
      const auto p0 = frame_pose(*model, d, hand).p;
      forward_kinematics(*model, b.goal.data(), d);
      const auto p1 = frame_pose(*model, d, hand).p;
      b.ok = std::hypot(p0[0] - p1[0], p0[1] - p1[1], p0[2] - p1[2]) >= 0.25;
    }
    return bases.emplace(index, std::move(b)).first->second;
  };

  constexpr int kBins = 11;
  json problems = json::array();
  int tried = 0, unsolved = 0;
  for (int bin = 0; bin < kBins; ++bin) {
    for (int have = 0; have < o.per_bin;) {
      if (++tried > 100 * kBins * o.per_bin) throw Error("too few solvable problems; is the robot a Panda?");
      const int index = static_cast<int>(rng() % all_frames.size());
      const Base& b = base_of(index);
      if (!b.ok) continue;
      const Frame& fr = all_frames[index];
      const Family& fam = families()[fr.family];
      // This problem's own cubes; a cube touching the start or goal is drawn again. Cube sizes and
      // placement ranges as in the published plane problems.
      json cubes = json::array();
      while (static_cast<int>(cubes.size()) < 10 * bin) {
        const double h = f32(0.001 + 0.027 * u(rng));
        const std::array<double, 3> c{f32(-0.1 + 0.9 * u(rng)), f32(-0.8 + 1.6 * u(rng)), f32(-0.2 + 0.9 * u(rng))};
        auto env = std::make_shared<Environment>();
        env->add_cuboid("c", {c[0], c[1], c[2]}, {h, h, h});
        const CollisionModel cm(model, env);
        if (cm.explain(b.start) || cm.explain(b.goal)) continue;
        cubes.push_back({c[0], c[1], c[2], h, h, h});
      }
      json rec{{"cuboid_obstacles", cubes},
               {"eef_transforms",
                {f32(fam.wxyz[0]), f32(fam.wxyz[1]), f32(fam.wxyz[2]), f32(fam.wxyz[3]), fr.origin[0], fr.origin[1], fr.origin[2]}},
               {"eef_transforms_ref_frame_w_world", {1, 0, 0, 0, 0, 0, 0}},
               {"tsr_lower_bound", b.lo},
               {"tsr_upper_bound", b.hi},
               {"problem_start", b.start},
               {"problem_end", b.goal},
               {"problem_number", problems.size()}};
      // Keep it if the planner solves it as the suite runs it: lp/pp position only (the rotation bounds
      // replaced by +-1000, as `vcmp bench` does), lpo/ppo with the file's bounds.
      const std::string tmp = o.out + ".tmp";
      std::ofstream(tmp) << json::array({rec}).dump();
      json doc{{"robot", o.robot},
               {"import", {{"format", line ? "mcvamp-line" : "mcvamp-plane"}, {"problems", tmp}, {"index", 0}, {"keep_orientation", held}}},
               {"planner", {{"time_limit", o.time_limit}, {"seed", o.seed + problems.size()}}}};
      bool solved = false;
      try {
        const Problem p = load_problem_string(doc.dump(), tmp, ".");
        planning::Planner<simd::Default> planner(p.space<>(), p.settings);
        solved = planner.plan(p.start, p.goal).solved();
      } catch (const Error&) {
      }
      std::remove(tmp.c_str());
      if (!solved) {
        ++unsolved;
        continue;
      }
      problems.push_back(rec);
      ++have;
      if (isatty(STDERR_FILENO)) std::cerr << "\r" << o.suite << ": " << problems.size() << " problems" << std::flush;
    }
  }
  int usable = 0;
  for (const auto& [i, b] : bases) usable += b.ok;
  std::cerr << o.suite << ": " << problems.size() << " problems; " << bases.size() << " frames drawn, " << usable
            << " with a valid start and goal; " << unsolved << " drawn problems not solved in " << o.time_limit << " s (dropped)\n";
  std::ofstream out(o.out);
  if (!out) throw Error("cannot write '" + o.out + "'");
  out << "[\n";
  for (std::size_t i = 0; i < problems.size(); ++i) out << problems[i].dump() << (i + 1 < problems.size() ? ",\n" : "\n");
  out << "]\n";
  return 0;
}

const Register generate{
    {"generate", "Generate a Panda line/plane benchmark suite (lp, lpo, pp, ppo) in the McVAMP format",
     [](CLI::App& app) -> std::function<int()> {
       auto o = std::make_shared<Options>();
       app.add_option("--suite", o->suite, "lp, lpo (line), pp, ppo (plane); o = kept if solved with the orientation held")->required();
       app.add_option("-o,--out", o->out, "Output file")->required();
       app.add_option("--per-bin", o->per_bin, "Problems per cube count (0, 10, ..., 100)")->capture_default_str();
       app.add_option("--seed", o->seed, "Random seed")->capture_default_str();
       app.add_option("--robot", o->robot, "Robot the problems are made with")->capture_default_str();
       app.add_option("--time-limit", o->time_limit, "Planner time limit when checking a problem is solvable")->capture_default_str();
       return [o] { return run(*o); };
     }}};

}  // namespace
}  // namespace vcmp::cli
