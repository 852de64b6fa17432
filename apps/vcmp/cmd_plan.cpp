// `vcmp plan`, `vcmp validate` and `vcmp demo`.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/whole_body/quasi_static.hpp"
#include "vcmp/whole_body/suites.hpp"

namespace vcmp::cli {
namespace {

using json = nlohmann::json;
using planning::PlanResult;

double worst_residual(const Problem& p, const std::vector<std::vector<double>>& path) {
  if (!p.constraints) return 0;
  double w = 0;
  for (const auto& q : path) w = std::max(w, max_violation(*p.constraints, q));
  return w;
}

void print_summary(const Problem& p, const PlanResult& r) {
  std::printf("solved: %s%s%s\n", r.solved() ? "yes" : "no", r.solved() ? "" : " (", r.solved() ? "" : (r.reason + ")").c_str());
  std::printf("planning time: %.3f ms (simplification %.3f ms)\n", r.planning_time_ns * 1e-6, r.simplify_time_ns * 1e-6);
  std::printf("iterations: %ld, tree nodes: %zu\n", r.iterations, r.nodes);
  if (!r.solved()) return;
  std::printf("waypoints: %zu raw, %zu simplified (resolution %g)\n", r.path.size(), r.simplified.size(), p.settings.resolution);
  std::printf("worst constraint residual: %.3g (tolerance %g)\n", std::max(worst_residual(p, r.path), worst_residual(p, r.simplified)),
              p.projection.check_tolerance);
  std::printf("path cost (joint-space length): %.4f raw, %.4f simplified\n", r.cost, r.simplified_cost);
}

json result_json(const std::string& problem_file, const Problem& p, const PlanResult& r) {
  return {{"problem", problem_file},
          {"solved", r.solved()},
          {"status", planning::to_string(r.status)},
          {"reason", r.reason},
          {"planning_time_ns", r.planning_time_ns},
          {"simplify_time_ns", r.simplify_time_ns},
          {"iterations", r.iterations},
          {"nodes", r.nodes},
          {"cost", r.cost},
          {"simplified_cost", r.simplified_cost},
          {"worst_residual", std::max(worst_residual(p, r.path), worst_residual(p, r.simplified))},
          {"start", p.start},
          {"goal", p.goal},
          {"settings", json::parse(settings_json(p))},
          {"path", r.path},
          {"simplified", r.simplified}};
}

/// Independent re-check of both paths of a result; returns the first violation or "".
std::string validate(const Problem& p, const std::vector<std::vector<double>>& path, double resolution, const char* which) {
  auto space = p.space<float>();
  const auto c = planning::check_path(*space, path, resolution, p.constraints != nullptr, &p.start, &p.goal);
  if (c.ok) return {};
  return std::string(which) + ": " + c.message;
}

const Register plan{
    {"plan", "Plan a problem file; prints a summary, writes the result JSON with -o", [](CLI::App& app) -> std::function<int()> {
       auto file = std::make_shared<std::string>();
       auto out = std::make_shared<std::string>();
       auto seed = std::make_shared<long long>(-1);
       auto sets = std::make_shared<std::vector<std::string>>();
       app.add_option("problem", *file, "Problem JSON file")->required();
       app.add_option("-o,--output", *out, "Write the result JSON here");
       app.add_option("--seed", *seed, "Random seed (overrides the file's planner.seed)");
       app.add_option("--set", *sets, "Setting override key=value (planner or projection.*), repeatable");
       return [=] {
         std::vector<std::string> o = *sets;
         if (*seed >= 0) o.push_back("seed=" + std::to_string(*seed));
         if (*seed < -1) throw Error("--seed must be >= 0");
         const Problem p = load_problem(*file, o);
         planning::Planner<simd::Default> planner(p.space(), p.settings);
         const PlanResult r = planner.plan(p.start, p.goal);
         print_summary(p, r);
         if (!out->empty()) {
           std::ofstream f(*out);
           if (!f) throw Error("cannot write result file '" + *out + "'");
           f << result_json(*file, p, r).dump(1) << "\n";
         }
         return r.solved() ? 0 : 1;
       };
     }}};

const Register check{
    {"validate",
     "Re-check a result's paths (waypoints, interpolated points, constraints, collisions, joint limits; whole-body problems: the "
     "quasi-static check, worst feet / CoM margin / loop / hand / collision values); exit 1 on a violation",
     [](CLI::App& app) -> std::function<int()> {
       auto file = std::make_shared<std::string>();
       auto result = std::make_shared<std::string>();
       app.add_option("problem", *file, "Problem JSON file")->required();
       app.add_option("result", *result, "Result JSON written by vcmp plan -o")->required();
       return [=] {
         std::ifstream in(*result);
         if (!in) throw Error("cannot open result file '" + *result + "'");
         json r;
         try {
           r = json::parse(in);
         } catch (const json::exception& e) {
           throw Error(*result + ": malformed JSON: " + e.what());
         }
         if (!r.is_object() || !r.contains("solved") || !r["solved"].is_boolean())
           throw Error(*result + ": field 'solved' is missing or not true/false");
         std::vector<std::string> o;
         if (r.contains("settings") && r["settings"].is_object())
           for (const char* k : {"resolution", "projection.tolerance", "projection.check_tolerance"})
             if (r["settings"].contains(k)) o.push_back(std::string(k) + "=" + r["settings"][k].dump());
         const Problem p = load_problem(*file, o);
         if (!r["solved"].get<bool>()) {
           std::printf("invalid: the result is unsolved\n");
           return 1;
         }
         // Whole-body problems: also the quasi-static check (feet, CoM margin, loops, hands, collisions).
         const bool whole_body = whole_body::is_whole_body(p);
         const double tol = p.projection.check_tolerance;
         int checked = 0;
         bool ok = true;
         for (const char* key : {"path", "simplified"}) {
           if (!r.contains(key)) continue;
           const auto path = read_result_path(*result, key);
           for (std::size_t i = 0; i < path.size(); ++i)
             if (static_cast<int>(path[i].size()) != p.model->dof_count())
               throw Error(*result + ": field '" + key + "[" + std::to_string(i) + "]' has " + std::to_string(path[i].size()) +
                           " values, expected " + std::to_string(p.model->dof_count()));
           ++checked;
           if (auto v = validate(p, path, p.settings.resolution, key); !v.empty()) {
             std::printf("invalid: %s\n", v.c_str());
             ok = false;
           } else {
             std::printf("%s: %zu waypoints valid (worst residual %.3g, resolution %g)\n", key, path.size(), worst_residual(p, path),
                         p.settings.resolution);
           }
           if (whole_body) {
             const auto q = whole_body::quasi_static_check(p, path, p.settings.resolution);
             std::printf("%s: %s", key, q.text(tol).c_str());
             if (!q.ok(tol)) {
               std::printf("invalid: %s: quasi-static check violated\n", key);
               ok = false;
             }
           }
         }
         if (!checked) throw Error(*result + ": has neither 'path' nor 'simplified'");
         std::printf(ok ? "valid\n" : "invalid\n");
         return ok ? 0 : 1;
       };
     }}};

/// Plans every task of a whole-body suite in order; one line per segment with the figures.
int whole_body_demo(const std::string& suite, long long seed) {
  const auto tasks = whole_body::suite_tasks(suite);
  std::printf("%s box-transport sequence: %zu segments, seed %lld, %d lanes; worst values over both paths of each segment\n", suite.c_str(),
              tasks.size(), seed, simd::width<simd::Default>);
  std::printf("%-26s %6s %10s %7s %6s %10s %11s %10s %10s %10s\n", "segment", "solved", "time [ms]", "cost", "valid", "feet pose",
              "CoM margin", "loop [m]", "hands", "overlap");
  auto cell = [](const whole_body::Worst& w) {
    char b[32];
    if (w.present)
      std::snprintf(b, sizeof b, "%.2e", w.value);
    else
      std::snprintf(b, sizeof b, "-");
    return std::string(b);
  };
  bool all = true;
  double total_ms = 0;
  for (const auto& t : tasks) {
    std::vector<std::string> sets = t.settings;
    sets.push_back("seed=" + std::to_string(seed));
    const Problem p = load_problem(t.file, sets);
    planning::Planner<simd::Default> planner(p.space(), p.settings);
    const PlanResult r = planner.plan(p.start, p.goal);
    total_ms += r.planning_time_ns * 1e-6;
    bool valid = r.solved();
    whole_body::QuasiStaticReport q;
    if (r.solved()) {
      for (const auto* path : {&r.path, &r.simplified}) {
        valid = valid && validate(p, *path, p.settings.resolution, "path").empty();
        const auto one = whole_body::quasi_static_check(p, *path, p.settings.resolution);
        q = path == &r.path ? one : whole_body::worst_of(q, one);
      }
      valid = valid && q.ok(p.projection.check_tolerance);
    }
    all = all && valid;
    std::printf("%-26s %6s %10.2f %7.3f %6s %10s %11s %10s %10s %10.2e\n", t.name.c_str(), r.solved() ? "yes" : "no",
                r.planning_time_ns * 1e-6, r.solved() ? r.simplified_cost : 0.0, valid ? "yes" : "NO", cell(q.pose).c_str(),
                cell(q.com_margin).c_str(), cell(q.loop).c_str(), cell(q.relative).c_str(), q.collision.value);
  }
  std::printf("total planning time %.2f ms; %s\n", total_ms,
              all ? "every segment solved, valid and quasi-static (CoM margin: signed distance to the polygon edge, > 0 inside, within "
                    "the tolerance on the edge)"
                  : "SOME SEGMENT FAILED");
  return all ? 0 : 1;
}

const Register demo{{"demo",
                     "Plan a shipped example: the Panda's hand held level on a plane (default), or the whole-body box transport "
                     "(--robot humanoid: Digit, --robot bimanual: two iiwa 14)",
                     [](CLI::App& app) -> std::function<int()> {
                       auto robot = std::make_shared<std::string>("panda");
                       auto seed = std::make_shared<long long>(1);
                       app.add_option("--robot", *robot, "Robot of the demo (panda, humanoid, bimanual)")->capture_default_str();
                       app.add_option("--seed", *seed, "Random seed")->capture_default_str();
                       return [=] {
                         if (*seed < 0) throw Error("--seed must be >= 0");
                         if (*robot == "humanoid" || *robot == "bimanual") return whole_body_demo(*robot, *seed);
                         if (*robot != "panda")
                           throw Error("--robot: no demo for robot '" + *robot + "' (available: panda, humanoid, bimanual)");
                         const std::string file = example_directory() + "/panda_plane_demo.json";
                         const Problem p = load_problem(file, {"seed=" + std::to_string(*seed)});
                         std::printf("problem: %s\n", file.c_str());
                         std::printf("robot: %s (%d dof), %zu obstacles, %zu constraint(s), %d lanes\n", p.model->name.c_str(),
                                     p.model->dof_count(), p.environment->size(), p.constraints ? p.constraints->size() : 0,
                                     simd::width<simd::Default>);
                         planning::Planner<simd::Default> planner(p.space(), p.settings);
                         const PlanResult r = planner.plan(p.start, p.goal);
                         print_summary(p, r);
                         if (!r.solved()) return 1;
                         for (const auto* path : {&r.path, &r.simplified}) {
                           if (auto v = validate(p, *path, p.settings.resolution, path == &r.path ? "path" : "simplified"); !v.empty()) {
                             std::printf("validation FAILED: %s\n", v.c_str());
                             return 1;
                           }
                         }
                         std::printf(
                             "validation: every waypoint of both paths is collision-free, within joint limits and within %g of "
                             "the constraint; gaps <= %g\n",
                             p.projection.check_tolerance, p.settings.resolution);
                         return 0;
                       };
                     }}};

}  // namespace
}  // namespace vcmp::cli
