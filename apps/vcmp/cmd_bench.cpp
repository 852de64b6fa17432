// `vcmp bench`: runs a benchmark suite or problem file with vcmp and the OMPL baselines, re-validates
// every path with the independent checker, and writes results.jsonl, summary.json, report.md and
// CDF plots (tools/bench_report.py).
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "command.hpp"
#include "vcmp/io/problem.hpp"
#if defined(VCMP_HAVE_OMPL)
#include "ompl_planner.hpp"
#endif

#ifndef VCMP_TOOLS_DIR
#define VCMP_TOOLS_DIR ""
#endif
#ifndef VCMP_SHARED_DIR
#define VCMP_SHARED_DIR ""
#endif

namespace vcmp::cli {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

struct BenchOptions {
  std::string suite, problems, format, scene, robot, srdf, out;
  bool keep_orientation = false, save_paths = false;
  long limit = 0, first = 0;
  int threads = 1;
  std::string planners = "vcmp,ompl";
  double timeout = 10.0;
  std::uint64_t seed = 1;
  std::vector<std::string> set;
};

std::string shared_dir() {
  if (const char* e = std::getenv("VCMP_SHARED_DIR"); e && *e) return e;
  return VCMP_SHARED_DIR;
}

struct SuiteSpec {
  std::string name, format, problems, scene;
  bool keep_orientation = false;  // use the file's orientation bounds as they are
};

SuiteSpec suite_spec(const BenchOptions& o) {
  if (!o.suite.empty()) {
    if (!o.problems.empty()) throw Error("--suite and --problems cannot be given together");
    const std::string b = shared_dir() + "/benchmarks/mcvamp/";
    if (o.suite == "plane") return {"plane", "mcvamp-plane", b + "plane_problems_sample.json", ""};
    if (o.suite == "maze") return {"maze", "mcvamp-maze", b + "maze_pen_problems.json", b + "maze_scene.json"};
    // Generated suites (`vcmp generate`), shipped in examples/benchmarks/; their bounds already say
    // whether the orientation is held.
    for (const char* g : {"lp", "lpo", "pp", "ppo"})
      if (o.suite == g)
        return {g, g[0] == 'l' ? "mcvamp-line" : "mcvamp-plane", example_directory() + "/benchmarks/" + g + ".json", "", true};
    throw Error("--suite '" + o.suite + "' is unknown (available: plane, maze, lp, lpo, pp, ppo)");
  }
  if (o.problems.empty()) throw Error("give --suite NAME or --problems FILE --format FORMAT");
  if (o.format != "mcvamp-plane" && o.format != "mcvamp-line" && o.format != "mcvamp-maze")
    throw Error("--format '" + o.format + "' is unknown (mcvamp-plane, mcvamp-line, mcvamp-maze)");
  if (o.format == "mcvamp-maze" && o.scene.empty()) throw Error("--format mcvamp-maze needs --scene FILE (the maze scene)");
  if (o.format != "mcvamp-maze" && !o.scene.empty()) throw Error("--scene is only used with --format mcvamp-maze");
  return {fs::path(o.problems).stem().string(), o.format, o.problems, o.scene};
}

std::size_t count_problems(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw Error("cannot read problem file '" + file + "'");
  json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw Error(file + ": malformed JSON: " + e.what());
  }
  if (!j.is_array()) throw Error(file + ": expected a JSON array of problems");
  return j.size();
}

json problem_doc(const SuiteSpec& s, const BenchOptions& o, std::size_t index) {
  json imp{{"format", s.format}, {"problems", fs::absolute(s.problems).string()}, {"index", index}};
  if (s.format == "mcvamp-maze")
    imp["scene"] = fs::absolute(s.scene).string();
  else
    imp["keep_orientation"] = o.keep_orientation || s.keep_orientation;
  json doc{{"import", imp}};
  if (!o.robot.empty()) {
    if (o.srdf.empty())
      doc["robot"] = o.robot;
    else
      doc["robot"] = {{"urdf", o.robot}, {"srdf", o.srdf}};
  }
  return doc;
}

struct Record {
  json j;
  bool ok = false;
};

json run_one(const std::string& planner, const Problem& p, const BenchOptions& o, std::size_t index) {
  json r{{"planner", planner}, {"index", index}, {"obstacles", p.environment ? p.environment->size() : 0}};
  planning::PlanResult res;
  auto space = p.space<>();
  const bool constrained = space->constrained();
  if (planner == "vcmp" || planner == "vcmp-one-stage") {
    auto s = p.settings;
    s.seed = o.seed + index;
    s.time_limit = o.timeout;
    s.max_iterations = 1'000'000'000;  // the timeout is the only limit, as for OMPL
    s.two_stage = planner == "vcmp";
    planning::Planner<simd::Default> pl(p.space<>(), s);
    res = pl.plan(p.start, p.goal);
#if defined(VCMP_HAVE_OMPL)
  } else if (planner == "ompl" || planner == "ompl-vcmp-projection") {
    baseline::OmplSettings s;
    s.timeout = o.timeout;
    s.our_projection = planner == "ompl-vcmp-projection";
    s.resolution = p.settings.resolution;
    s.tolerance = p.projection.tolerance;
    s.projection.tolerance = p.projection.tolerance;
    const ConstraintSet empty(p.model);
    res = baseline::plan_ompl(*p.collision, p.constraints ? *p.constraints : empty, p.start, p.goal, s);
#endif
  } else {
    throw Error("--planners: unknown planner '" + planner + "'");
  }
  r["solved"] = res.solved();
  r["planning_time_ns"] = res.planning_time_ns;
  r["iterations"] = res.iterations;
  r["path_cost"] = res.cost;
  r["simplified_cost"] = res.simplified_cost;
  if (!res.solved()) r["reason"] = res.reason;
  bool valid = false;
  if (res.solved()) {
    const auto& path = res.simplified.empty() ? res.path : res.simplified;
    // vcmp guarantees dense paths; OMPL's are checked at its waypoints and, for collisions, between them.
    const bool dense = constrained && planner.rfind("vcmp", 0) == 0;
    const auto check = planning::check_path(*space, path, p.settings.resolution, dense, &p.start, &p.goal);
    valid = check.ok;
    r["worst_residual"] = check.worst_residual;
    if (!check.ok) r["invalid"] = check.message;
    if (o.save_paths) r["path"] = path;
  }
  r["valid"] = valid;
  return r;
}

int run(const BenchOptions& o) {
  const SuiteSpec spec = suite_spec(o);
  std::vector<std::string> planners;
  {
    std::stringstream ss(o.planners);
    std::string item;
    while (std::getline(ss, item, ',')) {
      static const std::set<std::string> known{"vcmp", "vcmp-one-stage", "ompl", "ompl-vcmp-projection"};
      if (!known.count(item)) throw Error("--planners: unknown planner '" + item + "' (vcmp, vcmp-one-stage, ompl, ompl-vcmp-projection)");
#if !defined(VCMP_HAVE_OMPL)
      if (item.rfind("ompl", 0) == 0) throw Error("--planners: this build has no OMPL baseline");
#endif
      planners.push_back(item);
    }
  }
  if (o.threads < 1) throw Error("--threads must be at least 1");
  if (!(o.timeout > 0)) throw Error("--timeout must be positive");
  const std::size_t total = count_problems(spec.problems);
  if (o.first < 0 || static_cast<std::size_t>(o.first) >= total)
    throw Error("--first " + std::to_string(o.first) + " is outside the " + std::to_string(total) + " problems of " + spec.problems);
  std::size_t end = total;
  if (o.limit > 0) end = std::min(total, static_cast<std::size_t>(o.first + o.limit));
  std::vector<std::size_t> indices;
  for (std::size_t i = o.first; i < end; ++i) indices.push_back(i);

  fs::path dir = o.out.empty() ? fs::path("bench-" + spec.name) : fs::path(o.out);
  fs::create_directories(dir);
  std::ofstream results(dir / "results.jsonl");
  if (!results) throw Error("cannot write " + (dir / "results.jsonl").string());

  // Warm-up (caches, OMPL's lazy initialization): one untimed run of each planner on the first problem.
  try {
    const Problem p = load_problem_string(problem_doc(spec, o, indices.front()).dump(), spec.problems, ".", o.set);
    for (const auto& pl : planners) {
      BenchOptions w = o;
      w.timeout = std::min(o.timeout, 1.0);
      run_one(pl, p, w, indices.front());
    }
  } catch (const Error&) {
  }

  std::mutex mu;
  std::atomic<std::size_t> next{0}, done{0};
  const bool tty = isatty(STDERR_FILENO);
  std::map<std::string, int> solved;
  const std::size_t jobs = indices.size() * planners.size();
  auto worker = [&] {
    for (std::size_t k = next++; k < jobs; k = next++) {
      const std::size_t index = indices[k / planners.size()];
      const std::string& planner = planners[k % planners.size()];
      json r;
      try {
        const Problem p = load_problem_string(problem_doc(spec, o, index).dump(), spec.problems, ".", o.set);
        r = run_one(planner, p, o, index);
      } catch (const Error& e) {  // start or goal invalid for this robot model: attempted, unsolved
        r = {{"planner", planner}, {"index", index},       {"obstacles", nullptr},
             {"solved", false},    {"valid", false},       {"planning_time_ns", 0},
             {"iterations", 0},    {"path_cost", nullptr}, {"simplified_cost", nullptr},
             {"reason", e.what()}};
      }
      r["suite"] = spec.name;
      std::lock_guard<std::mutex> lock(mu);
      results << r.dump() << "\n";
      solved[planner] += r["solved"].get<bool>() && r["valid"].get<bool>();
      ++done;
      if (tty) {
        std::cerr << "\r[" << done << "/" << jobs << "]";
        for (const auto& pl : planners) std::cerr << " " << pl << " " << solved[pl];
        std::cerr << "   " << std::flush;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < o.threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (tty) std::cerr << "\n";
  results.close();

  json meta{{"suite", spec.name},
            {"problems", spec.problems},
            {"robot", o.robot.empty() ? "panda (built-in)" : o.robot},
            {"planners", planners},
            {"timeout_s", o.timeout},
            {"threads", o.threads},
            {"keep_orientation", o.keep_orientation}};
  {
    const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    char buf[64];
    std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    meta["date"] = buf;
    std::ifstream cpu("/proc/cpuinfo");
    std::string line;
    while (std::getline(cpu, line))
      if (line.rfind("model name", 0) == 0) {
        meta["cpu"] = line.substr(line.find(':') + 2);
        break;
      }
    meta["cores"] = std::thread::hardware_concurrency();
    meta["lanes"] = simd::width<simd::Default>;
  }
  std::ofstream(dir / "meta.json") << meta.dump(2) << "\n";

  std::string tools = VCMP_TOOLS_DIR;
  if (const char* e = std::getenv("VCMP_TOOLS_DIR"); e && *e) tools = e;
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string cmd = python + " '" + tools + "/bench_report.py' '" + dir.string() + "'";
  if (tools.empty() || std::system(cmd.c_str()) != 0)
    std::cerr << "vcmp: warning: report not written (tools/bench_report.py failed); results are in " << (dir / "results.jsonl") << "\n";
  std::ifstream report(dir / "report.md");
  if (report) std::cout << report.rdbuf();
  return 0;
}

const Register bench{
    {"bench", "Benchmark suites against OMPL: results.jsonl, summary.json, report.md, cdf.png/svg",
     [](CLI::App& app) -> std::function<int()> {
       auto o = std::make_shared<BenchOptions>();
       app.add_option("--suite", o->suite, "Suite: plane, maze, lp, lpo, pp, ppo");
       app.add_option("--problems", o->problems, "Problem file (instead of --suite)");
       app.add_option("--format", o->format, "mcvamp-plane, mcvamp-line or mcvamp-maze (with --problems)");
       app.add_option("--scene", o->scene, "Maze scene (mcvamp-maze)");
       app.add_option("--robot", o->robot, "Built-in robot or URDF (default: the built-in panda)");
       app.add_option("--srdf", o->srdf, "SRDF with --robot URDF");
       app.add_flag("--keep-orientation", o->keep_orientation, "plane/line: keep the file's orientation bounds");
       app.add_option("--limit", o->limit, "At most N problems");
       app.add_option("--first", o->first, "Index of the first problem");
       app.add_option("--threads", o->threads, "Planner threads (one planner each)")->capture_default_str();
       app.add_option("--planners", o->planners, "vcmp, vcmp-one-stage, ompl, ompl-vcmp-projection")->capture_default_str();
       app.add_option("--timeout", o->timeout, "Seconds per problem and planner")->capture_default_str();
       app.add_option("--seed", o->seed, "Base seed (problem i uses seed + i)")->capture_default_str();
       app.add_flag("--save-paths", o->save_paths, "Store every path in results.jsonl");
       app.add_option("-o,--out", o->out, "Output directory (default: bench-<suite>)");
       app.add_option("--set", o->set, "key=value planner setting overrides");
       return [o] { return run(*o); };
     }}};

}  // namespace
}  // namespace vcmp::cli
